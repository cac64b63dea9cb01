"""A plausible real car: every effect of ``real_cars.py`` at once, told or not, identified or not.

The paper's full car on class C at 20 m/s (500 Hz, 60 s, 20 dB) with, all at once: Coulomb
friction of 60 N in every damper, a tyre footprint of 0.2 m, tyres that never pull (a wheel
may leave the road), the accelerometer 0.4 m ahead and 0.2 m left of the centre of gravity, a
speed channel reading 1.5 % high, the deflection channels 4 ms late and their gains off by
+3, -2, +1 and -3 %. Simulated by :func:`roadss.simulation.drives.simulate_drive` and
estimated by :func:`roadss.workflows.pipeline.estimate_road` from the sensors and their speed
channel, ten ways:

- ``defaults``: nothing told, the default identification (payload);
- ``identify all``: nothing told, ``identify="all"`` (springs, dampers, tyres, payload, and
  where the data contradict that car its form: the accelerometer's position, then the
  dampers' friction; then all of it again as the paper's car with the wheelbase the drive
  reads, kept where the data contradict it less);
- ``nominal file; identify all``: the same, given the paper's car's vehicle file;
- ``identify all and position``: the same and the accelerometer's position;
- ``payload, friction and position found``: nothing told, the payload, each axle's damper
  friction (:mod:`roadss.estimate.friction_search`) and the accelerometer's position
  identified;
- ``nominal file; payload, friction and position found``: the same, given the paper's car's
  vehicle file (the car as its maker lists it: the delays and the speed's scale are then read
  by the estimate);
- ``nominal file; payload, friction, position and gains found``: the same and the four
  deflections' gains, relative to each other (their product 1:
  :func:`roadss.identify.parameters.relative_gains`);
- ``footprints told; payload, friction, position and gains found``: the same, given the
  nominal file with the footprint's contact length (the one effect a drive cannot show: the
  road's own short waves are not known);
- ``told``: the vehicle file with the friction, the footprint and the accelerometer's position
  (what a user knows); the delays and the speed's scale are then read and corrected by the
  estimate itself;
- ``told, gains identified``: the same, and the four deflections' gains identified.

Per row and seed: the band MAC over 1-50 m wavelengths of each wheel (the worst of the four)
and the error [%] of the IRI the estimate reports for each front track (on its own distance)
against the true road's.

    python examples/studies/all_effects.py [seeds] [out.csv]
"""

import dataclasses
import sys
import warnings

import numpy as np

from roadss.core.files import write_table
from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.core.validation import DataWarning
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

FS, SPEED = 500.0, 20.0
DEFLECTIONS = ("defl_fl", "defl_fr", "defl_rl", "defl_rr")
POSITION = (0.4, 0.2)
EFFECTS = SensorEffects(
    POSITION,
    speed_scale=1.015,
    delays=dict.fromkeys(DEFLECTIONS, 0.004),
    gains=dict(zip(DEFLECTIONS, (1.03, 0.98, 1.01, 0.97))),
)


def real_car():
    """The paper's car with friction 60 N per damper and 0.2 m tyre footprints."""
    car = vehicle_template("full")
    extra = {"friction_front": 60.0, "friction_rear": 60.0}
    extra.update(tyre_contact_front=0.2, tyre_contact_rear=0.2)
    return dataclasses.replace(car, values={**car.values, **extra})


TOLD = real_car().with_sensors({"body_acc": POSITION})
FOOTPRINTS = dataclasses.replace(
    vehicle_template("full"),
    values={**vehicle_template("full").values, "tyre_contact_front": 0.2, "tyre_contact_rear": 0.2},
)
GAINS = ",".join(f"gain_{n}" for n in DEFLECTIONS)
FOUND = "payload,friction_front,friction_rear,body_acc_x,body_acc_y"

#: (way, car told (None: none), identify (None: the default))
WAYS = (
    ("defaults", None, None),
    ("identify all", None, "all"),
    ("nominal file; identify all", vehicle_template("full"), "all"),
    ("identify all and position", None, "all,body_acc_x,body_acc_y"),
    ("payload, friction and position found", None, FOUND),
    ("nominal file; payload, friction and position found", vehicle_template("full"), FOUND),
    (
        "nominal file; payload, friction, position and gains found",
        vehicle_template("full"),
        FOUND + "," + GAINS,
    ),
    (
        "footprints told; payload, friction, position and gains found",
        FOOTPRINTS,
        FOUND + "," + GAINS,
    ),
    ("told", TOLD, None),
    ("told, gains identified", TOLD, GAINS),
)


def score(drive, estimate):
    """Each wheel's band MAC and the front tracks' IRI errors [%]."""
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = estimate.roads - np.nanmean(estimate.roads, axis=1, keepdims=True)
    road = np.where(np.isfinite(road), road, 0.0)  # under a lifted wheel: no road given
    macs = mac(band_limit(truth, FS, SPEED), band_limit(road, FS, SPEED))
    dx = SPEED / FS  # the truth on the true distance; the estimate's IRI on its own distance
    own = [estimate.iri[n] for n in ("road_fl", "road_fr")]
    return np.atleast_1d(macs), [100 * (own[i] / iri(truth[i], dx).iri - 1) for i in (0, 1)]


def main(seeds=2, path="docs/real_cars/all_effects.csv", ways=WAYS):
    rows = []
    with one_blas_thread():
        for seed in range(1, seeds + 1):
            drive = simulate_drive(
                real_car(),
                "C",
                seed,
                speed=SPEED,
                duration=60.0,
                fs=FS,
                snr_db=20.0,
                effects=EFFECTS,
                lift_off=True,
            )
            lifted = float(np.mean(drive.tyre_forces <= 0))
            for way, told, identify in ways:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", DataWarning)
                    estimate = estimate_road(drive.sensors, vehicle=told, identify=identify)
                macs, errors = score(drive, estimate)
                check = estimate.model_check or {}
                row = {"way": way, "seed": seed, "lifted_pct": round(100 * lifted, 2)}
                row.update(band_mac_worst=round(float(macs.min()), 4))
                row.update(
                    iri_error_fl_pct=round(errors[0], 2), iri_error_fr_pct=round(errors[1], 2)
                )
                row["model_check"] = "passed" if check.get("passed", True) else "failed"
                row["speed_scale"] = (estimate.speed_scale or {}).get("scale", "")
                row["warnings"] = len([w for w in caught if w.category is DataWarning])
                rows.append(row)
                print(row, flush=True)
    write_table(rows, path, markdown=False)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
