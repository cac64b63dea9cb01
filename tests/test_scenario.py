"""Drives, the seed rule and the one evaluation loop (roadss.simulation.scenario)."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from roadss.simulation.scenario import DriveSettings, drive, evaluate, scenario_seed

SHORT = DriveSettings(duration=6.0, settle=1.0)


def test_seed_rule_gives_every_class_and_realisation_its_own_seed():
    seeds = {scenario_seed(2024, c, k) for c in "ABCDEFGH" for k in range(5)}
    assert len(seeds) == 40
    assert scenario_seed(0, "A", 0) == 0 and scenario_seed(7000, "C", 1) == 9001
    with pytest.raises(ValueError, match="road_class must be one of"):
        scenario_seed(0, "Z", 0)
    with pytest.raises(ValueError, match="k must be a realisation index"):
        scenario_seed(0, "A", 1000)


def test_drive_is_cached_read_only_and_reproducible():
    sensors, inputs = drive("C", 3, SHORT)
    again, inputs_again = drive("C", 3, SHORT)
    assert again.signals is sensors.signals  # the cache hands out one copy ...
    with pytest.raises(ValueError, match="read-only"):
        sensors.signals[0, 0] = 1.0  # ... that no caller can change for the others
    with pytest.raises(ValueError, match="read-only"):
        inputs[0, 0] = 1.0
    assert sensors.time[0] == 0.0 and sensors.time.size == inputs.shape[1] == 6 * 200 + 1
    other, _ = drive("C", 4, SHORT)
    assert not np.allclose(other.signals, sensors.signals)


def test_noise_depends_only_on_the_scenario_seed():
    """One noise realisation per seed, scaled to the SNR: the noise at 5 dB is the noise at
    10 dB times 10^(5/20) on every channel, and it has the asked-for power."""
    clean, _ = drive("D", 8, SHORT)
    at5 = drive("D", 8, SHORT, snr_db=5.0)[0].signals - clean.signals
    at10 = drive("D", 8, SHORT, snr_db=10.0)[0].signals - clean.signals
    np.testing.assert_allclose(at5, at10 * 10 ** (5 / 20), rtol=1e-9, atol=0)
    snr = 10 * np.log10(clean.signals.var(axis=1) / at5.var(axis=1))
    # 1201 samples: the variance of a Gaussian sample's variance gives ~0.18 dB standard error
    np.testing.assert_allclose(snr, 5.0, atol=0.6)
    assert drive("D", 8, SHORT, snr_db=5.0)[0].signals.flags.writeable  # a fresh array


class _Oracle:
    """An 'estimator' that returns the true roads it is given, plus an offset."""

    def __init__(self, model, warn=False):
        self.model, self.warn = model, warn

    def fit(self, observations, speed=None, reference=None):
        if self.warn:
            warnings.warn("did not converge", ConvergenceWarning, stacklevel=2)
        self.road_ = np.asarray(reference) + 0.3  # an offset: the evaluation centres the road
        self.road_names_ = ("road_front", "road_rear")
        return self


def test_evaluate_scores_a_perfect_estimate_as_perfect():
    sensors, inputs = drive("B", 1, SHORT)
    result = evaluate(_Oracle("pitch"), sensors, inputs, SHORT)
    assert [r["road"] for r in result.rows] == ["road_front", "road_rear", "mean"]
    assert [r["road"] for r in result.per_road()] == ["road_front", "road_rear"]
    for row in result.rows:  # closed form: MAC 1, distance 0, relative errors 0
        assert row["mac"] == pytest.approx(1.0, abs=1e-12)
        assert row["mac_band"] == pytest.approx(1.0, abs=1e-12)
        assert row["er"] == pytest.approx(0.0, abs=1e-12) and row["ef"] == pytest.approx(
            0.0, abs=1e-9
        )
        assert row["ef_level"] == pytest.approx(0.0, abs=1e-9)
    # the true roads of the pitch model are the axle means of the wheel inputs, centred
    front = inputs[:2].mean(axis=0)
    np.testing.assert_allclose(result.truth[0], front - front.mean(), atol=1e-15)
    assert result.converged
    assert not evaluate(_Oracle("pitch", warn=True), sensors, inputs, SHORT).converged


def test_drive_settings_are_checked():
    with pytest.raises(ValueError, match="duration"):
        DriveSettings(duration=0.0)
    with pytest.raises(ValueError, match="settle"):
        DriveSettings(settle=-1.0)
    with pytest.raises(TypeError, match="settings must be a DriveSettings"):
        drive("C", 1, {"duration": 5.0})
