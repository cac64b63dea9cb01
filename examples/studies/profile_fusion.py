"""Profile fusion against the known road: N passes of a lane fused vs its single passes.

A fleet is simulated (:func:`roadss.network.fleet.simulate_fleet`: 5 cars within +-25 % of the
paper's, some bilinear, some loaded, 1 Hz GPS at 3 m, 20 dB, one period), surveyed as
``roadss map fuse`` does (each drive map-matched and estimated, its pass profiles kept), and
every lane's passes are held against the lane's true profile and the true chainage of each
sample (the fleet's ``routes/``):

- per lane, the 100 m interval covered whole by the most passes; for N = 1, 2, 5, 10, 20,
  ``SUBSETS`` random subsets of N of those passes are fused (:func:`fuse_passes`, and with
  ``align=False``: averaged as the GPS places them), and each single pass of the subset is
  scored as well;
- scores on the interval, per track: the band (1-50 m) MAC and rms error against the true
  profile where the profile's own chainage puts it (``placed``) and after aligning it to the
  truth by the same correlation (``shape``: what the profile is, wherever it is; a fused
  profile over the points all its passes cover, its ends drifting where few remain); the IRI of
  the interval (the golden car run from the interval's start, the truth's alike) against the
  truth's, and the fused profile's also corrected for its passes' noise and gain
  (:meth:`~roadss.network.fusion.FusedProfile.corrected_iri`: ``iri_corrected_error``);
- the alignment: each pass's chainage error left after the fusion's shift model, and the
  GPS's own (the matched chainage less the true one), rms over the interval;
- ``true``: the band MAC and rms error with each profile placed by its known chainage error (a
  single pass by its GPS error, the fused profile by its passes' weighted error left after
  their shifts), over the points that all the fused passes cover: what the profile is, with
  neither the passes' ends nor an alignment to the truth in the score.

    python examples/studies/profile_fusion.py [drives] [workers] [work] [out]

``work`` keeps the fleet and the survey's pass profiles (``survey.pkl``) and reuses them.
"""

import json
import pickle
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np
import pandas as pd

from roadss.core.files import write_text
from roadss.core.metrics import band_limit, mac
from roadss.network.fleet import simulate_fleet, synthetic_network
from roadss.network.fusion import PassProfile, align_passes, fuse_passes
from roadss.network.referencing import segments
from roadss.road import interval_iri, read_profile
from roadss.workflows.survey import read_manifest, survey

COUNTS = (1, 2, 5, 10, 20)
SUBSETS = 2
MIN_CANDIDATES = 5  # lanes with fewer passes over their interval are left out
INTERVAL = 100.0  # [m]
BAND = (1.0, 50.0)
SEED = 7


def _fleet_and_profiles(work, drives, workers):
    """The simulated fleet's folder and every drive's pass profiles (cached in ``work``)."""
    network = synthetic_network(3.0, SEED)
    folder = work / "fleet"
    if not (folder / "manifest.csv").exists():
        simulate_fleet(
            folder,
            network=network,
            n_vehicles=5,
            n_drives=drives,
            n_periods=1,
            random_state=SEED,
            route_km=(2.0, 4.0),
        )
    cache = work / "survey.pkl"
    if cache.exists():
        with open(cache, "rb") as handle:
            return folder, network, pickle.load(handle)[2]
    manifest = read_manifest(folder / "manifest.csv")
    result = survey(
        manifest, network, segments(network, 100.0), None, workers=workers, keep_profiles=True
    )
    with open(cache, "wb") as handle:
        pickle.dump(result, handle)
    return folder, network, result[2]


def _truth_profiles(folder, network):
    """``{(road_id, direction): (chainage, (2, n) tracks)}`` of the one period."""
    (period,) = [p.name for p in (folder / "profiles").iterdir()]
    out = {}
    for k, road_id in enumerate(network.road_ids):
        profile = read_profile(folder / "profiles" / period / f"road_{k:04d}.erd")
        for direction, names in ((1, ("fwd_l", "fwd_r")), (-1, ("rev_l", "rev_r"))):
            if names[0] not in profile.names:  # a one-way road
                continue
            tracks = np.vstack([profile.track(n) for n in names])
            out[(road_id, direction)] = (profile.distance, tracks)
    return out


