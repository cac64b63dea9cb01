"""Channels that arrive late: each channel's time offset against a reference, from the car.

A logger on a CAN bus stamps each message when it arrives: a deflection sensor's message may
come milliseconds after the accelerometer's, and the channels are then out of step by as much.
The road is unknown, so a delay common to every channel cannot be seen; the car ties the
channels to each other (the body's acceleration is the suspension's forces, which the
deflections and their rates give), so the delays between them can. Each channel's delay
against :func:`reference_channel` is the one that makes the record most likely under the car's
model: the Whittle likelihood of the record's Hann-tapered transform Z, each channel advanced
by its delay d (Z_s exp(i w d_s)), with covariance Sigma = T S T^H + R per frequency (T the
car's transfer from its four wheels' roads, independent here so that the wheelbase's lag and
the speed's scale play no part; S the road spectrum at class C's level: the delays barely
depend on it; R the measurement noise). Only the quadratic form depends on the delays,

    Q(d) = sum_f u^H Sigma^-1 u,   u_s = Z_s exp(i w d_s),

summed band by band of :data:`GROUP` Hz (the cross-products Z Z^H of a band added, the model
and the phase taken at its centre), minimised by BFGS with its gradient in closed form, first
on the frequencies below :data:`COARSE_TOP` (whose phase does not wrap within
:data:`MAX_DELAY`), then on the whole band from there; the standard deviations from Q's Hessian
times the taper's variance factor.

It needs the car described: the paper's car standing in for one within +-25 % reads delays up
to 2 ms off (measured in :doc:`/real_cars`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage, optimize

from roadss.core.resampling import band_factor, decimate
from roadss.filter.preview import road_spectrum, road_transfer
from roadss.filter.road_level import tapered_spectrum
from roadss.road.iso8608 import class_gd_n0
from roadss.vehicle.models import VehicleModel

__all__ = [
    "BAND",
    "COARSE_TOP",
    "GROUP",
    "MAX_DELAY",
    "SMALLEST",
    "ChannelDelays",
    "channel_delays",
    "reference_channel",
]

#: Frequencies [Hz] read: above the record's drift, up to where the wheel hop's response has
#: given way to noise.
BAND = (0.5, 60.0)
#: Top [Hz] of the first, coarse fit: one period there is longer than twice :data:`MAX_DELAY`.
COARSE_TOP = 8.0
#: Width [Hz] of the bands whose cross-products are summed: the delays' phase changes across
#: one by at most pi GROUP MAX_DELAY (0.04 rad).
GROUP = 0.25
#: Largest delay [s] looked for: a few messages of a 100 Hz bus.
MAX_DELAY = 0.05
#: Smallest delay [s] corrected: above the delays' bias on randomised cars described
#: (0.15 ms, :doc:`/real_cars`), and a tenth of a sample at 200 Hz.
SMALLEST = 5e-4
_RATE = 250.0  # the record is read at about this rate [Hz]


def reference_channel(names) -> str:
    """The channel the others' delays are counted from.

    ``body_acc`` when measured, else the first channel.

    Parameters
    ----------
    names : sequence of str
        The measured outputs.

    Returns
    -------
    str
        The reference's name.
    """
    return "body_acc" if "body_acc" in names else names[0]


@dataclass(frozen=True)
class ChannelDelays:
    """Each channel's time offset against a reference (:func:`channel_delays`).

    Attributes
    ----------
    reference : str
        The channel the delays are counted from.
    delays : dict
        ``{channel: seconds}``: how much later than the reference each channel reads what
        happened (negative: earlier); the reference's is 0.
    sigmas : dict
        Their standard deviations [s].
    significant : tuple of str
        The channels whose delay is more than three standard deviations and
        :data:`SMALLEST` from 0.
    applied : bool
        Whether the estimate ran on the channels shifted back by their delays.
    """

    reference: str
    delays: dict
    sigmas: dict
    significant: tuple
    applied: bool = False

    def describe(self) -> str:
        """One line for a warning: which channels are late, by how much.

        Returns
        -------
        str
            As ``"defl_rl 4.0 ms late, defl_rr 3.9 ms late against body_acc (+-0.2 ms at
            95 %)"``.
        """
        parts = [
            f"{name} {1e3 * abs(self.delays[name]):.2g} ms "
            f"{'late' if self.delays[name] > 0 else 'early'}"
            for name in self.significant
        ]
        spread = 2e3 * max(self.sigmas[name] for name in self.significant)
        return f"{', '.join(parts)} against {self.reference} (+-{spread:.1g} ms at 95 %)"

    def to_dict(self) -> dict:
        """JSON-ready: ``reference``, ``delays_s``, ``sigmas_s``, ``significant``, ``applied``.

        Returns
        -------
        dict
            The attributes as plain Python values.
        """
        return {
            "reference": self.reference,
            "delays_s": {k: float(v) for k, v in self.delays.items()},
            "sigmas_s": {k: float(v) for k, v in self.sigmas.items()},
            "significant": list(self.significant),
            "applied": bool(self.applied),
        }

    def shift(self, z, fs: float) -> np.ndarray:
        """The channels shifted back by their significant delays, onto the reference's time.

        Parameters
        ----------
        z : array_like, shape (n_channels, n_time)
            The channels, in the order of ``delays``.
        fs : float
            Sample rate [Hz].

        Returns
        -------
        ndarray, shape (n_channels, n_time)
            Channel s at time t reads what it read at t + its delay (cubic splines; the
            first and last values held beyond the record).
        """
        out = np.array(z, dtype=float)
        for i, name in enumerate(self.delays):
            if name in self.significant:
                out[i] = ndimage.shift(out[i], -self.delays[name] * fs, order=3, mode="nearest")
        return out


def channel_delays(
    z, names, fs: float, speed: float, model: VehicleModel, R, n_low: float = 0.011
) -> ChannelDelays:
    """Each channel's delay against the reference, by the car's model.

    Parameters
    ----------
    z : array_like, shape (n_channels, n_time)
        The measured outputs, detrended.
    names : sequence of str
        Their names: outputs of ``model``.
    fs : float
        Sample rate [Hz].
    speed : float
        Speed [m/s] (the mean at a varying speed: only the road spectrum's shape depends on it).
    model : VehicleModel
        The car (linear).
    R : array_like, shape (n_channels, n_channels)
        Measurement-noise covariance per sample at ``fs``.
    n_low : float
        Shaping-filter cut-off [cycles/m].

    Returns
    -------
    ChannelDelays
        The delays; ``significant`` empty when every channel is in step.
    """
    names = tuple(names)
    reference = reference_channel(names)
    free = [i for i, name in enumerate(names) if name != reference]
    top = min(BAND[1], 0.4 * fs)
    q = max(1, min(int(fs // _RATE), band_factor(fs, top)))
    zq = decimate(np.asarray(z, dtype=float), q, fs, top)
    fq = fs / q
    Z, omega, variance_factor = tapered_spectrum(zq, fq, (BAND[0], min(top, 0.4 * fq)))
    # the record's cross-products summed over bands of GROUP Hz: the model and the delays'
    # phase barely change across one, and a long drive costs what a minute does
    group = np.floor((omega - omega[0]) / (2 * np.pi * GROUP)).astype(int)
    counts = np.bincount(group)
    centre = np.bincount(group, omega) / np.maximum(counts, 1)
    products = np.zeros((counts.size, len(names), len(names)), dtype=complex)
    np.add.at(products, group, Z[:, :, None] * np.conj(Z[:, None, :]))  # Z_s conj(Z_t)
    keep = counts > 0
    centre, products = centre[keep], products[keep]
    T = road_transfer(model, names, centre)
    road = road_spectrum(centre, speed, class_gd_n0("C"), n_low, fq)
    sigma = np.einsum("fsi,f,fti->fst", T, road, np.conj(T)) + np.asarray(R)[None] / q
    weights = np.linalg.inv(sigma) * np.swapaxes(products, 1, 2)  # A_st M_ts

    def form(x, rows):
        """Q and its gradient in the free delays x [ms], on the bands ``rows``."""
        d = np.zeros(len(names))
        d[free] = 1e-3 * x
        w = centre[rows]
        phase = np.exp(1j * w[:, None, None] * (d[None, None, :] - d[None, :, None]))
        E = weights[rows] * phase  # E_st = A_st M_ts exp(i w (d_t - d_s))
        gradient = np.real(1j * w[:, None] * (E.sum(axis=1) - E.sum(axis=2))).sum(axis=0)
        return float(np.real(E.sum())), 1e-3 * gradient[free]

    bound = [(-1e3 * MAX_DELAY, 1e3 * MAX_DELAY)] * len(free)
    x = np.zeros(len(free))
    for rows in (centre <= 2 * np.pi * COARSE_TOP, slice(None)):
        x = optimize.minimize(form, x, args=(rows,), jac=True, method="L-BFGS-B", bounds=bound).x
    step = 1e-3  # [ms]
    hessian = np.array(
        [
            (form(x + step * e, slice(None))[1] - form(x - step * e, slice(None))[1]) / (2 * step)
            for e in np.eye(len(free))
        ]
    )
    covariance = variance_factor * np.linalg.inv(0.5 * (hessian + hessian.T))
    delays = dict.fromkeys(names, 0.0)
    sigmas = dict.fromkeys(names, 0.0)
    for k, i in enumerate(free):
        delays[names[i]] = float(1e-3 * x[k])
        sigmas[names[i]] = float(1e-3 * np.sqrt(max(covariance[k, k], 0.0)))
    significant = tuple(
        name for name in names if abs(delays[name]) > max(3.0 * sigmas[name], SMALLEST)
    )
    return ChannelDelays(reference, delays, sigmas, significant)
