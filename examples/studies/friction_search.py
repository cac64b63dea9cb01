"""Damper friction found from the drive, not declared: ``--identify ...,friction_front,...``.

The paper's full car with Coulomb friction in every damper, simulated by
:func:`roadss.simulation.drives.simulate_drive` (500 Hz, 60 s, SNR 20 dB, 20 m/s) on the three
cases of ``friction.py`` (60 N on class C, 150 N on class B, 100 N on class D), estimated by
:func:`roadss.workflows.pipeline.estimate_road` given the paper's car without friction (a
vehicle file without the keys) and

- ``undeclared``: the payload identified (the default);
- ``payload, friction``: the payload identified and each axle's friction searched
  (:mod:`roadss.estimate.friction_search`);
- ``all, friction``: every mass, spring, damper and tyre rate identified, and the friction.

Per row: the friction found [N] per axle, the worst wheel's band MAC over 1-50 m, the larger
error [%] of the IRI the estimate reports for the two front tracks against the true road's,
and the seconds the estimate took (one core).

    python examples/studies/friction_search.py [seeds] [out.csv]
"""

import dataclasses
import sys
import time

import numpy as np

from roadss.core.files import write_table
from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

FS, SPEED = 500.0, 20.0
CASES = ((60.0, "C"), (150.0, "B"), (100.0, "D"))
WAYS = (
    ("undeclared", "payload"),
    ("payload, friction", "payload,friction_front,friction_rear"),
    ("all, friction", "all,friction_front,friction_rear"),
)


def rubbing_car(friction):
    """The paper's car with ``friction`` [N] in every damper."""
    car = vehicle_template("full")
    extra = {"friction_front": friction, "friction_rear": friction}
    return dataclasses.replace(car, values={**car.values, **extra})


def main(seeds=2, path="docs/friction/friction_search.csv"):
    rows = []
    with one_blas_thread():
        for friction, road_class in CASES:
            for seed in range(1, seeds + 1):
                drive = simulate_drive(
                    rubbing_car(friction),
                    road_class,
                    seed,
                    speed=SPEED,
                    duration=60.0,
                    fs=FS,
                    snr_db=20.0,
                )
                truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
                for way, identify in WAYS:
                    t0 = time.perf_counter()
                    est = estimate_road(
                        drive.sensors, SPEED, vehicle=vehicle_template("full"), identify=identify
                    )
                    seconds = time.perf_counter() - t0
                    road = est.roads - np.nanmean(est.roads, axis=1, keepdims=True)
                    road = np.where(np.isfinite(road), road, 0.0)  # under a lifted wheel
                    macs = mac(band_limit(truth, FS, SPEED), band_limit(road, FS, SPEED))
                    dx = SPEED / FS
                    errors = [
                        100 * (est.iri[n] / iri(truth[i], dx).iri - 1)
                        for i, n in enumerate(("road_fl", "road_fr"))
                    ]
                    values = (est.identified or {}).get("friction", {}).get("values", {})
                    rows.append(
                        {
                            "friction_n": friction,
                            "class": road_class,
                            "seed": seed,
                            "way": way,
                            "found_front_n": values.get("friction_front", ""),
                            "found_rear_n": values.get("friction_rear", ""),
                            "band_mac_worst": round(float(np.min(macs)), 4),
                            "iri_error_max_pct": round(max(errors, key=abs), 2),
                            "seconds": round(seconds, 1),
                        }
                    )
                    print(rows[-1], flush=True)
    write_table(rows, path, markdown=False)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
