"""A channel's gain (a calibration off), identified with the car described, and read back."""

import warnings

import numpy as np
import pytest

from roadss.core.validation import DataWarning
from roadss.identify import identify_vehicle
from roadss.identify.parameters import free_parameters, gains
from roadss.io.sensors import observation_set
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

GAINS = {"defl_fl": 1.03, "defl_fr": 0.98, "defl_rl": 1.01, "defl_rr": 0.97}
FREE = ",".join(f"gain_{name}" for name in GAINS)


def _drive(seed, effects_gains):
    return simulate_drive(
        vehicle_template("full"), "C", seed, speed=20.0, duration=40.0, fs=500.0, snr_db=20.0,
        effects=SensorEffects(gains=effects_gains),
    )  # fmt: skip


def test_the_gains_among_factors():
    assert gains({"payload": 1.1, "gain_defl_fl": 1.02, "gain_body_acc": 0.5}) == {
        "defl_fl": 1.02,
        "body_acc": 0.5,
    }


@pytest.mark.parametrize("likelihood", ["whittle", "exact"])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_gains_the_simulator_set_are_found(seed, likelihood):
    """The simulator's gains (:mod:`roadss.simulation.sensor_effects`) found within 0.6 % with
    the car held at its own values (a regression guard on the measured 0.2-0.5 %: the two
    likelihoods differ by their wheel-road models, docs/real_cars.rst)."""
    drive = _drive(seed, GAINS)
    found = identify_vehicle(
        observation_set(drive.sensors, "full"), 20.0, vehicle_template("full"), free=FREE,
        likelihood=likelihood,
    )  # fmt: skip
    assert set(found.gains) == set(GAINS)
    for name, gain in GAINS.items():
        assert found.gains[name] == pytest.approx(gain, abs=0.006)
    assert found.vehicle.values == vehicle_template("full").values


def test_a_gain_needs_the_car_held_and_a_measured_channel():
    with pytest.raises(ValueError, match="with the car held, not with payload"):
        free_parameters("full", "payload,gain_defl_fl")
    with pytest.raises(ValueError, match="with the car held, not with payload, ks_front"):
        free_parameters("full", ["payload", "ks_front", "gain_defl_fl"])
    drive = _drive(3, {})
    with pytest.raises(ValueError, match="gain_pitch_rate names no measured channel"):
        identify_vehicle(observation_set(drive.sensors, "full"), 20.0, free="gain_pitch_rate")


def test_the_road_of_a_car_whose_gains_are_off():
    """Deflection gains up to 3 % off cost the front tracks' IRI 1-2.5 %; identified with the
    car described and read back, the IRI is the drive's with right gains (the second
    formulation) within 0.3 %."""
    car = vehicle_template("full")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        right = estimate_road(_drive(2, {}).sensors, 20.0, vehicle=car)
        off = _drive(2, GAINS)
        left = estimate_road(off.sensors, 20.0, vehicle=car)
        read = estimate_road(off.sensors, 20.0, vehicle=car, identify=FREE)
    truth = off.roads - off.roads.mean(axis=1, keepdims=True)
    true_iri = [iri(truth[i], 20.0 / 500.0).iri for i in (0, 1)]
    for i, name in enumerate(("road_fl", "road_fr")):
        assert read.iri[name] == pytest.approx(right.iri[name], rel=3e-3)
        assert abs(read.iri[name] / true_iri[i] - 1) < 0.01
    assert max(abs(left.iri[n] / right.iri[n] - 1) for n in ("road_fl", "road_fr")) > 0.01
    found = read.identified["parameters"]
    assert np.isclose(found["gain_defl_fl"]["value"], 1.03, atol=0.006)
