"""The speed's scale by the wheelbase delay: on roads with a known lag, and in the estimate."""

import dataclasses
import json
import warnings

import numpy as np
import pytest
from cli_runner import run as run_in_process
from scipy import signal
from vehicles import random_car

from roadss.core.validation import DataWarning
from roadss.filter.preview import PREVIEW_TRACKS
from roadss.filter.road_smoother import RoadSmoother
from roadss.filter.wheelbase_scale import MAX_LIFTED, SMALLEST, wheelbase_scale
from roadss.identify import identify_vehicle
from roadss.identify.parameters import free_parameters
from roadss.io.sensors import SensorData, observation_set
from roadss.road.distance import STANDSTILL
from roadss.road.excitation import paper_excitation
from roadss.road.iso8608 import class_gd_n0
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle import full_car
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

NAMES = ("road_fl", "road_fr", "road_rl", "road_rr")
TRACKS = PREVIEW_TRACKS["full"]
WHEELBASE = 2.7
FS = 200.0


def _track(rng, length, step=0.01):
    """A rough track on a fine grid [m]: white noise integrated once (a -2 slope, as ISO 8608)
    and low-passed at 0.4 m wavelength."""
    x = np.arange(0.0, length, step)
    sos = signal.butter(4, 1 / 0.4, fs=1 / step, output="sos")
    z = signal.sosfiltfilt(sos, np.cumsum(rng.standard_normal(x.size)) * step)
    return x, z - np.polyval(np.polyfit(x, z, 1), x)


def _roads(rng, true_speed, noise=0.0):
    """Four wheels' roads on two tracks sampled at FS along a drive at ``true_speed`` (per
    sample): the rear wheels exactly a wheelbase behind; independent noise of ``noise`` times
    each road's rms added."""
    distance = np.concatenate([[0.0], np.cumsum(0.5 * (true_speed[1:] + true_speed[:-1]) / FS)])
    roads = []
    for _ in range(2):
        x, z = _track(rng, distance[-1] + WHEELBASE + 5.0)
        front = np.interp(distance + WHEELBASE, x, z)
        rear = np.interp(distance, x, z)
        roads.append((front, rear))
    out = np.array([roads[0][0], roads[1][0], roads[0][1], roads[1][1]])
    return out + noise * out.std(axis=1, keepdims=True) * rng.standard_normal(out.shape)


@pytest.mark.parametrize("reading", [1.0, 1.025, 0.97, 1.4, 0.7])
@pytest.mark.parametrize("varying", [False, True])
def test_the_scale_of_a_known_lag(reading, varying):
    """The roads' lag is the wheelbase exactly: a speed read ``reading`` times too high gives
    the scale 1 / reading (the closed form), to its standard deviation; also a speed so far
    off that the phase at the wheelbase wraps (0.7, 1.4: the start from the correlation's
    peak)."""
    rng = np.random.default_rng(3)
    t = np.arange(int(60 * FS)) / FS
    true = 15.0 + (5.0 * np.sin(2 * np.pi * t / 40.0) if varying else 0.0 * t)
    roads = _roads(rng, true, noise=0.05)
    found = wheelbase_scale(roads, NAMES, FS, reading * true, WHEELBASE, TRACKS)
    assert abs(found.scale - 1 / reading) < 5 * found.sigma + 1e-4
    assert found.sigma < 1e-3 * found.scale
    assert found.significant == (reading != 1.0)
    assert found.applied is False
    travelled = np.sum(true) / FS  # [m]
    assert found.metres == pytest.approx(reading * travelled, rel=0.02)


def test_a_constant_speed_is_a_number_or_an_array():
    rng = np.random.default_rng(4)
    roads = _roads(rng, np.full(int(40 * FS), 12.0), noise=0.2)
    one = wheelbase_scale(roads, NAMES, FS, 12.0 * 1.02, WHEELBASE, TRACKS)
    many = wheelbase_scale(
        roads, NAMES, FS, np.full(roads.shape[1], 12.0 * 1.02), WHEELBASE, TRACKS
    )
    assert one == many


def test_the_standard_deviation_follows_the_scatter():
    """Over seeds, the scale's errors scatter as its standard deviation says (the phase
    variance (1 - g^2) / (2 K g^2) of the cross-spectrum; a factor 2 either way)."""
    z = []
    for seed in range(16):
        rng = np.random.default_rng(100 + seed)
        roads = _roads(rng, np.full(int(60 * FS), 10.0), noise=0.3)
        found = wheelbase_scale(roads, NAMES, FS, 10.0, WHEELBASE, TRACKS)
        z.append((found.scale - 1.0) / found.sigma)
    assert 0.5 < np.std(z) < 2.0
    assert abs(np.mean(z)) < 3 * 2.0 / np.sqrt(len(z))


