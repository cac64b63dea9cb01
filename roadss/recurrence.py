"""Linear time-invariant recurrences x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1], run in real modal form."""

from __future__ import annotations

from functools import cache

import numpy as np

__all__ = ["discrete_recurrence", "real_modal_form"]


def real_modal_form(Ad):
    """Real block-diagonal form Ad = T L T⁻¹ of a diagonalisable matrix.

    L has a 1×1 block ``a`` for each real eigenvalue and a 2×2 block [[a, -b], [b, a]] for each
    complex pair a ± ib (rows r and r+1, r flagged in ``pair``).

    Parameters
    ----------
    Ad : array_like, shape (n, n)
        Real matrix with linearly independent eigenvectors.

    Returns
    -------
    a, b : ndarray, shape (n,)
        Real and imaginary part of the eigenvalue of each row's block (b = 0 for real ones).
    pair : ndarray of bool, shape (n,)
        True on the first row of each 2×2 block.
    T, T_inv : ndarray, shape (n, n)
        The transformation and its inverse.
    """
    Ad = np.asarray(Ad, dtype=float)
    n = Ad.shape[0]
    lam, V = np.linalg.eig(Ad)
    if np.linalg.cond(V) > 1e10:
        raise ValueError("Ad is (nearly) defective: its eigenvectors are too ill-conditioned for a modal recurrence")
    W = np.linalg.inv(V)
    T, T_inv = np.empty((n, n)), np.empty((n, n))
    a, b, pair = np.empty(n), np.zeros(n), np.zeros(n, dtype=bool)
    r = 0
    for i in np.flatnonzero(lam.imag >= 0):  # real modes and the upper member of each pair
        if lam[i].imag == 0:
            T[:, r], T_inv[r], a[r] = V[:, i].real, W[i].real, lam[i].real
            r += 1
        else:  # x = 2 Re(v z) = 2 v_r z_r - 2 v_i z_i with z = w x
            T[:, r], T[:, r + 1] = 2.0 * V[:, i].real, -2.0 * V[:, i].imag
            T_inv[r], T_inv[r + 1] = W[i].real, W[i].imag
            a[r:r + 2], b[r:r + 2], pair[r] = lam[i].real, lam[i].imag, True
            r += 2
    return a, b, pair, T, T_inv


@cache
def _modal_scan():
    """The compiled time loop (numba); compiled on first use, cached on disk where possible."""
    from numba import njit

    def scan(a, b, pair, P0, P1, use0, use1, Z, reverse):
        n, N = Z.shape
        for s in range(N - 1):
            cur = N - 1 - s if reverse else s
            nxt = cur - 1 if reverse else cur + 1
            r = 0
            while r < n:
                if pair[r]:
                    zr, zi = Z[r, cur], Z[r + 1, cur]
                    dr = a[r] * zr - b[r] * zi
                    di = b[r] * zr + a[r] * zi
                    if use0:
                        dr += P0[r, cur]
                        di += P0[r + 1, cur]
                    if use1:
                        dr += P1[r, nxt]
                        di += P1[r + 1, nxt]
                    Z[r, nxt] = dr
                    Z[r + 1, nxt] = di
                    r += 2
                else:
                    d = a[r] * Z[r, cur]
                    if use0:
                        d += P0[r, cur]
                    if use1:
                        d += P1[r, nxt]
                    Z[r, nxt] = d
                    r += 1

    try:
        return njit(cache=True, nogil=True)(scan)
    except RuntimeError:  # no writable cache location (read-only install, no home): compile per process
        return njit(nogil=True)(scan)


def discrete_recurrence(Ad, B0, B1, u, x0=None, out=None, reverse: bool = False) -> np.ndarray:
    """States of x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1], x[0] = x0, by modal decomposition.

    With ``reverse=True`` time runs backwards: x[k-1] = Ad x[k] + B0 u[k] + B1 u[k-1],
    x[n_time-1] = x0 (an RTS smoother's pass), without copying ``u`` reversed.

    Ad is brought to real modal form (:func:`real_modal_form`); the inputs are projected on the
    modes by one matrix product, the decoupled 1×1 and 2×2 recurrences run in one compiled loop
    over time, and one matrix product maps the modes back to the states.

    Parameters
    ----------
    Ad : array_like, shape (n, n)
        Transition matrix (diagonalisable).
    B0, B1 : array_like, shape (n, m)
        Input matrices of u[k] and u[k+1] (either may be zeros).
    u : array_like, shape (m, n_time)
        Inputs.
    x0 : array_like, shape (n,), optional
        Initial state (default zero); the last state with ``reverse``.
    out : ndarray, shape (n, n_time), optional
        Where to write the states.
    reverse : bool
        Run the recurrence from the last sample to the first.

    Returns
    -------
    ndarray, shape (n, n_time)
    """
    B0, B1, u = (np.asarray(m, dtype=float) for m in (B0, B1, u))
    a, b, pair, T, T_inv = real_modal_form(Ad)
    n, N = T.shape[0], u.shape[1]
    use0, use1 = bool(np.any(B0)), bool(np.any(B1))
    unused = np.zeros((n, 1))
    P0 = (T_inv @ B0) @ u if use0 else unused
    P1 = (T_inv @ B1) @ u if use1 else unused
    Z = P1 if use1 else np.empty((n, N))  # the loop reads P1[:, k] just before overwriting it
    Z[:, -1 if reverse else 0] = T_inv @ (np.zeros(n) if x0 is None else np.asarray(x0, dtype=float))
    _modal_scan()(a, b, pair, P0, P1, use0, use1, Z, reverse)
    return np.matmul(T, Z, out=out)
