"""What limits the fused profile at 10 passes: the weights, the score, or an error the passes share.

On the fleet of ``profile_fusion.py`` (the same work folder: its fleet and its survey's pass
profiles), per lane the 100 m interval covered whole by the most passes, and ``DRAWS`` random
subsets of 5 and of 10 of its passes:

- ``weights``: the fused profile's worse track's shape MAC (the study's score) with the default
  band weights, with one weight per pass, and with each pass weighted per band by the inverse of
  its *true* error there (the pass placed by its known chainage error; what no survey knows),
  and the two others against the band weights draw by draw (the same subsets);
- ``long waves``: the same with the fused profile's waves longer than 60 m and 100 m replaced by
  the truth's (does the road's long-wave content, which no car measures, leak into the score
  through its band filter?);
- ``alignment``: the score's alignment to the truth as a shift curve with knots 10 m apart (the
  study's), 30 m apart, and one shift per lane;
- ``correlation``: per lane, each pair of passes' errors against the truth (each pass placed by
  its known chainage error, band-passed to 1-50 m as the score is, cut into the bands of
  ``EDGES``) correlated band by band, for two cars and for one car twice, and the same with one
  of the two shifted by half the lane (what the correlation is where the errors do not share a
  place); each pass's error correlated with the true road and with its slope. They are read
  ``AWAY`` from the ends of the grid they are filtered on: near its ends a band filter starts
  up on the error's longer waves, which the passes share;
- ``shared by distance``: in the longest band, how much of the errors the passes share by
  distance from the nearer lane end, on two grids (the lane less 10 m and less 50 m at each
  end): where the share follows the grid's end and not the lane's, it is the filter's;
- ``constant speed``: the same band-by-band correlation between three noise draws of one drive
  of the paper's car at a constant 5, 8 and 15 m/s on an ISO road (no junction, no stop).

Writes ``out``/fusion_floor.json.

    python examples/studies/fusion_floor.py work [out]
"""

import dataclasses
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import profile_fusion as study

from roadss.core.files import write_text
from roadss.core.metrics import band_limit
from roadss.core.registry import WEIGHT_BANDS
from roadss.network import fusion
from roadss.network.fusion import align_passes, fuse_passes
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

DRAWS = 6
COUNTS = (5, 10)
EDGES = (1.0, 2.0, 4.0, 8.0, 16.0, 25.0)  # the correlation's bands [m]
BANDS = ("<1", "1-2", "2-4", "4-8", "8-16", "16-25", ">25")
CONSTANT_SPEEDS = (5.0, 8.0, 15.0)  # [m/s]
END_BINS = np.arange(0.0, 120.0, 10.0)  # distance from the nearer lane end [m], bins' starts
MARGIN = 10.0  # [m] the correlations' grid: the lane less this at each end
AWAY = 60.0  # [m] and from the grid's ends, where the score's band filter (to 50 m) reaches
GRID_MARGINS = (10.0, 50.0)  # [m] the grids on which the sharing is read by distance
SEED = 11


def _true_placement(folder, network, p):
    """The pass's chainage less its known error at each grid point [m]."""
    return p.chainage - study._gps_error(folder, network, p)


def _truth_weights(folder, network, truth, passes, edges):
    """Each pass's inverse true error variance per band of ``edges``, ``{id(p): (n_bands,)}``."""
    x, z = truth
    weights = {}
    for p in passes:
        error = p.tracks - study._on(_true_placement(folder, network, p), x, z)
        error = error - error.mean(axis=1, keepdims=True)
        weights[id(p)] = 1.0 / np.mean(fusion._split(error, p.dx, edges) ** 2, axis=(1, 2))
    return weights


def _fused_with_weights(chosen, known):
    """:func:`fuse_passes` with each pass's band weights given (``known``: by pass id) as its
    own sigma per band."""
    return fuse_passes([dataclasses.replace(p, sigma=known[id(p)] ** -0.5) for p in chosen])


