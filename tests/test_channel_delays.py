"""Channels that arrive late: their delays found by the car's model, and shifted back."""

import dataclasses
import json
import warnings

import numpy as np
import pytest
from vehicles import random_car

from roadss.core.validation import DataWarning
from roadss.filter.channel_delays import SMALLEST, ChannelDelays, channel_delays
from roadss.filter.noise import measurement_covariance
from roadss.filter.steady_state import SteadyStateFilter
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows import pipeline
from roadss.workflows.pipeline import estimate_road

DEFLECTIONS = ("defl_fl", "defl_fr", "defl_rl", "defl_rr")


def _found(drive, car, fs=500.0, speed=20.0):
    obs = observation_set(drive.sensors, "full")
    z = SteadyStateFilter.detrend(np.asarray(obs.signals))
    R = measurement_covariance(z, fs, 1e-3)
    return channel_delays(z, obs.names, fs, speed, car.linear_model(), R)


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize(
    "late",
    [
        {},
        {"defl_rl": 0.004, "defl_rr": 0.004},
        {"defl_fl": 0.002, "defl_rr": 0.012, "defl_fr": 0.03},
    ],
)
def test_the_delays_the_logger_added_are_found(seed, late):
    """The simulator's delays (:mod:`roadss.simulation.sensor_effects`, the second formulation)
    found within 0.3 ms (about four standard deviations) on randomised cars described, and no
    channel called late that is not."""
    car = random_car(seed)
    drive = simulate_drive(
        car, "BCD"[seed - 1], seed, speed=20.0, duration=40.0, fs=500.0, snr_db=20.0,
        effects=SensorEffects(delays=late),
    )  # fmt: skip
    found = _found(drive, car)
    assert found.reference == "body_acc" and found.delays["body_acc"] == 0.0
    for name in DEFLECTIONS:
        assert found.delays[name] == pytest.approx(late.get(name, 0.0), abs=3e-4)
        assert 2e-5 < found.sigmas[name] < 2e-4
    assert set(found.significant) == set(late)
    assert found.applied is False


def test_a_delay_under_the_smallest_is_left():
    car = vehicle_template("full")
    drive = simulate_drive(
        car, "C", 4, speed=15.0, duration=40.0, fs=500.0, snr_db=20.0,
        effects=SensorEffects(delays={"defl_fl": SMALLEST / 3}),
    )  # fmt: skip
    assert _found(drive, car, speed=15.0).significant == ()


def test_the_shift_undoes_a_delay():
    """A channel late by 3.3 samples, shifted back, is the signal itself (a sine: closed form),
    and the channels not significant are left as they are."""
    fs = 200.0
    t = np.arange(2000) / fs
    late = 3.3 / fs
    z = np.vstack([np.sin(2 * np.pi * 2.0 * (t - late)), np.cos(2 * np.pi * 3.0 * t)])
    delays = ChannelDelays("b", {"a": late, "b": 0.0}, {"a": 1e-5, "b": 0.0}, ("a",))
    out = delays.shift(z, fs)
    inner = slice(10, -10)
    truth = np.sin(2 * np.pi * 2.0 * t)
    assert np.linalg.norm(out[0, inner] - truth[inner]) < 1e-3 * np.linalg.norm(truth[inner])
    assert np.array_equal(out[1], z[1])
    assert "a 16 ms late against b" in delays.describe()


def _estimate(drive, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        estimate = estimate_road(drive.sensors, 20.0, **kwargs)
    return estimate, [str(w.message) for w in caught if w.category is DataWarning]


def test_late_rear_channels_shifted_back_give_the_drive_in_step():
    """Rear deflections 4 ms late read as a speed 2 % off by the wheelbase delay (the lag grows
    by v dt); shifted back first, the estimate is the in-step drive's (the second formulation):
    IRI within 0.1 %, no speed correction."""
    car = vehicle_template("full")
    drives = [
        simulate_drive(
            car,
            "C",
            2,
            speed=20.0,
            duration=40.0,
            fs=500.0,
            snr_db=20.0,
            effects=SensorEffects(delays=late),
        )  # fmt: skip
        for late in ({}, {"defl_rl": 0.004, "defl_rr": 0.004})
    ]
    in_step, _ = _estimate(drives[0], vehicle=car)
    shifted, said = _estimate(drives[1], vehicle=car)
    left, _ = _estimate(drives[1], vehicle=car, correct_delays=False)
    assert in_step.channel_delays["applied"] is False
    assert shifted.channel_delays["applied"] is True
    assert sorted(shifted.channel_delays["significant"]) == ["defl_rl", "defl_rr"]
    assert any(w.startswith("channels out of step: defl_rl") for w in said), said
    assert shifted.speed_scale["applied"] is False
    assert left.speed_scale["applied"] is True  # what the delays do to the speed unshifted
    assert left.speed_scale["scale"] < 0.985
    for name in ("road_fl", "road_fr"):
        assert shifted.iri[name] == pytest.approx(in_step.iri[name], rel=1e-3)
    assert "channel_delays" in shifted.summary()


def test_without_the_car_described_nothing_is_estimated():
    drive = simulate_drive(None, "C", 3, speed=20.0, duration=20.0, fs=200.0, snr_db=20.0)
    estimate, _ = _estimate(drive)
    assert estimate.channel_delays is None
    assert "channel_delays" not in estimate.summary()


@pytest.mark.parametrize("correction, applied", [("on", True), ("off", None)])
def test_the_command_s_delay_correction(tmp_path, run_cli, correction, applied):
    drive = tmp_path / "drive"
    made = run_cli(
        "simulate", "--class", "C", "--speed", "20", "--duration", "30", "--snr-db", "20",
        "--delay", "defl_fr=0.01", "--out", str(drive),
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    out = tmp_path / "out"
    res = run_cli(
        "estimate", str(drive / "sensors.csv"), "--speed", "20", "--delay-correction",
        correction, "--out", str(out),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    if applied is None:
        assert "channel_delays" not in summary
    else:
        assert summary["channel_delays"]["significant"] == ["defl_fr"]
        assert summary["channel_delays"]["delays_s"]["defl_fr"] == pytest.approx(0.01, abs=5e-4)
        assert "defl_fr 10 ms late" in res.stderr


def test_delays_read_but_left_as_they_came_are_said_too():
    """The friction search keeps the delays it reads only where the car found explains the
    channels better shifted back (tests/test_friction_search.py); left as they came they are
    still said, as not shifted, and nothing is said when none is significant."""
    late = ChannelDelays(
        "body_acc",
        {"body_acc": 0.0, "defl_fl": 0.0011, "defl_fr": 0.0001},
        {"body_acc": 0.0, "defl_fl": 0.0001, "defl_fr": 0.0001},
        ("defl_fl",),
    )
    for delays, told in (
        (dataclasses.replace(late, applied=True), "shifted back before the estimate"),
        (late, "not shifted back: the car found explains them better as they came"),
    ):
        with pytest.warns(DataWarning, match="channels out of step: defl_fl 1.1 ms late") as w:
            pipeline._warn_delays(delays)
        assert told in str(w[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pipeline._warn_delays(dataclasses.replace(late, significant=()))
        pipeline._warn_delays(None)
