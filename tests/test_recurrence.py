"""The modal recurrence against a plain step-by-step loop."""

import numpy as np
import pytest

from roadss.core.recurrence import (
    BLOCK,
    discrete_recurrence,
    free_response,
    quadratic_sum,
    real_modal_form,
)

# one block, and three with a short last one (the state carried across blocks)
LENGTHS = [400, 2 * BLOCK + 123]
EPS = np.finfo(float).eps


def rounding_bound(Ad, n_time):
    """What rounding may leave between two evaluations of a recurrence of Ad over n_time steps,
    relative to the largest value: each step rounds n-term products (n eps), the modal form
    works in the eigenvector basis V (amplified by its condition number), and a mode of
    spectral radius rho carries each step's error for about 1 / (1 - rho) steps (at most
    n_time). Times 10 for the error analysis' constants (the transforms into and out of the
    modal basis, the outputs' products)."""
    lam, V = np.linalg.eig(Ad)
    memory = min(n_time, 1.0 / (1.0 - np.abs(lam).max()))
    return 10 * Ad.shape[0] * EPS * np.linalg.cond(V) * memory


def stable_matrix(rng, n):
    """A random real n×n matrix with spectral radius 0.95 (real and complex eigenvalues)."""
    A = rng.standard_normal((n, n))
    return 0.95 * A / np.abs(np.linalg.eigvals(A)).max()


def loop(Ad, B0, B1, u, x0, reverse=False):
    n, N = Ad.shape[0], u.shape[1]
    x = np.zeros((n, N))
    steps = range(N - 1, 0, -1) if reverse else range(N - 1)
    x[:, N - 1 if reverse else 0] = x0
    for k in steps:
        j = k - 1 if reverse else k + 1
        x[:, j] = Ad @ x[:, k] + B0 @ u[:, k] + B1 @ u[:, j]
    return x


@pytest.mark.parametrize("n_time", LENGTHS)
@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("terms", ["both", "B0", "B1"])
def test_matches_loop(reverse, terms, n_time):
    rng = np.random.default_rng(3)
    n, m, N = 7, 3, n_time
    Ad = stable_matrix(rng, n)
    lam = np.linalg.eigvals(Ad)
    assert np.any(lam.imag != 0) and np.any(lam.imag == 0)  # both kinds of mode are exercised
    B0, B1 = rng.standard_normal((n, m)), rng.standard_normal((n, m))
    if terms == "B0":
        B1 = np.zeros_like(B1)
    elif terms == "B1":
        B0 = np.zeros_like(B0)
    u, x0 = rng.standard_normal((m, N)), rng.standard_normal(n)
    ref = loop(Ad, B0, B1, u, x0, reverse)
    got = discrete_recurrence(Ad, B0, B1, u, x0=x0, reverse=reverse)
    # rounding only, relative to the norm (measured: at most 0.8 % of the bound, three kernels)
    assert np.abs(got - ref).max() <= rounding_bound(Ad, N) * np.abs(ref).max()


@pytest.mark.parametrize("n_time", LENGTHS)
@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("terms", ["both", "B0", "B1"])
def test_outputs_with_feedthrough(reverse, terms, n_time):
    rng = np.random.default_rng(6)
    n, m, p, N = 6, 2, 3, n_time
    Ad = stable_matrix(rng, n)
    B0, B1 = rng.standard_normal((n, m)), rng.standard_normal((n, m))
    B0, B1 = (
        (B0, np.zeros_like(B1))
        if terms == "B0"
        else (np.zeros_like(B0), B1)
        if terms == "B1"
        else (B0, B1)
    )
    C, D = rng.standard_normal((p, n)), rng.standard_normal((p, m))
    u, x0 = rng.standard_normal((m, N)), rng.standard_normal(n)
    ref = C @ loop(Ad, B0, B1, u, x0, reverse) + D @ u
    got = discrete_recurrence(Ad, B0, B1, u, x0=x0, reverse=reverse, C=C, D=D)
    assert got.shape == (p, N)
    # rounding only, relative to the outputs' norm (measured: at most 1.7 % of the bound, three
    # kernels); the last step's output and state too, which carry the whole record's rounding
    # (an absolute 1e-12 was 44 % used: it did not scale with outputs of order 70)
    bound = rounding_bound(Ad, N)
    assert np.abs(got - ref).max() <= bound * np.abs(ref).max()
    # only the last step's outputs (the first with reverse)
    end = discrete_recurrence(Ad, B0, B1, u, x0=x0, reverse=reverse, C=C, D=D, last=True)
    last = 0 if reverse else -1
    assert np.abs(end - ref[:, last]).max() <= bound * np.abs(ref).max()
    # all the outputs and the state at the last step
    y, state = discrete_recurrence(
        Ad, B0, B1, u, x0=x0, reverse=reverse, C=C, D=D, final_state=True
    )
    np.testing.assert_array_equal(y, got)
    states = loop(Ad, B0, B1, u, x0, reverse)
    assert np.abs(state - states[:, last]).max() <= bound * np.abs(states).max()


