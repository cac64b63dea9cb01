"""A nonlinear car as its linearised model plus residual suspension forces.

Corner i's suspension force is f_s(d) + f_d(v), with d its deflection [m] and v the deflection
rate [m/s]. The linearised model (:meth:`roadss.vehicle.files.Vehicle.params`) carries
k d + c v; the rest, the residual f_s(d) - k d + f_d(v) - c v [N], acts between body corner and
wheel as the suspension does (:meth:`roadss.vehicle.models.VehicleModel.force_matrices`). The
linear model driven by the road and by the residuals is the nonlinear car, exactly; the
residuals follow from d and v alone. Every characteristic is piecewise linear (a linear one has
no knot), so the residual is too. A damper's Coulomb friction
(:func:`~roadss.vehicle.characteristics.friction_force`, a ramp between -v_e and v_e) is part of
its curve: the curve's knots are the characteristic's and the ramp's, and the linear rate it
completes holds the friction's equivalent damping (:meth:`roadss.vehicle.files.Vehicle.params`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from roadss.vehicle.characteristics import FRICTION_VELOCITY, friction_force
from roadss.vehicle.curve_kernel import evaluate
from roadss.vehicle.models import VehicleModel

__all__ = ["ResidualForces", "residual_forces", "corner_keys"]

_SIDES = {"fl": "front", "fr": "front", "rl": "rear", "rr": "rear"}


def corner_keys(model: VehicleModel) -> tuple:
    """The spring and damper keys of each corner, e.g. ``("ks_front", "cs_front")`` for ``fl``.

    Parameters
    ----------
    model : VehicleModel
        The model.

    Returns
    -------
    tuple of (str, str)
        One (spring key, damper key) per corner, in the model's corner order.
    """
    keys = []
    for corner in model.corners:
        side = _SIDES.get(corner.name, corner.name)
        suffix = f"_{side}" if side else ""
        keys.append((f"ks{suffix}", f"cs{suffix}"))
    return tuple(keys)


@dataclass(frozen=True)
class ResidualForces:
    """Residual suspension forces of a car on its linearised model, as piecewise-linear curves.

    Rows 0 .. n_corners - 1 are the springs' residuals (functions of the deflection), rows
    n_corners .. 2 n_corners - 1 the dampers' (functions of the deflection rate).

    Attributes
    ----------
    model : VehicleModel
        The linear model the residuals complete.
    knots : ndarray, shape (2 n_corners, n_knots)
        Knots [m or m/s] of each curve, padded by repeating the last one.
    forces : ndarray, shape (2 n_corners, n_knots)
        Residual force [N] at the knots.
    counts : ndarray of int, shape (2 n_corners,)
        Number of knots of each curve.
    slope_below, slope_above : ndarray, shape (2 n_corners,)
        Residual slope [N/m or N s/m] below the first and above the last knot.
    """

    model: VehicleModel
    knots: np.ndarray
    forces: np.ndarray
    counts: np.ndarray
    slope_below: np.ndarray
    slope_above: np.ndarray

    @property
    def linear(self) -> bool:
        """Whether every residual is zero (a linear car)."""
        return not (np.any(self.forces) or np.any(self.slope_below) or np.any(self.slope_above))

    def deflection_matrices(self) -> tuple:
        """(P, P_u) with [d; v] = P x + P_u u for the model's states x and road elevations u.

        Returns
        -------
        P : ndarray, shape (2 n_corners, 2 n_dof)
            Deflections, then deflection rates, from the states.
        P_u : ndarray, shape (2 n_corners, n_corners)
            Their part from the road (the rates' with tyre damping; zero otherwise).
        """
        D = self.model._corner_vectors()
        R_x, R_u = self.model.rate_matrices()
        P = np.vstack([np.hstack([D, np.zeros_like(D)]), D @ R_x])
        return P, np.vstack([np.zeros((D.shape[0], R_u.shape[1])), D @ R_u])

    def at(self, deflection, rate, std=None) -> np.ndarray:
        """Residual force [N] per corner, spring and damper summed.

        Parameters
        ----------
        deflection, rate : array_like, shape (n_corners, n_time)
            Suspension deflections [m] and their rates [m/s].
        std : array_like, shape (2 n_corners,) or (2 n_corners, n_time), optional
            Standard deviations of the deflections and rates when they are Gaussian estimates
            (constant, or per sample): the expected residual is returned (statistical
            linearisation). A curve's kink is then felt over a few standard deviations, not at
            one point.

        Returns
        -------
        ndarray, shape (n_corners, n_time)
            The residual forces.
        """
        p = np.vstack([np.asarray(deflection, dtype=float), np.asarray(rate, dtype=float)])
        nc = len(self.model.corners)
        if std is not None:
            values = self.statistical_linearisation(p, std)[0]
            return values[:nc] + values[nc:]

        values = np.empty_like(p)
        evaluate(
            p, self.knots, self.forces, self.counts, self.slope_below, self.slope_above, values
        )
        return values[:nc] + values[nc:]

    def statistical_linearisation(self, mean, std) -> tuple:
        """Each curve's expected residual and expected slope for Gaussian arguments.

        With X ~ N(m, s^2) and the curve r(x) = r(k_0) + s_below (x - k_0) plus a ramp
        (x - k_i)+ per knot with the slope's change c_i: E r(X) sums
        c_i E (X - k_i)+ = c_i (s phi(z_i) + (m - k_i) Phi(z_i)), z_i = (m - k_i) / s, and the
        slope E r'(X) = s_below + sum c_i Phi(z_i), which is also d E r(X) / dm (Stein's lemma):
        the linearisation r(x) ~ E r(X) + E r'(X) (x - m) that fits r best in the mean square
        over the Gaussian. A friction's ramp, a few mm/s wide, is felt over the rate's standard
        deviation: its slope is the lock's damping where the rate is surely within the ramp,
        and zero where it is surely beyond.

        Parameters
        ----------
        mean : array_like, shape (2 n_corners, n_time)
            Deflections [m] (rows 0 .. n_corners - 1) and deflection rates [m/s] (the rest).
        std : array_like, shape (2 n_corners,) or (2 n_corners, n_time)
            Their standard deviations (0: the curve itself, without expectation).

        Returns
        -------
        expected : ndarray, shape (2 n_corners, n_time)
            E r(X) [N] per curve (springs' rows, then dampers').
        slope : ndarray, shape (2 n_corners, n_time)
            E r'(X) [N/m for springs, N s/m for dampers].
        """
        mean = np.asarray(mean, dtype=float)
        std = np.broadcast_to(np.asarray(std, dtype=float).reshape(mean.shape[0], -1), mean.shape)
        expected, slope = np.empty_like(mean), np.empty_like(mean)
        for j, (m, s) in enumerate(zip(mean, std)):
            n = self.counts[j]
            knots, forces = self.knots[j, :n], self.forces[j, :n]
            slopes = np.concatenate(
                [[self.slope_below[j]], np.diff(forces) / np.diff(knots), [self.slope_above[j]]]
            )
            expected[j] = forces[0] + slopes[0] * (m - knots[0])
            slope[j] = slopes[0]
            spread = s > 0
            safe = np.where(spread, s, 1.0)
            for k, change in zip(knots, np.diff(slopes)):
                if change == 0.0:
                    continue
                z = (m - k) / safe
                below = np.where(spread, ndtr(z), (m > k).astype(float))
                ramp = np.where(
                    spread,
                    safe * np.exp(-0.5 * z * z) / np.sqrt(2 * np.pi) + (m - k) * ndtr(z),
                    np.maximum(m - k, 0.0),
                )
                expected[j] += change * ramp
                slope[j] += change * below
        return expected, slope


def residual_forces(vehicle, model: VehicleModel | None = None) -> ResidualForces:
    """The residual forces of ``vehicle`` on a linear model of it.

    Parameters
    ----------
    vehicle : Vehicle
        The car (:func:`roadss.vehicle.files.read_vehicle`).
    model : VehicleModel, optional
        The linear model whose spring and damper rates the residuals complete; default the
        linearised car. (Another, e.g. with a different sprung mass, keeps the residuals right
        as long as its rates are the linearised car's.)

    Returns
    -------
    ResidualForces
        The residuals.
    """
    if model is None:
        model = vehicle.linear_model()
    curves = []  # (knots, residual forces, slope below, slope above)
    for kind in ("spring", "damper"):
        for corner, keys in zip(model.corners, corner_keys(model)):
            rate = corner.ks if kind == "spring" else corner.cs
            characteristic = vehicle.values[keys[0] if kind == "spring" else keys[1]]
            knots, forces, below, above = characteristic.piecewise()
            x, f = np.asarray(knots), np.asarray(forces)
            friction = vehicle.friction(keys[1]) if kind == "damper" else 0.0
            if friction > 0:  # the ramp's knots joined to the characteristic's
                x = np.union1d(x, [-FRICTION_VELOCITY, FRICTION_VELOCITY])
                f = characteristic.force_at(x) + friction_force(friction, x)
            curves.append((x, f - rate * x, below - rate, above - rate))
    width = max(c[0].size for c in curves)
    knots = np.array([np.pad(c[0], (0, width - c[0].size), mode="edge") for c in curves])
    forces = np.array([np.pad(c[1], (0, width - c[1].size), mode="edge") for c in curves])
    return ResidualForces(
        model,
        knots,
        forces,
        np.array([c[0].size for c in curves]),
        np.array([c[2] for c in curves], dtype=float),
        np.array([c[3] for c in curves], dtype=float),
    )
