"""Thread policy: one BLAS thread, and one worker thread for overlapping stages.

The models are small, so one BLAS thread is faster than several; numpy, scipy and the compiled
loops run without the GIL, so two stages of a fit can overlap.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from functools import cache

__all__ = ["background", "one_blas_thread"]


@cache
def background():
    """One worker thread for a stage that overlaps the caller's work.

    Returns
    -------
    concurrent.futures.ThreadPoolExecutor
        Shared by the process; its tasks must not wait on tasks of their own executor.
    """
    return ThreadPoolExecutor(1, thread_name_prefix="roadss-stage")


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
