"""Channels that arrive late, on randomised cars: how well the delays are read, and what the
shift gives back.

Each drive: a car drawn within +-25 % of the paper's (lengths +-10 %), an ISO class of A-E, a
speed of 5-30 m/s (500 Hz, 60 s, 20 dB), and each deflection channel late by 0-10 ms (drawn;
``body_acc`` on time). Per drive: the delays read by :func:`roadss.filter.channel_delays.
channel_delays` with the car described and with the paper's car standing in (their largest
error [ms] and standard deviation), and :func:`roadss.workflows.pipeline.estimate_road` with
the car told, its delays shifted back or not, against the same drive in step: the worst
wheel's band MAC over 1-50 m and the front tracks' IRI error [%] against the true road's.

    python examples/studies/channel_delays.py [drives] [out.csv]
"""

import sys
import warnings

import numpy as np
from wheelbase_speed import random_drive, score

from roadss.core.files import write_table
from roadss.core.threads import one_blas_thread
from roadss.filter.channel_delays import channel_delays
from roadss.filter.noise import measurement_covariance
from roadss.filter.steady_state import SteadyStateFilter
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle import full_car
from roadss.workflows.pipeline import estimate_road

FS = 500.0
DEFLECTIONS = ("defl_fl", "defl_fr", "defl_rl", "defl_rr")


def read_delays(drive, model, speed):
    obs = observation_set(drive.sensors, "full")
    z = SteadyStateFilter.detrend(np.asarray(obs.signals))
    return channel_delays(z, obs.names, FS, speed, model, measurement_covariance(z, FS, 1e-3))


def main(drives=10, path="docs/real_cars/channel_delays.csv"):
    rows = []
    with one_blas_thread(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the rows record what the warnings say
        for k in range(drives):
            rng, car, road_class, speed = random_drive(k, 200)
            late = {n: float(np.round(rng.uniform(0.0, 0.010), 4)) for n in DEFLECTIONS}

            drive, in_step = (
                simulate_drive(
                    car,
                    road_class,
                    k + 1,
                    speed=speed,
                    duration=60.0,
                    fs=FS,
                    snr_db=20.0,
                    effects=SensorEffects(delays=delays),
                )  # fmt: skip
                for delays in (late, {})
            )
            row = {"drive": k + 1, "road_class": road_class, "speed": speed}
            row.update({f"{n}_ms": 1e3 * late[n] for n in DEFLECTIONS})
            for name, model in (("told", car.linear_model()), ("paper", full_car())):
                found = read_delays(drive, model, speed)
                error = max(abs(found.delays[n] - late[n]) for n in DEFLECTIONS)
                row[f"{name}_error_ms"] = round(1e3 * error, 3)
                row[f"{name}_sigma_ms"] = round(1e3 * max(found.sigmas.values()), 3)
            for name, data, shift in (
                ("in_step", in_step, "auto"),
                ("shifted", drive, "auto"),
                ("unshifted", drive, False),
            ):
                estimate = estimate_road(data.sensors, speed, vehicle=car, correct_delays=shift)
                worst, errors = score(data, estimate, speed)
                row[f"{name}_band_mac"] = round(worst, 4)
                row[f"{name}_iri_fl_pct"] = round(errors[0], 2)
                row[f"{name}_iri_fr_pct"] = round(errors[1], 2)
                scale = estimate.speed_scale  # None: not read (wheels off the road)
                row[f"{name}_speed_applied"] = None if scale is None else scale["applied"]
            rows.append(row)
            print(row, flush=True)
    write_table(rows, path, markdown=False)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
