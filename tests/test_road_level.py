import numpy as np
import pytest

from roadss.estimate import KalmanRoadEstimator
from roadss.filter.road_level import road_level, tapered_spectrum
from roadss.filter.steady_state import SteadyStateFilter
from roadss.identify import scaled_vehicle
from roadss.io.sensors import observation_set
from roadss.road.excitation import wheel_inputs
from roadss.road.iso8608 import class_gd_n0, generate_shaping
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate_outputs
from roadss.vehicle import vehicle_template
from roadss.vehicle.models import build_model

FACTORS = ("mu_front", "mu_rear", "ks_front", "ks_rear", "cs_front", "cs_rear", "kt_front")
NAMES = ("body_acc", "defl_fl", "defl_fr", "defl_rl", "defl_rr")


def _gaussian_drive(seed, varying=False):
    """A random car at a random speed (constant, or a smooth change between two random speeds
    over the record) over two Gaussian shaping-filter tracks of a random class, its five
    sensors with white noise of known variance (20 dB)."""
    rng = np.random.default_rng(seed)
    car = scaled_vehicle(vehicle_template("full"), dict(zip(FACTORS, rng.uniform(0.75, 1.3, 7))))
    model = build_model("full", car.params())
    gd = class_gd_n0(str(rng.choice(list("ABCDE"))))
    fs, duration = 200.0, 60.0
    if varying:
        t = np.arange(int(duration * fs) + 1) / fs
        v0, v1 = sorted(rng.uniform(8.0, 30.0, 2))
        speed = v0 + (v1 - v0) * (0.5 - 0.5 * np.cos(np.pi * t / t[-1]))
        travelled = np.sum(speed[1:] + speed[:-1]) / (2 * fs)
        length, duration = travelled + model.params.wheelbase + 5.0, None
    else:
        speed = float(rng.uniform(10.0, 30.0))
        length = speed * duration + model.params.wheelbase + 5.0
    left, right = (generate_shaping(gd, length, 0.02, rng) for _ in range(2))
    exc = wheel_inputs(left, right, fs, speed, model.params.wheelbase, duration=duration)
    names, C, _ = model.output_matrices()
    y = simulate_outputs(model.statespace(), exc.time, exc.inputs)
    z = y[[names.index(s) for s in NAMES]]
    R = np.diag(1e-2 * z.var(axis=1))
    z = z + np.sqrt(np.diag(R))[:, None] * rng.standard_normal(z.shape)
    return model, SteadyStateFilter.detrend(z), fs, speed, R, gd


@pytest.mark.parametrize("varying", [False, True])
def test_the_level_of_gaussian_roads_within_its_standard_error(varying):
    # The roads are draws of the likelihood's own model (the shaping filter, the rear tracks
    # the front ones a wheelbase later, white noise of the given variance): the estimate of
    # ln Gd(n0) is then unbiased with the reported standard error, so each error lies within
    # 3.5 standard errors and their scatter over eight drives matches it (rms 0.4-1.7: the
    # 1 % and 99 % points of the rms of eight standard normals are 0.51 and 1.57). At varying
    # speed each 10 s piece is taken as stationary at its mean speed. (Measured: rms 1.11 and
    # 1.05, mean -0.6 and -0.7: a bias of about 2 %, below the standard error.)
    z_scores, errors = [], []
    for seed in range(8):
        model, zd, fs, speed, R, gd = _gaussian_drive(seed + 100 * varying, varying)
        found, log_se = road_level(model, NAMES, zd, fs, speed, R)
        z_scores.append(np.log(found / gd) / log_se)
        errors.append(log_se)
    z_scores = np.array(z_scores)
    assert np.all(np.abs(z_scores) < 3.5), z_scores
    assert 0.4 < np.sqrt(np.mean(z_scores**2)) < 1.7, z_scores
    assert np.all(np.array(errors) < 0.1), errors  # 60 s carry the level to a few per cent


def test_the_level_does_not_depend_on_the_transform_length():
    # zero padding interpolates the same spectrum: the level moves by far less than its error
    model, zd, fs, speed, R, _ = _gaussian_drive(11)
    band = (0.02 * speed, 1.0 * speed)
    plain, se = road_level(model, NAMES, zd, fs, speed, R, spectrum=tapered_spectrum(zd, fs, band))
    padded, _ = road_level(
        model, NAMES, zd, fs, speed, R, spectrum=tapered_spectrum(zd, fs, band, 2 * zd.shape[1])
    )
    # regression guard: 0.0015 standard errors measured (0.001-0.007 on six other drives)
    assert abs(np.log(padded / plain)) < 0.3 * se


def test_a_band_without_frequencies_and_a_wrong_speed_are_refused():
    model, zd, fs, speed, R, _ = _gaussian_drive(3)
    with pytest.raises(ValueError, match="class band"):
        road_level(model, NAMES, zd[:, :50], fs, speed, R, band=(0.02, 0.021))
    with pytest.raises(ValueError, match="class band"):
        road_level(model, NAMES, zd, fs, np.full(zd.shape[1], 0.02), R)
    # at varying speed a piece too slow for the band adds nothing: a drive that starts from
    # walking pace gives the level of its faster pieces
    crawl = np.full(zd.shape[1], speed)
    crawl[: int(10 * fs)] = 0.02  # its first 10 s piece holds no frequency of the band
    faster, _ = road_level(model, NAMES, zd[:, int(10 * fs) :], fs, crawl[int(10 * fs) :], R)
    assert road_level(model, NAMES, zd, fs, crawl, R)[0] == pytest.approx(faster, rel=1e-12)
    with pytest.raises(ValueError, match="speed must be"):
        road_level(model, NAMES, zd, fs, np.full(10, speed), R)
    with pytest.raises(ValueError, match="every value > 0"):
        road_level(model, NAMES, zd, fs, np.zeros(zd.shape[1]), R)
    with pytest.raises(ValueError, match="speed must be a finite number > 0"):
        road_level(model, NAMES, zd, fs, -speed, R)
    spectrum = tapered_spectrum(zd, fs, (0.02 * speed, speed))
    with pytest.raises(ValueError, match="constant speed"):
        road_level(model, NAMES, zd, fs, np.full(zd.shape[1], speed), R, spectrum=spectrum)


@pytest.mark.parametrize("seed", [1, 2])
def test_the_estimators_level_of_a_rough_road_at_speed(seed):
    # Class E at 30 m/s, 20 dB: a first smoother pass fitted to its own road read 0.0017-0.0018
    # on such drives (2.3 times low, docs/road_level). The spectral level must lie within 3
    # standard errors (about 2 % each) of class E's Gd(n0), plus 5 % for the difference
    # between two fits of a level (the class fit of these drives' true roads reads 0.94-0.95
    # of it).
    drive = simulate_drive(None, "E", seed, speed=30.0, duration=60.0, fs=200.0, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    fit = KalmanRoadEstimator("full").fit(obs, 30.0)
    model = build_model("full")
    zd = SteadyStateFilter.detrend(obs.signals)
    gd, log_se = road_level(model, obs.names, zd, 200.0, 30.0, fit.R_)
    assert fit.gd_n0_ == gd
    assert abs(np.log(gd / class_gd_n0("E"))) < 3 * log_se + 0.05
