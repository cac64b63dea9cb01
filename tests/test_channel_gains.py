"""A channel's gain (a calibration off), identified with the car described, and read back."""

import dataclasses
import warnings

import numpy as np
import pytest
from cli_runner import run

from roadss.core.validation import DataWarning
from roadss.estimate.sensor_checks import undo_gains
from roadss.identify import identify_vehicle
from roadss.identify.parameters import (
    deflection_gains,
    free_parameters,
    gains,
    parameter_values,
    relative_gains,
)
from roadss.io.sensors import observation_set
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import read_vehicle, vehicle_from_toml, vehicle_template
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


def test_a_gain_beside_the_car_needs_another_and_a_measured_channel():
    with pytest.raises(ValueError, match="relative to the other gains named.*name two gains"):
        free_parameters("full", "payload,gain_defl_fl")
    with pytest.raises(ValueError, match="name two gains"):
        free_parameters("full", ["payload", "ks_front", "gain_defl_fl"])
    assert not relative_gains(("gain_defl_fl", "body_acc_x"))  # the car held: the gain itself
    assert relative_gains(("payload", "gain_defl_fl", "gain_defl_fr"))
    # relative: the factors' product is 1, whatever the coordinates' common part
    values = parameter_values(("payload", "gain_defl_fl", "gain_defl_fr"), [0.1, 0.3, 0.1, 9.0])
    assert values["gain_defl_fl"] * values["gain_defl_fr"] == pytest.approx(1.0, rel=1e-12)
    assert values["gain_defl_fl"] == pytest.approx(np.exp(0.1), rel=1e-12)
    assert values["payload"] == pytest.approx(np.exp(0.1), rel=1e-12)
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


@pytest.mark.parametrize("seed", [1, 2])
def test_gains_relative_to_each_other_beside_the_payload(seed):
    """The four deflections' gains freed with the payload, their product held at 1 (a gain
    common to them is the payload's twin): found within 0.5 % of the true gains over their
    geometric mean (0.9975; within 0.22 % measured), the payload within 1 % of that mean's
    share (1; 0.9988-0.9989 measured) and the front tracks' IRI within 1 % (the real-car target
    for what is declared; -0.12 ... -0.36 % measured, where the gains left give +1.4 / -2.1 %).
    Through the rear wheels that follow the front ones: the Whittle likelihood of a car
    described."""
    drive = _drive(seed, GAINS)
    car = vehicle_template("full")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        est = estimate_road(drive.sensors, 20.0, vehicle=car, identify="payload," + FREE)
    assert est.identified["likelihood"] == "whittle"
    found = est.identified["parameters"]
    mean = np.prod(list(GAINS.values())) ** 0.25
    for name, gain in GAINS.items():
        assert found[f"gain_{name}"]["value"] == pytest.approx(gain / mean, rel=5e-3)
    assert np.prod([found[f"gain_{n}"]["value"] for n in GAINS]) == pytest.approx(1.0, 1e-9)
    assert found["payload"]["value"] == pytest.approx(1.0, abs=0.01)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    for i, name in enumerate(("road_fl", "road_fr")):
        assert abs(est.iri[name] / iri(truth[i], 20.0 / 500.0).iri - 1) < 0.01


def test_all_names_the_deflections_gains_that_nothing_declares():
    channels = ("body_acc", "defl_fl", "defl_fr", "defl_rl", "defl_rr")
    assert deflection_gains("all", channels) == "all," + FREE
    assert deflection_gains("all,body_acc_x", channels, {"defl_fl": 1.02}) == (
        "all,body_acc_x,gain_defl_fr,gain_defl_rl,gain_defl_rr"
    )
    assert deflection_gains("all", channels, {"defl_fl": 1.0, "defl_fr": 1.0, "defl_rl": 1.0}) == (
        "all"  # one gain left: relative to nothing
    )
    assert deflection_gains("payload", channels) == "payload"
    assert deflection_gains("all,gain_defl_fl", channels) == "all," + FREE


@pytest.mark.parametrize("seed", [1, 2])
def test_all_on_a_described_car_reads_the_gains(seed):
    """``identify="all"`` given the car's file frees the deflections' gains relative to each
    other, beside every mass, spring, damper and tyre: the real-car target for an effect not
    declared, the front tracks' IRI within 2 % (-2.4 % with the gains left: docs/real_cars), and
    the gains within 0.5 % of the true ones over their geometric mean, as beside the payload
    alone (above; up to 0.3 % measured). Without a file (the exact likelihood, whose wheel roads
    are independent) they are not freed: tests/test_model_form.py."""
    drive = _drive(seed, GAINS)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        est = estimate_road(drive.sensors, 20.0, vehicle=vehicle_template("full"), identify="all")
    assert est.identified["likelihood"] == "whittle" and est.model_check["passed"]
    found = est.identified["parameters"]
    mean = np.prod(list(GAINS.values())) ** 0.25
    for name, gain in GAINS.items():
        assert found[f"gain_{name}"]["value"] == pytest.approx(gain / mean, rel=5e-3)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    for i, name in enumerate(("road_fl", "road_fr")):
        assert abs(est.iri[name] / iri(truth[i], 20.0 / 500.0).iri - 1) <= 0.02


