"""Shared test fixtures."""

import dataclasses

import pytest


@pytest.fixture
def random_full_car():
    """A function (rng, low, high) -> FullCarParams: every parameter of the paper's car but the
    tyre damping times a factor drawn uniformly from [low, high]."""
    from roadss.vehicle.params import FullCarParams

    def draw(rng, low, high):
        base = FullCarParams()
        return dataclasses.replace(
            base,
            **{
                f.name: getattr(base, f.name) * rng.uniform(low, high)
                for f in dataclasses.fields(base)
                if not f.name.startswith("ct")
            },
        )

    return draw
