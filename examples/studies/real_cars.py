"""What real cars and sensors cost: each effect alone, estimated as ``roadss estimate`` does.

The paper's full car on class C at 20 m/s (500 Hz, 60 s, 20 dB), simulated by
:func:`roadss.simulation.drives.simulate_drive` with one effect at a time
(:mod:`roadss.simulation.sensor_effects`, the vehicle file's friction keys), and estimated by
:func:`roadss.workflows.pipeline.estimate_road` with its defaults, given the speed (or the speed
channel the drive writes) and, where the row says so, the car's vehicle file. Per row and seed:
the worst wheel's band MAC over 1-50 m wavelengths and the error [%] of the IRI that the
estimate reports for each front track (on its own distance, as a user reads it) against the true
road's; and the same with ``identify="all"`` (``..._all``: every mass, spring, damper and tyre
rate identified, what a user does who doubts the car), and with it given the paper's car's
vehicle file where the row tells none (``..._all_file``: the car as its maker lists it).

    python examples/studies/real_cars.py [seeds] [out.csv]
"""

import csv
import dataclasses
import sys

import numpy as np

from roadss.core.files import atomic_path
from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

FS, SPEED = 500.0, 20.0
DEFLECTIONS = ("defl_fl", "defl_fr", "defl_rl", "defl_rr")


def friction(force):
    car = vehicle_template("full")
    return dataclasses.replace(
        car, values={**car.values, "friction_front": force, "friction_rear": force}
    )


#: (case, road class, car driven, car told (None: none), sensor effects)
CASES = (
    ("baseline", "C", None, None, None),
    ("accelerometer 0.4 m ahead, 0.2 m left", "C", None, None, SensorEffects((0.4, 0.2))),
    ("speed channel 1.5 % high", "C", None, None, SensorEffects(speed_scale=1.015)),
    (
        "deflections 4 ms late",
        "C",
        None,
        None,
        SensorEffects(delays=dict.fromkeys(DEFLECTIONS, 0.004)),
    ),
    (
        "deflection gains off by up to 3 %",
        "C",
        None,
        None,
        SensorEffects(gains=dict(zip(DEFLECTIONS, (1.03, 0.98, 1.01, 0.97)))),
    ),
    ("friction 60 N, not told", "C", friction(60.0), None, None),
    ("friction 60 N, told", "C", friction(60.0), friction(60.0), None),
    ("friction 150 N on class B, not told", "B", friction(150.0), None, None),
    ("friction 150 N on class B, told", "B", friction(150.0), friction(150.0), None),
)


def score(drive, estimate):
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = estimate.roads - estimate.roads.mean(axis=1, keepdims=True)
    macs = mac(band_limit(truth, FS, SPEED), band_limit(road, FS, SPEED))
    dx = SPEED / FS  # the truth on the true distance; the estimate's IRI on its own distance
    own = [estimate.iri[n] for n in ("road_fl", "road_fr")]
    errors = [100 * (own[i] / iri(truth[i], dx).iri - 1) for i in (0, 1)]
    return float(np.min(macs)), errors


def main(seeds=2, path="docs/real_cars/real_cars.csv"):
    rows = []
    with one_blas_thread():
        for seed in range(1, seeds + 1):
            for name, road_class, car, told, effects in CASES:
                drive = simulate_drive(
                    car,
                    road_class,
                    seed,
                    speed=SPEED,
                    duration=60.0,
                    fs=FS,
                    snr_db=20.0,
                    effects=effects,
                )
                speed = None if drive.sensors.speed is not None else SPEED
                row = {"case": name, "seed": seed}
                for suffix, identify, file in (
                    ("", None, told),
                    ("_all", "all", told),
                    ("_all_file", "all", told or vehicle_template("full")),
                ):
                    estimate = estimate_road(drive.sensors, speed, vehicle=file, identify=identify)
                    worst, errors = score(drive, estimate)
                    row[f"band_mac_worst{suffix}"] = round(worst, 4)
                    row[f"iri_error_fl_pct{suffix}"] = round(errors[0], 2)
                    row[f"iri_error_fr_pct{suffix}"] = round(errors[1], 2)
                rows.append(row)
                print(row, flush=True)
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
