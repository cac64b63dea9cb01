"""GPS channels of a drive: the fixes (time, WGS84 latitude and longitude) and what comes with them.

Columns (or channels) ``latitude``, ``longitude`` [deg, WGS84], and optionally ``altitude`` [m],
``heading`` [deg, clockwise from north], ``gps_speed`` [m/s] and ``hdop`` [-], beside the ``time``
column [s] of a roadss sensor CSV (:mod:`roadss.io.sensors`, whose reader ignores them) or in an
MDF4 or Parquet log through a channel map (:mod:`roadss.io.logs`). A receiver gives 1-10 fixes per
second; a logger that writes the GPS at the sensors' rate either repeats the last fix until the
next one or leaves the cells empty between fixes. Both are read: a run of identical positions
keeps its first sample (the time the fix arrived), and empty cells are not fixes. A stationary
car whose receiver repeats one position exactly keeps that position once, at its first time.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from roadss.io.logs import (
    GPS_QUANTITY,
    UNITS,
    ChannelMap,
    channel_names,
    log_kind,
    missing_channel,
    read_channels,
    unit_factor,
)

__all__ = ["GPS_COLUMNS", "OPTIONAL_GPS_COLUMNS", "GPS_UNITS", "GpsTrack", "read_gps"]

#: The columns of a fix.
GPS_COLUMNS = ("latitude", "longitude")
#: Columns that may come with the fixes.
OPTIONAL_GPS_COLUMNS = ("altitude", "heading", "gps_speed", "hdop")

#: Unit names of the GPS channels and their factor to the units of :class:`GpsTrack` (those of
#: :mod:`roadss.io.logs`, by :data:`~roadss.io.logs.GPS_QUANTITY`).
GPS_UNITS = {channel: UNITS[quantity] for channel, quantity in GPS_QUANTITY.items()}


@dataclass(frozen=True)
class GpsTrack:
    """The GPS fixes of a drive, NaN-free, in increasing time.

    Attributes
    ----------
    time : ndarray [s], shape (n_fixes,)
        Time of each fix, on the sensors' clock.
    latitude : ndarray [deg], shape (n_fixes,)
        WGS84 latitude, in [-90, 90].
    longitude : ndarray [deg], shape (n_fixes,)
        WGS84 longitude, in [-180, 180].
    altitude : ndarray [m], shape (n_fixes,), or None
        Height the receiver gives.
    heading : ndarray [deg], shape (n_fixes,), or None
        Course over ground, clockwise from north.
    gps_speed : ndarray [m/s], shape (n_fixes,), or None
        Speed over ground (>= 0).
    hdop : ndarray [-], shape (n_fixes,), or None
        Horizontal dilution of precision (> 0).
    """

    time: np.ndarray
    latitude: np.ndarray
    longitude: np.ndarray
    altitude: np.ndarray = None
    heading: np.ndarray = None
    gps_speed: np.ndarray = None
    hdop: np.ndarray = None

    def __post_init__(self):
        n = np.size(self.time)
        for field in fields(self):
            value = getattr(self, field.name)
            if value is None:
                continue
            value = np.asarray(value, dtype=float)
            if value.shape != (n,):
                raise ValueError(
                    f"{field.name}: expected shape ({n},) (one value per fix), got {value.shape}"
                )
            if not np.all(np.isfinite(value)):
                first = int(np.argmax(~np.isfinite(value)))
                raise ValueError(f"{field.name}: NaN or infinite value at fix {first}")
            object.__setattr__(self, field.name, value)
        if n == 0:
            raise ValueError("time: a GPS track needs at least one fix")
        if np.any(np.diff(self.time) <= 0):
            k = int(np.argmax(np.diff(self.time) <= 0))
            raise ValueError(
                f"time: must be strictly increasing; fix {k + 1} at {self.time[k + 1]:.9g} s "
                f"follows {self.time[k]:.9g} s"
            )
        for name, bound in (("latitude", 90.0), ("longitude", 180.0)):
            value = getattr(self, name)
            bad = np.abs(value) > bound
            if bad.any():
                k = int(np.argmax(bad))
                raise ValueError(
                    f"{name}: {value[k]:.9g} at {self.time[k]:.9g} s is outside "
                    f"[-{bound:g}, {bound:g}] degrees (WGS84 degrees expected; a channel in "
                    'radians needs unit = "rad" in the channel map)'
                )
        if self.gps_speed is not None and np.any(self.gps_speed < 0):
            raise ValueError("gps_speed: must be >= 0 (m/s)")
        if self.hdop is not None and np.any(self.hdop <= 0):
            raise ValueError("hdop: must be > 0")

    def __len__(self) -> int:
        return int(self.time.size)


def read_gps(path, channels: ChannelMap = None) -> GpsTrack:
    """Read the GPS fixes of a sensor CSV, an MDF4 or a Parquet log.

    Parameters
    ----------
    path : str or Path
        A roadss sensor CSV (``.csv``: its ``time`` column and the GPS columns of the module
        docstring), or a log (``.mf4``/``.mdf``, ``.parquet``, or a ``.csv`` read as a log when
        ``channels`` is given).
    channels : ChannelMap, optional
        Which file channel is which GPS channel (``latitude``, ``longitude``, and any of
        ``altitude``, ``heading``, ``gps_speed``, ``hdop``; ``time`` for the time column of a
        table), with units where the file does not store them (:data:`GPS_UNITS`). Default: the
        file's channels that carry these names. Channels of the map that are not GPS channels
        are ignored.

    Returns
    -------
    GpsTrack
        The fixes: rows without a position dropped, a repeated position kept at its first
        sample, every channel in the units of :class:`GpsTrack`.

    Raises
    ------
    ValueError
        For a missing file, no ``latitude`` or ``longitude`` channel (a drive without GPS), no
        fix, non-numeric values, a time that does not increase, degrees out of range, or an
        optional channel that is empty at a fix.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"GPS file {str(path)!r} does not exist")
    kind = log_kind(path)
    if kind == "csv" and channels is None:
        raw = _read_sensor_csv_gps(path)
    else:
        if channels is None:
            available = channel_names(path)
            names = {c: c for c in ("time",) + GPS_COLUMNS + OPTIONAL_GPS_COLUMNS}
            names = {c: n for c, n in names.items() if n in available}
            channels = ChannelMap(names, {})
        wanted = {
            c: n
            for c, n in channels.names.items()
            if c in ("time",) + GPS_COLUMNS + OPTIONAL_GPS_COLUMNS
        }
        _require_position(path, wanted)
        raw = read_channels(path, wanted)
        raw = {
            c: (t, v * _factor(c, unit or channels.units.get(c))) for c, (t, v, unit) in raw.items()
        }
    return _fixes(path, raw)


