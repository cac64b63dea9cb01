"""I/O against estimation on a big record, as ``roadss estimate`` does them: 1e6 rows.

A 1000 s drive of the paper's car at 1 kHz (1e6 rows, SNR 20 dB) is written once as a sensor
CSV. Then, timed as the command runs them (best of 3): ``read_s`` (reading and validating the
CSV), ``estimate_s`` (``estimate_road``: checks, RTS smoother, class, IRI), ``write_s``
(``RoadEstimate.write``: profile.csv, profile_distance.csv, summary.json, profile.erd,
report.png). Prints one JSON line with ``rows``, the three times and ``io_over_estimate``
((read_s + write_s) / estimate_s; target <= 1), and ``estimate_parts``: the estimate's parts
timed alone (best of 3): ``checks_s`` (the data checks before the fit), ``fit_s`` (the RTS fit
with the payload identified, as the estimate measured it), ``class_s`` (the class of the roads
together and of each 100 m segment) and ``iri_s`` (IRI of each road and of each axle's mean
track). One BLAS thread, as the command runs.
"""

import json
import tempfile
from pathlib import Path

from timing import best_of

from roadss.core.threads import one_blas_thread
from roadss.io.sensors import SensorData, read_sensor_csv
from roadss.road import paper_excitation
from roadss.road.distance import along_distance
from roadss.road.iso8608 import classify_roads
from roadss.road.roughness import iri
from roadss.simulation.linear import simulate
from roadss.vehicle import full_car
from roadss.workflows import pipeline
from roadss.workflows.pipeline import estimate_road


def estimate_parts(data, speed, est):
    """The parts of ``estimate_road`` around the fit, each timed alone (best of 3) [s]."""
    checks_s, _ = best_of(lambda: pipeline._check_data(data, speed, "speed", None, (), True))
    dx, on_grid = along_distance(est.roads, data.fs, speed)
    names = est.road_names

    def classes():
        classify_roads(on_grid, dx)
        for name, road in zip(names, on_grid):
            pipeline._segment_classes(road, dx, est.iri_segments[name])

    def roughness():
        for road in on_grid:
            iri(road, dx, 100.0)
        for left, right in pipeline.TRACK_PAIRS["full"].values():
            iri(0.5 * (on_grid[names.index(left)] + on_grid[names.index(right)]), dx, 100.0)

    class_s, _ = best_of(classes)
    iri_s, _ = best_of(roughness)
    return {
        "checks_s": round(checks_s, 3),
        "fit_s": round(est.elapsed_s, 3),
        "class_s": round(class_s, 3),
        "iri_s": round(iri_s, 3),
    }


def main():
    one_blas_thread()
    fs, speed, duration = 1000.0, 20.0, 999.999
    exc = paper_excitation("C", speed=speed, duration=duration, fs=fs, random_state=5)
    sensors = SensorData.from_simulation(simulate(full_car(), exc.time, exc.inputs))
    folder = Path(tempfile.mkdtemp())
    sensors.with_noise(20.0, random_state=6).to_csv(folder / "sensors.csv")
    read_s, data = best_of(lambda: read_sensor_csv(folder / "sensors.csv"), repeat=3)
    estimate_s, est = best_of(lambda: estimate_road(data, speed), repeat=3)
    write_s, _ = best_of(lambda: est.write(folder / "out"), repeat=3)
    print(
        json.dumps(
            {
                "rows": int(data.time.size),
                "read_s": round(read_s, 3),
                "estimate_s": round(estimate_s, 3),
                "write_s": round(write_s, 3),
                "io_over_estimate": round((read_s + write_s) / estimate_s, 2),
                "estimate_parts": estimate_parts(data, speed, est),
            }
        )
    )


if __name__ == "__main__":
    main()