def test_a_drive_too_short_to_read_gives_none():
    rng = np.random.default_rng(5)
    roads = _roads(rng, np.full(int(10 * FS), 10.0))  # 100 m: under four 64 m segments
    assert wheelbase_scale(roads, NAMES, FS, 10.0, WHEELBASE, TRACKS) is None


def test_a_small_error_is_not_significant():
    rng = np.random.default_rng(6)
    roads = _roads(rng, np.full(int(60 * FS), 15.0))
    found = wheelbase_scale(roads, NAMES, FS, 15.0 * (1 + SMALLEST / 2), WHEELBASE, TRACKS)
    assert abs(found.scale * (1 + SMALLEST / 2) - 1) < 1e-3
    assert not found.significant


def _estimate(drive, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        estimate = estimate_road(drive.sensors, **kwargs)
    return estimate, [str(w.message) for w in caught if w.category is DataWarning]


@pytest.fixture(scope="module")
def drives():
    """The paper's car on class C at 20 m/s, its speed channel right and 2 % high."""
    return {
        reading: simulate_drive(
            road_class="C",
            seed=2,
            speed=20.0,
            fs=500.0,
            duration=40.0,
            snr_db=20.0,
            effects=SensorEffects(speed_scale=reading),
        )
        for reading in (1.0, 1.02)
    }


def test_a_described_car_s_speed_is_corrected(drives, tmp_path):
    """With the car described, a speed channel 2 % high is found and corrected: the estimate's
    IRI and distance are those of the same drive with the right speed channel (the second
    formulation), within the scale's error."""
    car = vehicle_template("full")
    right, right_warnings = _estimate(drives[1.0], vehicle=car)
    high, high_warnings = _estimate(drives[1.02], vehicle=car)
    assert right.speed_scale["applied"] is False
    assert abs(right.speed_scale["scale"] - 1) < SMALLEST
    assert not any("wheelbase delay" in w for w in right_warnings)
    assert high.speed_scale["applied"] is True
    assert high.speed_scale["scale"] == pytest.approx(1 / 1.02, abs=5e-4)
    assert any("against the wheelbase delay" in w for w in high_warnings)
    for name in ("road_fl", "road_fr"):
        assert high.iri[name] == pytest.approx(right.iri[name], rel=2e-3)
    assert high.distance[-1] == pytest.approx(right.distance[-1], rel=5e-4)
    assert high.speed == pytest.approx(20.0, rel=5e-4)
    high.write(tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["speed_scale"]["applied"] is True


def test_the_whole_car_is_identified_at_the_speed_the_delay_reads(drives):
    """A speed channel 2 % high, the car described, ``identify="all"``: the speed's scale is
    read before the identification, whose Whittle likelihood ties the rear roads to the front
    ones by wheelbase / speed. The IRI within 2 % of the true road's (the real-car target for an
    effect not declared, with --identify all; +0.2 ... +0.6 % measured on 60 s drives at 1.5 %,
    where the identification at the channel's speed read +1.7 ... +2.3 %), the scale reported
    as one."""
    drive = drives[1.02]
    found, _ = _estimate(drive, vehicle=vehicle_template("full"), identify="all")
    assert found.identified["likelihood"] == "whittle"
    assert found.speed_scale["applied"] is True
    assert found.speed_scale["scale"] == pytest.approx(1 / 1.02, abs=5e-4)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    dx = 20.0 / 500.0
    for k, name in enumerate(("road_fl", "road_fr")):
        assert abs(found.iri[name] / iri(truth[k], dx).iri - 1) < 0.02, name


def test_the_speed_is_read_alike_without_the_preview(drives):
    # the read of the speed before an identification skips the preview: the smoother's states,
    # which the scale is read from, do not depend on it (the same scale to rounding)
    drive = drives[1.02]
    obs = observation_set(drive.sensors, "full")
    smoother = RoadSmoother("full", correct_speed=True)
    record = smoother.record(obs, drive.sensors.speed, 1e-4)  # the channel 2 % high
    car, gd = vehicle_template("full"), class_gd_n0("C")
    both = [
        smoother.smooth(record, car, gd, True, summaries=False, preview_roads=p).speed_scale
        for p in (True, False)
    ]
    assert both[0].applied and both[1].applied
    assert both[1].scale == pytest.approx(both[0].scale, rel=1e-9)
    assert both[1].sigma == pytest.approx(both[0].sigma, rel=1e-9)


def test_the_paper_s_car_standing_in_only_measures(drives):
    """Without the car described the lag is read but not applied (the stand-in's roads put
    the lag percents off: docs/real_cars.rst), and nothing is said where a passenger car's
    wheelbase explains it (2.87 m / 0.98 = 2.93 m)."""
    estimate, said = _estimate(drives[1.02])
    assert estimate.speed_scale["applied"] is False
    assert estimate.speed == pytest.approx(20.4)
    assert not any("wheelbase delay" in w for w in said)


@pytest.mark.parametrize("given", [20.0, 11.0])
def test_a_speed_no_car_explains_is_said_with_the_paper_s_car_standing_in(given):
    """A drive at 15 m/s estimated at 20 or 11 m/s without the car: the lag says the wheelbase
    is 2.87 m x 20 / 15 = 3.83 m (or 2.10 m at 11), which no passenger car has; the estimate
    must say that the speed is likely off, by the ratio (the second formulation: 15 / given)."""
    drive = simulate_drive(road_class="C", seed=4, speed=15.0, fs=500.0, duration=40.0,
                           snr_db=20.0)  # fmt: skip
    estimate, said = _estimate(drive, speed=given)
    assert estimate.speed_scale["applied"] is False
    assert estimate.speed_scale["scale"] == pytest.approx(15.0 / given, rel=0.01)
    (warning,) = [w for w in said if "standing in" in w]
    assert "the speed is likely off" in warning and "--vehicle" in warning
    assert f"x{15.0 / given:.2f}" in warning and f"15 m/s, not {given:g}" in warning


@pytest.mark.parametrize("seed, stretch", [(1, 0.85), (2, 1.1)])
def test_another_car_s_wheelbase_is_not_taken_for_a_wrong_speed(seed, stretch):
    """Cars of other lengths (wheelbase 2.44 and 3.16 m, rates and masses within +-25 %) at
    the right speed, the paper's car standing in: the lag reads their wheelbase, which a
    passenger car may have, so no speed warning (false alarms on right speeds)."""
    car = random_car(seed)
    lengths = {k: car.values[k] * stretch for k in ("a1", "a2")}
    car = dataclasses.replace(car, values={**car.values, **lengths})
    drive = simulate_drive(car, "C", seed, speed=20.0, fs=500.0, duration=40.0, snr_db=20.0)
    estimate, said = _estimate(drive, speed=20.0)
    assert estimate.speed_scale["significant"] is True  # the stand-in's wheelbase is not theirs
    assert not any("wheelbase delay" in w for w in said), said


def test_a_described_car_s_speed_left_uncorrected_is_said(drives):
    """The car described, the correction switched off: a significant scale is a warning."""
    estimate, said = _estimate(drives[1.02], vehicle=vehicle_template("full"), correct_speed=False)
    assert estimate.speed_scale["applied"] is False and estimate.speed_scale["significant"]
    assert any("not corrected (the correction is off)" in w for w in said), said


@pytest.mark.parametrize("correction, applied", [("auto", False), ("on", True), ("off", False)])
def test_the_command_s_speed_correction(tmp_path, run_cli, correction, applied):
    """``roadss estimate --speed-correction``: the paper's car drives with a speed column 2 %
    high; told nothing about the car, auto only measures; on corrects (the car is the paper's
    here, so rightly); off leaves it."""
    drive = tmp_path / "drive"
    made = run_cli(
        "simulate", "--class", "C", "--speed", "20", "--duration", "30", "--snr-db", "20",
        "--speed-scale", "1.02", "--out", str(drive),
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    out = tmp_path / "out"
    res = run_cli(
        "estimate", str(drive / "sensors.csv"), "--speed-correction", correction,
        "--out", str(out),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["speed_scale"]["applied"] is applied
    assert summary["speed_scale"]["scale"] == pytest.approx(1 / 1.02, abs=1e-3)
    assert ("wheelbase delay" in res.stderr) is applied
    assert summary["speed"] == pytest.approx(20.0 if applied else 20.4, rel=1e-3)


def test_a_drive_whose_wheels_leave_the_road_is_not_read():
    """Under a lifted wheel the road is invented (class E at 30 m/s with tyres that never pull:
    the lag read 1-5 % short when read anyway), so beyond MAX_LIFTED of a drive nothing is
    read, and the estimate's speed is left as given; the lift-off warning says that the speed
    went unchecked."""
    rng = np.random.default_rng(7)
    roads = _roads(rng, np.full(int(40 * FS), 15.0))
    lifted = np.zeros(roads.shape, dtype=bool)
    lifted[2, : int(MAX_LIFTED * roads.shape[1]) + 2] = True
    assert wheelbase_scale(roads, NAMES, FS, 15.0, WHEELBASE, TRACKS, lifted) is None
    lifted[2, 3:] = False
    assert wheelbase_scale(roads, NAMES, FS, 15.0, WHEELBASE, TRACKS, lifted) is not None
    car = vehicle_template("full")
    drive = simulate_drive(car, "E", 1, speed=30.0, duration=30.0, fs=500.0, lift_off=True)
    estimate, said = _estimate(drive, speed=30.0, vehicle=car, identify="none")
    assert estimate.speed_scale is None
    assert max(v["fraction"] for v in estimate.lift_off.values()) > MAX_LIFTED
    (lifted,) = [w for w in said if w.startswith("wheels off the road")]
    assert "nor is the speed checked by the wheelbase delay" in lifted


def test_a_stop_and_go_drive_s_speed_is_corrected_between_its_stops():
    """120 s at 0-22 m/s, standing still twice (the preview solved stretch by stretch between
    the stops): a speed column 2 % high is read as 1 / 1.02 and the estimate is the right
    speed's, its distance and band MAC (the second formulation)."""
    fs = 200.0
    t = np.arange(int(120 * fs) + 1) / fs
    v = np.maximum(10.0 + 12.0 * np.cos(4 * np.pi * t / 120), 0.0)
    exc = paper_excitation("C", speed=np.maximum(v, STANDSTILL), fs=fs, random_state=3)
    result = simulate(full_car(), exc.time, exc.inputs)
    noisy = SensorData.from_simulation(result, speed=np.maximum(v, STANDSTILL)).with_noise(20, 4)
    estimates = []
    for reading in (1.0, 1.02):
        sensors = dataclasses.replace(noisy, speed=np.maximum(reading * v, STANDSTILL))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DataWarning)
            estimates.append(estimate_road(sensors, vehicle=vehicle_template("full")))
    right, high = estimates
    assert right.speed_scale["applied"] is False
    assert high.speed_scale["applied"] is True
    assert high.speed_scale["scale"] == pytest.approx(1 / 1.02, abs=5e-4)
    assert high.distance[-1] == pytest.approx(right.distance[-1], rel=5e-4)
    moving = v >= 8.0
    for a, b in zip(right.roads[:, moving], high.roads[:, moving]):
        assert np.linalg.norm(a - b) < 0.02 * np.linalg.norm(a)


def test_the_whittle_likelihood_reads_the_speed_s_scale(drives):
    """``speed_scale`` free in the Whittle likelihood, beside every mass, spring, damper and
    tyre: the rear wheels meet the front wheels' road L / (scale x speed) later, so the scale
    of a channel 2 % high is read as 1 / 1.02, within 0.3 % (a wheelbase's usual tolerance,
    :data:`SMALLEST`) and three of its standard errors; the exact likelihood, whose wheel roads
    are independent, refuses it."""
    obs = observation_set(drives[1.02].sensors, "full")
    speed, car = drives[1.02].sensors.speed, vehicle_template("full")
    free = free_parameters("full", "all") + ("speed_scale",)
    found = identify_vehicle(obs, speed, car, free=free, likelihood="whittle")
    (scale,) = [p for p in found.parameters if p.name == "speed_scale"]
    assert scale.prior == 1.0 and found.factors["speed_scale"] == scale.value
    assert scale.value == pytest.approx(1 / 1.02, rel=SMALLEST)
    assert abs(scale.value - 1 / 1.02) <= 3 * scale.standard_error
    with pytest.raises(ValueError, match="speed_scale is read by the Whittle likelihood only"):
        identify_vehicle(obs, speed, car, free=("payload", "speed_scale"), likelihood="exact")


def test_the_identify_command_reads_the_speed_s_scale(tmp_path):
    """``roadss identify --free payload,speed_scale`` with the car's file reads a speed channel
    2 % high as 1 / 1.02 (within 0.3 %: :data:`SMALLEST`), in its JSON; without a file (the
    exact likelihood) it is refused in one line and writes nothing."""
    drive = simulate_drive(
        road_class="C", seed=4, speed=20.0, fs=250.0, duration=30.0, snr_db=20.0,
        effects=SensorEffects(speed_scale=1.02),
    )  # fmt: skip
    drive.write(tmp_path / "drive")
    vehicle_template("full").write(tmp_path / "car.toml")
    sensors, out = str(tmp_path / "drive" / "sensors.csv"), tmp_path / "found.toml"
    free = ("--free", "payload,speed_scale", "--out", str(out))
    res = run_in_process("identify", sensors, "--vehicle", str(tmp_path / "car.toml"), *free)
    assert res.returncode == 0, res.stderr
    found = json.loads(out.with_suffix(".json").read_text())["parameters"]["speed_scale"]
    assert found["value"] == pytest.approx(1 / 1.02, rel=SMALLEST)
    out.unlink()
    out.with_suffix(".json").unlink()
    res = run_in_process("identify", sensors, *free)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert "Whittle likelihood only" in res.stderr and not out.exists()
