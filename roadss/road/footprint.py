"""The tyre's footprint: the road a tyre feels, the mean of the road over its contact length.

A tyre does not touch the road at a point: it envelops it over its contact patch. The simplest
honest model of that, used here, is the moving average of the profile over the contact length
L [m] centred on the wheel (the tandem cam of Schmeitz 2004 would be a second-order refinement
for short obstacles, not modelled). The average of the profile's piecewise-linear interpolant
is taken exactly (:func:`footprint_average`), so that its transfer is the continuous one,
``sinc(n L)`` = sin(pi n L) / (pi n L) at n cycles/m (:func:`footprint_transfer`): 1 at long
wavelengths, zero at wavelengths L / k.

The estimate of a car's road is the road its tyres felt. :func:`undo_footprint` divides the
footprint out in the wavenumber domain where its transfer is well away from zero: wavelengths
of :data:`UNDONE_WAVELENGTH` L and longer (there sinc >= 2 / pi, a gain of at most pi / 2);
between 2 L and 1.6 L the gain tapers to 1, and shorter wavelengths are left as the tyre felt
them (their transfer's zeros cannot be divided out). The accuracy is measured in
:doc:`/real_cars`.
"""

from __future__ import annotations

import numpy as np

from roadss.core.validation import check_positive, check_signal

__all__ = ["UNDONE_WAVELENGTH", "footprint_average", "footprint_transfer", "undo_footprint"]

#: The shortest wavelength the footprint is fully undone at, in contact lengths L.
UNDONE_WAVELENGTH = 2.0

_TAPER = 1.25  # the gain tapers from 1 / H to 1 between n_c and 1.25 n_c (sinc > 0.47 there)


def _check_length(length) -> float:
    if not (np.isfinite(length) and length >= 0):
        raise ValueError(f"length must be a contact length >= 0 m, got {length!r}")
    return float(length)


def footprint_transfer(n, length: float) -> np.ndarray:
    """Transfer of the moving average over ``length`` at spatial frequencies ``n``.

    Parameters
    ----------
    n : array_like
        Spatial frequencies [cycles/m].
    length : float
        Contact length L [m] (0: a point contact, transfer 1).

    Returns
    -------
    ndarray
        ``sinc(n L)`` (real: the average is centred, no phase), same shape as ``n``.
    """
    return np.sinc(np.asarray(n, dtype=float) * _check_length(length))


def footprint_average(profile, dx: float, length: float) -> np.ndarray:
    """The road a tyre of contact length ``length`` feels: the profile's centred moving average.

    The mean over [x - L/2, x + L/2] of the profile's piecewise-linear interpolant, taken
    exactly; beyond the record's ends the profile is held at its first and last values.

    Parameters
    ----------
    profile : array_like, shape (n_signals, n_points) or (n_points,)
        Elevations [m] on a uniform grid (along the road, or in time at constant speed).
    dx : float
        Grid step [m] (in time at speed v: v / fs).
    length : float
        Contact length L [m]; 0 returns the profile.

    Returns
    -------
    ndarray, same shape as ``profile``
        The averaged elevations [m].
    """
    y = check_signal("profile", profile)
    dx = check_positive("dx", dx)
    half = 0.5 * _check_length(length)
    if half == 0.0:
        return y.copy()
    q = int(np.floor(half / dx))  # x + L/2 lies in interval q (fraction f) after each sample
    f = half / dx - q
    pad = [(0, 0)] * (y.ndim - 1) + [(q + 2, q + 2)]
    z = np.pad(y, pad, mode="edge")
    # the integral from the first padded sample to each sample, exact for a piecewise-linear z
    steps = 0.5 * dx * (z[..., 1:] + z[..., :-1])
    integral = np.concatenate([np.zeros(z.shape[:-1] + (1,)), np.cumsum(steps, axis=-1)], axis=-1)

    k = np.arange(y.shape[-1]) + q + 2  # the original samples in the padded record

    def integral_to(j, s):
        """The integral up to s [m] past padded sample j, for each original sample."""
        a, b = z[..., j], z[..., j + 1]
        return integral[..., j] + a * s + 0.5 * (b - a) * s * s / dx

    upper = integral_to(k + q, f * dx)  # x + L/2 = x_{k+q} + f dx
    lower = integral_to(k - q - 1, (1.0 - f) * dx)  # x - L/2 = x_{k-q-1} + (1 - f) dx
    return (upper - lower) / (2.0 * half)


def undo_footprint(felt, dx: float, length: float) -> np.ndarray:
    """The road itself from the road a tyre felt, wherever the footprint can be undone.

    A regularised inverse of :func:`footprint_transfer` in the wavenumber domain: the gain is
    1 / sinc(n L) up to n_c = 1 / (:data:`UNDONE_WAVELENGTH` L), tapers (raised cosine) to 1
    between n_c and 1.25 n_c, and is 1 above: wavelengths shorter than about 2 L stay as the tyre
    felt them. The record is mirrored at both ends before the transform, so that its ends do
    not wrap onto each other.

    Parameters
    ----------
    felt : array_like, shape (n_signals, n_points) or (n_points,)
        Elevations [m] of the road the tyre felt, on a uniform grid.
    dx : float
        Grid step [m].
    length : float
        Contact length L [m]; 0 returns ``felt``.

    Returns
    -------
    ndarray, same shape as ``felt``
        The road [m].
    """
    y = check_signal("felt", felt)
    dx = check_positive("dx", dx)
    length = _check_length(length)
    if length == 0.0:
        return y.copy()
    n_points = y.shape[-1]
    mirrored = np.concatenate([y, y[..., ::-1]], axis=-1)  # even extension: no jump at the ends
    n = np.fft.rfftfreq(mirrored.shape[-1], dx)
    n_c = 1.0 / (UNDONE_WAVELENGTH * length)
    weight = np.clip((n - n_c) / ((_TAPER - 1.0) * n_c), 0.0, 1.0)
    weight = 0.5 * (1.0 + np.cos(np.pi * weight))  # 1 below n_c, 0 above 1.25 n_c
    transfer = np.where(weight > 0, footprint_transfer(n, length), 1.0)
    gain = weight / transfer + (1.0 - weight)
    out = np.fft.irfft(np.fft.rfft(mirrored, axis=-1) * gain, mirrored.shape[-1], axis=-1)
    return out[..., :n_points]
