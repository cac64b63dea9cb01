"""``identify="all"`` on a car the data do not contradict, none of whose friction is declared:
one friction tried beside the car alone (the probe, roadss.estimate.kalman.PROBE_FRICTION)."""

import dataclasses

import pytest
from identify_all import FS, V, estimate_all, scores

from roadss.estimate.kalman import PROBE_FRICTION
from roadss.identify.parameters import free_parameters
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

FRICTION = ("friction_front", "friction_rear")


@pytest.mark.slow
def test_friction_the_check_lets_pass_is_found_by_the_probe():
    # 60 N in every damper, told nothing and no file, seed 2: the car alone passes the model
    # check with its dampers bent and reads the IRI 10-11 % high (docs/real_cars); the friction
    # of PROBE_FRICTION explains the data better, so the form is freed. Required: the IRI error
    # at most half the car alone's (a second formulation: the same names without "all"'s
    # steps); the 2 % is not met here (+2.8 ... +3.3 % measured with the search).
    car = vehicle_template("full")
    rubbing = dataclasses.replace(car, values={**car.values, **dict.fromkeys(FRICTION, 60.0)})
    drive = simulate_drive(rubbing, "C", 2, speed=V, duration=60.0, fs=FS, snr_db=20.0)
    estimate, said = estimate_all(drive)
    form = estimate.identified["model_form"]
    assert form["probe"]["friction"] == PROBE_FRICTION
    assert form["probe"]["deviance"] < form["deviance"] and not form["findings"]
    assert FRICTION[0] in form["kept"]
    # no file: the exact likelihood's car (kept: the paper's car with the wheelbase read,
    # tests/test_wheelbase_read.py, explained this drive 0.3 % less well) frees no channel's
    # gain, its wheel roads being independent
    assert estimate.identified["wheelbase_read"]["kept"] == "exact"
    assert not any(n.startswith("gain_") for n in estimate.identified["parameters"])
    alone = estimate_road(drive.sensors, V, identify=free_parameters("full", "all"))
    assert alone.model_check["passed"] and "model_form" not in alone.identified
    _, errors = scores(drive, estimate)
    _, before = scores(drive, alone)
    assert max(map(abs, errors)) <= 0.5 * max(map(abs, before))
    (line,) = [m for m in said if "form too" in m]
    assert line.startswith("the car identified alone explained the data less well than with 40 N")
