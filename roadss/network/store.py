"""The fleet store: a GeoPackage that holds every pass of a fleet and each segment's condition.

A store is one GeoPackage file (SQLite in the OGC GeoPackage 1.3 encoding, which GDAL, QGIS and
geopandas read), written here with Python's ``sqlite3`` so that each update is one
transaction. Its layers:

- ``network``: every segment of the network (:func:`~roadss.network.referencing.segments`),
  with its line;
- ``segments``: the condition of each segment, direction (and period) that has passes, with its
  line in the direction of travel: the columns of the ``segments`` of
  :class:`~roadss.network.aggregation.NetworkCondition` for MRI, IRI left and IRI right
  (:data:`VALUES`) and the segment's ISO 8608 class where the passes give one;
- ``passes``: one row per drive and segment covered;
- ``drives``: one row per drive, with the SHA-256 of its file's bytes;
- ``vehicles``: each car's bias (the ``vehicles`` of
  :class:`~roadss.network.aggregation.NetworkCondition`);
- ``changes``: the changes between consecutive periods, with the segment's line;
- ``roadss_metadata``: the segment length, the CRS, the period, the aggregation's options and the
  roadss version.

:func:`add_passes` appends a batch of drives in one SQLite transaction (``BEGIN IMMEDIATE`` ...
``COMMIT``, rolled back on any error; the rollback journal with ``synchronous=FULL``), so a
process killed mid-update leaves the store as it was before the batch. A drive whose file's hash
is in the store already is skipped. Each segment's value depends on its own passes and on which
cars are flagged; the cars' biases depend on every pass. So each batch aggregates every usable
pass of the store (:func:`~roadss.network.aggregation.aggregate_passes`, once per value) for the
cars, and rewrites only the rows that can have changed: the segments of the batch's passes and
those of the cars whose flag changed. ``docs/fleet_store.rst`` has the columns with their units,
how atomicity was tested and the measured cost.
"""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import struct
from contextlib import closing, contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import geopandas
import numpy as np
import pandas as pd
import pyproj
import shapely

from roadss import __version__
from roadss.core.files import atomic_path
from roadss.core.registry import ROAD_CLASSES
from roadss.core.validation import check_choice, check_positive
from roadss.network.aggregation import KEY, PERIODS, aggregate_passes, period_of
from roadss.network.referencing import segment_length as to_metres
from roadss.network.referencing import segments as cut_segments
from roadss.network.roads import UNCLASSIFIED, RoadNetwork

__all__ = [
    "EXPORT_FORMATS",
    "LAYERS",
    "VALUES",
    "FleetStore",
    "StoreUpdate",
    "add_passes",
    "create_store",
    "export_store",
    "read_store",
    "store_info",
]

#: The pass values aggregated per segment, each into columns of its own name.
VALUES = ("mri", "iri_left", "iri_right")
#: The store's layers, in the order :func:`read_store` returns them.
LAYERS = ("network", "segments", "passes", "drives", "vehicles", "changes")
#: Formats of :func:`export_store`.
EXPORT_FORMATS = ("geojson", "geoparquet", "csv")

_FORMAT = "roadss fleet store"
_FORMAT_VERSION = 1
_METADATA = "roadss_metadata"
_GPKG_APPLICATION_ID = 0x47504B47  # "GPKG"
_GPKG_VERSION = 10300  # GeoPackage 1.3.0
_WGS84 = pyproj.CRS.from_epsg(4326)
_CUSTOM_SRS = 100000  # srs_id of a CRS without an EPSG code

# each table's columns and their GeoPackage types (the fid and geometry columns aside)
_SEGMENT_STATS = ("passes", "iri", "low", "high", "tau", "outliers", "flagged")
_VEHICLE_STATS = ("passes", "segments", "bias", "low", "high", "flagged")
_CHANGE_STATS = ("change", "low", "high", "relative", "worse")
_INT_STATS = {"passes", "outliers", "segments"}


def _named(value, stat) -> str:
    """The store's column of a value's statistic: ``mri``, ``mri_low``, ``iri_left_passes``."""
    return value if stat in ("iri", "change") else f"{value}_{stat}"


def _stat_type(stat, flagged="INTEGER") -> str:
    """The GeoPackage type of a statistic's column (``flagged``: a segment's count of passes,
    a car's yes or no)."""
    if stat == "flagged":
        return flagged
    if stat in _INT_STATS:
        return "INTEGER"
    return "BOOLEAN" if stat == "worse" else "DOUBLE"


