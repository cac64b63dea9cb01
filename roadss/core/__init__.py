"""Core: validation, the registry of names, metrics, resampling, threads, kernels, files."""
