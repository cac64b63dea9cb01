"""Damper friction and tables: the smoother linearised at every sample against the passes alone.

The paper's full car with 150 N of Coulomb friction in every damper on class B at 20 m/s, SNR
20 dB, 500 Hz (:func:`roadss.simulation.drives.simulate_drive`), the car told; and the same
car with knee-table dampers (:data:`KNEE_DAMPER`) on class C, 60 s (``car`` in each line).
Both sides are :meth:`roadss.filter.road_smoother.RoadSmoother.smooth` on the same record:
``passes_s`` the residual-force passes alone (``linearised=False``), ``linearised_s`` the same
passes and then the iterated posterior-linearisation smoother
(:mod:`roadss.filter.linearised_smoother`), each the best of REPEAT runs, on 60 s and on 300 s
(the windows bound the memory: its peak, ``linearised_peak_mb``, by tracemalloc, grows with
the windows' length, not the record's). Prints one JSON line per case: the times, their ratio,
the real-time factors and the worst wheel's band MAC (1-50 m) of both. One BLAS thread, as the
roadss command runs; the first call compiles the numba loops.
"""

import dataclasses
import functools
import json
import tracemalloc

import numpy as np
from timing import best_of

from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.filter.road_smoother import RoadSmoother
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.characteristics import Table
from roadss.vehicle.files import vehicle_template

REPEAT = 2  #: runs of each timed step, the best of them reported
FS, SPEED = 500.0, 20.0
#: A digressive damper [m/s, N] (``examples/studies/nonlinear_cars.py``'s): steep to 0.1 m/s.
KNEE_DAMPER = Table((-1.0, -0.1, 0.0, 0.1, 1.0), (-720.0, -160.0, 0.0, 320.0, 1440.0))


def _smooth(obs, car, linearised):
    smoother = RoadSmoother("full")
    record = smoother.record(obs, SPEED, 1e-4)
    return smoother.smooth(record, car, 1e-6, auto=True, linearised=linearised)


def _worst(truth, road):
    truth = band_limit(truth - truth.mean(axis=1, keepdims=True), FS, SPEED)
    road = band_limit(road - road.mean(axis=1, keepdims=True), FS, SPEED)
    return round(float(np.min(mac(truth, road))), 4)


def main():
    one_blas_thread()
    paper = vehicle_template("full")
    friction = dataclasses.replace(
        paper, values={**paper.values, "friction_front": 150.0, "friction_rear": 150.0}
    )
    tables = dataclasses.replace(
        paper, values={**paper.values, "cs_front": KNEE_DAMPER, "cs_rear": KNEE_DAMPER}
    )
    cases = [("friction 150 N", friction, "B", d) for d in (5.0, 60.0, 300.0)]
    cases.append(("knee tables", tables, "C", 60.0))
    for name, car, road_class, duration in cases:
        drive = simulate_drive(
            car, road_class, 1, speed=SPEED, duration=duration, fs=FS, snr_db=20.0
        )
        obs = observation_set(drive.sensors, "full")
        if duration == 5.0:  # the numba loops compiled, not timed
            _smooth(obs, car, True)
            continue
        passes_s, passes = best_of(functools.partial(_smooth, obs, car, False), repeat=REPEAT)
        linearised_s, linearised = best_of(
            functools.partial(_smooth, obs, car, True), repeat=REPEAT
        )
        tracemalloc.start()
        _smooth(obs, car, True)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        print(
            json.dumps(
                {
                    "car": name,
                    "duration_s": duration,
                    "passes_s": round(passes_s, 2),
                    "linearised_s": round(linearised_s, 2),
                    "linearised_over_passes": round(linearised_s / passes_s, 1),
                    "passes_real_time_factor": round(duration / passes_s, 1),
                    "linearised_real_time_factor": round(duration / linearised_s, 1),
                    "linearised_peak_mb": round(peak / 2**20, 1),
                    "band_mac_worst_passes": _worst(drive.roads, passes.road),
                    "band_mac_worst_linearised": _worst(drive.roads, linearised.road),
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
