"""Reference values: static figures, metrics, spectra, grid sweeps and the reference database."""
