"""A simulated fleet with a known answer: a network, its true profiles and IRI, cars, drives.

:func:`simulate_fleet` writes a folder that holds everything a network survey has (the roads, the
cars' vehicle files, the drives' sensor CSVs with GPS columns, a manifest of the drives) and
everything it is meant to find (each road's true profile per direction, wheel track and period;
each segment's true IRI; each drive's true route). :func:`synthetic_network` makes a network of a
given length when the user brings none.

The truth, as generated:

- **Profiles.** Each road and direction of travel (a lane) has its own left and right wheel track
  on a grid of ``dx`` in chainage. A unit Gaussian ISO 8608 profile is drawn for each track by
  spectral synthesis (:func:`roadss.road.iso8608.generate_spectral`, Rayleigh amplitudes, above
  0.011 cycles/m); the right track's spectrum is ``rho U_left + sqrt(1 - rho^2) U_other`` with
  ``rho(n) = exp(-(n B / 0.26)^1.34)`` (B the track spacing), so each track keeps the ISO PSD and
  the squared coherence is ``rho^2``: 0.9 at 0.02 cycles/m and 0.4 at 0.1 for B = 1.45 m, the
  coherences of an isotropic surface (a fit to those two values, not the isotropic model itself).
- **Classes.** Each lane is cut into sections of ``section_length`` metres, each of a class drawn
  from ``classes``; both tracks are multiplied by ``sqrt(Gd(n0))`` of the section's class, the
  logarithm of the multiplier blended over ``TRANSITION`` metres at each section boundary (a
  Hann window).
- **Deterioration.** Between consecutive periods each section deteriorates with probability
  ``deterioration``: its elevations (both tracks) are multiplied by a factor drawn from
  ``deterioration_factor``, blended like the classes, and the factors of successive periods
  multiply. IRI is positively homogeneous in the profile, so a section's IRI rises by its
  factor, up to the blended ends and the golden car's memory of the section before.
- **Junctions.** A linear trend is taken out of every track of every period so that it is 0 at
  both ends of its road: where roads meet, every track is at 0, and the road under the wheels is
  continuous across a junction. IRI does not change under a linear trend (the golden car's
  response to a constant slope, started from it, is 0).
- **IRI.** Each segment's IRI (:func:`roadss.network.referencing.segments`) is the golden car's
  continuous run over the whole lane in its direction of travel
  (:func:`~roadss.road.roughness.iri`, from the lane's start), cut at the segment: the run is
  taken in pieces of :data:`PIECE` and a segment's IRI is the mean of its pieces. The lane's
  grid ends on a whole piece (up to 0.25 m short of the road's end: the tracks are 0 beyond it)
  and ``dx`` is a power of two, so the pieces are whole samples; segment ends are taken to the
  nearest piece (exact for segment lengths that are multiples of 0.25 m, such as 100 m; within
  0.125 m for 0.1 mi). MRI is the mean of the two tracks' IRI, HRI the IRI of their mean.

The drives: a random walk over the junctions (road ends within ``JUNCTION_TOLERANCE`` of each
other; a one-way road only along its digitisation; no U-turn but at a dead end) of a length drawn
from ``route_km``; a cruise speed per road drawn from ``speed_range``, slowing at some junctions
and stopping at others, with limited acceleration and braking. At a stop the car stands still
for a few seconds, its speed column 0 (:data:`~roadss.road.distance.STANDSTILL`). The rear axle
starts at
the route's start and the front axle a wheelbase ahead; each wheel reads its track at its own
chainage, on the road it is on. The car is simulated from rest at a rate of at least
:data:`~roadss.simulation.drives.INTERNAL_RATE` (a whole multiple of ``fs``): a car with linear
dampers by the fast path (:func:`roadss.simulation.linear.simulate_outputs`, exact for inputs
linear between samples; the sensors' five outputs alone), one with bilinear dampers by
:func:`roadss.simulation.nonlinear.simulate_nonlinear`; the first :data:`SETTLE` seconds are
dropped, and the sensors are the samples at ``fs``, with Gaussian noise at ``snr_db``. The GPS
gives the front axle's position on the road's centre line with white Gaussian noise of
``gps_sigma`` per axis at ``gps_rate``, held between fixes or left empty, and no fix during a
tunnel.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path

import control
import geopandas
import numpy as np
import pandas as pd
import pyogrio
import pyproj
import shapely
from scipy.spatial import cKDTree

from roadss.core.files import atomic_path, write_columns, write_text
from roadss.core.validation import check_positive
from roadss.io.sensors import REQUIRED_COLUMNS, SensorData
from roadss.network.referencing import point_at, segments
from roadss.network.roads import RoadNetwork, utm_crs, write_network
from roadss.road import class_gd_n0, generate_spectral, iri, write_erd
from roadss.simulation.drives import INTERNAL_RATE
from roadss.simulation.linear import simulate_outputs
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle import full_car, vehicle_template
from roadss.vehicle.characteristics import Bilinear, Linear

__all__ = [
    "JUNCTION_TOLERANCE",
    "PIECE",
    "SPACINGS",
    "SETTLE",
    "TRANSITION",
    "Fleet",
    "simulate_fleet",
    "synthetic_network",
]

#: Road ends closer than this [m] are one junction.
JUNCTION_TOLERANCE = 1.0
#: Length [m] over which a section's class (and deterioration) blends into the next one's.
TRANSITION = 10.0
#: Run-up [s] simulated before each record and dropped.
SETTLE = 3.0
#: Length [m] of the pieces of the truth's IRI runs; a lane's grid ends on a whole piece.
PIECE = 0.25
#: The profile spacings [m] :func:`simulate_fleet` takes: powers of two, exact in binary.
SPACINGS = (0.25, 0.125, 0.0625, 0.03125, 0.015625)
_ACCELERATION = 1.5  # [m/s^2], largest speed-up
_BRAKING = 2.5  # [m/s^2], largest slow-down
_TURN_SPEED = (4.0, 8.0)  # [m/s], speed through a junction where the car slows
_STOP_SECONDS = (2.0, 6.0)  # [s], how long the car stands at a stop
_SLOW, _STOP = 0.4, 0.2  # probability that the car slows, or stops, at a junction
_TUNNEL_SECONDS = (20.0, 60.0)
_SPREAD = 0.25  # a car's parameters within +-25 % of the paper's car
_GEOMETRY_SPREAD = 0.10  # its lengths within +-10 %
_LENGTHS = ("a1", "a2", "b1", "b2")
_SPRUNG = ("ms", "ix", "iy")
_DAMPERS = ("cs_front", "cs_rear")
_GPKG_DATE = "2000-01-01T00:00:00Z"  # GeoPackage timestamps: fixed, so a seed gives the same bytes
_COHERENCE_N = 0.26  # [cycles/m x m]: rho = exp(-(n B / 0.26)^1.34)
_COHERENCE_POWER = 1.34


@dataclass(frozen=True)
class Fleet:
    """What :func:`simulate_fleet` wrote, and the tables that describe it.

    Attributes
    ----------
    folder : Path
        The output folder.
    network : RoadNetwork
        The roads (``network.gpkg``).
    manifest : pandas.DataFrame
        One row per drive (``manifest.csv``): ``drive``, ``file`` (its sensor CSV), ``route``
        (its true route), ``vehicle_file``, ``vehicle``, ``period``, ``start`` (ISO 8601 UTC),
        ``duration`` [s], ``length`` [m] and ``tunnel`` (1 when it has a GPS gap).
    vehicles : pandas.DataFrame
        One row per car (``vehicles.csv``): ``vehicle``, ``file``, ``dampers`` (``linear`` or
        ``bilinear``), ``rebound_ratio``, ``load`` (its body mass and inertias over those of its
        unloaded parameters), ``wheelbase`` [m] and ``ms`` [kg].
    sections : pandas.DataFrame
        One row per section of a lane (``sections.csv``): ``road_id``, ``road``, ``direction``,
        ``start``, ``end`` [m], ``road_class`` and ``factor_<period>`` (its elevations over
        those of the first period).
    truth : geopandas.GeoDataFrame
        One row per segment, direction and period (``truth.gpkg``): ``road_id``, ``road``,
        ``segment``, ``direction``, ``period``, ``start``, ``end`` [m], ``road_class`` (at the
        segment's middle), ``factor``, ``iri_left``, ``iri_right``, ``mri``, ``hri`` [m/km] and
        the segment's line.
    """

    folder: Path
    network: RoadNetwork
    manifest: pd.DataFrame
    vehicles: pd.DataFrame
    sections: pd.DataFrame
    truth: geopandas.GeoDataFrame


# ---------------------------------------------------------------------------------------------
# the network and its junctions


def synthetic_network(km, random_state=None, origin=(4.9, 52.37), block=400.0) -> RoadNetwork:
    """A perturbed grid of roads of a given total length, at a real place, in its UTM CRS.

    Junctions on a square grid of ``block`` metres are moved by up to 15 % of a block; each road
    joins two neighbouring junctions, bent by a random offset of its middle; roads are removed at
    random while every junction keeps two roads and the network stays connected; 15 % of the
    roads are made one-way where the network stays strongly connected (every junction reachable
    from every other). The coordinates are then scaled about the origin so that the roads'
    total length is ``km``. The roads of the grid's outer ring are of functional class
    ``"arterial"``, the others ``"local"`` (from the grid alone: no random draw).

    Parameters
    ----------
    km : float
        Total length of the roads [km], > 0.
    random_state : int, numpy.random.Generator or None
        Randomness.
    origin : (float, float)
        Longitude and latitude [deg, WGS84] of the grid's south-west corner.
    block : float
        Nominal distance between junctions [m], before the scaling (a network too short for a
        3 x 3 grid of such blocks gets smaller ones).

    Returns
    -------
    RoadNetwork
        Roads ``r0000``, ``r0001``, ... (no names, with their functional classes), in the UTM
        zone of ``origin``.
    """
    km = check_positive("km", km)
    block = check_positive("block", block)
    lon0, lat0 = (float(v) for v in origin)
    if not (abs(lon0) <= 180 and abs(lat0) <= 84):
        raise ValueError(
            f"origin: expected (longitude, latitude) in WGS84 degrees within the UTM zones, "
            f"got {origin!r}"
        )
    rng = np.random.default_rng(random_state)
    target = km * 1000.0
    side = max(3, int(np.ceil(np.sqrt(target / (1.6 * block)))) + 1)  # 2 m (m - 1) ~ 1.25 x need
    ij = np.array([(i, j) for j in range(side) for i in range(side)], dtype=float)
    xy = (ij + rng.uniform(-0.15, 0.15, ij.shape)) * block
    edges = [(a, a + 1) for a in range(side * side) if (a + 1) % side]
    edges += [(a, a + side) for a in range(side * (side - 1))]
    keep = np.ones(len(edges), dtype=bool)
    length = np.hypot(*(xy[[b for _, b in edges]] - xy[[a for a, _ in edges]]).T)
    # every junction keeps two roads (a grid's corners have two), so a removal needs its ends'
    # degrees alone; and the network stays connected when its ends are still linked
    near = [set() for _ in range(side * side)]
    for a, b in edges:
        near[a].add(b)
        near[b].add(a)
    total = float(length.sum())
    for e in rng.permutation(len(edges)):
        if total - length[e] < 1.05 * target:
            continue
        a, b = edges[e]
        if len(near[a]) <= 2 or len(near[b]) <= 2:
            continue
        near[a].discard(b)
        near[b].discard(a)
        if _reaches(near, near, a, b):
            keep[e], total = False, total - length[e]
        else:
            near[a].add(b)
            near[b].add(a)
    pairs = np.array(edges)[keep]
    lines = []
    for a, b in pairs:
        p, q = xy[a], xy[b]
        normal = np.array([p[1] - q[1], q[0] - p[0]])
        middle = 0.5 * (p + q) + rng.uniform(-0.08, 0.08) * normal
        lines.append(np.array([p, 0.5 * (p + middle), middle, 0.5 * (middle + q), q]))
    scale = target / sum(np.hypot(*np.diff(line, axis=0).T).sum() for line in lines)
    crs = utm_crs([lon0], [lat0])
    x0, y0 = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon0, lat0)
    lines = tuple(shapely.LineString(line * scale + [x0, y0]) for line in lines)
    oneway = np.zeros(len(lines), dtype=bool)
    # a one-way road a -> b keeps the network strongly connected when b still reaches a
    out = [set() for _ in range(side * side)]
    into = [set() for _ in range(side * side)]
    for a, b in pairs:
        out[a].add(b)
        out[b].add(a)
        into[a].add(b)
        into[b].add(a)
    for e in rng.permutation(len(lines))[: int(round(0.15 * len(lines)))]:
        a, b = (int(v) for v in pairs[e])
        out[b].discard(a)
        into[a].discard(b)
        if _reaches(out, into, b, a):
            oneway[e] = True
        else:
            out[b].add(a)
            into[a].add(b)
    ids = tuple(f"r{k:04d}" for k in range(len(lines)))
    column, row = pairs % side, pairs // side
    ring = ((row[:, 0] == row[:, 1]) & np.isin(row[:, 0], (0, side - 1))) | (
        (column[:, 0] == column[:, 1]) & np.isin(column[:, 0], (0, side - 1))
    )
    classes = tuple(np.where(ring, "arterial", "local").tolist())
    return RoadNetwork(ids, lines, oneway, (None,) * len(lines), crs, classes)


def _reaches(out, into, source, target) -> bool:
    """Whether a path leads from ``source`` to ``target`` along the arcs ``out[node]`` (the
    nodes each node leads to; ``into[node]``: those leading to it), by a breadth-first search
    from both ends that grows the smaller side: on a grid a road's ends are linked within a few
    blocks, so each search stays local and the network is built in near-linear time (the
    components of the whole graph at every step made it quadratic)."""
    if source == target:
        return True
    ahead, behind = {source}, {target}
    forward, backward = [source], [target]
    while forward and backward:
        grow_ahead = len(forward) <= len(backward)
        frontier, seen, other, arcs = (
            (forward, ahead, behind, out) if grow_ahead else (backward, behind, ahead, into)
        )
        nxt = []
        for node in frontier:
            for step in arcs[node]:
                if step in other:
                    return True
                if step not in seen:
                    seen.add(step)
                    nxt.append(step)
        if grow_ahead:
            forward = nxt
        else:
            backward = nxt
    return False


@dataclass(frozen=True)
class _Junctions:
    """Each road's start and end junction and, per junction, the ways out of it."""

    start: np.ndarray
    end: np.ndarray
    ways: tuple  # per junction: tuple of (road, direction) that leave it


def _junctions(network) -> _Junctions:
    ends = np.array([[line.coords[0], line.coords[-1]] for line in network.lines])
    points = ends.reshape(-1, 2)
    parent = np.arange(points.shape[0])
    for i, j in sorted(cKDTree(points).query_pairs(JUNCTION_TOLERANCE)):
        ri, rj = _root(parent, i), _root(parent, j)
        parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([_root(parent, i) for i in range(points.shape[0])])
    _, node = np.unique(roots, return_inverse=True)
    start, end = node[0::2], node[1::2]
    shared = np.bincount(node, minlength=node.max() + 1) > 1
    if not shared.any():
        raise ValueError(
            f"network: no junction; no two road ends lie within {JUNCTION_TOLERANCE:g} m of each "
            "other, so no route can leave a road (the fleet's routes turn at road ends)"
        )
    ways = [[] for _ in range(node.max() + 1)]
    for road in range(len(start)):
        ways[start[road]].append((road, 1))
        if not network.oneway[road]:
            ways[end[road]].append((road, -1))
    return _Junctions(start, end, tuple(tuple(w) for w in ways))


def _root(parent, i) -> int:
    while parent[i] != i:
        i = parent[i]
    return int(i)


# ---------------------------------------------------------------------------------------------
# the true profiles


def _lanes(network) -> list:
    """(road, direction) of every lane: +1 for every road, -1 for the two-way ones."""
    return [
        (r, d)
        for r in range(len(network.road_ids))
        for d in (1, -1)
        if d > 0 or not network.oneway[r]
    ]


def _blend(values, dx) -> np.ndarray:
    """``values`` (per sample, piecewise constant) blended over :data:`TRANSITION` by a Hann
    window, the ends held."""
    width = max(1, int(round(TRANSITION / dx)))
    window = np.hanning(width + 2)[1:-1]
    window /= window.sum()
    padded = np.concatenate([np.full(width, values[0]), values, np.full(width, values[-1])])
    return np.convolve(padded, window, mode="same")[width:-width]


def _detrend(z) -> np.ndarray:
    """``z`` less the line through its end values: 0 at both ends."""
    ramp = np.linspace(0.0, 1.0, z.size)
    return z - (z[0] * (1.0 - ramp) + z[-1] * ramp)


def _lane_profiles(length, dx, settings, rng):
    """One lane: its sections and its (left, right) tracks per period on the grid k dx."""
    # the grid ends on a whole piece; at least 16 pieces (4 m), for any dx a spectral profile
    n_cells = max(int(np.floor(length / PIECE)), 16) * int(round(PIECE / dx))
    grid = np.arange(n_cells + 1) * dx
    left = generate_spectral(1.0, grid[-1], dx, rng, amplitudes="random").elevation
    other = generate_spectral(1.0, grid[-1], dx, rng, amplitudes="random").elevation
    n = np.fft.rfftfreq(grid.size, dx)
    rho = np.exp(-((n * settings["track_spacing"] / _COHERENCE_N) ** _COHERENCE_POWER))
    spectrum = rho * np.fft.rfft(left) + np.sqrt(1.0 - rho**2) * np.fft.rfft(other)
    right = np.fft.irfft(spectrum, n=grid.size)
    lo, hi = settings["section_length"]
    bounds = [0.0]
    while bounds[-1] < length:
        bounds.append(bounds[-1] + rng.uniform(lo, hi))
    if len(bounds) > 2 and length - bounds[-2] < 0.5 * lo:  # no sliver at the end
        bounds.pop(-2)
    bounds[-1] = length
    bounds = np.array(bounds)
    classes = settings["classes"]
    section_class = [classes[k] for k in rng.integers(len(classes), size=bounds.size - 1)]
    n_periods = settings["n_periods"]
    factor = np.ones((n_periods, bounds.size - 1))
    lo_f, hi_f = settings["deterioration_factor"]
    for p in range(1, n_periods):
        worse = rng.random(bounds.size - 1) < settings["deterioration"]
        factor[p] = factor[p - 1] * np.where(worse, rng.uniform(lo_f, hi_f, bounds.size - 1), 1.0)
    which = np.clip(np.searchsorted(bounds, grid, side="right") - 1, 0, bounds.size - 2)
    level = np.log(np.sqrt([class_gd_n0(c) for c in section_class]))
    tracks = []
    for p in range(n_periods):
        gain = np.exp(_blend(level[which] + np.log(factor[p][which]), dx))
        tracks.append((_detrend(gain * left), _detrend(gain * right)))
    return grid, bounds, section_class, factor, tracks


def _lane_truth(grid, tracks, dx, direction, table) -> dict:
    """Per-segment IRI [m/km] of one lane's tracks (``table``: its road's segments).

    One continuous run of :func:`~roadss.road.roughness.iri` per track in the lane's order of
    travel, in pieces of :data:`PIECE` (``dx`` divides it exactly in binary, so the pieces are whole
    samples) and a tail short of a piece (the whole run's sum less the pieces'): a segment's IRI
    is the mean over its pieces, its ends taken to the nearest piece, the last segment with the
    tail.
    """
    length = grid[-1]
    start, end = table["start"].to_numpy(), np.minimum(table["end"].to_numpy(), length)
    if direction > 0:
        a, b = start, end
    else:
        a, b = length - end, length - start
    if length <= 11.0 + 2 * PIECE:  # the IRI's start-up needs 11 m (ASTM E1926)
        return {name: np.full(start.size, np.nan) for name in ("iri_left", "iri_right", "hri")}
    first, stop = np.rint(a / PIECE).astype(np.int64), np.rint(b / PIECE).astype(np.int64)
    order = slice(None, None, direction)  # the lane's samples in its order of travel
    out = {}
    for name, z in (
        ("iri_left", tracks[0]),
        ("iri_right", tracks[1]),
        ("hri", 0.5 * (tracks[0] + tracks[1])),
    ):
        run = iri(z[order], dx=dx, segment_length=PIECE)
        per_piece = int(round(PIECE / dx))
        sums = [p["iri"] * per_piece for p in run.segments]  # [m/km x samples]
        n_slopes = z.size - int(round(0.25 / dx))  # the run's slope samples (iri's 250 mm)
        n_tail = n_slopes - per_piece * len(sums)  # the last slopes, short of a whole piece
        sums.append(run.iri * n_slopes - sum(sums))
        cumulative = np.concatenate([[0.0], np.cumsum(sums)])
        count = np.concatenate([[0], np.cumsum([per_piece] * (len(sums) - 1) + [n_tail])])
        lo = np.minimum(first, len(sums) - 1)
        hi = np.where(stop >= len(sums) - 1, len(sums), stop)  # to the end: with the tail
        with np.errstate(invalid="ignore", divide="ignore"):
            value = (cumulative[hi] - cumulative[lo]) / (count[hi] - count[lo])
        out[name] = np.where(hi > lo, value, np.nan)
    return out


def _truth(network, table, dx, periods, settings, stream):
    """Every lane's tracks per period, the sections, and the IRI of every segment."""
    lanes = _lanes(network)
    profiles = [dict() for _ in periods]  # per period: {(road, direction): (grid, tracks)}
    section_rows, parts = [], []
    lengths = network.lengths
    for (road, direction), lane_stream in zip(lanes, stream.spawn(len(lanes))):
        grid, bounds, section_class, factor, tracks = _lane_profiles(
            lengths[road], dx, settings, np.random.default_rng(lane_stream)
        )
        for k, c in enumerate(section_class):
            row = {
                "road_id": network.road_ids[road],
                "road": road,
                "direction": direction,
                "start": bounds[k],
                "end": bounds[k + 1],
                "road_class": c,
            }
            row.update({f"factor_{p}": factor[i, k] for i, p in enumerate(periods)})
            section_rows.append(row)
        rows = np.flatnonzero(table["road"].to_numpy() == road)
        road_table = table.iloc[rows]
        middle = 0.5 * (road_table["start"].to_numpy() + road_table["end"].to_numpy())
        at = np.clip(np.searchsorted(bounds, middle, side="right") - 1, 0, len(section_class) - 1)
        for i, period in enumerate(periods):
            profiles[i][(road, direction)] = (grid, tracks[i])
            values = _lane_truth(grid, tracks[i], dx, direction, road_table)
            values.update(
                row=rows,
                direction=np.full(rows.size, direction),
                period=np.full(rows.size, period, dtype=object),
                road_class=np.array(section_class, dtype=object)[at],
                factor=factor[i][at],
            )
            parts.append(values)
    values = {k: np.concatenate([part[k] for part in parts]) for k in parts[0]}
    row = values.pop("row")
    frame = pd.DataFrame(
        {c: table[c].to_numpy()[row] for c in ("road_id", "road", "segment", "start", "end")}
    )
    for name in ("direction", "period", "road_class", "factor", "iri_left", "iri_right"):
        frame[name] = values[name]
    frame["mri"] = 0.5 * (values["iri_left"] + values["iri_right"])
    frame["hri"] = values["hri"]
    frame = frame[
        ["road_id", "road", "segment", "direction", "period", "start", "end", "road_class"]
        + ["factor", "iri_left", "iri_right", "mri", "hri"]
    ]
    order = np.lexsort((frame["segment"], -frame["direction"], frame["road"], frame["period"]))
    truth = geopandas.GeoDataFrame(
        frame.iloc[order].reset_index(drop=True),
        geometry=table.geometry.to_numpy()[row[order]],
        crs=network.crs,
    )
    return profiles, pd.DataFrame(section_rows), truth


# ---------------------------------------------------------------------------------------------
# the cars


def _cars(n_vehicles, settings, rng) -> list:
    """(vehicle, record) of each car: the paper's car varied, some bilinear, some loaded."""
    paper = vehicle_template("full")
    cars = []
    for k in range(n_vehicles):
        values = dict(paper.values)
        for name, value in paper.values.items():
            spread = _GEOMETRY_SPREAD if name in _LENGTHS else _SPREAD
            if isinstance(value, Linear):
                if value.rate > 0:
                    values[name] = Linear(value.rate * rng.uniform(1 - spread, 1 + spread))
            elif isinstance(value, float):
                values[name] = value * rng.uniform(1 - spread, 1 + spread)
        bilinear = rng.random() < settings["bilinear_fraction"]
        ratio = rng.uniform(2.0, 3.0) if bilinear else 1.0
        if bilinear:  # the mean of the two coefficients: the drawn linear damping
            for name in _DAMPERS:
                c = values[name].rate
                values[name] = Bilinear(2 * c / (1 + ratio), 2 * c * ratio / (1 + ratio))
        loaded = rng.random() < settings["loaded_fraction"]
        load = rng.uniform(1.1, 1.4) if loaded else 1.0
        for name in _SPRUNG:
            values[name] = values[name] * load
        vehicle = dataclasses.replace(paper, values=values)
        record = {
            "vehicle": f"car_{k:02d}",
            "file": f"vehicles/car_{k:02d}.toml",
            "dampers": "bilinear" if bilinear else "linear",
            "rebound_ratio": ratio,
            "load": load,
            "wheelbase": vehicle.params().wheelbase,
            "ms": vehicle.params().ms,
        }
        cars.append((vehicle, record))
    return cars


# ---------------------------------------------------------------------------------------------
# the drives


def _route(network, junctions, target, rng) -> list:
    """A random walk of at least ``target`` metres: a list of (road, direction)."""
    lengths = network.lengths
    lanes = _lanes(network)
    road, direction = lanes[rng.integers(len(lanes))]
    route, total = [(road, direction)], lengths[road]
    while total < target:
        at = junctions.end[road] if direction > 0 else junctions.start[road]
        ways = [w for w in junctions.ways[at] if w != (road, -direction)]
        if not ways:
            ways = list(junctions.ways[at])  # a dead end: turn back
        if not ways:
            break  # a one-way road into a dead end: the route ends there
        road, direction = ways[rng.integers(len(ways))]
        route.append((road, direction))
        total += lengths[road]
    return route


def _speed_plan(route_lengths, settings, rng, ds=1.0):
    """Speed [m/s] on a grid of ``ds`` metres of the route, that grid, and the stops: (index on
    the grid, where the speed is 0, and seconds stood)."""
    edges = np.concatenate([[0.0], np.cumsum(route_lengths)])
    s = np.arange(0.0, edges[-1] + ds, ds)
    piece = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, len(route_lengths) - 1)
    lo, hi = settings["speed_range"]
    limit = rng.uniform(lo, hi, len(route_lengths))[piece]
    stops = []
    for at in edges[1:-1]:
        draw = rng.random()
        if draw < _STOP:
            i = int(round(at / ds))
            limit[i] = 0.0
            stops.append((i, rng.uniform(*_STOP_SECONDS)))
        elif draw < _STOP + _SLOW:
            i = int(round(at / ds))
            limit[i] = min(limit[i], rng.uniform(*_TURN_SPEED))
    # the speed squared may grow by at most 2 a ds per step forward and shrink by 2 b ds
    v2 = limit**2
    v2 = np.minimum(v2, np.minimum.accumulate(v2 - 2 * _ACCELERATION * s) + 2 * _ACCELERATION * s)
    back = (v2 + 2 * _BRAKING * s)[::-1]
    v2 = np.minimum(v2, np.minimum.accumulate(back)[::-1] - 2 * _BRAKING * s)
    return s, np.sqrt(np.maximum(v2, 0.0)), sorted(stops)


