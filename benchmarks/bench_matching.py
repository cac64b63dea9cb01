"""Map matching speed and accuracy: 100,000 GPS fixes over a synthetic grid network.

The network is the tests' grid (tests/test_matching.py): 11 x 11 junctions 100 m apart, 220
roads, 22 km, every third road bent, every seventh one-way. One simulated drive of 100,000 fixes
at 1 Hz (8-16 m/s, 3 m GPS noise per axis) along a random legal route is matched, timed best of
3 on one core after a warm-up (the compiled Viterbi loop). Prints one JSON line:
``match_points_per_s`` (target >= 25,000), ``right_fraction`` (fixes on the true road and
direction, or within the GPS error of their true point at a junction; target >= 0.995),
``exact_fraction`` (on the true road and direction), ``chainage_rms_m`` (target <= 2 m).
"""

import json
import sys
from pathlib import Path

import numpy as np
from timing import best_of

from roadss.core.threads import one_blas_thread
from roadss.network.matching import MapMatcher

# the simulated drives and their scoring are the tests' own, so both measure the same thing
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_matching import drive, grid_network, random_route, trace_scores  # noqa: E402

N_FIXES = 100_000


def main():
    one_blas_thread()
    network = grid_network()
    rng = np.random.default_rng(2026)
    route = random_route(network, int(N_FIXES * 16.0 / 100.0), rng)
    t, x, y, road, direction, chain = (a[:N_FIXES] for a in drive(network, route, rng))
    matcher = MapMatcher(network, gps_sigma=3.0)
    matcher.match(t[:100], x[:100], y[:100])  # compiles (or loads) the Viterbi loop
    seconds, trace = best_of(lambda: matcher.match(t, x, y), repeat=3)
    right, rms, exact = trace_scores(network, trace, road, direction, chain)
    print(
        json.dumps(
            {
                "fixes": int(t.size),
                "roads": len(network.road_ids),
                "network_km": round(float(network.lengths.sum()) / 1000.0, 1),
                "match_s": round(seconds, 3),
                "match_points_per_s": round(t.size / seconds),
                "right_fraction": round(float(right), 4),
                "exact_fraction": round(float(exact), 4),
                "chainage_rms_m": round(rms, 3),
                "runs": trace.n_runs,
                "off_network": trace.n_off_network,
            }
        )
    )


if __name__ == "__main__":
    main()
