"""Wheel inputs from road tracks: front wheels at x, rear wheels at x - wheelbase."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadss.core.validation import check_positive
from roadss.road.distance import distance_from_speed, speed_profile
from roadss.road.iso8608 import RoadProfile, generate_road
from roadss.vehicle.models import group_matrix
from roadss.vehicle.params import FullCarParams

__all__ = ["WheelExcitation", "wheel_inputs", "paper_excitation", "reduced_inputs"]

INPUT_NAMES = ("road_fl", "road_fr", "road_rl", "road_rr")


@dataclass(frozen=True)
class WheelExcitation:
    """Road elevation under the four wheels over time.

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        Time [s].
    inputs : ndarray, shape (4, n_time)
        Elevation under each wheel [m], in the order of ``input_names``.
    distance : ndarray, shape (n_time,)
        Position of the front axle along the profile [m].
    speed : float or ndarray, shape (n_time,)
        Speed [m/s], constant or per sample.
    wheelbase : float
        Front-to-rear axle distance [m].
    left, right : RoadProfile
        The two wheel tracks.
    input_names : tuple of str
        ``road_fl``, ``road_fr``, ``road_rl``, ``road_rr``.
    """

    time: np.ndarray
    inputs: np.ndarray
    distance: np.ndarray
    speed: float | np.ndarray
    wheelbase: float
    left: RoadProfile
    right: RoadProfile
    input_names: tuple = INPUT_NAMES


def wheel_inputs(
    left: RoadProfile,
    right: RoadProfile,
    fs: float,
    speed,
    wheelbase: float,
    duration: float = None,
) -> WheelExcitation:
    """Sample the tracks under the four wheels at a constant or varying speed.

    The rear axle starts at distance 0 and the front axle at ``wheelbase``; both read the profile
    by linear interpolation in distance, so a rear wheel reads exactly what the front wheel read
    when it was at the same place (a fractional delay, ``wheelbase / speed`` at constant speed,
    no rounding to samples).

    Parameters
    ----------
    left, right : RoadProfile
        Left and right wheel tracks on the same distance grid.
    fs : float
        Sample rate [Hz], > 0.
    speed : float or array_like, shape (n_time,)
        Vehicle speed [m/s], > 0; an array gives the speed of every sample (its length sets the
        record, distance is its trapezoidal integral).
    wheelbase : float
        Front-to-rear axle distance [m], > 0.
    duration : float, optional
        Record length [s] at constant speed; default the longest the tracks allow. Not with a
        speed array.

    Returns
    -------
    WheelExcitation
        Time, the four wheel inputs and the tracks they were read from.
    """
    for name, value in (("wheelbase", wheelbase), ("fs", fs)):
        check_positive(name, value)
    if not (isinstance(left, RoadProfile) and isinstance(right, RoadProfile)):
        raise TypeError("left and right must be RoadProfile objects")
    if left.distance.shape != right.distance.shape or not np.allclose(
        left.distance, right.distance
    ):
        raise ValueError("left and right must share one distance grid")
    road_length = left.distance[-1] - wheelbase
    if road_length <= 0:
        raise ValueError(
            f"tracks of {left.distance[-1]:.3g} m are shorter than the wheelbase {wheelbase} m"
        )
    if np.ndim(speed) == 0:
        speed = check_positive("speed", speed)
        available = road_length / speed
        duration = available if duration is None else check_positive("duration", duration)
        if duration > available + 1e-12:
            raise ValueError(
                f"duration {duration} s needs {duration * speed + wheelbase:.1f} m of road, "
                f"the tracks hold {left.distance[-1]:.1f} m"
            )
        t = np.arange(int(np.floor(duration * fs + 1e-9)) + 1) / fs
        x_rear = speed * t
    else:
        if duration is not None:
            raise ValueError(
                "duration must be None with a speed array: the array's length sets the record"
            )
        speed = speed_profile(speed, np.size(speed))
        t = np.arange(speed.size) / fs
        x_rear = distance_from_speed(speed, fs)
        if x_rear[-1] > road_length + 1e-9:
            raise ValueError(
                f"the speed profile covers {x_rear[-1] + wheelbase:.1f} m of road, "
                f"the tracks hold {left.distance[-1]:.1f} m"
            )
    x_front = x_rear + wheelbase
    u = np.vstack(
        [
            np.interp(x_front, left.distance, left.elevation),
            np.interp(x_front, right.distance, right.elevation),
            np.interp(x_rear, left.distance, left.elevation),
            np.interp(x_rear, right.distance, right.elevation),
        ]
    )
    return WheelExcitation(t, u, x_front, speed, float(wheelbase), left, right)


def paper_excitation(
    road_class: str,
    speed=15.0,
    duration: float = None,
    fs: float = 500.0,
    random_state=None,
    wheelbase: float = None,
    dx: float = 0.02,
    method: str = "spectral",
    convention: str = "iso",
    amplitudes: str = "fixed",
) -> WheelExcitation:
    """The paper's four-wheel scheme: right track of class X, left track another realisation.

    Excitation 1 (front right) and 2 (front left) are independent realisations of the class;
    excitations 3 and 4 (rear left, rear right) are the fronts delayed by wheelbase/speed.

    Parameters
    ----------
    road_class : str
        ISO class letter.
    speed : float or array_like, shape (n_time,)
        Speed [m/s] (the paper: 15), or the speed of every sample (see :func:`wheel_inputs`).
    duration : float, optional
        Record length [s] at constant speed (default 60); not with a speed array.
    fs : float
        Sample rate [Hz].
    random_state : int, numpy.random.Generator or None
        Randomness; the two tracks use independent child streams.
    wheelbase : float, optional
        Default: the paper's full car, a1 + a2 = 2.87 m.
    dx : float
        Profile sample spacing [m].
    method : {"spectral", "shaping", "shaping-paper"}
        Profile generator (see :func:`roadss.road.iso8608.generate_road`).
    convention : {"iso", "paper"}
        Class value table.
    amplitudes : {"fixed", "random"}
        Spectral synthesis: fixed or Rayleigh amplitudes (see
        :func:`roadss.road.iso8608.generate_spectral`).

    Returns
    -------
    WheelExcitation
        Time, the four wheel inputs and the two tracks.
    """
    wheelbase = (
        FullCarParams().wheelbase if wheelbase is None else check_positive("wheelbase", wheelbase)
    )
    check_positive("fs", fs)
    if np.ndim(speed) == 0:
        duration = 60.0 if duration is None else check_positive("duration", duration)
        travel = check_positive("speed", speed) * duration
    else:  # wheel_inputs refuses a duration with a speed array
        travel = distance_from_speed(speed, fs)[-1]
    length = travel + wheelbase + 2 * dx
    right_seed, left_seed = np.random.default_rng(random_state).spawn(2)
    options = dict(method=method, convention=convention, amplitudes=amplitudes)
    right = generate_road(road_class, length, dx, right_seed, **options)
    left = generate_road(road_class, length, dx, left_seed, **options)
    return wheel_inputs(left, right, fs, speed, wheelbase, duration)


def reduced_inputs(inputs, model: str) -> np.ndarray:
    """Reduced-model road inputs as the paper defines them: means of full-car wheel inputs.

    Parameters
    ----------
    inputs : array_like, shape (4, n)
        Wheel inputs fl, fr, rl, rr [m].
    model : {"quarter", "pitch", "roll", "full"}
        Quarter: mean of four; pitch: front, rear; roll: left, right; full: unchanged.

    Returns
    -------
    ndarray, shape (n_roads, n)
        The model's road inputs [m].
    """
    u = np.asarray(inputs, dtype=float)
    if u.ndim != 2 or u.shape[0] != 4:
        raise ValueError(f"inputs must have shape (4, n_time), got {u.shape}")
    return group_matrix(model) @ u
