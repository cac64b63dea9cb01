"""Linear referencing: positions as road + chainage, roads cut into segments, passes placed on them.

Road agencies report per fixed length of road (Austroads 100 m, the US HPMS 0.1 mile): each road is
cut from its start (chainage 0) into segments of that length. A last piece shorter than half a
segment is merged into the segment before it (so that segment is longer by up to half a
segment); a longer last piece is a segment of its own (shorter than the others), and a road shorter
than a segment is one segment. A pass of a vehicle covers a segment when its samples run over all
of it, from its start to its end (to within a sample step: at a road's ends the next sample is on
the next road), without a gap; :func:`place_on_chainage` gives the slice of samples that does,
from which the segment's IRI is computed.
"""

from __future__ import annotations

import re

import geopandas
import numpy as np
import pandas as pd
import shapely
import shapely.ops

from roadss.core.validation import check_positive
from roadss.network.roads import RoadNetwork

__all__ = ["UNITS", "chainage_of", "place_on_chainage", "point_at", "segment_length", "segments"]

#: Length units understood by :func:`segment_length` [m per unit]: the international foot and
#: mile (HPMS reports per 0.1 mi = 160.9344 m).
UNITS = {"m": 1.0, "km": 1000.0, "ft": 0.3048, "mi": 1609.344}

_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([a-zA-Z]*)\s*$")


def segment_length(text) -> float:
    """A segment length in metres from a number [m] or a text such as ``"100m"`` or ``"0.1mi"``.

    Parameters
    ----------
    text : str or float
        A positive length: a number in metres, or a number followed by a unit of :data:`UNITS`
        (``"100"``, ``"100 m"``, ``"0.5km"``, ``"0.1mi"``).

    Returns
    -------
    float
        The length [m].

    Examples
    --------
    >>> segment_length("0.1mi")
    160.9344
    >>> segment_length("100")
    100.0
    """
    if not isinstance(text, str):
        return check_positive("segment_length", text)
    match = _LENGTH.match(text)
    if text.strip().startswith("-"):
        raise ValueError(f"segment_length must be positive, got {text!r}")
    if match is None:
        raise ValueError(
            f"segment_length: expected a number and an optional unit ({', '.join(UNITS)}), "
            f"got {text!r}"
        )
    number, unit = match.groups()
    unit = unit.lower() or "m"
    if unit not in UNITS:
        raise ValueError(
            f"segment_length: unknown unit {unit!r} in {text!r}; expected one of {', '.join(UNITS)}"
        )
    return check_positive("segment_length", float(number) * UNITS[unit])


def _road_indices(network, road) -> np.ndarray:
    """Road positions in ``network`` from road ids (str) or positions (int), as an int array."""
    road = np.atleast_1d(np.asarray(road))
    if road.dtype.kind in "iu":
        if road.size and (road.min() < 0 or road.max() >= len(network.road_ids)):
            raise ValueError(
                f"road: expected road positions in 0..{len(network.road_ids) - 1}, "
                f"got {road.min()}..{road.max()}"
            )
        return road.astype(np.int64)
    where = {rid: k for k, rid in enumerate(network.road_ids)}
    unknown = [r for r in road.tolist() if r not in where]
    if unknown:
        raise ValueError(f"road: unknown road ids {unknown[:5]!r}")
    return np.array([where[r] for r in road.tolist()], dtype=np.int64)


def chainage_of(network, road, x, y) -> np.ndarray:
    """Chainage [m] of the point on each road nearest to (x, y).

    Parameters
    ----------
    network : RoadNetwork
        The roads.
    road : array_like of str or int, shape (n,)
        Road ids, or positions in ``network``.
    x, y : array_like [m], shape (n,)
        Points in the network's CRS.

    Returns
    -------
    ndarray [m], shape (n,)
        Distance along each road from its start to the projection of the point.
    """
    lines = np.asarray(network.lines, dtype=object)[_road_indices(network, road)]
    return shapely.line_locate_point(lines, shapely.points(np.asarray(x), np.asarray(y)))


