"""``identify="all"`` without a vehicle file: the paper's car standing in, fitted again with the
wheelbase its roads' lag reads (the Whittle likelihood, the deflections' gains with it), and
kept only where the model contradicts its innovations less than the exact likelihood's car."""

import dataclasses
import json
import warnings

import numpy as np
import pytest

from roadss.cli import main
from roadss.core.validation import DataWarning
from roadss.identify.parameters import free_parameters
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.characteristics import Linear
from roadss.vehicle.files import read_vehicle, vehicle_template
from roadss.workflows.pipeline import estimate_road

FS = 500.0
GAINS = {"defl_fl": 1.03, "defl_fr": 0.98, "defl_rl": 1.01, "defl_rr": 0.97}
LENGTHS = ("a1", "a2", "b1", "b2")


def _estimate(sensors, speed, identify="all"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        return estimate_road(sensors, speed, identify=identify)


def _other_car(seed):
    """The paper's car with each rate and mass within +-25 % and each length within +-10 %
    (drawn as examples/studies/wheelbase_speed.py draws them)."""
    rng = np.random.default_rng(seed)
    paper = vehicle_template("full")
    values = dict(paper.values)
    for name, value in paper.values.items():
        spread = 0.10 if name in LENGTHS else 0.25
        if isinstance(value, Linear) and value.rate > 0:
            values[name] = Linear(value.rate * rng.uniform(1 - spread, 1 + spread))
        elif isinstance(value, float):
            values[name] = value * rng.uniform(1 - spread, 1 + spread)
    return dataclasses.replace(paper, values=values), rng


@pytest.fixture(scope="module")
def gains_drive():
    """The paper's car with deflection gains off by +3, -2, +1 and -3 %, class C at 20 m/s."""
    return simulate_drive(
        vehicle_template("full"), "C", 1, speed=20.0, duration=60.0, fs=FS, snr_db=20.0,
        effects=SensorEffects(gains=GAINS),
    )  # fmt: skip


@pytest.fixture(scope="module")
def gains_estimate(gains_drive):
    """``identify="all"`` on it, without a vehicle file."""
    return _estimate(gains_drive.sensors, 20.0)


def test_the_gains_of_a_car_without_a_file_are_read_with_the_wheelbase(gains_drive, gains_estimate):
    """The paper's car with deflection gains off by +3, -2, +1 and -3 %, no file: the exact
    likelihood cannot read them (its wheel roads are independent) and read the front left
    track's IRI +2.2 ... +3.4 % (docs/real_cars); the wheelbase read, the Whittle likelihood
    reads them as with the car's file (tests/test_channel_gains.py: within 0.5 % of the true
    ones over their geometric mean) and the IRI meets the real-car target for an effect not
    declared, within 2 %. The wheelbase within 0.3 % of the car's (the smallest speed scale
    corrected, roadss.filter.wheelbase_scale.SMALLEST); the model contradicts it less than the
    exact likelihood's car (half as much, measured)."""
    est = gains_estimate
    read = est.identified["wheelbase_read"]
    assert read["kept"] == "whittle" and est.identified["likelihood"] == "whittle"
    assert read["deviance"]["whittle"] < read["deviance"]["exact"]
    paper = vehicle_template("full").params().wheelbase
    assert read["wheelbase"] == pytest.approx(paper, rel=3e-3)
    found = est.identified["parameters"]
    mean = np.prod(list(GAINS.values())) ** 0.25
    for name, gain in GAINS.items():
        assert found[f"gain_{name}"]["value"] == pytest.approx(gain / mean, rel=5e-3)
    truth = gains_drive.roads - gains_drive.roads.mean(axis=1, keepdims=True)
    for i, name in enumerate(("road_fl", "road_fr")):
        assert abs(est.iri[name] / iri(truth[i], 20.0 / FS).iri - 1) <= 0.02


def test_roadss_identify_without_a_file_writes_the_car_estimate_all_finds(
    gains_drive, gains_estimate, tmp_path, capsys
):
    """``roadss identify`` without --vehicle (``--free all``) identifies the car as ``roadss
    estimate --identify all`` does, wheelbase read included: its file holds that wheelbase and
    the gains found, its JSON the read, and ``roadss estimate --vehicle`` with the file reads
    the IRI that ``--identify all`` read (the same car two ways: within 0.1 %, the CSV's
    rounding of the channels)."""
    gains_drive.write(tmp_path / "drive")
    sensors, car = str(tmp_path / "drive" / "sensors.csv"), tmp_path / "car.toml"
    assert main(["identify", sensors, "--speed", "20", "--out", str(car)]) == 0
    assert "wheelbase read from the drive" in capsys.readouterr().out
    report = json.loads(car.with_suffix(".json").read_text())
    assert report["wheelbase_read"]["kept"] == "whittle"
    expected = gains_estimate.identified["wheelbase_read"]["wheelbase"]
    assert report["wheelbase_read"]["wheelbase"] == pytest.approx(expected, rel=1e-3)
    written = read_vehicle(car)
    assert written.params().wheelbase == pytest.approx(report["wheelbase_read"]["wheelbase"])
    found = gains_estimate.identified["parameters"]
    for name in GAINS:
        assert written.gains[name] == pytest.approx(found[f"gain_{name}"]["value"], rel=1e-3)
    out = tmp_path / "estimate"
    args = ["estimate", sensors, "--speed", "20", "--vehicle", str(car), "--out", str(out)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    for name, value in summary["iri_per_road"].items():
        assert value == pytest.approx(gains_estimate.iri[name], rel=1e-3)


@pytest.mark.slow
def test_a_car_the_paper_s_cannot_stand_in_for_keeps_the_exact_likelihood():
    """A car whose lengths are not the paper's (a2 and the tracks within 10 %): the paper's car
    with the wheelbase read still has the paper's geometry, and its Whittle fit the model
    contradicts more (on one of the cars of examples/studies/wheelbase_speed.py it read the IRI
    42 % high); the exact likelihood's car is kept, and the estimate is the one it gives alone
    (the second formulation: the same parameters named, without "all"'s steps)."""
    car, rng = _other_car(105)
    speed = float(np.round(rng.uniform(5.0, 30.0), 1))
    drive = simulate_drive(
        car, "A", 6, speed=speed, duration=60.0, fs=FS, snr_db=20.0,
        effects=SensorEffects(speed_scale=1.0),
    )  # fmt: skip
    est = _estimate(drive.sensors, None)
    read = est.identified["wheelbase_read"]
    assert read["kept"] == "exact" and est.identified["likelihood"] == "exact"
    assert read["deviance"]["whittle"] > read["deviance"]["exact"]
    assert "model_form" not in est.identified
    alone = _estimate(drive.sensors, None, identify=free_parameters("full", "all"))
    assert "wheelbase_read" not in alone.identified
    np.testing.assert_allclose(
        est.roads, alone.roads, rtol=0, atol=1e-12 * np.abs(alone.roads).max()
    )
