"""Performance criteria of the paper (MAC Eq. 11, Er Eq. 12, Ef Eq. 13) and PSD comparison.

Signals are ``(n_time,)`` or ``(n_signals, n_time)``; criteria are computed per row. An optional
evaluation band restricts both signals to a band of road wavelengths first (zero-phase
Butterworth band-pass, which needs the speed and sample rate).
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy import fft, signal

from roadss.core.validation import check_positive, check_signal

__all__ = [
    "mac",
    "er",
    "ef",
    "ef_pointwise",
    "ef_level",
    "band_limit",
    "psd",
    "compare",
    "DEFAULT_BAND_M",
]

DEFAULT_BAND_M = (1.0, 50.0)  #: evaluation band of road wavelengths [m]


def _pair(s, s_hat):
    s = check_signal("s", s, ndim=2)
    s_hat = check_signal("s_hat", s_hat, ndim=2)
    if s.shape != s_hat.shape:
        raise ValueError(f"s and s_hat must have the same shape, got {s.shape} and {s_hat.shape}")
    return s, s_hat


def _out(values, like):
    values = np.asarray(values)
    return float(values[0]) if np.ndim(like) == 1 else values


def mac(s, s_hat):
    """Modal assurance criterion (Eq. 11): (s^T s_hat)^2 / ((s^T s)(s_hat^T s_hat)), in [0, 1].

    Parameters
    ----------
    s : array_like, shape (n_time,) or (n_signals, n_time)
        True signal(s).
    s_hat : array_like, same shape
        Estimate(s).

    Returns
    -------
    float or ndarray, shape (n_signals,)
        MAC per signal.
    """
    a, b = _pair(s, s_hat)
    num = np.einsum("ij,ij->i", a, b) ** 2
    den = np.einsum("ij,ij->i", a, a) * np.einsum("ij,ij->i", b, b)
    return _out(np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0), s)


def er(s, s_hat):
    """Euclidean distance (Eq. 12): ``||s - s_hat||``, in the signals' unit (m for roads).

    Parameters
    ----------
    s : array_like, shape (n_time,) or (n_signals, n_time)
        True signal(s).
    s_hat : array_like, same shape
        Estimate(s).

    Returns
    -------
    float or ndarray, shape (n_signals,)
        Distance per signal.
    """
    a, b = _pair(s, s_hat)
    return _out(np.linalg.norm(a - b, axis=1), s)


def ef(s, s_hat):
    """Relative error (Eq. 13, norm form): ``100 ||s - s_hat|| / ||s||``, in %.

    Parameters
    ----------
    s : array_like, shape (n_time,) or (n_signals, n_time)
        True signal(s).
    s_hat : array_like, same shape
        Estimate(s).

    Returns
    -------
    float or ndarray, shape (n_signals,)
        Relative error per signal [%].
    """
    a, b = _pair(s, s_hat)
    return _out(100.0 * np.linalg.norm(a - b, axis=1) / np.linalg.norm(a, axis=1), s)


def ef_pointwise(s, s_hat):
    """Eq. 13 read literally per sample, ``100 |s - s_hat| / |s|``, summarised by its median in %.

    Reported only to show why the literal reading is unusable: it diverges wherever s crosses
    zero, so its mean is dominated by a few samples; the median is the least fragile summary.

    Parameters
    ----------
    s : array_like, shape (n_time,) or (n_signals, n_time)
        True signal(s).
    s_hat : array_like, same shape
        Estimate(s).

    Returns
    -------
    float or ndarray, shape (n_signals,)
        Median pointwise relative error per signal [%].
    """
    a, b = _pair(s, s_hat)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _out(np.nanmedian(100.0 * np.abs(a - b) / np.abs(a), axis=1), s)


def ef_level(s, s_hat):
    """Error of the signal level, ``100 | ||s|| - ||s_hat|| | / ||s||``, in %.

    A reading of Eq. 13 in which ``|S - S_hat|`` compares magnitudes rather than signals; it
    measures the estimated roughness level (what an ISO class needs), not the waveform.

    Parameters
    ----------
    s : array_like, shape (n_time,) or (n_signals, n_time)
        True signal(s).
    s_hat : array_like, same shape
        Estimate(s).

    Returns
    -------
    float or ndarray, shape (n_signals,)
        Level error per signal [%].
    """
    a, b = _pair(s, s_hat)
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    return _out(100.0 * np.abs(na - nb) / na, s)


def band_limit(x, fs: float, speed: float, band_m=DEFAULT_BAND_M):
    """Zero-phase band-pass of road signals to a band of wavelengths.

    Parameters
    ----------
    x : array_like, shape (n_time,) or (n_signals, n_time)
        Signals sampled in time.
    fs : float
        Sample rate [Hz].
    speed : float
        Vehicle speed [m/s]: wavelength L maps to frequency speed / L.
    band_m : (float, float)
        Shortest and longest wavelength [m].

    Returns
    -------
    ndarray, same shape as ``x``
        The band-passed signals.
    """
    check_positive("fs", fs)
    check_positive("speed", speed)
    short, long_ = band_m
    check_positive("band_m[0]", short)
    if not long_ > short:
        raise ValueError(
            f"band_m must be (shortest, longest) with longest > shortest, got {band_m!r}"
        )
    lo, hi = speed / long_, min(speed / short, 0.45 * fs)
    if not hi > lo:
        raise ValueError(
            f"band {band_m} m at {speed} m/s lies above the Nyquist frequency of fs={fs} Hz"
        )
    sos = signal.butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")
    return signal.sosfiltfilt(sos, np.asarray(x, dtype=float), axis=-1)


def psd(x, fs: float, nperseg: int = None, noverlap: int = None):
    """Welch PSD (one-sided) of time signals.

    ``scipy.signal.welch``'s estimate with its defaults (Hann window, each segment's mean
    removed, density scaling, mean over segments), the segments transformed at once: scipy
    loops over them in Python, several times slower on long records.

    Parameters
    ----------
    x : array_like, shape (n_time,) or (n_signals, n_time)
        Signals.
    fs : float
        Sample rate [Hz].
    nperseg : int, optional
        Segment length (default: 20 s of data or the whole record).
    noverlap : int, optional
        Samples shared by consecutive segments (default half a segment).

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    p : ndarray
        PSD [unit^2 / Hz], shape (n_freq,) or (n_signals, n_freq).
    """
    x = np.asarray(x, dtype=float)
    nperseg = int(min(x.shape[-1], nperseg or round(20 * fs)))
    noverlap = nperseg // 2 if noverlap is None else int(noverlap)
    if not 0 <= noverlap < nperseg:
        raise ValueError(f"noverlap must be in [0, nperseg={nperseg}), got {noverlap}")
    segments = sliding_window_view(x, nperseg, axis=-1)[..., :: nperseg - noverlap, :]
    window = signal.get_window("hann", nperseg)
    spectra = fft.rfft((segments - segments.mean(axis=-1, keepdims=True)) * window, axis=-1)
    p = (spectra.real**2 + spectra.imag**2).mean(axis=-2) / (fs * np.sum(window**2))
    p[..., 1 : None if nperseg % 2 else -1] *= 2.0  # one-sided: all but DC and Nyquist
    return fft.rfftfreq(nperseg, 1.0 / fs), p


def compare(s, s_hat, fs: float = None, speed: float = None, band_m=None) -> dict:
    """MAC, Er and Ef of an estimate, optionally inside a wavelength band.

    Parameters
    ----------
    s : array_like, shape (n_time,) or (n_signals, n_time)
        True signal(s).
    s_hat : array_like, same shape
        Estimate(s).
    fs : float, optional
        Sample rate [Hz] (needed with ``band_m``).
    speed : float, optional
        Speed [m/s] (needed with ``band_m``).
    band_m : (float, float), optional
        Wavelength band [m]; ``None`` for the raw signals.

    Returns
    -------
    dict
        ``mac``, ``er``, ``ef``: each a float, or an array with one value per signal.
    """
    if band_m is not None:
        if fs is None or speed is None:
            raise ValueError("band_m needs fs and speed")
        s, s_hat = band_limit(s, fs, speed, band_m), band_limit(s_hat, fs, speed, band_m)
    return {"mac": mac(s, s_hat), "er": er(s, s_hat), "ef": ef(s, s_hat)}
