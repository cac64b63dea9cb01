"""Shared test fixtures."""

import dataclasses
import subprocess
import sys

import pytest


@pytest.fixture
def run_cli():
    """A function (*args) -> CompletedProcess: ``python -m roadss.cli`` run with args, its
    output captured as text."""

    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "roadss.cli", *args], capture_output=True, text=True
        )

    return run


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