def _gps_error(folder, network, p):
    """The pass's chainage error at each grid point [m]: its chainage less the true one."""
    route = pd.read_csv(folder / "routes" / f"{p.drive}.csv")
    road = network.road_ids.index(p.road_id)
    on = (route["road"] == road) & (route["direction"] == p.direction)
    true = np.interp(p.time, route["time"][on], route["chainage"][on])
    return p.chainage - true


def _on(chainage, x, tracks):
    return np.vstack([np.interp(chainage, x, row) for row in tracks])


def _scores(chainage, tracks, truth, lo, hi, dx, direction, with_iri=True, correct=None):
    """Band MAC, band rms [m] and (``with_iri``) the interval's relative IRI error of a profile
    on ``lo..hi`` (chainage); with ``correct`` (the two tracks' IRI to the road's), also that
    of the corrected IRI."""
    x, z = truth
    true = _on(chainage, x, z)
    fs = 1.0 / dx
    a, b = band_limit(true, fs, 1.0, BAND), band_limit(tracks, fs, 1.0, BAND)
    inside = (chainage >= lo) & (chainage <= hi)
    per_track = mac(a[:, inside], b[:, inside])
    out = {
        "mac": float(np.mean(per_track)),
        "worst_track_mac": float(np.min(per_track)),
        "rms": float(np.sqrt(np.mean((a[:, inside] - b[:, inside]) ** 2))),
    }
    if not with_iri or chainage.min() > lo - 0.5 or chainage.max() < hi + 0.5:
        return out
    # the interval's IRI in the direction of travel, run from the interval's start
    order = slice(None, None, direction)
    run = (chainage >= lo - 0.5) & (chainage <= hi + 0.5)  # the 250 mm base beyond each end
    edges = [0.5, 0.5 + INTERVAL]
    own = np.array([interval_iri(row[run][order], dx, edges)[0] for row in tracks])
    road = np.array([interval_iri(ref[run][order], dx, edges)[0] for ref in true])
    iri = own / road - 1.0
    out["iri_error"] = float(np.mean(np.abs(iri)))  # over the two tracks
    out["iri_bias"] = float(np.mean(iri))
    if correct is not None:
        corrected = correct(own) / road - 1.0
        out["iri_corrected_error"] = float(np.mean(np.abs(corrected)))
        out["iri_corrected_bias"] = float(np.mean(corrected))
    return out


def _shape_scores(p_chainage, tracks, truth, lo, hi, dx, direction, road_id):
    """:func:`_scores` after aligning the profile to the truth (offset and stretch)."""
    x, z = truth
    grid_first = int(np.ceil(x[0] / dx))
    grid = np.arange(grid_first, int(np.floor(x[-1] / dx)) + 1) * dx
    ref = PassProfile(road_id, direction, grid_first, dx, _on(grid, x, z), grid)
    first = int(round(p_chainage[0] / dx))
    own = PassProfile(road_id, direction, first, dx, tracks, p_chainage)
    table = align_passes([ref, own])
    if not table["aligned"].all():
        return {"mac": np.nan, "worst_track_mac": np.nan, "rms": np.nan}
    # the profile's value at true chainage c is its own at c + e(c), e its error less the
    # truth's (the gauge splits the difference between the two)
    error = [np.interp(p_chainage, table["knots"].iat[k], table["shifts"].iat[k]) for k in (0, 1)]
    c = p_chainage - (error[1] - error[0])
    return _scores(c, tracks, truth, lo, hi, dx, direction, with_iri=False)


