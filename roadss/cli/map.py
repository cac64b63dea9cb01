"""``roadss map``: a road network's condition from many drives, kept in a fleet store."""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

from roadss.cli.options import Parser, positive_float, positive_int, warn_data
from roadss.core.registry import PERIODS, SCHEDULERS, WEIGHT_BANDS

__all__ = ["add_parser"]

_FORMATS = ("geojson", "geoparquet", "csv")
#: The relative error a segment's passes share, which more passes do not average out: on a
#: simulated fleet (docs/network_survey/), the shared error that 95 % of the segments with 5
#: passes or more need beside their passes' scatter to hold their true MRI (0.43 %).
SYSTEMATIC = 0.0043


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
    from roadss.network.store import create_store  # heavy: loads NumPy/SciPy/shapely

    out = Path(args.out)
    if out.exists():
        raise ValueError(f"--out {out} exists; add drives to it with roadss map add")
    _check_scheduler(args)
    manifest = _drives_of([args.manifest])
    network = _read_network(args)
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


def _wavelengths(text):
    """``--weight-bands``: comma-separated wavelengths [m], or ``none`` (one weight per pass)."""
    if text.strip().lower() == "none":
        return ()
    try:
        edges = tuple(float(item) for item in text.split(","))
    except ValueError:
        edges = ()
    if not edges or not all(0 < a < b for a, b in zip(edges, edges[1:] + (math.inf,))):
        raise argparse.ArgumentTypeError(
            f"expected increasing positive wavelengths in metres, comma-separated, or 'none', "
            f"got {text!r}"
        )
    return edges


def _fuse(args) -> int:
    """Fuse each lane's passes of a manifest's drives into one profile per road and direction."""
    from roadss.network.fusion import fuse_lanes, write_fused  # heavy: loads NumPy/SciPy
    from roadss.network.referencing import segments  # heavy: loads NumPy/shapely/geopandas
    from roadss.workflows.survey import survey  # heavy: loads NumPy/SciPy/shapely

    _check_scheduler(args)
    manifest = _drives_of([args.manifest])
    network = _read_network(args)
    drives, _, profiles = survey(
        manifest,
        network,
        segments(network, 100.0),
        args.period,
        args.scheduler,
        args.workers,
        args.address,
        keep_profiles=True,
    )
    for _, drive in drives[drives["refused"].notna()].iterrows():
        warn_data(f"{drive['file']}: no pass: {drive['refused']}")
    fused = fuse_lanes(
        profiles,
        min_passes=args.min_passes,
        max_shift=args.max_shift,
        weight_bands=args.weight_bands,
    )
    for lane in fused:
        write_fused(lane, args.out)
    used = sum(int(lane.alignment["used"].sum()) for lane in fused)
    print(
        f"{len(fused)} lanes fused from {used} of {len(profiles)} passes "
        f"({len(drives)} drives) -> {args.out}"
    )
    return 0


def _report(args) -> int:
    """Write a store's web map and network report into a folder."""
    from roadss.road.iri_bands import parse_bands  # heavy: loads NumPy
    from roadss.workflows.network_report import write_network_report  # heavy: matplotlib
    from roadss.workflows.web_map import write_web_map  # heavy: loads NumPy/shapely

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file; expected a folder for the report")
    if args.tiles_attribution and not args.tiles:
        raise ValueError("--tiles-attribution credits the tiles of --tiles: give --tiles too")
    bands = parse_bands(args.bands, args.units)
    page = write_web_map(
        args.store,
        out,
        bands,
        tiles=args.tiles,
        tiles_attribution=args.tiles_attribution,
    )
    written = write_network_report(args.store, out, bands, worst=args.worst)
    print(f"map -> {page} (open it in a browser; it needs no network)")
    print(f"report -> {written[0]} and {len(written) - 1} more files in {out}")
    return 0


def _read_network(args):
    """The network file of ``--network`` with the options of :func:`_network_options`."""
    from roadss.network.roads import read_network  # heavy: loads NumPy/shapely/pyproj

    highways = None
    if args.highways is not None:
        from roadss.network.osm import DRIVABLE  # heavy: loads osmium

        kinds = {k.strip() for k in args.highways.split(",") if k.strip()}
        highways = (kinds - {"drivable"}) | (DRIVABLE if "drivable" in kinds else set())
    return read_network(
        args.network,
        id_field=args.id_field,
        oneway_field=args.oneway_field,
        name_field=args.name_field,
        crs=args.crs,
        class_field=args.class_field,
        highways=highways,
    )