_COLUMNS = {
    "network": [
        ("road_id", "TEXT"),
        ("road", "INTEGER"),
        ("segment", "INTEGER"),
        ("start", "DOUBLE"),
        ("end", "DOUBLE"),
        ("oneway", "BOOLEAN"),
        ("name", "TEXT"),
        ("functional_class", "TEXT"),
    ],
    "segments": [
        ("road_id", "TEXT"),
        ("segment", "INTEGER"),
        ("direction", "INTEGER"),
        ("period", "TEXT"),
        ("start", "DOUBLE"),
        ("end", "DOUBLE"),
        ("vehicles", "INTEGER"),
        ("road_class", "TEXT"),
    ]
    + [(_named(v, s), _stat_type(s)) for v in VALUES for s in _SEGMENT_STATS],
    "passes": [
        ("drive", "TEXT"),
        ("vehicle", "TEXT"),
        ("period", "TEXT"),
        ("road_id", "TEXT"),
        ("segment", "INTEGER"),
        ("direction", "INTEGER"),
        ("iri_left", "DOUBLE"),
        ("iri_right", "DOUBLE"),
        ("mri", "DOUBLE"),
        ("sd", "DOUBLE"),
        ("road_class", "TEXT"),
        ("excluded", "TEXT"),
    ],
    "drives": [
        ("drive", "TEXT"),
        ("file", "TEXT"),
        ("sha256", "TEXT"),
        ("vehicle", "TEXT"),
        ("start", "DATETIME"),
        ("end", "DATETIME"),
        ("km", "DOUBLE"),
        ("matched_fraction", "DOUBLE"),
        ("exclusions", "TEXT"),
        ("model_check", "BOOLEAN"),
        ("added", "DATETIME"),
    ],
    "vehicles": [
        ("vehicle", "TEXT"),
        ("drives_checked", "INTEGER"),
        ("drives_failed", "INTEGER"),
        ("misfit", "BOOLEAN"),
    ]
    + [(_named(v, s), _stat_type(s, "BOOLEAN")) for v in VALUES for s in _VEHICLE_STATS],
    "changes": [
        ("road_id", "TEXT"),
        ("segment", "INTEGER"),
        ("direction", "INTEGER"),
        ("period_from", "TEXT"),
        ("period_to", "TEXT"),
    ]
    + [(_named(v, s), _stat_type(s, "BOOLEAN")) for v in VALUES for s in _CHANGE_STATS],
}
_FEATURES = ("network", "segments", "changes")
_DESCRIPTIONS = {
    "network": "every segment of the network",
    "segments": "each segment's condition per direction (and period); IRI in m/km",
    "passes": "one row per drive and segment covered; IRI in m/km",
    "drives": "one row per drive",
    "vehicles": "each car's relative bias",
    "changes": "each segment's change between consecutive periods; m/km",
}
# the order of the rows read (else as added)
_ORDER = {
    "segments": KEY + ("period",),
    "changes": KEY + ("period_from",),
    "vehicles": ("vehicle",),
}
_PASS_COLUMNS = ("drive",) + KEY + ("iri_left", "iri_right", "mri")
# columns added after the first stores were written, and what a store without one reads
_ADDED = {
    ("network", "functional_class"): UNCLASSIFIED,
    ("drives", "model_check"): None,
    ("vehicles", "drives_checked"): 0,
    ("vehicles", "drives_failed"): 0,
    ("vehicles", "misfit"): False,
}
# of those, the columns that add_passes writes: added to an older store's table first
_MIGRATED = tuple(key for key in _ADDED if key[0] in ("drives", "vehicles"))
_DRIVE_COLUMNS = ("drive", "vehicle", "file")


@dataclass(frozen=True)
class FleetStore:
    """The tables of a fleet store, as :func:`read_store` returns them.

    Attributes
    ----------
    network : geopandas.GeoDataFrame
        Every segment of the network: ``road_id``, ``road`` (its position in the network),
        ``segment``, ``start``, ``end`` [m], ``oneway``, ``name``, ``functional_class`` (the
        road's, "unclassified" where the network gives none, and in a store written before
        the column), the segment's line.
    segments : geopandas.GeoDataFrame
        One row per segment, direction and period with passes: the key, ``period``, ``start``,
        ``end`` [m], ``vehicles``, ``road_class`` and, for each value of :data:`VALUES`, its
        mean [m/km] (``mri``), ``_passes``, ``_low``, ``_high``, ``_tau`` [m/km], ``_outliers``
        and ``_flagged``; the line in the direction of travel.
    passes : pandas.DataFrame
        One row per drive and segment covered: ``drive``, ``vehicle``, ``period``, the key,
        ``iri_left``, ``iri_right``, ``mri``, ``sd`` [m/km], ``road_class`` and ``excluded``
        (the reason, or None).
    drives : pandas.DataFrame
        One row per drive: ``drive``, ``file``, ``sha256``, ``vehicle``, ``start``, ``end``
        (UTC), ``km``, ``matched_fraction``, ``exclusions`` (JSON: what was left out, counts per
        reason) and ``added`` (UTC).
    vehicles : pandas.DataFrame
        One row per car: ``vehicle`` and, for each value, ``_passes``, ``_segments``, ``_bias``
        (relative), ``_low``, ``_high`` and ``_flagged``.
    changes : geopandas.GeoDataFrame
        One row per segment, direction and pair of consecutive periods: the key,
        ``period_from``, ``period_to`` and, for each value, its change [m/km], ``_low``,
        ``_high``, ``_relative`` and ``_worse``; the line in the direction of travel.
    metadata : dict
        ``segment_length`` [m], ``crs`` (WKT), ``period``, ``aggregation`` (the options of
        :func:`~roadss.network.aggregation.aggregate_passes`), ``roadss_version``, ``created``
        and ``updated`` (UTC, ISO 8601).
    """

    network: geopandas.GeoDataFrame
    segments: geopandas.GeoDataFrame
    passes: pd.DataFrame
    drives: pd.DataFrame
    vehicles: pd.DataFrame
    changes: geopandas.GeoDataFrame
    metadata: dict


@dataclass(frozen=True)
class StoreUpdate:
    """What :func:`add_passes` did.

    Attributes
    ----------
    added : tuple of str
        The drives added.
    skipped : tuple of str
        The drives left out because a file with the same content (SHA-256) is in the store
        already, or earlier in the batch.
    passes : int
        Passes stored.
    rows : int
        Rows of the ``segments`` layer rewritten.
    """

    added: tuple
    skipped: tuple
    passes: int
    rows: int


# ---------------------------------------------------------------------------------------------
# the GeoPackage encoding


def _now() -> str:
    """The time now as a GeoPackage DATETIME (UTC, milliseconds)."""
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"


def _datetimes(values) -> list:
    """GeoPackage DATETIME texts (UTC) of times; naive times are taken as UTC; None stays."""
    stamps = pd.to_datetime(pd.Series(values), utc=True, format="ISO8601")
    text = stamps.dt.strftime("%Y-%m-%dT%H:%M:%S.%f").str[:-3] + "Z"
    return [None if pd.isna(s) else t for s, t in zip(stamps, text)]


def _blob(geometries, srs_id) -> list:
    """GeoPackage binary geometries: the header (``GP``, version 0, flags, srs_id, envelope
    [minx, maxx, miny, maxy]) then little-endian WKB."""
    geometries = np.asarray(geometries, dtype=object)
    wkb = shapely.to_wkb(geometries, byte_order=1, flavor="iso")
    bounds = shapely.bounds(geometries)
    flags = 0b011  # little-endian header, envelope of x and y
    head = struct.Struct("<2sBBi4d")
    return [
        head.pack(b"GP", 0, flags, srs_id, b[0], b[2], b[1], b[3]) + w for b, w in zip(bounds, wkb)
    ]