def _place(route, route_lengths, lengths, distance):
    """Road, direction and chainage at each distance [m] along the route."""
    edges = np.concatenate([[0.0], np.cumsum(route_lengths)])
    piece = np.clip(np.searchsorted(edges, distance, side="right") - 1, 0, len(route) - 1)
    road = np.array([r for r, _ in route])[piece]
    direction = np.array([d for _, d in route])[piece]
    along = np.clip(distance - edges[piece], 0.0, lengths[road])
    chainage = np.where(direction > 0, along, lengths[road] - along)
    return road, direction, chainage


def _wheel_road(profiles, road, direction, chainage, side) -> np.ndarray:
    """The elevation [m] of track ``side`` (0 left, 1 right) under each sample's wheel."""
    out = np.zeros(chainage.size)
    for key in set(zip(road.tolist(), direction.tolist())):
        grid, tracks = profiles[key]
        at = (road == key[0]) & (direction == key[1])
        out[at] = np.interp(chainage[at], grid, tracks[side])
    return out


def _drive(network, junctions, car, profiles, settings, rng) -> dict:
    """One drive: the sensors' columns, the true route's columns and its summary."""
    vehicle, _ = car
    params = vehicle.params()
    wheelbase = params.wheelbase
    lengths = network.lengths
    route = _route(network, junctions, rng.uniform(*settings["route_km"]) * 1000.0, rng)
    route_lengths = lengths[[r for r, _ in route]]
    s_plan, v_plan, stops = _speed_plan(route_lengths, settings, rng)
    fs = settings["fs"]
    over = int(np.ceil(INTERNAL_RATE / fs))
    rate = fs * over
    # time at each planned point (a stop is one point at 0, between two that move), then each
    # stop's point twice, the second as many seconds later as the car stands there
    t_plan = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s_plan) / (v_plan[1:] + v_plan[:-1]))])
    for i, seconds in reversed(stops):
        t_plan = np.r_[t_plan[: i + 1], t_plan[i:] + seconds]
        s_plan, v_plan = np.r_[s_plan[: i + 1], s_plan[i:]], np.r_[v_plan[: i + 1], v_plan[i:]]
    usable = route_lengths.sum() - wheelbase  # the front axle stops at the route's end
    t_end = float(np.interp(usable, s_plan, t_plan))
    n_int = int(np.floor(t_end * rate)) + 1
    if (n_int - 1) / rate < SETTLE + 2.0:
        raise ValueError(
            f"route_km: a route of {s_plan[-1]:.0f} m leaves less than 2 s after the run-up"
        )
    t = np.arange(n_int) / rate
    speed = np.interp(np.interp(t, t_plan, s_plan), s_plan, v_plan)
    rear = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) / rate)])
    rear = np.minimum(rear, usable)
    front = rear + wheelbase
    roads = np.zeros((4, n_int))
    for row, axle in ((0, front), (2, rear)):
        road, direction, chainage = _place(route, route_lengths, lengths, axle)
        roads[row] = _wheel_road(profiles, road, direction, chainage, 0)
        roads[row + 1] = _wheel_road(profiles, road, direction, chainage, 1)
    n_settle = int(round(SETTLE * rate))
    keep = slice(n_settle, None, over)
    names = REQUIRED_COLUMNS[1:]  # body_acc and the four deflections
    if vehicle.linear:  # the fast path, for the sensors' outputs alone
        system = full_car(params).statespace()
        rows = [list(system.output_labels).index(n) for n in names]
        A, B, C, D = (np.asarray(m) for m in (system.A, system.B, system.C, system.D))
        outputs = simulate_outputs(control.ss(A, B, C[rows], D[rows]), t, roads)[:, keep]
    else:
        outputs = SensorData.from_simulation(simulate_nonlinear(vehicle, t, roads)).signals
        outputs = outputs[:, keep]
    time = np.arange(outputs.shape[1]) / fs
    sensors = SensorData(time, outputs, names, speed[keep])
    if settings["snr_db"] is not None:
        sensors = sensors.with_noise(settings["snr_db"], random_state=rng)
    road, direction, chainage = _place(route, route_lengths, lengths, front[keep])
    road_rear, direction_rear, chainage_rear = _place(route, route_lengths, lengths, rear[keep])
    latitude, longitude, tunnel = _gps(network, time, road, chainage, settings, rng)
    columns = {"time": time, **dict(zip(sensors.names, sensors.signals)), "speed": sensors.speed}
    columns.update(latitude=latitude, longitude=longitude)
    truth = {
        "time": time,
        "distance": front[keep],
        "road": road,
        "direction": direction,
        "chainage": chainage,
        "road_rear": road_rear,
        "direction_rear": direction_rear,
        "chainage_rear": chainage_rear,
    }
    return {
        "sensors": columns,
        "route": truth,
        "duration": float(time[-1]),
        "length": float(front[keep][-1] - front[keep][0]),
        "tunnel": tunnel,
    }


