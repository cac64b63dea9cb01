"""Deflection gains off, identified with the car described and read back.

The paper's car on class C at 20 m/s (500 Hz, 60 s, 20 dB), its deflections reading +3, -2, +1
and -3 % off (:mod:`roadss.simulation.sensor_effects`), estimated by
:func:`roadss.workflows.pipeline.estimate_road` with the car told: with the gains left, with
the four gains identified. Per seed and way: the gains found, the worst wheel's band MAC over
1-50 m and the front tracks' IRI error [%] against the true road's; "right gains" is the same
road and noise read by right sensors.

    python examples/studies/channel_gains.py [seeds] [out.csv]
"""

import sys
import warnings

from wheelbase_speed import score

from roadss.core.files import write_table
from roadss.core.threads import one_blas_thread
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

SPEED, FS = 20.0, 500.0
GAINS = {"defl_fl": 1.03, "defl_fr": 0.98, "defl_rl": 1.01, "defl_rr": 0.97}
FREE = ",".join(f"gain_{name}" for name in GAINS)


def main(seeds=2, path="docs/real_cars/channel_gains.csv"):
    car = vehicle_template("full")
    rows = []
    with one_blas_thread(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the rows record the outcome
        for seed in range(1, seeds + 1):
            drives = {
                label: simulate_drive(
                    car,
                    "C",
                    seed,
                    speed=SPEED,
                    duration=60.0,
                    fs=FS,
                    snr_db=20.0,
                    effects=SensorEffects(gains=gains),
                )  # fmt: skip
                for label, gains in (("right gains", {}), ("gains off", GAINS))
            }
            for way, label, identify in (
                ("right gains", "right gains", "payload"),
                ("gains left", "gains off", "payload"),
                ("gains identified", "gains off", FREE),
            ):
                estimate = estimate_road(
                    drives[label].sensors, SPEED, vehicle=car, identify=identify
                )
                worst, errors = score(drives[label], estimate, SPEED)
                found = estimate.identified["parameters"]
                row = {"seed": seed, "way": way, "band_mac_worst": round(worst, 4)}
                row.update(
                    {f"iri_error_{t}_pct": round(e, 2) for t, e in zip(("fl", "fr"), errors)}
                )
                row.update(
                    {n: round(found.get(f"gain_{n}", {}).get("value", 1.0), 4) for n in GAINS}
                )
                row["payload"] = round(found.get("payload", {}).get("value", 1.0), 4)
                rows.append(row)
                print(row, flush=True)
    write_table(rows, path, markdown=False)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
