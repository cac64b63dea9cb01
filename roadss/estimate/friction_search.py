"""Damper friction from the drive: the value whose estimate the innovations contradict least.

A linear likelihood cannot identify Coulomb friction: linearised, friction is damping
(:func:`~roadss.vehicle.characteristics.friction_damping`), the same for every amplitude of one
drive, and the damper's own rate takes it up. What the damping cannot mimic is the lock: at
each reversal of a damper's rate its force jumps by twice the friction, and the smoother's
residual-force passes (:mod:`roadss.filter.road_smoother`) put that jump back in the
measurements only when the friction is right. Too little or too much leaves power in the
innovations at the body modes and the wheel hop that the model does not allow, which
:attr:`~roadss.filter.model_check.ModelCheck.deviance` measures.

So the friction is found by a search over its value, each candidate's car identified (what
else is free) and the road estimated, and the innovations' deviance compared: first one
value for every damper named, on a coarse grid (:data:`GRID`; the deviance is not convex on
rough roads, where the lock is rare) refined by Brent's bounded method between the grid
point of least deviance and its neighbours; then, with two dampers or more named, each alone
from there. Measured in :doc:`/own_vehicle` (Damper friction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

__all__ = ["GRID", "TOLERANCE", "FrictionSearch", "search_friction"]

#: Coarse grid of one friction value for every damper [N]: passenger cars' dampers rub with
#: 50-200 N, struts under side load up to 400 N.
GRID = (0.0, 20.0, 40.0, 70.0, 100.0, 150.0, 200.0, 300.0, 400.0)
#: Friction resolution of the refinement [N].
TOLERANCE = 2.0


@dataclass(frozen=True)
class FrictionSearch:
    """What :func:`search_friction` found.

    Attributes
    ----------
    values : dict
        The friction [N] per key (``friction_front``, ...).
    deviance : float
        The innovations' deviance at ``values``.
    evaluations : list of (dict, float)
        Every candidate tried and its deviance, in order.
    """

    values: dict
    deviance: float
    evaluations: list

    def summary(self) -> dict:
        """The search as JSON-ready data.

        Returns
        -------
        dict
            ``values`` [N] per key, ``deviance`` and the number of ``evaluations``.
        """
        return {
            "values": {k: round(v, 1) for k, v in self.values.items()},
            "deviance": float(self.deviance),
            "evaluations": len(self.evaluations),
        }


def _minimise(cost, grid, tolerance):
    """The argument in ``grid``'s span of least ``cost``: the grid's best, refined between
    its neighbours."""
    values = [cost(x) for x in grid]
    k = int(np.argmin(values))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    found = optimize.minimize_scalar(
        cost, bounds=(lo, hi), method="bounded", options={"xatol": tolerance}
    )
    return (found.x, found.fun) if found.fun < values[k] else (grid[k], values[k])


def search_friction(cost, keys, grid=GRID, tolerance: float = TOLERANCE) -> FrictionSearch:
    """The friction of the dampers ``keys`` that minimises ``cost``.

    Parameters
    ----------
    cost : callable
        ``cost({key: friction [N]}) -> float``: the innovations' deviance of the drive's
        estimate with that friction (the rest of the car as identified with it).
    keys : sequence of str
        The friction keys searched (``friction_front``, ``friction_rear``, ...).
    grid : sequence of float
        Coarse grid [N] of the common value, ascending from 0.
    tolerance : float
        Resolution [N] of each refinement.

    Returns
    -------
    FrictionSearch
        The values, their deviance and every evaluation.
    """
    keys = tuple(keys)
    if not keys:
        raise ValueError("keys: expected one friction key or more, got none")
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size < 3 or grid[0] < 0 or np.any(np.diff(grid) <= 0):
        raise ValueError(f"grid: expected 3 or more ascending values >= 0 [N], got {grid!r}")
    seen, evaluations = {}, []

    def deviance(values):
        key = tuple(round(float(values[k]), 3) for k in keys)
        if key not in seen:
            seen[key] = float(cost(dict(zip(keys, key))))
            evaluations.append((dict(zip(keys, key)), seen[key]))
        return seen[key]

    common, best = _minimise(lambda x: deviance(dict.fromkeys(keys, x)), grid, tolerance)
    values = dict.fromkeys(keys, round(float(common), 3))
    if len(keys) > 1:
        for k in keys:  # each damper alone, the others held
            around = np.linspace(0.0, 2.0 * values[k] + grid[1], 5)
            x, d = _minimise(lambda x, k=k: deviance({**values, k: x}), around, tolerance)
            if d < best:
                values[k], best = round(float(x), 3), d
    return FrictionSearch(values, best, evaluations)