def test_out_and_inputs_untouched():
    rng = np.random.default_rng(4)
    Ad, B1 = stable_matrix(rng, 5), rng.standard_normal((5, 2))
    u = rng.standard_normal((2, 50))
    u_copy = u.copy()
    out = np.empty((5, 50))
    x = discrete_recurrence(Ad, np.zeros_like(B1), B1, u, out=out)
    assert x is out
    np.testing.assert_array_equal(u, u_copy)
    ref = loop(Ad, np.zeros_like(B1), B1, u, np.zeros(5))
    assert np.abs(out - ref).max() <= rounding_bound(Ad, 50) * np.abs(ref).max()


def test_an_empty_record_is_refused():
    with pytest.raises(ValueError, match="at least one sample"):
        discrete_recurrence([[0.5]], [[1.0]], [[0.0]], np.zeros((1, 0)))


def test_real_modal_form_reconstructs():
    rng = np.random.default_rng(5)
    Ad = stable_matrix(rng, 9)
    a, b, pair, T, T_inv = real_modal_form(Ad)
    L = np.diag(a)
    for r in np.flatnonzero(pair):
        L[r, r + 1], L[r + 1, r] = -b[r], b[r]
    np.testing.assert_allclose(T @ L @ T_inv, Ad, atol=1e-12)
    np.testing.assert_allclose(T @ T_inv, np.eye(9), atol=1e-12)


def test_defective_matrix_rejected():
    with pytest.raises(ValueError, match="defective"):
        discrete_recurrence(
            [[0.5, 1.0], [0.0, 0.5]], np.zeros((2, 1)), np.ones((2, 1)), np.ones((1, 10))
        )


def test_works_without_a_writable_numba_cache(tmp_path):
    """A read-only install with no writable home: numba finds no cache location (emulated by
    allowing only the zip-file locator), and the loop is compiled in memory instead."""
    import os
    import subprocess
    import sys

    code = (
        "import numpy as np; from roadss.core.recurrence import discrete_recurrence; "
        "print(discrete_recurrence([[0.5]], [[0.0]], [[1.0]], np.ones((1, 4)))[0].tolist())"
    )
    env = dict(os.environ, NUMBA_CACHE_LOCATOR_CLASSES="ZipCacheLocator")
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[0.0, 1.0, 1.5, 1.75]"


def test_free_response_matches_the_loop_and_stops_decayed_modes():
    # Fast modes (|lambda| 0.05-0.2) die within 450 steps of 5000, slow ones (0.998-0.999) do
    # not; the result must be the plain loop's to rounding, the dead modes exactly zero after.
    rng = np.random.default_rng(4)

    def rotation(radius, angle):
        c, s = radius * np.cos(angle), radius * np.sin(angle)
        return np.array([[c, -s], [s, c]])

    L = np.zeros((7, 7))
    L[0, 0], L[1, 1], L[2, 2] = 0.05, -0.1, 0.999
    L[3:5, 3:5], L[5:7, 5:7] = rotation(0.2, 1.0), rotation(0.998, 0.3)
    Q = rng.standard_normal((7, 7))
    Ad = Q @ L @ np.linalg.inv(Q)
    x0, C, N = rng.standard_normal(7), rng.standard_normal((3, 7)), 5000
    ref = C @ loop(Ad, np.zeros((7, 1)), np.zeros((7, 1)), np.zeros((1, N)), x0)
    got = free_response(Ad, x0, N, C)
    # rounding only: the slow modes (0.999) carry each step's for ~1000 steps, in a basis of
    # condition 30; a flat 1e-12 was 54-67 % used under two OpenBLAS kernels (measured: at
    # most 0.15 % of the bound, 5e-13 to 7e-13 of the norm)
    assert np.abs(got - ref).max() <= rounding_bound(Ad, N) * np.abs(ref).max()
    # the fast modes alone: 0.2^k falls below 1e-280 at k = 401 (times amplitudes of order 1),
    # so the tail from step 450 is exactly zero
    fast = Q[:4, :4] @ L[[0, 1, 3, 4]][:, [0, 1, 3, 4]] @ np.linalg.inv(Q[:4, :4])
    tail = free_response(fast, x0[:4], N)[:, 450:]
    assert not np.any(tail)


@pytest.mark.parametrize("n_time", [0, 1, 2, 37, 256])
def test_quadratic_sum_is_the_plain_sum(n_time):
    # sum_{k < N} (A^k)' W A^k, term by term; for a stable matrix and for a defective one with
    # an eigenvalue 1 (a Jordan block: a random walk's drift), where no Lyapunov solver applies
    rng = np.random.default_rng(n_time)
    stable = stable_matrix(rng, 5)
    jordan = np.eye(4) + np.diag(np.ones(3), 1)
    for Ad in (stable, jordan):
        n = Ad.shape[0]
        C = rng.standard_normal((2, n))
        W = C.T @ C
        ref, power = np.zeros((n, n)), np.eye(n)
        for _ in range(n_time):
            ref += power.T @ W @ power
            power = Ad @ power
        got = quadratic_sum(Ad, W, n_time)
        assert np.abs(got - ref).max() <= 1e-12 * max(np.abs(ref).max(), 1.0)
