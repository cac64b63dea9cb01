"""Body displacement from measured acceleration: double integration with drift control."""

from __future__ import annotations

import numpy as np
from scipy.fft import next_fast_len

from roadss.core.validation import check_positive, check_signal

__all__ = ["integrate_twice"]


def integrate_twice(acc, fs: float, highpass_hz: float = 0.2, order: int = 4):
    """Displacement from acceleration by division by -(2 pi f)^2 in the frequency domain.

    Drift control: the division is weighted by a Butterworth-like high-pass magnitude
    1 / sqrt(1 + (highpass_hz / f)^(2 order)) (zero phase), so offsets and sensor drift below
    ``highpass_hz`` do not grow into ramps. The record is zero-padded to at least twice its
    length (to a fast FFT size) to avoid circular wrap-around.

    Parameters
    ----------
    acc : array_like, shape (n_time,) or (n_signals, n_time)
        Acceleration [m/s^2].
    fs : float
        Sample rate [Hz].
    highpass_hz : float
        Drift-control corner frequency [Hz] (0.2 Hz = 75 m wavelength at 15 m/s).
    order : int
        Steepness of the high-pass.

    Returns
    -------
    ndarray, same shape as ``acc``
        Displacement [m].
    """
    a = check_signal("acc", acc, min_length=8)
    check_positive("fs", fs)
    check_positive("highpass_hz", highpass_hz)
    n = a.shape[-1]
    a = a - a.mean(axis=-1, keepdims=True)
    size = next_fast_len(
        2 * n, real=True
    )  # 2n can have large prime factors (FFT cost n log n -> n^2)
    spec = np.fft.rfft(a, size, axis=-1)
    f = np.fft.rfftfreq(size, 1.0 / fs)
    gain = np.zeros_like(f)
    pos = f > 0
    gain[pos] = (
        -1.0 / (2 * np.pi * f[pos]) ** 2 / np.sqrt(1.0 + (highpass_hz / f[pos]) ** (2 * order))
    )
    return np.fft.irfft(spec * gain, size, axis=-1)[..., :n]
