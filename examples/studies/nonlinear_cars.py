"""Nonlinear springs and dampers: the road of a car told by its vehicle file, or linearised.

Drives (:func:`roadss.simulation.drives.simulate_drive`, 2 kHz inside):

- ``bilinear``: the paper's full car with bilinear dampers, 500 N s/m in compression and
  1500 N s/m in rebound, on every corner; class C, 20 m/s, 500 Hz, 60 s;
- ``tables``: the same with a damper table on every corner (:data:`KNEE_DAMPER`: knees at
  +-0.1 m/s, steep below, blow-off above, rebound twice compression) and progressive front
  springs with a bump stop (:func:`bump_stop_spring`: five times as stiff beyond 6 cm of
  compression);
- each at SNR 20 dB and clean, seeds 1-2;
- ``random-bilinear``, ``random-table``: the randomised cars of
  ``tests/test_nonlinear_estimation.py`` (masses and tyres +-15 %, springs and damping +-20 %,
  rebound / compression 2-3.5, bilinear or knee tables), class C, 15 m/s, 200 Hz, 40 s, 20 dB,
  seeds 1-3.

Each drive is estimated by :class:`~roadss.estimate.kalman.KalmanRoadEstimator` (RTS smoother,
nothing identified) given the car as

- ``linearised``: its linearised car's parameters alone (``params=car.params()``: bilinear
  dampers by their mean, tables at a 0.1 m/s rms rate, springs by their slopes at zero);
- ``file``: the vehicle file, without the wheelbase preview;
- ``file-preview``: the vehicle file with the preview (the default).

Per row: band MAC per wheel over 1-50 m wavelengths, the worst, and the seconds the estimate
took on one core.

    python examples/studies/nonlinear_cars.py [out.csv]
"""

import dataclasses
import sys
import time

import numpy as np

from roadss.core.files import write_table
from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.estimate import KalmanRoadEstimator
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.characteristics import Bilinear, Linear, Table
from roadss.vehicle.files import vehicle_template

WHEELS = ("fl", "fr", "rl", "rr")

#: A digressive damper [m/s, N]: 1600 N s/m in compression and 3200 in rebound below 0.1 m/s,
#: 622 and 1244 above.
KNEE_DAMPER = Table((-1.0, -0.1, 0.0, 0.1, 1.0), (-720.0, -160.0, 0.0, 320.0, 1440.0))


def bump_stop_spring(k):
    """A spring of rate ``k`` [N/m] that is five times as stiff beyond 6 cm of compression."""
    return Table((-0.1, -0.06, 0.0, 0.1), (-0.06 * k - 0.04 * 5 * k, -0.06 * k, 0.0, 0.1 * k))


def paper_cars():
    """``{name: car}``: the paper's car with bilinear dampers, and with tables and bump stops."""
    car = vehicle_template("full")
    damper = Bilinear(500.0, 1500.0)
    bilinear = dataclasses.replace(
        car, values={**car.values, "cs_front": damper, "cs_rear": damper}
    )
    spring = bump_stop_spring(car.params().ks_front)
    tables = dataclasses.replace(
        car,
        values={
            **car.values,
            "cs_front": KNEE_DAMPER,
            "cs_rear": KNEE_DAMPER,
            "ks_front": spring,
        },
    )
    return {"bilinear": bilinear, "tables": tables}


def random_car(rng, kind):
    """The randomised car of ``tests/test_nonlinear_estimation.py``."""
    car = vehicle_template("full")
    values = dict(car.values)
    p = car.params()
    for key in ("ms", "ix", "iy", "mu_front", "mu_rear", "kt_front", "kt_rear"):
        values[key] = getattr(p, key) * rng.uniform(0.85, 1.15)
    for key in ("ks_front", "ks_rear"):
        values[key] = Linear(getattr(p, key) * rng.uniform(0.8, 1.2))
    for key in ("cs_front", "cs_rear"):
        c, ratio = getattr(p, key) * rng.uniform(0.8, 1.2), rng.uniform(2.0, 3.5)
        if kind == "bilinear":
            values[key] = Bilinear(2 * c / (1 + ratio), 2 * c * ratio / (1 + ratio))
        else:
            force = np.array([-0.45, -0.1, 0.0, 0.2, 0.9]) * 1.6 * c
            values[key] = Table((-1.0, -0.1, 0.0, 0.1, 1.0), tuple(force))
    return dataclasses.replace(car, values=values)


def band_mac(truth, road, fs, speed):
    """Band MAC per wheel over 1-50 m wavelengths, means removed."""
    truth = truth - truth.mean(axis=1, keepdims=True)
    road = road - road.mean(axis=1, keepdims=True)
    return mac(band_limit(truth, fs, speed), band_limit(road, fs, speed))


def drives():
    """(name, seed, snr or None, car, drive, fs, speed) of every drive of the study."""
    for name, car in paper_cars().items():
        for snr in (20.0, None):
            for seed in (1, 2):
                drive = simulate_drive(
                    car, "C", seed, speed=20.0, duration=60.0, fs=500.0, snr_db=snr
                )
                yield name, seed, snr, car, drive, 500.0, 20.0
    for kind in ("bilinear", "table"):
        for seed in (1, 2, 3):
            car = random_car(np.random.default_rng(seed), kind)
            drive = simulate_drive(car, "C", seed, speed=15.0, duration=40.0, fs=200.0, snr_db=20.0)
            yield f"random-{kind}", seed, 20.0, car, drive, 200.0, 15.0


def rows():
    """One row per drive and way of telling the car."""
    out = []
    for name, seed, snr, car, drive, fs, speed in drives():
        obs = observation_set(drive.sensors, "full")
        ways = {
            "linearised": dict(params=car.params()),
            "file": dict(vehicle=car, preview=False),
            "file-preview": dict(vehicle=car),
        }
        for how, told in ways.items():
            start = time.perf_counter()
            est = KalmanRoadEstimator("full", **told).fit(obs, speed)
            seconds = time.perf_counter() - start
            macs = band_mac(drive.roads, est.road_, fs, speed)
            row = {
                "drive": name,
                "seed": seed,
                "snr_db": "clean" if snr is None else snr,
                "told": how,
            }
            row.update({f"band_mac_{w}": round(float(m), 5) for w, m in zip(WHEELS, macs)})
            row["band_mac_worst"] = round(float(np.min(macs)), 5)
            row["seconds"] = round(seconds, 2)
            out.append(row)
            print(row, flush=True)
    return out


def main(path="docs/nonlinear/nonlinear_cars.csv"):
    """Run every drive and write the table to ``path``."""
    with one_blas_thread():
        table = rows()
    write_table(table, path, markdown=False)


if __name__ == "__main__":
    main(*sys.argv[1:2])
