"""Vehicle logs (MDF4, Parquet, CSV) with their own channel names, units, rates and time base.

A channel map (TOML) names, for each roadss channel, the file's channel and, where the file does
not store it, its unit::

    [channels]
    time = "t"                                         # Parquet / CSV only: the time column
    body_acc = "AccZ_Body"
    defl_fl = { name = "SuspTravel_FL", unit = "mm" }
    speed = { name = "GPS_Speed", unit = "km/h" }
    body_acc_2 = { name = "AccZ_RearLeft", unit = "g" }  # more body accelerometers
    pitch_rate = { name = "GyroY", unit = "deg/s" }      # gyros: pitch_rate, roll_rate

A map says where a channel is in the file, not where its sensor sits on the car: the body
accelerometers' positions are the vehicle file's (its ``[sensors]`` table,
:mod:`roadss.vehicle.files`), which stays the same for every drive of the car.

The same map may name the GPS channels (``latitude``, ``longitude``, ``altitude``, ``heading``,
``gps_speed``, ``hdop``: :data:`GPS_QUANTITY`), which :func:`roadss.io.gps.read_gps` reads and
:func:`read_log` leaves aside. Units come from the file where it stores them (MDF4 does), else
from the map, else SI (degrees for GPS angles); they are converted to SI (:data:`UNITS`).

The channels are brought onto one uniform time base: the slowest measured channel's own samples
(the speed aside), or a rate given; a faster channel is low-passed (zero-phase Butterworth, 8th
order, at 0.4 times the target rate) before it is interpolated, a slower one is interpolated by
a cubic spline; only the span that every channel covers is kept. The slowest channel sets the
base because a noisy channel interpolated to a higher rate has no noise in the band it gained:
the filters, which take each channel's noise as white at the base rate, would then trust it
beyond what it measures. Time stays the logger's (it need not start at zero). A gap in a channel
(a step longer than :data:`GAP_STEPS` times its median step) is an error that gives its times:
nothing is interpolated across a drop-out.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import interpolate, signal

from roadss.core.files import read_toml
from roadss.core.validation import check_positive
from roadss.io.sensors import DEFL_COLUMNS, REQUIRED_COLUMNS, SPEED_COLUMN, SensorData
from roadss.road.distance import STANDSTILL, standstill_floor
from roadss.vehicle.accelerometers import is_body_accelerometer

__all__ = [
    "UNITS",
    "GAP_STEPS",
    "GPS_QUANTITY",
    "ChannelMap",
    "channel_names",
    "log_kind",
    "missing_channel",
    "read_channel_map",
    "read_channels",
    "read_log",
    "unit_factor",
]

#: Unit names and their factor to SI, by quantity.
UNITS = {
    "acceleration": {
        "m/s^2": 1.0,
        "m/s2": 1.0,
        "m/s²": 1.0,
        "m/s/s": 1.0,
        "g": 9.80665,
        "mm/s^2": 1e-3,
    },
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
    "speed": {"m/s": 1.0, "km/h": 1.0 / 3.6, "kph": 1.0 / 3.6, "mph": 0.44704},
    "angular acceleration": {
        "rad/s^2": 1.0,
        "rad/s2": 1.0,
        "deg/s^2": np.pi / 180,
        "deg/s2": np.pi / 180,
    },
    "angular rate": {"rad/s": 1.0, "deg/s": np.pi / 180, "°/s": np.pi / 180},
    # GPS angles are kept in degrees, as WGS84 positions are (factor to degrees)
    "angle": {"deg": 1.0, "degree": 1.0, "degrees": 1.0, "°": 1.0, "rad": 180.0 / np.pi},
    "ratio": {"": 1.0, "-": 1.0, "1": 1.0},
}
#: A step longer than this many median steps of a channel is a gap.
GAP_STEPS = 3.0

_QUANTITY = {
    "body_acc": "acceleration",
    "pitch_acc": "angular acceleration",
    "roll_acc": "angular acceleration",
    "pitch_rate": "angular rate",
    "roll_rate": "angular rate",
    "speed": "speed",
    **{f"defl_{c}": "length" for c in ("fl", "fr", "rl", "rr")},
    **{f"wheel_acc_{c}": "acceleration" for c in ("fl", "fr", "rl", "rr")},
}
#: The GPS channels a map may name too (:mod:`roadss.io.gps` reads them), and their quantities.
GPS_QUANTITY = {
    "latitude": "angle",
    "longitude": "angle",
    "heading": "angle",
    "altitude": "length",
    "gps_speed": "speed",
    "hdop": "ratio",
}
_SI = {
    "acceleration": "m/s^2",
    "length": "m",
    "speed": "m/s",
    "angular acceleration": "rad/s^2",
    "angular rate": "rad/s",
    "angle": "deg",
    "ratio": "",
}


def _quantity(channel: str):
    """The quantity of a sensor channel (``body_acc_<k>`` an acceleration), None for others."""
    return "acceleration" if is_body_accelerometer(channel) else _QUANTITY.get(channel)


@dataclass(frozen=True)
class ChannelMap:
    """Which channel of a log is which roadss channel, and in which unit.

    Attributes
    ----------
    names : dict
        ``{roadss channel: channel name in the file}``; ``time`` for the time column of a
        Parquet or CSV file.
    units : dict
        ``{roadss channel: unit}`` where the map gives one.
    """

    names: dict
    units: dict

    @classmethod
    def identity(cls, available) -> "ChannelMap":
        """The map of a file whose channels already carry the roadss names.

        Parameters
        ----------
        available : iterable of str
            The file's channel names.

        Returns
        -------
        ChannelMap
            Every roadss channel the file has, under its own name.
        """
        names = {c: c for c in available if _quantity(c) or c in GPS_QUANTITY or c == "time"}
        return cls(names, {})


def read_channel_map(path) -> ChannelMap:
    """Read and validate a channel map (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    ChannelMap
        The map.
    """
    data = read_toml(path, "channel map")
    table = data.get("channels")
    if not isinstance(table, dict) or set(data) - {"channels"}:
        raise ValueError(f"channel map {str(path)!r} needs one [channels] table")
    names, units = {}, {}
    known = list(_QUANTITY) + list(GPS_QUANTITY) + ["time"]
    for key, value in table.items():
        if key not in known and not _quantity(key):
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"channel map: unknown roadss channel {key!r}{hint}")
        if isinstance(value, str):
            names[key] = value
        elif isinstance(value, dict) and isinstance(value.get("name"), str):
            extra = set(value) - {"name", "unit"}
            if extra:
                raise ValueError(
                    f"channel map: {key} has unknown key(s) {', '.join(sorted(extra))}"
                )
            names[key] = value["name"]
            if "unit" in value:
                unit_factor(key, value["unit"])  # a unit of the channel's quantity
                units[key] = str(value["unit"]).strip()
        else:
            raise ValueError(
                f'channel map: {key} must be a channel name or {{ name = "...", unit = "..." }}, '
                f"got {value!r}"
            )
    return ChannelMap(names, units)


def unit_factor(channel: str, unit) -> float:
    """Factor from ``unit`` to roadss's unit of a channel (SI; degrees for GPS angles).

    Parameters
    ----------
    channel : str
        A roadss channel (``body_acc``, ``defl_fl``, ..., or a GPS channel of
        :data:`GPS_QUANTITY`).
    unit : str
        The unit's name, as a file or a map gives it (case aside).

    Returns
    -------
    float
        The factor; a ``ValueError`` naming the channel, the unit and the known units if it is
        not a unit of the channel's quantity.
    """
    quantity = _quantity(channel) or GPS_QUANTITY[channel]
    known = UNITS[quantity]
    text = str(unit).strip()
    if text not in known:  # "KM/H", "MM": the same units in capitals
        text = {k.lower(): k for k in known}.get(text.lower(), text)
    if text not in known:
        raise ValueError(
            f"channel {channel}: unit {unit!r} is not a unit of {quantity} "
            f"(known: {', '.join(known)})"
        )
    return known[text]


def log_kind(path) -> str:
    """The kind of a log by its suffix: ``"mdf"``, ``"parquet"`` or ``"csv"``.

    Parameters
    ----------
    path : str or Path
        The log.

    Returns
    -------
    str
        Its kind; a ``ValueError`` naming the file for an unknown suffix.
    """
    kinds = {".mf4": "mdf", ".mdf": "mdf", ".parquet": "parquet", ".csv": "csv"}
    suffix = Path(path).suffix.lower()
    if suffix not in kinds:
        raise ValueError(
            f"log {str(path)!r}: unknown file type {suffix!r}; expected .mf4, .mdf, .parquet "
            "or .csv"
        )
    return kinds[suffix]


def channel_names(path) -> list:
    """The names of a log's channels (MDF4) or columns (Parquet, CSV).

    Parameters
    ----------
    path : str or Path
        The log.

    Returns
    -------
    list of str
        The names, in the file's order.
    """
    kind = log_kind(path)
    if kind == "mdf":
        with _open(path, "mdf") as mdf:
            return list(mdf.channels_db)
    return list(_open(path, kind).column_names)


def read_channels(path, wanted: dict) -> dict:
    """The channels of a log, each on its own time stamps, with the unit the file stores.

    Parameters
    ----------
    path : str or Path
        The log (MDF4, Parquet or CSV).
    wanted : dict
        ``{roadss channel: file channel name}``; ``time`` names a table's time column.

    Returns
    -------
    dict
        ``{roadss channel: (time [s] (n,), values (n,), unit or None)}`` (values as stored,
        not converted); a ``ValueError`` naming the closest names for a channel not there.
    """
    kind = log_kind(path)
    return _read_mdf(path, wanted) if kind == "mdf" else _read_table(path, wanted, kind)


def missing_channel(path, channel: str, name: str, available) -> str:
    """The message for a channel a log does not have, with the closest names it has.

    Parameters
    ----------
    path : str or Path
        The log.
    channel : str
        The roadss channel looked for.
    name : str
        The name it was looked for under.
    available : sequence of str
        The log's channel names.

    Returns
    -------
    str
        The message.
    """
    return _missing(path, channel, name, available)


def _open(path, kind: str):
    """The file opened by its library (asammdf's MDF, a pyarrow Table); a file the library
    cannot read is a ValueError naming it."""
    try:
        if kind == "mdf":
            from asammdf import MDF  # heavy: asammdf loads only for an MDF4 log

            return MDF(path)
        if kind == "parquet":
            import pyarrow.parquet as pq  # heavy: pyarrow loads only for Parquet and fast CSV files

            return pq.read_table(path)
        import pyarrow.csv as pcsv  # heavy: pyarrow loads only for Parquet and fast CSV files

        return pcsv.read_csv(path)
    except Exception as exc:  # the libraries raise their own types for a bad file
        raise ValueError(f"log {str(path)!r} is not a readable {kind} file: {exc}") from None


def _read_mdf(path, wanted: dict) -> dict:
    """``{roadss channel: (time, values, unit or None)}`` of an MDF4 file."""
    out = {}
    with _open(path, "mdf") as mdf:
        available = list(mdf.channels_db)
        for channel, name in wanted.items():
            if channel == "time":
                continue
            if name not in mdf.channels_db:
                raise ValueError(_missing(path, channel, name, available))
            if len(mdf.channels_db[name]) > 1:
                groups = ", ".join(str(g) for g, _ in mdf.channels_db[name])
                raise ValueError(
                    f"{path}: channel {name!r} ({channel}) is in several groups ({groups}); "
                    "give a name that occurs once"
                )
            signal = mdf.get(name)
            unit = str(signal.unit).strip() or None
            out[channel] = (
                np.asarray(signal.timestamps, dtype=float),
                np.asarray(signal.samples, dtype=float),
                unit,
            )
    return out


def _read_table(path, wanted: dict, kind: str) -> dict:
    """``{roadss channel: (time, values, unit or None)}`` of a Parquet or CSV file (one time
    column for all channels; Parquet field metadata ``unit`` is read where present)."""
    import pyarrow as pa  # heavy: pyarrow loads only for Parquet and fast CSV files

    table = _open(path, kind)
    available = table.column_names
    time_name = wanted.get("time", "time")
    if time_name not in available:
        raise ValueError(_missing(path, "time", time_name, available))
    time = table.column(time_name).to_numpy().astype(float)
    out = {}
    for channel, name in wanted.items():
        if channel == "time":
            continue
        if name not in available:
            raise ValueError(_missing(path, channel, name, available))
        field = table.schema.field(name)
        meta = field.metadata or {}
        unit = meta.get(b"unit", b"").decode() or None
        column = table.column(name)
        if not pa.types.is_floating(column.type) and not pa.types.is_integer(column.type):
            raise ValueError(f"{path}: channel {name!r} ({channel}) is not numeric")
        out[channel] = (time, column.to_numpy().astype(float), unit)
    return out


def _missing(path, channel, name, available) -> str:
    close = difflib.get_close_matches(name, available, n=3, cutoff=0.3)
    hint = f"; closest: {', '.join(close)}" if close else ""
    return f"{path}: no channel {name!r} (for {channel}){hint}"


def _check_gaps(channel, name, time):
    dt = np.diff(time)
    if dt.size == 0 or np.any(dt <= 0):
        raise ValueError(f"channel {name!r} ({channel}): time must be strictly increasing")
    step = float(np.median(dt))
    gaps = np.flatnonzero(dt > GAP_STEPS * step)
    if gaps.size:
        spans = ", ".join(f"{time[i]:.3f}-{time[i + 1]:.3f} s" for i in gaps[:5])
        more = f" and {gaps.size - 5} more" if gaps.size > 5 else ""
        raise ValueError(
            f"channel {name!r} ({channel}) has {gaps.size} gap(s) longer than {GAP_STEPS:g} "
            f"samples: {spans}{more}; split the log at them"
        )
    return step


def read_log(path, channels: ChannelMap = None, fs: float = None) -> tuple:
    """Read a vehicle log (MDF4 ``.mf4``/``.mdf``, ``.parquet``, ``.csv``) into SensorData.

    Parameters
    ----------
    path : str or Path
        The log.
    channels : ChannelMap, optional
        Which file channel is which roadss channel (default: the file's channels that carry
        roadss names).
    fs : float, optional
        Rate of the common time base [Hz]; default the slowest measured channel's (not the speed).

    Returns
    -------
    sensors : SensorData
        The channels in SI on the common time base (the logger's time).
    report : dict
        What was done: ``fs``, ``time_base``, ``start_time`` and ``end_time`` [s], and per
        channel its file name, unit, rate [Hz] and ``resampled``
        (``"as recorded"``, ``"interpolated"``, ``"low-passed and interpolated"``);
        ``deflection_band_hz``: the slowest deflection channel's Nyquist frequency.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(
            f"log {str(path)!r} is a folder; expected a file (a sensor CSV, .mf4 or .parquet)"
        )
    if not path.is_file():
        raise ValueError(f"log {str(path)!r} does not exist")
    log_kind(path)
    if channels is None:
        channels = ChannelMap.identity(channel_names(path))
    missing = [c for c in REQUIRED_COLUMNS[1:] if c not in channels.names]
    if missing:
        raise ValueError(
            f"log {str(path)!r}: no channel for {', '.join(missing)}; map them with "
            "--channels map.toml"
        )
    # the sensors only: GPS channels are read by roadss.io.gps
    wanted = {c: n for c, n in channels.names.items() if _quantity(c) or c == "time"}
    raw = read_channels(path, wanted)
    report_channels, rates, data = {}, {}, {}
    for channel, (time, values, file_unit) in raw.items():
        name = channels.names[channel]
        if not np.all(np.isfinite(values)) or not np.all(np.isfinite(time)):
            raise ValueError(f"channel {name!r} ({channel}) holds NaN or infinite values")
        unit = file_unit or channels.units.get(channel) or _SI[_quantity(channel)]
        if file_unit and channel in channels.units and channels.units[channel] != file_unit:
            raise ValueError(
                f"channel {name!r} ({channel}): the file says {file_unit!r}, the map "
                f"{channels.units[channel]!r}"
            )
        factor = unit_factor(channel, unit)
        step = _check_gaps(channel, name, time)
        rates[channel] = 1.0 / step
        data[channel] = (time, values * factor)
        report_channels[channel] = {"name": name, "unit": unit, "rate_hz": round(1.0 / step, 6)}
    start = max(t[0] for t, _ in data.values())
    end = min(t[-1] for t, _ in data.values())
    if end - start < 2.0:
        raise ValueError(f"log {str(path)!r}: the channels share {max(end - start, 0):.3g} s")
    if fs is None:  # the slowest measured channel's own samples inside the common span
        measured = {c: r for c, r in rates.items() if c != SPEED_COLUMN}
        slowest = min(measured, key=measured.get)
        fs, time_base = rates[slowest], f"the slowest channel ({channels.names[slowest]})"
        own = data[slowest][0]
        own = own[(own >= start - 1e-9 / fs) & (own <= end + 1e-9 / fs)]
        start = float(own[0])
    else:
        fs, time_base = check_positive("fs", fs), "given"
    grid = start + np.arange(int(np.floor((end - start) * fs + 1e-6)) + 1) / fs
    if (
        time_base != "given"
        and own.size == grid.size
        and np.allclose(own, grid, rtol=0, atol=1e-3 / fs)
    ):
        grid = own  # the channel's own time stamps, where they are uniform to 0.1 %
    resampled = {}
    for channel, (time, values) in data.items():
        rate = rates[channel]
        first = int(np.searchsorted(time, grid[0] - 0.5 / rate))
        same = time[first : first + grid.size]
        if same.size == grid.size and np.allclose(same, grid, rtol=0, atol=1e-6 / fs):
            resampled[channel], how = values[first : first + grid.size], "as recorded"
        else:
            how = "interpolated"
            if rate > fs * (1 + 1e-6):  # decimated: no alias of what lies above the new band
                sos = signal.butter(8, 0.4 * fs, fs=rate, output="sos")
                values, how = signal.sosfiltfilt(sos, values), "low-passed and interpolated"
            resampled[channel] = interpolate.CubicSpline(time, values)(grid)
        report_channels[channel]["resampled"] = how
    names = list(REQUIRED_COLUMNS[1:])
    names += [c for c in _QUANTITY if c in resampled and c not in names and c != SPEED_COLUMN]
    names += [c for c in resampled if is_body_accelerometer(c) and c not in names]
    sensors = SensorData(
        grid,
        np.vstack([resampled[c] for c in names]),
        tuple(names),
        resampled.get(SPEED_COLUMN),
    )
    if sensors.speed is not None:  # a stop reads 0, and its spline dips below it
        standstill_floor(data[SPEED_COLUMN][1], "channel speed")  # a recorded one: reversing
        speed = np.maximum(sensors.speed, STANDSTILL)
        sensors = SensorData(sensors.time, sensors.signals, sensors.names, speed)
    defl = [rates[c] for c in DEFL_COLUMNS if c in rates]
    report = {
        "fs": float(fs),
        "time_base": time_base,
        "start_time": float(grid[0]),
        "end_time": float(grid[-1]),
        "channels": report_channels,
        "deflection_band_hz": float(min(defl) / 2) if defl else None,
    }
    return sensors, report
