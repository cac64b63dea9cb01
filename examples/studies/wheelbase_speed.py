"""The speed's scale by the wheelbase delay, on randomised cars: how well it is read, and when.

Each drive: a car drawn within +-25 % of the paper's (lengths +-10 %), an ISO class of A-E, a
speed of 5-30 m/s (500 Hz, 60 s, 20 dB), and a speed channel that reads 1.00, 1.02 or 0.985
times the true speed. Estimated by :func:`roadss.workflows.pipeline.estimate_road` with the
car told (its vehicle file), with the paper's car and ``identify="all"``, and with the paper's
car and the defaults (the scale only measured, not applied). Per drive and way: the scale read
against the true one (true distance over the channel's), its standard deviation, whether it was
applied, the worst wheel's band MAC over 1-50 m and the front tracks' IRI error [%] (the IRI
the estimate reports on its own distance, against the true road's).

    python examples/studies/wheelbase_speed.py [drives] [out.csv]
"""

import dataclasses
import sys
import warnings

import numpy as np

from roadss.core.files import write_table
from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.characteristics import Linear
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

FS = 500.0
CLASSES = ("A", "B", "C", "D", "E")
READINGS = (1.0, 1.02, 0.985)  # the speed channel over the true speed
LENGTHS = ("a1", "a2", "b1", "b2")
WAYS = (("told", "payload"), ("paper", "all"), ("paper", "payload"))


def random_car(rng):
    """The paper's car, each rate and mass within +-25 %, each length within +-10 %."""
    paper = vehicle_template("full")
    values = dict(paper.values)
    for name, value in paper.values.items():
        spread = 0.10 if name in LENGTHS else 0.25
        if isinstance(value, Linear) and value.rate > 0:
            values[name] = Linear(value.rate * rng.uniform(1 - spread, 1 + spread))
        elif isinstance(value, float):
            values[name] = value * rng.uniform(1 - spread, 1 + spread)
    return dataclasses.replace(paper, values=values)


def random_drive(k, base):
    """Drive k's randomness (seeded by base + k), car, ISO class and speed [m/s]."""
    rng = np.random.default_rng(base + k)
    car = random_car(rng)
    return rng, car, CLASSES[k % len(CLASSES)], float(np.round(rng.uniform(5.0, 30.0), 1))


def score(drive, estimate, speed):
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = estimate.roads - estimate.roads.mean(axis=1, keepdims=True)
    worst = float(np.min(mac(band_limit(truth, FS, speed), band_limit(road, FS, speed))))
    own = [estimate.iri[n] for n in ("road_fl", "road_fr")]
    errors = [100 * (own[i] / iri(truth[i], speed / FS).iri - 1) for i in (0, 1)]
    return worst, errors


def main(drives=10, path="docs/real_cars/wheelbase_speed.csv"):
    rows = []
    with one_blas_thread(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the warnings are what the rows record
        for k in range(drives):
            _, car, road_class, speed = random_drive(k, 100)
            for reading in READINGS:
                drive = simulate_drive(
                    car,
                    road_class,
                    k + 1,
                    speed=speed,
                    duration=60.0,
                    fs=FS,
                    snr_db=20.0,
                    effects=SensorEffects(speed_scale=reading),
                )
                for told, identify in WAYS:
                    vehicle = car if told == "told" else None
                    estimate = estimate_road(drive.sensors, vehicle=vehicle, identify=identify)
                    found = estimate.speed_scale or {}  # empty: not read (wheels off the road)
                    scale = found.get("scale", float("nan"))
                    worst, errors = score(drive, estimate, speed)
                    row = {
                        "drive": k + 1,
                        "road_class": road_class,
                        "speed": speed,
                        "reading": reading,
                        "car": told,
                        "identify": identify,
                        "scale_true": round(1.0 / reading, 5),
                        "scale": round(scale, 5),
                        "sigma": round(found.get("sigma", float("nan")), 5),
                        "scale_error_pct": round(100 * (scale * reading - 1), 3),
                        "applied": found.get("applied", False),
                        "band_mac_worst": round(worst, 4),
                        "iri_error_fl_pct": round(errors[0], 2),
                        "iri_error_fr_pct": round(errors[1], 2),
                    }
                    rows.append(row)
                    print(row, flush=True)
    write_table(rows, path, markdown=False)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
