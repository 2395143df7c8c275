"""The benchmarks behind ``make bench``: a package, run from the repository root as ``python -m bench.run``."""
