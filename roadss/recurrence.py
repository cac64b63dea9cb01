"""Linear time-invariant recurrences x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1], run by modes."""

from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = ["discrete_recurrence"]


def discrete_recurrence(Ad, B0, B1, u, x0=None, out=None, reverse: bool = False) -> np.ndarray:
    """States of x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1], x[0] = x0, by modal decomposition.

    With ``reverse=True`` time runs backwards: x[k-1] = Ad x[k] + B0 u[k] + B1 u[k-1],
    x[n_time-1] = x0 (an RTS smoother's pass), without copying ``u`` reversed.

    Ad is diagonalised (x = V z); each real mode and one mode of each complex-conjugate pair
    (the other is its conjugate) runs through one scipy.signal.lfilter call.

    Parameters
    ----------
    Ad : array_like, shape (n, n)
        Transition matrix (diagonalisable).
    B0, B1 : array_like, shape (n, m)
        Input matrices of u[k] and u[k+1] (either may be zeros).
    u : array_like, shape (m, n_time)
        Inputs.
    x0 : array_like, shape (n,), optional
        Initial state (default zero).
    out : ndarray, shape (n, n_time), optional
        Where to write the states (not with ``reverse``).
    reverse : bool
        Run the recurrence from the last sample to the first.

    Returns
    -------
    ndarray, shape (n, n_time)
    """
    Ad, B0, B1, u = (np.asarray(a, dtype=float) for a in (Ad, B0, B1, u))
    n = Ad.shape[0]
    lam, V = np.linalg.eig(Ad)
    if np.linalg.cond(V) > 1e10:
        raise ValueError("Ad is (nearly) defective: its eigenvectors are too ill-conditioned for a modal recurrence")
    W = np.linalg.inv(V)
    keep = lam.imag >= 0  # real modes and the upper member of each pair
    weight = np.where(lam.imag > 0, 2.0, 1.0)[keep]  # x = sum weight * Re(v z)
    lam, V, W = lam[keep], V[:, keep], W[keep]
    z0 = W @ (np.zeros(n) if x0 is None else np.asarray(x0, dtype=float))
    k = lam.size
    u = np.ascontiguousarray(u)

    def project(Bm):  # (2k, n_time): real and imaginary parts of W Bm u, one matrix product
        if not np.any(Bm):
            return None
        WB = W @ Bm
        return np.vstack([WB.real, WB.imag]) @ u

    P0, P1 = project(B0), project(B1)
    if reverse:
        if out is not None:
            raise ValueError("out cannot be combined with reverse=True")
        P0, P1 = (None if P is None else P[:, ::-1] for P in (P0, P1))
    terms = [(P, sl) for P, sl in ((P0, slice(None, -1)), (P1, slice(1, None))) if P is not None]
    N = u.shape[1]
    Z = np.empty((2 * k, N))  # real and imaginary parts of z, stacked
    drive = np.empty(N - 1, dtype=complex)  # one buffer, reused by every mode

    def fill(out, row):  # out = row of the drive, summed over the u[k] and u[k+1] terms
        if not terms:
            out[...] = 0.0
            return
        np.copyto(out, terms[0][0][row, terms[0][1]])
        for P, sl in terms[1:]:
            out += P[row, sl]

    for i in range(k):
        if lam[i].imag == 0:
            re = np.empty(N - 1)
            fill(re, i)
            re[0] += lam[i].real * z0[i].real
            Z[i, 0], Z[i, 1:] = z0[i].real, signal.lfilter([1.0], [1.0, -lam[i].real], re)
            Z[k + i] = 0.0
        else:
            fill(drive.real, i)
            fill(drive.imag, k + i)
            drive[0] += lam[i] * z0[i]
            zi = signal.lfilter([1.0], [1.0, -lam[i]], drive)
            Z[i, 0], Z[k + i, 0] = z0[i].real, z0[i].imag
            Z[i, 1:], Z[k + i, 1:] = zi.real, zi.imag
    Vw = V * weight
    x = np.matmul(np.hstack([Vw.real, -Vw.imag]), Z, out=out)
    return x[:, ::-1] if reverse else x
