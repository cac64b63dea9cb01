"""Study runner scaling: wall time per scenario against record length, and the 2-worker speed-up.

Prints one JSON line: seconds per scenario for 1e4, 1e5 and 1e6 samples (quarter-car ICA and
full-car RTS on one full-car drive each), the log-log slope of time against length (1 = linear),
and the speed-up of 2 workers over 1 on 16 scenarios of 1e5 samples, process start-up included
(target >= 1.7 on 2 cores). Also the fixed costs that the speed-up pays:

- ``worker_start_s``: from asking a spawned process (as ``run_study`` spawns them) for a task to
  the task's start: the interpreter, the imports;
- ``worker_warmup_s``: its first scenario of 1e5 samples less its second (first calls: numba's
  cached loops, lazy imports);
- ``scenario_fixed_s``: a scenario of 2000 samples in a warm process, what a scenario costs
  whatever its length;
- ``pickled_bytes``: a scenario and its result row as they travel to and from a worker;
- ``scenario_s_1_worker``, ``scenario_s_2_workers``: the mean time of a scenario in each run
  (two at once on two cores are slower each: memory-bound).

Both sides run with one BLAS thread per worker, as ``run_study`` does.
"""

import json
import multiprocessing
import os
import pickle
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from roadss.core.threads import one_blas_thread
from roadss.workflows.study import StudyConfig, read_results, run_scenario, run_study, scenarios

_ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _probe(scenario):
    """In a fresh worker: the time it starts the task (wall clock), its first and second run."""
    ready = time.time()
    runs = []
    for _ in range(2):
        t0 = time.perf_counter()
        run_scenario(scenario)
        runs.append(time.perf_counter() - t0)
    return ready, runs


def worker_costs(scenario):
    """(start, warm-up) [s] of one spawned worker on ``scenario``, as run_study spawns it."""
    saved = {k: os.environ.get(k) for k in _ONE_THREAD}
    os.environ.update(_ONE_THREAD)
    try:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
            asked = time.time()
            ready, (first, second) = pool.submit(_probe, scenario).result()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return ready - asked, first - second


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
    scenario = scenarios(cfg)[0]
    start_s, warmup_s = worker_costs(scenario)
    (short,) = scenarios(
        StudyConfig(
            road_classes=("C",),
            duration=2000 / fs,
            fs=fs,
            settle=2.0,
            models=("quarter", "full"),
            methods=("ica", "rts"),
        )
    )
    run_scenario(short)
    fixed = []
    for _ in range(3):
        t0 = time.perf_counter()
        row = run_scenario(short)
        fixed.append(time.perf_counter() - t0)
    pickled = len(pickle.dumps(scenario)) + len(pickle.dumps(row))

    walls, each = {}, {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_study(cfg, out, workers=workers, progress=False)
            walls[workers] = time.perf_counter() - t0
            each[workers] = float(np.mean([r["scenario_s"] for r in read_results(out)]))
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
                "worker_start_s": round(start_s, 2),
                "worker_warmup_s": round(warmup_s, 2),
                "scenario_fixed_s": round(min(fixed), 3),
                "pickled_bytes": pickled,
                "scenario_s_1_worker": round(each[1], 3),
                "scenario_s_2_workers": round(each[2], 3),
            }
        )
    )


if __name__ == "__main__":
    main()
