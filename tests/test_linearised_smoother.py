"""The smoother of a car with damper friction, its residual forces linearised at every sample.

Checked against second formulations (draws and the mean's derivative for the statistical
linearisation, filterpy's filter for the time-varying recurrence), and on drives of randomised
cars whose dampers lock (:func:`roadss.simulation.drives.simulate_drive`, 2 kHz inside).
"""

import dataclasses

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from vehicles import random_car

from roadss.core.metrics import band_limit, mac
from roadss.filter import linearised_smoother
from roadss.filter.linearised_smoother import _rts
from roadss.filter.road_smoother import RoadSmoother
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.characteristics import FRICTION_VELOCITY, Bilinear
from roadss.vehicle.files import vehicle_template
from roadss.vehicle.residual import residual_forces

FS, V = 500.0, 20.0


def test_statistical_linearisation_against_draws_and_the_mean_s_derivative():
    # A bilinear damper with 150 N of friction (its curve: two slopes and the ramp's knots):
    # E r(X) against the mean of 400 000 draws (within five of its standard errors), and
    # E r'(X) against the derivative of E r(X) in the mean (central differences; Stein's
    # lemma makes them equal), relative to the ramp's slope F_c / v_e.
    car = vehicle_template("full")
    values = {**car.values, "cs_front": Bilinear(1500.0, 700.0), "friction_front": 150.0}
    residuals = residual_forces(dataclasses.replace(car, values=values))
    row = len(residuals.model.corners)  # the first damper's curve (front left)
    rng = np.random.default_rng(5)
    mean = np.zeros((2 * row, 6))
    mean[row] = [-0.03, -0.004, 0.0, 0.002, 0.006, 0.05]
    std = np.full((2 * row, 6), 1e-3)
    std[row] = [0.01, 0.003, 0.002, 0.02, 0.004, 0.01]
    expected, slope = residuals.statistical_linearisation(mean, std)
    draws = mean[row][:, None] + std[row][:, None] * rng.standard_normal((6, 400_000))
    forces = np.array(
        [residuals.at(np.zeros((row, d.size)), np.tile(d, (row, 1)))[0] for d in draws]
    )
    error = forces.std(axis=1) / np.sqrt(draws.shape[1])
    assert np.all(np.abs(expected[row] - forces.mean(axis=1)) < 5 * error)
    h = 1e-6
    shifted = mean.copy()
    shifted[row] += h
    up = residuals.statistical_linearisation(shifted, std)[0][row]
    shifted[row] -= 2 * h
    down = residuals.statistical_linearisation(shifted, std)[0][row]
    scale = 150.0 / FRICTION_VELOCITY
    np.testing.assert_allclose(slope[row], (up - down) / (2 * h), atol=1e-5 * scale)
    # without spread: the curve itself, and its slope where the rate sits
    exact, exact_slope = residuals.statistical_linearisation(mean, np.zeros_like(std))
    np.testing.assert_allclose(exact[row], residuals.at(mean[:row], mean[row:])[0], atol=1e-9)
    zero = np.zeros((row, 1))
    at = [residuals.at(zero, np.full((row, 1), 0.002 + d))[0, 0] for d in (1e-5, -1e-5)]
    assert exact_slope[row, 3] == pytest.approx((at[0] - at[1]) / 2e-5, rel=1e-9)


