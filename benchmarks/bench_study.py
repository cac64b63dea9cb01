"""Study runner scaling: wall time per scenario against record length, and the 2-worker speed-up.

Prints one JSON line: seconds per scenario for 1e4, 1e5 and 1e6 samples (quarter-car ICA and
full-car RTS on one full-car drive each), the log-log slope of time against length (1 = linear),
and the speed-up of 2 workers over 1 on 8 scenarios of 1e5 samples (target >= 1.7 on 2 cores),
against one worker as it runs by default (its linear algebra may use both cores) and against one
worker limited to one BLAS thread (the workers of a pool each get one).
"""

import json
import tempfile
import time

import numpy as np

from roadss.study import StudyConfig, run_scenario, run_study, scenarios


def main():
    fs = 200.0
    lengths = [10_000, 100_000, 1_000_000]
    run_scenario(scenarios(StudyConfig(road_classes=("C",), duration=5.0, settle=1.0, models=("quarter", "full"),
                                       methods=("ica", "rts")))[0])  # warm-up: imports, caches
    per_scenario = []
    for n in lengths:
        cfg = StudyConfig(road_classes=("C",), duration=n / fs, fs=fs, settle=2.0, models=("quarter", "full"),
                          methods=("ica", "rts"))
        (scenario,) = scenarios(cfg)
        t0 = time.perf_counter()
        row = run_scenario(scenario)
        per_scenario.append(time.perf_counter() - t0)
        assert not row["error"], row["error"]
    slope = float(np.polyfit(np.log10(lengths), np.log10(per_scenario), 1)[0])

    cfg = StudyConfig(road_classes=("A", "C", "E", "G"), seeds=2, duration=100_000 / fs, fs=fs, settle=2.0,
                      models=("quarter", "full"), methods=("ica", "rts"))
    from threadpoolctl import threadpool_limits

    walls = {}
    for label, workers, blas in (("1", 1, None), ("1_single_thread", 1, 1), ("2", 2, None)):
        with tempfile.TemporaryDirectory() as out, threadpool_limits(blas):
            t0 = time.perf_counter()
            run_study(cfg, out, workers=workers, progress=False)
            walls[label] = time.perf_counter() - t0
    print(json.dumps({"seconds_per_scenario": dict(zip(map(str, lengths), [round(s, 3) for s in per_scenario])),
                      "loglog_slope": round(slope, 3), "wall_1_worker_s": round(walls["1"], 2),
                      "wall_1_worker_1_blas_thread_s": round(walls["1_single_thread"], 2),
                      "wall_2_workers_s": round(walls["2"], 2), "speedup_2_workers": round(walls["1"] / walls["2"], 2),
                      "speedup_2_workers_vs_1_blas_thread": round(walls["1_single_thread"] / walls["2"], 2)}))


if __name__ == "__main__":
    main()
