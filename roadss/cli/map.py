"""``roadss map``: a road network's condition from many drives, kept in a fleet store."""

from __future__ import annotations

import json
import os
from pathlib import Path

from roadss.cli.options import Parser, positive_int, warn_data
from roadss.core.registry import PERIODS, SCHEDULERS

__all__ = ["add_parser"]

_FORMATS = ("geojson", "geoparquet", "csv")
#: The relative error a segment's passes share: the standard deviation of the per-segment MRI
#: error at 5 passes or more on a simulated fleet (2.0-2.5 %, docs/network_survey/), which
#: does not fall with more passes.
SYSTEMATIC = 0.02


def _drives_of(manifests):
    """The manifests' drives, each file checked, as one table."""
    import pandas as pd  # heavy: pandas loads only when a command runs

    from roadss.workflows.survey import read_manifest  # heavy: loads NumPy/SciPy/shapely

    frames = [read_manifest(m) for m in manifests]
    drives = pd.concat(frames, ignore_index=True)
    if drives["drive"].duplicated().any():
        repeated = drives.loc[drives["drive"].duplicated(), "drive"].iloc[0]
        raise ValueError(f"drive {repeated!r} is in more than one manifest")
    return drives


def _survey_into(store, manifest, network, table, args):
    """Survey the manifest's drives and add them to ``store``; say what was done."""
    from roadss.network.store import add_passes  # heavy: loads NumPy/SciPy/shapely
    from roadss.workflows.survey import survey  # heavy: loads NumPy/SciPy/shapely

    drives, passes = survey(
        manifest, network, table, args.period, args.scheduler, args.workers, args.address
    )
    for _, drive in drives[drives["refused"].notna()].iterrows():
        warn_data(f"{drive['file']}: no pass: {drive['refused']}")
    misfit = [f for f, ok in zip(drives["file"], drives["model_check"]) if ok is False]
    if misfit:
        warn_data(
            f"{len(misfit)} of {len(drives)} drives' cars do not explain them (the model check; "
            f"first {misfit[0]}): their vehicle files may be wrong, their passes are kept"
        )
    update = add_passes(store, drives, passes)
    kept = int((passes["excluded"] == "").sum()) if len(passes) else 0
    return (
        f"{len(update.added)} drives added ({len(update.skipped)} already in), "
        f"{kept} passes kept of {len(passes)}, {update.rows} segment rows updated"
    )


def _build(args) -> int:
    """Build a store from a manifest of drives over a network file."""
    from roadss.network.referencing import segments  # heavy: loads NumPy/shapely/geopandas
    from roadss.network.roads import read_network  # heavy: loads NumPy/shapely/pyproj
    from roadss.network.store import create_store  # heavy: loads NumPy/SciPy/shapely

    out = Path(args.out)
    if out.exists():
        raise ValueError(f"--out {out} exists; add drives to it with roadss map add")
    _check_scheduler(args)
    manifest = _drives_of([args.manifest])
    network = read_network(
        args.network,
        id_field=args.id_field,
        oneway_field=args.oneway_field,
        name_field=args.name_field,
        crs=args.crs,
    )
    table = segments(network, args.segment)
    building = out.with_name(f".{out.stem}.building.gpkg")
    building.unlink(missing_ok=True)
    try:  # built beside, renamed when whole: --out is never half a store
        create_store(building, network, args.segment, args.period, systematic=args.systematic)
        done = _survey_into(building, manifest, network, table, args)
        os.replace(building, out)
    finally:
        building.unlink(missing_ok=True)
    print(f"{done} -> {out}")
    return 0


def _add(args) -> int:
    """Add the drives of manifests to a store (one transaction)."""
    from roadss.network.store import read_store  # heavy: loads NumPy/SciPy/shapely
    from roadss.workflows.survey import store_network  # heavy: loads NumPy/SciPy/shapely

    _check_scheduler(args)
    manifest = _drives_of(args.manifests)
    store = read_store(args.store)
    network, table = store_network(store)
    args.period = store.metadata.get("period")
    print(f"{_survey_into(args.store, manifest, network, table, args)} -> {args.store}")
    return 0


def _export(args) -> int:
    """Export a layer of a store."""
    from roadss.network.store import export_store  # heavy: loads NumPy/SciPy/shapely

    print(f"-> {export_store(args.store, args.out, args.format, layer=args.layer)}")
    return 0


