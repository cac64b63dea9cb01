"""The road's IRI from the estimate's: the smoother's noise and gain on the IRI, in closed form."""

import numpy as np
import pytest

from roadss.estimate.kalman import KalmanRoadEstimator
from roadss.filter.iri_correction import iri_correction
from roadss.filter.preview import preview_roads
from roadss.io.sensors import observation_set
from roadss.road import class_gd_n0
from roadss.road.roughness import interval_iri, iri
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template

SENSORS = ("body_acc", "defl_fl", "defl_fr", "defl_rl", "defl_rr")


@pytest.fixture(scope="module")
def car():
    return vehicle_template("full").linear_model("full")


def test_noise_iri_is_the_iri_of_the_smoothed_noise(car):
    """The noise term against a second formulation: the preview smoother run on white noise
    alone (no road) gives a road whose IRI is the closed form's IRI_noise. 600 s at 20 m/s is
    12 km: the rectified mean's sampling error is about 3 %, so 8 % is three of it."""
    fs, speed = 500.0, 20.0
    R = np.diag([0.05**2] + [0.4e-3**2] * 4)
    gd = class_gd_n0("C")
    noise = np.sqrt(np.diag(R))[:, None] * np.random.default_rng(3).standard_normal((5, 300000))
    roads = preview_roads(car, SENSORS, noise, fs, speed, gd, R, car.params.wheelbase)
    found = iri_correction(car, SENSORS, R, gd, speed, fs, preview_band=(0.0, np.inf))
    for k, name in enumerate(car.input_names):
        measured = iri(roads[k], speed / fs).iri
        assert measured == pytest.approx(float(found.noise_iri(name, speed)), rel=0.08), name


def test_gain_is_one_without_noise_and_below_one_with_it(car):
    """The gain g tends to 1 as the noise vanishes (the smoother then passes the road whole),
    and so does the noise's IRI."""
    gd, fs = class_gd_n0("C"), 500.0
    R = np.diag([0.05**2] + [0.4e-3**2] * 4)
    quiet = iri_correction(car, SENSORS, R * 1e-8, gd, 20.0, fs, preview_band=(0.02, 2.0))
    loud = iri_correction(car, SENSORS, R, gd, 20.0, fs, preview_band=(0.02, 2.0))
    assert float(quiet.gain("road_fl", 20.0)) == pytest.approx(1.0, abs=1e-3)
    assert float(loud.gain("road_fl", 20.0)) < 0.999
    assert float(quiet.noise_iri("road_fl", 20.0)) < 1e-3 * float(loud.noise_iri("road_fl", 20.0))


def test_correct_inverts_its_own_model(car):
    """correct() solves IRI_est^2 = g IRI^2 + IRI_noise^2 for IRI (its definition), at any
    speed between the grid's, and names a road it does not know."""
    R = np.diag([0.05**2] + [0.4e-3**2] * 4)
    found = iri_correction(car, SENSORS, R, class_gd_n0("C"), [12.0, 25.0], 500.0)
    road, v = "road_rr", 17.0
    truth = np.array([1.5, 3.0, 6.0])
    estimated = np.sqrt(found.gain(road, v) * truth**2 + found.noise_iri(road, v) ** 2)
    np.testing.assert_allclose(found.correct(estimated, road, v), truth, rtol=1e-12)
    with pytest.raises(ValueError, match="road: expected names among"):
        found.correct(2.0, "road_front", v)
    with pytest.raises(ValueError, match="speeds: expected positive"):
        iri_correction(car, SENSORS, R, class_gd_n0("C"), [0.0, 10.0], 500.0)


@pytest.mark.parametrize("seed", [1, 2])
def test_smooth_stretches_of_a_rough_drive_read_true_once_corrected(seed, sectioned_tracks):
    """A drive over classes B-E (the prior set by the whole drive, the noise 20 dB of its
    signal): the 100 m IRI of its smooth stretches reads high by the drive's noise; corrected,
    the segments' mean error is within 0.5 % (the correction's claim: unbiased) and the median
    error no larger than the raw one's."""
    fs, speed = 500.0, 20.0
    drive = simulate_drive(
        tracks=sectioned_tracks(seed), seed=seed, speed=speed, fs=fs, snr_db=20.0, duration=122.0
    )
    est = KalmanRoadEstimator(vehicle=vehicle_template("full"))
    est.fit(observation_set(drive.sensors, "full"), speed)
    start, dx = int(5 * fs), speed / fs
    raw, fixed, true = [], [], []
    for k, name in enumerate(("road_fl", "road_fr")):
        edges = np.arange(0.0, (est.road_.shape[1] - start) * dx - 1.0, 100.0)
        measured = interval_iri(est.road_[k, start:], dx, edges)
        raw.append(measured)
        fixed.append(est.iri_correction_.correct(measured, name, speed))
        true.append(interval_iri(drive.roads[k, start:], dx, edges))
    raw, fixed, true = (np.concatenate(a) for a in (raw, fixed, true))
    smooth = true < np.percentile(true, 33)
    assert np.mean(raw[smooth] / true[smooth] - 1) > 0.01  # the effect this corrects
    assert abs(np.mean(fixed / true - 1)) < 0.005
    assert abs(np.mean(fixed[smooth] / true[smooth] - 1)) < 0.005
    assert np.median(abs(fixed / true - 1)) <= np.median(abs(raw / true - 1))
