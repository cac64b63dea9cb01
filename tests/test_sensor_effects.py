"""What the sensors get wrong, as simulated: an accelerometer off the centre of gravity (against
the body's corner motion differentiated twice), channels late, gains, a speed channel's scale."""

import numpy as np
import pytest

from roadss.road import paper_excitation
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.simulation.sensor_effects import SensorEffects, apply_sensor_effects
from roadss.vehicle import full_car


@pytest.mark.parametrize("x, y", [(0.4, 0.2), (-1.1, -0.6)])
def test_an_accelerometer_off_the_centre_reads_the_corner_s_acceleration(x, y):
    # second formulation: the body's displacement at (x, y), z + x theta + y phi, differentiated
    # twice by central differences at 4 kHz (error ~ h^2 f^4: under 1e-4 of the norm at 10 Hz)
    fs = 4000.0
    exc = paper_excitation("C", speed=20.0, duration=4.0, fs=fs, random_state=3)
    res = simulate(full_car(), exc.time, exc.inputs)
    point = res["body_disp"] + x * res["pitch"] + y * res["roll"]
    second = (point[2:] - 2 * point[1:-1] + point[:-2]) * fs**2
    angular = np.vstack([res["pitch_acc"], res["roll_acc"]])
    read = apply_sensor_effects(
        exc.time, res["body_acc"][None], ["body_acc"], angular, SensorEffects((x, y))
    )[0]
    inner = slice(1, -1)
    assert np.linalg.norm(read[inner] - second) <= 1e-3 * np.linalg.norm(second)


def test_delays_gains_and_the_speed_channel():
    fs, late = 500.0, 0.004  # two samples
    exact = simulate_drive(duration=4.0, fs=fs, seed=2)
    effects = SensorEffects(speed_scale=1.015, delays={"defl_fl": late}, gains={"defl_rr": 1.03})
    off = simulate_drive(duration=4.0, fs=fs, seed=2, effects=effects)
    names = list(exact.sensors.names)
    fl, rr = names.index("defl_fl"), names.index("defl_rr")
    np.testing.assert_allclose(
        off.sensors.signals[fl, 2:], exact.sensors.signals[fl, :-2], rtol=1e-12
    )
    np.testing.assert_allclose(
        off.sensors.signals[rr], 1.03 * exact.sensors.signals[rr], rtol=1e-12
    )
    np.testing.assert_allclose(off.sensors.speed, 1.015 * 15.0, rtol=1e-15)
    others = [i for i in range(len(names)) if i not in (fl, rr)]
    np.testing.assert_array_equal(off.sensors.signals[others], exact.sensors.signals[others])
    np.testing.assert_array_equal(off.roads, exact.roads)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"accelerometer": (np.nan, 0.0)}, "accelerometer"),
        ({"speed_scale": 3.0}, "speed_scale"),
        ({"delays": {"defl_fl": -1.0}}, "delays"),
        ({"gains": {"defl_fl": 0.0}}, "gains"),
    ],
)
def test_bad_effects(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SensorEffects(**kwargs)
