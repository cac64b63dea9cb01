"""The Kalman smoother on cars with nonlinear dampers and springs, given their vehicle file.

Drives: randomised cars (masses, tyres +-15 %, springs and mean damping +-20 %, rebound /
compression 2-3.5) simulated by :func:`roadss.simulation.drives.simulate_drive` (2 kHz inside,
sampled at 200 Hz), class C at 15 m/s, 40 s, SNR 20 dB.
"""

import dataclasses

import numpy as np
import pytest

from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.filter import road_smoother
from roadss.identify import identify_vehicle
from roadss.io.sensors import observation_set
from roadss.road import class_gd_n0
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.characteristics import Bilinear, Linear, Table
from roadss.vehicle.files import vehicle_template

FS, V = 200.0, 15.0


def _random_car(rng, kind):
    car = vehicle_template("full")
    values = dict(car.values)
    p = car.params()
    for key in ("ms", "ix", "iy", "mu_front", "mu_rear", "kt_front", "kt_rear"):
        values[key] = getattr(p, key) * rng.uniform(0.85, 1.15)
    for key in ("ks_front", "ks_rear"):
        values[key] = Linear(getattr(p, key) * rng.uniform(0.8, 1.2))
    for key in ("cs_front", "cs_rear"):
        c, ratio = getattr(p, key) * rng.uniform(0.8, 1.2), rng.uniform(2.0, 3.5)
        if kind == "bilinear":
            values[key] = Bilinear(2 * c / (1 + ratio), 2 * c * ratio / (1 + ratio))
        else:  # knees at +-0.1 m/s: steep low-speed damping, blow-off above
            force = np.array([-0.45, -0.1, 0.0, 0.2, 0.9]) * 1.6 * c
            values[key] = Table((-1.0, -0.1, 0.0, 0.1, 1.0), tuple(force))
    return dataclasses.replace(car, values=values)


def _band_mac(truth, road):
    truth = truth - truth.mean(axis=1, keepdims=True)
    road = road - road.mean(axis=1, keepdims=True)
    return mac(band_limit(truth, FS, V), band_limit(road, FS, V))


@pytest.mark.parametrize("kind", ["bilinear", "table"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_vehicle_file_recovers_what_the_linearised_car_loses(kind, seed):
    # The linearised car (bilinear: the mean rates; tables: at a 0.1 m/s rms rate) reads the
    # residual forces as road: 0.67-0.83 per wheel measured on these drives. With the
    # characteristics, 0.992-0.997 per wheel measured (the tables smoothed through their
    # steep low-speed part, linearised at every sample; by the residual-force passes alone
    # they read 0.986-0.992). Regression guards: >= 0.985 per wheel, and the mean loss
    # 1 - band MAC under a tenth of the linearised car's (measured: 0.02-0.03 of it).
    car = _random_car(np.random.default_rng(seed), kind)
    drive = simulate_drive(car, "C", seed, speed=V, duration=40.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    linearised = KalmanRoadEstimator("full", params=car.params()).fit(obs, V)
    aware = KalmanRoadEstimator("full", vehicle=car).fit(obs, V)
    lin, nl = _band_mac(drive.roads, linearised.road_), _band_mac(drive.roads, aware.road_)
    assert np.all(nl >= 0.985), nl
    assert 1 - nl.mean() <= 0.1 * (1 - lin.mean()), (lin, nl)
    # the road level of the final pass is the drive's (fixed-amplitude class C: 256e-6 m^3);
    # the linearised car's first road, which carries the residual forces, reads high (3.0e-4
    # to 3.7e-4 on the 500 Hz drives of docs/own_vehicle.rst)
    assert aware.gd_n0_ == pytest.approx(class_gd_n0("C"), rel=0.15), aware.gd_n0_


def test_clean_bilinear_drive_is_recovered():
    # Without noise the residuals are evaluated at nearly exact states: 0.9993-0.9997 per
    # wheel measured at 500 Hz. Regression guard: >= 0.998.
    car = _random_car(np.random.default_rng(5), "bilinear")
    drive = simulate_drive(car, "C", 5, speed=V, duration=30.0, fs=500.0)
    est = KalmanRoadEstimator("full", vehicle=car).fit(observation_set(drive.sensors, "full"), V)
    truth, road = drive.roads, est.road_
    truth, road = truth - truth.mean(1, keepdims=True), road - road.mean(1, keepdims=True)
    got = mac(band_limit(truth, 500.0, V), band_limit(road, 500.0, V))
    assert np.all(got >= 0.998), got


def test_a_linear_vehicle_file_is_its_parameters():
    # No residual: the estimate with the vehicle must be the estimate with its parameters.
    car = _random_car(np.random.default_rng(7), "bilinear")
    car = dataclasses.replace(
        car,
        values={
            k: Linear(v.linear_rate()) if isinstance(v, Bilinear) else v
            for k, v in car.values.items()
        },
    )
    drive = simulate_drive(car, "C", 7, speed=V, duration=20.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    a = KalmanRoadEstimator("full", vehicle=car).fit(obs, V)
    b = KalmanRoadEstimator("full", params=car.params()).fit(obs, V)
    np.testing.assert_array_equal(a.road_, b.road_)


def test_vehicle_errors():
    car = vehicle_template("quarter")
    with pytest.raises(ValueError, match="quarter car; the estimator's model is 'full'"):
        KalmanRoadEstimator("full", vehicle=car)._prior()
    with pytest.raises(ValueError, match="params or vehicle"):
        KalmanRoadEstimator("quarter", vehicle=car, params=car.params())._prior()


def test_stopping_the_passes_and_rounds_once_settled_costs_a_fraction_of_the_error(monkeypatch):
    """The correction passes stop once a pass moves the corrected data by less than a tenth of
    the noise, and identification's rounds once a round moves the payload by less than its
    standard error. Against running every pass and round (the second formulation): the roads
    move by under 5 % of their error against the truth (the skipped pass would have moved the
    data by about a hundredth of the noise), the payload by under half its standard error."""
    car = _random_car(np.random.default_rng(2), "bilinear")
    drive = simulate_drive(car, "C", 2, speed=V, duration=40.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    early = KalmanRoadEstimator("full", vehicle=car, identify="none").fit(obs, V).road_
    settled = identify_vehicle(obs, V, car, free="payload")
    monkeypatch.setattr(road_smoother, "PASS_TOLERANCE", 0.0)
    full = KalmanRoadEstimator("full", vehicle=car, identify="none").fit(obs, V).road_
    every = identify_vehicle(obs, V, car, free="payload", round_tolerance=0.0)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    error = np.linalg.norm(full - full.mean(axis=1, keepdims=True) - truth)
    assert np.linalg.norm(early - full) <= 0.05 * error
    payload = {p.name: p for p in every.parameters}["payload"]
    assert abs(settled.factors["payload"] - payload.value) <= 0.5 * payload.standard_error
