"""Test data for a user's car: a drive over an ISO road or a measured profile, as files.

The car (a vehicle file's, nonlinear or not) is simulated by
:func:`roadss.simulation.nonlinear.simulate_nonlinear` at an internal rate of at least
:data:`INTERNAL_RATE` (a whole multiple of the output rate), and the sensors are its samples at
the output rate: what an ideal data logger would record. The record starts in steady state:
``settle`` seconds are simulated first and dropped (over a measured profile they are its first
``settle x speed`` metres).

The tyres: a vehicle file's contact lengths (``tyre_contact_front``, ``tyre_contact_rear``)
make each wheel feel the road averaged over its footprint
(:func:`~roadss.road.footprint.footprint_average`), and ``lift_off`` makes the tyres unilateral
(:mod:`roadss.vehicle.tyre_contact`). ``truth.csv`` holds the road itself, not the road felt.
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
from roadss.road.footprint import footprint_average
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
        ``body_acc``, ``defl_fl`` ... ``defl_rr`` and the channels the effects add (noisy
        when asked), time from 0.
    roads : ndarray, shape (4, n_time)
        Road elevation [m] under the wheels fl, fr, rl, rr.
    tyre_forces : ndarray, shape (4, n_time), optional
        A drive with ``lift_off``: each tyre's force on its wheel [N], static load included; 0
        where the wheel is off the road. Not written to the files.
    """

    sensors: object
    roads: np.ndarray
    tyre_forces: np.ndarray = None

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
    lift_off: bool = False,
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
        What the sensors get wrong and which they are, applied before the noise
        (:mod:`roadss.simulation.sensor_effects`); exact sensors when omitted. The
        accelerometers sit where the effects place them; without effects, where the vehicle's
        ``sensors`` (its ``[sensors]`` table) place them.
    lift_off : bool
        Unilateral tyres: a tyre's force never pulls, its wheel leaves the road instead
        (:mod:`roadss.vehicle.tyre_contact`); False: linear tyres that hold on to the road.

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
    if effects is None and vehicle.sensors:
        others = {k: v for k, v in vehicle.sensors.items() if k != "body_acc"}
        at = vehicle.sensors.get("body_acc", (0.0, 0.0))
        effects = SensorEffects(at, accelerometers=others)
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
    # the body's motion at the centre of gravity: the effects place the accelerometers
    felt = _felt_roads(vehicle, exc.inputs, speed / rate)
    res = simulate_nonlinear(
        dataclasses.replace(vehicle, sensors={}), exc.time, felt, lift_off=lift_off
    )
    keep = slice(n_settle, n_settle + (n_keep - 1) * over + 1, over)
    added = () if effects is None else effects.added_channels
    full = SensorData.from_simulation(res, [c for c in added if c not in effects.accelerometers])
    signals, names, speed_channel = full.signals[:, keep], full.names, None
    time = np.arange(signals.shape[1]) / fs
    if effects is not None:
        # more body accelerometers: the centre of gravity's acceleration, placed by the effects
        at_cg = np.repeat(res["body_acc"][keep][None], len(effects.accelerometers), axis=0)
        signals, names = np.vstack([signals, at_cg]), names + tuple(effects.accelerometers)
        angular = np.vstack([res["pitch_acc"][keep], res["roll_acc"][keep]])
        signals = apply_sensor_effects(time, signals, names, angular, effects)
        if effects.speed_scale is not None:
            speed_channel = np.full(time.size, speed * effects.speed_scale)
    sensors = SensorData(time, signals, names, speed_channel)
    if snr_db is not None:
        sensors = sensors.with_noise(snr_db, random_state=noise_stream(seed))
    forces = None
    if lift_off:
        forces = np.vstack([res[f"tyre_force_{c}"][keep] for c in ("fl", "fr", "rl", "rr")])
    return Drive(sensors, exc.inputs[:, keep], forces)


def _felt_roads(vehicle, roads, dx):
    """The roads under the wheels fl, fr, rl, rr as their footprints feel them (step dx [m])."""
    felt = np.array(roads, dtype=float, copy=True)
    for rows, tyre in (((0, 1), "kt_front"), ((2, 3), "kt_rear")):
        length = vehicle.contact_length(tyre)
        if length > 0:
            felt[list(rows)] = footprint_average(felt[list(rows)], dx, length)
    return felt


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
