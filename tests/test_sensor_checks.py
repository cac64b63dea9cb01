"""Sensor sanity checks: signs by the model, units by magnitude."""

import dataclasses

import numpy as np
import pytest

from roadss.core.metrics import compare
from roadss.core.validation import DataWarning
from roadss.estimate.sensor_checks import SIGN_MARGIN, check_signs, check_units, flip_channels
from roadss.io.sensors import SensorData
from roadss.road import paper_excitation
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.vehicle import FullCarParams, full_car
from roadss.vehicle.characteristics import Bilinear
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

DEFL = ("defl_fl", "defl_fr", "defl_rl", "defl_rr")
SCALED = [
    f.name for f in dataclasses.fields(FullCarParams) if f.name not in ("a1", "a2", "b1", "b2")
]


def _drive(k, duration=20.0):
    """Drive k of a family the checks were not tuned on: a car whose every mass, stiffness and
    damping is 0.7-1.3 x the paper's, class, speed and sensor SNR varying with k."""
    rng = np.random.default_rng(500 + k)
    p = FullCarParams()
    p = dataclasses.replace(p, **{n: getattr(p, n) * rng.uniform(0.7, 1.3) for n in SCALED})
    speed = float(rng.uniform(8.0, 30.0))
    exc = paper_excitation("ABCDE"[k % 5], speed=speed, duration=duration, fs=200.0, random_state=k)
    sensors = SensorData.from_simulation(simulate(full_car(p), exc.time, exc.inputs))
    snr = (None, 30.0, 15.0, 8.0, 3.0)[k % 5]
    return (sensors if snr is None else sensors.with_noise(snr, random_state=k)), speed, exc


def _nominal_drive():
    """The paper's car, class C at 15 m/s, 30 s, 20 dB."""
    exc = paper_excitation("C", speed=15.0, duration=30.0, fs=200.0, random_state=77)
    sensors = SensorData.from_simulation(simulate(full_car(), exc.time, exc.inputs))
    return sensors.with_noise(20.0, random_state=78), 15.0, exc


def _band_corr(truth, estimate, fs, speed):
    from roadss.core.metrics import band_limit

    a, b = band_limit(truth - truth.mean(), fs, speed), band_limit(estimate, fs, speed)
    return np.corrcoef(a, b)[0, 1]


@pytest.mark.parametrize("k", range(10))
def test_true_signs_are_never_flagged(k):
    sensors, speed, _ = _drive(k)
    found = check_signs(sensors, speed)
    assert found.flipped == ()
    assert max(found.gains.values()) < -SIGN_MARGIN  # every channel fits as given


@pytest.mark.parametrize("k", range(10))
def test_one_flipped_channel_is_named(k):
    sensors, speed, _ = _drive(k)
    channel = (DEFL + ("body_acc",))[k % 5]
    found = check_signs(flip_channels(sensors, [channel]), speed)
    assert found.flipped == (channel,)
    assert f"--flip {channel}" in found.message()


def test_two_flipped_deflections_are_both_named():
    sensors, speed, _ = _drive(3)
    found = check_signs(flip_channels(sensors, ["defl_fl", "defl_rr"]), speed)
    assert set(found.flipped) == {"defl_fl", "defl_rr"}


def test_compression_positive_deflections_told_apart_by_gravity():
    """Negating the four deflections is the same to the model as negating the accelerometer (the
    road comes out negated); an accelerometer that still reads +g says which it is."""
    sensors, speed, _ = _drive(2)
    compression_positive = flip_channels(sensors, DEFL)
    found = check_signs(compression_positive, speed)
    assert found.flipped == ("body_acc",) and found.ambiguous
    assert all(f"--flip {d}" in found.message() for d in DEFL)
    up = np.array([9.81 if n == "body_acc" else 0.0 for n in sensors.names])[:, None]
    with_gravity = SensorData(sensors.time, compression_positive.signals + up, sensors.names)
    assert check_signs(with_gravity, speed).flipped == DEFL
    down = SensorData(
        sensors.time, flip_channels(sensors, ["body_acc"]).signals - up, sensors.names
    )
    found = check_signs(down, speed)
    assert found.flipped == ("body_acc",) and not found.ambiguous


def test_estimate_refuses_a_flipped_channel_and_flip_fixes_it():
    """The issue's case: compression-positive deflections give an inverted road, accepted
    silently. Now refused; with the flip, the road correlates with the truth again."""
    sensors, speed, exc = _nominal_drive()
    bad = flip_channels(sensors, DEFL)
    with pytest.raises(ValueError, match="opposite sign"):
        estimate_road(bad, speed)
    fixed = estimate_road(bad, speed, flip=DEFL)
    # correlation of road and estimate in wavelengths 1-50 m (+1 perfect, -1 inverted);
    # regression guards: 0.996 measured with the flip, -0.964 without it
    assert _band_corr(exc.inputs[0], fixed.roads[0], sensors.fs, speed) > 0.95
    blind = estimate_road(bad, speed, check_signs=False)  # what the check prevents
    assert _band_corr(exc.inputs[0], blind.roads[0], sensors.fs, speed) < -0.5
    with pytest.raises(ValueError, match="flip names 'defl_xx'"):
        estimate_road(sensors, speed, flip=["defl_xx"])


