"""Time and distance along a drive: speed profiles, distance travelled, uniform-distance grids."""

from __future__ import annotations

import numpy as np

from roadss.core.validation import check_positive, check_signal

__all__ = [
    "STANDSTILL",
    "speed_profile",
    "standstill_floor",
    "distance_from_speed",
    "to_uniform_distance",
    "along_distance",
]

#: Speed [m/s] under which a car stands still. A measured speed of 0 (a stop at a junction:
#: every logger's speed channel reads it) is read at this speed, so that the distance grows
#: strictly along the drive; a minute stood adds 6 cm.
STANDSTILL = 0.001


def speed_profile(speed, n_time: int) -> np.ndarray:
    """Speed per sample: a constant broadcast to ``n_time`` samples, or a checked array.

    Parameters
    ----------
    speed : float or array_like, shape (n_time,)
        Speed [m/s], > 0 everywhere.
    n_time : int
        Number of samples.

    Returns
    -------
    ndarray, shape (n_time,)
        Speed of every sample [m/s].
    """
    if np.ndim(speed) == 0:
        return np.full(n_time, check_positive("speed", speed))
    v = check_signal("speed", speed, ndim=1)
    if v.size != n_time:
        raise ValueError(
            f"speed must be a number or hold one value per sample ({n_time}), got {v.size}"
        )
    if np.any(v <= 0):
        i = int(np.argmax(v <= 0))
        raise ValueError(f"speed must be > 0 everywhere, got {float(v[i]):g} at sample {i}")
    return v


def standstill_floor(speed, name: str = "speed") -> np.ndarray:
    """A measured speed with its standstill's samples at :data:`STANDSTILL`.

    Parameters
    ----------
    speed : array_like, shape (n_time,)
        Measured speed [m/s], >= 0 (a car that stops reads 0; a negative speed, reversing, is
        refused: the model drives forwards; and so is a car that never moves).
    name : str
        What the speed is called in the error (a column, a channel).

    Returns
    -------
    ndarray, shape (n_time,)
        The speed, at least :data:`STANDSTILL` [m/s].
    """
    v = check_signal(name, speed, ndim=1)
    if np.any(v < 0):
        i = int(np.argmax(v < 0))
        raise ValueError(
            f"{name} must be >= 0 (m/s; the model drives forwards), got {float(v[i]):g} at "
            f"sample {i}"
        )
    if np.all(v < STANDSTILL):
        raise ValueError(f"{name} is 0 throughout: the car never moves, so no road is measured")
    return np.maximum(v, STANDSTILL)


def distance_from_speed(speed, fs: float) -> np.ndarray:
    """Distance travelled [m] from the first sample: the trapezoidal integral of the speed.

    Parameters
    ----------
    speed : array_like, shape (n_time,)
        Speed [m/s], > 0.
    fs : float
        Sample rate [Hz].

    Returns
    -------
    ndarray, shape (n_time,)
        Strictly increasing, starting at 0.
    """
    check_positive("fs", fs)
    v = speed_profile(speed, np.size(speed))
    out = np.zeros(v.size)
    np.cumsum(0.5 * (v[1:] + v[:-1]) / fs, out=out[1:])
    return out


def to_uniform_distance(distance, signals, dx: float = None):
    """Resample signals given at increasing distances onto a uniform distance grid.

    Linear interpolation; the grid starts at ``distance[0]`` and ends at or before
    ``distance[-1]``.

    Parameters
    ----------
    distance : array_like, shape (n_time,)
        Strictly increasing distance of each sample [m].
    signals : array_like, shape (n_signals, n_time) or (n_time,)
        Signals (e.g. road elevations [m]).
    dx : float, optional
        Grid step [m]; default the mean step of ``distance``.

    Returns
    -------
    grid : ndarray, shape (n_grid,)
        Distances [m].
    resampled : ndarray, shape (n_signals, n_grid) or (n_grid,)
        The signals on the grid.
    """
    d = check_signal("distance", distance, ndim=1)
    if np.any(np.diff(d) <= 0):
        raise ValueError("distance must be strictly increasing")
    x = check_signal("signals", signals)
    if x.shape[-1] != d.size:
        raise ValueError(
            f"signals must have {d.size} samples along the last axis, got {x.shape[-1]}"
        )
    span = d[-1] - d[0]
    dx = span / (d.size - 1) if dx is None else check_positive("dx", dx)
    grid = d[0] + dx * np.arange(int(np.floor(span / dx * (1 + 1e-12))) + 1)
    rows = np.atleast_2d(x)
    out = np.vstack([np.interp(grid, d, r) for r in rows])
    return grid, out if x.ndim == 2 else out[0]


def along_distance(signals, fs: float, speed):
    """Signals sampled in time, put on a uniform distance grid of step mean speed / fs.

    At constant speed the samples already are uniform in distance and are returned as they are.

    Parameters
    ----------
    signals : array_like, shape (n_signals, n_time) or (n_time,)
        Signals sampled at ``fs`` (e.g. estimated road elevations [m]).
    fs : float
        Sample rate [Hz].
    speed : float or array_like, shape (n_time,)
        Speed [m/s].

    Returns
    -------
    dx : float
        Grid step [m].
    resampled : ndarray, shape (n_signals, n_grid) or (n_grid,)
        The signals on the grid.
    """
    check_positive("fs", fs)
    x = np.asarray(signals, dtype=float)
    if np.ndim(speed) == 0:
        return check_positive("speed", speed) / fs, x
    v = speed_profile(speed, x.shape[-1])
    dx = float(v.mean()) / fs
    return dx, to_uniform_distance(distance_from_speed(v, fs), x, dx)[1]
