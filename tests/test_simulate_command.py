"""roadss simulate: the user's test-data generator."""

import numpy as np
import pandas as pd
import pytest
from cli_runner import run

from roadss.io.sensors import read_sensor_csv
from roadss.road import RoadProfile
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.characteristics import Bilinear
from roadss.vehicle.files import vehicle_template


def test_simulate_writes_what_estimate_reads(tmp_path):
    car = vehicle_template("full")
    damper = Bilinear(500.0, 1500.0)
    car = type(car)(car.model, {**car.values, "cs_front": damper, "cs_rear": damper})
    car.write(tmp_path / "car.toml")
    out = tmp_path / "drive"
    res = run(
        "simulate",
        "--vehicle",
        str(tmp_path / "car.toml"),
        "--class",
        "D",
        "--seed",
        "4",
        "--speed",
        "12",
        "--duration",
        "10",
        "--fs",
        "250",
        "--snr-db",
        "30",
        "--out",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    sensors = read_sensor_csv(out / "sensors.csv")
    truth = pd.read_csv(out / "truth.csv")
    assert sensors.names == ("body_acc", "defl_fl", "defl_fr", "defl_rl", "defl_rr")
    assert list(truth.columns) == ["time", "road_fl", "road_fr", "road_rl", "road_rr"]
    assert sensors.time.size == truth.shape[0] == 2501
    assert sensors.fs == pytest.approx(250.0)
    np.testing.assert_allclose(truth["time"], sensors.time)
    # the same drive in Python, to the CSV's 10 digits
    drive = simulate_drive(car, "D", 4, speed=12.0, duration=10.0, fs=250.0, snr_db=30.0)
    np.testing.assert_allclose(sensors.signals, drive.sensors.signals, rtol=1e-8, atol=1e-14)
    roads = truth[["road_fl", "road_fr", "road_rl", "road_rr"]].to_numpy().T
    np.testing.assert_allclose(roads, drive.roads, rtol=1e-8, atol=1e-14)
    # the rear wheels read the front's road a wheelbase later
    lag = int(round(car.params().wheelbase / 12.0 * 250.0))
    assert np.corrcoef(roads[0, :-lag], roads[2, lag:])[0, 1] > 0.999


def test_the_record_starts_in_steady_state():
    # Started from rest on a road that is not at zero, the car takes seconds to settle; after
    # the run-up the record must be as if the car had always been driving: the same drive
    # with a longer run-up gives the same sensors (to 1e-3 of their range: the body mode's
    # decay over the extra 3 s, e^(-zeta w 3 s), is far below that).
    profile_rng = np.random.default_rng(3)
    distance = np.arange(0, 400.0, 0.05)
    elevation = np.cumsum(profile_rng.standard_normal(distance.size)) * 2e-4 + 0.05
    track = RoadProfile(distance, elevation)
    a = simulate_drive(tracks=(track, track), speed=10.0, duration=10.0, fs=200.0, settle=3.0)
    b = simulate_drive(tracks=(track, track), speed=10.0, duration=7.0, fs=200.0, settle=6.0)
    n = b.sensors.time.size
    diff = np.abs(a.sensors.signals[:, -n:] - b.sensors.signals)
    assert np.all(diff.max(axis=1) <= 1e-3 * np.ptp(b.sensors.signals, axis=1))


def test_a_measured_profile_drives_both_tracks(tmp_path):
    rng = np.random.default_rng(0)
    x = np.arange(0, 200.0, 0.1)
    z = np.cumsum(rng.standard_normal(x.size)) * 1e-3
    (tmp_path / "road.csv").write_text(
        "distance,elevation\n" + "\n".join(f"{a:.2f},{b:.6g}" for a, b in zip(x, z))
    )
    res = run(
        "simulate",
        "--road",
        str(tmp_path / "road.csv"),
        "--speed",
        "10",
        "--fs",
        "100",
        "--out",
        str(tmp_path / "d"),
    )
    assert res.returncode == 0, res.stderr
    truth = pd.read_csv(tmp_path / "d" / "truth.csv")
    # one column: left and right tracks alike; all the profile after the 30 m run-up and the
    # wheelbase (2.87 m) is used
    np.testing.assert_array_equal(truth["road_fl"], truth["road_fr"])
    assert truth["time"].iloc[-1] == pytest.approx((199.9 - 30.0 - 2.87) / 10.0, abs=0.011)
    written = np.loadtxt(tmp_path / "road.csv", delimiter=",", skiprows=1)
    assert truth["road_rl"].iloc[0] == pytest.approx(written[300, 1], abs=1e-12)


@pytest.mark.parametrize(
    "args, message",
    [
        (("--speed", "0"), "expected a positive number"),
        (("--class", "C", "--road", "x.csv"), "not allowed with argument"),
        (("--road", "missing.csv"), "missing.csv"),
        (("--vehicle", "quarter.toml"), "a quarter car"),
        (("--duration", "1e9"), "simulate shorter drives"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, message):
    vehicle_template("quarter").write(tmp_path / "quarter.toml")
    args = [a.replace("quarter.toml", str(tmp_path / "quarter.toml")) for a in args]
    args = [a.replace("missing.csv", str(tmp_path / "missing.csv")) for a in args]
    res = run("simulate", *args, "--out", str(tmp_path / "out"))
    assert res.returncode == 2, res.stderr
    assert len(res.stderr.splitlines()) == 1 and message in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()
