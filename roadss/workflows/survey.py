"""A network survey: many drives of many cars -> each drive's passes -> each segment's condition.

Per drive (:func:`survey_drive`): the sensors and the GPS fixes are read from the same file; the
fixes are projected to the network's CRS and map-matched (:class:`~roadss.network.matching.
MapMatcher`), which gives the front axle's road, direction and chainage at every sensor sample
(the GPS antenna taken at the front axle); the road under the wheels is estimated as ``roadss
estimate`` does (:func:`~roadss.workflows.pipeline.estimate_road`, the drive's vehicle file where
the manifest names one); and every segment the drive covers whole gets its IRI
(:func:`~roadss.network.passes.segment_passes`). A drive whose data the checks refuse gives no
pass and says why. Per network (:func:`survey`): the drives run in local processes or on Dask,
and the passes are aggregated per segment, direction and period
(:func:`~roadss.network.aggregation.aggregate_passes`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from roadss.core.parallel import run_tasks
from roadss.io.gps import read_gps
from roadss.io.logs import log_kind, read_channel_map, read_log
from roadss.io.sensors import read_sensor_csv
from roadss.network.aggregation import aggregate_passes, period_of
from roadss.network.matching import MapMatcher
from roadss.network.passes import PASS_COLUMNS, segment_passes
from roadss.vehicle.files import read_vehicle
from roadss.workflows.pipeline import estimate_road

__all__ = [
    "MANIFEST_COLUMNS",
    "DriveSurvey",
    "Survey",
    "file_hash",
    "read_manifest",
    "survey",
    "survey_drive",
]

#: The manifest's columns: the drive's file (required), and optionally its vehicle file, the
#: vehicle's id, its channel map, its period and its start time (ISO 8601).
MANIFEST_COLUMNS = ("file", "vehicle_file", "vehicle", "channels", "period", "start")


@dataclass(frozen=True)
class DriveSurvey:
    """One drive's passes and its record.

    Attributes
    ----------
    passes : pandas.DataFrame
        One row per segment covered (:data:`~roadss.network.passes.PASS_COLUMNS`) with the
        drive's ``drive``, ``vehicle`` and ``period``.
    record : dict
        ``file``, ``sha256``, ``vehicle``, ``period``, ``start_time`` and ``end_time`` [s],
        ``km`` (matched distance), ``matched_fraction`` (fixes on the network), ``exclusions``
        (``{reason: segments}``), ``model_check`` (passed or not, None without one) and
        ``refused`` (the checks' message when the drive gave no pass, else None).
    """

    passes: pd.DataFrame
    record: dict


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


def survey_drive(drive: dict, network, table, period: str = "month") -> DriveSurvey:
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
    period : {"month", "quarter", "year"}
        The period of a drive whose manifest row gives a ``start`` but no ``period``.

    Returns
    -------
    DriveSurvey
        Its passes and record.
    """
    path = Path(drive["file"])
    channels = read_channel_map(drive["channels"]) if drive.get("channels") else None
    if channels is not None or log_kind(path) != "csv":
        sensors, _ = read_log(path, channels)
    else:
        sensors = read_sensor_csv(path)
    label = drive.get("period") or (
        period_of([drive["start"]], period)[0] if drive.get("start") else ""
    )
    record = {
        "file": str(path),
        "sha256": file_hash(path),
        "vehicle": drive["vehicle"],
        "period": label,
        "start_time": float(sensors.time[0]),
        "end_time": float(sensors.time[-1]),
        "km": 0.0,
        "matched_fraction": 0.0,
        "exclusions": {},
        "model_check": None,
        "refused": None,
    }
    track = read_gps(path, channels)
    x, y = network.to_metric(track.longitude, track.latitude)
    matched = MapMatcher(network).match(track.time, x, y)
    road, direction, chainage = matched.at(sensors.time)
    record["matched_fraction"] = matched.n_matched / matched.n_fixes
    on = road >= 0
    steps = np.abs(np.diff(chainage)) * (on[1:] & on[:-1] & (road[1:] == road[:-1]))
    record["km"] = float(np.nansum(steps) / 1000)
    vehicle = read_vehicle(drive["vehicle_file"]) if drive.get("vehicle_file") else None
    try:
        estimate = estimate_road(sensors, vehicle=vehicle)
    except ValueError as exc:  # the data checks refuse the drive: no pass, and why
        record["refused"] = str(exc)
        return DriveSurvey(_empty_passes(), record)
    if estimate.model_check is not None:
        record["model_check"] = bool(estimate.model_check["passed"])
    front = [estimate.road_names.index(n) for n in ("road_fl", "road_fr")]
    speed = (
        sensors.speed if sensors.speed is not None else np.full(sensors.time.size, estimate.speed)
    )
    passes = segment_passes(
        table, road, direction, chainage, estimate.distance, estimate.roads[front], speed
    )
    record["exclusions"] = {
        str(k): int(v)
        for k, v in passes.loc[passes["excluded"] != "", "excluded"].value_counts().items()
    }
    passes = passes.assign(drive=record["sha256"][:16], vehicle=drive["vehicle"], period=label)
    return DriveSurvey(passes, record)


def _empty_passes() -> pd.DataFrame:
    return pd.DataFrame(columns=list(PASS_COLUMNS) + ["drive", "vehicle", "period"])


def _survey_task(task):
    """:func:`survey_drive` of one ``(drive, network, table, period)`` (a worker's task)."""
    return survey_drive(*task)


@dataclass(frozen=True)
class Survey:
    """The passes and drives of a survey, and the condition of the network they give.

    Attributes
    ----------
    passes : pandas.DataFrame
        Every drive's passes (:class:`DriveSurvey`).
    drives : pandas.DataFrame
        One row per drive: its record.
    condition : NetworkCondition or None
        The segments' MRI, the cars' biases and the changes
        (:func:`~roadss.network.aggregation.aggregate_passes` of the kept passes; None when no
        pass was kept).
    """

    passes: pd.DataFrame
    drives: pd.DataFrame
    condition: object


def survey(
    manifest, network, table, period="month", scheduler="processes", workers=1, address=None
) -> Survey:
    """Survey a network from many drives: each drive's passes, then each segment's condition.

    Parameters
    ----------
    manifest : pandas.DataFrame
        The drives (:func:`read_manifest`).
    network : RoadNetwork
        The roads.
    table : pandas.DataFrame
        Their segments (:func:`~roadss.network.referencing.segments`).
    period : {"month", "quarter", "year"}
        The period of drives with a start time and no period.
    scheduler : {"processes", "dask"}
        Where the drives run (:func:`roadss.core.parallel.run_tasks`).
    workers : int
        Local worker processes.
    address : str or dask.distributed.Client, optional
        Dask scheduler (``scheduler="dask"``).

    Returns
    -------
    Survey
        The passes, the drives and the aggregated condition.
    """
    tasks = [(row._asdict(), network, table, period) for row in manifest.itertuples(index=False)]
    results = list(run_tasks(_survey_task, tasks, scheduler, workers, address))
    results.sort(key=lambda r: r.record["file"])  # workers finish in any order
    passes = pd.concat([r.passes for r in results], ignore_index=True)
    drives = pd.DataFrame([r.record for r in results])
    kept = passes[passes["excluded"] == ""]
    condition = aggregate_passes(kept, value="mri") if not kept.empty else None
    return Survey(passes, drives, condition)
