"""Core: validation, the registry of names, metrics, resampling, threads, compiled kernels, atomic files."""
