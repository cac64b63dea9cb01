"""A fleet survey against its known answer: per-segment IRI, intervals, changes, cars, speed.

A fleet is simulated (:func:`roadss.network.fleet.simulate_fleet`: a synthetic network, cars
within +-25 % of the paper's, some bilinear, some loaded, drives with 1 Hz GPS at 3 m, 20 dB),
surveyed as ``roadss map build`` does (each drive map-matched, its road estimated with its own
vehicle file, its segments' IRI), stored, and held against the truth:

- per segment, direction and period with at least ``MIN_PASSES`` passes: the median and 95th
  percentile of |MRI / true MRI - 1|, and the share of segments whose 95 % interval holds the
  true MRI, by number of passes, from the passes' scatter alone and with the error they share
  (``roadss map build``'s ``--systematic``);
- the segments whose true MRI rose by 20 % or more between the periods: the share found
  (``worse``), and the share of the others called worse;
- each car's bias and flag;
- the time: km of drive per core-minute, end to end.

    python examples/studies/network_survey.py [km] [vehicles] [drives] [periods] [workers] [out]
"""

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from roadss.cli.map import SYSTEMATIC
from roadss.core.files import write_text
from roadss.network.fleet import simulate_fleet
from roadss.network.referencing import segments
from roadss.network.store import add_passes, create_store, read_store
from roadss.workflows.survey import read_manifest, survey

KEY = ["road_id", "segment", "direction", "period"]
MIN_PASSES = 5
Z95 = stats.norm.ppf(0.975)


def coverage(seg, systematic) -> dict:
    """The share of segments whose 95 % interval, the error their passes share (``systematic``,
    relative) added in quadrature as ``roadss map build`` does, holds the true MRI, by passes."""
    half = np.hypot((seg["mri_high"] - seg["mri_low"]) / 2, Z95 * systematic * seg["mri"])
    held = np.abs(seg["mri"] - seg["mri_true"]) <= half
    return {
        f"{lo}-{hi}": float(held[(seg.mri_passes >= lo) & (seg.mri_passes <= hi)].mean())
        for lo, hi in ((2, 4), (5, 9), (10, 1000))
        if ((seg.mri_passes >= lo) & (seg.mri_passes <= hi)).any()
    }


def main(km=5.0, vehicles=5, drives=60, periods=2, workers=2, out="docs/network_survey"):
    """Simulate, survey and score a fleet; write ``out``/summary.json and ``out``/segments.csv."""
    folder = Path(tempfile.mkdtemp())
    fleet = simulate_fleet(
        folder / "fleet",
        km=km,
        n_vehicles=vehicles,
        n_drives=drives,
        n_periods=periods,
        random_state=11,
        snr_db=20.0,
    )
    manifest = read_manifest(folder / "fleet" / "manifest.csv")
    table = segments(fleet.network, 100.0)
    start = time.perf_counter()
    drive_table, passes = survey(manifest, fleet.network, table, "month", workers=workers)
    store = folder / "network.gpkg"
    create_store(store, fleet.network, 100.0, "month")
    add_passes(store, drive_table, passes)
    elapsed = time.perf_counter() - start
    got = read_store(store)
    truth = pd.DataFrame(fleet.truth.drop(columns="geometry"))
    seg = pd.DataFrame(got.segments.drop(columns="geometry")).merge(
        truth[KEY + ["mri"]], on=KEY, suffixes=("", "_true")
    )
    seg["error"] = seg["mri"] / seg["mri_true"] - 1
    seg["covered"] = (seg["mri_low"] <= seg["mri_true"]) & (seg["mri_true"] <= seg["mri_high"])
    many = seg[seg["mri_passes"] >= MIN_PASSES]
    changes = pd.DataFrame(got.changes.drop(columns="geometry"))
    wide = truth.pivot_table(index=KEY[:3], columns="period", values="mri")
    summary = {
        "fleet": {"km": km, "vehicles": vehicles, "drives": drives, "periods": periods},
        "segments_scored": int(len(many)),
        "median_abs_error": float(np.median(np.abs(many["error"]))),
        "p95_abs_error": float(np.quantile(np.abs(many["error"]), 0.95)),
        "mean_error": float(many["error"].mean()),
        "coverage_by_passes": coverage(seg, 0.0),
        "coverage_with_shared_error": coverage(seg, SYSTEMATIC),
        "vehicles": got.vehicles.to_dict(orient="records"),
        "km_per_core_minute": float(drive_table["km"].sum() / (elapsed * workers / 60)),
        "elapsed_s": round(elapsed, 1),
        "workers": workers,
    }
    if periods > 1 and len(changes):
        first, second = sorted(wide.columns)[:2]
        rose = (wide[second] / wide[first] - 1 >= 0.2).rename("rose").reset_index()
        scored = changes.merge(rose, on=KEY[:3])
        summary["worse_recall"] = float(scored.loc[scored.rose, "mri_worse"].mean())
        summary["worse_false_alarms"] = float(scored.loc[~scored.rose, "mri_worse"].mean())
        summary["changes_scored"] = int(len(scored))
    out = Path(out)
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=str) + "\n")
    seg.to_csv(out / "segments.csv", index=False)  # the table behind the summary
    print(json.dumps({k: v for k, v in summary.items() if k != "vehicles"}, indent=2))
    return summary


if __name__ == "__main__":
    args = sys.argv[1:]
    casts = (float, int, int, int, int, str)
    main(*(cast(a) for cast, a in zip(casts, args)))
