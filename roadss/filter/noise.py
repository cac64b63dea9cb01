"""Sensor-noise level of measured channels, read off the high-frequency floor of their PSD."""

from __future__ import annotations

import numpy as np

from roadss.core.metrics import psd

__all__ = ["measurement_covariance", "noise_floor"]

#: Most Welch segments the noise floor averages (more change it by less than its scatter,
#: measured in :doc:`/theory`).
MAX_SEGMENTS = 64


def noise_floor(signals, fs: float, band=(0.6, 0.95)) -> np.ndarray:
    """Per-channel white-noise variance from the high-frequency floor of the Welch PSD.

    The vehicle's responses fall off steeply above the wheel-hop mode, so the median PSD in
    ``band`` (fractions of the Nyquist frequency) is taken as the noise level N0 and the noise
    variance as N0 fs / 2. For clean data it returns the response's own floor. Segments of
    1024 samples (half overlapping; on records longer than ``MAX_SEGMENTS`` of them, that
    many spread evenly over the record).

    Parameters
    ----------
    signals : array_like, shape (n_z, n_time)
        Measurements.
    fs : float
        Sample rate [Hz].
    band : (float, float)
        Fractions of the Nyquist frequency.

    Returns
    -------
    ndarray, shape (n_z,)
        Noise variance of each channel (channel unit squared).
    """
    x = np.atleast_2d(np.asarray(signals, dtype=float))
    nperseg = min(x.shape[1], 1024)
    n_seg = x.shape[1] // nperseg
    if n_seg > MAX_SEGMENTS:
        # a long record: 64 segments spread over it (side by side, so that no Welch segment
        # straddles two of them) give the level to within a small scatter (docs/theory.rst),
        # and the time does not grow
        starts = np.linspace(0, n_seg - 1, MAX_SEGMENTS).round().astype(int) * nperseg
        x = x[:, (starts[:, None] + np.arange(nperseg)).ravel()]
        f, p = psd(x, fs, nperseg=nperseg, noverlap=0)
    else:
        f, p = psd(x, fs, nperseg=nperseg)
    sel = (f >= band[0] * fs / 2) & (f <= band[1] * fs / 2)
    return np.median(p[:, sel], axis=1) * fs / 2


def measurement_covariance(detrended, fs: float, floor_rel: float = 1e-3) -> np.ndarray:
    """Diagonal measurement-noise covariance of detrended channels.

    Each channel's noise floor (:func:`noise_floor`), but no less than ``floor_rel`` times its
    variance.

    Parameters
    ----------
    detrended : array_like, shape (n_z, n_time)
        Measurements without their offsets and drifts.
    fs : float
        Sample rate [Hz].
    floor_rel : float
        Lower bound relative to each channel's variance (1e-3: 30 dB, the model's accuracy).

    Returns
    -------
    ndarray, shape (n_z, n_z)
        Diagonal covariance.
    """
    x = np.atleast_2d(np.asarray(detrended, dtype=float))
    return np.diag(np.maximum(noise_floor(x, fs), floor_rel * x.var(axis=1)))
