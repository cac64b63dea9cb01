"""The road level Gd(n0) from the measurements' spectrum, by the Whittle likelihood.

The Kalman methods need the road's level before they run (it sets the road prior). With the car
known and the speed constant, the measurements are a stationary Gaussian process whose spectrum
is, per frequency, Sigma(f) = g T P S1 P^H T^H + R: T the car's transfer from its road inputs
to the sensors, P the tracks' map to the wheels (the rear wheels a wheelbase later,
:func:`~roadss.filter.preview.track_transfer`), S1 the ISO shaping filter's spectrum at
Gd(n0) = 1 m^3 (:func:`~roadss.filter.preview.road_spectrum`), R the white sensor noise and g
the level. The level maximises the Whittle likelihood -sum_f (log det Sigma + Z^H Sigma^-1 Z)
of the record's tapered transform Z over the frequencies of the class band (its wavelengths at
the speed). Whitened by R, Sigma is I + g S1 B B^H with B = R^(-1/2) T P; B B^H has as many
non-zero eigenvalues lam as there are tracks, so the likelihood is a sum of scalar terms
``log(1 + g lam) + |w|^2 / (1 + g lam)`` (w: the whitened transform on their eigenvectors)
and its maximum is found in one variable. At varying speed the record is cut into pieces of
about ten seconds (:data:`SEGMENT`), each taken as stationary at its mean speed; their terms
add.

This reads the level of the road itself, not of a smoothed estimate of it: a first smoother
pass fitted to its own road reads a rough road at speed low (its prior shrinks what the car
barely carries), where this reads it closely (measured on random cars in :doc:`/theory`,
table in ``docs/road_level/road_level.csv``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import fft, optimize, signal

from roadss.core.validation import check_positive
from roadss.filter.preview import road_spectrum, road_transfer, track_transfer
from roadss.road.iso8608 import ESTIMATE_BAND, class_gd_n0
from roadss.vehicle.models import VehicleModel

__all__ = ["SEGMENT", "tapered_spectrum", "band_spectrum", "track_response", "road_level"]


@lru_cache(maxsize=4)
def _hann(n: int) -> np.ndarray:
    """The Hann taper of n samples (read-only; the same records are transformed again)."""
    taper = signal.windows.hann(n)
    taper.flags.writeable = False
    return taper


def tapered_spectrum(z, fs: float, f_band, n_fft: int = None) -> tuple:
    """The Hann-tapered transform of a record at the frequencies of a band.

    Normalised so that E[Z Z^H] is the per-sample spectrum (fs times the two-sided PSD; white
    noise of variance r per sample has spectrum r).

    Parameters
    ----------
    z : array_like, shape (n_z, n_time)
        Detrended signals.
    fs : float
        Sample rate [Hz].
    f_band : (float, float)
        Frequencies [Hz] kept (the ends excluded).
    n_fft : int, optional
        Transform length, at least n_time (zero padding; default n_time).

    Returns
    -------
    Z : ndarray, shape (n_freq, n_z)
        Complex transform at the kept frequencies.
    omega : ndarray, shape (n_freq,)
        Their angular frequencies [rad/s].
    variance_factor : float
        n_fft sum(w^4) / sum(w^2)^2 for the taper w: how much more an estimate from the
        tapered, padded bins varies than one from as many independent bins (1.94 for the
        Hann taper without padding).
    """
    z = np.atleast_2d(np.asarray(z, dtype=float))
    n = z.shape[1]
    n_fft = n if n_fft is None else int(n_fft)
    taper = _hann(n)
    power = np.sum(taper**2)
    f = fft.rfftfreq(n_fft, 1.0 / fs)
    keep = (f > f_band[0]) & (f < f_band[1])
    Z = fft.rfft(z * taper, n_fft, axis=1)[:, keep].T / np.sqrt(power)
    return Z, 2 * np.pi * f[keep], float(n_fft * np.sum(taper**4) / power**2)


def band_spectrum(z, fs: float, speed: float, band=ESTIMATE_BAND) -> tuple:
    """:func:`tapered_spectrum` of a record over a spatial band's frequencies at a speed.

    The transform is zero-padded to the next fast length.

    Parameters
    ----------
    z : array_like, shape (n_z, n_time)
        Detrended signals.
    fs : float
        Sample rate [Hz].
    speed : float
        Speed [m/s].
    band : (float, float)
        Spatial-frequency band [cycles/m].

    Returns
    -------
    tuple
        As :func:`tapered_spectrum`.
    """
    n_fft = fft.next_fast_len(np.shape(z)[1], real=True)
    return tapered_spectrum(z, fs, (band[0] * speed, band[1] * speed), n_fft)


def track_response(model: VehicleModel, sensors, omega, speed: float) -> np.ndarray:
    """The car's transfer from each track's road to the sensors, T P, at constant speed.

    Parameters
    ----------
    model : VehicleModel
        The car.
    sensors : sequence of str
        Its measured outputs.
    omega : ndarray, shape (n_freq,)
        Angular frequencies [rad/s].
    speed : float
        Speed [m/s] (the rear wheels' delay, wheelbase / speed).

    Returns
    -------
    ndarray, shape (n_freq, n_sensors, n_tracks)
        The transfer (from each road input for a model without preview).
    """
    wheelbase = getattr(model.params, "wheelbase", None)
    return track_transfer(road_transfer(model, sensors, omega), model, omega, speed, wheelbase)


#: Length [s] of the pieces a record at varying speed is cut into, each taken at its mean speed.
SEGMENT = 10.0


def _terms(model, sensors, r, fs, speed, n_low, spectrum, transfer):
    """The likelihood's scalar terms of one stationary piece: lam (per unit level) and |w|^2,
    each of shape (n_freq, n_tracks), and the taper's variance factor."""
    Z, omega, variance_factor = spectrum
    if transfer is None:
        transfer = track_response(model, sensors, omega, speed)
    B = transfer / r[None, :, None]  # (n_freq, n_z, n_tracks), whitened
    D, V = np.linalg.eigh(np.einsum("fsi,fsj->fij", B.conj(), B))
    D = np.clip(D, 1e-300, None)
    # |w|^2: the whitened transform on B B^H's eigenvectors B V D^(-1/2)
    w2 = np.abs(np.einsum("fij,fi->fj", V.conj(), np.einsum("fsi,fs->fi", B.conj(), Z / r))) ** 2
    w2 /= D
    return road_spectrum(omega, speed, 1.0, n_low, fs)[:, None] * D, w2, variance_factor


def road_level(
    model: VehicleModel,
    sensors,
    detrended,
    fs: float,
    speed,
    R,
    n_low: float = 0.011,
    band=ESTIMATE_BAND,
    spectrum=None,
    transfer=None,
) -> tuple:
    """Gd(n0) [m^3] of the road under a known car, and its standard error.

    Parameters
    ----------
    model : VehicleModel
        The car (its transfer from the road inputs to ``sensors``).
    sensors : sequence of str
        The measured outputs, in the order of ``detrended``'s rows.
    detrended : array_like, shape (n_z, n_time)
        Measurements without their offsets and drifts.
    fs : float
        Sample rate [Hz].
    speed : float or array_like, shape (n_time,)
        Speed [m/s], constant or per sample. At varying speed the record is cut into pieces of
        about :data:`SEGMENT` seconds, each stationary at its own mean speed, whose
        likelihoods add (a piece too slow to hold a frequency of the band adds nothing).
    R : array_like, shape (n_z, n_z)
        Diagonal sensor-noise covariance (per sample).
    n_low : float
        The road prior's shaping-filter cut-off [cycles/m].
    band : (float, float)
        Spatial-frequency band of the fit [cycles/m] (the class band).
    spectrum : tuple, optional
        :func:`band_spectrum` of ``detrended`` at a constant speed, when already computed.
    transfer : ndarray, optional
        :func:`track_response` at the spectrum's frequencies, when already computed.

    Returns
    -------
    gd_n0 : float
        The level [m^3].
    log_se : float
        Standard error of ln(gd_n0), from the Fisher information (the taper's variance factor
        included).
    """
    detrended = np.asarray(detrended, dtype=float)
    n = detrended.shape[1]
    r = np.sqrt(np.diag(np.asarray(R, dtype=float)))
    if np.ndim(speed) == 0:
        pieces = [(detrended, check_positive("speed", speed), spectrum, transfer)]
    else:
        if spectrum is not None or transfer is not None:
            raise ValueError("spectrum and transfer are for a constant speed")
        speed = np.asarray(speed, dtype=float)
        if speed.shape != (n,) or not np.all(speed > 0):
            raise ValueError(
                f"speed must be a number or have shape ({n},), every value > 0 m/s; got shape "
                f"{speed.shape}, smallest {np.min(speed, initial=np.inf):g}"
            )
        edges = np.linspace(0, n, max(1, int(n // (SEGMENT * fs))) + 1).astype(int)
        pieces = [
            (detrended[:, a:b], float(np.mean(speed[a:b])), None, None)
            for a, b in zip(edges[:-1], edges[1:])
        ]
    lam, w2, weights = [], [], []
    for z, v, piece_spectrum, piece_transfer in pieces:
        if piece_spectrum is None:
            piece_spectrum = band_spectrum(z, fs, v, band)
        if piece_spectrum[1].size == 0:  # a piece too slow for the band: it tells nothing
            continue
        terms = _terms(model, sensors, r, fs, v, n_low, piece_spectrum, piece_transfer)
        lam.append(terms[0])
        w2.append(terms[1])
        weights.append(np.full(terms[0].shape, 1.0 / terms[2]))
    if not lam:
        raise ValueError(
            "no frequency of the record lies in the class band at its speed: the record is too "
            "short, too slow or too coarsely sampled for a road level"
        )
    lam, w2, weights = np.concatenate(lam), np.concatenate(w2), np.concatenate(weights)

    def minus_ll(log_g):
        x = np.exp(log_g) * lam
        return float(np.sum(np.log1p(x) + w2 / (1.0 + x)))

    # from 100 times below class A's level to 100 times above class H's
    lo, hi = np.log(class_gd_n0("A") / 100), np.log(class_gd_n0("H") * 100)
    found = optimize.minimize_scalar(minus_ll, bounds=(lo, hi), method="bounded")
    log_g = float(found.x)
    x = np.exp(log_g) * lam
    information = float(np.sum(weights * (x / (1.0 + x)) ** 2))  # per piece, its taper's
    return float(np.exp(log_g)), float(np.sqrt(1.0 / information))
