import numpy as np
import pytest
from scipy import signal

from roadss.core.metrics import band_limit, compare, ef, ef_level, ef_pointwise, er, mac, psd


def test_mac_er_ef_closed_forms():
    s = np.array([1.0, 2.0, 3.0, 4.0])
    assert mac(s, 3 * s) == pytest.approx(1.0)  # scale-invariant (Eq. 11)
    assert mac(s, -s) == pytest.approx(1.0)  # sign-invariant
    assert mac(np.array([1.0, 0]), np.array([0, 1.0])) == 0.0
    assert er(s, s + 1) == pytest.approx(2.0)  # sqrt(4 * 1^2), Eq. 12
    assert ef(s, s + 1) == pytest.approx(100 * 2 / np.sqrt(30))  # Eq. 13 norm form
    assert ef_level(s, 2 * s) == pytest.approx(100.0)
    assert ef_pointwise(s, 1.1 * s) == pytest.approx(10.0)


def test_rows_are_independent():
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, 1000))
    S = np.vstack([a, b])
    res = mac(S, np.vstack([a, -b + 0.5 * a]))
    assert res.shape == (2,)
    assert res[0] == pytest.approx(1.0)
    assert res[1] == pytest.approx(mac(b, -b + 0.5 * a))


def test_mac_bounds_ef_from_below():
    # For the best scaling, Ef >= 100 sqrt(1 - MAC): the paper's Ef of 4.5 % with MAC 0.64
    # cannot both hold in the norm form (documented in docs/reproduction.rst).
    rng = np.random.default_rng(1)
    s, n = rng.standard_normal((2, 5000))
    for c in (0.2, 1.0, 3.0):
        est = s + c * n
        scale = (s @ est) / (est @ est)
        assert ef(s, scale * est) == pytest.approx(100 * np.sqrt(1 - mac(s, est)), rel=1e-9)


def test_band_limit_and_banded_compare():
    fs, v = 200.0, 15.0
    t = np.arange(0, 60, 1 / fs)
    inside = np.sin(2 * np.pi * 1.5 * t)  # wavelength 10 m: inside 1-50 m
    outside = np.sin(2 * np.pi * 0.05 * t)  # wavelength 300 m: outside
    filtered = band_limit(inside + outside, fs, v)
    core = slice(2000, -2000)
    # The design's closed forms: the order-4 Butterworth band-pass (50 m and 1 m: 0.3-15 Hz)
    # run forward and back passes 1.5 Hz with gain |H|^2 = 1 - 1e-8 and 0.05 Hz with 5e-7;
    # 10 s (2000 samples) from the ends, the ends' transient has decayed as the slowest pole,
    # r^2000 = 9e-4, times the two unit sines' amplitude (measured: 4.2e-4 left)
    sos = signal.butter(4, [v / 50.0, v / 1.0], btype="bandpass", fs=fs, output="sos")
    gain = np.abs(signal.sosfreqz(sos, worN=[1.5, 0.05], fs=fs)[1]) ** 2
    radius = np.abs(signal.sos2zpk(sos)[1]).max()
    steady = abs(1 - gain[0]) + gain[1]
    np.testing.assert_allclose(filtered[core], inside[core], atol=steady + 2 * radius**2000)
    # regression guard: 0.999988 measured (the steady-state gains alone give 1 - 3e-13, the
    # rest is the ends' transients)
    assert compare(inside, inside + outside, fs=fs, speed=v, band_m=(1, 50))["mac"] > 0.99
    # unfiltered: two sines of whole periods (90 and 3) over the record are orthogonal, of
    # equal power, so MAC = |s|^4 / (|s|^2 (|s|^2 + |o|^2)) = 1/2 (to the rounding of
    # 12000-term sums)
    assert compare(inside, inside + outside)["mac"] == pytest.approx(0.5, abs=1e-9)
    with pytest.raises(ValueError, match="band_m needs"):
        compare(inside, inside, band_m=(1, 50))
    with pytest.raises(ValueError, match="same shape"):
        mac(inside, inside[:-1])


def test_psd_of_white_noise():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(200000)
    f, p = psd(x, fs=100.0)
    assert np.mean(p[1:-1]) == pytest.approx(2 / 100.0, rel=0.02)  # one-sided: 2 sigma^2 / fs


@pytest.mark.parametrize(
    "shape, nperseg, noverlap",
    [
        ((3, 20000), 1024, None),
        ((20001,), 1023, None),
        ((2, 1500), 1024, None),
        ((4, 9999), 500, 0),
    ],
)
def test_psd_is_scipy_welch(shape, nperseg, noverlap):
    # the same estimate as scipy.signal.welch's defaults (even and odd segments, a record
    # shorter than a segment, no overlap), to rounding
    from scipy import signal

    x = np.random.default_rng(1).standard_normal(shape) * 3.0 + 1.0
    f, p = psd(x, 200.0, nperseg=nperseg, noverlap=noverlap)
    f_ref, p_ref = signal.welch(x, fs=200.0, nperseg=min(nperseg, shape[-1]), noverlap=noverlap)
    np.testing.assert_allclose(f, f_ref, rtol=1e-14)
    np.testing.assert_allclose(p, p_ref, rtol=1e-10, atol=1e-14 * p_ref.max())
    with pytest.raises(ValueError, match="noverlap"):
        psd(x, 200.0, nperseg=64, noverlap=64)
