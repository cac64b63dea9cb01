"""What real sensors and loggers do to a drive, for simulations that measure what they cost.

An accelerometer off the centre of gravity, more body accelerometers, gyros and wheel
accelerometers, a speed channel off scale, channels late, gains off. Applied to a simulated
drive before its noise (:func:`~roadss.simulation.drives.simulate_drive` ``effects=``,
``roadss simulate --accelerometer [NAME=]X,Y --gyros --wheel-accelerometers --speed-scale S
--delay CHANNEL=S --gain CHANNEL=F``), so that a user can measure what their own car and logger
cost. Conventions:

- an accelerometer at ``(x, y)`` [m] from the centre of gravity (x forward, y left) reads the
  body's vertical acceleration there, ``z'' + x theta'' + y phi''`` (the corner convention of
  :mod:`roadss.vehicle.models`: pitch positive nose-up, roll positive left side up), computed
  here from the heave, pitch and roll accelerations at the centre of gravity;
- gyros read ``pitch_rate``, ``roll_rate`` [rad/s]; wheel accelerometers ``wheel_acc_<corner>``;
- a speed channel with scale ``s`` reads ``s`` times the true speed (a tyre's rolling radius, a
  GPS speed's bias); 1 is right;
- a channel ``d`` seconds late reads at time t what happened at t - d (CAN messages that arrive
  late); the value before the record's start is held at the first sample;
- a channel with gain ``g`` reads ``g`` times the truth (a calibration off).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roadss.io.sensors import GYRO_COLUMNS, WHEEL_ACC_COLUMNS
from roadss.vehicle.accelerometers import BODY_ACC, check_positions

__all__ = ["SensorEffects", "apply_sensor_effects"]


@dataclass(frozen=True)
class SensorEffects:
    """What the sensors of a drive get wrong.

    Attributes
    ----------
    accelerometer : (float, float)
        Where ``body_acc`` is measured [m from the centre of gravity: forward, left].
    accelerometers : dict
        More body accelerometers, ``{"body_acc_<k>": (x, y)}`` [m], each written as a channel.
    gyros : bool
        Write ``pitch_rate`` and ``roll_rate`` [rad/s].
    wheel_accelerometers : bool
        Write ``wheel_acc_fl`` ... ``wheel_acc_rr`` [m/s^2].
    speed_scale : float or None
        Scale of a ``speed`` channel written with the drive (None: no speed channel).
    delays : dict
        ``{channel: seconds late}`` (>= 0).
    gains : dict
        ``{channel: factor}`` (> 0).
    """

    accelerometer: tuple = (0.0, 0.0)
    speed_scale: float = None
    delays: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)
    accelerometers: dict = field(default_factory=dict)
    gyros: bool = False
    wheel_accelerometers: bool = False

    def __post_init__(self):
        x, y = (float(v) for v in self.accelerometer)
        if not (np.isfinite(x) and np.isfinite(y)):
            raise ValueError(
                f"accelerometer: expected a finite (x, y) [m], got {self.accelerometer!r}"
            )
        object.__setattr__(self, "accelerometer", (x, y))
        placed = check_positions(self.accelerometers, "accelerometers")
        if BODY_ACC in placed:
            raise ValueError("accelerometers: body_acc is placed by accelerometer=, not here")
        object.__setattr__(self, "accelerometers", placed)
        if self.speed_scale is not None and not (0.5 < self.speed_scale < 2.0):
            raise ValueError(f"speed_scale: expected a factor near 1, got {self.speed_scale!r}")
        for name, seconds in self.delays.items():
            if not (np.isfinite(seconds) and seconds >= 0):
                raise ValueError(f"delays[{name!r}]: expected seconds >= 0, got {seconds!r}")
        for name, gain in self.gains.items():
            if not (np.isfinite(gain) and gain > 0):
                raise ValueError(f"gains[{name!r}]: expected a factor > 0, got {gain!r}")

    @property
    def added_channels(self) -> tuple:
        """The channels written besides ``body_acc`` and the deflections, in order."""
        return (
            tuple(self.accelerometers)
            + (GYRO_COLUMNS if self.gyros else ())
            + (WHEEL_ACC_COLUMNS if self.wheel_accelerometers else ())
        )

    @property
    def none(self) -> bool:
        """Whether the sensors are exact and no channel is added."""
        return (
            not self.added_channels
            and self.accelerometer == (0.0, 0.0)
            and self.speed_scale is None
            and not any(self.delays.values())
            and all(g == 1.0 for g in self.gains.values())
        )


def apply_sensor_effects(time, signals, names, angular, effects: SensorEffects):
    """The channels as the sensors read them.

    Parameters
    ----------
    time : ndarray [s], shape (n_time,)
        Sample times, uniform.
    signals : ndarray, shape (n_channels, n_time)
        The true channels ``names`` (SI).
    names : sequence of str
        Their names (``body_acc``, ``defl_fl``, ...); a body accelerometer of
        ``effects.accelerometers`` holds the vertical acceleration at the centre of gravity,
        moved here to its place as ``body_acc`` is to its own.
    angular : ndarray [rad/s^2], shape (2, n_time)
        The body's pitch and roll accelerations at the same times.
    effects : SensorEffects
        What to apply.

    Returns
    -------
    ndarray, shape (n_channels, n_time)
        The channels read.
    """
    names = list(names)
    unknown = sorted((set(effects.delays) | set(effects.gains)) - set(names))
    if unknown:
        raise ValueError(
            f"delays, gains: no channel {unknown[0]!r}; the channels: {', '.join(names)}"
        )
    out = np.array(signals, dtype=float, copy=True)
    for name, (x, y) in {BODY_ACC: effects.accelerometer, **effects.accelerometers}.items():
        if name in names:
            out[names.index(name)] += x * angular[0] + y * angular[1]
    for name, seconds in effects.delays.items():
        i = names.index(name)
        out[i] = np.interp(time - seconds, time, out[i])  # held at the first sample before it
    for name, gain in effects.gains.items():
        out[names.index(name)] *= gain
    return out