def _true_scores(fused, chosen, gps_error, truth, lo, hi, direction):
    """:func:`_scores` of the fused profile placed by its passes' weighted chainage error left
    after their shifts, over the points all its passes cover."""
    c = fused.chainage
    left = np.zeros(c.size)
    for p, (_, t) in zip(chosen, fused.alignment.iterrows()):
        if t["used"]:
            error = gps_error[id(p)] - np.interp(p.chainage, t["knots"], t["shifts"])
            left += t["weight"] * np.interp(c, p.chainage, error, left=np.nan, right=np.nan)
    ok = np.isfinite(left) & np.all(np.isfinite(fused.tracks), axis=0)
    ok &= fused.n_passes == int(fused.alignment["used"].sum())
    return _scores(c[ok] - left[ok], fused.tracks[:, ok], truth, lo, hi, fused.dx, direction, False)


def main(drives=40, workers=2, work=None, out="docs/network_survey"):
    """Simulate, survey, fuse and score; write ``out``/fusion.json and ``out``/fusion.csv."""
    work = Path(work) if work else Path(tempfile.mkdtemp())
    work.mkdir(parents=True, exist_ok=True)
    folder, network, profiles = _fleet_and_profiles(work, drives, workers)
    truths = _truth_profiles(folder, network)
    lanes = defaultdict(list)
    for p in profiles:
        lanes[(p.road_id, p.direction)].append(p)
    rng = np.random.default_rng(SEED)
    rows, alignment = [], []
    for key in sorted(lanes):
        passes = lanes[key]
        truth = truths[key]
        lo_c = np.array([p.first * p.dx for p in passes])
        hi_c = lo_c + np.array([p.length for p in passes])
        starts = np.arange(np.floor(lo_c.min()), hi_c.max() - INTERVAL, 10.0)
        if starts.size == 0:
            continue
        covering = [(lo_c <= a - 1.0) & (hi_c >= a + INTERVAL + 1.0) for a in starts]
        best = int(np.argmax([c.sum() for c in covering]))
        lo, hi = starts[best], starts[best] + INTERVAL
        candidates = [p for p, ok in zip(passes, covering[best]) if ok]
        if len(candidates) < MIN_CANDIDATES:
            continue
        dx = candidates[0].dx
        gps_error = {id(p): _gps_error(folder, network, p) for p in candidates}
        single = {  # each pass scored once
            id(p): {
                "placed": _scores(p.chainage, p.tracks, truth, lo, hi, dx, key[1]),
                "shape": _shape_scores(p.chainage, p.tracks, truth, lo, hi, dx, key[1], key[0]),
                "true": _scores(
                    p.chainage - gps_error[id(p)], p.tracks, truth, lo, hi, dx, key[1], False
                ),
            }
            for p in candidates
        }
        for n in COUNTS:
            if n > len(candidates):
                continue
            for subset in range(SUBSETS if n < len(candidates) else 1):
                chosen = [candidates[k] for k in rng.choice(len(candidates), n, replace=False)]
                row = {"road_id": key[0], "direction": key[1], "passes": n, "subset": subset}
                singles = [single[id(p)] for p in chosen]
                for how, align in (("fused", True), ("gps_mean", False)):
                    fused = fuse_passes(chosen, align=align)
                    # its ends, where a few passes remain and the cars slow for a junction,
                    # drift at 20-50 m and would rule the shape's alignment (docs/network)
                    full = fused.n_passes == int(fused.alignment["used"].sum())
                    correct = fused.corrected_iri if fused.iri_gain is not None else None
                    scores = {
                        "placed": _scores(
                            fused.chainage, fused.tracks, truth, lo, hi, dx, key[1], True, correct
                        ),
                        "shape": _shape_scores(
                            fused.chainage[full],
                            fused.tracks[:, full],
                            truth,
                            lo,
                            hi,
                            dx,
                            *key[::-1],
                        ),
                    }
                    for kind in ("placed", "shape"):
                        for metric, value in scores[kind].items():
                            row[f"{how}_{kind}_{metric}"] = value
                    if align:
                        table = fused.alignment
                        true = _true_scores(fused, chosen, gps_error, truth, lo, hi, key[1])
                        for metric in ("mac", "worst_track_mac", "rms"):
                            row[f"fused_true_{metric}"] = true[metric]
                        grid = np.arange(lo, hi, 0.5)
                        residual = {}  # each used pass's error left, on the interval
                        for k, (p, (_, t)) in enumerate(zip(chosen, table.iterrows())):
                            gps = _gps_error(folder, network, p)
                            left = gps - np.interp(p.chainage, t["knots"], t["shifts"])
                            if t["used"]:
                                residual[k] = np.interp(grid, p.chainage, left)
                        common = np.mean(list(residual.values()), axis=0)
                        for k, (p, (_, t)) in enumerate(zip(chosen, table.iterrows())):
                            gps = _gps_error(folder, network, p)
                            inside = (p.chainage >= lo) & (p.chainage <= hi)
                            left = gps - np.interp(p.chainage, t["knots"], t["shifts"])
                            own = residual[k] - common if k in residual else np.nan
                            alignment.append(
                                {
                                    "road_id": key[0],
                                    "direction": key[1],
                                    "passes": n,
                                    "subset": subset,
                                    "drive": p.drive,
                                    "gps_rms": float(np.sqrt(np.mean(gps[inside] ** 2))),
                                    "fused_rms": float(np.sqrt(np.mean(left[inside] ** 2))),
                                    # the pass's own misplacement, less what all passes share
                                    "relative_rms": float(np.sqrt(np.mean(own**2))),
                                    "common_rms": float(np.sqrt(np.mean(common**2))),
                                    "used": bool(t["used"]),
                                }
                            )
                for kind, metrics in (
                    ("placed", ("mac", "rms", "iri_error", "iri_bias")),
                    ("shape", ("mac", "worst_track_mac", "rms")),
                    ("true", ("mac", "worst_track_mac", "rms")),
                ):
                    for metric in metrics:
                        values = np.array([s[kind][metric] for s in singles])
                        if metric == "iri_bias":  # the best: the smallest bias either way
                            best = values[np.nanargmin(np.abs(values))]
                        else:
                            best = (
                                np.nanmax(values) if metric.endswith("mac") else np.nanmin(values)
                            )
                        row[f"best_{kind}_{metric}"] = float(best)
                        row[f"median_{kind}_{metric}"] = float(np.nanmedian(values))
                rows.append(row)
        print(key, len(candidates), "passes over", f"{lo:.0f}-{hi:.0f} m", flush=True)
    table = pd.DataFrame(rows)
    shifts = pd.DataFrame(alignment)
    summary = {"fleet": {"km": 3.0, "vehicles": 5, "drives": drives, "seed": SEED}, "by_passes": []}
    for n, group in table.groupby("passes"):
        lanes_scored = group[["road_id", "direction"]].drop_duplicates().shape[0]
        entry = {"passes": int(n), "lanes": int(lanes_scored), "cases": int(len(group))}
        for column in table.columns[4:]:
            entry[column] = float(np.nanmedian(group[column]))
        # chainage errors: the median over passes of each pass's rms over the interval (a few
        # passes matched on the wrong stretch would rule an rms over all)
        moved = shifts[shifts["passes"] == n]
        used = moved[moved["used"]]
        entry["used_fraction"] = float(moved["used"].mean())
        entry["gps_chainage_rms"] = float(np.median(moved["gps_rms"]))
        entry["fused_chainage_rms"] = float(np.median(used["fused_rms"]))
        entry["relative_chainage_rms"] = float(np.median(used["relative_rms"]))
        entry["common_chainage_rms"] = float(np.median(used["common_rms"]))
        entry["shape_failed"] = float(group["fused_shape_mac"].isna().mean())
        summary["by_passes"].append(entry)
    out = Path(out)
    write_text(out / "fusion.json", json.dumps(summary, indent=2) + "\n")
    table.to_csv(out / "fusion.csv", index=False, float_format="%.5g")
    print(json.dumps(summary["by_passes"], indent=1))
    return summary


if __name__ == "__main__":
    args = sys.argv[1:]
    casts = (int, int, str, str)
    main(*(cast(a) for cast, a in zip(casts, args)))
