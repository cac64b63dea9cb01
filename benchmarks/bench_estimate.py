"""Real-time factors of the full-car road estimate, with and without identification.

Prints one JSON line:

- ``real_time_factor``: record length / time of the full-car RTS smoother
  (``KalmanRoadEstimator("full").fit``: road level from the data, sensor offsets and drifts
  fitted) on 100 s at 1 kHz, nominal car, 20 dB;
- ``payload_real_time_factor``: the same with the payload identified first
  (``identify="payload"``, the default of ``roadss estimate``), the paper's car standing in
  (the exact likelihood);
- ``described_payload_real_time_factor``: the same for a described car (``vehicle=``: the
  Whittle likelihood), and ``described_over_standing_in``, the ratio of the two times;
- ``identify_real_time_factor``: ``identify_vehicle(..., free="all")`` on 60 s at 200 Hz of a
  car off the paper's by up to 25 %.

Each is the best of 3 runs in one process, with one BLAS thread as the command line runs
(the identification's finite differences run on 2 threads).
"""

import json

import numpy as np
from timing import best_of

from roadss.core.threads import one_blas_thread
from roadss.estimate import KalmanRoadEstimator
from roadss.identify import identify_vehicle, scaled_vehicle
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle import vehicle_template

SPEED = 20.0


def main():
    one_blas_thread()
    long = simulate_drive(None, "C", 1, speed=SPEED, duration=100.0, fs=1000.0, snr_db=20.0)
    obs = observation_set(long.sensors, "full")
    seconds = float(obs.time[-1] - obs.time[0])
    rts_s, _ = best_of(lambda: KalmanRoadEstimator("full").fit(obs, SPEED))
    payload_s, fitted = best_of(
        lambda: KalmanRoadEstimator("full", identify="payload").fit(obs, SPEED)
    )
    paper = vehicle_template("full")
    described_s, described = best_of(
        lambda: KalmanRoadEstimator("full", vehicle=paper, identify="payload").fit(obs, SPEED)
    )
    rng = np.random.default_rng(3)
    names = ("mu_front", "mu_rear", "ks_front", "ks_rear", "cs_front", "cs_rear", "kt_front")
    car = scaled_vehicle(
        vehicle_template("full"), {**dict(zip(names, rng.uniform(0.75, 1.25, 7))), "payload": 1.3}
    )
    short = simulate_drive(car, "C", 2, speed=SPEED, duration=60.0, fs=200.0, snr_db=20.0)
    short_obs = observation_set(short.sensors, "full")
    identify_s, found = best_of(lambda: identify_vehicle(short_obs, SPEED, free="all"))
    print(
        json.dumps(
            {
                "record_s": round(seconds, 3),
                "rts_s": round(rts_s, 4),
                "real_time_factor": round(seconds / rts_s, 1),
                "payload_s": round(payload_s, 4),
                "payload_real_time_factor": round(seconds / payload_s, 1),
                "payload_found": round(fitted.mass_factor_, 4),
                "described_payload_s": round(described_s, 4),
                "described_payload_real_time_factor": round(seconds / described_s, 1),
                "described_payload_found": round(described.mass_factor_, 4),
                "described_likelihood": described.identification_.likelihood,
                "described_over_standing_in": round(described_s / payload_s, 3),
                "identify_s": round(identify_s, 3),
                "identify_real_time_factor": round(60.0 / identify_s, 1),
                "identify_iterations": found.iterations,
            }
        )
    )


if __name__ == "__main__":
    main()
