"""The road's IRI from the estimate's: the smoother's and the causal filter's noise and gain on
the IRI, in closed form."""

import numpy as np
import pytest

from roadss.core.validation import DataWarning
from roadss.estimate.kalman import KalmanRoadEstimator
from roadss.filter.augment import augment
from roadss.filter.iri_correction import causal_iri_correction, iri_correction
from roadss.filter.preview import preview_roads
from roadss.filter.steady_state import SteadyStateFilter
from roadss.io.sensors import observation_set
from roadss.road import class_gd_n0
from roadss.road.iso8608 import N0, classify_roads, fit_band_edges
from roadss.road.roughness import interval_iri, iri
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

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


def test_correct_level_inverts_its_own_model(car):
    """correct_level() solves the class fit's mean_b log(Gd A_b + B_b) = log Gd_est for Gd
    (its definition: A_b, B_b rebuilt here from the stored terms on the fit's bands); the
    smoother's correction, which has no level terms, leaves the level as it is."""
    fs, speed, gd = 500.0, 17.0, class_gd_n0("C")
    R = np.diag([0.05**2] + [0.4e-3**2] * 4)
    _, found = _causal(car, R, gd, fs, speed)
    band, road = (0.02, 1.0), "road_fr"
    edges = fit_band_edges(*band)
    centres = np.sqrt(edges[:-1] * edges[1:])
    n = np.linspace(edges[:-1], edges[1:], 64, axis=1)
    i = car.input_names.index(road)
    terms = [
        np.interp(np.log(n), np.log(found.level_n), t[0, i])
        for t in (found.level_gain, found.level_noise)
    ]
    A = np.mean(terms[0] * (n / N0) ** -2, axis=1) * (centres / N0) ** 2
    B = np.mean(terms[1], axis=1) * (centres / N0) ** 2
    for truth in (0.3 * gd, gd, 4 * gd):
        estimated = float(np.exp(np.mean(np.log(A * truth + B))))
        assert found.correct_level(estimated, road, speed, band) == pytest.approx(truth, rel=1e-9)
    assert found.correct_level(float(np.exp(np.mean(np.log(B)))), road, speed, band) == 0.0
    smoother = iri_correction(car, SENSORS, R, gd, speed, fs)
    assert smoother.correct_level(gd, road, speed, band) == gd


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


def _causal(car, R, gd, fs, speed):
    """The steady-state causal filter of the full car at ``speed`` and its IRI correction."""
    ss = SteadyStateFilter(augment(car, SENSORS, fs, speed, gd), R)
    return ss, causal_iri_correction(car, SENSORS, ss.K, ss.aug, R, gd, speed, fs)


def test_causal_noise_iri_is_the_iri_of_the_filtered_noise(car):
    """The causal filter's noise term against a second formulation: the filter run on white
    noise alone (no road) gives roads whose IRI is the closed form's IRI_noise. 600 s at
    20 m/s is 12 km: the rectified mean's sampling error is about 3 %, so 8 % is three of it."""
    fs, speed, gd = 500.0, 20.0, class_gd_n0("C")
    R = np.diag([0.05**2] + [0.4e-3**2] * 4)
    ss, found = _causal(car, R, gd, fs, speed)
    noise = np.sqrt(np.diag(R))[:, None] * np.random.default_rng(4).standard_normal((5, 300000))
    roads = ss.filter(noise)[ss.aug.road_index]
    for k, name in enumerate(car.input_names):
        measured = iri(roads[k], speed / fs).iri
        assert measured == pytest.approx(float(found.noise_iri(name, speed)), rel=0.08), name


@pytest.mark.parametrize("speed", [10.0, 30.0])
def test_causal_gain_is_what_the_filter_passes_of_a_road(car, speed):
    """The gain and noise terms against a second formulation: the filter run on a drive (the
    rear wheels on the front tracks a wheelbase later) with white noise of the covariance it
    was built for. Clean, it passes sqrt(g) of the road's IRI; noisy, the IRI corrected is the
    road's and so is the class fit's level corrected. Over the drive's four 3 km quarters the
    IRI's ratio moves by at most 0.6 % and the level's by 2 %, so 1 % and 3 % hold their
    sampling errors; the IRI reads 0.78-0.90 and the level 0.59-0.79 of the road's before."""
    fs, gd = 500.0, class_gd_n0("C")
    R = np.diag([0.05**2] + [0.4e-3**2] * 4)
    ss, found = _causal(car, R, gd, fs, speed)
    drive = simulate_drive(road_class="C", seed=3, speed=speed, duration=12000.0 / speed, fs=fs)
    names = list(drive.sensors.names)
    z = np.array([drive.sensors.signals[names.index(s)] for s in SENSORS])
    noise = np.sqrt(np.diag(R))[:, None] * np.random.default_rng(5).standard_normal(z.shape)
    clean, noisy = (
        ss.filter(SteadyStateFilter.detrend(x))[ss.aug.road_index] for x in (z, z + noise)
    )
    start, dx = int(5 * fs), speed / fs
    for k, name in enumerate(car.input_names):
        true = iri(drive.roads[k, start:], dx).iri
        gain = float(found.gain(name, speed))
        assert gain < 0.95
        assert iri(clean[k, start:], dx).iri / true == pytest.approx(np.sqrt(gain), rel=0.01)
        measured = iri(noisy[k, start:], dx).iri
        assert float(found.correct(measured, name, speed)) == pytest.approx(true, rel=0.01)
        fit, truth = (classify_roads(r[k : k + 1, start:], dx) for r in (noisy, drive.roads))
        assert fit.gd_n0 < 0.8 * truth.gd_n0  # the effect corrected
        level = found.correct_level(fit.gd_n0, name, speed, fit.band)
        assert level == pytest.approx(truth.gd_n0, rel=0.03), name


@pytest.mark.parametrize("seed", [1, 2])
def test_the_causal_filter_s_iri_is_the_road_s(seed):
    """``method="kalman"`` at 20 dB: uncorrected, its IRI reads 19-29 % low at 10-30 m/s;
    corrected, every track within 3 % (a regression guard of the -2.6 ... +1.8 % measured at
    10-40 dB and 10-30 m/s, docs/methods/method_iri.csv), and the class the road's, its level
    within 10 % of the true road's fit (a regression guard: measured within 3 % at 10 and 25 m/s
    on three seeds, where it read 0.5-0.65 of it)."""
    fs, speed = 500.0, 25.0
    drive = simulate_drive(road_class="C", seed=seed, speed=speed, duration=60.0, fs=fs, snr_db=20)
    with pytest.warns(DataWarning):
        estimate = estimate_road(drive.sensors, speed, method="kalman")
    for k, name in enumerate(("road_fl", "road_fr", "road_rl", "road_rr")):
        true = iri(drive.roads[k] - drive.roads[k].mean(), speed / fs).iri
        assert estimate.profile_iri[name] < 0.9 * true  # the effect corrected
        assert estimate.iri[name] == pytest.approx(true, rel=0.03), name
    truth = classify_roads(drive.roads - drive.roads.mean(axis=1, keepdims=True), speed / fs)
    assert estimate.road_class == "C"
    assert estimate.gd_n0 == pytest.approx(truth.gd_n0, rel=0.1)
