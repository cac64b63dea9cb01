"""A pass's IRI on each segment it covers: the estimated wheel tracks placed on the chainage.

The estimate gives the road under the front wheels at each sensor sample; map matching gives the
front axle's road, direction and chainage at the same samples. Each segment the pass covers whole
(:func:`~roadss.network.referencing.place_on_chainage`) gets the IRI of the left and right tracks
over it, taken as profilers take sections of one run: the tracks are resampled on a uniform grid
of the distance travelled, from up to ``lead_in`` metres before the segment on the same road and
direction (the golden car's start-up and memory: a road's IRI is run from the road's start, as a
profiler's run of that road and the network's reference values are, not carried over a junction
from the road before), and the golden car's run is cut where the segment's ends lie in the
distance travelled, read from the chainage of the segment's own samples
(:func:`~roadss.road.roughness.interval_iri`). Given the estimate's ``correction``, each
value is then the road's IRI rather than the estimated profile's: the smoother's noise and gain
undone at the segment's mean speed (:mod:`roadss.filter.iri_correction`), without which a
smooth stretch of a rough drive reads high on every pass.

Each kept segment also gets the ISO 8608 class of its two tracks over it, fitted together in
the band the estimate carries (wavelengths 1-50 m,
:func:`~roadss.road.iso8608.classify_roads`): one 100 m segment resolves that band's long end
with a single Welch segment, so a pass's class is a rough reading, and the store gives the
segment the median class of its passes.

A segment is kept only where the drive was fit for it; otherwise its row says why (``excluded``):
``stop`` (the speed fell below ``stop_fraction`` of its mean over the segment: stop-and-go moves
the wavelengths across the car's modes within the segment), ``slow`` (mean speed under
``min_speed``: the estimate's band of 1-50 m wavelengths sits at frequencies too low for the
body's response to carry it). Both limits are defaults to be set from a fleet's own evidence.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from roadss.core.validation import check_positive
from roadss.network.referencing import place_on_chainage
from roadss.road.iso8608 import classify_roads
from roadss.road.roughness import interval_iri

__all__ = ["PASS_COLUMNS", "segment_passes"]

#: The columns of :func:`segment_passes`'s table.
PASS_COLUMNS = (
    "road_id",
    "segment",
    "direction",
    "iri_left",
    "iri_right",
    "mri",
    "road_class",
    "speed_mean",
    "speed_min",
    "excluded",
)


def segment_passes(
    table,
    road,
    direction,
    chainage,
    distance,
    tracks,
    speed,
    dx: float = 0.05,
    lead_in: float = 50.0,
    min_speed: float = 8.0,
    stop_fraction: float = 0.3,
    max_step: float = 1.0,
    correction=None,
    track_names=("road_fl", "road_fr"),
) -> pd.DataFrame:
    """One row per segment that a pass covers whole: its IRI left, right and MRI, or why not.

    Parameters
    ----------
    table : pandas.DataFrame
        The segments (:func:`~roadss.network.referencing.segments`).
    road : array_like of int, shape (n,)
        The front axle's road position per sample (-1: off the network), e.g. from
        :meth:`~roadss.network.matching.MatchedTrace.at`.
    direction : array_like of int, shape (n,)
        +1 along the road's digitisation, -1 against it (0 off the network).
    chainage : array_like [m], shape (n,)
        The front axle's chainage per sample.
    distance : array_like [m], shape (n,)
        The distance travelled at each sample, never decreasing (the estimate's ``distance``):
        the axis the tracks are resampled on.
    tracks : array_like [m], shape (2, n)
        The estimated road under the front left and front right wheels at each sample.
    speed : array_like [m/s], shape (n,)
        The speed at each sample.
    dx : float
        Grid [m] on which the tracks are resampled for the IRI (0.25 m or finer).
    lead_in : float
        Metres travelled before a segment, on its road and direction, over which the golden car
        runs first.
    min_speed : float
        Least mean speed [m/s] over a segment.
    stop_fraction : float
        Least speed over a segment, as a fraction of its mean.
    max_step : float
        Largest chainage step [m] between consecutive samples of one stretch (a larger one is
        a gap).
    correction : IRICorrection, optional
        The smoother's noise and gain on the IRI of its roads
        (:class:`~roadss.filter.iri_correction.IRICorrection`, the estimate's
        ``iri_correction``): each segment's IRI is then the road's, corrected at the segment's
        mean speed; without it, the IRI of the estimated tracks.
    track_names : (str, str)
        The names of the two ``tracks`` among the correction's roads.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`PASS_COLUMNS`: the segment's key, the IRI [m/km] of the left and right
        tracks and their mean (MRI), the ISO 8608 ``road_class`` of the two tracks (None where
        the segment is left out or too short to fit), the mean and least speed [m/s], and
        ``excluded`` (``""`` for a kept segment, else the reason; its IRI is then NaN).
    """
    road = np.asarray(road)
    direction = np.asarray(direction)
    chainage = np.asarray(chainage, dtype=float)
    distance = np.asarray(distance, dtype=float)
    tracks = np.asarray(tracks, dtype=float)
    speed = np.asarray(speed, dtype=float)
    if tracks.ndim != 2 or tracks.shape[0] != 2:
        raise ValueError(f"tracks: expected shape (2, n) (left, right), got {tracks.shape}")
    sizes = (road.size, direction.size, chainage.size, distance.size, tracks.shape[1], speed.size)
    if len(set(sizes)) != 1:
        raise ValueError(
            "road, direction, chainage, distance, tracks, speed: expected one value per sample, "
            f"got {', '.join(map(str, sizes))}"
        )
    if np.any(np.diff(distance) < 0):
        raise ValueError("distance: expected the distance travelled, never decreasing")
    for name, value in (("dx", dx), ("lead_in", lead_in), ("min_speed", min_speed)):
        check_positive(name, value)
    if not 0 < stop_fraction < 1:
        raise ValueError(f"stop_fraction: expected a fraction in (0, 1), got {stop_fraction!r}")
    placed = place_on_chainage(table, road, chainage, direction, max_step=max_step)
    # each sample's first sample on its road and direction: a road's IRI is run from its start
    change = np.ones(road.size, dtype=bool)
    change[1:] = (road[1:] != road[:-1]) | (direction[1:] != direction[:-1])
    lane_start = np.maximum.accumulate(np.where(change, np.arange(road.size), 0))
    starts = table["start"].to_numpy(dtype=float)
    ends = table["end"].to_numpy(dtype=float)
    rows = []
    spans = zip(placed["row"], placed["first"], placed["stop"], placed["direction"])
    for row, first, stop, d in spans:
        c = chainage[first:stop]
        inside = (c >= starts[row]) & (c <= ends[row])  # the slice reaches a sample beyond
        v = speed[first:stop][inside] if inside.any() else speed[first:stop]
        out = {
            "road_id": table["road_id"].iloc[row],
            "segment": int(table["segment"].iloc[row]),
            "direction": int(d),
            "iri_left": np.nan,
            "iri_right": np.nan,
            "mri": np.nan,
            "road_class": None,
            "speed_mean": float(v.mean()),
            "speed_min": float(v.min()),
            "excluded": "",
        }
        if out["speed_min"] < stop_fraction * out["speed_mean"]:
            out["excluded"] = "stop"
        elif out["speed_mean"] < min_speed:
            out["excluded"] = "slow"
        else:
            begin = int(np.searchsorted(distance, distance[first] - lead_in, side="left"))
            begin = max(begin, int(lane_start[first]))  # the run starts on the segment's lane
            along = distance[begin:stop]
            keep = np.concatenate([[True], np.diff(along) > 0])  # a standstill's repeats
            along, z = along[keep], tracks[:, begin:stop][:, keep]
            grid = along[0] + dx * np.arange(int(np.floor((along[-1] - along[0]) / dx)) + 1)
            # the segment's ends in distance travelled, from its own samples' chainage
            own = d * chainage[first:stop]
            order = np.concatenate([[True], np.diff(own) > 0])
            ends_along = np.sort(d * np.array([starts[row], ends[row]]))
            edges = np.interp(ends_along, own[order], distance[first:stop][order]) - along[0]
            edges = np.clip(edges, 0.0, grid[-1] - grid[0] - 0.25)
            on_grid = np.vstack([np.interp(grid, along, zi) for zi in z])
            values = [interval_iri(zi, dx, edges)[0] for zi in on_grid]
            if correction is not None:  # the road's IRI: the estimate's noise and gain undone
                values = [
                    float(correction.correct(value, name, out["speed_mean"]))
                    for value, name in zip(values, track_names)
                ]
            out.update(iri_left=values[0], iri_right=values[1], mri=float(np.mean(values)))
            inside = slice(int(edges[0] / dx), int(np.ceil(edges[1] / dx)) + 1)
            if on_grid[:, inside].shape[1] >= 64:  # the segment's own tracks, both at once
                out["road_class"] = classify_roads(on_grid[:, inside], dx).road_class
        rows.append(out)
    return pd.DataFrame(rows, columns=list(PASS_COLUMNS))
