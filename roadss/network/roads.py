"""A road network: the roads' centre lines in a metric coordinate system, with ids and directions.

Every later stage (map matching, linear referencing, segments) works in metres: the lines are held
projected to a metric CRS (a UTM zone chosen from the data unless the user names one), and
positions given in WGS84 degrees are projected into it with :meth:`RoadNetwork.to_metric`.
:func:`read_network` reads the user's GeoJSON, GeoPackage or Shapefile (through pyogrio, GDAL's
reader) or an OpenStreetMap extract (through :mod:`roadss.network.osm`); :func:`write_network`
writes a GeoPackage or GeoJSON.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyogrio
import pyogrio.raw
import pyproj
import shapely

from roadss.core.files import atomic_path

__all__ = ["UNCLASSIFIED", "RoadNetwork", "utm_crs", "read_network", "write_network"]

#: The functional class of a road whose network file gives it none.
UNCLASSIFIED = "unclassified"

_WGS84 = pyproj.CRS.from_epsg(4326)
_DRIVERS = {".gpkg": "GPKG", ".geojson": "GeoJSON", ".json": "GeoJSON"}
_TRUE = {"1", "true", "t", "yes", "y"}
_FALSE = {"0", "false", "f", "no", "n", ""}
_OSM_SUFFIXES = (".osm.pbf", ".pbf", ".osm", ".osm.gz", ".osm.bz2")


@dataclass(frozen=True, eq=False)
class RoadNetwork:
    """The roads of a network, projected to metres.

    Attributes
    ----------
    road_ids : tuple of str, length n_roads
        Each road's id (unique), as the user's network file gives it.
    lines : tuple of shapely.LineString, length n_roads
        Each road's centre line in ``crs`` [m], digitised from chainage 0 (its start) to its end.
    oneway : ndarray of bool, shape (n_roads,)
        True where traffic runs only in the digitised direction.
    names : tuple of (str or None), length n_roads
        Each road's name, or None.
    crs : pyproj.CRS
        The metric CRS of ``lines`` (axes easting, northing in m).
    functional_classes : tuple of str, length n_roads
        Each road's functional class as the network file names it (motorway, arterial, local,
        ...), :data:`UNCLASSIFIED` where it gives none; default (None) every road unclassified.
    """

    road_ids: tuple
    lines: tuple
    oneway: np.ndarray
    names: tuple
    crs: pyproj.CRS
    functional_classes: tuple | None = None

    def __post_init__(self):
        n = len(self.road_ids)
        if n == 0:
            raise ValueError("road_ids: a network needs at least one road")
        if len(set(self.road_ids)) != n:
            raise ValueError("road_ids: every road id must be unique")
        classes = self.functional_classes
        classes = (UNCLASSIFIED,) * n if classes is None else tuple(_class_of(c) for c in classes)
        object.__setattr__(self, "functional_classes", classes)
        for name, value in (
            ("lines", self.lines),
            ("oneway", self.oneway),
            ("names", self.names),
            ("functional_classes", classes),
        ):
            if len(value) != n:
                raise ValueError(f"{name}: expected {n} entries (one per road), got {len(value)}")
        if not all(isinstance(line, shapely.LineString) for line in self.lines):
            raise TypeError("lines: expected a shapely LineString per road")
        if not self.crs.is_projected:
            raise ValueError(f"crs: expected a projected (metric) CRS, got {self.crs.name!r}")
        object.__setattr__(self, "oneway", np.asarray(self.oneway, dtype=bool))

    @property
    def lengths(self) -> np.ndarray:
        """Each road's length [m], shape (n_roads,)."""
        return shapely.length(np.asarray(self.lines, dtype=object))

    def to_metric(self, longitude, latitude) -> tuple[np.ndarray, np.ndarray]:
        """Project WGS84 positions to the network's CRS.

        Parameters
        ----------
        longitude, latitude : array_like [deg], shape (n,)
            WGS84 positions.

        Returns
        -------
        x, y : ndarray [m], shape (n,)
            Easting and northing in ``crs``.
        """
        to_crs = pyproj.Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        x, y = to_crs.transform(np.asarray(longitude, float), np.asarray(latitude, float))
        return np.asarray(x), np.asarray(y)


