"""Study runner scaling: wall time per scenario against record length, and the 2-worker speed-up.

Prints one JSON line: seconds per scenario for 1e4, 1e5 and 1e6 samples (quarter-car ICA and
full-car RTS on one full-car drive each), the log-log slope of time against length (1 = linear),
and the speed-up of 2 workers over 1 on 16 scenarios of 1e5 samples, process start-up included
(target >= 1.7 on 2 cores).
Both sides run with one BLAS thread per worker, as ``run_study`` does.
"""

import json
import tempfile
import time

import numpy as np

from roadss.core.threads import one_blas_thread
from roadss.workflows.study import StudyConfig, run_scenario, run_study, scenarios


def main():
    fs = 200.0
    lengths = [10_000, 100_000, 1_000_000]
    one_blas_thread()  # per-scenario timings with one BLAS thread, as the study runner uses
    run_scenario(
        scenarios(
            StudyConfig(
                road_classes=("C",),
                duration=5.0,
                settle=1.0,
                models=("quarter", "full"),
                methods=("ica", "rts"),
            )
        )[0]
    )  # warm-up: imports, caches
    per_scenario = []
    for n in lengths:
        cfg = StudyConfig(
            road_classes=("C",),
            duration=n / fs,
            fs=fs,
            settle=2.0,
            models=("quarter", "full"),
            methods=("ica", "rts"),
        )
        (scenario,) = scenarios(cfg)
        t0 = time.perf_counter()
        row = run_scenario(scenario)
        per_scenario.append(time.perf_counter() - t0)
        assert not row["error"], row["error"]
    slope = float(np.polyfit(np.log10(lengths), np.log10(per_scenario), 1)[0])

    cfg = StudyConfig(
        road_classes=("A", "C", "E", "G"),
        seeds=4,
        duration=100_000 / fs,
        fs=fs,
        settle=2.0,
        models=("quarter", "full"),
        methods=("ica", "rts"),
    )
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_study(cfg, out, workers=workers, progress=False)
            walls[workers] = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "seconds_per_scenario": dict(
                    zip(map(str, lengths), [round(s, 3) for s in per_scenario])
                ),
                "loglog_slope": round(slope, 3),
                "wall_1_worker_s": round(walls[1], 2),
                "wall_2_workers_s": round(walls[2], 2),
                "speedup_2_workers": round(walls[1] / walls[2], 2),
            }
        )
    )


if __name__ == "__main__":
    main()