def point_at(network, road, chainage) -> tuple[np.ndarray, np.ndarray]:
    """The point at a chainage along each road.

    Parameters
    ----------
    network : RoadNetwork
        The roads.
    road : array_like of str or int, shape (n,)
        Road ids, or positions in ``network``.
    chainage : array_like [m], shape (n,)
        Distance along each road from its start (clamped to the road).

    Returns
    -------
    x, y : ndarray [m], shape (n,)
        The points in the network's CRS.
    """
    lines = np.asarray(network.lines, dtype=object)[_road_indices(network, road)]
    points = shapely.line_interpolate_point(lines, np.asarray(chainage, dtype=float))
    return shapely.get_x(points), shapely.get_y(points)


def segments(network, length):
    """Every road cut into segments of ``length`` from its start.

    The last piece of a road is merged into the segment before it when it is shorter than half
    a segment; otherwise it is a (shorter) segment of its own.

    Parameters
    ----------
    network : RoadNetwork
        The roads.
    length : float or str
        Segment length [m], or a text for :func:`segment_length` (``"100m"``, ``"0.1mi"``).

    Returns
    -------
    geopandas.GeoDataFrame
        One row per segment, ordered by road then chainage, in the network's CRS: ``road_id``,
        ``road`` (the road's position in ``network``), ``segment`` (its index along the road,
        from 0), ``start`` and ``end`` (chainages [m]) and ``geometry`` (the piece of the road's
        line).
    """
    if not isinstance(network, RoadNetwork):
        raise TypeError(f"network: expected a RoadNetwork, got {type(network).__name__}")
    step = segment_length(length)
    lengths = network.lengths
    whole = np.floor(lengths / step).astype(np.int64)
    rest = lengths - whole * step
    count = np.where((rest >= 0.5 * step) | (whole == 0), whole + 1, whole)
    road = np.repeat(np.arange(lengths.size), count)
    first = np.concatenate([[0], np.cumsum(count)[:-1]])
    index = np.arange(road.size) - first[road]
    start = index * step
    last = index == count[road] - 1
    end = np.where(last, lengths[road], (index + 1) * step)
    lines = network.lines
    geometry = [shapely.ops.substring(lines[r], a, b) for r, a, b in zip(road, start, end)]
    return geopandas.GeoDataFrame(
        {
            "road_id": np.asarray(network.road_ids, dtype=object)[road],
            "road": road,
            "segment": index,
            "start": start,
            "end": end,
        },
        geometry=geometry,
        crs=network.crs,
    )


