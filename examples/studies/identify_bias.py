"""Identification with the true car as the prior: the exact and the Whittle likelihood.

A user's car (body 1250 kg, springs 28 / 32 kN/m, dampers 600 / 1800 N s/m, or the linear car of
their mean rates; the rest the paper's), class C at 20 m/s, 60 s at 500 Hz, 20 dB, identified
with ``free="all"`` from the true car by each likelihood. One row per car, likelihood and seed:
each parameter's factor on the truth and its error in standard errors.

    python examples/studies/identify_bias.py [out.csv]
"""

import csv
import sys

from roadss.core.files import atomic_path
from roadss.core.threads import one_blas_thread
from roadss.identify import identify_vehicle
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle import Bilinear, Linear, vehicle_template
from roadss.vehicle.files import Vehicle, linear_vehicle


def users_car() -> Vehicle:
    """The car of the bias report: heavier, stiffer, with 3:1 dampers."""
    values = dict(vehicle_template("full").values)
    values.update(ms=1250.0, ks_front=Linear(28000.0), ks_rear=Linear(32000.0))
    values.update(cs_front=Bilinear(600.0, 1800.0), cs_rear=Bilinear(600.0, 1800.0))
    return Vehicle("full", values)


def main(out="docs/identify_bias/bias.csv"):
    rows = []
    bilinear = users_car()
    for kind, car in (("linear", linear_vehicle(bilinear.params())), ("bilinear", bilinear)):
        for seed in (1, 2):
            drive = simulate_drive(car, "C", seed, speed=20.0, duration=60.0, fs=500.0, snr_db=20.0)
            obs = observation_set(drive.sensors, "full")
            for likelihood in ("exact", "whittle"):
                found = identify_vehicle(obs, 20.0, car, free="all", likelihood=likelihood)
                for p in found.parameters:
                    rows.append(
                        {
                            "car": kind,
                            "seed": seed,
                            "likelihood": likelihood,
                            "parameter": p.name,
                            "factor": round(p.value / p.prior, 4),
                            "z": round((p.value - p.prior) / p.standard_error, 2),
                            "relative_se": round(p.standard_error / p.value, 4),
                        }
                    )
                print(
                    kind,
                    seed,
                    likelihood,
                    [(r["parameter"], r["factor"], r["z"]) for r in rows[-len(found.parameters) :]],
                    flush=True,
                )
    with atomic_path(out) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    with one_blas_thread():
        main(*sys.argv[1:])