def _geometries(blobs) -> np.ndarray:
    """Shapely geometries from GeoPackage binary geometries."""
    sizes = {0: 0, 1: 32, 2: 48, 3: 48, 4: 64}
    wkb = []
    for blob in blobs:
        if blob is None:
            wkb.append(None)
            continue
        envelope = (blob[3] >> 1) & 0b111
        wkb.append(bytes(blob[8 + sizes[envelope] :]))
    return shapely.from_wkb(np.asarray(wkb, dtype=object))


def _srs(crs) -> tuple:
    """The gpkg_spatial_ref_sys row of a CRS: its EPSG code where it has one."""
    code = crs.to_epsg()
    definition = crs.to_wkt("WKT1_GDAL")
    if code is None:
        return (crs.name, _CUSTOM_SRS, "NONE", _CUSTOM_SRS, definition, None)
    return (crs.name, code, "EPSG", code, definition, None)


_CORE_SCHEMA = """
CREATE TABLE gpkg_spatial_ref_sys (
  srs_name TEXT NOT NULL,
  srs_id INTEGER PRIMARY KEY,
  organization TEXT NOT NULL,
  organization_coordsys_id INTEGER NOT NULL,
  definition TEXT NOT NULL,
  description TEXT
);
CREATE TABLE gpkg_contents (
  table_name TEXT NOT NULL PRIMARY KEY,
  data_type TEXT NOT NULL,
  identifier TEXT UNIQUE,
  description TEXT DEFAULT '',
  last_change DATETIME NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  min_x DOUBLE, min_y DOUBLE, max_x DOUBLE, max_y DOUBLE,
  srs_id INTEGER,
  CONSTRAINT fk_gc_r_srs_id FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys(srs_id)
);
CREATE TABLE gpkg_geometry_columns (
  table_name TEXT NOT NULL,
  column_name TEXT NOT NULL,
  geometry_type_name TEXT NOT NULL,
  srs_id INTEGER NOT NULL,
  z TINYINT NOT NULL,
  m TINYINT NOT NULL,
  CONSTRAINT pk_geom_cols PRIMARY KEY (table_name, column_name),
  CONSTRAINT uk_gc_table_name UNIQUE (table_name),
  CONSTRAINT fk_gc_tn FOREIGN KEY (table_name) REFERENCES gpkg_contents(table_name),
  CONSTRAINT fk_gc_srs FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys (srs_id)
);
"""


def _quoted(name) -> str:
    return '"' + name.replace('"', '""') + '"'


def _create_tables(conn, srs, bounds) -> None:
    """The GeoPackage's core tables, its required SRS rows and the network's, and the store's
    layers."""
    conn.execute(f"PRAGMA application_id = {_GPKG_APPLICATION_ID}")
    conn.execute(f"PRAGMA user_version = {_GPKG_VERSION}")
    for statement in _CORE_SCHEMA.split(";")[:-1]:  # executescript would commit first
        conn.execute(statement)
    wgs84 = _WGS84.to_wkt("WKT1_GDAL")
    required = [
        ("WGS 84 geodetic", 4326, "EPSG", 4326, wgs84, "longitude/latitude in WGS 84"),
        ("Undefined cartesian SRS", -1, "NONE", -1, "undefined", "undefined cartesian"),
        ("Undefined geographic SRS", 0, "NONE", 0, "undefined", "undefined geographic"),
    ]
    conn.executemany("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, ?, ?, ?, ?)", required)
    conn.execute("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, ?, ?, ?, ?)", srs)
    srs_id = srs[1]
    now = _now()
    for table, columns in _COLUMNS.items():
        spatial = table in _FEATURES
        fields = ["fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL"]
        fields += ["geom LINESTRING"] if spatial else []
        fields += [f"{_quoted(name)} {kind}" for name, kind in columns]
        conn.execute(f"CREATE TABLE {table} ({', '.join(fields)})")
        conn.execute(
            "INSERT INTO gpkg_contents VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (table, "features" if spatial else "attributes", table, _DESCRIPTIONS[table], now)
            + (tuple(bounds) + (srs_id,) if spatial else (None,) * 5),
        )
        if spatial:
            conn.execute(
                "INSERT INTO gpkg_geometry_columns VALUES (?, 'geom', 'LINESTRING', ?, 0, 0)",
                (table, srs_id),
            )
    conn.execute("CREATE UNIQUE INDEX network_key ON network (road_id, segment)")
    conn.execute("CREATE INDEX segments_key ON segments (road_id, segment, direction, period)")
    conn.execute("CREATE INDEX changes_key ON changes (road_id, segment, direction)")
    conn.execute("CREATE INDEX passes_drive ON passes (drive)")
    conn.execute("CREATE UNIQUE INDEX drives_sha256 ON drives (sha256)")
    conn.execute("CREATE UNIQUE INDEX drives_drive ON drives (drive)")
    conn.execute(
        f"CREATE TABLE {_METADATA} (fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, "
        "key TEXT UNIQUE NOT NULL, value TEXT)"
    )
    conn.execute(
        "INSERT INTO gpkg_contents (table_name, data_type, identifier, description, last_change)"
        " VALUES (?, 'attributes', ?, ?, ?)",
        (_METADATA, _METADATA, "the store's settings, each value as JSON", now),
    )


def _insert(conn, table, frame, srs_id=None, geometry=None) -> None:
    """Append the rows of ``frame`` (its columns named as the table's) to ``table``."""
    names = [name for name, _ in _COLUMNS[table]]
    rows = [frame[n].astype(object).where(frame[n].notna(), None).tolist() for n in names]
    if geometry is not None:
        names = ["geom"] + names
        rows = [_blob(geometry, srs_id)] + rows
    fields = ", ".join(_quoted(n) for n in names)
    marks = ", ".join("?" * len(names))
    conn.executemany(f"INSERT INTO {table} ({fields}) VALUES ({marks})", zip(*rows))


# ---------------------------------------------------------------------------------------------
# opening a store


