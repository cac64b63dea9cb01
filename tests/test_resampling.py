"""Band-keeping changes of rate: the filters meet their specification, and a band-limited signal
survives decimation and interpolation."""

import numpy as np
import pytest
from scipy import signal

from roadss.core.resampling import ATTENUATION_DB, band_factor, band_filter, decimate, interpolate

CASES = [(1000.0, 4, 80.0), (1000.0, 5, 20.0), (500.0, 2, 60.0), (1000.0, 16, 20.0)]


def test_the_factor_keeps_three_samples_per_period():
    assert band_factor(1000.0, 80.0) == 4  # 250 Hz >= 3 x 80 Hz, 200 Hz is not
    assert band_factor(200.0, 80.0) == 1
    assert band_factor(1000.0, 20.0, samples_per_period=5.0) == 10


@pytest.mark.parametrize("fs, factor, f_pass", CASES)
def test_the_filter_meets_its_specification(fs, factor, f_pass):
    # on a grid 25 times finer than the design's check
    taps = band_filter(fs, factor, f_pass)
    assert taps.size % 2 == 1
    np.testing.assert_array_equal(taps, taps[::-1])  # symmetric: zero phase
    f, response = signal.freqz(taps, worN=200_000, fs=fs)
    gain = np.abs(response)
    tolerance = 10 ** (-ATTENUATION_DB / 20)
    assert np.abs(gain[f <= f_pass] - 1).max() <= tolerance
    assert gain[f >= fs / factor - f_pass].max() <= tolerance


@pytest.mark.parametrize("fs, factor, f_pass", CASES)
def test_a_band_limited_signal_survives_both_ways(fs, factor, f_pass):
    # sines below f_pass: decimation gives their samples, interpolation the signal back, to the
    # filters' ripple (one pass each way) times the sum of their amplitudes
    rng = np.random.default_rng(int(fs) + factor)
    n = int(20 * fs)
    t = np.arange(n) / fs
    freqs = rng.uniform(0.0, f_pass, 6)
    x = np.sin(2 * np.pi * freqs[:, None] * t + np.arange(6)[:, None]).sum(axis=0)
    x = np.vstack([x, 0.5 * x[::-1]])
    inner = slice(int(2 * fs), n - int(2 * fs))  # the filters' reach from the ends
    tolerance = 6 * 10 ** (-ATTENUATION_DB / 20)
    coarse = decimate(x, factor, fs, f_pass)
    assert coarse.shape == (2, -(-n // factor))
    inner_coarse = slice(inner.start // factor, inner.stop // factor)
    assert np.abs(coarse - x[:, ::factor])[:, inner_coarse].max() <= tolerance
    back = interpolate(coarse, factor, fs, f_pass, n)
    assert back.shape == x.shape
    assert np.abs(back - x)[:, inner].max() <= 2 * tolerance


def test_factor_one_is_the_identity():
    x = np.arange(10.0).reshape(2, 5)
    np.testing.assert_array_equal(decimate(x, 1, 100.0, 10.0), x)
    np.testing.assert_array_equal(interpolate(x, 1, 100.0, 10.0, 4), x[:, :4])


def test_a_band_above_the_decimated_nyquist_is_refused():
    with pytest.raises(ValueError, match="f_pass"):
        band_filter(1000.0, 4, 130.0)
