"""Sensor geometry: accelerometers off the centre of gravity, declared or not, and gyros.

The paper's full car on class C at 20 m/s (500 Hz, 60 s, 20 dB), as
``examples/studies/real_cars.py`` drives it, with the body accelerometer moved (or three body
accelerometers and two gyros), estimated by :func:`roadss.workflows.pipeline.estimate_road`
with its defaults: with the positions not declared, declared (the vehicle file's ``[sensors]``),
or not declared and identified with the car (``identify`` adds ``body_acc_x``, ``body_acc_y``);
and a car without deflection sensors (its wheel accelerometers instead).
Per row and seed: the worst wheel's band MAC over 1-50 m wavelengths, the error [%] of each
front track's IRI against the true road's, and, where identified, the position found.

    python examples/studies/sensor_geometry.py [seeds] [out.csv]
"""

import csv
import dataclasses
import sys

from real_cars import FS, SPEED, score

from roadss.core.files import atomic_path
from roadss.core.threads import one_blas_thread
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import vehicle_template
from roadss.workflows.pipeline import estimate_road

AHEAD_LEFT = (0.4, 0.2)  # 0.4 m ahead of the centre of gravity, 0.2 m to its left
BEHIND_RIGHT = (-0.8, -0.5)
#: three body accelerometers near the corners (fl, rl, fr) and the gyros
CORNERS = {"body_acc": (1.0, 0.6), "body_acc_2": (-1.3, 0.6), "body_acc_3": (1.0, -0.6)}
CAR = vehicle_template("full")


def placed(positions):
    """The effects of accelerometers at ``positions`` ({name: (x, y)}), gyros if several."""
    rest = {k: v for k, v in positions.items() if k != "body_acc"}
    return SensorEffects(positions["body_acc"], accelerometers=rest, gyros=bool(rest))


#: what identification frees besides the default payload: the accelerometer's position
POSITION = "payload,body_acc_x,body_acc_y"
ALL_AND_POSITION = "all,body_acc_x,body_acc_y"

#: (case, sensor effects, car told (None: none), identify (None: the default))
CASES = (
    ("accelerometer at the centre of gravity (baseline)", None, None, None),
    ("0.4 m ahead, 0.2 m left, not declared", placed({"body_acc": AHEAD_LEFT}), None, None),
    (
        "0.4 m ahead, 0.2 m left, declared",
        placed({"body_acc": AHEAD_LEFT}),
        CAR.with_sensors({"body_acc": AHEAD_LEFT}),
        None,
    ),
    (
        "0.4 m ahead, 0.2 m left, identified (payload and position)",
        placed({"body_acc": AHEAD_LEFT}),
        None,
        POSITION,
    ),
    (
        "0.4 m ahead, 0.2 m left, identified (all and position)",
        placed({"body_acc": AHEAD_LEFT}),
        None,
        ALL_AND_POSITION,
    ),
    ("0.4 m ahead, 0.2 m left, identify all", placed({"body_acc": AHEAD_LEFT}), None, "all"),
    ("0.8 m behind, 0.5 m right, not declared", placed({"body_acc": BEHIND_RIGHT}), None, None),
    (
        "0.8 m behind, 0.5 m right, declared",
        placed({"body_acc": BEHIND_RIGHT}),
        CAR.with_sensors({"body_acc": BEHIND_RIGHT}),
        None,
    ),
    (
        "0.8 m behind, 0.5 m right, identified (payload and position)",
        placed({"body_acc": BEHIND_RIGHT}),
        None,
        POSITION,
    ),
    (
        "0.8 m behind, 0.5 m right, identified (all and position)",
        placed({"body_acc": BEHIND_RIGHT}),
        None,
        ALL_AND_POSITION,
    ),
    ("centre of gravity, identified (payload and position)", None, None, POSITION),
    ("centre of gravity, identified (all and position)", None, None, ALL_AND_POSITION),
    (
        "three corner accelerometers and two gyros, declared",
        placed(CORNERS),
        CAR.with_sensors(CORNERS),
        None,
    ),
    (
        "no deflections: body_acc and four wheel accelerometers",
        SensorEffects(wheel_accelerometers=True),
        None,
        None,
    ),
    (
        "no deflections: three corner accelerometers, two gyros, four wheel accelerometers",
        dataclasses.replace(placed(CORNERS), wheel_accelerometers=True),
        CAR.with_sensors(CORNERS),
        None,
    ),
)


def without_deflections(sensors):
    """The sensors of a car without deflection sensors."""
    keep = [i for i, n in enumerate(sensors.names) if not n.startswith("defl_")]
    names = tuple(sensors.names[i] for i in keep)
    return dataclasses.replace(sensors, signals=sensors.signals[keep], names=names)


def main(seeds=3, path="docs/real_cars/sensor_geometry.csv", cases=CASES):
    rows = []
    with one_blas_thread():
        for seed in range(1, seeds + 1):
            for name, effects, told, identify in cases:
                drive = simulate_drive(
                    None,
                    "C",
                    seed,
                    speed=SPEED,
                    duration=60.0,
                    fs=FS,
                    snr_db=20.0,
                    effects=effects,
                )
                sensors = drive.sensors
                if name.startswith("no deflections"):
                    sensors = without_deflections(sensors)
                try:
                    estimate = estimate_road(sensors, SPEED, vehicle=told, identify=identify)
                    signs = "passed"
                except ValueError as refused:  # the sign check: estimated without it, noted
                    signs = "refused: " + str(refused).split(";")[0]
                    estimate = estimate_road(
                        sensors, SPEED, vehicle=told, identify=identify, check_signs=False
                    )
                worst, errors = score(drive, estimate)
                row = {"case": name, "seed": seed, "sign_check": signs}
                row["band_mac_worst"] = round(worst, 4)
                row.update(
                    iri_error_fl_pct=round(errors[0], 2), iri_error_fr_pct=round(errors[1], 2)
                )
                found = (estimate.identified or {}).get("parameters", {})
                for axis in ("body_acc_x", "body_acc_y"):
                    row[axis] = round(found[axis]["value"], 4) if axis in found else ""
                rows.append(row)
                print(row, flush=True)
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return rows


if __name__ == "__main__":
    main(*(int(a) if i == 0 else a for i, a in enumerate(sys.argv[1:])))