def _info(args) -> int:
    """Print a store's summary."""
    from roadss.network.store import store_info  # heavy: loads NumPy/SciPy/shapely

    info = store_info(args.store)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    periods = ", ".join(info["periods"]) or "none"
    flagged = ", ".join(info["flagged"]) or "none"
    print(
        f"{args.store}: {info['segments']} segments and directions with passes "
        f"({info['km']:.1f} km of lane, of {info['network_km']:.1f} km of road; "
        f"{info['segment_length']:g} m segments, {info['crs']})"
    )
    print(
        f"  {info['passes']} passes ({info['excluded']} excluded) from {info['drives']} drives "
        f"of {info['vehicles']} vehicles; periods: {periods}; flagged vehicles: {flagged}"
    )
    print(f"  updated {info['updated']} (roadss {info['roadss_version']})")
    return 0


def _check_scheduler(args) -> None:
    if args.scheduler == "dask" and args.address is None:
        raise ValueError("--scheduler dask needs --address tcp://host:port")


def _run_options(p) -> None:
    p.add_argument(
        "--workers", type=positive_int, default=1, help="local worker processes (default 1)"
    )
    p.add_argument(
        "--scheduler",
        choices=SCHEDULERS,
        default="processes",
        help="where the drives run: local processes (default) or a Dask cluster (--address)",
    )
    p.add_argument("--address", default=None, help="Dask scheduler address, tcp://host:port")


def add_parser(subparsers) -> None:
    """Add the ``map`` command and its actions ``build``, ``add``, ``export``, ``info``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    group = subparsers.add_parser(
        "map",
        help="a road network's condition from many drives: build, add to, export a store",
        description="Drives of many cars (sensor CSVs or logs with GPS latitude, longitude) "
        "map-matched to your road network, their roads estimated and cut into segments, each "
        "segment's IRI (MRI, left, right) with its 95 % interval from every pass, each car's "
        "bias, the changes between periods, in a GeoPackage fleet store (see docs: From a fleet "
        "to a network map).",
    )
    actions = group.add_subparsers(
        dest="map_command", required=True, parser_class=Parser, metavar="ACTION"
    )
    p = actions.add_parser("build", help="a new store from a manifest of drives and a network")
    p.add_argument(
        "manifest",
        help="CSV of drives: file (a sensor CSV or log with latitude, longitude), and "
        "optionally drive, vehicle_file, vehicle, channels, period, start",
    )
    p.add_argument("--network", required=True, help="roads: GeoJSON, GeoPackage or Shapefile")
    p.add_argument("--id-field", default="id", help="the roads' id field (default id)")
    p.add_argument("--oneway-field", default=None, help="the roads' one-way field")
    p.add_argument("--name-field", default=None, help="the roads' name field")
    p.add_argument(
        "--crs", default=None, help="metric CRS to work in (default the data's UTM zone)"
    )
    p.add_argument(
        "--segment", default="100", help="segment length: 100 (m), 100m or 0.1mi (default 100)"
    )
    p.add_argument(
        "--period",
        choices=PERIODS,
        default="month",
        help="period of a drive from its start time where the manifest gives no period label "
        "(default month)",
    )
    p.add_argument(
        "--systematic",
        type=float,
        default=SYSTEMATIC,
        help="relative standard deviation of the error a segment's passes share, added to its "
        f"interval (default {SYSTEMATIC:g}: measured on simulated fleets, docs: network)",
    )
    _run_options(p)
    p.add_argument("--out", required=True, help="the store to write (.gpkg; must not exist)")
    p.set_defaults(func=_build)
    p = actions.add_parser("add", help="add drives to a store (drives already in are skipped)")
    p.add_argument("store", help="the store (.gpkg)")
    p.add_argument("manifests", nargs="+", metavar="MANIFEST", help="CSV(s) of drives")
    _run_options(p)
    p.set_defaults(func=_add)
    p = actions.add_parser("export", help="export a layer of a store")
    p.add_argument("store", help="the store (.gpkg)")
    p.add_argument("--format", choices=_FORMATS, required=True, help="output format")
    p.add_argument(
        "--layer",
        choices=("segments", "changes", "passes", "drives", "vehicles", "network"),
        default="segments",
        help="layer (default segments; passes, drives and vehicles as csv only)",
    )
    p.add_argument("--out", required=True, help="output file")
    p.set_defaults(func=_export)
    p = actions.add_parser("info", help="what a store holds")
    p.add_argument("store", help="the store (.gpkg)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_info)
