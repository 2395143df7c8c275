"""The per-sample pipelines that the nodes, ``rz analyze``, the sweeps and the benchmarks all call."""