def test_a_vehicle_files_gains_read_back_and_bad_ones_are_refused(tmp_path):
    car = dataclasses.replace(vehicle_template("full"), gains=dict(GAINS))
    again = read_vehicle(car.write(tmp_path / "car.toml"))
    assert again.gains == GAINS and again.values == car.values
    text = (tmp_path / "car.toml").read_text()
    for bad, message in (
        ("defl_xx = 1.02", "'defl_xx' is not a sensor channel"),
        ("defl_fl = 0", "a gain is a calibration.s factor within 0.5-2"),
        ("defl_fl = 3", "a percentage is not a factor"),
        ("defl_fll = 1.02", "did you mean .defl_fl."),
        ("defl_fl = true", "is a bool; a gain is a number"),
        ('defl_fl = "1.02"', "is a str; a gain is a number"),
    ):
        broken = text.split("[gains]")[0] + f"[gains]\n{bad}\n"
        with pytest.raises(ValueError, match=message):
            vehicle_from_toml(broken)


def test_a_cars_known_gains_give_the_road_of_right_sensors():
    """The file's [gains] undone before the estimate: the gained drive's roads are those of the
    same drive read by right sensors. The simulator applies the gains before the noise, whose
    level follows each channel's power, so the data divided by their gains are the right
    sensors' to rounding; the roads then agree to the tolerances of the fit's own searches
    (the road level's, the channels' delays: 5e-9 of the norm measured, 1e-6 allowed), where the
    gains left in move them by over a thousandth."""
    car = dataclasses.replace(vehicle_template("full"), gains=dict(GAINS))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        plain = vehicle_template("full")
        right = estimate_road(_drive(4, {}).sensors, 20.0, vehicle=plain, identify="none")
        off = _drive(4, GAINS).sensors
        told = estimate_road(off, 20.0, vehicle=car, identify="none")
        left = estimate_road(off, 20.0, vehicle=plain, identify="none")
    scale = np.linalg.norm(right.roads)
    assert np.linalg.norm(told.roads - right.roads) <= 1e-6 * scale
    assert np.linalg.norm(left.roads - right.roads) >= 1e-3 * scale
    assert told.summary()["sensor_gains"] == GAINS and "sensor_gains" not in right.summary()


def test_identified_gains_go_to_the_written_file_composed_with_the_priors(tmp_path):
    """A prior file that knows defl_fl's gain as 1.01 on data read by it: the 1.03 gain then
    found on top (of 1.0403 / 1.01) is written as their product, 1.0403."""
    true = {"defl_fl": 1.0403}
    drive = _drive(5, true)
    prior = dataclasses.replace(vehicle_template("full"), gains={"defl_fl": 1.01})
    sensors = undo_gains(drive.sensors, prior.gains)
    found = identify_vehicle(
        observation_set(sensors, "full"), 20.0, prior, free="gain_defl_fl", likelihood="whittle"
    )
    written = read_vehicle(found.write(tmp_path / "found.toml")[0])
    assert written.gains["defl_fl"] == pytest.approx(1.01 * found.gains["defl_fl"], rel=1e-12)
    assert written.gains["defl_fl"] == pytest.approx(1.0403, abs=0.006)  # as found above


def test_identify_says_when_the_identified_car_does_not_explain_the_drive(tmp_path):
    """A drive at 15 m/s identified as if at 20 m/s: the gain comes out wrong (0.94 for 1.03
    measured) and the identified car's innovations say so on stderr; at the right speed the gain
    is found and nothing is said."""
    car = vehicle_template("full").write(tmp_path / "car.toml")
    drive = tmp_path / "drive"
    common = ["--vehicle", str(car), "--duration", "30", "--snr-db", "20", "--seed", "1"]
    _cli("simulate", *common, "--speed", "15", "--gain", "defl_fl=1.03", "--out", str(drive))
    for speed, warned in (("20", True), ("15", False)):
        out = tmp_path / f"found_{speed}.toml"
        res = _cli(
            "identify", str(drive / "sensors.csv"), "--speed", speed, "--vehicle", str(car),
            "--free", "gain_defl_fl", "--out", str(out),
        )  # fmt: skip
        assert ("does not explain the data" in res.stderr) == warned, res.stderr
    found = read_vehicle(tmp_path / "found_15.toml").gains["defl_fl"]
    assert found == pytest.approx(1.03, abs=0.01)  # the identification's 0.2-0.5 %, doubled


def _cli(*args):
    res = run(*args)
    assert res.returncode == 0, res.stderr
    return res


def test_identify_all_given_the_cars_file_reads_the_gains_as_estimate_does(tmp_path):
    """``roadss identify --free all --vehicle car.toml`` frees the deflections' gains relative
    to each other, as ``roadss estimate --identify all`` does on a described car (above): the
    written file's [gains] within 0.5 % of the true ones over their geometric mean (the
    threshold above). With ``--likelihood exact`` (independent wheel roads) none is freed."""
    car = vehicle_template("full").write(tmp_path / "car.toml")
    drive = tmp_path / "drive"
    common = ["--vehicle", str(car), "--duration", "40", "--snr-db", "20", "--seed", "1"]
    offsets = [arg for name, gain in GAINS.items() for arg in ("--gain", f"{name}={gain}")]
    _cli("simulate", *common, "--speed", "20", *offsets, "--out", str(drive))
    out = tmp_path / "found.toml"
    res = _cli(
        "identify", str(drive / "sensors.csv"), "--speed", "20", "--vehicle", str(car),
        "--free", "all", "--out", str(out),
    )  # fmt: skip
    assert "does not explain the data" not in res.stderr, res.stderr
    found = read_vehicle(out).gains
    assert set(found) == set(GAINS)
    mean = np.prod(list(GAINS.values())) ** 0.25
    for name, gain in GAINS.items():
        assert found[name] == pytest.approx(gain / mean, rel=5e-3)
    exact = tmp_path / "exact.toml"
    _cli(
        "identify", str(drive / "sensors.csv"), "--speed", "20", "--vehicle", str(car),
        "--free", "all", "--likelihood", "exact", "--out", str(exact),
    )  # fmt: skip
    assert read_vehicle(exact).gains == {}
