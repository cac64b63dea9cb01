"""Profile files as road engineers keep them: CSV with a header, plain text columns, UMTRI ERD.

One reader, :func:`read_profile`, serves every command that takes a profile. It returns the
distance and one or more elevation tracks in metres, as sampled (regular or not). Absolute
elevations and grade are fine: IRI and the class fit do not feel them.

ERD (the format RoadRuf, ProVAL and profiler vendors exchange): a text header whose first line
is ``ERDFILEV2.00``; the second line's comma-separated numbers give the number of channels
(first), the number of scans (second) and the sample interval (sixth); keyword lines follow
(``TITLE``, ``SHORTNAM`` and ``UNITSNAM`` with one 8-character field per channel, ``XUNITS``, ...)
up to ``END``; then the data, one scan (a value per channel) per line. The distance of scan i is
i times the interval. roadss reads the text data section; a binary one (a ``.bin`` file beside
the header) is refused with a message. It writes the numbers on the second line as they stand
in LTPP's published ERD profiles (``NCHAN, NSCAN, -1, 1, 5, DX, -1``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadss.core.files import atomic_path, write_columns
from roadss.core.registry import LENGTH_UNITS
from roadss.core.validation import check_choice, check_positive

__all__ = ["UNITS", "ProfileData", "read_profile", "write_erd"]

#: Length units a profile may come in, and their size in metres (the registry's).
UNITS = LENGTH_UNITS
_ERD_MAGIC = "ERDFILEV2"
_MIN_SAMPLES = 64
#: Columns of roadss's own files that are not elevations: the time axis [s], the speed [m/s] and
#: each track's position along the road [m] (``position_road_fl``, ...).
_TIME, _NOT_ELEVATIONS, _POSITION_PREFIX = "time", ("time", "speed"), "position_"
#: The sensor CSV's channels (roadss.io.sensors): a drive's record, not a profile.
_SENSOR_PREFIXES = ("body_acc", "pitch_acc", "roll_acc", "defl_", "wheel_acc")


@dataclass(frozen=True)
class ProfileData:
    """Elevation tracks along a distance, as a profile file gives them.

    Attributes
    ----------
    distance : ndarray, shape (n,)
        Distance [m], strictly increasing (regular or not), as in the file.
    tracks : dict
        ``{name: elevation [m], shape (n,)}`` in the file's column order.
    path : str
        The file read.
    """

    distance: np.ndarray
    tracks: dict
    path: str

    @property
    def names(self) -> tuple:
        """The track names, in file order."""
        return tuple(self.tracks)

    @property
    def uniform(self) -> bool:
        """Whether the distance step is constant (to 0.1 %)."""
        step = np.diff(self.distance)
        return bool(np.allclose(step, step[0], rtol=1e-3, atol=0))

    def track(self, name=None) -> np.ndarray:
        """One track's elevations [m].

        Parameters
        ----------
        name : str, optional
            Track name; default the first track.

        Returns
        -------
        ndarray, shape (n,)
            Elevations [m].
        """
        if name is None:
            return self.tracks[self.names[0]]
        if name not in self.tracks:
            raise ValueError(
                f"profile file {self.path!r} lacks column {name!r}; "
                f"its elevation columns: {', '.join(self.names)}"
            )
        return self.tracks[name]


def _unit(name: str, value: str, where: str) -> float:
    key = value.strip().lower()
    if key not in UNITS:
        raise ValueError(
            f"{where} gives unit {value.strip()!r} for {name}; known units: {', '.join(UNITS)}"
        )
    return UNITS[key]


def _text(path: Path) -> str:
    if not path.exists():
        raise ValueError(f"profile file {str(path)!r} does not exist")
    if path.is_dir():
        raise ValueError(f"profile file {str(path)!r} is a folder; expected a file")
    raw = path.read_bytes()
    if b"\x00" in raw[:65536]:
        raise ValueError(
            f"profile file {str(path)!r} is binary; expected text (CSV, columns or ERD)"
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # 8-bit text: header comments in a local code page


def _numbers(lines, path, first_line):
    """Rows of numbers from text lines (comma or whitespace separated), with the line numbers."""
    rows = []
    for k, line in enumerate(lines):
        text = line.strip()
        if not text:
            continue
        try:
            rows.append([float(v) for v in text.replace(",", " ").split()])
        except ValueError:
            raise ValueError(
                f"line {first_line + k} of {path!r} holds a non-numeric value: {text[:60]!r}"
            ) from None
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        bad = next(k for k, r in enumerate(rows) if len(r) != len(rows[0]))
        raise ValueError(
            f"rows of {path!r} hold {len(rows[0])} and {len(rows[bad])} values; "
            "every row must hold as many"
        )
    return np.array(rows, dtype=float)


def _read_columns(text: str, path: str, units: float, distance_units: float, speed):
    lines = text.splitlines()
    body = [
        (k, line)
        for k, line in enumerate(lines, start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not body:
        raise ValueError(f"profile file {path!r} is empty")
    first_number, first = body[0]
    tokens = first.replace(",", " ").split()
    try:
        [float(t) for t in tokens]
        names, start = None, first_number
    except ValueError:  # a header line
        names = [t.strip() for t in first.split(",")] if "," in first else tokens
        start = first_number + 1
    rows = _numbers([line for k, line in body if k >= start], path, start)
    if rows.size == 0 or rows.shape[1] < 2:
        raise ValueError(
            f"profile file {path!r} needs a distance column and at least one elevation column"
        )
    if names is None:
        names = ["distance"] + (
            ["elevation"]
            if rows.shape[1] == 2
            else [f"elevation_{i}" for i in range(1, rows.shape[1])]
        )
    if len(names) != rows.shape[1]:
        raise ValueError(
            f"the header of {path!r} names {len(names)} columns, its rows hold {rows.shape[1]}"
        )
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"profile file {path!r} names column(s) {', '.join(duplicates)} twice")
    sensors = [n for n in names if n.startswith(_SENSOR_PREFIXES)]
    if sensors:
        raise ValueError(
            f"profile file {path!r} holds a drive's sensor channels ({', '.join(sensors)}), "
            "not road elevations: roadss estimate reads it and writes the road's profile"
        )
    if "distance" in names:
        d = names.index("distance")
        distance = rows[:, d] * distance_units
    elif _TIME in names:
        if speed is None:
            raise ValueError(
                f"profile file {path!r} has a time column and no distance column: it is a "
                "record in time (as roadss simulate's truth.csv), not a profile along the road; "
                "give its speed to read it at distance = speed x time (roadss iri --speed M/S), "
                "or read the profile_distance.csv that roadss estimate writes"
            )
        d = names.index(_TIME)
        distance = rows[:, d] * speed
    else:
        d = 0  # headerless or unnamed: the first column is the distance
        distance = rows[:, d] * distance_units
    tracks = {
        n: rows[:, j] * units
        for j, n in enumerate(names)
        if j != d and n not in _NOT_ELEVATIONS and not n.startswith(_POSITION_PREFIX)
    }
    if not tracks:
        raise ValueError(f"profile file {path!r} holds no elevation column: {', '.join(names)}")
    return distance, tracks


def _read_erd(text: str, path: str, units):
    lines = text.splitlines()
    if len(lines) < 3:
        raise ValueError(f"ERD file {path!r} is cut short: it needs the two header lines and END")
    try:
        fields = [v.strip() for v in lines[1].split(",") if v.strip()]
        n_chan, n_scan, dx = int(fields[0]), int(fields[1]), float(fields[5])
    except (ValueError, IndexError):
        raise ValueError(
            f"line 2 of ERD file {path!r} must give the number of channels, of scans "
            f"and (sixth) the sample interval; got {lines[1].strip()!r}"
        ) from None
    if n_chan < 1 or n_scan < 2 or not dx > 0:
        raise ValueError(
            f"ERD file {path!r} declares {n_chan} channel(s), {n_scan} scans and an "
            f"interval of {dx:g}: expected at least 1, 2 and > 0"
        )
    try:
        end = next(k for k in range(2, len(lines)) if lines[k].strip().upper() == "END")
    except StopIteration:
        raise ValueError(f"ERD file {path!r} has no END line closing its header") from None
    keys = {}
    for line in lines[2:end]:
        if line.strip():
            keys.setdefault(line[:8].strip().upper(), line[8:].rstrip())

    def per_channel(key, default):
        value = keys.get(key)
        if value is None:
            return [default(i) for i in range(n_chan)]
        chunks = [value[8 * i : 8 * i + 8].strip() for i in range(n_chan)]
        if all(chunks) and len(value.rstrip()) <= 8 * n_chan:
            return chunks
        parts = value.replace(",", " ").split()
        if len(parts) != n_chan:
            raise ValueError(
                f"ERD file {path!r}: {key} names {len(parts)} channel(s), the header "
                f"declares {n_chan}"
            )
        return parts

    names = per_channel("SHORTNAM", lambda i: f"channel_{i + 1}")
    channel_units = per_channel("UNITSNAM", lambda i: "")
    if any(channel_units):
        scale = [
            _unit(f"channel {n!r}", u, f"ERD file {path!r}") for n, u in zip(names, channel_units)
        ]
        if units is not None and any(abs(s - units) > 1e-12 for s in scale):
            raise ValueError(
                f"ERD file {path!r} gives its units ({', '.join(channel_units)}); "
                "units (--units) applies only to files that do not say"
            )
    else:
        scale = [1.0 if units is None else units] * n_chan
    x_scale = (
        _unit("the distance", keys["XUNITS"], f"ERD file {path!r}") if "XUNITS" in keys else 1.0
    )
    data = lines[end + 1 :]
    if not any(line.strip() for line in data):
        if Path(str(path) + ".bin").exists() or Path(path).with_suffix(".bin").exists():
            raise ValueError(
                f"ERD file {path!r} keeps its data in a binary .bin file, which roadss "
                "does not read; export the profile as text ERD"
            )
        raise ValueError(f"ERD file {path!r} has no data after its END line")
    values = _numbers(data, path, end + 2).ravel()
    if values.size != n_chan * n_scan:
        raise ValueError(
            f"ERD file {path!r} declares {n_chan} channel(s) x {n_scan} scans = "
            f"{n_chan * n_scan} values; its data section holds {values.size}"
        )
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"ERD file {path!r} names channel(s) {', '.join(duplicates)} twice")
    table = values.reshape(n_scan, n_chan)
    distance = np.arange(n_scan) * dx * x_scale
    return distance, {n: table[:, j] * s for j, (n, s) in enumerate(zip(names, scale))}


def _refuse_lookalikes(text: str, path: str) -> None:
    """Refuse an ERD file with a bad first line and a semicolon-separated CSV, saying which.

    Read as columns, both would fail on a line deep in the file with a message about a
    non-numeric value, or list every column as unknown: the message says what the file is.
    """
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    keywords = {line[:8].strip().upper() for line in lines[:200]}
    if "END" in keywords and keywords & {"SHORTNAM", "UNITSNAM", "XUNITS", "TITLE"}:
        raise ValueError(
            f"profile file {path!r} has ERD keywords and an END line but its first line is "
            f"{lines[0][:40]!r}, not {_ERD_MAGIC}.00: it was not read as ERD (an ERD file's "
            f"first line must start with {_ERD_MAGIC})"
        )
    body = [line for line in lines[:20] if not line.startswith("#")]
    if body and all(";" in line and "," not in line for line in body):
        raise ValueError(
            f"profile file {path!r} separates its columns with semicolons; roadss reads commas "
            "or whitespace (a decimal comma must become a point): save it as CSV with commas"
        )


def read_profile(path, units=None, distance_units: str = "m", speed=None) -> ProfileData:
    """Read a profile file: ERD, CSV with a header, or text columns without one.

    CSV and text: a ``distance`` column (or, without a header, the first column) and one or
    more elevation columns, separated by commas or whitespace; lines starting with ``#`` are
    comments. The columns of roadss's own files that are not elevations are skipped (``time``,
    ``speed``, ``position_*``); a file with a ``time`` column and no ``distance`` (a record in
    time, as ``roadss simulate``'s ``truth.csv``) is read at distance = ``speed`` x time, and
    refused without ``speed``. ERD: see the module docstring. Raises ``ValueError`` naming the
    problem for a missing file, a folder, a binary file, non-numeric values, rows of different
    lengths, duplicate column names, an ERD header that its data disagree with, a distance that
    does not increase, or fewer than 64 samples.

    Parameters
    ----------
    path : str or Path
        The file.
    units : {"m", "mm", "cm", "in", "ft", ...}, optional
        Unit of the elevations when the file does not say (CSV, text); default metres. An ERD
        file says (``UNITSNAM``).
    distance_units : str
        Unit of a CSV or text file's distance column (ERD says, ``XUNITS``).
    speed : float, optional
        Speed [m/s] of a record in time (a ``time`` column and no ``distance``).

    Returns
    -------
    ProfileData
        Distance and tracks in metres.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> rows = [f"{0.25 * i:.2f} {0.001 * (i % 7)}" for i in range(100)]
    >>> _ = (folder / "p.txt").write_text("\\n".join(rows))
    >>> profile = read_profile(folder / "p.txt", units="mm")
    >>> profile.names, float(profile.track()[6])
    (('elevation',), 6e-06)
    """
    path_ = Path(path)
    scale = None if units is None else UNITS[check_choice("units", units, UNITS)]
    x_scale = UNITS[check_choice("distance_units", distance_units, UNITS)]
    if speed is not None:
        speed = check_positive("speed", speed)
    text = _text(path_)
    if text.lstrip().startswith(_ERD_MAGIC):
        distance, tracks = _read_erd(text, str(path_), scale)
    else:
        _refuse_lookalikes(text, str(path_))
        distance, tracks = _read_columns(
            text, str(path_), 1.0 if scale is None else scale, x_scale, speed
        )
    if distance.size < _MIN_SAMPLES:
        raise ValueError(
            f"profile file {str(path_)!r} holds {distance.size} samples; at least "
            f"{_MIN_SAMPLES} are needed"
        )
    for name, z in (("distance", distance), *tracks.items()):
        if not np.all(np.isfinite(z)):
            raise ValueError(f"column {name!r} of {str(path_)!r} holds NaN or infinite values")
    step = np.diff(distance)
    if np.any(step <= 0):
        raise ValueError(
            f"distance in {str(path_)!r} must be strictly increasing "
            f"(sample {int(np.argmax(step <= 0)) + 1})"
        )
    return ProfileData(distance, tracks, str(path_))


def _first_samples(x0, names) -> list:
    """The ``HISTORY`` lines that say where the first sample lies: one, or one per track."""
    if not isinstance(x0, dict):
        return [f"{'HISTORY':<8}written by roadss; first sample at {float(x0):.6f} m"]
    missing = [n for n in names if n not in x0]
    if missing:
        raise ValueError(f"x0 gives no first-sample distance for track(s) {', '.join(missing)}")
    lines = [f"{'HISTORY':<8}written by roadss; the tracks' first samples lie at different places"]
    lines += [f"{'HISTORY':<8}{n[:8]} first sample at {float(x0[n]):.6f} m" for n in names]
    return lines


def write_erd(path, dx: float, tracks: dict, title: str = "roadss profile", x0=0.0) -> Path:
    """Write tracks on a uniform distance grid as a text ERD file (elevations in m).

    Parameters
    ----------
    path : str or Path
        Output file, written atomically.
    dx : float
        Sample interval [m].
    tracks : dict
        ``{name: elevations [m], shape (n,)}``; names are cut to the 8 characters of an ERD
        field.
    title : str
        The ``TITLE`` line.
    x0 : float or dict
        Distance of the first sample [m], recorded in a ``HISTORY`` line (ERD distances start
        at 0); or ``{name: distance}`` when the tracks start at different places (an estimate's
        front wheels' roads lie a wheelbase ahead of the rear wheels'), one line per track.

    Returns
    -------
    Path
        ``path``.
    """
    check_positive("dx", dx)
    names = list(tracks)
    table = np.column_stack([np.asarray(tracks[n], dtype=float) for n in names])
    short = [n[:8] for n in names]
    if len(set(short)) != len(short):
        raise ValueError(f"track names {names} are not distinct in their first 8 characters")
    header = [
        "ERDFILEV2.00",
        f"{len(names):7d},{table.shape[0]:9d},     -1,      1,      5,{dx:14.6f},     -1,",
        f"{'TITLE':<8}{title}",
        f"{'SHORTNAM':<8}" + "".join(f"{n:<8}" for n in short),
        f"{'LONGNAME':<8}" + "".join(f"{n:<8}" for n in short),
        f"{'UNITSNAM':<8}" + "".join(f"{'m':<8}" for _ in names),
        f"{'XLABEL':<8}Distance",
        f"{'XUNITS':<8}m",
        *_first_samples(x0, names),
        "END",
    ]
    # the elevations to 10 significant digits, space-separated, in their shortest exact form
    with atomic_path(path) as tmp:
        write_columns(
            tmp,
            {f"c{i}": table[:, i] for i in range(len(names))},
            digits=10,
            delimiter=" ",
            preamble="\n".join(header) + "\n",
        )
    return Path(path)
