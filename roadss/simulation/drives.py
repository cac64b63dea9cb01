"""Test data for a user's car: a drive over an ISO road or a measured profile, as files.

The car (a vehicle file's, nonlinear or not) is simulated by
:func:`roadss.simulation.nonlinear.simulate_nonlinear` at an internal rate of at least
:data:`INTERNAL_RATE` (a whole multiple of the output rate), and the sensors are its samples at
the output rate: what an ideal data logger would record. The record starts in steady state:
``settle`` seconds are simulated first and dropped (over a measured profile they are its first
``settle x speed`` metres).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadss.core.files import atomic_path, write_columns
from roadss.core.validation import check_positive
from roadss.io.sensors import SensorData
from roadss.road import paper_excitation, wheel_inputs
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.simulation.scenario import noise_stream
from roadss.simulation.sensor_effects import SensorEffects, apply_sensor_effects
from roadss.vehicle import vehicle_template

__all__ = ["INTERNAL_RATE", "Drive", "check_drive_vehicle", "simulate_drive", "vehicle_drive"]

#: Lowest internal simulation rate [Hz]: the scheme's RMS error is small there (measured in
#: :doc:`/own_vehicle`, ``tests/test_nonlinear_simulation.py``).
INTERNAL_RATE = 2000.0
#: Most internal samples of one drive (about 4 GB of states and outputs).
MAX_SAMPLES = 10_000_000
TRUTH_NAMES = ("road_fl", "road_fr", "road_rl", "road_rr")


@dataclass(frozen=True)
class Drive:
    """A simulated drive: what the sensors read and the road under the wheels.

    Attributes
    ----------
    sensors : SensorData
        ``body_acc``, ``defl_fl`` ... ``defl_rr`` (noisy when asked), time from 0.
    roads : ndarray, shape (4, n_time)
        Road elevation [m] under the wheels fl, fr, rl, rr.
    """

    sensors: object
    roads: np.ndarray

    def write(self, out) -> tuple:
        """Write ``out/sensors.csv`` (the sensor schema) and ``out/truth.csv``.

        Both are written to temporary names first and renamed only when both are complete.

        Parameters
        ----------
        out : str or Path
            Output folder (created if missing).

        Returns
        -------
        tuple of Path
            The two files.
        """
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise ValueError(f"--out {str(out)!r} is a file; expected a folder")
        sensors_path, truth_path = out / "sensors.csv", out / "truth.csv"
        roads = {"time": self.sensors.time, **dict(zip(TRUTH_NAMES, self.roads))}
        with atomic_path(sensors_path) as tmp_sensors, atomic_path(truth_path) as tmp_truth:
            self.sensors.to_csv(tmp_sensors)
            write_columns(tmp_truth, roads, 10)
        return sensors_path, truth_path


def _check_size(seconds, rate):
    if seconds * rate > MAX_SAMPLES:
        raise ValueError(
            f"the drive needs {seconds * rate:.3g} samples at the internal {rate:g} Hz, more "
            f"than {MAX_SAMPLES:.0e}: simulate shorter drives"
        )


def simulate_drive(
    vehicle=None,
    road_class: str = "C",
    seed: int = 1,
    tracks=None,
    speed: float = 15.0,
    duration: float = None,
    fs: float = 500.0,
    snr_db: float = None,
    settle: float = 3.0,
    amplitudes: str = "fixed",
    effects: SensorEffects = None,
) -> Drive:
    """Simulate a full car driving at constant speed over an ISO road or given tracks.

    Parameters
    ----------
    vehicle : Vehicle, optional
        A full-car vehicle file's car (:func:`roadss.vehicle.files.read_vehicle`); default
        the paper's car.
    road_class : str
        ISO 8608 class of the two tracks (:func:`roadss.road.excitation.paper_excitation`),
        when ``tracks`` is not given.
    seed : int
        Randomness of the tracks and of the sensor noise.
    tracks : (RoadProfile, RoadProfile), optional
        Left and right tracks on one distance grid (a measured profile); the first
        ``settle x speed`` metres are the run-up.
    speed : float
        Speed [m/s].
    duration : float, optional
        Record length [s] after the run-up; default 60 s, or all the tracks allow.
    fs : float
        Output sample rate [Hz].
    snr_db : float, optional
        Gaussian sensor noise on every channel [dB]; none when omitted.
    settle : float
        Run-up simulated and dropped [s].
    amplitudes : {"fixed", "random"}
        Harmonic amplitudes of an ISO road (:func:`roadss.road.iso8608.generate_spectral`).
    effects : SensorEffects, optional
        What the sensors get wrong, applied before the noise
        (:mod:`roadss.simulation.sensor_effects`); exact sensors when omitted.

    Returns
    -------
    Drive
        The sensors and the roads under the wheels.

    Examples
    --------
    >>> drive = simulate_drive(duration=2.0, fs=200.0)
    >>> drive.sensors.names[:2], drive.roads.shape
    (('body_acc', 'defl_fl'), (4, 401))
    """
    vehicle = vehicle_template("full") if vehicle is None else vehicle
    if vehicle.model != "full":
        raise ValueError(
            f"vehicle describes a {vehicle.model} car; a drive's sensors are a full car's "
            "(write one with roadss vehicle template --model full)"
        )
    check_positive("speed", speed)
    check_positive("fs", fs)
    if not settle >= 0:
        raise ValueError(f"settle must be >= 0 s, got {settle!r}")
    over = int(np.ceil(INTERNAL_RATE / fs))
    rate = fs * over
    wheelbase = vehicle.params().wheelbase
    if tracks is None:
        duration = 60.0 if duration is None else check_positive("duration", duration)
        _check_size(duration + settle, rate)
        exc = paper_excitation(
            road_class,
            speed=speed,
            duration=duration + settle,
            fs=rate,
            random_state=seed,
            wheelbase=wheelbase,
            amplitudes=amplitudes,
        )
    else:
        left, right = tracks
        if duration is not None:
            duration = check_positive("duration", duration) + settle
        _check_size((left.distance[-1] - wheelbase) / speed if duration is None else duration, rate)
        exc = wheel_inputs(left, right, rate, speed, wheelbase, duration)
    n_settle = int(round(settle * rate))
    n_keep = (exc.time.size - 1 - n_settle) // over + 1
    if n_keep < 2:
        raise ValueError(
            f"the tracks leave no record after the {settle} s run-up at {speed} m/s "
            f"({left.distance[-1]:.1f} m of road, wheelbase {wheelbase:.2f} m)"
        )
    res = simulate_nonlinear(vehicle, exc.time, exc.inputs)
    keep = slice(n_settle, n_settle + (n_keep - 1) * over + 1, over)
    full = SensorData.from_simulation(res)
    signals, speed_channel = full.signals[:, keep], None
    time = np.arange(signals.shape[1]) / fs
    if effects is not None:
        angular = np.vstack([res["pitch_acc"][keep], res["roll_acc"][keep]])
        signals = apply_sensor_effects(time, signals, full.names, angular, effects)
        if effects.speed_scale is not None:
            speed_channel = np.full(time.size, speed * effects.speed_scale)
    sensors = SensorData(time, signals, full.names, speed_channel)
    if snr_db is not None:
        sensors = sensors.with_noise(snr_db, random_state=noise_stream(seed))
    return Drive(sensors, exc.inputs[:, keep])


def check_drive_vehicle(vehicle, models, what: str, models_full: str) -> None:
    """Refuse a vehicle file that a study's or comparison's drives cannot use.

    Their drives are a full car's and estimated on the full-car model only.

    Parameters
    ----------
    vehicle : Vehicle
        The file's car.
    models : sequence of str
        The models estimated.
    what : str
        What is configured, for the message (e.g. ``"a study"``).
    models_full : str
        How that configuration spells the full model alone (e.g. ``'models = ["full"]'``).
    """
    if vehicle.model != "full" or tuple(models) != ("full",):
        raise ValueError(
            f"vehicle describes a {vehicle.model} car; {what} with a vehicle file needs a "
            f"full car and {models_full}"
        )


def vehicle_drive(vehicle, road_class: str, seed: int, settings, mass_factor=1.0, snr_db=None):
    """A study's or comparison's drive of ``vehicle``, as :func:`~roadss.simulation.scenario.drive`.

    Parameters
    ----------
    vehicle : Vehicle
        The nominal car (full model).
    road_class : str
        ISO class letter.
    seed : int
        Scenario seed: the tracks and the sensor noise.
    settings : DriveSettings
        Record length, run-up, sample rate, speed, road amplitudes.
    mass_factor : float
        Sprung mass and inertias of the real car times this factor.
    snr_db : float, optional
        Sensor noise [dB]; none when omitted.

    Returns
    -------
    sensors : SensorData
        The sensors.
    roads : ndarray, shape (4, n_time)
        Road under the wheels fl, fr, rl, rr [m].
    """
    f = check_positive("mass_factor", mass_factor)
    real = dataclasses.replace(
        vehicle, values={**vehicle.values, **{k: f * vehicle.values[k] for k in ("ms", "ix", "iy")}}
    )
    result = simulate_drive(
        real,
        road_class,
        seed,
        speed=settings.speed,
        duration=settings.duration,
        fs=settings.fs,
        snr_db=snr_db,
        settle=settings.settle,
        amplitudes=settings.road_amplitudes,
    )
    return result.sensors, result.roads
