"""Linear time-invariant recurrences x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1] in real modal form."""

from __future__ import annotations

from functools import cache

import numpy as np

from roadss.core.compiled import jit

__all__ = ["BLOCK", "discrete_recurrence", "free_response", "quadratic_sum", "real_modal_form"]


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
        raise ValueError(
            "Ad is (nearly) defective: its eigenvectors are too ill-conditioned for a modal "
            "recurrence"
        )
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
            a[r : r + 2], b[r : r + 2], pair[r] = lam[i].real, lam[i].imag, True
            r += 2
    return a, b, pair, T, T_inv


@cache
def _modal_scan():
    """The compiled time loop (numba); compiled on first use, cached on disk where possible."""

    def scan(a, b, pair, Z, z0, drive_next, reverse):
        # In place: Z holds the modal drive d on entry and the modal states z on exit, with
        # z[next] = L z[cur] + d[next] (drive_next) or + d[cur]; z[first] = z0. With the
        # current drive, z0 is left holding the state after the last one (the next block's).
        n, N = Z.shape
        first = N - 1 if reverse else 0
        step = -1 if reverse else 1
        if drive_next:  # d[first] is never read: overwrite it with z0, then run on the states
            for r in range(n):
                Z[r, first] = z0[r]
            cur = first
            for _ in range(N - 1):
                nxt = cur + step
                r = 0
                while r < n:
                    if pair[r]:
                        zr, zi = Z[r, cur], Z[r + 1, cur]
                        Z[r, nxt] += a[r] * zr - b[r] * zi
                        Z[r + 1, nxt] += b[r] * zr + a[r] * zi
                        r += 2
                    else:
                        Z[r, nxt] += a[r] * Z[r, cur]
                        r += 1
                cur = nxt
        else:  # read d[cur], store z[cur] in its place, advance
            z = z0
            cur = first
            for _ in range(N):
                r = 0
                while r < n:
                    if pair[r]:
                        zr, zi = z[r], z[r + 1]
                        dr, di = Z[r, cur], Z[r + 1, cur]
                        Z[r, cur], Z[r + 1, cur] = zr, zi
                        z[r] = a[r] * zr - b[r] * zi + dr
                        z[r + 1] = b[r] * zr + a[r] * zi + di
                        r += 2
                    else:
                        d = Z[r, cur]
                        Z[r, cur] = z[r]
                        z[r] = a[r] * z[r] + d
                        r += 1
                cur += step

    return jit(scan)


#: Samples per block of :func:`discrete_recurrence`: a block's modal states (n x 4000 doubles)
#: stay in the processor's cache between the projection, the loop and the outputs (a
#: whole-record pass is slower, measured in :doc:`/performance`). Not a power of two: rows 2^k
#: doubles apart would share cache sets.
BLOCK = 4000


def _modal_step(a, b, pair, z):
    """L z for the real modal form's block-diagonal L (:func:`real_modal_form`)."""
    out = a * z
    r = np.flatnonzero(pair)
    out[r] -= b[r] * z[r + 1]
    out[r + 1] += b[r] * z[r]
    return out


def discrete_recurrence(
    Ad,
    B0,
    B1,
    u,
    x0=None,
    out=None,
    reverse: bool = False,
    C=None,
    D=None,
    last: bool = False,
    final_state: bool = False,
):
    """Outputs C x + D u of x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1], x[0] = x0, in modal form.

    With ``reverse=True`` time runs backwards: x[k-1] = Ad x[k] + B0 u[k] + B1 u[k-1],
    x[n_time-1] = x0 (an RTS smoother's pass), without copying ``u`` reversed.

    Ad is brought to real modal form (:func:`real_modal_form`). When both B0 and B1 act, the state
    w = x - B1 u, with w[k+1] = Ad w[k] + (Ad B1 + B0) u[k], leaves one input term. Block by
    block of :data:`BLOCK` samples, one matrix product projects the inputs on the modes, one
    compiled loop over time runs the decoupled 1×1 and 2×2 recurrences in place, and one matrix
    product gives the outputs.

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
    out : ndarray, shape (p, n_time), optional
        Where to write the outputs.
    reverse : bool
        Run the recurrence from the last sample to the first.
    C : array_like, shape (p, n), optional
        Output matrix (default identity: the states).
    D : array_like, shape (p, m), optional
        Feedthrough (default zero).
    last : bool
        Return only the outputs at the last step (the first with ``reverse``), shape (p,).
    final_state : bool
        Also return the state at the last step (the first with ``reverse``), shape (n,).

    Returns
    -------
    ndarray, shape (p, n_time)
        The outputs, or the states when ``C`` and ``D`` are not given; with ``final_state``, a
        tuple (outputs, state).
    """
    B0, B1, u = (np.asarray(m, dtype=float) for m in (B0, B1, u))
    a, b, pair, T, T_inv = real_modal_form(Ad)
    Ad = np.asarray(Ad, dtype=float)
    n, (m, N) = T.shape[0], u.shape
    C = np.eye(n) if C is None else np.atleast_2d(np.asarray(C, dtype=float))
    D = np.zeros((C.shape[0], m)) if D is None else np.atleast_2d(np.asarray(D, dtype=float))
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    use0, use1 = bool(np.any(B0)), bool(np.any(B1))
    if use0 and use1:  # w = x - B1 u: one input term, at the current sample
        first = -1 if reverse else 0
        B, x0, D = Ad @ B1 + B0, x0 - B1 @ u[:, first], D + C @ B1
        drive_next = False
    else:
        B, drive_next = (B1, True) if use1 else (B0, False)
    if N == 0:
        raise ValueError("u must have at least one sample (shape (m, n_time), n_time >= 1)")
    feed, drive = bool(np.any(D)), use0 or use1
    TB = T_inv @ B
    # the outputs from the modal states and, with a feedthrough, the inputs stacked below them
    out_map = np.hstack([C @ T, D]) if feed else C @ T
    y = None if last else (np.empty((C.shape[0], N)) if out is None else out)
    z = T_inv @ x0  # the state entering the next block (the current drive's scan)
    scan = _modal_scan()
    starts = range(0, N, BLOCK)
    for start in reversed(starts) if reverse else starts:
        span = slice(start, min(N, start + BLOCK))
        block = np.empty((n + m if feed else n, span.stop - start))
        Z = block[:n]
        if drive:
            np.matmul(TB, u[:, span], out=Z)
        else:
            Z[...] = 0.0
        entry = -1 if reverse else 0
        if drive_next and start != (starts[-1] if reverse else 0):
            z = _modal_step(a, b, pair, z) + Z[:, entry]  # the block's first state
        scan(a, b, pair, Z, z, drive_next, reverse)
        if drive_next:
            z = Z[:, -entry - 1].copy()  # the block's last state
        if y is not None:
            if feed:
                block[n:] = u[:, span]
            np.matmul(out_map, block, out=y[:, span])
    k = 0 if reverse else N - 1
    state_k = Z[:, 0 if reverse else -1]  # the modal state at step k (in the last block)
    if last:
        return C @ (T @ state_k) + (D @ u[:, k] if feed else 0.0)
    if final_state:  # w = x - B1 u when both input terms act
        return y, T @ state_k + (B1 @ u[:, k] if use0 and use1 else 0.0)
    return y