def _network_options(p) -> None:
    p.add_argument(
        "--network",
        required=True,
        help="roads: GeoJSON, GeoPackage, Shapefile or an OpenStreetMap extract (.osm.pbf, .osm)",
    )
    p.add_argument("--id-field", default="id", help="the roads' id field (default id)")
    p.add_argument("--oneway-field", default=None, help="the roads' one-way field")
    p.add_argument("--name-field", default=None, help="the roads' name field")
    p.add_argument(
        "--class-field",
        default=None,
        help="the roads' functional class field (motorway, arterial, ...; default every road "
        "unclassified)",
    )
    p.add_argument(
        "--highways",
        default=None,
        help="an OpenStreetMap extract's highway kinds read as roads, comma-separated; "
        "'drivable' is the default set (motorway to residential, no service): "
        "drivable,service adds service roads",
    )
    p.add_argument(
        "--crs", default=None, help="metric CRS to work in (default the data's UTM zone)"
    )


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
    """Add the ``map`` command and its actions: build, add, export, report, info, fuse.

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
    _network_options(p)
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
    p = actions.add_parser(
        "report",
        help="the store's web map (index.html, offline) and report (summary.md, figures, CSV)",
        description="Writes DIR/index.html, a map of every segment coloured by its IRI band "
        "that opens from disk with no network (a layer per period and per change, a popup "
        "per segment with its interval, passes and cars, a road search), and the network "
        "report: summary.md, PNG figures and segments.csv.",
    )
    p.add_argument("store", help="the store (.gpkg)")
    p.add_argument("--out", required=True, help="the folder to write (created if missing)")
    p.add_argument(
        "--bands",
        default=None,
        help="comma-separated IRI edges between bands, in --units (default the US federal "
        "good < 1.5, poor > 2.7 m/km, i.e. 95 and 170 in/mi)",
    )
    p.add_argument(
        "--units",
        choices=("m/km", "in/mi"),
        default="m/km",
        help="units of --bands and of every value shown (default m/km)",
    )
    p.add_argument(
        "--tiles",
        default=None,
        help="background tile URL template with {z}/{x}/{y} (default none: the page works "
        "offline; with tiles the browser fetches them)",
    )
    p.add_argument(
        "--tiles-attribution", default="", help="the tiles' attribution shown on the map"
    )
    p.add_argument(
        "--worst", type=positive_int, default=20, help="roughest segments listed (default 20)"
    )
    p.set_defaults(func=_report)
    p = actions.add_parser("info", help="what a store holds")
    p.add_argument("store", help="the store (.gpkg)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_info)
    p = actions.add_parser(
        "fuse",
        help="each road's passes aligned by their profiles and averaged: ERD per road and "
        "direction",
        description="The drives of a manifest map-matched and estimated as for build; each "
        "lane's (road and direction's) passes aligned to each other by their profiles (GPS "
        "alone is metres off) and averaged, per period: <out>/<period>/<road>_<fwd|rev>.erd "
        "(tracks left, right, in chainage order) and .json (the passes used and their shifts).",
    )
    p.add_argument("manifest", help="CSV of drives, as for build")
    _network_options(p)
    p.add_argument(
        "--period",
        choices=PERIODS,
        default="month",
        help="period of a drive from its start time where the manifest gives none (default "
        "month); each period's passes are fused apart",
    )
    p.add_argument(
        "--min-passes",
        type=positive_int,
        default=1,
        help="least passes of a lane to fuse it (default 1)",
    )
    p.add_argument(
        "--max-shift",
        type=positive_float,
        default=25.0,
        help="largest chainage error searched, metres each way (default 25)",
    )
    p.add_argument(
        "--weight-bands",
        type=_wavelengths,
        default=WEIGHT_BANDS,
        help="wavelengths [m], comma-separated and increasing, at which the passes are cut into "
        "bands that each weigh the passes by their own noise there (default "
        f"{','.join(f'{w:g}' for w in WEIGHT_BANDS)}); 'none': one weight per pass",
    )
    _run_options(p)
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_fuse)
