"""The network's web map: one HTML page, opened from disk, with every segment coloured by its IRI.

:func:`write_web_map` turns a fleet store (:mod:`roadss.network.store`) into ``index.html``: a
single self-contained file, with Leaflet 1.9.4 (BSD-2-Clause, shipped in ``roadss/workflows/web``
with its licence) and the data inside, that opens from ``file://`` with no network (background
tiles only with ``tiles``). A layer per period colours each segment and direction by the band of
its MRI (:class:`~roadss.road.iri_bands.Bands`); a layer per pair of consecutive periods shows the
change, segments that got worse in red; a click on a segment gives its road, chainage, MRI and
IRI of each track with their 95 % intervals, passes, vehicles, ISO 8608 class and its MRI per
period as a small chart; the road search zooms to a road.

Large networks: the lines are not Leaflet layers (100,000 of them would take seconds to
build) but arrays, projected once and stroked on one canvas, one path per colour, leaving out
what is off the screen and drawing each segment smaller than two pixels as its chord
(``roadss/workflows/web/map.js``). The measured load-to-first-draw times are in
:doc:`/network_map`.
"""

from __future__ import annotations

import base64
import gzip
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import shapely

from roadss import __version__
from roadss.core.files import atomic_path
from roadss.network.aggregation import KEY
from roadss.network.store import read_store
from roadss.road.iri_bands import IRI_UNITS, Bands

__all__ = ["write_web_map"]

_WEB = "web"
_LAYERS = ("network", "segments", "changes")
#: Coordinates are sent in 2^-22 Web Mercator pixel at zoom 0.
_PIXEL_SCALE = 2.0**22
#: The sphere of Web Mercator (EPSG:3857), m.
_EARTH_RADIUS = 6378137.0
_PERIOD_COLUMNS = {
    "mri": "mri",
    "low": "mri_low",
    "high": "mri_high",
    "left": "iri_left",
    "right": "iri_right",
}
_CHANGE_COLUMNS = {"change": "mri", "low": "mri_low", "high": "mri_high"}
_ISO_CLASSES = "ABCDEFGH"


def _asset(name: str) -> str:
    return resources.files("roadss.workflows").joinpath(_WEB, name).read_text(encoding="utf-8")


@dataclass(frozen=True)
class _Array:
    """A typed array of the page: its little-endian bytes and its type's code (as ``"f4"``)."""

    data: bytes
    code: str


def _binary(values, dtype) -> _Array:
    """An array for the page's binary blob (``_packed``)."""
    array = np.ascontiguousarray(values, dtype=dtype)
    return _Array(array.tobytes(), array.dtype.str.lstrip("<|"))