def utm_crs(longitude, latitude) -> pyproj.CRS:
    """The WGS84 UTM zone of the centroid of positions (north or south by its latitude).

    The centroid is the mean of the positions' unit vectors, so a network that crosses the
    antimeridian gets the zone it lies in. The zones' exceptions (Norway, Svalbard) are not made:
    the standard 6-degree zone is a metric CRS there too.

    Parameters
    ----------
    longitude, latitude : array_like [deg], shape (n,)
        WGS84 positions, longitude in [-180, 180] and latitude in [-90, 90].

    Returns
    -------
    pyproj.CRS
        EPSG 326zz (north) or 327zz (south), zz the zone number 1-60.
    """
    lon = np.radians(np.asarray(longitude, dtype=float).ravel())
    lat = np.radians(np.asarray(latitude, dtype=float).ravel())
    if lon.size == 0 or lon.shape != lat.shape:
        raise ValueError(
            f"longitude, latitude: expected equal non-empty shapes, got {lon.shape}, {lat.shape}"
        )
    if not (np.all(np.isfinite(lon)) and np.all(np.isfinite(lat))):
        raise ValueError("longitude, latitude: expected finite degrees")
    if np.any(np.abs(lon) > np.pi) or np.any(np.abs(lat) > np.pi / 2):
        raise ValueError(
            "longitude, latitude: expected WGS84 degrees (longitude in [-180, 180], latitude in "
            "[-90, 90])"
        )
    xyz = np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)]).mean(1)
    lon0 = np.degrees(np.arctan2(xyz[1], xyz[0]))
    lat0 = np.degrees(np.arctan2(xyz[2], np.hypot(xyz[0], xyz[1])))
    zone = min(int((lon0 + 180.0) // 6.0) + 1, 60)
    return pyproj.CRS.from_epsg((32600 if lat0 >= 0 else 32700) + zone)


def _metric_crs(crs) -> pyproj.CRS:
    try:
        out = pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError as exc:
        raise ValueError(f"crs: {crs!r} is not a coordinate reference system: {exc}") from None
    units = {axis.unit_name for axis in out.axis_info}
    if not out.is_projected or units - {"metre"}:
        raise ValueError(
            f"crs: expected a projected CRS in metres, got {out.name!r} ({', '.join(units)})"
        )
    return out


def _class_of(value) -> str:
    """A road's functional class as text; :data:`UNCLASSIFIED` for an empty value."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return UNCLASSIFIED
    text = str(value).strip()
    return text or UNCLASSIFIED


def _flag(value, road_id, field) -> bool:
    if value is None:
        return False
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    text = str(int(value) if isinstance(value, (int, np.integer, float)) else value).strip()
    if text.lower() in _TRUE:
        return True
    if text.lower() in _FALSE:
        return False
    raise ValueError(
        f"road {road_id!r}: {field} is {value!r}; expected true/false, yes/no, 1/0 or empty"
    )


def _line(geometry, road_id) -> shapely.LineString:
    if geometry is None or shapely.is_empty(geometry):
        raise ValueError(f"road {road_id!r} has no geometry")
    geometry = shapely.force_2d(geometry)
    if isinstance(geometry, shapely.MultiLineString):
        merged = shapely.line_merge(geometry, directed=True)
        if not isinstance(merged, shapely.LineString):
            raise ValueError(
                f"road {road_id!r}: its MultiLineString has {len(merged.geoms)} pieces that do "
                "not join end to start; give each piece a road of its own"
            )
        geometry = merged
    if not isinstance(geometry, shapely.LineString):
        raise ValueError(
            f"road {road_id!r}: expected a LineString (or a contiguous MultiLineString), got a "
            f"{geometry.geom_type}"
        )
    if geometry.length == 0:
        raise ValueError(f"road {road_id!r} has zero length")
    return geometry


def read_network(
    path,
    id_field="id",
    oneway_field=None,
    name_field=None,
    crs=None,
    layer=None,
    class_field=None,
    highways=None,
) -> RoadNetwork:
    """Read a road network (GeoJSON, GeoPackage, Shapefile, OSM extract) and project it to metres.

    Parameters
    ----------
    path : str or Path
        The file (``.geojson``/``.json``, ``.gpkg``, ``.shp``): one feature per road, a
        LineString digitised from the road's chainage 0, or a MultiLineString whose pieces join
        end to start (they are merged). Or an OpenStreetMap extract (``.osm.pbf``, ``.pbf``,
        ``.osm``, ``.osm.gz``, ``.osm.bz2``), read by
        :func:`~roadss.network.osm.read_osm_roads`: each drivable way is a road, its id
        ``way/<id>``, its one-way rule, name and class from its own tags (so the field
        arguments and ``layer`` are not given with it).
    id_field : str
        The attribute holding each road's id (unique; kept as text).
    oneway_field : str, optional
        The attribute that is true (true/false, yes/no, 1/0; empty is false) where traffic runs
        only in the digitised direction. Default: every road two-way.
    name_field : str, optional
        The attribute holding the roads' names.
    crs : anything pyproj.CRS accepts, optional
        The metric CRS to project to (a projected CRS in metres). Default: the UTM zone of the
        network's centroid (:func:`utm_crs`). A file without a CRS is taken as WGS84 when its
        coordinates are within degree ranges.
    layer : str or int, optional
        The layer of a file that holds several (GeoPackage); default its only layer.
    class_field : str, optional
        The attribute holding each road's functional class (motorway, arterial, local, ...: any
        text; an empty value is :data:`UNCLASSIFIED`), which the network report sums the
        kilometres of each condition band by. Default: every road unclassified.
    highways : collection of str, optional
        OSM extracts only: the ``highway`` values that are roads. Default
        :data:`roadss.network.osm.DRIVABLE` (motorway to residential, no ``service``).

    Returns
    -------
    RoadNetwork
        The roads in file order.
    """
    path = Path(path)
    if not path.exists():
        raise ValueError(f"network file {str(path)!r} does not exist")
    if path.name.lower().endswith(_OSM_SUFFIXES):
        return _read_osm_network(
            path, id_field, oneway_field, name_field, crs, layer, class_field, highways
        )
    if highways is not None:
        raise ValueError(
            f"highways: only an OpenStreetMap extract (.osm.pbf, .osm) has highway kinds; "
            f"{str(path)!r} is not one (its roads are all read)"
        )
    try:
        layers = pyogrio.list_layers(path)
        if layer is None and len(layers) > 1:
            raise ValueError(
                f"network file {str(path)!r} holds layers {', '.join(layers[:, 0])}; name one "
                "with layer="
            )
        meta, _, geometry, values = pyogrio.raw.read(path, layer=layer)
    except pyogrio.errors.DataSourceError as exc:
        raise ValueError(
            f"network file {str(path)!r} is not a readable vector file: {exc}"
        ) from None
    except pyogrio.errors.DataLayerError as exc:
        raise ValueError(f"network file {str(path)!r}: {exc}") from None
    available = [str(f) for f in meta["fields"]]
    columns = dict(zip(available, values))
    for argument, field in (
        ("id_field", id_field),
        ("oneway_field", oneway_field),
        ("name_field", name_field),
        ("class_field", class_field),
    ):
        if field is not None and field not in columns:
            raise ValueError(
                f"{argument}: network file {str(path)!r} has no field {field!r}; its fields: "
                f"{', '.join(available) or '(none)'}"
            )
    if geometry is None or len(geometry) == 0:
        raise ValueError(f"network file {str(path)!r} holds no roads")
    ids = []
    for value in columns[id_field]:
        if value is None or (isinstance(value, float) and not np.isfinite(value)):
            raise ValueError(f"id_field: a road of {str(path)!r} has an empty {id_field!r}")
        integral = isinstance(value, (float, np.floating)) and value == int(value)
        ids.append(str(int(value)) if integral else str(value))  # a Shapefile's 7.0 is road 7
    seen, duplicates = set(), []
    for road_id in ids:
        if road_id in seen and road_id not in duplicates:
            duplicates.append(road_id)
        seen.add(road_id)
    if duplicates:
        raise ValueError(
            f"id_field: {id_field!r} of {str(path)!r} repeats the id(s) "
            f"{', '.join(duplicates[:10])}; every road needs its own id"
        )
    lines = [_line(g, i) for g, i in zip(shapely.from_wkb(geometry), ids)]
    file_crs = meta.get("crs")
    if file_crs is None:
        bounds = shapely.total_bounds(lines)
        if np.any(np.abs(bounds) > [180.0, 90.0, 180.0, 90.0]):
            raise ValueError(
                f"network file {str(path)!r} has no CRS and its coordinates ({bounds[0]:.6g} to "
                f"{bounds[2]:.6g}, {bounds[1]:.6g} to {bounds[3]:.6g}) are not WGS84 degrees; "
                "write the CRS into the file"
            )
        file_crs = _WGS84
    lines, target = _projected(lines, pyproj.CRS.from_user_input(file_crs), crs)
    oneway = (
        np.zeros(len(ids), dtype=bool)
        if oneway_field is None
        else np.array([_flag(v, i, oneway_field) for v, i in zip(columns[oneway_field], ids)])
    )
    names = (
        (None,) * len(ids)
        if name_field is None
        else tuple(None if v is None else str(v) for v in columns[name_field])
    )
    classes = None if class_field is None else tuple(columns[class_field])
    return RoadNetwork(tuple(ids), tuple(lines), oneway, names, target, classes)


def _projected(lines, source, crs) -> tuple[tuple, pyproj.CRS]:
    """Lines in ``source`` projected to the metric ``crs`` (default their UTM zone), and it."""
    to_wgs84 = pyproj.Transformer.from_crs(source, _WGS84, always_xy=True)
    if crs is None:
        coords = shapely.get_coordinates(lines)
        target = utm_crs(*to_wgs84.transform(coords[:, 0], coords[:, 1]))
    else:
        target = _metric_crs(crs)
    to_target = pyproj.Transformer.from_crs(source, target, always_xy=True)
    lines = shapely.transform(
        np.asarray(lines, dtype=object),
        lambda xy: np.column_stack(to_target.transform(xy[:, 0], xy[:, 1])),
    )
    return tuple(lines), target


def _read_osm_network(
    path, id_field, oneway_field, name_field, crs, layer, class_field, highways
) -> RoadNetwork:
    """An OpenStreetMap extract's roads as a network; its tags are the fields, none is given."""
    for argument, value in (
        ("id_field", None if id_field == "id" else id_field),  # "id" is the default
        ("oneway_field", oneway_field),
        ("name_field", name_field),
        ("class_field", class_field),
        ("layer", layer),
    ):
        if value is not None:
            raise ValueError(
                f"{argument}: {value!r} given with the OpenStreetMap extract {str(path)!r}, "
                "whose roads' ids, one-way rules, names and classes are its ways' own tags; "
                f"leave {argument} out"
            )
    # local import: osmium (a compiled reader) loads only for an OSM file, never for a GeoPackage
    from roadss.network.osm import DRIVABLE, read_osm_roads

    roads = read_osm_roads(path, DRIVABLE if highways is None else highways)
    lines, target = _projected(roads.lines, _WGS84, crs)
    return RoadNetwork(
        roads.road_ids, lines, roads.oneway, roads.names, target, roads.functional_classes
    )


def write_network(network: RoadNetwork, path) -> Path:
    """Write a network as a GeoPackage or GeoJSON, atomically, in its CRS.

    The fields are ``id``, ``oneway`` (1 or 0), ``name`` and ``functional_class``:
    ``read_network(path, oneway_field="oneway", name_field="name",
    class_field="functional_class", crs=network.crs)`` reads it back. A GeoJSON file in a CRS
    other than WGS84 carries the CRS the way GDAL writes it.

    Parameters
    ----------
    network : RoadNetwork
        The roads.
    path : str or Path
        Output file, ``.gpkg``, ``.geojson`` or ``.json``.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    driver = _DRIVERS.get(path.suffix.lower())
    if driver is None:
        raise ValueError(
            f"path: {str(path)!r} has suffix {path.suffix!r}; expected .gpkg, .geojson or .json"
        )
    fields = ["id", "oneway", "name", "functional_class"]
    values = [
        np.array(network.road_ids, dtype=object),
        network.oneway.astype(np.int32),
        np.array(network.names, dtype=object),
        np.array(network.functional_classes, dtype=object),
    ]
    geometry = shapely.to_wkb(np.asarray(network.lines, dtype=object))
    with atomic_path(path) as tmp:
        os.unlink(tmp)  # GDAL creates the file; an empty one would not open as a GeoPackage
        pyogrio.raw.write(
            tmp,
            geometry,
            values,
            fields,
            layer="roads",
            driver=driver,
            geometry_type="LineString",
            crs=network.crs.to_wkt(),
        )
    return path
