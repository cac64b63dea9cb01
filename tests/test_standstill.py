"""A car that stops: a speed of 0 is read, the drive is estimated around its stops."""

import numpy as np
import pytest

from roadss import full_car
from roadss.core.metrics import band_limit, mac
from roadss.io.sensors import SensorData, read_sensor_csv
from roadss.road import paper_excitation
from roadss.road.distance import STANDSTILL, distance_from_speed, standstill_floor
from roadss.simulation.linear import simulate
from roadss.workflows.pipeline import estimate_road

FS = 200.0


def band_macs(estimate, roads, speed):
    return np.array(
        [mac(band_limit(e, FS, speed), band_limit(r, FS, speed)) for e, r in zip(estimate, roads)]
    )


def test_a_stop_is_read_at_the_standstill_speed_and_reversing_is_refused():
    v = standstill_floor([12.0, 3.0, 0.0, 0.0, 0.0005, 2.0])
    np.testing.assert_array_equal(v, [12.0, 3.0, STANDSTILL, STANDSTILL, STANDSTILL, 2.0])
    assert np.all(np.diff(distance_from_speed(v, FS)) > 0)
    with pytest.raises(ValueError, match=r"channel speed must be >= 0 .* got -0.2 at sample 1"):
        standstill_floor([1.0, -0.2], "channel speed")
    with pytest.raises(ValueError, match="speed is 0 throughout: the car never moves"):
        standstill_floor(np.zeros(50))


def test_a_drive_with_stops_is_estimated_between_them(tmp_path):
    """Twice 11 s stood still in 120 s at up to 22 m/s (a stop's speed column reads 0).
    Regression guard: band MAC per wheel 0.9917-0.9967 on the samples at 8 m/s or more
    (measured), at least 0.99 (the same drive crawling at 0.5 m/s instead of stopping:
    0.9932-0.9987, tests/test_preview.py)."""
    t = np.arange(int(120 * FS) + 1) / FS
    v = np.maximum(10.0 + 12.0 * np.cos(4 * np.pi * t / 120), 0.0)
    assert np.sum(v == 0) / FS > 20
    exc = paper_excitation("C", speed=np.maximum(v, STANDSTILL), fs=FS, random_state=3)
    result = simulate(full_car(), exc.time, exc.inputs)
    noisy = SensorData.from_simulation(result, speed=np.maximum(v, STANDSTILL)).with_noise(20, 4)
    SensorData(noisy.time, noisy.signals, noisy.names, v).to_csv(tmp_path / "drive.csv")
    sensors = read_sensor_csv(tmp_path / "drive.csv")
    assert sensors.speed.min() == STANDSTILL
    estimate = estimate_road(sensors)
    moving = v >= 8.0
    macs = band_macs(estimate.roads[:, moving], exc.inputs[:, moving], speed=v.mean())
    assert np.all(macs >= 0.99), macs