def test_time_varying_smoother_against_filterpy():
    # The compiled recurrence against filterpy's KalmanFilter (per-step F, H and input) and
    # an RTS pass written out, on a random time-varying system; to rounding.
    rng = np.random.default_rng(0)
    n, nz, T = 6, 3, 200
    F = np.array([np.eye(n) + 0.05 * rng.standard_normal((n, n)) for _ in range(T)])
    u = 0.1 * rng.standard_normal((T, n))
    H = rng.standard_normal((T, nz, n))
    R, Q = np.diag(rng.uniform(0.5, 1.5, nz)), 0.1 * np.eye(n)
    z, x0, P0 = rng.standard_normal((T, nz)), rng.standard_normal(n), np.eye(n)
    rows = rng.standard_normal((2, n))
    xs, var = _rts(F, u, H, z, R, Q, x0, P0, rows)
    kf = KalmanFilter(n, nz)
    kf.x, kf.P = x0.copy(), P0.copy()
    # filterpy predicts before it updates: the first step's prediction is the identity
    mu, cov, _, _ = kf.batch_filter(
        z,
        Fs=[np.eye(n)] + list(F[:-1]),
        Qs=[np.zeros((n, n))] + [Q] * (T - 1),
        Hs=list(H),
        Rs=[R] * T,
        Bs=[np.eye(n)] * T,
        us=[np.zeros(n)] + list(u[:-1]),
    )
    smoothed, covariances = mu.copy(), cov.copy()
    for k in range(T - 2, -1, -1):
        predicted = F[k] @ cov[k] @ F[k].T + Q
        G = cov[k] @ F[k].T @ np.linalg.inv(predicted)
        smoothed[k] = mu[k] + G @ (smoothed[k + 1] - F[k] @ mu[k] - u[k])
        covariances[k] = cov[k] + G @ (covariances[k + 1] - predicted) @ G.T
    np.testing.assert_allclose(xs, smoothed, atol=1e-10 * np.abs(smoothed).max())
    reference = np.einsum("ij,tjk,ik->ti", rows, covariances, rows)
    np.testing.assert_allclose(var, reference, atol=1e-10 * reference.max())


@pytest.mark.parametrize("seed", [3, 4])
def test_a_locking_damper_is_smoothed_through_its_lock(seed):
    # Randomised cars with 110-190 N of friction per damper on class B at 20 m/s (40 s, 20 dB),
    # the car told: the dampers lock for 5-10 % of the time. Measured on seeds 3-6, worst
    # wheel's band MAC: 0.928-0.972 by the passes alone, 0.985-0.993 linearised at every sample;
    # the frictionless car's drives read 0.997-0.999 (the real-car target, within 0.002 of it,
    # is not met). Required (a regression guard): 0.98 per wheel, and at least 0.01 above the
    # passes alone on every wheel.
    car = random_car(seed, 150.0)
    drive = simulate_drive(car, "B", seed, speed=V, duration=40.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    truth = band_limit(drive.roads - drive.roads.mean(axis=1, keepdims=True), FS, V)
    macs = []
    for linearised in (False, True):
        smoother = RoadSmoother("full")
        record = smoother.record(obs, V, 1e-4)
        road = smoother.smooth(record, car, 1e-6, auto=True, linearised=linearised).road
        macs.append(mac(truth, band_limit(road - road.mean(axis=1, keepdims=True), FS, V)))
    assert np.min(macs[1]) >= 0.98
    assert np.all(macs[1] >= macs[0] + 0.01)


def test_windows_leave_the_road_as_one_span_does(monkeypatch):
    # The record smoothed in 10 s windows (3 s margins) against one span: the band-limited
    # roads within 0.3 % rms of each other (measured 0.05-0.1 %; a regression guard on the
    # margins, whose dropped ends outlast the car's and the road filter's memories).
    car = random_car(3, 150.0)
    drive = simulate_drive(car, "B", 3, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    roads = []
    for window in (1000.0, 10.0):
        monkeypatch.setattr(linearised_smoother, "WINDOW", window)
        smoother = RoadSmoother("full")
        record = smoother.record(obs, V, 1e-4)
        road = smoother.smooth(record, car, 1e-6, auto=True, linearised=True).road
        roads.append(band_limit(road - road.mean(axis=1, keepdims=True), FS, V))
    rms = np.sqrt(np.mean((roads[1] - roads[0]) ** 2, axis=1))
    assert np.all(rms < 0.003 * np.sqrt(np.mean(roads[0] ** 2, axis=1)))
