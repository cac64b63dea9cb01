"""Sanity checks of sensor data before estimation: units and signs.

Units: magnitudes far outside those of a car on a road, read as SI, name the likely mistake
(time in ms, deflections in mm, speed in km/h) (:func:`check_units`). A unit mistake that keeps
a plausible magnitude (an accelerometer in g, deflections in cm) breaks the relation that the
car's dynamics impose between the accelerations and the deflections: the full-car model fits
the channel rescaled far better, as it fits a flipped channel negated
(:func:`check_unit_scale`).

Layout and speed: :mod:`roadss.estimate.wheelbase_checks`.

Signs: the full-car model, driven by an ISO road, predicts how the channels move together (a
deflection and the body acceleration are related by the suspension's dynamics). A channel whose
sign is the opposite of the convention (suspension deflection = body corner - wheel, positive
in rebound; accelerations up-positive) fits the model far worse than the same channel negated:
the check compares the innovation log-likelihood of the data as given with the data with one
channel negated, and flips the best channel while that gains more than
:data:`SIGN_MARGIN` nats per sample (:func:`check_signs`). Negating every channel at once leaves
the likelihood unchanged (the road comes out negated), so a flipped body accelerometer and four
flipped deflections look alike; the accelerometer's gravity reading, when it is still in the
data, tells them apart. Channels a user negated (``flip``) are checked again: a flip the data do
not support is refused (:meth:`SignCheck.message`).

The measured margins, detection rates and costs are in :doc:`/own_data`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
from scipy import linalg, signal

from roadss.core.validation import DataWarning
from roadss.filter import SteadyStateFilter, augment, noise_floor
from roadss.io.sensors import DEFL_COLUMNS, WHEEL_ACC_COLUMNS, SensorData, observation_set
from roadss.road.iso8608 import class_gd_n0
from roadss.vehicle.accelerometers import is_body_accelerometer
from roadss.vehicle.models import build_model

__all__ = [
    "HIGH_PASS_FROM",
    "LOW_CUT",
    "MAX_SPEED",
    "SIGN_MARGIN",
    "UNIT_MARGIN",
    "SignCheck",
    "UnitCheck",
    "check_signs",
    "check_unit_scale",
    "check_units",
    "flip_channels",
    "undo_gains",
]

#: Per-sample log-likelihood gain [nats] that flipping a channel must bring to be reported. It
#: lies between what negating a correct channel costs or a flipped one gains on drives of
#: randomised cars and how far the gain wanders on channels the model cannot explain (white
#: noise), measured in :doc:`/own_data`.
SIGN_MARGIN = 0.2

#: Per-sample log-likelihood gain [nats] that converting a channel to another unit (g to m/s^2,
#: cm to m) must bring to be reported: between what the conversion costs on drives of randomised
#: cars in the right unit and what it gains in the wrong one (:doc:`/own_data`).
UNIT_MARGIN = 0.2

#: Cut-off [Hz] of the high-pass through which the model fits of the sign and unit checks read
#: the data. Below it lie a drive's quasi-static deflections, which no linear road model
#: explains: an asymmetric damper's jacking, which follows the road's roughness section by
#: section (bilinear cars of a fleet had 8 of 20 drives refused as sign-flipped without it),
#: a load that shifts; the signs and units show at the body and wheel modes, above 0.7 Hz.
LOW_CUT = 0.2

#: Shortest excerpt [s] that is high-passed: on shorter ones the filter lifts the negation
#: gains of channels the model cannot explain above :data:`SIGN_MARGIN` (white noise: up to
#: 0.61 nats per sample on 6 s at 100 Hz, 0.085 on 30 s, against 0.07 and 0.014 unfiltered),
#: and a damper's jacking needs roughness sections hundreds of metres long to show.
HIGH_PASS_FROM = 30.0

_GRAVITY = 9.81  # m/s^2: what an up-pointing accelerometer reads at rest
_G = 9.80665  # m/s^2 per g (standard gravity, as the channel maps convert it)

#: Magnitudes that SI data from a car on a road never reach, and the mistake they suggest.
_LIMITS = {
    "defl": (0.3, "m", "deflections in mm (or cm)?"),  # rms [m]: suspension travel is ~0.2 m
    "acc": (100.0, "m/s^2", "accelerations in mm/s^2?"),  # rms [m/s^2] after removing the mean
    "speed": (90.0, "m/s", "speed in km/h (or mph)?"),  # max [m/s] = 324 km/h
}
#: The highest speed [m/s] that SI data from a car on a road reach (324 km/h).
MAX_SPEED = _LIMITS["speed"][0]

_MIN_FS = 20.0  # Hz: the wheel-hop mode (~10 Hz) needs more

#: Unit mistakes that keep a plausible magnitude: (channels, factor to SI, unit, SI unit).
_UNIT_MISTAKES = (
    (("body_acc",), _G, "g", "m/s^2"),
    (WHEEL_ACC_COLUMNS, _G, "g", "m/s^2"),
    (("pitch_acc",), np.pi / 180.0, "deg/s^2", "rad/s^2"),
    (("roll_acc",), np.pi / 180.0, "deg/s^2", "rad/s^2"),
    (("pitch_rate",), np.pi / 180.0, "deg/s", "rad/s"),
    (("roll_rate",), np.pi / 180.0, "deg/s", "rad/s"),
    (DEFL_COLUMNS, 0.01, "cm", "m"),
)


def _accelerometer(name: str) -> bool:
    """Whether a channel is an accelerometer's (body, pitch, roll or wheel)."""
    return name.endswith("_acc") or is_body_accelerometer(name)


