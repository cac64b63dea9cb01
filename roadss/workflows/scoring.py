"""An estimate scored against the true road of a simulated drive (``roadss score``).

What the tables of the docs measure, for a user's own drive: ``roadss simulate`` writes the
road under each wheel (``truth.csv``), ``roadss estimate`` its estimate (``profile.csv`` and
``summary.json``); the score is, per road, the band MAC over road wavelengths of 1-50 m
(:func:`~roadss.core.metrics.mac` of both roads band-passed, means removed) and the IRI the
estimate reports against the true road's (:func:`~roadss.road.roughness.iri`).

The two files are matched by time (the estimate's samples, the truth interpolated there) and
compared on the estimate's distance grid (its speed, corrected where the estimate corrected
it): the band is one of wavelengths whatever the speed. The truth's IRI is taken on the same
distance unless the true speed is given. Samples the estimate leaves empty (a wheel off the road)
are filled linearly for the band MAC and counted.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from roadss.core.metrics import DEFAULT_BAND_M, band_limit, mac
from roadss.core.validation import check_positive
from roadss.road.roughness import iri

__all__ = ["score_estimate"]


def _columns(path: Path, what: str) -> dict:
    """``{column: values}`` of a CSV file with a header, every column a number."""
    if not path.is_file():
        raise ValueError(f"{what} {path} does not exist")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        rows = list(reader)
    if not header or not rows:
        raise ValueError(f"{what} {path} holds no rows under a header")
    try:
        values = np.array(rows, dtype=float)
    except ValueError as err:
        raise ValueError(f"{what} {path} holds a value that is not a number: {err}") from None
    return {name: values[:, i] for i, name in enumerate(header)}


def score_estimate(truth, result, speed=None, band_m=DEFAULT_BAND_M) -> dict:
    """Band MAC and IRI error of each estimated road against the true road.

    Parameters
    ----------
    truth : str or Path
        The drive's true roads: ``roadss simulate``'s ``truth.csv`` (``time`` [s] and a column
        per road [m]), or its folder.
    result : str or Path
        The estimate's folder (``roadss estimate --out``: ``profile.csv`` and
        ``summary.json``).
    speed : float, optional
        The true speed [m/s], for the truth's IRI; default the estimate's distance.
    band_m : (float, float)
        Wavelength band [m] of the band MAC.

    Returns
    -------
    dict
        ``roads``: per road both files hold, ``band_mac``, ``iri_true`` and ``iri_estimated``
        [m/km], ``iri_error_pct`` and ``empty`` (the share of the estimate's samples left
        empty); ``band_m``, ``distance_m`` and ``seconds`` (the span compared).
    """
    truth, result = Path(truth), Path(result)
    if truth.is_dir():
        truth = truth / "truth.csv"
    true = _columns(truth, "truth")
    profile = _columns(result / "profile.csv", "result")
    summary_path = result / "summary.json"
    if not summary_path.is_file():
        raise ValueError(f"result {summary_path} does not exist")
    summary = json.loads(summary_path.read_text())
    for name, table, what in (("time", true, truth), ("time", profile, result / "profile.csv")):
        if name not in table:
            raise ValueError(f"{what} has no {name} column")
    if "distance" not in profile:
        raise ValueError(f"{result / 'profile.csv'} has no distance column")
    roads = [n for n in profile if n.startswith("road_") and n in true]
    if not roads:
        raise ValueError(
            f"truth {truth} and result {result} share no road column (road_fl, ...): got "
            f"{', '.join(n for n in true if n != 'time')} and "
            f"{', '.join(n for n in profile if n.startswith('road_'))}"
        )
    low, high = float(band_m[0]), float(band_m[1])
    if not 0 < low < high:
        raise ValueError(f"band_m must be two wavelengths 0 < low < high m, got {band_m!r}")
    t, distance = profile["time"], profile["distance"]
    inside = (t >= true["time"][0]) & (t <= true["time"][-1])
    if inside.sum() < 2:
        raise ValueError(
            f"result {result} and truth {truth} share no time span: the estimate covers "
            f"{t[0]:g}-{t[-1]:g} s, the truth {true['time'][0]:g}-{true['time'][-1]:g} s"
        )
    moving = np.concatenate([[True], np.diff(distance[inside]) > 0])  # standstills: once
    keep = np.flatnonzero(inside)[moving]
    t, distance = t[keep], distance[keep]
    dx = float(np.median(np.diff(distance)))
    grid = np.arange(distance[0], distance[-1], dx)
    true_distance = distance
    if speed is not None:
        true_distance = distance[0] + check_positive("speed", speed) * (t - t[0])
    scores = {}
    for name in roads:
        estimate = profile[name][keep]
        empty = ~np.isfinite(estimate)
        filled = np.interp(t, t[~empty], estimate[~empty]) if empty.any() else estimate
        road = np.interp(t, true["time"], true[name])
        a = np.interp(grid, distance, road)
        b = np.interp(grid, distance, filled)
        a, b = a - a.mean(), b - b.mean()
        # on the distance grid "time" is distance: at 1 m/s a wavelength's frequency is 1 / it
        band = mac(*(band_limit(x, 1.0 / dx, 1.0, (low, high)) for x in (a, b)))
        iri_true = iri(road, distance=true_distance).iri
        reported = summary.get("iri_per_road", {}).get(name)
        iri_estimated = iri(filled, distance=distance).iri if reported is None else reported
        scores[name] = {
            "band_mac": float(band),
            "iri_true": float(iri_true),
            "iri_estimated": float(iri_estimated),
            "iri_error_pct": float(100.0 * (iri_estimated / iri_true - 1.0)),
            "empty": float(np.mean(empty)),
        }
    return {
        "roads": scores,
        "band_m": [low, high],
        "distance_m": float(distance[-1] - distance[0]),
        "seconds": float(t[-1] - t[0]),
    }