def _shape(chainage, tracks, truth, lo, hi, dx, key, **alignment):
    """The worse track's shape MAC, the profile aligned to the truth by ``align_passes``
    (``alignment``: its options; the study's ``_shape_scores`` with the defaults)."""
    x, z = truth
    first = int(np.ceil(x[0] / dx))
    grid = np.arange(first, int(np.floor(x[-1] / dx)) + 1) * dx
    ref = fusion.PassProfile(key[0], key[1], first, dx, study._on(grid, x, z), grid)
    own = fusion.PassProfile(key[0], key[1], int(round(chainage[0] / dx)), dx, tracks, chainage)
    table = align_passes([ref, own], **alignment)
    if not table["aligned"].all():
        return np.nan
    error = [np.interp(chainage, table["knots"].iat[k], table["shifts"].iat[k]) for k in (0, 1)]
    c = chainage - (error[1] - error[0])
    return study._scores(c, tracks, truth, lo, hi, dx, key[1], with_iri=False)["worst_track_mac"]


def _lane_errors(folder, network, truth, passes, margin):
    """The passes covering the lane less ``margin`` [m] at each end: their errors against the
    truth (each placed by its known chainage error) band-passed to the score's band on that
    grid and cut into the bands of ``EDGES``, (bands, tracks, n) each; their cars; the grid;
    and the truth's bands."""
    x, z = truth
    dx = passes[0].dx
    lo, hi = max(x[0], 0.0) + margin, x[-1] - margin
    grid = np.arange(lo, hi, dx)
    fs = 1.0 / dx  # the band filter in space: a "speed" of 1 m/s at 1/dx samples a second
    errors, cars = [], []
    for p in passes:
        c = _true_placement(folder, network, p)
        if c.min() > lo or c.max() < hi:
            continue
        error = band_limit(
            study._on(grid, c, p.tracks) - study._on(grid, x, z), fs, 1.0, study.BAND
        )
        errors.append(fusion._split(error, dx, EDGES))
        cars.append(p.vehicle)
    true = fusion._split(band_limit(study._on(grid, x, z), fs, 1.0, study.BAND), dx, EDGES)
    return errors, cars, grid, true


