"""Thread policy: one BLAS thread, and one worker thread for overlapping stages.

The models are small, so one BLAS thread is faster than several; numpy, scipy and the compiled
loops run without the GIL, so two stages of a fit can overlap.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from functools import cache

import numpy as np
import scipy.linalg  # noqa: F401  (SciPy ships its own OpenBLAS: loaded, the limit covers it)
from threadpoolctl import threadpool_limits

__all__ = ["background", "by_rows", "one_blas_thread"]


@cache
def background():
    """One worker thread for a stage that overlaps the caller's work.

    Returns
    -------
    concurrent.futures.ThreadPoolExecutor
        Shared by the process; its tasks must not wait on tasks of their own executor.
    """
    return ThreadPoolExecutor(1, thread_name_prefix="roadss-stage")


def by_rows(function, x, *args):
    """``function(x, *args)`` with the first half of ``x``'s rows on :func:`background`'s worker.

    For a row-wise ``function`` whose loops release the GIL (scipy's polyphase filters). Call
    it from another thread than the worker, when the worker is free.

    Parameters
    ----------
    function : callable
        Maps an array of rows, shape (n_rows, n), to one of results, shape (n_rows, m).
    x : ndarray, shape (n_rows, n)
        The rows.
    *args
        Further arguments of ``function``.

    Returns
    -------
    ndarray, shape (n_rows, m)
        The results, stacked in row order.
    """
    half = x.shape[0] // 2
    if half == 0:
        return function(x, *args)
    first = background().submit(function, x[:half], *args)
    rest = function(x[half:], *args)
    return np.vstack([first.result(), rest])


def one_blas_thread():
    """Limit every loaded BLAS library (NumPy's and SciPy's own) to one thread.

    The limit takes effect at once; used as a context manager it is lifted on exit. The models
    are small: a second OpenBLAS thread makes the Kalman fast path and a single-worker study
    slower, not faster (measured in :doc:`/performance` and :doc:`/studies`).

    Returns
    -------
    threadpoolctl.threadpool_limits
        The limit, usable as a context manager.
    """
    return threadpool_limits(1)
