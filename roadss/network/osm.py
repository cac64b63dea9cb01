"""Roads from an OpenStreetMap extract: the drivable ways, their one-way rules, names and classes.

An extract (``.osm.pbf``, or ``.osm`` XML) is read with pyosmium, which keeps every node's
location in memory and hands each way its nodes' coordinates. Each way tagged ``highway`` of the
kinds asked (:data:`DRIVABLE` by default) is one road, in WGS84 degrees: its id ``way/<id>`` (as
openstreetmap.org names it), its name (``name``, else ``ref``), its functional class (the
``highway`` value) and whether it is one-way (:func:`read_osm_roads` says how that is read).
:func:`~roadss.network.roads.read_network` reads an OSM file through this module and projects
the roads to metres as it does any network file.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import osmium
import shapely

from roadss.core.validation import DataWarning

__all__ = ["DRIVABLE", "OsmRoads", "read_osm_roads"]

#: The ``highway`` kinds read by default: the public roads a car drives on, from motorways to
#: residential streets and their ``_link`` ramps. ``service`` (driveways, car-park aisles, alleys)
#: is left out, so that a drive in a car park is off the network rather than matched to an
#: aisle; add it with ``DRIVABLE | {"service"}``. Paths, tracks, cycleways, footways, roads
#: under construction and proposed ones are never roads here.
DRIVABLE = frozenset(
    {
        "motorway",
        "motorway_link",
        "trunk",
        "trunk_link",
        "primary",
        "primary_link",
        "secondary",
        "secondary_link",
        "tertiary",
        "tertiary_link",
        "unclassified",
        "residential",
        "living_street",
    }
)

_ONEWAY = {"yes", "true", "1"}
_REVERSED = {"-1"}
# a reversible or alternating way carries traffic both ways (at different times): two-way here
_TWO_WAY = {"no", "false", "0", "reversible", "alternating"}
_ONEWAY_JUNCTIONS = {"roundabout", "circular"}
_ONEWAY_HIGHWAYS = {"motorway"}


@dataclass(frozen=True, eq=False)
class OsmRoads:
    """The roads of an OpenStreetMap extract, in WGS84 degrees, and the ways left out.

    Attributes
    ----------
    road_ids : tuple of str, length n_roads
        ``way/<id>``, the way's OSM id.
    lines : tuple of shapely.LineString, length n_roads
        Each road's line in WGS84 (longitude, latitude) [deg], from its first located node to its
        last; a ``oneway=-1`` way reversed, so that every one-way road runs along its line.
    oneway : ndarray of bool, shape (n_roads,)
        True where traffic runs only along the line.
    names : tuple of (str or None), length n_roads
        The way's ``name``, else its ``ref``, else None.
    functional_classes : tuple of str, length n_roads
        The way's ``highway`` value (``primary``, ``residential``, ...).
    skipped_unlocated : int
        Ways of the kinds asked left out because fewer than two of their nodes (at distinct
        positions, in one run) are in the file.
    skipped_areas : int
        Ways of the kinds asked left out because they are areas (``area=yes``: a square, a car
        park's outline), not centre lines.
    clipped : int
        Roads whose nodes are not all in the file (a way cut at the extract's edge), each kept as
        its longest run of consecutive located nodes.
    """

    road_ids: tuple
    lines: tuple
    oneway: np.ndarray
    names: tuple
    functional_classes: tuple
    skipped_unlocated: int
    skipped_areas: int
    clipped: int


def _highway_kinds(highways) -> frozenset:
    if isinstance(highways, str):
        raise TypeError(
            f"highways: expected a collection of highway values, got the text {highways!r} "
            f"(write {{{highways!r}}})"
        )
    try:
        kinds = frozenset(highways)
    except TypeError:
        raise TypeError(
            f"highways: expected a collection of highway values, got {type(highways).__name__}"
        ) from None
    if not kinds or not all(isinstance(k, str) and k for k in kinds):
        raise ValueError(
            f"highways: expected non-empty highway values (motorway, residential, ...), got "
            f"{sorted(map(repr, kinds))}"
        )
    return kinds


def _oneway(tags) -> tuple[bool, bool]:
    """Whether a way is one-way, and whether against its digitisation (``oneway=-1``)."""
    value = (tags.get("oneway") or "").strip().lower()
    if value in _ONEWAY:
        return True, False
    if value in _REVERSED:
        return True, True
    if value in _TWO_WAY:
        return False, False
    implied = tags.get("junction") in _ONEWAY_JUNCTIONS or tags.get("highway") in _ONEWAY_HIGHWAYS
    return implied, False


def _located_run(nodes) -> list:
    """The longest run of consecutive located nodes' (lon, lat) [deg], repeats dropped."""
    best, run = [], []
    for node in nodes:
        if not node.location.valid():
            best, run = max(best, run, key=len), []
        elif not run or run[-1] != (node.lon, node.lat):
            run.append((node.lon, node.lat))
    return max(best, run, key=len)


def read_osm_roads(path, highways=DRIVABLE) -> OsmRoads:
    """Read the roads of an OpenStreetMap extract (``.osm.pbf`` or ``.osm`` XML).

    What is read: the ways whose ``highway`` tag is one of ``highways``, one road each, with
    the locations of their nodes. One-way: ``oneway=yes|true|1`` is one-way along the way's
    digitisation; ``oneway=-1`` is one-way against it, and its line is reversed so that the
    road runs along its line; ``oneway=no|false|0`` (and ``reversible``, ``alternating``,
    whose direction changes over the day) is two-way; otherwise ``junction=roundabout``
    (or ``circular``) and ``highway=motorway`` are one-way and every other way two-way.

    What is not read: relations (routes, turn restrictions, multipolygons), the ``access``,
    ``lanes`` and ``maxspeed`` tags, and areas (ways tagged ``area=yes``, skipped and counted).
    A way with fewer than two located nodes (at distinct positions) is skipped and counted;
    one with some nodes missing (cut at the extract's edge) keeps its longest run of
    consecutive located nodes and is counted as clipped. The counts are in the result and,
    when any is not zero, in a :class:`~roadss.core.validation.DataWarning`.

    Parameters
    ----------
    path : str or Path
        The extract; osmium tells the format by the suffix (``.osm.pbf``, ``.osm``,
        ``.osm.gz``, ``.osm.bz2``).
    highways : collection of str
        The ``highway`` values that are roads (default :data:`DRIVABLE`).

    Returns
    -------
    OsmRoads
        The roads in file order, in WGS84 degrees.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path: OSM file {str(path)!r} does not exist (or is not a file)")
    kinds = _highway_kinds(highways)
    processor = (
        osmium.FileProcessor(str(path), osmium.osm.NODE | osmium.osm.WAY)
        .with_locations()
        .with_filter(osmium.filter.EntityFilter(osmium.osm.WAY))  # nodes only feed locations
        .with_filter(osmium.filter.TagFilter(*(("highway", kind) for kind in sorted(kinds))))
    )
    wkb = osmium.geom.WKBFactory()  # libosmium builds each line (repeated locations dropped)
    ids, lines, oneway, names, classes = [], [], [], [], []
    unlocated = areas = clipped = 0
    try:
        for way in processor:
            tags = way.tags
            if tags.get("area") == "yes":
                areas += 1
                continue
            one, against = _oneway(tags)
            direction = osmium.geom.BACKWARD if against else osmium.geom.FORWARD
            try:
                line = wkb.create_linestring(way, direction=direction)
            except osmium.InvalidLocationError:  # a node not in the file: its longest run
                coords = _located_run(way.nodes)
                if len(coords) < 2:
                    unlocated += 1
                    continue
                clipped += 1
                line = shapely.to_wkb(
                    shapely.LineString(coords[::-1] if against else coords), hex=True
                )
            except RuntimeError:  # libosmium's geometry error: fewer than two distinct points
                unlocated += 1
                continue
            ids.append(f"way/{way.id}")
            lines.append(line)
            oneway.append(one)
            names.append(tags.get("name") or tags.get("ref") or None)
            classes.append(tags.get("highway"))
    except RuntimeError as exc:  # osmium's reader: not OSM, a truncated file, an unknown suffix
        raise ValueError(
            f"path: {str(path)!r} is not a readable OSM file (.osm.pbf or .osm XML): {exc}"
        ) from None
    if not ids:
        raise ValueError(
            f"path: OSM file {str(path)!r} holds no way tagged highway= "
            f"{', '.join(sorted(kinds))} with two located nodes"
        )
    if unlocated or areas or clipped:
        warnings.warn(
            f"OSM file {path.name}: {unlocated + areas} highway way(s) skipped ({unlocated} with "
            f"fewer than two located nodes, {areas} area(s)), {clipped} road(s) clipped to their "
            "located nodes",
            DataWarning,
            stacklevel=2,
        )
    return OsmRoads(
        tuple(ids),
        tuple(shapely.from_wkb(lines)),
        np.array(oneway, dtype=bool),
        tuple(names),
        tuple(classes),
        unlocated,
        areas,
        clipped,
    )
