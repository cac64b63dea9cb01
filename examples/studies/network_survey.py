"""A fleet survey against its known answer: per-segment IRI, intervals, changes, cars, speed.

A fleet is simulated (:func:`roadss.network.fleet.simulate_fleet`: a synthetic network, cars
within +-25 % of the paper's, some bilinear, some loaded, drives with 1 Hz GPS at 3 m, 20 dB),
surveyed as ``roadss map build`` does (each drive map-matched, its road estimated with its own
vehicle file, its segments' IRI), stored, and held against the truth:

- per segment, direction and period with at least ``MIN_PASSES`` passes: the median and 95th
  percentile of |MRI / true MRI - 1|, and the share of segments whose 95 % interval holds the
  true MRI, by number of passes, from the passes' scatter alone and with the error they share
  (``roadss map build``'s ``--systematic``), and the shared error that 95 % of the segments'
  intervals need (``shared_error_q95``, whence the default ``--systematic``);
- the segments whose true MRI rose by 20 % or more between the periods: the share found
  (``worse``), and the share of the others called worse;
- each car's bias and flag; and, given a car's id, the same fleet surveyed again with that car's
  springs told 40 % softer than they are: whether it is flagged, and how far the consensus of
  each segment moved;
- the time: km of drive per core-minute, end to end.

    python examples/studies/network_survey.py [km] [vehicles] [drives] [periods] [workers] [out]
        [vehicle told wrongly]
"""

import dataclasses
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
from roadss.vehicle.characteristics import Linear
from roadss.vehicle.files import read_vehicle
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


def shared_error(seg, share=0.95) -> float:
    """The relative shared error that makes ``share`` of the segments with ``MIN_PASSES``
    passes or more hold their true MRI: per segment, the shared error its interval from the
    passes' scatter alone needs (0 where it holds the truth already), and their ``share``
    quantile. Matched at the quantile and not the rms: the segments' errors have heavier tails
    than a normal's, and an interval as wide as 1.96 times their rms holds more than 95 %."""
    many = seg[seg["mri_passes"] >= MIN_PASSES]
    half = (many["mri_high"] - many["mri_low"]) / 2
    excess = np.maximum(0.0, (many["mri"] - many["mri_true"]) ** 2 - half**2)
    return float(np.quantile(np.sqrt(excess) / (Z95 * many["mri"]), share))


def survey_store(folder, name, fleet, manifest, table, workers):
    """``roadss map build``'s survey of ``manifest`` into ``folder``/``name``: the drives' table,
    their passes, the store read back and the wall seconds."""
    start = time.perf_counter()
    drive_table, passes = survey(manifest, fleet.network, table, "month", workers=workers)
    got = stored(folder / name, fleet, drive_table, passes)
    return drive_table, passes, got, time.perf_counter() - start


def stored(store, fleet, drive_table, passes):
    """A new store at ``store`` of these drives and passes, read back."""
    create_store(store, fleet.network, 100.0, "month")
    add_passes(store, drive_table, passes)
    return read_store(store)


def compared(got, reference) -> pd.DataFrame:
    """The segments with ``MIN_PASSES`` passes in both stores, both stores' columns (the
    reference's suffixed ``_ref``), with ``change``, |MRI / reference MRI - 1|, and ``beyond``,
    whether the MRI lies outside the reference's 95 % interval."""
    both = got.segments.merge(reference.segments, on=KEY, suffixes=("", "_ref"))
    both = both[(both["mri_passes"] >= MIN_PASSES) & (both["mri_passes_ref"] >= MIN_PASSES)]
    low, high = both["mri_low_ref"], both["mri_high_ref"]
    return both.assign(
        change=np.abs(both["mri"] / both["mri_ref"] - 1),
        beyond=(both["mri"] < low) | (both["mri"] > high),
    )


