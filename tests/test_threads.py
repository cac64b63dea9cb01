"""The BLAS thread policy."""


def test_one_blas_thread_covers_every_blas_and_is_lifted():
    import scipy.linalg  # noqa: F401  (both BLAS libraries loaded before the "before" count)
    from threadpoolctl import threadpool_info

    from roadss.threads import one_blas_thread

    def blas_threads():
        return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]

    before = blas_threads()
    with one_blas_thread():
        inside = blas_threads()
    assert len(inside) >= 2 and set(inside) == {1}  # NumPy's and SciPy's own OpenBLAS
    assert blas_threads() == before
