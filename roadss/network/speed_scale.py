"""The speed channel's scale, measured against the distance the GPS fixes travelled on the roads.

A wheel-speed channel reads the distance the tyre's rolling radius gives: a worn or
under-inflated tyre, or another size than the one the car was calibrated for, makes it read 1-3 %
high or low, and the estimated profile is then stretched by as much (its wavelengths, so its
IRI, by about half of it: docs/real_cars.rst). The map-matched GPS trace gives the same distance
independently: over each matched run, the distance travelled along the roads between its first
and last fix (the ``travelled`` of :class:`~roadss.network.matching.MatchedTrace`) against the
speed channel's integral over the same time. The scale is the ratio of the sums over the runs
of 200 m or more (a long run weighs as its length). Its standard deviation comes from the runs'
scatter about it when there are three runs or more, and otherwise from the matched distance's
own error at each end of a run (:data:`END_ERROR`).

A scale is applied (:func:`speed_scale`'s ``significant``) when it differs from 1 by more than
three standard deviations and by more than :data:`SMALLEST`: below that the GPS's own systematic
errors (a receiver's bias, the road's digitisation) are of the same size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["END_ERROR", "MIN_RUN", "SMALLEST", "SpeedScale", "speed_scale"]

#: Shortest run used [m].
MIN_RUN = 200.0
#: Standard deviation of a run's matched distance at each of its ends [m]: of the order of the
#: fixes' noise, 3 m at 1 Hz (the matcher's smoothing makes it smaller).
END_ERROR = 3.0
#: Smallest scale error corrected (relative).
SMALLEST = 0.003


@dataclass(frozen=True)
class SpeedScale:
    """The speed channel's scale against the GPS distance (:func:`speed_scale`).

    Attributes
    ----------
    scale : float
        True distance over the speed channel's (multiply the speed by it); NaN without a run.
    sigma : float
        Its standard deviation.
    km : float
        Matched distance the scale rests on [km].
    runs : int
        Matched runs used.
    significant : bool
        Whether the scale is different enough from 1 to be applied.
    """

    scale: float
    sigma: float
    km: float
    runs: int
    significant: bool

    def describe(self) -> str:
        """One line for a warning: how far off the speed channel reads, and on what.

        Returns
        -------
        str
            As ``"the speed channel reads +2.0 % against the GPS distance ..."``.
        """
        off = 1.0 / self.scale - 1.0
        return (
            f"the speed channel reads {100 * off:+.1f} % against the GPS distance along the roads "
            f"({self.km:.1f} km in {self.runs} runs, +-{200 * self.sigma:.1f} % at 95 %)"
        )


def speed_scale(matched, time, speed) -> SpeedScale:
    """The speed channel's scale, from a drive's map-matched GPS fixes.

    Parameters
    ----------
    matched : MatchedTrace
        The drive's fixes matched to the network
        (:meth:`~roadss.network.matching.MapMatcher.match`).
    time : array_like [s], shape (n,)
        The sensors' sample times (the fixes' clock).
    speed : array_like [m/s], shape (n,)
        The speed channel at those times.

    Returns
    -------
    SpeedScale
        NaN scale and no correction when no run reaches :data:`MIN_RUN`.
    """
    time = np.asarray(time, dtype=float)
    speed = np.asarray(speed, dtype=float)
    if time.shape != speed.shape or time.ndim != 1:
        raise ValueError(
            f"time and speed: expected 1-D arrays of one length, got {time.shape}, {speed.shape}"
        )
    distance = np.concatenate([[0.0], np.cumsum(np.diff(time) * 0.5 * (speed[1:] + speed[:-1]))])
    gps, channel = [], []
    for run in np.unique(matched.run[matched.run >= 0]):
        fixes = np.flatnonzero(matched.run == run)
        first, last = fixes[0], fixes[-1]
        t0, t1 = matched.time[first], matched.time[last]
        if t0 < time[0] or t1 > time[-1]:
            continue
        travelled = matched.travelled[last] - matched.travelled[first]
        if not np.isfinite(travelled) or travelled < MIN_RUN:
            continue
        gps.append(travelled)
        channel.append(float(np.diff(np.interp([t0, t1], time, distance))[0]))
    gps, channel = np.asarray(gps), np.asarray(channel)
    if gps.size == 0 or channel.sum() <= 0:
        return SpeedScale(float("nan"), float("nan"), 0.0, 0, False)
    scale = gps.sum() / channel.sum()
    if gps.size >= 3:  # the runs' scatter about the scale, each weighing as its length
        residual = gps - scale * channel
        sigma = np.sqrt(np.sum(residual**2) * gps.size / (gps.size - 1)) / channel.sum()
    else:
        sigma = END_ERROR * np.sqrt(2.0 * gps.size) / channel.sum()
    error = abs(scale - 1.0)
    significant = bool(error > 3.0 * sigma and error > SMALLEST)
    km = float(gps.sum() / 1000)
    return SpeedScale(float(scale), float(sigma), km, int(gps.size), significant)
