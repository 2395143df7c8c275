"""The benchmarks behind ``make bench``: a package, run from the repository root as ``python -m bench.run``.

Importing it asks for one BLAS thread before numpy loads, as the ``rz`` command does (rz_bringup.blas),
so that every benchmark measures what the product runs.
"""

from rz_bringup.blas import one_blas_thread

one_blas_thread()