def _correlations(folder, network, truth, passes, out):
    """Each pair of passes' band-passed errors correlated band by band, into ``out``, where the
    band filter's ends do not reach: on the lane less ``MARGIN`` at each end, ``AWAY`` in from
    the grid's ends."""
    errors, cars, grid, true = _lane_errors(folder, network, truth, passes, MARGIN)
    inner = slice(int(AWAY / passes[0].dx), -int(AWAY / passes[0].dx))
    if grid[inner].size < 2:
        return
    errors = [e[:, :, inner] for e in errors]
    split_true = true[:, :, inner]
    slope = np.gradient(split_true, axis=-1)

    def rho(a, b):
        return float(np.sum(a * b) / np.sqrt(np.sum(a**2) * np.sum(b**2)))

    for b in range(len(BANDS)):
        for i, e in enumerate(errors):
            out["with the road"][b].append(rho(e[b], split_true[b]))
            out["with its slope"][b].append(rho(e[b], slope[b]))
            for j in range(i + 1, len(errors)):
                pair = "one car twice" if cars[i] == cars[j] else "two cars"
                out[pair][b].append(rho(e[b], errors[j][b]))
                moved = np.roll(errors[j][b], errors[j][b].shape[-1] // 2, axis=-1)
                out["shifted by half the lane"][b].append(rho(e[b], moved))


def _shared_by_distance(folder, network, truth, passes, margin, out):
    """The longest band's errors that the passes share (the sum over pairs of e_i e_j) and
    their own (the mean of e_i^2), by distance from the nearer lane end (``END_BINS``), on the
    grid of the lane less ``margin`` [m] at each end, into ``out["shared"]``, ``out["own"]``."""
    errors, _, grid, _ = _lane_errors(folder, network, truth, passes, margin)
    if len(errors) < 3:
        return
    x, _ = truth
    longest = np.stack([e[-1] for e in errors])  # (passes, tracks, n)
    total = longest.sum(axis=0)
    pairs = (total**2 - np.sum(longest**2, axis=0)) / 2
    n_pairs = len(errors) * (len(errors) - 1) / 2
    which = np.digitize(np.minimum(grid - x[0], x[-1] - grid), END_BINS) - 1
    for k in range(END_BINS.size):
        at = which == k
        out["shared"][k] += float(np.sum(pairs[:, at]) / n_pairs)
        out["own"][k] += float(np.sum(longest[:, :, at] ** 2) / len(errors))


def _paired(n, way, scores) -> dict:
    """``way`` against the band weights on the same draws of ``n`` passes."""
    ours = 1.0 - np.array(scores[(n, "weights", "band weights")])
    theirs = 1.0 - np.array(scores[(n, "weights", way)])
    difference = (theirs - ours)[np.isfinite(theirs - ours)]
    return {
        "passes": n,
        "way": way,
        "cases": int(difference.size),
        "mean_1_minus_mac_band_weights": float(np.nanmean(ours)),
        "mean_1_minus_mac": float(np.nanmean(theirs)),
        "mean_difference": float(difference.mean()),
        "standard_error": float(difference.std(ddof=1) / np.sqrt(difference.size)),
        "band_weights_better": float(np.mean(difference > 0)),
    }


def _constant_speed(seeds=(3, 4), noises=(11, 12, 13), speed=15.0, fs=200.0) -> list:
    """The same correlation for one car at a constant ``speed`` [m/s] on one ISO road, three
    noise draws (the paper's car told, class C, 120 s, 20 dB): per band, the mean over seeds
    and pairs."""
    car = vehicle_template("full")
    dx = speed / fs
    by_band = defaultdict(list)
    for seed in seeds:
        drive = simulate_drive(car, "C", seed, speed=speed, duration=120.0, fs=fs)
        errors = []
        for noise in noises:
            sensors = drive.sensors.with_noise(20.0, random_state=noise)
            roads = estimate_road(sensors, speed=speed, vehicle=car).roads[:2]
            error = band_limit(roads - drive.roads[:2], fs, speed, study.BAND)
            away = int(round((AWAY + 25.0) / dx))  # the band's filter and the record's ends
            errors.append(fusion._split(error, dx, EDGES)[:, :, away:-away])
        for b in range(len(BANDS)):
            for i in range(len(errors)):
                for j in range(i + 1, len(errors)):
                    a, c = errors[i][b], errors[j][b]
                    by_band[b].append(float(np.sum(a * c) / np.sqrt(np.sum(a**2) * np.sum(c**2))))
    return [float(np.mean(by_band[b])) for b in range(len(BANDS))]


def main(work, out="docs/network_survey"):
    """Score the fused profiles as the module says; write ``out``/fusion_floor.json."""
    folder, network, profiles = study._fleet_and_profiles(Path(work), 40, 1)
    truths = study._truth_profiles(folder, network)
    lanes = defaultdict(list)
    for p in profiles:
        lanes[(p.road_id, p.direction)].append(p)
    rng = np.random.default_rng(SEED)
    scores = defaultdict(list)
    margins = []  # each scored interval's distance from the nearer lane end [m]
    correlation = defaultdict(lambda: defaultdict(list))
    by_distance = {
        m: {"shared": np.zeros(END_BINS.size), "own": np.zeros(END_BINS.size)} for m in GRID_MARGINS
    }
    for key in sorted(lanes):
        passes, truth = lanes[key], truths[key]
        x, z = truth
        lo_c = np.array([p.first * p.dx for p in passes])
        hi_c = lo_c + np.array([p.length for p in passes])
        starts = np.arange(np.floor(lo_c.min()), hi_c.max() - study.INTERVAL, 10.0)
        if starts.size == 0:
            continue
        covering = [(lo_c <= a - 1.0) & (hi_c >= a + study.INTERVAL + 1.0) for a in starts]
        best = int(np.argmax([c.sum() for c in covering]))
        lo, hi = starts[best], starts[best] + study.INTERVAL
        candidates = [p for p, ok in zip(passes, covering[best]) if ok]
        if len(candidates) < study.MIN_CANDIDATES:
            continue
        margins.append(float(min(lo - x[0], x[-1] - hi)))
        _correlations(folder, network, truth, passes, correlation)
        for m in GRID_MARGINS:
            _shared_by_distance(folder, network, truth, passes, m, by_distance[m])
        known = _truth_weights(folder, network, truth, candidates, WEIGHT_BANDS)
        for n in COUNTS:
            if n > len(candidates):
                continue
            for _ in range(DRAWS):
                chosen = [candidates[k] for k in rng.choice(len(candidates), n, replace=False)]
                for way, fused in (
                    ("band weights", fuse_passes(chosen)),
                    ("one weight per pass", fuse_passes(chosen, weight_bands=())),
                    ("band weights from the true errors", _fused_with_weights(chosen, known)),
                ):
                    full = fused.n_passes == int(fused.alignment["used"].sum())
                    c, tracks = fused.chainage[full], fused.tracks[:, full]
                    dx = fused.dx
                    scores[(n, "weights", way)].append(_shape(c, tracks, truth, lo, hi, dx, key))
                    if way != "band weights":
                        continue
                    on = study._on(c, x, z)
                    for cut in (60.0, 100.0):
                        replaced = tracks - fusion._low(tracks, dx, cut) + fusion._low(on, dx, cut)
                        scores[(n, "long waves", f"over {cut:g} m the truth's")].append(
                            _shape(c, replaced, truth, lo, hi, dx, key)
                        )
                    for label, options in (
                        ("shift curve, knots 10 m apart", {}),
                        ("shift curve, knots 30 m apart", {"spacing": 30.0}),
                        ("one shift", {"spacing": None}),
                    ):
                        scores[(n, "alignment", label)].append(
                            _shape(c, tracks, truth, lo, hi, dx, key, **options)
                        )
        print(key, len(candidates), "passes", flush=True)
    summary = {
        "draws_per_lane": DRAWS,
        "seed": SEED,
        "worse_track_shape_mac": [
            {
                "passes": n,
                "test": test,
                "way": way,
                "cases": len(values),
                "median": float(np.nanmedian(values)),
            }
            for (n, test, way), values in sorted(scores.items())
        ],
        # the weights compared draw by draw (the same subsets): the mean difference of the worse
        # track's 1 - MAC from the band weights', its standard error, and the share of draws
        # where the band weights do better
        "paired_with_band_weights": [
            _paired(n, way, scores)
            for n in COUNTS
            for way in ("one weight per pass", "band weights from the true errors")
        ],
        "error_correlation_bands_m": list(BANDS),
        "error_correlation": {
            what: [float(np.mean(by_band[b])) for b in range(len(BANDS))]
            for what, by_band in correlation.items()
        },
        "error_correlation_constant_speed": {
            f"{v:g} m/s": _constant_speed(speed=v) for v in CONSTANT_SPEEDS
        },
        "interval_from_lane_end_m": {
            "lanes": len(margins),
            "median": float(np.median(margins)),
            "max": float(np.max(margins)),
        },
        # the longest band's errors shared between passes (the mean product of two passes'
        # over the mean square of one's) by distance from the nearer lane end, on grids of the
        # lane less 10 m and less 50 m at each end: a share that follows the grid's end, not
        # the lane's, is the band filter's start-up on the error's longer waves
        "longest_band_shared_by_distance_from_a_lane_end": {
            f"grid {m:g} m in": [
                {
                    "from_m": float(a),
                    "to_m": float(a + END_BINS[1] - END_BINS[0]),
                    "shared_over_own": float(shared / own),
                }
                for a, shared, own in zip(END_BINS, where["shared"], where["own"])
                if own > 0
            ]
            for m, where in by_distance.items()
        },
    }
    write_text(Path(out) / "fusion_floor.json", json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    main(*sys.argv[1:])
