"""BLAS thread policy: the models are small, so one BLAS thread is faster than several."""

from __future__ import annotations

__all__ = ["one_blas_thread"]


def one_blas_thread():
    """Limit every loaded BLAS library (NumPy's and SciPy's own) to one thread.

    The limit takes effect at once; used as a context manager it is lifted on exit. On the
    2-core machine the docs were built on, a second OpenBLAS thread made the Kalman fast path
    about 40 % slower and a single-worker study 1.9 times slower (:doc:`performance`).

    Returns
    -------
    threadpoolctl.threadpool_limits
        The limit, usable as a context manager.
    """
    import scipy.linalg  # noqa: F401  (SciPy ships its own OpenBLAS: load it so the limit covers it)
    from threadpoolctl import threadpool_limits

    return threadpool_limits(1)
