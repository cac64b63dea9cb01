"""Sensor data: the CSV schema, the paper's observation sets, and measurement noise at a given SNR.

CSV schema (one row per sample): ``time`` [s], ``body_acc`` [m/s^2] (the body's vertical
acceleration, at the centre of gravity unless the vehicle file places it), ``defl_fl``,
``defl_fr``, ``defl_rl``, ``defl_rr`` [m] (body corner - wheel); optional ``pitch_acc``,
``roll_acc`` [rad/s^2], ``wheel_acc_fl`` ... ``wheel_acc_rr`` [m/s^2] (wheel accelerometers),
``pitch_rate``, ``roll_rate`` [rad/s] (gyros), more body accelerometers ``body_acc_<k>`` [m/s^2]
(``body_acc_2``, ``body_acc_fl``, ...: each where the vehicle file's ``[sensors]`` table places
it, :mod:`roadss.vehicle.accelerometers`; a file carries values, not positions), and ``speed``
[m/s] (>= 0: a stop's 0 is read as :data:`~roadss.road.distance.STANDSTILL`) when the speed
varies along the drive. A car without deflection sensors may give the
four wheel accelerations instead of the four deflections (full model only).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadss.core.files import atomic_path, write_columns
from roadss.core.validation import check_signal
from roadss.road.distance import speed_profile, standstill_floor
from roadss.vehicle.accelerometers import is_body_accelerometer
from roadss.vehicle.models import FULL_CORNERS, group_matrix

__all__ = [
    "REQUIRED_COLUMNS",
    "OPTIONAL_COLUMNS",
    "SPEED_COLUMN",
    "SensorData",
    "Observations",
    "observation_set",
    "add_noise",
    "read_sensor_csv",
    "MIN_DURATION_S",
    "GYRO_COLUMNS",
    "is_optional_column",
]

DEFL_COLUMNS = tuple(f"defl_{c}" for c in FULL_CORNERS)
WHEEL_ACC_COLUMNS = tuple(f"wheel_acc_{c}" for c in FULL_CORNERS)
REQUIRED_COLUMNS = ("time", "body_acc") + DEFL_COLUMNS
GYRO_COLUMNS = ("pitch_rate", "roll_rate")
OPTIONAL_COLUMNS = ("pitch_acc", "roll_acc") + WHEEL_ACC_COLUMNS + GYRO_COLUMNS
SPEED_COLUMN = "speed"
MIN_DURATION_S = 2.0


def is_optional_column(name: str) -> bool:
    """Whether ``name`` is an optional channel.

    One of ``OPTIONAL_COLUMNS``, or a body accelerometer besides ``body_acc``
    (``body_acc_<k>``).

    Parameters
    ----------
    name : str
        A column name.

    Returns
    -------
    bool
        True for ``pitch_rate``, ``wheel_acc_fl``, ``body_acc_2``, ...
    """
    return name in OPTIONAL_COLUMNS or (name != "body_acc" and is_body_accelerometer(name))


def _optional(names) -> list:
    """The optional channels among ``names``: :data:`OPTIONAL_COLUMNS` in that order, then the
    other body accelerometers in the order of ``names``."""
    names = list(names)
    return [c for c in OPTIONAL_COLUMNS if c in names] + [
        c for c in names if c not in OPTIONAL_COLUMNS and is_optional_column(c)
    ]


@dataclass(frozen=True)
class SensorData:
    """Measured (or simulated) full-car sensor signals.

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        Time [s], uniform.
    signals : ndarray, shape (n_channels, n_time)
        Channels in the order of ``names`` (SI units of each channel).
    names : tuple of str
        ``body_acc``, ``defl_fl`` ... ``defl_rr`` when measured, then any optional channels.
    speed : ndarray, shape (n_time,) or None
        Speed [m/s] when it was measured.
    """

    time: np.ndarray
    signals: np.ndarray
    names: tuple
    speed: np.ndarray = None

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise KeyError(f"{name!r} is not a channel; channels: {', '.join(self.names)}")
        return self.signals[self.names.index(name)]

    @property
    def fs(self) -> float:
        """Sample rate [Hz]."""
        return 1.0 / float(self.time[1] - self.time[0])

    @classmethod
    def from_simulation(cls, result, optional=(), speed=None) -> "SensorData":
        """Sensor channels of a full-car :class:`~roadss.simulation.linear.SimulationResult`.

        Parameters
        ----------
        result : SimulationResult
            Full-car simulation.
        optional : sequence of str
            Optional channels to keep (:func:`is_optional_column`; outputs of the result).
        speed : array_like, shape (n_time,), optional
            Speed of every sample [m/s], kept as ``speed``.
        """
        names = REQUIRED_COLUMNS[1:] + tuple(optional)
        for n in names:
            if n not in result.output_names:
                raise ValueError(
                    f"result has no output {n!r}; a full-car simulation is needed (and, for "
                    "wheel_acc_*, a car without tyre damping)"
                )
        v = None if speed is None else speed_profile(speed, result.time.size)
        return cls(result.time, np.vstack([result[n] for n in names]), names, v)

    def with_noise(self, snr_db: float, random_state=None) -> "SensorData":
        """A copy with Gaussian noise at ``snr_db`` on every channel (see :func:`add_noise`).

        Parameters
        ----------
        snr_db : float
            Signal-to-noise power ratio [dB].
        random_state : int, numpy.random.Generator or None
            Randomness.

        Returns
        -------
        SensorData
            The noisy copy (same time, names and speed).
        """
        return SensorData(
            self.time, add_noise(self.signals, snr_db, random_state), self.names, self.speed
        )

    def to_csv(self, path) -> None:
        """Write the CSV schema to ``path`` atomically.

        Parameters
        ----------
        path : str or Path
            Output CSV.
        """
        columns = {"time": self.time, **dict(zip(self.names, self.signals))}
        if self.speed is not None:
            columns[SPEED_COLUMN] = self.speed
        with atomic_path(path) as tmp:
            write_columns(tmp, columns, digits=10)


@dataclass(frozen=True)
class Observations:
    """An observation set of one model (:func:`observation_set`).

    Attributes
    ----------
    model : str
        The model it is for.
    time : ndarray, shape (n_time,)
        Time [s].
    signals : ndarray, shape (n_obs, n_time)
        Observed channels.
    names : tuple of str
        Their names: outputs of the model (e.g. ``defl_front``, ``defl_rear``, ``body_acc``).
    """

    model: str
    time: np.ndarray
    signals: np.ndarray
    names: tuple


def observation_set(sensors: SensorData, model: str) -> Observations:
    """The paper's observation set (Section 5) for a model, from full-car sensors.

    quarter: mean of the four deflections and the chassis acceleration (``body_acc``, when the
    sensors have it); pitch: front and rear
    mean deflections and the acceleration; roll: left and right mean deflections and the
    acceleration; full: the four deflections (when measured) and the acceleration, plus the
    optional channels (``pitch_acc``, ``roll_acc``, ``wheel_acc_*``) that were measured.

    Parameters
    ----------
    sensors : SensorData
        Full-car sensor signals.
    model : {"quarter", "pitch", "roll", "full"}
        Target model.

    Returns
    -------
    Observations
        The model's observed channels.
    """
    G = group_matrix(model)
    if all(c in sensors.names for c in DEFL_COLUMNS):
        defl = G @ np.vstack([sensors[c] for c in DEFL_COLUMNS])
        suffixes = {
            "quarter": ("",),
            "pitch": ("_front", "_rear"),
            "roll": ("_left", "_right"),
            "full": tuple(f"_{c}" for c in FULL_CORNERS),
        }[model]
        body = ["body_acc"] if "body_acc" in sensors.names else []  # the checks may leave it out
        names = [f"defl{s}" for s in suffixes] + body
        rows = list(defl) + [sensors[c] for c in body]
    elif model == "full":  # accelerometers only
        names, rows = ["body_acc"], [sensors["body_acc"]]
    else:
        raise ValueError(
            f"the {model} model's observation set needs the four suspension deflections "
            f"({', '.join(DEFL_COLUMNS)}); from accelerations alone only the full model estimates"
        )
    if model == "full":
        for extra in _optional(sensors.names):
            names.append(extra)
            rows.append(sensors[extra])
    return Observations(model, sensors.time, np.vstack(rows), tuple(names))


def add_noise(signals, snr_db: float, random_state=None) -> np.ndarray:
    """Add white Gaussian noise with power var(signal) / 10^(snr_db / 10) to each row.

    Parameters
    ----------
    signals : array_like, shape (n_signals, n_time) or (n_time,)
        Clean signals.
    snr_db : float
        Signal-to-noise power ratio [dB] (the paper: 0.9-9.5 dB).
    random_state : int, numpy.random.Generator or None
        Randomness.

    Returns
    -------
    ndarray, same shape as ``signals``
        The noisy signals.
    """
    x = np.asarray(signals, dtype=float)
    if not np.isfinite(snr_db):
        raise ValueError(f"snr_db must be finite, got {snr_db!r}")
    rng = np.random.default_rng(random_state)
    std = np.sqrt(np.var(x, axis=-1, keepdims=True) / 10.0 ** (snr_db / 10.0))
    return x + std * rng.standard_normal(x.shape)


def read_sensor_csv(path) -> SensorData:
    """Read and validate a sensor CSV (see the module docstring for the schema).

    Raises ``ValueError`` naming the problem for: a missing or empty file, missing columns (the
    four deflections may be left out when the four wheel accelerations are given),
    non-numeric or NaN/infinite values, non-increasing or non-uniform time, fewer than 2 s, a
    negative ``speed`` (a car that stops reads 0, taken as
    :data:`~roadss.road.distance.STANDSTILL`).

    Parameters
    ----------
    path : str or Path
        CSV file.

    Returns
    -------
    SensorData
        The channels, on the file's own time base.
    """
    import pandas as pd  # heavy: pandas loads only when a table is made

    path = Path(path)
    if path.is_dir():
        raise ValueError(f"sensor file {str(path)!r} is a folder; expected a CSV file")
    if not path.is_file():
        raise ValueError(f"sensor file {str(path)!r} does not exist")
    with open(path, "rb") as handle:
        if b"\x00" in handle.read(65536):
            raise ValueError(f"sensor file {str(path)!r} is binary; expected a CSV text file")
    try:
        header = pd.read_csv(path, nrows=0, encoding_errors="replace").columns
        names = [str(c).strip() for c in header]
        duplicates = sorted(
            {n for n in names if names.count(n) > 1}
            | {
                n.rsplit(".", 1)[0]
                for n in names
                if n.rsplit(".", 1)[-1].isdigit() and n.rsplit(".", 1)[0] in names
            }
        )
        if duplicates:
            raise ValueError(
                f"sensor file {str(path)!r} names column(s) {', '.join(duplicates)} more than once"
            )
        frame = pd.read_csv(path, encoding_errors="replace")
    except pd.errors.EmptyDataError:
        raise ValueError(f"sensor file {str(path)!r} is empty") from None
    except pd.errors.ParserError as exc:
        raise ValueError(f"sensor file {str(path)!r} is not a valid CSV: {exc}") from None
    frame.columns = [str(c).strip() for c in frame.columns]
    required = list(REQUIRED_COLUMNS)
    if not any(c in frame.columns for c in DEFL_COLUMNS) and all(
        c in frame.columns for c in WHEEL_ACC_COLUMNS
    ):
        required = [
            "time",
            "body_acc",
        ]  # a car without deflection sensors: its wheel accelerations instead
    missing = [c for c in required if c not in frame.columns]
    if missing and len(frame.columns) == 1 and ";" in frame.columns[0]:
        raise ValueError(
            f"sensor file {str(path)!r} separates its columns with semicolons; roadss reads "
            "comma-separated CSV (a decimal comma must become a point): save it with commas"
        )
    if missing:
        raise ValueError(
            f"sensor file {str(path)!r} lacks column(s) {', '.join(missing)}; "
            f"required: {', '.join(REQUIRED_COLUMNS)} "
            f"(or {', '.join(WHEEL_ACC_COLUMNS)} in place of the deflections)"
        )
    keep = required + [c for c in _optional(frame.columns)]
    keep += [SPEED_COLUMN] if SPEED_COLUMN in frame.columns else []
    for c in keep:
        values = pd.to_numeric(frame[c], errors="coerce")
        bad = values.isna() & frame[c].notna()
        if bad.any():
            row = int(np.argmax(bad.to_numpy()))
            raise ValueError(
                f"column {c!r} holds a non-numeric value {frame[c].iloc[row]!r} at row {row + 2}"
            )
        frame[c] = values
    data = frame[keep].to_numpy(dtype=float)
    if data.shape[0] < 2:
        raise ValueError(
            f"sensor file {str(path)!r} holds {data.shape[0]} row(s); at least 2 s of data "
            "are needed"
        )
    bad_rows = ~np.isfinite(data).all(axis=1)
    if bad_rows.any():
        row = int(np.argmax(bad_rows))
        col = keep[int(np.argmax(~np.isfinite(data[row])))]
        raise ValueError(f"column {col!r} holds NaN or infinite value at row {row + 2}")
    t = data[:, 0]
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError(f"time must be strictly increasing (row {int(np.argmax(dt <= 0)) + 3})")
    if not np.allclose(dt, np.median(dt), rtol=1e-3, atol=0):
        raise ValueError("time must be uniformly sampled (steps differ by more than 0.1 %)")
    if t[-1] - t[0] < MIN_DURATION_S:
        raise ValueError(
            f"sensor file covers {t[-1] - t[0]:.3g} s; at least {MIN_DURATION_S:g} s are needed"
        )
    check_signal("sensor data", data.T, ndim=2)
    speed = None
    if SPEED_COLUMN in keep:
        speed = data[:, keep.index(SPEED_COLUMN)].copy()
        if np.any(speed < 0):
            row = int(np.argmax(speed < 0))
            raise ValueError(
                f"column 'speed' must be >= 0 (m/s; the model drives forwards), got "
                f"{float(speed[row]):g} at row {row + 2}"
            )
        speed = standstill_floor(speed, "column 'speed'")  # a stop reads 0
        data = np.delete(data, keep.index(SPEED_COLUMN), axis=1)
        keep.remove(SPEED_COLUMN)
    return SensorData(t, data[:, 1:].T.copy(), tuple(keep[1:]), speed)
