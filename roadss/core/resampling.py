"""Changes of sample rate by a whole factor that keep a band: zero-phase polyphase FIR filters.

A record whose content of interest lies below ``f_pass`` needs far fewer samples than a fast
logger writes. Decimating by ``factor`` folds what lies above the new Nyquist frequency onto the
kept band; the first alias that reaches it starts at ``fs / factor - f_pass`` (and the first
image when interpolating back), so a lowpass filter that passes up to ``f_pass`` and stops from
there is enough, and it is far shorter than a filter cut at the new Nyquist frequency
(``scipy.signal.decimate``'s). The filters are Kaiser-window designs
(``scipy.signal.kaiserord``, ``firwin``) run by ``scipy.signal.resample_poly``, symmetric and so
of zero phase.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import signal

__all__ = ["ATTENUATION_DB", "band_factor", "band_filter", "decimate", "interpolate"]

#: Stopband attenuation of the filters [dB]: 1e-4 in amplitude, also their passband ripple.
ATTENUATION_DB = 80.0


def band_factor(fs: float, f_pass: float, samples_per_period: float = 3.0) -> int:
    """The largest whole factor that keeps ``samples_per_period`` samples per period of ``f_pass``.

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    f_pass : float
        Highest frequency kept [Hz].
    samples_per_period : float
        Samples per period of ``f_pass`` at the decimated rate (> 2; 3 leaves the filters a
        transition band as wide as the kept band).

    Returns
    -------
    int
        The factor (1: keep the rate).
    """
    return max(1, int(fs // (samples_per_period * f_pass)))


@lru_cache(maxsize=16)
def band_filter(fs: float, factor: int, f_pass: float) -> np.ndarray:
    """Taps of the lowpass FIR filter between rates ``fs`` and ``fs / factor`` that keep 0-f_pass.

    Passband to ``f_pass``, stopband from ``fs / factor - f_pass``, cut-off at the decimated
    Nyquist frequency; the length from Kaiser's formula (``scipy.signal.kaiserord``), raised
    until the response, checked on a grid of 8192 frequencies, deviates from 1 in the passband
    and from 0 in the stopband by at most :data:`ATTENUATION_DB` (the formula alone misses it
    on short filters, measured in :doc:`/theory`).

    Parameters
    ----------
    fs : float
        The higher sample rate [Hz].
    factor : int
        Rate factor (>= 2).
    f_pass : float
        Highest frequency kept [Hz], below ``fs / (2 factor)``.

    Returns
    -------
    ndarray, shape (n_taps,)
        Odd-length symmetric taps (unit gain at 0 Hz), read-only.
    """
    f_stop = fs / factor - f_pass
    if not 0 < f_pass < f_stop:
        raise ValueError(
            f"f_pass must lie in (0, fs / (2 factor)) = (0, {fs / (2 * factor):g}) Hz, "
            f"got {f_pass!r}"
        )
    n_taps, beta = signal.kaiserord(ATTENUATION_DB, (f_stop - f_pass) / (0.5 * fs))
    n_taps |= 1
    tolerance = 10.0 ** (-ATTENUATION_DB / 20.0)
    while True:
        taps = signal.firwin(n_taps, fs / (2 * factor), window=("kaiser", beta), fs=fs)
        f, response = signal.freqz(taps, worN=8192, fs=fs)
        gain = np.abs(response)
        worst = max(np.abs(gain[f <= f_pass] - 1).max(), gain[f >= f_stop].max())
        if worst <= tolerance:
            break
        n_taps += 2
    taps.flags.writeable = False
    return taps


def decimate(x, factor: int, fs: float, f_pass: float, padtype: str = "line") -> np.ndarray:
    """``x`` at ``fs / factor``: samples 0, factor, 2 factor, ... of its band below ``f_pass``.

    Parameters
    ----------
    x : array_like, shape (..., n_time)
        Signals at ``fs`` (time on the last axis).
    factor : int
        Decimation factor (1: ``x`` itself).
    fs : float
        Sample rate of ``x`` [Hz].
    f_pass : float
        Highest frequency kept [Hz].
    padtype : str
        How ``scipy.signal.resample_poly`` extends the record beyond its ends (``"line"``:
        its end-to-end line, so an offset or drift leaves no transient).

    Returns
    -------
    ndarray, shape (..., ceil(n_time / factor))
        The decimated signals.
    """
    x = np.asarray(x, dtype=float)
    if factor == 1:
        return x
    taps = band_filter(float(fs), int(factor), float(f_pass))
    return signal.resample_poly(x, 1, int(factor), axis=-1, window=taps, padtype=padtype)


def interpolate(x, factor: int, fs: float, f_pass: float, n_time: int) -> np.ndarray:
    """``x``, sampled at ``fs / factor`` with no content above ``f_pass``, at ``fs``.

    Parameters
    ----------
    x : array_like, shape (..., n_coarse)
        Signals at ``fs / factor``.
    factor : int
        Interpolation factor (1: ``x`` itself).
    fs : float
        The output's sample rate [Hz].
    f_pass : float
        Highest frequency kept [Hz].
    n_time : int
        Output samples (at most ``factor * n_coarse``).

    Returns
    -------
    ndarray, shape (..., n_time)
        The interpolated signals; sample ``factor * j`` is ``x[..., j]``'s.
    """
    x = np.asarray(x, dtype=float)
    if factor == 1:
        return x[..., :n_time]
    taps = band_filter(float(fs), int(factor), float(f_pass))
    return signal.resample_poly(x, int(factor), 1, axis=-1, window=taps)[..., :n_time]