def _steadiest(speed, n_time: int, length: int) -> slice:
    """The excerpt of ``length`` samples whose speed varies least (relative standard deviation),
    among starts a quarter of an excerpt apart; the first one at a constant speed."""
    if np.ndim(speed) == 0 or n_time <= length:
        return slice(0, length)
    v = np.asarray(speed, dtype=float)
    starts = np.arange(0, n_time - length + 1, max(1, length // 4))
    total = np.concatenate([[0.0], np.cumsum(v)])
    squares = np.concatenate([[0.0], np.cumsum(v * v)])
    mean = (total[starts + length] - total[starts]) / length
    var = (squares[starts + length] - squares[starts]) / length - mean**2
    best = int(starts[np.argmin(np.sqrt(np.maximum(var, 0.0)) / mean)])
    return slice(best, best + length)


class _ModelFit:
    """The full-car model's innovation log-likelihood of the data, as given, rescaled or with
    channels negated (the data high-passed at :data:`LOW_CUT` when the excerpt is at least
    :data:`HIGH_PASS_FROM` long).

    Built once per drive: the road-augmented model at the drive's rate and mean speed, with a
    class C road (or the road level that gives the deflections' variance), and each channel's
    noise variance read off its high-frequency floor. A channel rescaled by c has its noise
    rescaled by c too (the same sensor in another unit). The filter is linear, so the
    innovations of the data with channel signs d are sum_i d_i e_i, e_i those of channel i
    alone: one filter pass per channel gives the log-likelihood of every sign pattern,
    -(d' Q d) / 2 + const with Q_ij = sum_k e_i' S^-1 e_j. The body accelerometers sit where
    ``accelerometers`` places them (:func:`~roadss.vehicle.models.build_model`).
    """

    def __init__(
        self, sensors, speed, params, max_samples, level_from_data=False, accelerometers=None
    ):
        # an excerpt of max_samples, before the channels are stacked: the same values (the
        # full model's observations are the channels themselves) without copying the record;
        # where the speed varies, the steadiest one, as the model holds one speed
        part = _steadiest(speed, sensors.time.size, max_samples)
        head = replace(
            sensors,
            time=sensors.time[part],
            signals=sensors.signals[:, part],
            speed=None if sensors.speed is None else sensors.speed[part],
        )
        obs = observation_set(head, "full")
        self.names = list(obs.names)
        excerpt_speed = speed[part] if np.ndim(speed) else speed
        fs, speed, gd = sensors.fs, float(np.mean(excerpt_speed)), class_gd_n0("C")
        self.z = signal.detrend(obs.signals, axis=1, type="linear")
        if self.z.shape[1] >= HIGH_PASS_FROM * fs:
            high_pass = signal.butter(2, LOW_CUT, "highpass", fs=fs, output="sos")
            self.z = signal.sosfiltfilt(high_pass, self.z, axis=1)
        car = build_model("full", params, accelerometers)
        self.noise = np.maximum(noise_floor(self.z, fs), 1e-3 * self.z.var(axis=1))
        self.aug = augment(car, obs.names, fs, speed, gd)
        if level_from_data:  # the road level whose deflection variance the data have
            P = linalg.solve_discrete_lyapunov(self.aug.F, self.aug.Q)
            model = np.einsum("ij,jk,ik->i", self.aug.H, P, self.aug.H)
            rows = [i for i, n in enumerate(self.names) if n.startswith("defl_")] or list(
                range(len(self.names))
            )
            seen = np.maximum(self.z.var(axis=1) - self.noise, 1e-3 * self.z.var(axis=1))
            ratio = float(np.median(seen[rows] / model[rows]))
            gd *= float(np.clip(ratio, 1e-4, 1e6))  # bounded: far beyond classes A and H
            self.aug = augment(car, obs.names, fs, speed, gd)
        self._grams = {}

    def gram(self, scale=None):
        """``(Q, const)`` of the data times ``scale``: per-sample log-likelihood of the signs
        d is ``(-(d' Q d) / 2 + const) / n_time`` (with the density's change of scale)."""
        key = None if scale is None else tuple(scale)
        if key not in self._grams:
            scale = np.ones(len(self.names)) if scale is None else np.asarray(scale, float)
            ss = SteadyStateFilter(self.aug, np.diag(self.noise * scale**2))
            z = self.z * scale[:, None]
            E = []
            for i in range(z.shape[0]):
                zi = np.zeros_like(z)
                zi[i] = z[i]
                E.append(ss.innovations(zi, ss.filter(zi)))
            E = np.array(E)  # (channel, n_z, n_time)
            SE = np.einsum("ab,jbk->jak", np.linalg.inv(ss.S), E)
            Q = np.einsum("iak,jak->ij", E, SE)
            n_z, n = z.shape
            const = -0.5 * n * (np.linalg.slogdet(ss.S)[1] + n_z * np.log(2 * np.pi))
            self._grams[key] = (Q, const + n * float(np.sum(np.log(np.abs(scale)))))
        return self._grams[key]

    def log_likelihood(self, signs, scale=None) -> np.ndarray:
        """Per-sample log-likelihood of the data times ``scale`` with channel signs ``signs``.

        ``signs`` is a vector of +-1 per channel, or an array of them (one pattern per row).
        """
        Q, const = self.gram(scale)
        d = np.atleast_2d(np.asarray(signs, dtype=float))
        ll = (-0.5 * np.einsum("pi,ij,pj->p", d, Q, d) + const) / self.z.shape[1]
        return ll if np.ndim(signs) > 1 else float(ll[0])

    def best_signs(self, scale=None) -> float:
        """Highest per-sample log-likelihood over every pattern of channel signs."""
        n_z = len(self.names)
        if n_z > 12:  # 2^12 patterns at most; more channels: greedy from the signs as given
            d = np.ones(n_z)
            while True:
                trial = np.where(np.eye(n_z, dtype=bool), -d, d)
                ll = self.log_likelihood(trial, scale)
                if ll.max() <= self.log_likelihood(d, scale):
                    return self.log_likelihood(d, scale)
                d = trial[int(np.argmax(ll))]
        patterns = 1.0 - 2.0 * ((np.arange(2 ** (n_z - 1))[:, None] >> np.arange(n_z)) & 1)
        return float(self.log_likelihood(patterns, scale).max())


# ----------------------------------------------------------------------------------- signs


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
    body_acc_mean : float or None
        Mean of ``body_acc`` as given [m/s^2] (+9.81 when it reads gravity pointing up).
    """

    flipped: tuple
    gains: dict
    ambiguous: bool
    body_acc_mean: float = None

    def message(self, given=()) -> str:
        """What is wrong, and how to fix it, in one line.

        Parameters
        ----------
        given : sequence of str
            Channels the user already negated (``flip``) before the check: the advice is then
            the flips that make the data consistent, and a given flip that the data do not
            support is named.

        Returns
        -------
        str
            Empty when no channel is flipped and every given flip is supported.
        """
        given = tuple(given)
        if not self.flipped:
            return self._unsupported(given)
        names = ", ".join(self.flipped)
        fits = (
            "the model fits them negated far better (deflection = body corner - wheel, "
            "accelerations up-positive)"
        )
        if given:
            net = [c for c in self.gains if (c in given) != (c in self.flipped)]
            undo = [c for c in self.flipped if c in given]
            text = (
                f"with {_flags(given)} given, channel(s) {names} still have the wrong sign: "
                f"{fits}; "
            )
            text += f"give {_flags(net)} instead" if net else f"drop {_flags(given)}"
            if undo:
                text += f" ({', '.join(undo)} had the right sign)"
        else:
            text = (
                f"channel(s) {names} have the opposite sign to the convention: {fits}; give "
                f"{_flags(self.flipped)}"
            )
        if self.ambiguous:
            text += (
                " (or, if body_acc is right, the four deflections are compression-positive: "
                f"{_flags(DEFL_COLUMNS)})"
            )
        if "roll_acc" in self.flipped:
            text += (
                " (or, if roll_acc is right, the left and right deflection columns are swapped: "
                "defl_fl <-> defl_fr and defl_rl <-> defl_rr, which fits the model alike)"
            )
        return text

    def _unsupported(self, given) -> str:
        """A given flip that the data do not support, or an empty string."""
        weak = [c for c in given if c in self.gains and self.gains[c] > -SIGN_MARGIN]
        if weak:
            gains = ", ".join(f"{c} {self.gains[c]:+.2g}" for c in weak)
            return (
                f"the data do not support {_flags(weak)}: negating the channel back changes the "
                f"model's log-likelihood by only {gains} nats per sample (a channel of the right "
                f"sign fits by more than {SIGN_MARGIN:g}); give only the flips the data need"
            )
        mean = self.body_acc_mean
        if "body_acc" in given and mean is not None and abs(mean + _GRAVITY) < 2.0:
            return (
                f"with --flip body_acc the accelerometer reads {mean:.3g} m/s^2 at rest: it "
                "pointed up and had the right sign; the data fit as well with the four "
                f"deflections compression-positive instead: give {_flags(DEFL_COLUMNS)} "
                "and not --flip body_acc"
            )
        return ""


def _flags(channels) -> str:
    return " ".join(f"--flip {c}" for c in channels)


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


def undo_gains(sensors, gains):
    """A copy of ``sensors`` with each channel divided by its known gain.

    Parameters
    ----------
    sensors : SensorData
        Sensor data.
    gains : dict
        ``{channel: gain}``, the factor each channel reads by (a vehicle file's ``[gains]``,
        :mod:`roadss.vehicle.channel_gains`); a channel the data lack is passed over (a drive
        need not carry every sensor of its car).

    Returns
    -------
    SensorData
        The data as right sensors would read them (``sensors`` itself without gains).
    """
    if not any(n in gains for n in sensors.names):
        return sensors
    gain = np.array([gains.get(n, 1.0) for n in sensors.names])
    return SensorData(sensors.time, sensors.signals / gain[:, None], sensors.names, sensors.speed)


def _negation_gains(fit, signs):
    """Log-likelihood gain per sample of negating each channel, from the signs ``signs``."""
    trial = np.where(np.eye(signs.size, dtype=bool), -signs, signs)
    gains = fit.log_likelihood(trial) - fit.log_likelihood(signs)
    return dict(zip(fit.names, map(float, gains)))


def check_signs(
    sensors, speed, max_samples: int = 30_000, params=None, accelerometers=None
) -> SignCheck:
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
    accelerometers : dict, optional
        ``{body accelerometer: (x, y)}`` [m]: where they sit (the vehicle file's
        ``[sensors]``; ``body_acc`` at the centre of gravity by default).

    Returns
    -------
    SignCheck
        The flipped channels (none when the signs fit), the evidence and whether it is
        ambiguous.
    """
    fit = _ModelFit(sensors, speed, params, max_samples, accelerometers=accelerometers)
    names = fit.names
    signs = np.ones(len(names))
    first = gains = _negation_gains(fit, signs)
    flipped = []
    while gains and max(gains.values()) > SIGN_MARGIN:
        worst = max(gains, key=gains.get)
        flipped.append(worst)
        signs[names.index(worst)] *= -1.0
        gains = {k: v for k, v in _negation_gains(fit, signs).items() if k not in flipped}
    ambiguous = False
    mean = float(np.mean(sensors["body_acc"])) if "body_acc" in sensors.names else None
    if flipped == ["body_acc"]:
        if abs(mean - _GRAVITY) < 2.0:  # the accelerometer points up: the deflections are flipped
            flipped = [n for n in names if n.startswith("defl_")]
        elif abs(mean + _GRAVITY) >= 2.0:  # no gravity reading: either explanation
            ambiguous = True
    return SignCheck(tuple(flipped), first, ambiguous, mean)


# ----------------------------------------------------------------------------------- units


@dataclass(frozen=True)
class UnitCheck:
    """Result of :func:`check_unit_scale`.

    Attributes
    ----------
    findings : tuple
        ``(channels, factor, unit, si_unit)`` of each unit mistake found: the channels read in
        ``unit`` and ``factor`` converts them to ``si_unit``.
    gains : dict
        Per-sample log-likelihood gain [nats] of converting each candidate, keyed by
        ``"<channels> in <unit>"`` (negative: the channels are in SI units).
    means : dict
        Mean of each accelerometer channel as given (gravity, if the sensor reports it, is
        1 in g and 9.81 in m/s^2).
    """

    findings: tuple
    gains: dict
    means: dict

    def message(self) -> str:
        """The unit mistakes found, and how to fix them, in one line.

        Returns
        -------
        str
            Empty when the units fit.
        """
        parts = []
        for channels, factor, unit, si in self.findings:
            key = _unit_key(channels, unit)
            names = ", ".join(channels)
            text = (
                f"channel(s) {names} look like {unit}, not {si}: the car's dynamics tie the "
                f"channels to each other, and the model fits them times {factor:.4g} far "
                f"better ({self.gains[key]:+.3g} nats per sample)"
            )
            gravity = [c for c in channels if abs(abs(self.means.get(c, 0.0)) - 1.0) < 0.1]
            if unit == "g" and gravity:
                text += f"; {gravity[0]} reads {self.means[gravity[0]]:.3g} at rest: 1 g in g"
            parts.append(
                text + f"; convert them to {si} (multiply by {factor:.6g}, or read the file "
                f'through a channel map that gives unit = "{unit}": --channels)'
            )
        return "; ".join(parts)


def _unit_key(channels, unit) -> str:
    if tuple(channels) == DEFL_COLUMNS:
        return f"deflections in {unit}"
    if tuple(channels) == WHEEL_ACC_COLUMNS:
        return f"wheel accelerations in {unit}"
    return f"{'+'.join(channels)} in {unit}"


def check_unit_scale(
    sensors, speed, max_samples: int = 5_000, params=None, accelerometers=None
) -> UnitCheck:
    """Find channels in a unit that keeps a plausible magnitude, by the full-car model.

    The candidates are an accelerometer in g (each body accelerometer, the ``wheel_acc_*``
    together), ``pitch_acc`` or ``roll_acc`` in deg/s^2, a gyro in deg/s, and the deflections
    in cm. Each is converted to SI
    and the innovation log-likelihood (with the density's change of scale) compared with the
    data as given, each side taken with its best pattern of channel signs (a unit mistake may
    come with sign mistakes, and a sign search in the wrong unit finds wrong flips); the best
    conversion is reported while it gains more than :data:`UNIT_MARGIN` nats per sample, both
    over the data as given and over the data converted by ten times more or less (the unit's
    factor must be where the data fit best: channels the model cannot explain, such as white
    noise, fit better the more they are scaled, towards no unit in particular).

    Parameters
    ----------
    sensors : SensorData
        Full-car sensor data.
    speed : float or array_like, shape (n_time,)
        Vehicle speed [m/s] (its mean sets the road model's time scale).
    max_samples : int
        The check uses at most this many samples from the start of the record.
    params : FullCarParams, optional
        The car (default: the paper's).
    accelerometers : dict, optional
        ``{body accelerometer: (x, y)}`` [m]: where they sit (as :func:`check_signs`).

    Returns
    -------
    UnitCheck
        The unit mistakes found (none when the units fit) and the evidence.
    """
    fit = _ModelFit(
        sensors, speed, params, max_samples, level_from_data=True, accelerometers=accelerometers
    )
    names = fit.names
    others = tuple(
        ((n,), _G, "g", "m/s^2") for n in names if n != "body_acc" and is_body_accelerometer(n)
    )
    candidates = [
        (tuple(c for c in channels if c in names), factor, unit, si)
        for channels, factor, unit, si in _UNIT_MISTAKES + others
        if any(c in names for c in channels)
    ]
    candidates = [c for c in candidates if c[0]]
    means = {n: float(np.mean(sensors[n])) for n in names if _accelerometer(n)}
    scale = np.ones(len(names))
    found, first = [], None
    while candidates:
        base = fit.best_signs(None if not found else scale)
        gains = {}
        for channels, factor, unit, _ in candidates:
            trial = scale * _conversion(names, channels, factor)
            gains[_unit_key(channels, unit)] = fit.best_signs(trial) - base
        first = gains if first is None else first
        key = max(gains, key=gains.get)
        if gains[key] <= UNIT_MARGIN:
            break
        best = next(c for c in candidates if _unit_key(c[0], c[2]) == key)
        # the unit's factor must be where the data fit, not a step towards a scale the model
        # prefers for other reasons (data it cannot explain fit better the more they are scaled)
        near = max(
            fit.best_signs(scale * _conversion(names, best[0], best[1] * m)) for m in (0.1, 10.0)
        )
        if gains[key] + base - near <= UNIT_MARGIN:
            break
        found.append(best)
        scale = scale * _conversion(names, best[0], best[1])
        candidates = [c for c in candidates if c is not best and not set(c[0]) & set(best[0])]
    return UnitCheck(tuple(found), first or {}, means)


def _conversion(names, channels, factor) -> np.ndarray:
    """Per-channel factors that convert ``channels`` by ``factor``, relative to the deflections.

    The model's road level is set from the deflections' variance, and the likelihood also
    depends on the data's overall level: converting the deflections would move the road's level
    with them. So the deflections stay as they are, and deflections in another unit are tried
    as the accelerations converted the other way.
    """
    out = np.ones(len(names))
    if set(channels) <= set(DEFL_COLUMNS):
        out[[i for i, n in enumerate(names) if not n.startswith("defl_")]] = 1.0 / factor
    else:
        out[[names.index(c) for c in channels]] = factor
    return out


def check_units(sensors, speed=None) -> None:
    """Refuse sensor data whose magnitudes say a unit is wrong.

    Raises ``ValueError`` naming the channel, its magnitude and the likely mistake: a sample
    rate under 20 Hz (time in ms?), deflections of more than 0.3 m rms (mm?), accelerations of
    more than 100 m/s^2 rms (mm/s^2?); warns when the speed column or the given speed exceeds
    90 m/s (km/h?).

    Parameters
    ----------
    sensors : SensorData
        Sensor data in SI units.
    speed : float, optional
        A speed given by the user [m/s], checked as the speed column is.
    """
    if sensors.fs < _MIN_FS:
        step = 1.0 / sensors.fs
        raise ValueError(
            f"time steps of {step:g} s ({sensors.fs:.3g} Hz) are too slow for a car's "
            f"wheel-hop mode (~10 Hz; at least {_MIN_FS:g} Hz needed): is time in ms?"
        )
    for name, x in zip(sensors.names, sensors.signals):
        kind = "defl" if name.startswith("defl") else "acc" if _accelerometer(name) else None
        if kind is None:
            continue
        limit, unit, hint = _LIMITS[kind]
        rms = float(np.std(x))
        if rms > limit:
            raise ValueError(
                f"channel {name!r} has an rms of {rms:.4g} {unit}, more than a car on a "
                f"road gives ({limit:g} {unit}): {hint}"
            )
    limit, unit, hint = _LIMITS["speed"]
    if speed is not None and np.ndim(speed) == 0 and float(speed) > limit:
        warnings.warn(
            f"speed {float(speed):.4g} {unit} ({float(speed) * 3.6:.0f} km/h) is more than a "
            f"car drives ({limit:g} {unit}): {hint}",
            DataWarning,
            stacklevel=2,
        )
    if sensors.speed is not None:
        top = float(np.max(sensors.speed))
        if top > limit:
            warnings.warn(
                f"speed reaches {top:.4g} {unit} ({top * 3.6:.0f} km/h): {hint}",
                DataWarning,
                stacklevel=2,
            )
