"""Damper friction: the road of a car with Coulomb friction, friction declared or not.

The paper's full car with Coulomb friction F_c in every damper
(:func:`roadss.vehicle.characteristics.friction_force`) is simulated by
:func:`roadss.simulation.drives.simulate_drive` (2 kHz inside, sampled at 500 Hz, 60 s, SNR
20 dB, 20 m/s) on three cases: 60 N on class C, 150 N on class B, 100 N on class D; and the
same drives of the car without friction as the baseline. The full-car RTS smoother
(``KalmanRoadEstimator`` with its defaults) is given the car

- ``declared``: with its friction (the vehicle file's ``friction_front``, ``friction_rear``);
- ``undeclared``: without it (the paper's linear car, what a user without the key gets);
- ``equivalent``: the linear car whose dampers hold the friction's equivalent damping at the
  drive's rms deflection rates (:meth:`~roadss.filter.road_smoother.RoadSmoother.equivalent_car`)
  and no residual-force passes: what the statistical linearisation alone gives;
- ``baseline``: the car without friction on its own drive;
- ``declared-tanh``: declared as above, on a drive of a car whose friction is
  F_c tanh(v / v_e) instead of the ramp (its dampers a dense table of c v + F_c tanh(v / v_e)):
  how much the estimate depends on the law's shape inside the ramp;
- ``table-tanh``: the same drive, the car told as it is, its dampers that table (a user who
  writes friction into the damper's curve instead of the friction keys);
- ``forces-known``: the ``declared`` drive, the car without friction given the true friction
  forces (the ramp at the rates of the clean drive's deflections) as a known input, their
  response taken from the measurements: what the sensors allow once the forces are known, the
  bound of any estimate of them.

Per row: band MAC per wheel over 1-50 m wavelengths and the IRI error [%] of each front
track against the true road's.

    python examples/studies/friction.py [seeds] [out.csv]
"""

import csv
import dataclasses
import sys

import numpy as np
from scipy import signal

from roadss.core.files import atomic_path
from roadss.core.metrics import band_limit, mac
from roadss.core.recurrence import discrete_recurrence
from roadss.core.threads import one_blas_thread
from roadss.estimate import KalmanRoadEstimator
from roadss.filter.residual_response import ResidualResponse
from roadss.filter.road_smoother import RoadSmoother
from roadss.io.sensors import SensorData, observation_set
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.characteristics import FRICTION_VELOCITY, Table, friction_force
from roadss.vehicle.files import linear_vehicle, vehicle_template

FS, SPEED, DURATION, SNR = 500.0, 20.0, 60.0, 20.0

#: (case name, road class, Coulomb force per damper [N])
CASES = (("C60", "C", 60.0), ("B150", "B", 150.0), ("D100", "D", 100.0))

WHEELS = ("fl", "fr", "rl", "rr")


def friction_car(force):
    """The paper's full car with Coulomb friction ``force`` [N] in every damper."""
    car = vehicle_template("full")
    return dataclasses.replace(
        car, values={**car.values, "friction_front": force, "friction_rear": force}
    )


def tanh_car(force):
    """The paper's full car whose dampers are tables of c v + F_c tanh(v / v_e)."""
    car = vehicle_template("full")
    fine = np.linspace(0.0, 4 * FRICTION_VELOCITY, 41)
    pos = np.unique(np.concatenate([fine, [0.03, 0.05, 0.1, 0.3, 1.0, 3.0]]))
    v = np.concatenate([-pos[::-1], pos[1:]])
    damper = Table(
        tuple(v), tuple(force * np.tanh(v / FRICTION_VELOCITY) + car.params().cs_front * v)
    )
    return dataclasses.replace(car, values={**car.values, "cs_front": damper, "cs_rear": damper})


