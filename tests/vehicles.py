"""Randomised cars shared by the test modules (imported as ``from vehicles import random_car``)."""

import dataclasses

import numpy as np

from roadss.vehicle.characteristics import Linear
from roadss.vehicle.files import vehicle_template


def random_car(seed, friction=None):
    """The paper's full car, each rate and mass within +-25 % (its lengths kept), and with
    ``friction`` [N] given, each axle's damper friction within +-25 % of it (drawn after the
    rest: the same seed gives the same car otherwise)."""
    rng = np.random.default_rng(seed)
    paper = vehicle_template("full")
    values = dict(paper.values)
    for name, value in paper.values.items():
        if isinstance(value, Linear) and value.rate > 0:
            values[name] = Linear(value.rate * rng.uniform(0.75, 1.25))
        elif isinstance(value, float) and name not in ("a1", "a2", "b1", "b2"):
            values[name] = value * rng.uniform(0.75, 1.25)
    if friction is not None:
        for key in ("friction_front", "friction_rear"):
            values[key] = friction * rng.uniform(0.75, 1.25)
    return dataclasses.replace(paper, values=values)
