"""The tyre's contact with the road: static wheel loads and a tyre force that never pulls.

A linear tyre's force on its wheel is the static load W plus kt (road - wheel): below the
road it pushes harder, above it it would pull, which a real tyre cannot. A unilateral tyre's
force is max(0, W + kt (road - wheel)): the wheel leaves the road (lifts off) when the dynamic
force would fall below -W. Written on the linear model, the unilateral tyre is the linear one
driven by an effective road that never lies deeper than the wheel less the tyre's static
compression W / kt: the road plus r / kt, with the residual r = max(0, -W - kt (road - wheel))
[N] (zero while the wheel is on the road). So the residual enters the state space as a road
input does, divided by kt (:func:`contact_matrices`), and the same piecewise-linear curves as
the suspension's residuals describe it (a knot at -W, slope -1 below, 0 above).

The static loads are those of the car at rest on a flat road (:func:`static_loads`): the
model's stiffness matrix solved for its weight, so that a full car's four loads follow from its
springs as well as from its geometry (four supports under three body coordinates). A tyre with
damping (``ct > 0``) keeps a bilateral contact: its force depends on the road's rate, which an
effective road would change; the paper's car and a file's default have none.
"""

from __future__ import annotations

import numpy as np

from roadss.vehicle.models import VehicleModel

__all__ = ["GRAVITY", "contact_matrices", "static_loads"]

#: Standard gravity [m/s^2].
GRAVITY = 9.80665


def static_loads(model: VehicleModel) -> np.ndarray:
    """The tyres' static loads [N] of a car at rest on a flat road.

    The static deflections solve K q = -g m (the weight of the body at its centre of gravity,
    and of each wheel), and a tyre's load is kt times its compression. Their sum is the car's
    weight (the model's total mass times :data:`GRAVITY`).

    Parameters
    ----------
    model : VehicleModel
        The linear model.

    Returns
    -------
    ndarray, shape (n_corners,)
        W per corner [N], in the model's corner order; > 0 for a car that stands on its wheels.
    """
    nb = len(model.body_dofs)
    weight = np.zeros(model.n_dof)
    weight[0] = model.body_inertia[0]  # the heave coordinate's mass: the body's
    weight[nb:] = [c.mu for c in model.corners]
    q = np.linalg.solve(model.stiffness_matrix, -GRAVITY * weight)
    kt = np.array([c.kt for c in model.corners])
    return -kt * q[nb:]


def contact_matrices(model: VehicleModel):
    """How the unilateral tyres' residual forces enter the car, and what they are a function of.

    Parameters
    ----------
    model : VehicleModel
        The linear model.

    Returns
    -------
    B_r : ndarray, shape (2 n_dof, n_corners)
        State input matrix of the residual forces [per N] (the road input's over kt).
    D_r : ndarray, shape (n_outputs, n_corners)
        Their feedthrough to the outputs of
        :meth:`~roadss.vehicle.models.VehicleModel.output_matrices` (an output
        ``tyre_defl_<c>`` then reads the wheel less the effective road).
    P : ndarray, shape (n_corners, 2 n_dof)
        The linear tyres' dynamic forces kt (road - wheel) [N] from the states ...
    P_u : ndarray, shape (n_corners, n_corners)
        ... and from the road elevations.
    bilateral : ndarray of bool, shape (n_corners,)
        The corners whose tyres damp (``ct > 0``): their contact stays bilateral.
    """
    _, B = model.state_matrices()
    _, _, D = model.output_matrices()
    kt = np.array([c.kt for c in model.corners])
    nb, n = len(model.body_dofs), model.n_dof
    P = np.zeros((len(model.corners), 2 * n))
    P[np.arange(len(kt)), nb + np.arange(len(kt))] = -kt
    bilateral = np.array([c.ct > 0 for c in model.corners])
    return B / kt, D / kt, P, np.diag(kt), bilateral