@contextmanager
def _connect(path):
    """A connection to the store at ``path`` (autocommit: transactions are explicit) and its
    metadata; ValueError if ``path`` is not a roadss fleet store."""
    path = Path(path)
    if not path.exists():
        raise ValueError(
            f"path: {str(path)!r} does not exist; expected a fleet store (.gpkg, made by "
            "roadss map build)"
        )
    if not path.is_file():
        raise ValueError(f"path: {str(path)!r} is not a file; expected a fleet store (.gpkg)")
    with closing(sqlite3.connect(path, isolation_level=None, timeout=60.0)) as conn:
        try:
            conn.execute("PRAGMA synchronous = FULL")
            rows = conn.execute(f"SELECT key, value FROM {_METADATA}").fetchall()
        except sqlite3.DatabaseError as exc:
            found = "no SQLite file" if "file is not a database" in str(exc) else f"no {_METADATA}"
            raise ValueError(
                f"path: {str(path)!r} is not a roadss fleet store ({found}; a network file? "
                "roadss map build makes a store from a manifest of drives and a network)"
            ) from None
        metadata = {key: json.loads(value) for key, value in rows}
        if metadata.get("format") != _FORMAT:
            raise ValueError(f"path: {str(path)!r} is not a roadss fleet store")
        yield conn, metadata


@contextmanager
def _transaction(conn):
    """One write transaction: BEGIN IMMEDIATE, COMMIT if the block succeeds, else ROLLBACK."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    conn.execute("COMMIT")


def _read(conn, table) -> pd.DataFrame:
    """A table's rows (its fid aside) with its types: integers, floats, booleans, UTC times
    and, for a layer with geometry, a GeoDataFrame."""
    spatial = table in _FEATURES
    names = (["geom"] if spatial else []) + [name for name, _ in _COLUMNS[table]]
    present = {row[1] for row in conn.execute(f"PRAGMA table_info({table})")}
    missing = {n: _ADDED[table, n] for n in names if n not in present and (table, n) in _ADDED}
    fields = ", ".join(_quoted(n) for n in names if n not in missing)
    order = ", ".join(_quoted(c) for c in _ORDER.get(table, ())) or "fid"
    cursor = conn.execute(f"SELECT {fields} FROM {table} ORDER BY {order}")
    frame = pd.DataFrame(cursor.fetchall(), columns=[n for n in names if n not in missing])
    frame = frame.assign(**missing)[names]
    for name, kind in _COLUMNS[table]:
        column = frame[name]
        if kind == "INTEGER":
            frame[name] = column.astype(np.int64) if column.notna().all() else column
        elif kind == "DOUBLE":
            frame[name] = column.astype(float)
        elif kind == "BOOLEAN":  # a drive's model check may be unknown: None
            known = column.notna().all()
            frame[name] = column.astype(bool) if known else _nullable_booleans(column)
        elif kind == "DATETIME":
            frame[name] = pd.to_datetime(column, utc=True, format="ISO8601")
        else:
            frame[name] = column.astype(object)
    if not spatial:
        return frame
    geometry = _geometries(frame.pop("geom").tolist())
    crs = pyproj.CRS.from_wkt(_crs_wkt(conn))
    return geopandas.GeoDataFrame(frame, geometry=geometry, crs=crs)


def _crs_wkt(conn) -> str:
    return json.loads(
        conn.execute(f"SELECT value FROM {_METADATA} WHERE key = 'crs'").fetchone()[0]
    )


def _srs_id(conn) -> int:
    query = "SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = 'segments'"
    return conn.execute(query).fetchone()[0]


# ---------------------------------------------------------------------------------------------
# the public functions


def create_store(
    path,
    network: RoadNetwork,
    segment_length,
    period: str | None = None,
    *,
    outlier_alpha: float = 1e-4,
    bias_tolerance: float = 0.03,
    rise: float = 0.2,
    systematic: float = 0.0,
) -> Path:
    """Create an empty fleet store for a network cut into segments, atomically.

    Parameters
    ----------
    path : str or Path
        The new store (``.gpkg``); it must not exist.
    network : RoadNetwork
        The roads; the store holds its segments (:func:`~roadss.network.referencing.segments`)
        in its CRS.
    segment_length : float or str
        Segment length [m], or a text such as ``"100m"`` or ``"0.1mi"``.
    period : {"month", "quarter", "year"}, optional
        The period of a pass that does not name its own, from its drive's start
        (:func:`~roadss.network.aggregation.period_of`); default none: the store keeps no
        periods, and every pass of a segment counts together.
    outlier_alpha : float
        The screening's false-alarm rate per good pass, for
        :func:`~roadss.network.aggregation.aggregate_passes`.
    bias_tolerance : float
        The relative bias beyond which a car is flagged (0.03: 3 %).
    rise : float
        The relative rise between periods that makes a segment worse (0.2: 20 %).
    systematic : float
        Relative standard deviation of the error a segment's passes share, in its interval.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    if not isinstance(network, RoadNetwork):
        raise TypeError(f"network: expected a RoadNetwork, got {type(network).__name__}")
    if path.suffix.lower() != ".gpkg":
        raise ValueError(f"path: {str(path)!r} has suffix {path.suffix!r}; expected .gpkg")
    if path.exists():
        raise ValueError(f"path: {str(path)!r} exists; a store is created only once")
    if period is not None:
        check_choice("period", period, PERIODS)
    if not 0 < outlier_alpha < 1:
        raise ValueError(f"outlier_alpha must lie in (0, 1); got {outlier_alpha!r}")
    options = {
        "outlier_alpha": float(outlier_alpha),
        "bias_tolerance": check_positive("bias_tolerance", bias_tolerance),
        "rise": check_positive("rise", rise),
        "systematic": float(systematic),
    }
    if not (np.isfinite(options["systematic"]) and options["systematic"] >= 0):
        raise ValueError(
            f"systematic must be a relative standard deviation >= 0; got {systematic!r}"
        )
    length = to_metres(segment_length)
    table = cut_segments(network, length)
    table["oneway"] = network.oneway[table["road"].to_numpy()]
    table["name"] = np.asarray(network.names, dtype=object)[table["road"].to_numpy()]
    classes = np.asarray(network.functional_classes, dtype=object)
    table["functional_class"] = classes[table["road"].to_numpy()]
    srs = _srs(network.crs)
    metadata = {
        "format": _FORMAT,
        "format_version": _FORMAT_VERSION,
        "segment_length": length,
        "crs": network.crs.to_wkt(),
        "period": period,
        "aggregation": options,
        "values": list(VALUES),
        "roadss_version": __version__,
        "created": _now(),
        "updated": None,
    }
    with atomic_path(path) as tmp:
        os.unlink(tmp)  # SQLite starts the file
        with closing(sqlite3.connect(tmp, isolation_level=None)) as conn, _transaction(conn):
            _create_tables(conn, srs, shapely.total_bounds(table.geometry.to_numpy()))
            _insert(conn, "network", table, srs[1], table.geometry.to_numpy())
            conn.executemany(
                f"INSERT INTO {_METADATA} (key, value) VALUES (?, ?)",
                [(k, json.dumps(v)) for k, v in metadata.items()],
            )
    return path


