"""Passes with a known answer, drawn without simulating drives: a store at network scale in seconds.

:func:`~roadss.network.fleet.simulate_fleet` simulates every drive (logs, GPS, the estimate): the
honest test of the survey, but about a minute per 25 km. The map and the report only need a
store: :func:`synthetic_passes` draws each segment's true IRI and each pass's value around it,
so that a store of 100,000 segments (10,000 km) can be built and its map measured. The true IRI
of a road is lognormal around 1.8 m/km (most roads good or fair, some poor, as US federal
statistics put it), varies smoothly along the road, and rises by ``rise`` on a fraction
``worsened`` of the segments in each later period; a pass reads it times (1 + its car's bias)
times (1 + a normal error of ``noise``) and states that error as its standard deviation.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from roadss.core.validation import check_positive
from roadss.network.referencing import segments as cut_segments

__all__ = ["synthetic_passes"]

_MONTH = re.compile(r"\d{4}-\d{2}")  # a month's label, "2026-03": its drives get a start


def synthetic_passes(
    network,
    segment_length=100.0,
    periods=("2026-01", "2026-02"),
    passes: int = 3,
    n_vehicles: int = 3,
    random_state=None,
    *,
    noise: float = 0.05,
    bias: float = 0.02,
    worsened: float = 0.1,
    rise: float = 0.4,
):
    """Drives and passes over every segment of a network, with the true IRI of each.

    Parameters
    ----------
    network : RoadNetwork
        The roads; each two-way road is driven in both directions, a one-way road along its
        line.
    segment_length : float or str
        The segment length (as :func:`~roadss.network.referencing.segments` takes it).
    periods : sequence of str
        The periods' labels (``"2026-01"``): one set of passes each.
    passes : int
        Passes of every segment and direction per period, each by its own drive.
    n_vehicles : int
        Cars: drive ``j`` of a period is by car ``j mod n_vehicles``.
    random_state : int, numpy.random.Generator or None
        Randomness.
    noise : float
        Each pass's relative error (standard deviation), > 0.
    bias : float
        Standard deviation of the cars' relative biases.
    worsened : float
        Fraction of segments whose IRI rises by ``rise`` (relative) in each later period.
    rise : float
        The relative rise of a segment that got worse.

    Returns
    -------
    drives : pandas.DataFrame
        One row per drive: ``drive``, ``vehicle``, ``file``, ``sha256`` (made up, unique),
        ``start`` (for a month's label, the 10th of that month, as ``period_of`` reads the label
        back; None for a quarter's or a year's, whose passes carry their period) and
        ``km``.
    passes : pandas.DataFrame
        One row per drive, segment and direction: ``drive``, ``road_id``, ``segment``,
        ``direction``, ``iri_left``, ``iri_right``, ``mri`` and ``sd`` [m/km], ``period``, and
        ``true_mri`` [m/km] (the answer).
    """
    check_positive("noise", noise)
    if int(passes) < 1 or int(n_vehicles) < 1:
        raise ValueError(f"passes and n_vehicles must be >= 1; got {passes}, {n_vehicles}")
    if not len(periods):
        raise ValueError("periods must name at least one period")
    rng = np.random.default_rng(random_state)
    table = cut_segments(network, segment_length)
    oneway = np.asarray(network.oneway, dtype=bool)[table["road"].to_numpy()]
    both = table[~oneway]
    keys = pd.concat(
        [table.assign(direction=1), both.assign(direction=-1)], ignore_index=True
    ).drop(columns="geometry")
    n = len(keys)
    level = np.exp(rng.normal(np.log(1.8), 0.35, len(network.road_ids)))
    road = keys["road"].to_numpy()
    phase = rng.uniform(0, 2 * np.pi, len(network.road_ids))[road]
    along = 1 + 0.15 * np.sin(keys["start"].to_numpy() / 700.0 + phase)
    true = level[road] * along * np.exp(rng.normal(0, 0.1, n))
    cars = rng.normal(0, bias, int(n_vehicles))
    drives, frames = [], []
    for k, period in enumerate(periods):
        if k:
            true = true * np.where(rng.random(n) < worsened, 1 + rise, 1.0)
        for j in range(int(passes)):
            drive = f"p{k:02d}d{j:03d}"
            car = j % int(n_vehicles)
            error = 1 + noise * rng.standard_normal((n, 2))
            left, right = ((true * (1 + cars[car]))[:, None] * error).T
            frames.append(
                pd.DataFrame(
                    {
                        "drive": drive,
                        "road_id": keys["road_id"].to_numpy(),
                        "segment": keys["segment"].to_numpy(),
                        "direction": keys["direction"].to_numpy(),
                        "iri_left": left,
                        "iri_right": right,
                        "mri": (left + right) / 2,
                        "sd": noise / np.sqrt(2) * true,
                        "period": period,
                        "true_mri": true,
                    }
                )
            )
            drives.append(
                {
                    "drive": drive,
                    "vehicle": f"car{car}",
                    "file": f"{drive}.csv",
                    "sha256": f"{k:032x}{j:032x}",
                    "start": f"{period}-10T08:00:00" if _MONTH.fullmatch(period) else None,
                    "km": float((keys["end"] - keys["start"]).sum() / 1000.0),
                }
            )
    return pd.DataFrame(drives), pd.concat(frames, ignore_index=True)