@pytest.mark.parametrize("seed", [1, 2])
def test_an_asymmetric_damper_on_a_road_of_changing_roughness_keeps_its_signs(
    seed, sectioned_tracks
):
    """Dampers of 2.5 : 1 rebound to compression jack the body as the road's roughness changes
    section by section: deflections far below the body mode that the linear model does not
    explain, which read as flipped channels (3 of 3 such drives of 150 s refused, by 14-280 nats
    per sample) until the checks read the data above LOW_CUT. A deflection flipped on the same
    drive is still named."""
    car = vehicle_template("full")
    values = dict(car.values)
    for name in ("cs_front", "cs_rear"):
        c, ratio = values[name].rate, 2.5
        values[name] = Bilinear(2 * c / (1 + ratio), 2 * c * ratio / (1 + ratio))
    car = dataclasses.replace(car, values=values)
    drive = simulate_drive(
        car,
        tracks=sectioned_tracks(seed),
        seed=seed,
        speed=15.0,
        fs=200.0,
        snr_db=20.0,
        duration=120.0,
    )
    found = check_signs(drive.sensors, 15.0, params=car.params())
    assert found.flipped == ()
    assert max(found.gains.values()) < -SIGN_MARGIN
    flipped = flip_channels(drive.sensors, ("defl_rl",))
    assert check_signs(flipped, 15.0, params=car.params()).flipped == ("defl_rl",)


def test_units_that_betray_a_mistake():
    sensors, _, _ = _drive(0, duration=5.0)
    in_ms = SensorData(sensors.time * 1000.0, sensors.signals, sensors.names)
    with pytest.raises(ValueError, match="is time in ms"):
        check_units(in_ms)
    scale = np.array([1000.0 if n == "defl_fr" else 1.0 for n in sensors.names])[:, None]
    with pytest.raises(ValueError, match="'defl_fr' has an rms of .* deflections in mm"):
        check_units(SensorData(sensors.time, sensors.signals * scale, sensors.names))
    fast = SensorData(
        sensors.time, sensors.signals, sensors.names, np.full(sensors.time.size, 54.0)
    )
    check_units(fast)  # 54 m/s is fast, not wrong
    with pytest.warns(DataWarning, match="km/h"):
        check_units(SensorData(sensors.time, sensors.signals, sensors.names, fast.speed * 3.6))


def test_ica_refuses_accelerometers_only():
    from roadss.estimate import RoadICA
    from roadss.io.sensors import OPTIONAL_COLUMNS, observation_set

    exc = paper_excitation("C", speed=15.0, duration=10.0, fs=200.0, random_state=1)
    full = SensorData.from_simulation(simulate(full_car(), exc.time, exc.inputs), OPTIONAL_COLUMNS)
    keep = [i for i, n in enumerate(full.names) if not n.startswith("defl")]
    acc = SensorData(full.time, full.signals[keep], tuple(full.names[i] for i in keep))
    with pytest.raises(ValueError, match="RoadICA needs suspension deflections"):
        RoadICA("full").fit(observation_set(acc, "full"))


def test_positions_put_each_road_where_it_lies():
    """A row is one instant: the front roads lie a wheelbase ahead of ``distance``. Read at
    ``position_road_fl`` the estimate matches the true left track; read at ``distance``, not."""
    sensors, speed, exc = _nominal_drive()
    est = estimate_road(sensors, speed)
    track = exc.left
    for column, offset in (("road_fl", 2.87), ("road_rl", 0.0)):
        j = est.road_names.index(column)
        assert est.offsets[column] == pytest.approx(offset)
        at = est.distance + est.offsets[column]
        truth = np.interp(at, track.distance, track.elevation)
        wrong = np.interp(
            est.distance + 2.87 - est.offsets[column], track.distance, track.elevation
        )
        band = dict(fs=sensors.fs, speed=speed, band_m=(1.0, 50.0))
        right_mac = compare(truth - truth.mean(), est.roads[j], **band)["mac"]
        wrong_mac = compare(wrong - wrong.mean(), est.roads[j], **band)["mac"]
        # regression guards: 0.991-0.998 measured where the road lies, 0.19 a wheelbase off
        assert right_mac > 0.95 and wrong_mac < 0.5
