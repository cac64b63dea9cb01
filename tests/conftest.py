"""Shared test fixtures, one BLAS thread per pytest-xdist worker, the slow tests first."""

import dataclasses
import os

import pytest
from cli_runner import run

from roadss.core.threads import one_blas_thread

#: The BLAS limit of a pytest-xdist worker (:func:`pytest_configure`).
BLAS_LIMIT = pytest.StashKey()


def pytest_configure(config):
    """Each pytest-xdist worker runs on one BLAS thread: the workers fill the cores already, and
    a second BLAS thread per worker only contends with the others (docs/develop.rst has the
    figures). One process (``-n 0``) keeps the BLAS libraries' own count."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        config.stash[BLAS_LIMIT] = one_blas_thread()  # held for the session: never lifted


def pytest_collection_modifyitems(config, items):
    """The tests marked ``slow`` first, in their order: pytest-xdist (``--dist loadscope
    --no-loadscope-reorder``, which keeps that order instead of putting the modules with the
    most tests first) hands whole modules to its workers in the order of their first test, so
    that the modules holding the slow tests start at once, side by side, and the rest fill in
    around them, where at the end one worker would finish a slow module alone."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture
def run_cli():
    """A function (*args) -> CommandResult: the ``roadss`` command run with args in this
    process (:func:`cli_runner.run`), its output captured as text."""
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


@pytest.fixture
def sectioned_tracks():
    """A function (seed, length, dx, section, classes) -> (left, right) RoadProfile: two tracks
    whose ISO class changes every ``section`` metres, drawn from ``classes`` (the fleet
    simulator's roads: the level blends between sections' centres)."""
    import numpy as np

    from roadss.road import class_gd_n0
    from roadss.road.iso8608 import RoadProfile, generate_spectral

    def tracks(seed, length=2600.0, dx=0.02, section=200.0, classes="BCDE"):
        rng = np.random.default_rng(seed)
        x = np.arange(0.0, length, dx)
        drawn = [classes[k] for k in rng.integers(len(classes), size=int(length // section) + 1)]
        level = np.log(np.sqrt([class_gd_n0(c) for c in drawn]))
        factor = np.exp(np.interp(x, (np.arange(len(drawn)) + 0.5) * section, level))
        scale = factor / np.sqrt(class_gd_n0("C"))
        out = []
        for k in range(2):
            base = generate_spectral(class_gd_n0("C"), length, dx, random_state=10 * seed + k)
            out.append(RoadProfile(x, base.elevation[: x.size] * scale))
        return tuple(out)

    return tracks
