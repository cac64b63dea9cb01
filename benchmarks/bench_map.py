"""A network survey end to end, logs to store: km of drive per core-minute, and 2 workers' speed-up.

A fleet is simulated once (:func:`roadss.network.fleet.simulate_fleet`: a 4 km synthetic
network, three cars (one with bilinear dampers), 36 drives at 200 Hz with 1 Hz GPS, 20 dB).
Then, timed as ``roadss map build`` runs it (each drive read, map-matched, its road estimated
with its car's file, its segments' IRI; the passes added to a new store), once with one worker
and once with two, in this run. Prints one JSON line:

- ``km``: the drives' matched km; ``one_worker_s``, ``two_workers_s``: wall times;
- ``km_per_core_minute``: km over one worker's wall time (target >= 300);
- ``one_worker_cpu_s``, ``km_per_cpu_minute``: the CPU time of that run, all its threads (the
  estimate runs its preview and FFTs beside the smoother, so one worker uses more than a core);
- ``speed_up_2_workers`` (target >= 1.6);
- ``worker_start_s``: a spawned worker's start (it imports roadss; this process, the other
  worker, runs a task meanwhile), a fixed cost of every batch that a batch of a few drives
  does not amortise;
- ``match_points_per_s``: the matching alone, over the drives' fixes, one worker.
"""

import json
import tempfile
import time
from pathlib import Path

from roadss.core.parallel import run_tasks
from roadss.io.gps import read_gps
from roadss.network.fleet import simulate_fleet
from roadss.network.matching import MapMatcher
from roadss.network.referencing import segments
from roadss.network.store import add_passes, create_store
from roadss.workflows.survey import read_manifest, survey


def build(folder, fleet, workers):
    """Survey the fleet's drives into a new store with ``workers`` processes: wall seconds, CPU
    seconds of this process (all of the work with one worker, which runs here), km."""
    manifest = read_manifest(fleet.folder / "manifest.csv")
    table = segments(fleet.network, 100.0)
    store = folder / f"network_{workers}.gpkg"
    start, cpu = time.perf_counter(), time.process_time()
    drives, passes = survey(manifest, fleet.network, table, "month", workers=workers)
    create_store(store, fleet.network, 100.0, "month")
    add_passes(store, drives, passes)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    return elapsed, cpu, float(drives["km"].sum())


def main():
    folder = Path(tempfile.mkdtemp())
    fleet = simulate_fleet(
        folder / "fleet",
        km=4.0,
        n_vehicles=3,
        n_drives=36,
        n_periods=1,
        random_state=8,
        snr_db=20.0,
    )
    one, one_cpu, km = build(folder, fleet, 1)
    two, _, _ = build(folder, fleet, 2)
    start = time.perf_counter()
    manifest = fleet.folder / "manifest.csv"
    list(run_tasks(read_manifest, [manifest] * 2, workers=2))  # the workers' imports, no work
    worker_start = time.perf_counter() - start
    matcher, fixes, seconds = MapMatcher(fleet.network), 0, 0.0
    for file in fleet.manifest["file"]:
        track = read_gps(fleet.folder / file)
        x, y = fleet.network.to_metric(track.longitude, track.latitude)
        start = time.perf_counter()
        matcher.match(track.time, x, y)
        seconds += time.perf_counter() - start
        fixes += track.time.size
    print(
        json.dumps(
            {
                "km": round(km, 2),
                "one_worker_s": round(one, 2),
                "two_workers_s": round(two, 2),
                "km_per_core_minute": round(km / (one / 60.0), 1),
                "one_worker_cpu_s": round(one_cpu, 2),
                "km_per_cpu_minute": round(km / (one_cpu / 60.0), 1),
                "speed_up_2_workers": round(one / two, 2),
                "worker_start_s": round(worker_start, 2),
                "match_points_per_s": round(fixes / seconds),
            }
        )
    )


if __name__ == "__main__":
    main()
