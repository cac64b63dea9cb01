"""The model check: a filter's innovations against their model (white, of covariance S)."""

import dataclasses

import numpy as np
import pytest
from scipy import signal

from roadss.estimate import KalmanRoadEstimator
from roadss.filter.model_check import TOLERANCE, check_innovations, octave_bands
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import linear_vehicle

FS = 200.0


def test_octave_bands_stop_below_the_nyquist_frequency():
    # 0.5, 1, 2, ... while the upper edge stays within 80 % of fs / 2 = 80 Hz
    assert octave_bands(FS) == (
        (0.5, 1.0),
        (1.0, 2.0),
        (2.0, 4.0),
        (4.0, 8.0),
        (8.0, 16.0),
        (16.0, 32.0),
        (32.0, 64.0),
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_white_innovations_of_the_model_covariance_pass(seed):
    # innovations drawn from the model itself: white, covariance S (a random SPD matrix); each
    # channel's normalised power is 1 in every band, within the Welch estimate's scatter
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, 3))
    S = A @ A.T + 3 * np.eye(3)
    e = np.linalg.cholesky(S) @ rng.standard_normal((3, 60 * int(FS)))
    check = check_innovations(e, S, FS, ("defl_fl", "defl_fr", "body_acc"))
    assert check.passed and check.findings == ()
    # 60 s in 4 s segments: a band mean of >= 2 bins has a relative scatter <= 1/sqrt(15 * 2)
    assert np.all(np.abs(check.power_ratio - 1) < 5 / np.sqrt(30))


def test_coloured_innovations_are_reported_in_their_band():
    # one channel carries an extra 2.5-7 Hz component of three times a unit white noise's power
    # there: its normalised power rises in the 2-4 and 4-8 Hz bands and is reported as one range;
    # the other channel, white, is not
    rng = np.random.default_rng(4)
    n = 120 * int(FS)
    b, a = signal.butter(4, [2.5, 7.0], btype="band", fs=FS)
    extra = signal.lfilter(b, a, rng.standard_normal(n))
    extra *= np.sqrt(3 * 4.5 / (FS / 2)) / np.std(extra)  # 3x a unit white's power over 4.5 Hz
    e = np.vstack([rng.standard_normal(n), rng.standard_normal(n) + extra])
    S = np.diag([1.0, 1.0 + np.var(extra)])
    check = check_innovations(e, S, FS, ("defl_fl", "defl_rr"))
    assert not check.passed
    assert len(check.findings) == 1 and check.findings[0].startswith("defl_rr: ")
    assert "at 2-8 Hz" in check.findings[0]
    # the band value is the band mean of the channel's Welch density over that of unit white noise
    # (2 / fs): computed again here
    f, P = signal.welch(e[1] / np.sqrt(S[1, 1]), FS, nperseg=int(4 * FS))
    inside = (f >= 2) & (f < 4)
    assert check.power_ratio[1, 2] == pytest.approx(np.mean(P[inside]) * FS / 2, rel=1e-12)


def _drive(car, seed):
    d = simulate_drive(car, "C", seed, speed=18.0, duration=40.0, fs=FS, snr_db=20.0)
    return observation_set(d.sensors, "full")


@pytest.mark.parametrize("seed", [3, 8])
def test_a_car_the_model_describes_passes_and_one_with_other_springs_does_not(
    seed, random_full_car
):
    # a random car (every parameter x0.7-1.4): told exactly, its deflections' innovations stay
    # within the tolerance (1.06-1.30 times white on 20 drives, docs/model_check); told with
    # springs 40 % softer than they are, they are far above it (3.4 or more on 8 drives)
    rng = np.random.default_rng(seed)
    params = random_full_car(rng, 0.7, 1.4)
    car = linear_vehicle(params)
    obs = _drive(car, seed)
    told = KalmanRoadEstimator("full", vehicle=car).fit(obs, speed=18.0).model_check_
    defl = [i for i, n in enumerate(told.names) if n.startswith("defl")]
    assert told.passed, told.findings
    assert told.power_ratio[defl].max() < 1 + TOLERANCE
    soft = dataclasses.replace(params, ks_front=params.ks_front / 1.4, ks_rear=params.ks_rear / 1.4)
    wrong = KalmanRoadEstimator("full", vehicle=linear_vehicle(soft)).fit(obs, speed=18.0)
    check = wrong.model_check_
    assert not check.passed
    assert {f.split(":")[0] for f in check.findings} >= {"defl_fl", "defl_fr", "defl_rl", "defl_rr"}
