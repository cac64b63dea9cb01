"""The BLAS thread policy."""

import pytest


def test_one_blas_thread_covers_every_blas_and_is_lifted():
    # Whatever BLAS NumPy and SciPy use (each its own OpenBLAS in the pip wheels, one shared
    # library elsewhere, MKL, BLIS): every one that threadpoolctl can see is at one thread
    # inside, and back to its own count after.
    import scipy.linalg  # noqa: F401  (every BLAS library loaded before the "before" count)
    from threadpoolctl import threadpool_info, threadpool_limits

    from roadss.core.threads import one_blas_thread

    def blas_threads():
        return {
            p["filepath"]: p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"
        }

    if not blas_threads():
        pytest.skip("threadpoolctl finds no BLAS library it can limit in this install")
    # two threads first, where the library allows it, so that lifting the limit is seen
    with threadpool_limits(2, user_api="blas"):
        before = blas_threads()
        with one_blas_thread():
            inside = blas_threads()
        after = blas_threads()
    assert inside.keys() == before.keys()  # every library, NumPy's and SciPy's alike
    assert set(inside.values()) == {1}
    assert after == before


def test_by_rows_gives_the_function_of_all_rows_with_half_on_the_worker():
    import threading

    import numpy as np

    from roadss.core.threads import by_rows

    seen = []

    def cumulative(x, scale):
        seen.append((threading.current_thread().name, x.shape[0]))
        return scale * np.cumsum(x, axis=1)

    x = np.arange(15.0).reshape(5, 3)
    np.testing.assert_array_equal(by_rows(cumulative, x, 2.0), 2.0 * np.cumsum(x, axis=1))
    names = dict(seen)
    assert sorted(names.values()) == [2, 3]  # two rows on the worker, three here
    assert any(name.startswith("roadss-stage") for name in names)
    one = np.ones((1, 4))
    np.testing.assert_array_equal(by_rows(cumulative, one, 1.0), np.cumsum(one, axis=1))
