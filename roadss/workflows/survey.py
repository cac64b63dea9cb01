"""A network survey: many drives of many cars -> each drive's passes -> each segment's condition.

Per drive (:func:`survey_drive`): the sensors and the GPS fixes are read from the same file; the
fixes are projected to the network's CRS and map-matched
(:class:`~roadss.network.matching.MapMatcher`), which gives the front axle's road, direction and
chainage at every sensor sample (the GPS antenna taken at the front axle); the speed channel's
scale is measured against the matched GPS distance and applied where it is off
(:func:`~roadss.network.speed_scale.speed_scale`); the road under the wheels is estimated as
``roadss estimate`` does, without the drive's own summaries
(:func:`~roadss.workflows.pipeline.fit_road`, the drive's vehicle file where the manifest
names one); and every segment the drive covers whole gets its IRI
(:func:`~roadss.network.passes.segment_passes`). A drive whose data the checks refuse gives no
pass and says why. Per network (:func:`survey`): the drives run in local processes or on Dask;
the fleet store (:mod:`roadss.network.store`) aggregates their passes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import shapely
from scipy import integrate

from roadss.core.parallel import run_tasks
from roadss.core.validation import DataWarning
from roadss.io.gps import read_gps
from roadss.io.logs import log_kind, read_channel_map, read_log
from roadss.io.sensors import read_sensor_csv
from roadss.network.aggregation import period_of
from roadss.network.fusion import pass_profiles
from roadss.network.matching import MapMatcher
from roadss.network.passes import PASS_COLUMNS, segment_passes
from roadss.network.roads import RoadNetwork
from roadss.network.speed_scale import speed_scale
from roadss.vehicle.files import read_vehicle
from roadss.workflows.pipeline import fit_road

__all__ = [
    "MANIFEST_COLUMNS",
    "DriveSurvey",
    "file_hash",
    "read_manifest",
    "store_network",
    "survey",
    "survey_drive",
]

#: The manifest's columns: the drive's file (required), and optionally the drive's id (default
#: the file's name), its vehicle file, the vehicle's id (default the vehicle file's name), its
#: channel map, its period and its start time (ISO 8601, UTC).
MANIFEST_COLUMNS = ("drive", "file", "vehicle_file", "vehicle", "channels", "period", "start")


@dataclass(frozen=True)
class DriveSurvey:
    """One drive's passes and its record.

    Attributes
    ----------
    passes : pandas.DataFrame
        One row per segment covered (:data:`~roadss.network.passes.PASS_COLUMNS`) with the
        drive's ``drive``, ``vehicle`` and ``period``.
    record : dict
        ``drive``, ``file``, ``sha256``, ``vehicle``, ``period``, ``start`` and ``end`` (ISO
        8601 UTC, from the manifest's start; None without), ``km`` (matched distance),
        ``matched_fraction`` (fixes on the network), ``exclusions`` (``{reason: segments}``;
        a refused drive counts ``refused``), ``model_check`` (passed or not, None without one),
        ``speed_scale`` (the speed channel's scale against the GPS distance; None without a
        speed channel, NaN without a long enough run), ``refused`` (the checks' message when
        the drive gave no pass, else None) and ``warnings`` (the speed's correction and what the
        estimate warned of, one message each).
    profiles : tuple of PassProfile
        The drive's passes of each lane, its estimated front tracks on its own chainage
        (:func:`~roadss.network.fusion.pass_profiles`), kept when asked for
        (``keep_profiles=True``); empty otherwise.
    """

    passes: pd.DataFrame
    record: dict
    profiles: tuple = ()


def file_hash(path) -> str:
    """The SHA-256 of a file's bytes (hex): a drive already surveyed is known by it.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        64 hex digits.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_manifest(path) -> pd.DataFrame:
    """Read a manifest of drives (CSV), paths made absolute from the manifest's folder.

    Parameters
    ----------
    path : str or Path
        A CSV whose columns are among :data:`MANIFEST_COLUMNS` (``file`` required).

    Returns
    -------
    pandas.DataFrame
        One row per drive, every column of :data:`MANIFEST_COLUMNS` (missing ones empty).
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"manifest {str(path)!r} does not exist")
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    if "file" not in frame.columns:
        raise ValueError(
            f"manifest {str(path)!r} needs a 'file' column; it has {', '.join(frame.columns)}"
        )
    for column in MANIFEST_COLUMNS:
        if column not in frame.columns:
            frame[column] = ""
    for column in ("file", "vehicle_file", "channels"):
        frame[column] = [str((path.parent / v).resolve()) if v else "" for v in frame[column]]
    missing = [
        f for f in list(frame["file"]) + list(frame["vehicle_file"]) if f and not Path(f).is_file()
    ]
    if missing:
        raise ValueError(f"manifest {str(path)!r} names a missing file: {missing[0]}")
    frame["vehicle"] = [
        v or (Path(f).stem if f else "nominal")
        for v, f in zip(frame["vehicle"], frame["vehicle_file"])
    ]
    return frame[list(MANIFEST_COLUMNS)]


def survey_drive(
    drive: dict, network, table, period: str = "month", keep_profiles: bool = False
) -> DriveSurvey:
    """The passes of one drive over the network's segments.

    Parameters
    ----------
    drive : dict
        A manifest row (:func:`read_manifest`): ``file``, ``vehicle_file``, ``vehicle``,
        ``channels``, ``period``, ``start``.
    network : RoadNetwork
        The roads.
    table : pandas.DataFrame
        Their segments (:func:`~roadss.network.referencing.segments`).
    period : {"month", "quarter", "year"} or None
        The period of a drive whose manifest row gives a ``start`` but no ``period`` (None:
        no period).
    keep_profiles : bool
        Keep the drive's estimated tracks of each lane on its chainage, for profile fusion
        (:mod:`roadss.network.fusion`).

    Returns
    -------
    DriveSurvey
        Its passes, record and (with ``keep_profiles``) profiles; a ``ValueError`` for a drive
        without GPS or whose fixes lie off the network (the data checks' refusal is in the
        record instead).
    """
    path = Path(drive["file"])
    channels = read_channel_map(drive["channels"]) if drive.get("channels") else None
    if channels is not None or log_kind(path) != "csv":
        sensors, _ = read_log(path, channels)
    else:
        sensors = read_sensor_csv(path)
    label = drive.get("period") or (
        period_of([drive["start"]], period)[0] if drive.get("start") and period else ""
    )
    start = pd.Timestamp(drive["start"]) if drive.get("start") else None
    record = {
        "drive": drive["drive"],
        "file": str(path),
        "sha256": file_hash(path),
        "vehicle": drive["vehicle"],
        "period": label,
        "start": None if start is None else start.isoformat(),
        "end": None
        if start is None
        else (start + pd.Timedelta(seconds=float(sensors.time[-1] - sensors.time[0]))).isoformat(),
        "km": 0.0,
        "matched_fraction": 0.0,
        "exclusions": {},
        "model_check": None,
        "speed_scale": None,
        "refused": None,
        "warnings": [],
    }
    track = read_gps(path, channels)
    x, y = network.to_metric(track.longitude, track.latitude)
    matcher = MapMatcher(network)
    # the speed channel's distance carries the chainage from fix to fix
    odometer = None
    if sensors.speed is not None:
        odometer = integrate.cumulative_trapezoid(sensors.speed, sensors.time, initial=0.0)
    matched = matcher.match(
        track.time,
        x,
        y,
        odometer=None if odometer is None else np.interp(track.time, sensors.time, odometer),
    )
    if matched.n_matched == 0:
        raise ValueError(
            f"{path}: no GPS fix lies within {matcher.radius:g} m of a road of the network: "
            "is it the network of this drive (and its CRS right)?"
        )
    road, direction, chainage = matched.at(sensors.time, odometer)
    record["matched_fraction"] = matched.n_matched / matched.n_fixes
    on = road >= 0
    steps = np.abs(np.diff(chainage)) * (on[1:] & on[:-1] & (road[1:] == road[:-1]))
    record["km"] = float(np.nansum(steps) / 1000)
    vehicle = read_vehicle(drive["vehicle_file"]) if drive.get("vehicle_file") else None
    corrected = []
    if sensors.speed is not None:
        scale = speed_scale(matched, sensors.time, sensors.speed)
        record["speed_scale"] = scale.scale
        if scale.significant:  # the tyre's radius is not the one the channel assumes
            sensors = dataclasses.replace(sensors, speed=sensors.speed * scale.scale)
            corrected = [f"{scale.describe()}: the speed is scaled by {scale.scale:.4f}"]
    record["warnings"] = corrected
    try:
        with warnings.catch_warnings(record=True) as caught:  # kept in the record, not printed
            warnings.simplefilter("always", DataWarning)
            fit = fit_road(sensors, vehicle=vehicle)
        record["warnings"] = corrected + [
            str(w.message) for w in caught if w.category is DataWarning
        ]
    except ValueError as exc:  # the data checks refuse the drive: no pass, and why
        record["refused"], record["exclusions"] = str(exc), {"refused": 1}
        return DriveSurvey(_empty_passes(), record)
    if fit.model_check is not None:
        record["model_check"] = bool(fit.model_check.passed)
    front = [fit.road_names.index(n) for n in ("road_fl", "road_fr")]
    speed = (
        sensors.speed
        if sensors.speed is not None
        else np.full(sensors.time.size, float(np.mean(fit.speed)))
    )
    passes = segment_passes(
        table,
        road,
        direction,
        chainage,
        fit.distance,
        fit.roads[front],
        speed,
        correction=getattr(fit.estimator, "iri_correction_", None),
    )
    record["exclusions"] = {
        str(k): int(v)
        for k, v in passes.loc[passes["excluded"] != "", "excluded"].value_counts().items()
    }
    passes = passes.assign(drive=drive["drive"], vehicle=drive["vehicle"], period=label)
    profiles = ()
    if keep_profiles:
        profiles = tuple(
            pass_profiles(
                road,
                direction,
                chainage,
                sensors.time,
                fit.roads[front],
                speed,
                network.road_ids,
                drive=drive["drive"],
                vehicle=drive["vehicle"],
                period=label,
                correction=getattr(fit.estimator, "iri_correction_", None),
            )
        )
    return DriveSurvey(passes, record, profiles)


def _empty_passes() -> pd.DataFrame:
    return pd.DataFrame(columns=list(PASS_COLUMNS) + ["drive", "vehicle", "period"])


def _file_size(file) -> int:
    """Bytes of ``file``, 0 where it cannot be read (its drive's task says why)."""
    try:
        return os.path.getsize(file)
    except OSError:
        return 0


def _survey_task(task):
    """:func:`survey_drive` of one ``(drive, network, table, period, keep_profiles)`` (a worker's
    task)."""
    return survey_drive(*task)


def survey(
    manifest,
    network,
    table,
    period="month",
    scheduler="processes",
    workers=1,
    address=None,
    keep_profiles=False,
):
    """Survey a network from many drives: every drive's passes and record.

    Parameters
    ----------
    manifest : pandas.DataFrame
        The drives (:func:`read_manifest`).
    network : RoadNetwork
        The roads.
    table : pandas.DataFrame
        Their segments (:func:`~roadss.network.referencing.segments`).
    period : {"month", "quarter", "year"} or None
        The period of drives with a start time and no period (None: no period).
    scheduler : {"processes", "dask"}
        Where the drives run (:func:`roadss.core.parallel.run_tasks`).
    workers : int
        Local worker processes.
    address : str or dask.distributed.Client, optional
        Dask scheduler (``scheduler="dask"``).
    keep_profiles : bool
        Also return every drive's pass profiles (:func:`survey_drive`).

    Returns
    -------
    drives : pandas.DataFrame
        One row per drive: its record (:class:`DriveSurvey`), in the manifest's order.
    passes : pandas.DataFrame
        Every drive's passes, as :func:`roadss.network.store.add_passes` takes them.
    profiles : list of PassProfile
        With ``keep_profiles`` only: every drive's pass profiles, in the manifest's order.
    """
    tasks = [
        (row._asdict(), network, table, period, keep_profiles)
        for row in manifest.itertuples(index=False)
    ]
    # the longest drives (the largest files) first: no worker is left with a long one at the end
    tasks.sort(key=lambda task: -_file_size(task[0]["file"]))
    results = {
        r.record["drive"]: r for r in run_tasks(_survey_task, tasks, scheduler, workers, address)
    }
    ordered = [results[d] for d in manifest["drive"]]  # workers finish in any order
    passes = pd.concat([r.passes for r in ordered], ignore_index=True)
    drives = pd.DataFrame([r.record for r in ordered])
    if keep_profiles:
        return drives, passes, [p for r in ordered for p in r.profiles]
    return drives, passes


def store_network(store):
    """The roads and segments of a fleet store, as :func:`survey` takes them.

    Parameters
    ----------
    store : roadss.network.store.FleetStore
        The store's tables (:func:`~roadss.network.store.read_store`).

    Returns
    -------
    network : RoadNetwork
        Each road's line, its segments' lines joined in chainage order.
    table : geopandas.GeoDataFrame
        The segments.
    """
    table = store.network.sort_values(["road", "segment"]).reset_index(drop=True)
    roads = table.groupby("road", sort=True)
    lines, ids, oneway, names = [], [], [], []
    for _, rows in roads:
        coords = [np.asarray(g.coords) for g in rows.geometry]
        joined = np.concatenate([coords[0]] + [c[1:] for c in coords[1:]])
        lines.append(shapely.LineString(joined))
        ids.append(rows["road_id"].iloc[0])
        oneway.append(bool(rows["oneway"].iloc[0]))
        name = rows["name"].iloc[0]
        names.append(None if pd.isna(name) else str(name))
    network = RoadNetwork(tuple(ids), tuple(lines), np.array(oneway), tuple(names), table.crs)
    return network, table