def _require_position(path, names) -> None:
    missing = [c for c in GPS_COLUMNS if c not in names]
    if missing:
        raise ValueError(
            f"{str(path)!r} has no {' or '.join(missing)} channel: the drive has no GPS "
            f"(expected {', '.join(GPS_COLUMNS)}, optionally {', '.join(OPTIONAL_GPS_COLUMNS)})"
        )


def _factor(channel: str, unit) -> float:
    """Factor from ``unit`` (None: the unit of :class:`GpsTrack`) to the track's unit."""
    return 1.0 if unit is None else unit_factor(channel, unit)


def _read_sensor_csv_gps(path) -> dict:
    """``{channel: (time, values)}`` of the GPS columns of a roadss sensor CSV."""
    import pandas as pd  # heavy: pandas loads only when a table is made

    try:
        header = [str(c).strip() for c in pd.read_csv(path, nrows=0).columns]
    except pd.errors.EmptyDataError:
        raise ValueError(f"GPS file {str(path)!r} is empty") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise ValueError(f"GPS file {str(path)!r} is not a valid CSV: {exc}") from None
    if "time" not in header:
        missing = missing_channel(path, "time", "time", header)
        raise ValueError(f"{missing}: a time column [s] is needed")
    _require_position(path, header)
    wanted = ["time"] + [c for c in GPS_COLUMNS + OPTIONAL_GPS_COLUMNS if c in header]
    frame = pd.read_csv(path, usecols=[i for i, c in enumerate(header) if c in wanted])
    frame.columns = [c for c in header if c in wanted]
    data = {}
    for c in wanted:
        values = pd.to_numeric(frame[c], errors="coerce")
        unread = values.isna() & frame[c].notna()  # an empty cell reads as NaN: not an error
        if unread.any() and (bad := unread & (frame[c].astype(str).str.strip() != "")).any():
            row = int(np.argmax(bad.to_numpy()))
            raise ValueError(
                f"column {c!r} holds a non-numeric value {frame[c].iloc[row]!r} at row {row + 2}"
            )
        data[c] = values.to_numpy(dtype=float)
    time = data.pop("time")
    if not np.all(np.isfinite(time)):
        raise ValueError(
            f"column 'time' is empty or infinite at row {int(np.argmax(~np.isfinite(time))) + 2}"
        )
    return {c: (time, v) for c, v in data.items()}


def _fixes(path, raw: dict) -> GpsTrack:
    """The track of ``{channel: (time, values)}``: fixes only, each once."""
    time = raw["latitude"][0]
    for c, (t, _) in raw.items():
        if t.shape != time.shape or not np.array_equal(t, time):
            raise ValueError(
                f"{str(path)!r}: channel {c} is not sampled with latitude; the GPS channels "
                "must share their time stamps"
            )
    step = np.diff(time)
    if np.any(step <= 0) or not np.all(np.isfinite(time)):
        k = int(np.argmax(~(step > 0)))
        raise ValueError(
            f"{str(path)!r}: time must be strictly increasing; {time[k + 1]:.9g} s follows "
            f"{time[k]:.9g} s"
        )
    lat, lon = raw["latitude"][1], raw["longitude"][1]
    fix = np.isfinite(lat) & np.isfinite(lon)
    index = np.flatnonzero(fix)
    if index.size == 0:
        raise ValueError(f"{str(path)!r}: the latitude and longitude channels hold no fix")
    same = (lat[index[1:]] == lat[index[:-1]]) & (lon[index[1:]] == lon[index[:-1]])
    index = index[np.concatenate(([True], ~same))]  # a held fix: its first sample
    values = {}
    for c, (_, v) in raw.items():
        v = v[index]
        if not np.all(np.isfinite(v)):
            k = int(np.argmax(~np.isfinite(v)))
            raise ValueError(
                f"{str(path)!r}: channel {c} is empty at the fix of {time[index[k]]:.9g} s; "
                "leave it out of the channel map"
            )
        values[c] = v
    return GpsTrack(time[index], **values)
