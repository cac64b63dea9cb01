"""``identify="all"`` frees the car's form where the data contradict the car identified: the
body accelerometer's position, then the dampers' friction (roadss.estimate.kalman)."""

import dataclasses
import types
import warnings

import numpy as np
import pytest
from identify_all import FS, V, estimate_all, scores

from roadss.core.metrics import band_limit, mac
from roadss.core.validation import DataWarning
from roadss.identify.parameters import model_form_steps, scaled_vehicle
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows import pipeline
from roadss.workflows.pipeline import estimate_road

POSITION = ("body_acc_x", "body_acc_y")
FRICTION = ("friction_front", "friction_rear")


def test_the_steps_free_what_nothing_declares():
    channels = ("body_acc", "pitch_acc", "defl_fl")
    assert model_form_steps("full", None, channels) == (POSITION, FRICTION + POSITION)
    car = vehicle_template("full")
    assert model_form_steps("full", car, channels) == (POSITION, FRICTION + POSITION)
    # a friction key written as 0 declares none; a placed accelerometer is not searched
    told = dataclasses.replace(car, values={**car.values, "friction_front": 0.0})
    assert model_form_steps("full", told, channels) == (POSITION, ("friction_rear",) + POSITION)
    placed = told.with_sensors({"body_acc": (0.4, 0.2)})
    assert model_form_steps("full", placed, channels) == (("friction_rear",),)
    rubbing = dataclasses.replace(placed, values={**placed.values, "friction_rear": 60.0})
    assert model_form_steps("full", rubbing, channels) == ()
    # the levers a model has; no body_acc measured, no position
    assert model_form_steps("pitch", None, ("body_acc",))[0] == ("body_acc_x",)
    assert model_form_steps("quarter", None, ("body_acc",)) == (("friction",),)
    assert model_form_steps("full", None, ("defl_fl",)) == (FRICTION,)


def test_a_car_the_data_do_not_contradict_keeps_its_form():
    # no file: the exact likelihood's car and the paper's with the wheelbase read
    # (tests/test_wheelbase_read.py), neither with its form freed
    drive = simulate_drive(None, "C", 3, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    estimate, said = estimate_all(drive)
    assert estimate.model_check["passed"]
    assert "model_form" not in estimate.identified and "wheelbase_read" in estimate.identified
    assert not any("form too" in m for m in said)


@pytest.mark.parametrize("seed", [1, 2])
def test_an_accelerometer_off_the_centre_of_gravity_is_found(seed):
    # 0.4 m ahead and 0.2 m left, not told, the car's file declaring frictionless dampers (no
    # friction to search): identify="all" on the car alone read band MAC 0.986-0.988 and the IRI
    # up to 3.9 % off (docs/real_cars), and the model check failed. The real-car targets for an
    # effect not declared, with --identify all: band MAC >= 0.99 and the IRI within 2 %. The
    # position within 0.05 m (a regression guard: 0.39-0.40 m and 0.20 m measured).
    drive = simulate_drive(
        None,
        "C",
        seed,
        speed=V,
        duration=60.0,
        fs=FS,
        snr_db=20.0,
        effects=SensorEffects((0.4, 0.2)),
    )
    car = vehicle_template("full")
    frictionless = dataclasses.replace(car, values={**car.values, **dict.fromkeys(FRICTION, 0.0)})
    estimate, said = estimate_all(drive, vehicle=frictionless)
    form = estimate.identified["model_form"]
    assert form["kept"] == list(POSITION)
    assert form["tried"][0]["passed"] and estimate.model_check["passed"]
    assert form["findings"] and form["deviance"] > form["tried"][0]["deviance"]
    found = estimate.identified["parameters"]
    assert found["body_acc_x"]["value"] == pytest.approx(0.4, abs=0.05)
    assert found["body_acc_y"]["value"] == pytest.approx(0.2, abs=0.05)
    worst, errors = scores(drive, estimate)
    assert worst >= 0.99 and max(abs(e) for e in errors) <= 2.0
    (line,) = [m for m in said if "form too" in m]
    assert line.startswith("the car identified alone did not explain the data (defl_")
    assert "body_acc_x +0.4" in line


@pytest.mark.slow
def test_undeclared_friction_is_found_on_a_randomised_car():
    # A car drawn within +-25 % of the paper's (masses, springs, dampers, tyres), told by its
    # file except its friction (drawn within 40-160 N per axle), at a drawn speed. The real-car
    # targets for an effect not
    # declared, with --identify all: band MAC >= 0.99 and the IRI within 2 %; the friction within
    # 15 % (as tests/test_friction_search.py: about 0.1 % of IRI per percent). Measured on four
    # such cars: 1-5 %, band MAC 0.9957-0.9959, IRI within 1.3 %. Here the check fails, which
    # frees the form without the probe.
    rng = np.random.default_rng(3002)
    fields = ("ms", "mu_front", "mu_rear", "ks_front", "ks_rear", "cs_front", "cs_rear")
    factors = {n: float(rng.uniform(0.75, 1.25)) for n in fields + ("kt_front", "kt_rear")}
    car = scaled_vehicle(vehicle_template("full"), factors)
    speed = float(rng.uniform(12.0, 25.0))
    friction = {k: float(rng.uniform(40.0, 160.0)) for k in FRICTION}
    rubbing = dataclasses.replace(car, values={**car.values, **friction})
    drive = simulate_drive(rubbing, "C", 2, speed=speed, duration=60.0, fs=FS, snr_db=20.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        estimate = estimate_road(drive.sensors, speed, vehicle=car, identify="all")
    said = [str(w.message) for w in caught if w.category is DataWarning]
    form = estimate.identified["model_form"]
    assert form["findings"] and "probe" not in form
    assert [step["freed"] for step in form["tried"]] == [list(POSITION), list(FRICTION + POSITION)]
    assert form["kept"] == list(FRICTION + POSITION) and estimate.model_check["passed"]
    for key, value in friction.items():
        assert estimate.identified["friction"]["values"][key] == pytest.approx(value, rel=0.15)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = estimate.roads - np.nanmean(estimate.roads, axis=1, keepdims=True)
    road = np.where(np.isfinite(road), road, 0.0)  # under a lifted wheel: no road given
    assert np.min(mac(band_limit(truth, FS, speed), band_limit(road, FS, speed))) >= 0.99
    for k, name in enumerate(("road_fl", "road_fr")):
        assert abs(estimate.iri[name] / iri(truth[k], speed / FS).iri - 1) <= 0.02, name
    (line,) = [m for m in said if "form too" in m]
    assert "friction_front" in line and "friction_rear" in line


def test_a_car_still_unexplained_without_a_file_names_the_speed_among_what_to_check():
    # a --speed a third high (15 m/s driven, 20 given) on a drive without a file: the form
    # freed still leaves the check failed, and the message says what can be wrong
    check = types.SimpleNamespace(findings=("defl_fl: 21 times the power the model allows",))
    found = types.SimpleNamespace()
    estimator = types.SimpleNamespace(
        model_form_={"kept": None}, vehicle=None, model="full", identification_=found
    )
    line = pipeline._misfit_message(check, estimator)
    assert line.startswith("the identified car does not explain the data: defl_fl: 21 times")
    assert "describe the car (--vehicle" in line and "check the speed (--speed)" in line