def _sha256(file) -> str:
    digest = hashlib.sha256()
    with open(file, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _check_drives(drives) -> pd.DataFrame:
    """The batch's drives with every column of the ``drives`` table, checked."""
    if not isinstance(drives, pd.DataFrame):
        raise TypeError(f"drives: expected a pandas DataFrame, got {type(drives).__name__}")
    needed = list(_DRIVE_COLUMNS)
    missing = [c for c in needed if c not in drives.columns]
    if missing:
        raise ValueError(f"drives lacks column(s) {', '.join(missing)}; expected {needed}")
    out = drives.copy().reset_index(drop=True)
    for column in ("drive", "vehicle", "file"):
        if out[column].isna().any():
            raise ValueError(f"drives[{column!r}]: expected a value for every drive")
        out[column] = out[column].astype(str)
    if out["drive"].duplicated().any():
        repeated = out.loc[out["drive"].duplicated(), "drive"].tolist()
        raise ValueError(f"drives['drive']: repeats {repeated[:5]}; expected one row per drive")
    if "sha256" not in out.columns:
        for file in out["file"]:
            if not Path(file).is_file():
                raise ValueError(
                    f"drives['file']: {file!r} is not a file; give its hash in a 'sha256' column"
                )
        out["sha256"] = [_sha256(f) for f in out["file"]]
    for column in ("start", "end"):
        out[column] = _datetimes(out[column]) if column in out.columns else None
    for column in ("km", "matched_fraction"):
        out[column] = pd.to_numeric(out[column]) if column in out.columns else np.nan
    given = out["exclusions"] if "exclusions" in out.columns else [None] * len(out)
    out["exclusions"] = [_counts(e, d) for e, d in zip(given, out["drive"])]
    checks = out["model_check"] if "model_check" in out.columns else [None] * len(out)
    out["model_check"] = [None if pd.isna(c) else bool(c) for c in checks]
    return out


def _counts(value, drive) -> dict | None:
    """A drive's exclusion counts per reason from a dict or its JSON text; None if not given."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return None
    if isinstance(value, str):
        value = json.loads(value)
    if not isinstance(value, dict) or not all(
        isinstance(n, (int, np.integer)) and n >= 0 for n in value.values()
    ):
        raise ValueError(
            f"drives['exclusions']: drive {drive!r} has {value!r}; expected counts per reason "
            "(a dict or its JSON text)"
        )
    return {str(k): int(n) for k, n in value.items()}


def _check_passes(passes, drives, network, period) -> pd.DataFrame:
    """The batch's passes with every column of the ``passes`` table, checked against the
    store's segments."""
    if not isinstance(passes, pd.DataFrame):
        raise TypeError(f"passes: expected a pandas DataFrame, got {type(passes).__name__}")
    missing = [c for c in _PASS_COLUMNS if c not in passes.columns]
    if missing:
        raise ValueError(
            f"passes lacks column(s) {', '.join(missing)}; expected {list(_PASS_COLUMNS)}"
        )
    out = passes.copy().reset_index(drop=True)
    out["drive"] = out["drive"].astype(str)
    unknown = sorted(set(out["drive"]) - set(drives["drive"]))
    if unknown:
        raise ValueError(f"passes['drive']: drives {unknown[:5]} are not in drives")
    out["road_id"] = out["road_id"].astype(str)
    for column in ("segment", "direction"):
        values = pd.to_numeric(out[column], errors="coerce")
        if values.isna().any() or np.any(values != np.round(values)):
            raise ValueError(f"passes[{column!r}]: expected integers")
        out[column] = values.astype(np.int64)
    if not out["direction"].isin([1, -1]).all():
        raise ValueError("passes['direction']: expected +1 (along the road) or -1 (against it)")
    known = network.set_index(["road_id", "segment"])["oneway"]
    where = pd.MultiIndex.from_frame(out[["road_id", "segment"]])
    found = where.isin(known.index)
    if not found.all():
        strays = sorted(set(where[~found].tolist()))
        raise ValueError(
            f"passes: segments {strays[:5]} are not the store's (road_id, segment); the store "
            f"was cut at its own segment length"
        )
    against = known.reindex(where).to_numpy() & (out["direction"].to_numpy() == -1)
    if against.any():
        strays = sorted(set(where[against].tolist()))
        raise ValueError(f"passes: {strays[:5]} are one-way roads; direction -1 is not theirs")
    excluded = out["excluded"] if "excluded" in out.columns else pd.Series([None] * len(out))
    out["excluded"] = [None if pd.isna(e) or e == "" else str(e) for e in excluded]
    usable = np.array([e is None for e in out["excluded"]], dtype=bool)
    for column in ("iri_left", "iri_right", "mri", "sd"):
        if column == "sd" and column not in out.columns:
            out["sd"] = np.nan
        values = pd.to_numeric(out[column], errors="coerce").to_numpy(dtype=float)
        checked = values[usable] if column != "sd" else values[usable & ~np.isnan(values)]
        if not np.all(np.isfinite(checked)) or np.any(checked < 0):
            raise ValueError(
                f"passes[{column!r}]: expected finite values >= 0 [m/km] in every pass without "
                "an exclusion reason"
            )
        out[column] = values
    if "road_class" in out.columns:
        classes = [None if pd.isna(c) else str(c).upper() for c in out["road_class"]]
        if not set(classes) - {None} <= set(ROAD_CLASSES):
            raise ValueError(
                f"passes['road_class']: expected ISO 8608 classes {', '.join(ROAD_CLASSES)}"
            )
        out["road_class"] = classes
    else:
        out["road_class"] = None
    info = drives.set_index("drive")
    vehicle = info["vehicle"].reindex(out["drive"]).to_numpy()
    if "vehicle" in out.columns and np.any(out["vehicle"].astype(str).to_numpy() != vehicle):
        raise ValueError("passes['vehicle']: differs from the car of the pass's drive in drives")
    out["vehicle"] = vehicle
    given = out["period"] if "period" in out.columns else pd.Series([None] * len(out))
    labels = np.array([None if pd.isna(x) or x == "" else str(x) for x in given], dtype=object)
    unlabelled = np.array([x is None for x in labels], dtype=bool)
    if not period:
        if not unlabelled.all():
            raise ValueError(
                "passes['period']: the store keeps no periods; create it with period= to keep them"
            )
        out["period"] = None
        return out
    starts = info["start"].reindex(out["drive"]).to_numpy()
    undated = unlabelled & np.array([x is None for x in starts], dtype=bool)
    if undated.any():
        drives_of = sorted(set(out.loc[undated, "drive"]))
        raise ValueError(
            f"passes: those of drives {drives_of[:5]} have no period and their drives no start"
        )
    if unlabelled.any():
        labels[unlabelled] = period_of(starts[unlabelled], period)
    out["period"] = labels
    return out


def _aggregate(conn, metadata, checks) -> dict:
    """The store's condition per value, from every usable pass (there is one at least); the
    cars that ``checks`` (:func:`_model_checks`) calls misfits are flagged."""
    columns = list(KEY) + ["vehicle", "sd"] + list(VALUES)
    if metadata["period"]:
        columns.append("period")
    fields = ", ".join(_quoted(c) for c in columns)
    usable = pd.read_sql_query(
        f"SELECT {fields} FROM passes WHERE excluded IS NULL ORDER BY fid", conn
    )
    options = dict(metadata["aggregation"])
    options["misfits"] = set(checks.loc[checks["misfit"], "vehicle"])
    return {
        value: aggregate_passes(usable, value=value, sd="sd" if value == "mri" else None, **options)
        for value in VALUES
    }


def _segment_rows(conditions, keys, network, classes) -> pd.DataFrame:
    """The ``segments`` rows of the keys (key columns and ``period``), all values merged."""
    by = list(keys.columns)
    table = keys
    for value, condition in conditions.items():
        part = condition.segments.merge(keys, on=by)
        part = part.rename(columns={s: _named(value, s) for s in _SEGMENT_STATS})
        if value != VALUES[0]:
            part = part.drop(columns="vehicles")
        table = table.merge(part, on=by, how="left")
    table = table.merge(network[["road_id", "segment", "start", "end"]], on=["road_id", "segment"])
    table = table.merge(classes, on=by, how="left") if classes is not None else table
    if "road_class" not in table.columns:
        table["road_class"] = None
    if "period" not in table.columns:
        table["period"] = None
    return table


def _median_class(passes, by) -> pd.DataFrame | None:
    """The lower median ISO 8608 class of each key's usable passes that give one."""
    given = passes.dropna(subset=["road_class"])
    if given.empty:
        return None
    index = given["road_class"].map({c: k for k, c in enumerate(ROAD_CLASSES)})
    rank = index.groupby([given[c] for c in by]).agg(
        lambda k: np.sort(k.to_numpy())[(k.size - 1) // 2]
    )
    out = rank.rename("road_class").reset_index()
    out["road_class"] = [ROAD_CLASSES[k] for k in out["road_class"]]
    return out


def _lines(rows, network) -> np.ndarray:
    """Each row's segment line, in its direction of travel."""
    lines = network.set_index(["road_id", "segment"]).geometry
    found = lines.reindex(pd.MultiIndex.from_frame(rows[["road_id", "segment"]])).to_numpy()
    against = rows["direction"].to_numpy() == -1
    found[against] = shapely.reverse(found[against])
    return found


def add_passes(path, drives, passes) -> StoreUpdate:
    """Add a batch of drives and their passes to a store, in one transaction.

    A drive whose file's content (SHA-256) is in the store already, or earlier in the batch, is
    skipped with its passes. The segments of the batch's usable passes, and those of the cars
    whose flag changed, are aggregated again (the module docstring says why every pass counts
    for the cars); their rows of ``segments`` and ``changes`` are replaced and ``vehicles`` is
    rewritten. Everything happens in one SQLite transaction: on any error, or if the process
    dies, the store is as it was.

    Parameters
    ----------
    path : str or Path
        The store (:func:`create_store`).
    drives : pandas.DataFrame
        One row per drive: ``drive`` (its id, unique in the store), ``vehicle`` (the car's id),
        ``file`` (the drive's file); optionally ``sha256`` (the hex SHA-256 of the file's bytes;
        computed from the file when absent), ``start`` and ``end`` (times; naive ones are UTC),
        ``km`` [km], ``matched_fraction`` (of the drive's fixes on the network) and
        ``exclusions`` (what was left out, counts per reason, a dict or its JSON text; where
        not given, the counts of the drive's passes' reasons). Other columns are not kept.
    passes : pandas.DataFrame
        One row per drive and segment covered: ``drive``, ``road_id``, ``segment``,
        ``direction`` (+1 along the road's digitisation, -1 against it), ``iri_left``,
        ``iri_right`` and ``mri`` [m/km]; optionally ``sd`` (the standard deviation of the
        pass's MRI [m/km], weighting it), ``road_class`` (ISO 8608 class of the pass's profile),
        ``excluded`` (the reason it is left out, or empty), ``vehicle`` (its drive's) and
        ``period`` (a label that sorts in time order; where empty, the period of the drive's
        ``start``, which it then needs; a store without periods takes none). Other columns are
        not kept.

    Returns
    -------
    StoreUpdate
        The drives added and skipped, the passes stored and the rows rewritten.
    """
    with _connect(path) as (conn, metadata):
        period = metadata["period"]
        drives = _check_drives(drives)
        with _transaction(conn):
            _migrate(conn)
            network = _read(conn, "network")
            passes = _check_passes(passes, drives, network, period)
            stored = dict(conn.execute("SELECT sha256, drive FROM drives").fetchall())
            clash = set(stored.values()) & set(drives["drive"])
            fresh = ~drives["sha256"].isin(list(stored)) & ~drives["sha256"].duplicated()
            clash -= {stored[h] for h in drives.loc[~fresh, "sha256"] if h in stored}
            if clash:
                raise ValueError(
                    f"drives['drive']: {sorted(clash)[:5]} are in the store with other files; "
                    "expected new drive ids"
                )
            added, skipped = drives[fresh], drives.loc[~fresh, "drive"]
            passes = passes[passes["drive"].isin(added["drive"])]
            reasons = passes.dropna(subset=["excluded"]).groupby(["drive", "excluded"]).size()
            exclusions = []
            for drive, given in zip(added["drive"], added["exclusions"]):
                counts = given
                if given is None:  # counted from the drive's passes
                    has = drive in reasons.index.get_level_values(0)
                    counts = {str(k): int(n) for k, n in reasons.loc[drive].items()} if has else {}
                exclusions.append(json.dumps(counts, sort_keys=True))
            added = added.assign(exclusions=exclusions, added=_now())
            _insert(conn, "drives", added)
            _insert(conn, "passes", passes)
            usable = passes["excluded"].isna().any()  # else no segment's value changes
            rows = _update_condition(conn, metadata, passes, network) if usable else 0
            now = _now()
            conn.execute("UPDATE gpkg_contents SET last_change = ?", (now,))
            conn.execute(
                f"UPDATE {_METADATA} SET value = ? WHERE key = 'updated'", (json.dumps(now),)
            )
    return StoreUpdate(tuple(added["drive"]), tuple(skipped), int(len(passes)), rows)


def _migrate(conn) -> None:
    """Add to an older store's tables the columns that :func:`add_passes` writes and it lacks
    (:data:`_MIGRATED`), NULL in its rows, within the batch's transaction."""
    types = {(t, n): kind for t, columns in _COLUMNS.items() for n, kind in columns}
    for table, name in _MIGRATED:
        present = {row[1] for row in conn.execute(f"PRAGMA table_info({table})")}
        if name not in present:
            conn.execute(f"ALTER TABLE {table} ADD COLUMN {_quoted(name)} {types[table, name]}")


def _nullable_booleans(column) -> pd.Series:
    """True, False or None per value of an SQLite BOOLEAN column read with NULLs."""
    return pd.Series([None if pd.isna(c) else bool(c) for c in column], column.index, object)


def _model_checks(conn) -> pd.DataFrame:
    """Per car, its drives whose model check ran (``drives_checked``) and failed
    (``drives_failed``), and ``misfit``: failed on more than half of them."""
    drives = pd.read_sql_query("SELECT vehicle, model_check FROM drives", conn)
    checked = drives.dropna(subset=["model_check"])
    counts = pd.DataFrame({"vehicle": drives["vehicle"].unique()})
    failed = checked.assign(failed=checked["model_check"] == 0).groupby("vehicle")["failed"]
    counts["drives_checked"] = counts["vehicle"].map(failed.size()).fillna(0).astype(int)
    counts["drives_failed"] = counts["vehicle"].map(failed.sum()).fillna(0).astype(int)
    counts["misfit"] = counts["drives_failed"] > counts["drives_checked"] / 2
    return counts


def _update_condition(conn, metadata, batch, network) -> int:
    """Aggregate the store again and replace the rows that can have changed; their number."""
    checks = _model_checks(conn)
    conditions = _aggregate(conn, metadata, checks)
    by = list(KEY) + (["period"] if metadata["period"] else [])
    touched = batch.loc[batch["excluded"].isna(), by]
    before = _read(conn, "vehicles").set_index("vehicle")
    changed = set()
    for value, condition in conditions.items():
        now = condition.vehicles.set_index("vehicle")["flagged"]
        was = before[_named(value, "flagged")].reindex(now.index, fill_value=False)
        changed |= set(now.index[now != was])
    if changed:
        placeholders = ", ".join("?" * len(changed))
        fields = ", ".join(_quoted(c) for c in by)
        query = (
            f"SELECT {fields} FROM passes WHERE excluded IS NULL AND vehicle IN ({placeholders})"
        )
        others = pd.DataFrame(conn.execute(query, sorted(changed)).fetchall(), columns=by)
        touched = pd.concat([touched, others])
    touched = touched.drop_duplicates().reset_index(drop=True)
    # the segments' rows
    usable = pd.read_sql_query(
        "SELECT "
        + ", ".join(_quoted(c) for c in by + ["road_class"])
        + " FROM passes WHERE excluded IS NULL AND road_class IS NOT NULL",
        conn,
    )
    rows = _segment_rows(conditions, touched, network, _median_class(usable, by))
    period = rows["period"].tolist()
    conn.executemany(
        "DELETE FROM segments WHERE road_id = ? AND segment = ? AND direction = ? AND period IS ?",
        zip(rows["road_id"], map(int, rows["segment"]), map(int, rows["direction"]), period),
    )
    _insert(conn, "segments", rows, _srs_id(conn), _lines(rows, network))
    # the changes of the touched segments' sides of the road, every pair of periods
    if metadata["period"]:
        sides = touched[list(KEY)].drop_duplicates()
        conn.executemany(
            "DELETE FROM changes WHERE road_id = ? AND segment = ? AND direction = ?",
            zip(sides["road_id"], map(int, sides["segment"]), map(int, sides["direction"])),
        )
        pair = list(KEY) + ["period_from", "period_to"]
        parts = [
            condition.changes.merge(sides, on=list(KEY)).rename(
                columns={s: _named(value, s) for s in _CHANGE_STATS}
            )
            for value, condition in conditions.items()
        ]
        changes = parts[0]
        for part in parts[1:]:
            changes = changes.merge(part, on=pair, how="outer")
        for value in VALUES:
            worse = _named(value, "worse")
            changes[worse] = changes[worse].fillna(False).astype(bool)
        if len(changes):
            _insert(conn, "changes", changes, _srs_id(conn), _lines(changes, network))
    # the cars, over the whole store
    parts = [
        condition.vehicles.drop(columns="misfit").rename(
            columns={s: _named(value, s) for s in _VEHICLE_STATS}
        )
        for value, condition in conditions.items()
    ]
    cars = parts[0]
    for part in parts[1:]:
        cars = cars.merge(part, on="vehicle")  # every value has every car
    cars = cars.merge(checks, on="vehicle", how="left")
    conn.execute("DELETE FROM vehicles")
    _insert(conn, "vehicles", cars.sort_values("vehicle", kind="stable"))
    return int(len(rows))


def read_store(path, layers=LAYERS) -> FleetStore:
    """Read the tables of a fleet store.

    Parameters
    ----------
    path : str or Path
        The store (:func:`create_store`).
    layers : sequence of str
        The layers to read (of :data:`LAYERS`); the others are None. A map needs its segments
        and changes, not the passes (one row per drive and segment: millions in a large store).

    Returns
    -------
    FleetStore
        The layers as GeoDataFrames (in the store's CRS) and DataFrames, and the metadata.
    """
    unknown = sorted(set(layers) - set(LAYERS))
    if unknown:
        raise ValueError(f"layers must be of {', '.join(LAYERS)}; got {', '.join(unknown)}")
    with _connect(path) as (conn, metadata):
        tables = {layer: _read(conn, layer) if layer in layers else None for layer in LAYERS}
    return FleetStore(**tables, metadata=metadata)


def store_info(path) -> dict:
    """A summary of a fleet store.

    Parameters
    ----------
    path : str or Path
        The store (:func:`create_store`).

    Returns
    -------
    dict
        ``segments`` (segments and directions with a usable pass), ``km`` (their length [km],
        each direction counted), ``network_km`` (the roads' length [km]), ``passes``,
        ``excluded`` (passes with an exclusion reason), ``drives``, ``vehicles``, ``flagged``
        (the cars flagged on MRI), ``periods`` (sorted), ``segment_length`` [m], ``crs`` (its
        name), ``roadss_version`` (that created the store) and ``updated`` (UTC, ISO 8601, or
        None before the first batch).
    """
    with _connect(path) as (conn, metadata):

        def one(query):
            return conn.execute(query).fetchone()[0]

        covered = (
            'SELECT COUNT(*), COALESCE(SUM(n."end" - n.start), 0) FROM (SELECT DISTINCT '
            "road_id, segment, direction FROM passes WHERE excluded IS NULL) AS p JOIN network "
            "AS n USING (road_id, segment)"
        )
        n_covered, metres = conn.execute(covered).fetchone()
        periods = conn.execute(
            "SELECT DISTINCT period FROM passes WHERE period IS NOT NULL ORDER BY period"
        ).fetchall()
        flagged = conn.execute(
            f"SELECT vehicle FROM vehicles WHERE {_named('mri', 'flagged')} ORDER BY vehicle"
        ).fetchall()
        return {
            "segments": int(n_covered),
            "km": metres / 1000.0,
            "network_km": one('SELECT COALESCE(SUM("end" - start), 0) FROM network') / 1000.0,
            "passes": int(one("SELECT COUNT(*) FROM passes")),
            "excluded": int(one("SELECT COUNT(*) FROM passes WHERE excluded IS NOT NULL")),
            "drives": int(one("SELECT COUNT(*) FROM drives")),
            "vehicles": int(one("SELECT COUNT(DISTINCT vehicle) FROM drives")),
            "flagged": [v for (v,) in flagged],
            "periods": [p for (p,) in periods],
            "segment_length": metadata["segment_length"],
            "crs": pyproj.CRS.from_wkt(metadata["crs"]).name,
            "roadss_version": metadata["roadss_version"],
            "updated": metadata["updated"],
        }


def export_store(path, out, format: str, layer: str = "segments") -> Path:
    """Export one layer of a fleet store as GeoJSON, GeoParquet or CSV, atomically.

    GeoJSON is written in WGS84 longitude and latitude (RFC 7946); GeoParquet in the store's
    CRS (in its metadata); CSV in the store's CRS with the line as WKT in a ``geometry`` column
    (the CSV itself carries no CRS: it is the metadata's). A layer without geometry goes to CSV
    only.

    Parameters
    ----------
    path : str or Path
        The store (:func:`create_store`).
    out : str or Path
        The output file.
    format : {"geojson", "geoparquet", "csv"}
        The format.
    layer : str
        The layer, one of :data:`LAYERS`.

    Returns
    -------
    Path
        ``out``.
    """
    check_choice("format", format, EXPORT_FORMATS)
    check_choice("layer", layer, LAYERS)
    if format != "csv" and layer not in _FEATURES:
        raise ValueError(f"layer: {layer!r} has no geometry; export it with format='csv'")
    out = Path(out)
    with _connect(path) as (conn, _):
        table = _read(conn, layer)
    with atomic_path(out) as tmp:
        if format == "geojson":
            os.unlink(tmp)  # GDAL creates the file
            table.to_crs(_WGS84).to_file(tmp, driver="GeoJSON", engine="pyogrio")
        elif format == "geoparquet":
            table.to_parquet(tmp, index=False)
        else:
            frame = pd.DataFrame(table)
            if layer in _FEATURES:
                frame["geometry"] = shapely.to_wkt(table.geometry.to_numpy(), rounding_precision=-1)
            frame.to_csv(tmp, index=False, lineterminator="\n")
    return out