def known_forces(drive, car, force, road_class, seed):
    """``drive`` less the response of the car without friction to the true friction forces:
    the ramp at the rates of the same drive's clean deflections (numerical derivative)."""
    clean = simulate_drive(car, road_class, seed, speed=SPEED, duration=DURATION, fs=FS)
    channels = list(drive.sensors.names)
    names = list(observation_set(drive.sensors, "full").names)
    plain = vehicle_template("full")
    response = ResidualResponse(plain, plain.linear_model("full"), names, FS)
    deflections = np.array(
        [clean.sensors.signals[channels.index(f"defl_{w}")] for w in WHEELS], dtype=float
    )
    forces = friction_force(force, np.gradient(deflections, 1.0 / FS, axis=1))
    C, D = response.C, response.D
    outputs = discrete_recurrence(response.Ad, response.B0, response.B1, forces, C=C, D=D)
    signals = np.array(drive.sensors.signals, dtype=float)
    signals[[channels.index(n) for n in names]] -= outputs[response.n_states :]
    sensors = SensorData(drive.sensors.time, signals, drive.sensors.names)
    return dataclasses.replace(drive, sensors=sensors)


def band_mac(truth, road):
    """Band MAC per wheel over 1-50 m wavelengths, means removed."""
    truth = truth - truth.mean(axis=1, keepdims=True)
    road = road - road.mean(axis=1, keepdims=True)
    return mac(band_limit(truth, FS, SPEED), band_limit(road, FS, SPEED))


def iri_error(truth, road):
    """IRI error [%] of the two front tracks against the true road's."""
    dx = SPEED / FS
    return [100.0 * (iri(road[i], dx).iri / iri(truth[i], dx).iri - 1.0) for i in (0, 1)]


def rows(seed):
    """The rows of one seed: every case, each way of telling the car."""
    out = []
    for name, road_class, force in CASES:
        car = friction_car(force)
        plain = vehicle_template("full")
        drives = {
            "declared": (
                simulate_drive(
                    car, road_class, seed, speed=SPEED, duration=DURATION, fs=FS, snr_db=SNR
                ),
                car,
            ),
        }
        drives["undeclared"] = (drives["declared"][0], plain)
        obs = observation_set(drives["declared"][0].sensors, "full")
        detrended = signal.detrend(np.asarray(obs.signals, dtype=float), axis=1)
        equivalent = RoadSmoother("full").equivalent_car(car, detrended, obs.names, FS)
        drives["equivalent"] = (drives["declared"][0], linear_vehicle(equivalent.params()))
        drives["baseline"] = (
            simulate_drive(
                plain, road_class, seed, speed=SPEED, duration=DURATION, fs=FS, snr_db=SNR
            ),
            plain,
        )
        drives["declared-tanh"] = (
            simulate_drive(
                tanh_car(force), road_class, seed, speed=SPEED, duration=DURATION, fs=FS, snr_db=SNR
            ),
            car,
        )
        drives["table-tanh"] = (drives["declared-tanh"][0], tanh_car(force))
        drives["forces-known"] = (
            known_forces(drives["declared"][0], car, force, road_class, seed),
            plain,
        )
        for how, (drive, told) in drives.items():
            obs = observation_set(drive.sensors, "full")
            est = KalmanRoadEstimator("full", vehicle=told).fit(obs, SPEED)
            macs = band_mac(drive.roads, est.road_)
            errors = iri_error(drive.roads, est.road_)
            row = {
                "case": name,
                "road_class": road_class,
                "friction_n": force,
                "seed": seed,
                "friction": how,
            }
            row.update({f"band_mac_{w}": round(float(m), 5) for w, m in zip(WHEELS, macs)})
            row["band_mac_worst"] = round(float(np.min(macs)), 5)
            row.update(
                {"iri_error_fl_pct": round(errors[0], 2), "iri_error_fr_pct": round(errors[1], 2)}
            )
            out.append(row)
            print(row, flush=True)
    return out


def main(seeds=4, path="docs/friction/friction.csv"):
    """Run ``seeds`` seeds of every case and write the table to ``path``."""
    with one_blas_thread():
        table = [row for seed in range(1, seeds + 1) for row in rows(seed)]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 4, *sys.argv[2:3])
