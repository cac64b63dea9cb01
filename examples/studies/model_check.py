"""The model check on cars the model describes and on cars it does not.

Each drive is a random car (the paper's car with every mass, spring, damper and tyre rate
scaled by 0.7-1.4), a random class A-E, speed 8-30 m/s, rate 200 Hz-1 kHz and noise 10-40 dB
(one in seven noise-free), 60 s. The full-car RTS smoother is fitted with a car that is

- ``correct``: the car itself;
- ``bilinear-known``: the car given bilinear dampers (rebound 2-3 times compression), told so
  (the nonlinear estimator);
- ``bilinear-as-linear``: the same drive told as the linear car of the same mean damping;
- ``springs``: the car's springs 30-50 % stiffer than told;
- ``heavy``: the body and its inertias 30-50 % heavier than told;

and its model check (:mod:`roadss.filter.model_check`) read: per channel, the largest band power
ratio of the innovations, and whether a band was reported. One row per drive and case.

    python examples/studies/model_check.py [n_drives] [out.csv]
"""

import csv
import dataclasses
import sys

import numpy as np

from roadss.core.files import atomic_path
from roadss.core.threads import one_blas_thread
from roadss.estimate import KalmanRoadEstimator
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle import Bilinear, FullCarParams
from roadss.vehicle.files import Vehicle, linear_vehicle

CASES = ("correct", "bilinear-known", "bilinear-as-linear", "springs", "heavy")


def random_car(rng):
    """The paper's car with every parameter but the tyre damping x U(0.7, 1.4)."""
    base = FullCarParams()
    return dataclasses.replace(
        base,
        **{
            f.name: getattr(base, f.name) * rng.uniform(0.7, 1.4)
            for f in dataclasses.fields(base)
            if not f.name.startswith("ct")
        },
    )


def bilinear(params, ratio):
    """The car with both dampers bilinear of the same mean rate, rebound/compression ``ratio``."""
    values = dict(linear_vehicle(params).values)
    for field in ("cs_front", "cs_rear"):
        c = values[field].linear_rate()
        values[field] = Bilinear(2 * c / (1 + ratio), 2 * c * ratio / (1 + ratio))
    return Vehicle("full", values)


def cases(params, rng):
    """``{case: (true car, car told)}`` for one random car."""
    car = linear_vehicle(params)
    nonlinear = bilinear(params, float(rng.uniform(2.0, 3.0)))
    stiff, heavy = float(rng.uniform(1.3, 1.5)), float(rng.uniform(1.3, 1.5))
    springs = dataclasses.replace(
        params, ks_front=params.ks_front * stiff, ks_rear=params.ks_rear * stiff
    )
    loaded = dataclasses.replace(
        params, ms=params.ms * heavy, ix=params.ix * heavy, iy=params.iy * heavy
    )
    return {
        "correct": (car, car),
        "bilinear-known": (nonlinear, nonlinear),
        "bilinear-as-linear": (nonlinear, car),
        "springs": (linear_vehicle(springs), car),
        "heavy": (linear_vehicle(loaded), car),
    }


def main(n_drives=20, out="docs/model_check/calibration.csv"):
    rng = np.random.default_rng(2026)
    rows = []
    for k in range(n_drives):
        params = random_car(rng)
        cls = str(rng.choice(list("ABCDE")))
        speed = float(rng.uniform(8.0, 30.0))
        fs = float(rng.choice([200.0, 500.0, 1000.0]))
        snr = None if rng.uniform() < 1 / 7 else float(rng.choice([10.0, 20.0, 30.0, 40.0]))
        seed = int(rng.integers(1_000_000))
        for case, (true, told) in cases(params, rng).items():
            drive = simulate_drive(true, cls, seed, speed=speed, duration=60.0, fs=fs, snr_db=snr)
            obs = observation_set(drive.sensors, "full")
            check = KalmanRoadEstimator("full", vehicle=told).fit(obs, speed).model_check_
            ratio = dict(zip(check.names, check.power_ratio.max(axis=1)))
            rows.append(
                {
                    "drive": k,
                    "case": case,
                    "road_class": cls,
                    "speed": round(speed, 2),
                    "fs": fs,
                    "snr_db": "" if snr is None else snr,
                    "passed": check.passed,
                    "defl_max_ratio": round(max(v for n, v in ratio.items() if "defl" in n), 3),
                    "body_acc_max_ratio": round(ratio["body_acc"], 3),
                    "findings": " | ".join(check.findings),
                }
            )
            print(rows[-1], flush=True)
    with atomic_path(out) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for case in CASES:
        mine = [r for r in rows if r["case"] == case]
        d = [r["defl_max_ratio"] for r in mine]
        print(
            f"{case:<20} passed {sum(r['passed'] for r in mine)}/{len(mine)}; "
            f"deflections' largest band ratio {min(d):.2f}-{max(d):.2f}"
        )


if __name__ == "__main__":
    with one_blas_thread():
        main(*(int(a) if a.isdigit() else a for a in sys.argv[1:]))
