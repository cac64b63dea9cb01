"""Time simulation of a car with nonlinear springs and dampers (a vehicle file's car).

The car is its linearised model driven by the road and by the residual suspension forces
(:mod:`roadss.vehicle.residual`). Over each step, road and residuals are taken linear in time
(first-order hold) and the linear part is integrated exactly, by the discretisation of
:func:`~roadss.simulation.linear.simulate`'s fast path. The residuals at the end of a step
depend on the state there, so each step solves n_corners implicit equations by Newton's method
(semi-smooth: the curves are piecewise linear, their slopes are exact).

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

__all__ = ["simulate_nonlinear"]


@jit
def _equations(g, p0, S, knots, forces, counts, below, above):
    """The step's equations G(g) = g - R(p0 + S g) at residual forces g, and their Jacobian."""
    nc, nr = g.size, S.shape[0]
    p = p0 + S @ g
    G = g.copy()
    J = np.eye(nc)
    for j in range(nr):
        v, s = curve(p[j], j, knots, forces, counts, below, above)
        G[j % nc] -= v
        J[j % nc] -= s * S[j]
    return G, J


@jit
def _step(Ad, B0, B1, Bf0, Bf1, P, Pu, u, knots, forces, counts, below, above, X, F, tol):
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
        G, J = _equations(g, p0, S, knots, forces, counts, below, above)
        converged = False
        for _ in range(50):
            dg = np.linalg.solve(J, G)
            # a full step, halved while it does not reduce the equations' error (a steep
            # curve, e.g. a friction ramp, can make the plain iteration cycle across a knot)
            step = 1.0
            for _ in range(30):
                trial = g - step * dg
                G_trial, J_trial = _equations(trial, p0, S, knots, forces, counts, below, above)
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


def simulate_nonlinear(vehicle, t, u, residuals: ResidualForces | None = None):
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

    Returns
    -------
    SimulationResult
        Time, inputs, the linear model's outputs and states, and the residual forces as the
        extra outputs ``residual_force_<corner>`` [N].
    """
    res = residuals if residuals is not None else residual_forces(vehicle)
    model = res.model
    sys = model.statespace()
    t, dt, u = _check_inputs(sys, t, u)
    A, B = model.state_matrices()
    Bf, Df = model.force_matrices()
    Ad, B0, B1 = foh_matrices(A, np.hstack([B, Bf]), dt)
    X = np.zeros((t.size, A.shape[0]))
    F = np.zeros((t.size, Bf.shape[1]))
    m = B.shape[1]
    P, Pu = res.deflection_matrices()
    matrices = (Ad, B0[:, :m], B1[:, :m], B0[:, m:], B1[:, m:], P, Pu, u.T)
    failed = _step(
        *(np.ascontiguousarray(a) for a in matrices),
        res.knots,
        res.forces,
        res.counts,
        res.slope_below,
        res.slope_above,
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
    y = np.vstack([C @ x + D @ u + Df @ f, f])
    force_names = tuple(("residual_force_" + c).rstrip("_") for c in model.corner_names)
    return SimulationResult(
        t, u, y, x, model.input_names, tuple(names) + force_names, model.state_names
    )