def free_response(Ad, x0, n_time: int, C=None) -> np.ndarray:
    """Outputs C x[k] of x[k+1] = Ad x[k] from x[0] = x0, for k < n_time, in modal form.

    Each mode is run only until it has decayed below 1e-280 (it is zero after): a decaying
    free response would otherwise spend most of its time on subnormal numbers, which the
    processor handles a hundred times slower.

    Parameters
    ----------
    Ad : array_like, shape (n, n)
        Transition matrix (diagonalisable).
    x0 : array_like, shape (n,)
        Initial state.
    n_time : int
        Number of samples.
    C : array_like, shape (p, n), optional
        Output matrix (default identity: the states).

    Returns
    -------
    ndarray, shape (p, n_time)
        The outputs.
    """
    a, b, pair, T, T_inv = real_modal_form(Ad)
    n = T.shape[0]
    C = np.eye(n) if C is None else np.atleast_2d(np.asarray(C, dtype=float))
    z0 = T_inv @ np.asarray(x0, dtype=float)
    # blocks: a real mode, or a complex pair (two rows) sharing |lambda| and their norm
    starts = [r for r in range(n) if r == 0 or not pair[r - 1]]
    Z = np.zeros((n, int(n_time)))
    for r in starts:
        rows = slice(r, r + 2) if pair[r] else slice(r, r + 1)
        size = np.hypot(a[r], b[r])
        amplitude = np.linalg.norm(z0[rows])
        if amplitude == 0.0:
            continue
        if size == 0.0:  # gone after the first sample
            length = 1
        elif size < 1.0 and amplitude * size ** (n_time - 1) < 1e-280:
            length = min(int(n_time), int(np.log(1e-280 / amplitude) / np.log(size)) + 2)
        else:
            length = int(n_time)
        block = np.zeros((rows.stop - rows.start, length))
        _modal_scan()(a[rows], b[rows], pair[rows], block, z0[rows], False, False)
        Z[rows, :length] = block
    return (C @ T) @ Z


def quadratic_sum(Ad, W, n_time: int) -> np.ndarray:
    """The finite sum Q = sum_{k < n_time} (Ad^k)' W Ad^k, by doubling.

    Q_(a+b) = Q_a + (Ad^a)' Q_b Ad^a joins two stretches, so about 2 log2(n_time) matrix
    products give it. ``Ad`` may be defective or have eigenvalues on the unit circle, where no
    Lyapunov solver applies.

    Parameters
    ----------
    Ad : array_like, shape (n, n)
        Transition matrix.
    W : array_like, shape (n, n)
        Weight (symmetric).
    n_time : int
        Number of terms (>= 0).

    Returns
    -------
    ndarray, shape (n, n)
        The sum, symmetric.
    """
    step, Q_step = np.asarray(Ad, dtype=float), np.asarray(W, dtype=float)
    n = step.shape[0]
    power, Q = np.eye(n), np.zeros((n, n))  # Ad^a and Q_a of the terms joined so far
    count = int(n_time)
    while count:
        if count & 1:
            Q = Q + power.T @ Q_step @ power
            power = step @ power
        count >>= 1
        if count:
            Q_step = Q_step + step.T @ Q_step @ step
            step = step @ step
    return 0.5 * (Q + Q.T)
