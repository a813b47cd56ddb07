"""Signal analysis: stationary part, amplitudes, spectra, regimes, sweeps."""
