"""Time and distance along a drive at varying speed."""

import numpy as np
import pytest

from roadss.road import (
    RoadProfile,
    along_distance,
    distance_from_speed,
    paper_excitation,
    speed_profile,
    to_uniform_distance,
    wheel_inputs,
)


def test_distance_is_the_integral_of_speed():
    fs = 50.0
    t = np.arange(501) / fs
    np.testing.assert_allclose(distance_from_speed(np.full(t.size, 12.0), fs), 12.0 * t, rtol=1e-12)
    v = 8.0 + 1.5 * t  # the trapezoidal rule is exact for a linear speed
    np.testing.assert_allclose(
        distance_from_speed(v, fs), 8.0 * t + 0.75 * t**2, rtol=1e-12, atol=1e-12
    )


def test_speed_profile_checks():
    np.testing.assert_array_equal(speed_profile(3.0, 4), [3.0, 3.0, 3.0, 3.0])
    with pytest.raises(ValueError, match="one value per sample"):
        speed_profile(np.ones(5), 4)
    with pytest.raises(ValueError, match="> 0 everywhere, got 0 at sample 2"):
        speed_profile([1.0, 2.0, 0.0, 1.0], 4)
    with pytest.raises(ValueError, match="speed"):
        speed_profile(-1.0, 4)


def test_uniform_resampling_is_exact_for_linear_signals():
    d = np.cumsum(np.r_[0.0, np.linspace(0.1, 0.3, 99)])  # uneven steps
    grid, y = to_uniform_distance(d, np.vstack([2 * d + 1, -d]), dx=0.05)
    assert grid[0] == d[0] and grid[-1] <= d[-1] and np.allclose(np.diff(grid), 0.05)
    np.testing.assert_allclose(y, np.vstack([2 * grid + 1, -grid]), atol=1e-12)
    with pytest.raises(ValueError, match="strictly increasing"):
        to_uniform_distance(d[::-1], d)
    with pytest.raises(ValueError, match="samples along the last axis"):
        to_uniform_distance(d, d[:-1])


def test_along_distance_keeps_constant_speed_samples_and_regrids_varying_ones():
    x = np.random.default_rng(0).standard_normal((2, 300))
    dx, same = along_distance(x, 100.0, 10.0)
    assert dx == 0.1 and np.array_equal(same, x)
    v = np.linspace(5.0, 15.0, 300)
    dx, y = along_distance(np.vstack([distance_from_speed(v, 100.0)] * 2), 100.0, v)
    assert dx == pytest.approx(v.mean() / 100.0)
    np.testing.assert_allclose(
        y[0], dx * np.arange(y.shape[1]), atol=1e-12
    )  # distance read at distance


def test_rear_wheel_reads_what_the_front_read_at_varying_speed():
    # On a sinusoidal track (wavelength 5 m, dx = 1 cm) each wheel must read the track at its own
    # position: front at x(t) + L, rear at x(t), x the integral of the speed (interpolation error
    # at most (2 pi dx / lambda)^2 / 8 = 1.6e-5 of the amplitude).
    x = np.arange(0, 400.0, 0.01)
    track = RoadProfile(x, np.sin(2 * np.pi * x / 5.0))
    fs = 400.0
    t = np.arange(int(20 * fs) + 1) / fs
    v = 10.0 + 5.0 * np.sin(2 * np.pi * t / 20.0)
    exc = wheel_inputs(track, track, fs, v, wheelbase=2.87)
    pos = 10.0 * t + 5.0 * 20.0 / (2 * np.pi) * (1 - np.cos(2 * np.pi * t / 20.0))  # exact integral
    np.testing.assert_allclose(exc.distance, pos + 2.87, atol=1e-4)  # trapezoid error ~ dt^2
    np.testing.assert_allclose(exc.inputs[0], np.sin(2 * np.pi * (pos + 2.87) / 5.0), atol=2e-4)
    np.testing.assert_allclose(exc.inputs[2], np.sin(2 * np.pi * pos / 5.0), atol=2e-4)
    assert np.array_equal(exc.speed, v)


def test_speed_array_matches_constant_speed_and_errors():
    a = paper_excitation("C", speed=15.0, duration=10.0, fs=200.0, random_state=2)
    b = paper_excitation("C", speed=np.full(2001, 15.0), fs=200.0, random_state=2)
    np.testing.assert_allclose(b.inputs, a.inputs, rtol=0, atol=1e-10)
    with pytest.raises(ValueError, match="duration must be None"):
        paper_excitation("C", speed=np.full(2001, 15.0), duration=10.0, fs=200.0)
    p = RoadProfile(np.arange(100) * 0.1, np.zeros(100))
    with pytest.raises(ValueError, match="covers"):
        wheel_inputs(p, p, 100.0, np.full(200, 10.0), 2.0)
