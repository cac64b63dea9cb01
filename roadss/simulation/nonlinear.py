"""Time simulation of a car with nonlinear springs and dampers (a vehicle file's car).

The car is its linearised model driven by the road and by the residual suspension forces
(:mod:`roadss.vehicle.residual`). Over each step, road and residuals are taken linear in time
(first-order hold) and the linear part is integrated exactly, by the discretisation of
:func:`~roadss.simulation.linear.simulate`'s fast path. The residuals at the end of a step
depend on the state there, so each step solves n_corners implicit equations by Newton's method
(semi-smooth: the curves are piecewise linear, their slopes are exact). With ``lift_off``, the
tyres are unilateral (:mod:`roadss.vehicle.tyre_contact`): their residuals are n_corners more
curves of the same kind, functions of the linear tyre forces, and the step solves for both.

Accuracy: a linear car has no residual and its result is the fast path's (which agrees with
``control.forced_response`` to rounding, measured in :doc:`/own_vehicle`). Otherwise the hold
of the residuals makes the scheme second order in the step h. A kink of a curve (a bilinear
damper at zero rate, a knee of a table) inside a step makes the hold's error O(h) over that one
step: an O(h^2) contribution per kink crossed, and a drive crosses a number of kinks per second
that does not grow as h shrinks, so the order stays 2 without locating the kinks (the tests
measure it).
"""

from __future__ import annotations

import numpy as np

from roadss.core.compiled import jit
from roadss.simulation.linear import SimulationResult, _check_inputs, foh_matrices
from roadss.vehicle.curve_kernel import curve
from roadss.vehicle.residual import ResidualForces, residual_forces
from roadss.vehicle.tyre_contact import contact_matrices, static_loads

__all__ = ["simulate_nonlinear"]


@jit
def _equations(g, p0, S, knots, forces, counts, below, above, target):
    """The step's equations G(g) = g - R(p0 + S g) at residual forces g, and their Jacobian;
    curve j adds to force ``target[j]``."""
    nc, nr = g.size, S.shape[0]
    p = p0 + S @ g
    G = g.copy()
    J = np.eye(nc)
    for j in range(nr):
        v, s = curve(p[j], j, knots, forces, counts, below, above)
        G[target[j]] -= v
        J[target[j]] -= s * S[j]
    return G, J


@jit
def _step(Ad, B0, B1, Bf0, Bf1, P, Pu, u, knots, forces, counts, below, above, target, X, F, tol):
    """The time loop in place on X and F; returns the number of steps whose Newton iteration
    did not converge.

    x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1] + Bf0 f[k] + Bf1 f[k+1], f[k+1] = R(P x[k+1] + Pu u[k+1])
    """
    N = u.shape[0]
    S = P @ Bf1  # how the residuals at the step's end move the deflections and rates
    failed = 0
    for k in range(N - 1):
        c = Ad @ X[k] + B0 @ u[k] + B1 @ u[k + 1] + Bf0 @ F[k]
        p0 = P @ c + Pu @ u[k + 1]
        g = F[k].copy()
        G, J = _equations(g, p0, S, knots, forces, counts, below, above, target)
        converged = False
        for _ in range(50):
            dg = np.linalg.solve(J, G)
            # a full step, halved while it does not reduce the equations' error (a steep
            # curve, e.g. a friction ramp, can make the plain iteration cycle across a knot)
            step = 1.0
            for _ in range(30):
                trial = g - step * dg
                G_trial, J_trial = _equations(
                    trial, p0, S, knots, forces, counts, below, above, target
                )
                if np.max(np.abs(G_trial)) < np.max(np.abs(G)) or step * np.max(np.abs(dg)) <= (
                    tol * (1.0 + np.max(np.abs(trial)))
                ):
                    break
                step *= 0.5
            g, G, J = trial, G_trial, J_trial
            if step * np.max(np.abs(dg)) <= tol * (1.0 + np.max(np.abs(g))):
                converged = True
                break
        if not converged:
            failed += 1
        F[k + 1] = g
        X[k + 1] = c + Bf1 @ g
    return failed


def _contact_curves(loads, bilateral):
    """The unilateral tyres' residual curves r(p) = max(0, -W - p) of the dynamic tyre force p
    [N]: one knot at -W, slope -1 below and 0 above; a bilateral tyre's curve is zero."""
    knots = -loads[:, None]
    below = np.where(bilateral, 0.0, -1.0)
    return knots, np.zeros_like(knots), np.ones(loads.size, dtype=np.int64), below