def place_on_chainage(table, road, chainage, direction, max_step=1.0) -> pd.DataFrame:
    """The slice of a pass's samples that covers each segment whole.

    The samples are cut into stretches where the road and direction stay the same and
    consecutive chainages are at most ``max_step`` apart; a stretch covers a segment of its road
    when its chainages reach from the segment's start to its end, to within ``max_step`` (the
    samples of a road end short of its ends by up to a step). The slice runs from the last
    sample at or before the segment's first end (in the direction of travel) to the first
    sample at or after its other end, within the stretch.

    Parameters
    ----------
    table : pandas.DataFrame
        The segments, as :func:`segments` returns them (columns ``road_id``, ``road``,
        ``segment``, ``start``, ``end``; ordered by road then chainage).
    road : array_like of int, shape (m,)
        Each sample's road position (-1: not on a road), e.g. from
        :meth:`~roadss.network.matching.MatchedTrace.at`.
    chainage : array_like [m], shape (m,)
        Each sample's chainage along its road.
    direction : array_like of int, shape (m,)
        +1 along the road's digitisation, -1 against it.
    max_step : float [m]
        Largest chainage step between consecutive samples of one stretch; a larger one is a
        gap.

    Returns
    -------
    pandas.DataFrame
        One row per covered segment and stretch, in the order of the samples: ``row`` (the
        segment's row position in ``table``), ``road_id``, ``segment``, ``direction``, and
        ``first`` and ``stop``: samples ``first:stop`` cover the segment.
    """
    for column in ("road_id", "road", "segment", "start", "end"):
        if column not in table:
            raise ValueError(f"table: expected a segments table with a {column!r} column")
    max_step = check_positive("max_step", max_step)
    road = np.asarray(road)
    chainage = np.asarray(chainage, dtype=float)
    direction = np.asarray(direction)
    if road.dtype.kind not in "iu":
        raise TypeError(f"road: expected road positions (int), got dtype {road.dtype}")
    if not (road.ndim == chainage.ndim == direction.ndim == 1):
        raise ValueError("road, chainage, direction: expected 1-D arrays")
    if not (road.size == chainage.size == direction.size):
        raise ValueError(
            f"road, chainage, direction: expected one value per sample, got {road.size}, "
            f"{chainage.size} and {direction.size}"
        )
    seg_road = table["road"].to_numpy()
    seg_start = table["start"].to_numpy(dtype=float)
    seg_end = table["end"].to_numpy(dtype=float)
    columns = ["row", "road_id", "segment", "direction", "first", "stop"]
    on = (road >= 0) & np.isfinite(chainage) & (np.abs(direction) == 1)
    if not on.any():
        return pd.DataFrame({c: np.zeros(0, dtype=np.int64) for c in columns})
    # stretches: same road and direction, no gap
    new = np.ones(road.size, dtype=bool)
    new[1:] = (
        (road[1:] != road[:-1])
        | (direction[1:] != direction[:-1])
        | ~on[:-1]
        | (np.abs(np.diff(np.where(on, chainage, 0.0))) > max_step)
    )
    stretch = np.cumsum(new) - 1
    keep = np.flatnonzero(on)
    # one key increasing along the kept samples: the stretch, then the chainage in the
    # direction of travel (made non-decreasing within the stretch)
    span = 2.0 * (np.abs(chainage[keep]).max() + seg_end.max()) + 1.0
    along = direction[keep] * chainage[keep]
    keys = np.maximum.accumulate(stretch[keep] * span + along)
    s_id, s_first = np.unique(stretch[keep], return_index=True)
    s_last = np.append(s_first[1:], keep.size) - 1
    s_road, s_dir = road[keep][s_first], direction[keep][s_first]
    lo, hi = keys[s_first] - s_id * span, keys[s_last] - s_id * span
    # each stretch's candidate segments: those of its road
    seg_lo = np.searchsorted(seg_road, s_road, side="left")
    n_cand = np.searchsorted(seg_road, s_road, side="right") - seg_lo
    which = np.repeat(np.arange(s_id.size), n_cand)
    row = np.arange(which.size) - np.repeat(np.cumsum(n_cand) - n_cand, n_cand) + seg_lo[which]
    d = s_dir[which]
    entry = np.where(d > 0, seg_start[row], -seg_end[row])  # where the pass enters, as `along`
    leave = np.where(d > 0, seg_end[row], -seg_start[row])
    # within a sample step of its ends: at a road's ends the next sample is on the next road
    covered = (lo[which] <= entry + max_step) & (hi[which] >= leave - max_step)
    which, row, entry, leave, d = (v[covered] for v in (which, row, entry, leave, d))
    base = s_id[which] * span
    first = np.searchsorted(keys, base + entry, side="right") - 1  # last sample before entry
    last = np.searchsorted(keys, base + leave, side="left")  # first sample past the leave
    first = np.maximum(first, s_first[which])  # not before the stretch's first sample
    last = np.minimum(last, s_last[which])
    order = np.lexsort((entry, s_id[which]))
    out = pd.DataFrame(
        {
            "row": row,
            "road_id": table["road_id"].to_numpy()[row],
            "segment": table["segment"].to_numpy()[row],
            "direction": d.astype(np.int64),
            "first": keep[first],
            "stop": keep[last] + 1,
        }
    )
    return out.iloc[order].reset_index(drop=True)