def _gps(network, time, road, chainage, settings, rng):
    """Latitude and longitude columns [deg] at the sensors' samples: fixes at ``gps_rate``."""
    step = max(1, int(round(settings["fs"] / settings["gps_rate"])))
    fixes = np.arange(0, time.size, step)
    tunnel = rng.random() < settings["tunnel_fraction"]
    if tunnel:
        gap = rng.uniform(*_TUNNEL_SECONDS)
        if time[-1] > gap + 10.0:
            t0 = rng.uniform(5.0, time[-1] - gap - 5.0)
            fixes = fixes[(time[fixes] < t0) | (time[fixes] >= t0 + gap)]
        else:
            tunnel = False
    x, y = point_at(network, road[fixes], chainage[fixes])
    sigma = settings["gps_sigma"]
    x = x + sigma * rng.standard_normal(x.size)
    y = y + sigma * rng.standard_normal(y.size)
    to_wgs84 = pyproj.Transformer.from_crs(network.crs, "EPSG:4326", always_xy=True)
    lon, lat = (np.asarray(v) for v in to_wgs84.transform(x, y))
    latitude, longitude = np.full(time.size, np.nan), np.full(time.size, np.nan)
    latitude[fixes], longitude[fixes] = lat, lon
    if settings["gps_cells"] == "hold":
        held = np.maximum.accumulate(np.where(np.isfinite(latitude), np.arange(time.size), 0))
        latitude, longitude = latitude[held], longitude[held]
    return latitude, longitude, tunnel


