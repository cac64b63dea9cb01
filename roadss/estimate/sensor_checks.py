"""Sanity checks of sensor data before estimation: channel signs by the model, units by magnitude.

Signs: the full-car model, driven by an ISO road, predicts how the channels move together (a
deflection and the body acceleration are related by the suspension's dynamics). A channel whose
sign is the opposite of the convention (suspension deflection = body corner - wheel, positive
in rebound; accelerations up-positive) fits the model far worse than the same channel negated:
the check compares the innovation log-likelihood of the data as given with the data with one
channel negated, and flips the best channel while that gains more than
:data:`SIGN_MARGIN` nats per sample. Negating every channel at once leaves the likelihood
unchanged (the road comes out negated), so a flipped body accelerometer and four flipped
deflections look alike; the accelerometer's gravity reading, when it is still in the data, tells
them apart.

Units: magnitudes far outside those of a car on a road, read as SI, name the likely mistake
(time in ms, deflections in mm, speed in km/h).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import signal

from roadss.core.validation import DataWarning
from roadss.filter import SteadyStateFilter, augment, noise_floor
from roadss.io.sensors import SensorData, observation_set
from roadss.road.iso8608 import class_gd_n0
from roadss.vehicle import full_car

__all__ = ["SIGN_MARGIN", "SignCheck", "check_signs", "check_units", "flip_channels"]

#: Per-sample log-likelihood gain [nats] that flipping a channel must bring to be reported. It
#: lies between what negating a correct channel costs or a flipped one gains on drives of
#: randomised cars and how far the gain wanders on channels the model cannot explain (white
#: noise), measured in :doc:`/own_data`.
SIGN_MARGIN = 0.2

_GRAVITY = 9.81  # m/s^2: what an up-pointing accelerometer reads at rest

#: Magnitudes that SI data from a car on a road never reach, and the mistake they suggest.
_LIMITS = {
    "defl": (0.3, "m", "deflections in mm (or cm)?"),  # rms [m]: suspension travel is ~0.2 m
    "acc": (100.0, "m/s^2", "accelerations in mm/s^2?"),  # rms [m/s^2] after removing the mean
    "speed": (90.0, "m/s", "speed in km/h (or mph)?"),  # max [m/s] = 324 km/h
}
_MIN_FS = 20.0  # Hz: the wheel-hop mode (~10 Hz) needs more


@dataclass(frozen=True)
class SignCheck:
    """Result of :func:`check_signs`.

    Attributes
    ----------
    flipped : tuple of str
        Channels whose sign is the opposite of the convention, in the order they were found.
    gains : dict
        Per-sample log-likelihood gain [nats] of negating each channel of the data as given
        (negative: the channel's sign fits the model).
    ambiguous : bool
        True when the finding is the body accelerometer alone and the data carry no gravity
        reading: then every deflection may be flipped instead.
    """

    flipped: tuple
    gains: dict
    ambiguous: bool

    def message(self) -> str:
        """What is wrong, and how to fix it, in one line.

        Returns
        -------
        str
            Empty when no channel is flipped.
        """
        if not self.flipped:
            return ""
        flags = " ".join(f"--flip {c}" for c in self.flipped)
        names = ", ".join(self.flipped)
        text = (
            f"channel(s) {names} have the opposite sign to the convention (deflection = body "
            f"corner - wheel, accelerations up-positive): the model fits them negated far "
            f"better; give {flags}"
        )
        if self.ambiguous:
            text += (
                " (or, if body_acc is right, the four deflections are compression-positive: "
                "--flip defl_fl --flip defl_fr --flip defl_rl --flip defl_rr)"
            )
        return text


def flip_channels(sensors, channels):
    """A copy of ``sensors`` with the named channels negated.

    Parameters
    ----------
    sensors : SensorData
        Sensor data.
    channels : sequence of str
        Channel names, e.g. ``("defl_fl",)``.

    Returns
    -------
    SensorData
        The same data with those channels' signs changed.
    """
    unknown = [c for c in channels if c not in sensors.names]
    if unknown:
        raise ValueError(
            f"flip names {', '.join(map(repr, unknown))}, not channels of the data; "
            f"channels: {', '.join(sensors.names)}"
        )
    sign = np.array([-1.0 if n in channels else 1.0 for n in sensors.names])
    return SensorData(sensors.time, sensors.signals * sign[:, None], sensors.names, sensors.speed)


def _log_likelihoods(ss, z, names):
    """Log-likelihood per sample of ``z`` as given and with each channel negated."""
    n = z.shape[1]
    base = ss.log_likelihood(z, ss.filter(z)) / n
    gains = {}
    for i, name in enumerate(names):
        zi = z.copy()
        zi[i] *= -1.0
        gains[name] = ss.log_likelihood(zi, ss.filter(zi)) / n - base
    return gains


def check_signs(sensors, speed, max_samples: int = 30_000, params=None) -> SignCheck:
    """Find channels whose sign is the opposite of the convention, by the full-car model.

    Parameters
    ----------
    sensors : SensorData
        Full-car sensor data.
    speed : float or array_like, shape (n_time,)
        Vehicle speed [m/s] (its mean sets the road model's time scale).
    max_samples : int
        The check uses at most this many samples from the start of the record (the evidence
        grows with the record; 30 000 samples is 150 s at 200 Hz).
    params : FullCarParams, optional
        The car (default: the paper's).

    Returns
    -------
    SignCheck
        The flipped channels (none when the signs fit), the evidence and whether it is
        ambiguous.
    """
    obs = observation_set(sensors, "full")
    z = signal.detrend(obs.signals[:, :max_samples], axis=1, type="linear")
    fs = sensors.fs
    aug = augment(full_car(params), obs.names, fs, float(np.mean(speed)), class_gd_n0("C"))
    R = np.diag(np.maximum(noise_floor(z, fs), 1e-3 * z.var(axis=1)))
    ss = SteadyStateFilter(aug, R)
    names = list(obs.names)
    first = gains = _log_likelihoods(ss, z, names)
    flipped = []
    while gains and max(gains.values()) > SIGN_MARGIN:
        worst = max(gains, key=gains.get)
        flipped.append(worst)
        z[names.index(worst)] *= -1.0
        gains = {k: v for k, v in _log_likelihoods(ss, z, names).items() if k not in flipped}
    ambiguous = False
    if flipped == ["body_acc"]:
        mean = float(np.mean(sensors["body_acc"]))
        if abs(mean - _GRAVITY) < 2.0:  # the accelerometer points up: the deflections are flipped
            flipped = [n for n in names if n.startswith("defl_")]
        elif abs(mean + _GRAVITY) >= 2.0:  # no gravity reading: either explanation
            ambiguous = True
    return SignCheck(tuple(flipped), first, ambiguous)


def check_units(sensors) -> None:
    """Refuse sensor data whose magnitudes say a unit is wrong.

    Raises ``ValueError`` naming the channel, its magnitude and the likely mistake: a sample
    rate under 20 Hz (time in ms?), deflections of more than 0.3 m rms (mm?), accelerations of
    more than 100 m/s^2 rms (mm/s^2?); warns when the speed exceeds 90 m/s (km/h?).

    Parameters
    ----------
    sensors : SensorData
        Sensor data in SI units.
    """
    if sensors.fs < _MIN_FS:
        step = 1.0 / sensors.fs
        raise ValueError(
            f"time steps of {step:g} s ({sensors.fs:.3g} Hz) are too slow for a car's "
            f"wheel-hop mode (~10 Hz; at least {_MIN_FS:g} Hz needed): is time in ms?"
        )
    for name, x in zip(sensors.names, sensors.signals):
        kind = "defl" if name.startswith("defl") else "acc" if name.endswith("_acc") else None
        if kind is None:
            continue
        limit, unit, hint = _LIMITS[kind]
        rms = float(np.std(x))
        if rms > limit:
            raise ValueError(
                f"channel {name!r} has an rms of {rms:.4g} {unit}, more than a car on a "
                f"road gives ({limit:g} {unit}): {hint}"
            )
    if sensors.speed is not None:
        limit, unit, hint = _LIMITS["speed"]
        top = float(np.max(sensors.speed))
        if top > limit:
            warnings.warn(
                f"speed reaches {top:.4g} {unit} ({top * 3.6:.0f} km/h): {hint}",
                DataWarning,
                stacklevel=2,
            )