def mistold(folder, fleet, manifest, table, right, workers, vehicle, factor=1.4):
    """The fleet surveyed again with ``vehicle``'s file telling springs ``factor`` times softer
    than the car's: whether the store flags the car, its bias, and how far the consensus of each
    segment with ``MIN_PASSES`` passes in both surveys moved from the ``right`` survey's (its
    drives' table, passes and store). A flagged car's passes are left out of the consensus, so
    the move is split: against the right survey less that car's drives (what the wrong car's
    own passes still do), and that survey against the whole right one (what losing its passes
    does, within the segments' intervals or not)."""
    rows = manifest["vehicle"] == vehicle
    if not rows.any():
        raise ValueError(f"mistold: no drive of vehicle {vehicle!r} in the manifest")
    car = read_vehicle(manifest.loc[rows, "vehicle_file"].iloc[0])
    values = dict(car.values)
    for key in ("ks_front", "ks_rear"):
        values[key] = Linear(values[key].rate / factor)
    wrong = dataclasses.replace(car, values=values).write(folder / "mistold.toml")
    manifest = manifest.assign(vehicle_file=manifest["vehicle_file"].where(~rows, str(wrong)))
    _, _, got, _ = survey_store(folder, "mistold.gpkg", fleet, manifest, table, workers)
    cars = got.vehicles.set_index("vehicle")
    right_drives, right_passes, right = right
    others = stored(
        folder / "without.gpkg",
        fleet,
        right_drives[right_drives["vehicle"] != vehicle],
        right_passes[right_passes["vehicle"] != vehicle],
    )
    moved, own, lost = compared(got, right), compared(got, others), compared(others, right)
    return {
        "vehicle": vehicle,
        "springs_factor": factor,
        "flagged": bool(cars.loc[vehicle, "mri_flagged"]),
        "bias": float(cars.loc[vehicle, "mri_bias"]),
        "others_flagged": int(cars.drop(index=vehicle)["mri_flagged"].sum()),
        "segments_compared": int(len(moved)),
        "consensus_change_max": float(moved["change"].max()),
        "consensus_moved_over_1pct": int((moved["change"] > 0.01).sum()),
        "consensus_moved_beyond_interval": int(moved["beyond"].sum()),
        "own_passes_change_max": float(own["change"].max()),
        "own_passes_moved_over_1pct": int((own["change"] > 0.01).sum()),
        "losing_passes_change_max": float(lost["change"].max()),
        "losing_passes_moved_over_1pct": int((lost["change"] > 0.01).sum()),
    }


def main(km=5.0, vehicles=5, drives=60, periods=2, workers=2, out="docs/network_survey", wrong=""):
    """Simulate, survey and score a fleet; write ``out``/summary.json and ``out``/segments.csv.
    With ``wrong`` (a vehicle id), also survey it with that car's springs told 40 % softer
    than they are (:func:`mistold`)."""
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
    drive_table, passes, got, elapsed = survey_store(
        folder, "network.gpkg", fleet, manifest, table, workers
    )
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
        "drives_refused": int(drive_table["refused"].notna().sum()),
        "median_abs_error": float(np.median(np.abs(many["error"]))),
        "p95_abs_error": float(np.quantile(np.abs(many["error"]), 0.95)),
        "mean_error": float(many["error"].mean()),
        "coverage_by_passes": coverage(seg, 0.0),
        "coverage_with_shared_error": coverage(seg, SYSTEMATIC),
        "shared_error_q95": shared_error(seg),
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
    if wrong:
        right = (drive_table, passes, got)
        summary["mistold"] = mistold(folder, fleet, manifest, table, right, workers, wrong)
    out = Path(out)
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=str) + "\n")
    seg.to_csv(out / "segments.csv", index=False)  # the table behind the summary
    print(json.dumps({k: v for k, v in summary.items() if k != "vehicles"}, indent=2))
    return summary


if __name__ == "__main__":
    args = sys.argv[1:]
    casts = (float, int, int, int, int, str, str)
    main(*(cast(a) for cast, a in zip(casts, args)))