# ---------------------------------------------------------------------------------------------
# the whole fleet


def _check_pair(name, value, low=0.0):
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a pair (low, high), got {value!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and low < a <= b):
        raise ValueError(f"{name}: expected {low:g} < low <= high, got {value!r}")
    return a, b


def _check_count(name, value, least=1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    if value < least:
        raise ValueError(f"{name}: expected at least {least}, got {value}")
    return int(value)


def _check_fraction(name, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
        raise ValueError(f"{name}: expected a fraction in [0, 1], got {value!r}")
    return float(value)


def _write_gpkg(frame, path) -> None:
    """A GeoDataFrame as a GeoPackage layer, atomically, with fixed timestamps."""
    before = pyogrio.get_gdal_config_option("OGR_CURRENT_DATE")
    pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": _GPKG_DATE})
    try:
        with atomic_path(path) as tmp:
            os.unlink(tmp)  # GDAL creates the file; an empty one would not open as a GeoPackage
            frame.to_file(tmp, layer="truth", driver="GPKG", engine="pyogrio")
    finally:
        pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": before})


def _write_network(network, path) -> None:
    before = pyogrio.get_gdal_config_option("OGR_CURRENT_DATE")
    pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": _GPKG_DATE})
    try:
        write_network(network, path)
    finally:
        pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": before})


def _write_frame(frame, path) -> None:
    write_text(path, frame.to_csv(index=False, float_format="%.10g", lineterminator="\n"))


def simulate_fleet(
    out,
    network=None,
    km: float = 20.0,
    n_vehicles: int = 10,
    n_drives: int = 300,
    n_periods: int = 2,
    random_state=None,
    *,
    segment_length=100.0,
    first_period: str = "2026-01",
    fs: float = 200.0,
    snr_db: float | None = 20.0,
    gps_rate: float = 1.0,
    gps_sigma: float = 3.0,
    gps_cells: str = "hold",
    tunnel_fraction: float = 0.1,
    route_km=(2.0, 5.0),
    speed_range=(10.0, 25.0),
    dx: float = 0.0625,
    track_spacing: float = 1.55,
    classes: str = "BCDE",
    section_length=(200.0, 600.0),
    deterioration: float = 0.2,
    deterioration_factor=(1.3, 1.6),
    bilinear_fraction: float = 0.3,
    loaded_fraction: float = 0.3,
) -> Fleet:
    """Simulate a fleet of cars driving over a network, with the true answer beside the data.

    Writes into ``out``: ``network.gpkg`` (:func:`~roadss.network.roads.write_network`);
    ``profiles/<period>/road_<k>.erd`` (road position k, 4 digits: tracks ``fwd_l``, ``fwd_r``
    for the lane along the digitisation and ``rev_l``, ``rev_r`` against it, on chainage from 0
    in steps of ``dx``; left and right as seen in the lane's direction of travel);
    ``sections.csv``; ``truth.gpkg`` (layer ``truth``); ``vehicles/car_<k>.toml`` (vehicle
    files) and ``vehicles.csv``; ``drives/drive_<k>.csv`` (the sensor schema of
    :mod:`roadss.io.sensors` with ``speed``, then ``latitude``, ``longitude`` as
    :mod:`roadss.io.gps` reads them); ``routes/drive_<k>.csv`` (per sample: ``time``,
    ``distance`` of the front axle along the route [m], ``road`` (position in the network),
    ``direction``, ``chainage`` [m] of the front axle and the same three of the rear axle,
    ``road_rear``, ``direction_rear``, ``chainage_rear``); and ``manifest.csv``, written last.
    The module docstring says how the truth and the drives are made. The same ``random_state``
    gives the same bytes.

    Parameters
    ----------
    out : str or Path
        Output folder (created if missing).
    network : RoadNetwork, optional
        The roads; default :func:`synthetic_network` of ``km``.
    km : float
        Length of the synthetic network [km], > 0 (ignored with ``network``).
    n_vehicles : int
        Number of cars, >= 1.
    n_drives : int
        Number of drives, >= 1, spread evenly over the periods, each by a car drawn at random.
    n_periods : int
        Number of periods (consecutive months from ``first_period``), >= 1.
    random_state : int, numpy.random.Generator or None
        Randomness of everything.
    segment_length : float or str
        Segment length of the truth [m] (:func:`~roadss.network.referencing.segment_length`).
    first_period : str
        The first month, ``"YYYY-MM"``; the periods' labels are months in that form.
    fs : float
        Sensor sample rate [Hz].
    snr_db : float or None
        Sensor noise on every channel but the speed [dB]; None for none.
    gps_rate : float
        GPS fixes per second [Hz], at most ``fs``.
    gps_sigma : float
        GPS error per axis [m] (1 sigma, white).
    gps_cells : {"hold", "empty"}
        Between fixes, the last fix repeated, or the cells empty (written ``nan``).
    tunnel_fraction : float
        Fraction of the drives (drawn at random) with a GPS gap of 20-60 s.
    route_km : (float, float)
        Range of the routes' lengths [km].
    speed_range : (float, float)
        Range of the cruise speeds [m/s].
    dx : float
        Profile spacing [m], one of :data:`SPACINGS` (0.25 or less, as ASTM E1926 asks).
    track_spacing : float
        Distance between the left and right wheel tracks [m] (the coherence's B).
    classes : str
        ISO 8608 class letters a section's class is drawn from, uniformly.
    section_length : (float, float)
        Range of the sections' lengths [m].
    deterioration : float
        Probability that a section deteriorates between two consecutive periods.
    deterioration_factor : (float, float)
        Range of a deteriorating section's factor on its elevations.
    bilinear_fraction : float
        Probability that a car has bilinear dampers (rebound 2-3 x compression).
    loaded_fraction : float
        Probability that a car is loaded (body mass and inertias +10-40 %).

    Returns
    -------
    Fleet
        The folder, the network and the tables written.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out: {str(out)!r} is a file; expected a folder")
    n_vehicles = _check_count("n_vehicles", n_vehicles)
    n_drives = _check_count("n_drives", n_drives)
    n_periods = _check_count("n_periods", n_periods)
    if network is None:
        km = check_positive("km", km)
    elif not isinstance(network, RoadNetwork):
        raise TypeError(f"network: expected a RoadNetwork, got {type(network).__name__}")
    try:
        first = np.datetime64(first_period, "M")
    except ValueError:
        raise ValueError(
            f"first_period: expected a month 'YYYY-MM', got {first_period!r}"
        ) from None
    fs = check_positive("fs", fs)
    gps_rate = check_positive("gps_rate", gps_rate)
    if gps_rate > fs:
        raise ValueError(f"gps_rate: expected at most fs = {fs:g} Hz, got {gps_rate:g}")
    if snr_db is not None and not np.isfinite(snr_db):
        raise ValueError(f"snr_db: expected a finite number of dB or None, got {snr_db!r}")
    if gps_cells not in ("hold", "empty"):
        raise ValueError(f"gps_cells: expected 'hold' or 'empty', got {gps_cells!r}")
    if dx not in SPACINGS:
        raise ValueError(
            f"dx: expected one of {', '.join(f'{v:g}' for v in SPACINGS)} m (at most 0.25 m as "
            f"ASTM E1926 asks, and a power of two so that segment ends fall on samples), got {dx!r}"
        )
    unknown = [c for c in str(classes) if c not in "ABCDEFGH"]
    if not classes or unknown:
        raise ValueError(f"classes: expected ISO 8608 class letters A-H, got {classes!r}")
    settings = {
        "n_periods": n_periods,
        "fs": fs,
        "snr_db": snr_db,
        "gps_rate": gps_rate,
        "gps_sigma": check_positive("gps_sigma", gps_sigma),
        "gps_cells": gps_cells,
        "tunnel_fraction": _check_fraction("tunnel_fraction", tunnel_fraction),
        "route_km": _check_pair("route_km", route_km),
        "speed_range": _check_pair("speed_range", speed_range),
        "track_spacing": check_positive("track_spacing", track_spacing),
        "classes": str(classes),
        "section_length": _check_pair("section_length", section_length, low=TRANSITION),
        "deterioration": _check_fraction("deterioration", deterioration),
        "deterioration_factor": _check_pair("deterioration_factor", deterioration_factor),
        "bilinear_fraction": _check_fraction("bilinear_fraction", bilinear_fraction),
        "loaded_fraction": _check_fraction("loaded_fraction", loaded_fraction),
    }
    seed = np.random.default_rng(random_state).integers(2**63)
    streams = np.random.SeedSequence(int(seed)).spawn(5)
    if network is None:
        network = synthetic_network(km, np.random.default_rng(streams[0]))
    table = segments(network, segment_length)
    junctions = _junctions(network)
    periods = [str(first + p) for p in range(n_periods)]

    profiles, sections, truth = _truth(network, table, dx, periods, settings, streams[1])

    out.mkdir(parents=True, exist_ok=True)
    _write_network(network, out / "network.gpkg")
    for i, period in enumerate(periods):
        for road in range(len(network.road_ids)):
            tracks = {}
            for direction, tag in ((1, "fwd"), (-1, "rev")):
                if (road, direction) in profiles[i]:
                    grid, (left, right) = profiles[i][(road, direction)]
                    tracks.update({f"{tag}_l": left, f"{tag}_r": right})
            write_erd(
                out / "profiles" / period / f"road_{road:04d}.erd",
                dx,
                tracks,
                title=f"roadss fleet: road {network.road_ids[road]}, period {period}",
            )
    _write_frame(sections, out / "sections.csv")
    _write_gpkg(truth, out / "truth.gpkg")

    # the cars
    cars = _cars(n_vehicles, settings, np.random.default_rng(streams[2]))
    for vehicle, record in cars:
        vehicle.write(out / record["file"])
    vehicles = pd.DataFrame([record for _, record in cars])
    _write_frame(vehicles, out / "vehicles.csv")

    # the drives
    rng = np.random.default_rng(streams[4])
    period_of_drive = np.sort(np.arange(n_drives) % n_periods)
    car_of_drive = rng.integers(n_vehicles, size=n_drives)
    days = [
        int(
            (np.datetime64(first + p + 1, "D") - np.datetime64(first + p, "D"))
            / np.timedelta64(1, "D")
        )
        for p in range(n_periods)
    ]
    drive_streams = streams[3].spawn(n_drives)
    rows = []
    for k in range(n_drives):
        p = period_of_drive[k]
        seconds = int(rng.integers(days[p] * 86400 - 3600))
        start = np.datetime64(first + p, "s") + np.timedelta64(seconds, "s")
        drive = _drive(
            network,
            junctions,
            cars[car_of_drive[k]],
            profiles[p],
            settings,
            np.random.default_rng(drive_streams[k]),
        )
        name = f"drive_{k:03d}"
        with atomic_path(out / "drives" / f"{name}.csv") as tmp:
            write_columns(tmp, drive["sensors"], digits=10)
        with atomic_path(out / "routes" / f"{name}.csv") as tmp:
            write_columns(tmp, drive["route"], digits=10)
        record = cars[car_of_drive[k]][1]
        rows.append(
            {
                "drive": name,
                "file": f"drives/{name}.csv",
                "route": f"routes/{name}.csv",
                "vehicle_file": record["file"],
                "vehicle": record["vehicle"],
                "period": periods[p],
                "start": f"{start}Z",
                "duration": drive["duration"],
                "length": drive["length"],
                "tunnel": int(drive["tunnel"]),
            }
        )
    manifest = pd.DataFrame(rows)
    _write_frame(manifest, out / "manifest.csv")
    return Fleet(out, network, manifest, vehicles, sections, truth)