def _packed(data):
    """The page's data with every array replaced by its place in one blob, and the blob
    gzip-compressed in base64: a third of the arrays' own base64 (the browser reads and parses
    the page's text in a time that grows with its length), decompressed by the page with the
    browser's ``DecompressionStream``. Each array starts at a multiple of 8 bytes, so that the
    page views it in place."""
    blob = bytearray()

    def place(value):
        if isinstance(value, _Array):
            blob.extend(b"\0" * (-len(blob) % 8))
            at = len(blob)
            blob.extend(value.data)
            size = np.dtype(value.code).itemsize
            return {"type": value.code, "offset": at, "length": len(value.data) // size}
        if isinstance(value, dict):
            return {k: place(v) for k, v in value.items()}
        if isinstance(value, list):
            return [place(v) for v in value]
        return value

    placed = place(data)
    text = base64.b64encode(gzip.compress(bytes(blob), compresslevel=6, mtime=0)).decode("ascii")
    return placed, text


def _values(values) -> _Array:
    """Values [m/km] as 32-bit floats, NaN where missing: shown to 0.01 m/km as the report's
    text shows them (a float32 keeps 7 digits)."""
    return _binary(np.asarray(values, dtype=float), "<f4")


def _lines(lines) -> dict:
    """The lines as Web Mercator pixels at zoom 0 (Leaflet's ``L.CRS.EPSG3857`` at zoom 0), in
    2^-22 pixel (0.04 m at the equator): each line's first point and the steps to its next
    points (16-bit steps when every step fits, as for segments up to about 1 km)."""
    coordinates, owner = shapely.get_coordinates(
        lines.to_crs(3857).geometry.to_numpy(), return_index=True
    )
    half = np.pi * _EARTH_RADIUS
    pixels = 256.0 * (0.5 + 0.5 * np.array([1.0, -1.0]) * coordinates / half)
    scaled = np.round(pixels * _PIXEL_SCALE).astype(np.int64)
    points = np.bincount(owner, minlength=len(lines))
    first = np.concatenate([[0], np.cumsum(points)[:-1]]).astype(np.int64)
    later = np.ones(len(scaled), dtype=bool)
    later[first] = False
    steps = np.diff(scaled, axis=0)[later[1:]]
    wide = bool(len(steps)) and int(np.abs(steps).max()) > 32767
    return {
        "points": _binary(points, "<u2"),
        "first": _binary(scaled[first], "<i4"),
        "steps": _binary(steps, "<i4" if wide else "<i2"),
    }


def _codes(labels, names, missing=255) -> np.ndarray:
    """Each label's index in ``names`` (``missing`` where it is missing or not a name)."""
    lookup = {name: i for i, name in enumerate(names)}
    return np.array([lookup.get(v, missing) for v in labels], dtype=np.int64)


def _period_layer(rows, at, n, label, bands) -> dict:
    layer = {"kind": "period", "label": label, "count": int(len(rows))}
    for name, column in _PERIOD_COLUMNS.items():
        values = np.full(n, np.nan)
        values[at] = rows[column].to_numpy(dtype=float)
        layer[name] = _values(values)
        if name == "mri":
            band = bands.band_of(values)
            band[np.setdiff1d(np.arange(n), at)] = -2  # no row in this period: not drawn
            layer["band"] = _binary(band, "<i1")
    for name, column in (("passes", "mri_passes"), ("vehicles", "vehicles")):
        values = np.zeros(n)
        values[at] = rows[column].fillna(0).to_numpy(dtype=float)
        layer[name] = _binary(np.clip(values, 0, 65535), "<u2")
    road_class = np.full(n, 255, dtype=np.uint8)
    road_class[at] = _codes(rows["road_class"].tolist(), _ISO_CLASSES)
    layer["road_class"] = _binary(road_class, "<u1")
    return layer


def _change_layer(rows, at, n, label) -> dict:
    layer = {"kind": "change", "label": label, "count": int(len(rows))}
    for name, column in _CHANGE_COLUMNS.items():
        values = np.full(n, np.nan)
        values[at] = rows[column].to_numpy(dtype=float)
        layer[name] = _values(values)
    relative = np.full(n, np.nan)
    relative[at] = rows["mri_relative"].to_numpy(dtype=float)
    layer["relative"] = _values(relative)
    worse = np.full(n, -1, dtype=np.int8)  # -1: no change for this segment
    worse[at] = rows["mri_worse"].fillna(False).to_numpy(dtype=bool)
    layer["worse"] = _binary(worse, "<i1")
    return layer


def _page_data(store, bands: Bands, title: str, tiles, attribution) -> dict:
    """The page's data: the network's lines once, the segments (a line and a direction), and
    each layer's values per segment."""
    segments, changes, network = store.segments, store.changes, store.network
    keyed = pd.concat([segments[list(KEY)], changes[list(KEY)]], ignore_index=True)
    order = keyed.drop_duplicates().sort_values(list(KEY), kind="stable")
    order = order.reset_index(drop=True)
    position = pd.Series(order.index, index=pd.MultiIndex.from_frame(order))
    lines = network.reset_index(drop=True)
    line_of = pd.Series(lines.index, index=pd.MultiIndex.from_frame(lines[["road_id", "segment"]]))
    line = line_of.reindex(pd.MultiIndex.from_frame(order[["road_id", "segment"]])).to_numpy()
    roads, road_index = np.unique(lines["road_id"].to_numpy(dtype=str), return_inverse=True)
    names = sorted({n for n in lines["name"] if isinstance(n, str) and n})
    classes = sorted({str(c) for c in lines["functional_class"].dropna()})
    n = len(order)
    data = {
        "title": title,
        "version": __version__,
        "tiles": tiles,
        "tiles_attribution": attribution,
        "bands": {
            "edges": list(bands.edges),
            "names": list(bands.names),
            "colours": list(bands.colours),
            "labels": bands.labels(),
            "units": bands.units,
            "factor": IRI_UNITS[bands.units],
            "digits": 0 if bands.units == "in/mi" else 2,
        },
        "roads": roads.tolist(),
        "names": names,
        "classes": classes,
        "lines": {
            "count": int(len(lines)),
            "road": _binary(road_index, "<u4"),
            "segment": _binary(lines["segment"], "<u4"),
            "start": _binary(lines["start"], "<f4"),
            "end": _binary(lines["end"], "<f4"),
            "name": _binary(_codes(lines["name"], names, missing=-1), "<i4"),
            "functional_class": _binary(_codes(lines["functional_class"], classes), "<u1"),
            **_lines(lines),
        },
        "segments": {
            "count": n,
            "line": _binary(line, "<u4"),
            "direction": _binary(order["direction"], "<i1"),
        },
        "layers": [],
    }
    periods = segments["period"].astype(object).where(segments["period"].notna(), None)
    for label in sorted({p for p in periods if p is not None}) or [None]:
        rows = segments[periods.to_numpy() == label] if label is not None else segments
        at = position.loc[pd.MultiIndex.from_frame(rows[list(KEY)])].to_numpy()
        data["layers"].append(_period_layer(rows, at, n, label or "all drives", bands))
    pairs = changes[["period_from", "period_to"]].drop_duplicates().sort_values("period_to")
    for begin, end in pairs.itertuples(index=False):
        rows = changes[(changes["period_from"] == begin) & (changes["period_to"] == end)]
        at = position.loc[pd.MultiIndex.from_frame(rows[list(KEY)])].to_numpy()
        data["layers"].append(_change_layer(rows, at, n, f"{begin} to {end}"))
    return data


def _filled(template: str, parts: dict) -> str:
    """The template with each ``__NAME__`` marker replaced once, by its part's text as it is
    (a marker's text inside a part, as a road named ``__DATA__``, stays)."""
    pieces = [template]
    for marker, text in parts.items():
        head, _, tail = pieces.pop().partition(marker)
        pieces += [head, text, tail]
    return "".join(pieces)


def write_web_map(
    store,
    out,
    bands: Bands | None = None,
    *,
    tiles: str | None = None,
    tiles_attribution: str = "",
    title: str | None = None,
) -> Path:
    """Write the store's web map, ``out/index.html``, atomically.

    Parameters
    ----------
    store : str or Path
        A fleet store (:func:`~roadss.network.store.create_store`).
    out : str or Path
        The folder of the page; created if missing.
    bands : Bands or None
        The IRI bands and display units; None for the federal ones in m/km.
    tiles : str or None
        A tile URL template (``https://.../{z}/{x}/{y}.png``) for a background map, fetched by
        the browser when the page is open; None (the default) for none: the page then needs no
        network.
    tiles_attribution : str
        The tiles' attribution, shown on the map (a tile provider's terms usually ask for it).
    title : str or None
        The page's title; None for the store's file name.

    Returns
    -------
    Path
        The page written.

    Raises
    ------
    ValueError
        If ``out`` is a file, ``tiles`` is not a URL template with ``{z}``, ``{x}`` and
        ``{y}``, or ``tiles_attribution`` comes without ``tiles``.
    """
    store = Path(store)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out must be a folder for the page; {out} is a file")
    if tiles is not None and not all(k in tiles for k in ("{z}", "{x}", "{y}")):
        raise ValueError(f"tiles must be a URL template with {{z}}, {{x}} and {{y}}; got {tiles!r}")
    if tiles_attribution and tiles is None:
        raise ValueError("tiles_attribution is the tiles' credit: give tiles too")
    bands = bands or Bands()
    title = title or f"roadss network map: {store.name}"
    data, blob = _packed(
        _page_data(read_store(store, _LAYERS), bands, title, tiles, tiles_attribution)
    )
    text = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    parts = {  # in the order of the markers in page.html
        "__TITLE__": title.replace("&", "&amp;").replace("<", "&lt;"),
        "__LEAFLET_CSS__": _asset("leaflet.css"),
        "__LEAFLET_JS__": _asset("leaflet.js"),
        "__MAP_JS__": _asset("map.js"),
        "__DATA__": text,
        "__BLOB__": blob,
    }
    page = _filled(_asset("page.html"), parts)
    out.mkdir(parents=True, exist_ok=True)
    target = out / "index.html"
    with atomic_path(target) as temporary:
        Path(temporary).write_text(page, encoding="utf-8")
    return target
