"""The smoother of a car with damper friction: its residual forces linearised at every sample.

A damper with Coulomb friction locks (a stick phase) where its rate is within the friction's
ramp, a few mm/s wide (:func:`~roadss.vehicle.characteristics.friction_force`), and slides
beyond it: a slope of tens of kN s/m in the lock, none outside. The road smoother's linear car
takes one equivalent damping for the whole drive and the residual forces as a known input
(:mod:`roadss.filter.residual_response`), evaluated at its own smoothed rates: it weighs the
measurements as if the damper never locked, and a lock shorter than the rates' error is smeared
over the ramp.

:func:`linearised_smoothing` runs an iterated posterior-linearisation smoother instead
(Garcia-Fernandez, Svensson and Sarkka, "Iterated posterior linearization smoother", IEEE TAC
62, 2017): at every sample, each residual force r(d, v) of the car (friction and every other
nonlinear characteristic, :mod:`roadss.vehicle.residual`) is replaced by its statistical
linearisation E r + E r' (x - m) over the current posterior N(m, s^2) of its deflection or rate
(:meth:`~roadss.vehicle.residual.ResidualForces.statistical_linearisation`). A damper surely in
the lock then has the lock's damping, one surely sliding none, one in doubt in between. That
car is linear but time-varying: it is discretised exactly for a zero-order hold at every sample
(a batched matrix exponential), filtered and smoothed by a time-varying Kalman filter and RTS
smoother, whose posterior is where the next iteration linearises.

What it leaves out: the linearisation's own error (the force's variance about its line), and
the process noise of the varying car, which is the equivalent car's (the road's noise acts on
the road states; over one sample it barely reaches the car's). The record is smoothed in
windows of :data:`WINDOW` seconds, each with :data:`MARGIN` seconds more at both ends, started
from the current estimate: the memory is bounded whatever the record's length.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from roadss.core.compiled import jit

__all__ = ["DAMPING", "ITERATIONS", "MARGIN", "TOLERANCE", "WINDOW", "linearised_smoothing"]

#: Most iterations of the linearisation (fewer once the forces settle: :data:`TOLERANCE`).
ITERATIONS = 6

#: Step of each iteration after the first towards its smoother's posterior: the next
#: linearisation is taken at the mean of the last point and the posterior at 0.5.
DAMPING = 0.5

#: Settled: the expected residual forces moved by less than this fraction of their rms in an
#: iteration.
TOLERANCE = 0.05

#: Window length [s] of the time-varying smoother.
WINDOW = 30.0

#: Extra length [s] smoothed at each end of a window and dropped: longer than the car's and the
#: road filter's memories (their slowest mode decays within about a second).
MARGIN = 3.0


def linearised_smoothing(response, aug, z, R, states, std, P0, road_index) -> tuple:
    """The car's states smoothed with its residual forces linearised at every sample.

    Parameters
    ----------
    response : ResidualResponse
        The car's residual forces on the linear model of ``aug``
        (:class:`~roadss.filter.residual_response.ResidualResponse`).
    aug : AugmentedModel
        The road-augmented linear model (:func:`~roadss.filter.augment.augment`): its
        continuous ``A``, its process noise ``Q`` and measurement matrix ``H``.
    z : ndarray, shape (n_z, n_time)
        The measurements less their offsets and drifts (the linear passes' trends).
    R : ndarray, shape (n_z, n_z)
        Measurement-noise covariance.
    states : ndarray, shape (n_states, n_time)
        The augmented states to start from (a linear pass's, with the residual response
        added back): where the first iteration linearises.
    std : ndarray, shape (2 n_corners,) or (2 n_corners, n_time)
        Standard deviations of the deflections and rates at ``states``.
    P0 : ndarray, shape (n_states, n_states)
        Covariance each window starts from (a stationary filter's).
    road_index : array_like of int
        Rows of the road elevations in the augmented state.

    Returns
    -------
    states : ndarray, shape (n_states, n_time)
        The smoothed augmented states of the last iteration.
    std : ndarray, shape (2 n_corners, n_time)
        The standard deviations of the deflections and rates there.
    """
    fs = 1.0 / aug.dt
    n_car = response.n_states
    n = aug.A.shape[0]
    nc = response.force_input.shape[1]
    P = np.zeros((2 * nc, n))  # deflections and rates from the augmented state
    P[:, :n_car] = response.P
    P[:, list(road_index)] = response.P_u
    Bf = np.zeros((n, nc))
    Bf[:n_car] = response.force_input
    Df = response.force_outputs
    corners = np.vstack([np.eye(nc), np.eye(nc)])  # curve rows (springs, dampers) to corners
    x = np.array(states, dtype=float)
    iterations, forces = 0, None
    while True:
        mean = P @ x
        expected, slope = response.residuals.statistical_linearisation(mean, std)
        # per corner: f = a + L x, a = sum over its curves of E r - E r' m, L = E r' P (of
        # each window: _windows)
        previous, forces = forces, corners.T @ expected
        if iterations == ITERATIONS or (previous is not None and _settled(forces, previous)):
            break
        offset = forces - corners.T @ (slope * mean)  # (nc, n_time)
        smoothed, spread = _windows(aug, Bf, Df, P, corners, slope, offset, z, R, x, P0, fs)
        # damped: the undamped iterations alternate between a lock too wide and too narrow
        step = 1.0 if iterations == 0 else DAMPING
        x = x + step * (smoothed - x)
        last = np.reshape(std, (len(std), -1))
        std = last + step * (spread - last)
        iterations += 1
    return x, std


def _settled(forces, previous) -> bool:
    """Whether the expected residual forces moved by less than :data:`TOLERANCE` of their rms
    in an iteration."""
    moved = np.sqrt(np.mean((forces - previous) ** 2))
    return bool(moved < TOLERANCE * np.sqrt(np.mean(forces**2)))


def _windows(aug, Bf, Df, P, corners, slope, offset, z, R, start, P0, fs):
    """One pass of the time-varying smoother over ``z``, window by window: the corner forces
    f = offset + L x with L = corners^T diag(slope) P at each sample."""
    n_time = z.shape[1]
    window, margin = int(round(WINDOW * fs)), int(round(MARGIN * fs))
    states = np.empty_like(start)
    std = np.empty((P.shape[0], n_time))
    for begin in range(0, n_time, window):
        end = min(begin + window, n_time)
        lo, hi = max(begin - margin, 0), min(end + margin, n_time)
        span = slice(lo, hi)
        gain = np.einsum("ji,jt,jk->tik", corners, slope[:, span], P)  # (n_span, nc, n)
        xs, sd = _smooth_span(
            aug, Bf, Df, P, gain, offset[:, span], z[:, span], R, start[:, lo], P0
        )
        states[:, begin:end] = xs[:, begin - lo : end - lo]
        std[:, begin:end] = sd[:, begin - lo : end - lo]
    return states, std


def _smooth_span(aug, Bf, Df, P, gain, offset, z, R, x0, P0):
    """The time-varying filter and smoother over one span of samples."""
    n, nc = Bf.shape
    # each sample's car: x_dot = (A + Bf L_k) x + Bf a_k, held over the sample (zero-order)
    block = np.zeros((gain.shape[0], n + nc, n + nc))
    block[:, :n, :n] = aug.A + Bf @ gain
    block[:, :n, n:] = Bf
    block *= aug.dt
    exponential = linalg.expm(block)
    F = np.ascontiguousarray(exponential[:, :n, :n])
    u = np.einsum("tij,jt->ti", exponential[:, :n, n:], offset)
    H = np.ascontiguousarray(aug.H + Df @ gain)
    measured = np.ascontiguousarray((z - Df @ offset).T)
    xs, var = _rts(F, u, H, measured, R, aug.Q, np.ascontiguousarray(x0), P0, P)
    return xs.T, np.sqrt(np.maximum(var, 0.0)).T


@jit
def _rts(F, u, H, z, R, Q, x0, P0, P):
    """Time-varying Kalman filter and RTS smoother: x[k+1] = F[k] x[k] + u[k] + w,
    z[k] = H[k] x[k] + v; the smoothed states (n_time, n) and the variances of P x."""
    n_time, n = u.shape
    xf = np.empty((n_time, n))
    Pf = np.empty((n_time, n, n))
    Pp = np.empty((n_time, n, n))
    eye = np.eye(n)
    x = x0.copy()
    C = P0.copy()
    for k in range(n_time):
        Hk = H[k]
        HC = Hk @ C
        S = HC @ Hk.T + R
        K = np.linalg.solve(S, HC).T
        x = x + K @ (z[k] - Hk @ x)
        J = eye - K @ Hk
        C = J @ C @ J.T + K @ R @ K.T  # Joseph form: stays symmetric and positive
        xf[k] = x
        Pf[k] = C
        if k < n_time - 1:
            x = F[k] @ x + u[k]
            C = F[k] @ C @ F[k].T + Q
            C = 0.5 * (C + C.T)
            Pp[k] = C
    xs = xf.copy()
    var = np.empty((n_time, P.shape[0]))
    Cs = Pf[n_time - 1].copy()
    for i in range(P.shape[0]):
        var[n_time - 1, i] = P[i] @ Cs @ P[i]
    for k in range(n_time - 2, -1, -1):
        G = np.linalg.solve(Pp[k], F[k] @ Pf[k]).T
        xs[k] = xf[k] + G @ (xs[k + 1] - F[k] @ xf[k] - u[k])
        Cs = Pf[k] + G @ (Cs - Pp[k]) @ G.T
        for i in range(P.shape[0]):
            var[k, i] = P[i] @ Cs @ P[i]
    return xs, var