def simulate_nonlinear(vehicle, t, u, residuals: ResidualForces | None = None, lift_off=False):
    """Response of a car with nonlinear springs and dampers to road inputs, from rest.

    Parameters
    ----------
    vehicle : Vehicle
        The car (:func:`roadss.vehicle.files.read_vehicle`), linear or not.
    t : array_like, shape (n_time,)
        Uniform time grid [s].
    u : array_like, shape (n_corners, n_time)
        Road elevations [m] under the corners, in the model's input order, linear between
        samples.
    residuals : ResidualForces, optional
        The car's residual forces (default :func:`roadss.vehicle.residual.residual_forces`).
    lift_off : bool
        Unilateral tyres (:mod:`roadss.vehicle.tyre_contact`): a tyre's force never pulls,
        and a wheel whose linear tyre would pull leaves the road. False: linear tyres.

    Returns
    -------
    SimulationResult
        Time, inputs, the linear model's outputs and states, and the residual forces as the
        extra outputs ``residual_force_<corner>`` [N]; with ``lift_off``, also each tyre's
        force on its wheel, ``tyre_force_<corner>`` [N] (static load included, >= 0).
    """
    res = residuals if residuals is not None else residual_forces(vehicle)
    model = res.model
    sys = model.statespace()
    t, dt, u = _check_inputs(sys, t, u)
    A, B = model.state_matrices()
    Bf, Df = model.force_matrices()
    P, Pu = res.deflection_matrices()
    nc = len(model.corners)
    curves = [res.knots, res.forces, res.counts, res.slope_below, res.slope_above]
    target = np.arange(2 * nc) % nc
    if lift_off:
        loads = static_loads(model)
        Br, Dr, Pt, Ptu, bilateral = contact_matrices(model)
        knots, forces, counts, below = _contact_curves(loads, bilateral)
        width = max(curves[0].shape[1], 1)
        curves = [
            np.vstack([curves[0], np.repeat(knots, width, axis=1)]),
            np.vstack([curves[1], np.repeat(forces, width, axis=1)]),
            np.concatenate([curves[2], counts]),
            np.concatenate([curves[3], below]),
            np.concatenate([curves[4], np.zeros(nc)]),
        ]
        Bf, Df = np.hstack([Bf, Br]), np.hstack([Df, Dr])
        P, Pu = np.vstack([P, Pt]), np.vstack([Pu, Ptu])
        target = np.concatenate([target, nc + np.arange(nc)])
    Ad, B0, B1 = foh_matrices(A, np.hstack([B, Bf]), dt)
    X = np.zeros((t.size, A.shape[0]))
    F = np.zeros((t.size, Bf.shape[1]))
    if lift_off:  # at rest the suspension's residuals are zero, a tyre's need not be
        start = np.maximum(0.0, -loads - Ptu @ u[:, 0])
        F[0, nc:] = np.where(below < 0, start, 0.0)
    m = B.shape[1]
    matrices = (Ad, B0[:, :m], B1[:, :m], B0[:, m:], B1[:, m:], P, Pu, u.T)
    failed = _step(
        *(np.ascontiguousarray(a) for a in matrices),
        *(np.ascontiguousarray(c) for c in curves),
        target,
        X,
        F,
        1e-12,
    )
    if failed:
        raise RuntimeError(
            f"the nonlinear step did not converge at {failed} of {t.size - 1} steps: the "
            f"characteristics are too stiff for dt = {dt:g} s; simulate at a higher rate"
        )
    names, C, D = model.output_matrices()
    x, f = X.T, F.T
    y = np.vstack([C @ x + D @ u + Df @ f, f[:nc]])
    force_names = tuple(("residual_force_" + c).rstrip("_") for c in model.corner_names)
    if lift_off:
        # W + p + r, which is max(0, W + p) at each step's solution: written so, the force of a
        # wheel in the air is exactly zero
        tyre = loads[:, None] + Pt @ x + Ptu @ u
        tyre = np.where(bilateral[:, None], tyre, np.maximum(tyre, 0.0))
        y = np.vstack([y, tyre])
        force_names += tuple(("tyre_force_" + c).rstrip("_") for c in model.corner_names)
    return SimulationResult(
        t, u, y, x, model.input_names, tuple(names) + force_names, model.state_names
    )
