"""The road level from the spectrum against a first smoother pass, on random drives and cars.

For each drive (a random car, class, speed, sample rate and noise level; the paper's car with
every mass, spring, damper and tyre rate scaled by 0.7-1.4) it fits the full-car RTS smoother
twice with the car known: with its default road level (``road_class="auto"``: the Whittle fit
of the measurements' spectrum, :func:`roadss.filter.road_level.road_level`) and with the level
a first pass reads (the smoother with the class-C prior on the record decimated to 200 Hz, its
road's class fit). It writes, beside ``docs/road_level/``, one row per drive: the true roads'
level (their class fit), both levels, and the per-wheel band MAC (1-50 m) of both final roads.

A second table (``models``) does the same for every model and both Kalman methods on the
comparison's drives (the paper's car at 15 m/s, 200 Hz; classes A, C, E; clean, 20 dB, 5 dB
and 5 dB with +40 % payload), the first pass on the record itself, the band MAC of the mean
of the roads.

A third (``varying``) compares them at varying speed (a smooth change between two random
speeds over 60 s), where the first pass fits its road's class on the distance grid and the
spectral level adds the likelihoods of 10 s pieces.

    python examples/studies/road_level.py [n_drives] [out.csv]
    python examples/studies/road_level.py models [out.csv]
    python examples/studies/road_level.py varying [n_drives] [out.csv]
"""

import csv
import dataclasses
import sys

import numpy as np

from roadss.core.files import atomic_path
from roadss.core.metrics import compare
from roadss.core.registry import MODEL_NAMES
from roadss.core.resampling import decimate
from roadss.core.threads import one_blas_thread
from roadss.estimate import KalmanRoadEstimator
from roadss.identify import scaled_vehicle
from roadss.io.sensors import SensorData, observation_set
from roadss.road.distance import along_distance
from roadss.road.excitation import paper_excitation, reduced_inputs
from roadss.road.iso8608 import ESTIMATE_BAND, class_gd_n0, classify_roads
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.simulation.scenario import DriveSettings, drive
from roadss.vehicle import vehicle_template
from roadss.vehicle.models import build_model

FACTORS = (
    "mu_front",
    "mu_rear",
    "ks_front",
    "ks_rear",
    "cs_front",
    "cs_rear",
    "kt_front",
    "kt_rear",
    "payload",
)


def first_pass_level(obs, car, fs, speed):
    """The level a first pass reads: class-C smoother at about 200 Hz, its road's class fit
    (on the distance grid at varying speed)."""
    q = max(1, int(fs // 200))
    if q > 1:
        signals = decimate(obs.signals, q, fs, 0.95 * fs / (2 * q))
        obs = dataclasses.replace(obs, time=obs.time[::q][: signals.shape[1]], signals=signals)
        speed = speed if np.ndim(speed) == 0 else speed[::q][: signals.shape[1]]
    est = KalmanRoadEstimator("full", vehicle=car, road_class="C").fit(obs, speed)
    dx, roads = along_distance(est.road_, fs / q, speed)
    return classify_roads(roads, dx, band=ESTIMATE_BAND).gd_n0


def both_levels(obs, car, fs, speed, roads):
    """The default fit's level (the spectrum's), the first pass's, and the per-wheel band MACs
    (1-50 m, at the mean speed) of the final roads with each."""
    spectral = KalmanRoadEstimator("full", vehicle=car).fit(obs, speed)
    level = first_pass_level(obs, car, fs, speed)
    first = KalmanRoadEstimator("full", vehicle=car, gd_n0=level).fit(obs, speed)
    mean = float(np.mean(speed))
    mac_s, mac_f = (
        compare(roads, e.road_, fs, mean, (1.0, 50.0))["mac"] for e in (spectral, first)
    )
    return spectral.gd_n0_, level, mac_s, mac_f


def varying(n_drives=20, out="docs/road_level/varying.csv"):
    """Both levels and both final roads on drives at varying speed (a smooth change between
    two random speeds of 6-32 m/s over 60 s) of random cars."""
    one_blas_thread()
    rng = np.random.default_rng(2027)
    rows = []
    for k in range(n_drives):
        road_class = str(rng.choice(list("ABCDE")))
        fs = float(rng.choice([200.0, 500.0]))
        snr = float(rng.choice([10.0, 20.0, 40.0]))
        v0, v1 = sorted(rng.uniform(6.0, 32.0, 2))
        car = scaled_vehicle(vehicle_template("full"), dict(zip(FACTORS, rng.uniform(0.7, 1.4, 9))))
        t = np.arange(int(60.0 * fs) + 1) / fs
        speed = v0 + (v1 - v0) * (0.5 - 0.5 * np.cos(np.pi * t / t[-1]))
        road = paper_excitation(road_class, speed=speed, fs=fs, random_state=k + 1)
        response = simulate(build_model("full", car.params()), road.time, road.inputs)
        sensors = SensorData.from_simulation(response, speed=speed).with_noise(snr, k + 1)
        obs = observation_set(sensors, "full")
        spectral, level, mac_s, mac_f = both_levels(obs, car, fs, speed, road.inputs)
        row = {
            "class": road_class,
            "speed_from": v0,
            "speed_to": v1,
            "fs": fs,
            "snr_db": snr,
            "class_gd": class_gd_n0(road_class),
            "spectral_gd": spectral,
            "first_pass_gd": level,
            "mac_min_spectral": mac_s.min(),
            "mac_min_first_pass": mac_f.min(),
        }
        rows.append(row)
        print(row, flush=True)
    write_rows(rows, out)


def main(n_drives=40, out="docs/road_level/road_level.csv"):
    """Both levels and both final roads on ``n_drives`` random drives of random cars."""
    one_blas_thread()
    rng = np.random.default_rng(2026)
    rows = []
    for k in range(n_drives):
        road_class = str(rng.choice(list("ABCDE")))
        speed = float(rng.choice([8.0, 12.0, 20.0, 30.0]))
        fs = float(rng.choice([200.0, 500.0, 1000.0]))
        snr = float(rng.choice([10.0, 20.0, 40.0]))
        car = scaled_vehicle(vehicle_template("full"), dict(zip(FACTORS, rng.uniform(0.7, 1.4, 9))))
        drive = simulate_drive(
            car, road_class, k + 1, speed=speed, duration=60.0, fs=fs, snr_db=snr
        )
        obs = observation_set(drive.sensors, "full")
        spectral, level, mac_s, mac_f = both_levels(obs, car, fs, speed, drive.roads)
        row = {
            "class": road_class,
            "speed": speed,
            "fs": fs,
            "snr_db": snr,
            "true_gd": classify_roads(drive.roads, speed / fs, band=ESTIMATE_BAND).gd_n0,
            "spectral_gd": spectral,
            "first_pass_gd": level,
            "mac_min_spectral": mac_s.min(),
            "mac_mean_spectral": mac_s.mean(),
            "mac_min_first_pass": mac_f.min(),
            "mac_mean_first_pass": mac_f.mean(),
        }
        rows.append(row)
        print(
            " ".join(
                f"{key}={value:.5g}" if isinstance(value, float) else f"{key}={value}"
                for key, value in row.items()
            ),
            flush=True,
        )
    write_rows(rows, out)
    err_s = np.array([np.log(r["spectral_gd"] / r["true_gd"]) for r in rows])
    err_f = np.array([np.log(r["first_pass_gd"] / r["true_gd"]) for r in rows])
    d_min = np.array([r["mac_min_spectral"] - r["mac_min_first_pass"] for r in rows])
    for name, err in (("spectral", err_s), ("first pass", err_f)):
        worst = err[np.argmax(abs(err))]
        print(f"level error (ln), {name}: median {np.median(err):+.3f}, worst {worst:+.3f}")
    print(
        f"worst-wheel MAC, spectral - first pass: median {np.median(d_min):+.2e}, "
        f"min {d_min.min():+.2e}, max {d_min.max():+.2e}"
    )


def write_rows(rows, out):
    """The rows as a CSV file, written atomically."""
    with atomic_path(out) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def models(out="docs/road_level/models.csv"):
    """Both levels for every model and Kalman method on the comparison's drives."""
    one_blas_thread()
    settings = DriveSettings()
    rows = []
    for model in MODEL_NAMES:
        for method in ("rts", "kalman"):
            for road_class in ("A", "C", "E"):
                for snr, mass in ((None, 1.0), (20.0, 1.0), (5.0, 1.0), (5.0, 1.4)):
                    sensors, inputs = drive(road_class, 1, settings, mass, snr)
                    obs = observation_set(sensors, model)
                    truth = inputs if model == "full" else reduced_inputs(inputs, model)
                    smoother = method == "rts"
                    spectral = KalmanRoadEstimator(model, smoother=smoother).fit(obs, 15.0)
                    first = KalmanRoadEstimator(model, road_class="C").fit(obs, 15.0)
                    level = classify_roads(first.road_, 15.0 / settings.fs).gd_n0
                    old = KalmanRoadEstimator(model, smoother=smoother, gd_n0=level).fit(obs, 15.0)
                    mac = [
                        float(
                            np.mean(compare(truth, e.road_, settings.fs, 15.0, (1.0, 50.0))["mac"])
                        )
                        for e in (spectral, old)
                    ]
                    row = {
                        "model": model,
                        "method": method,
                        "class": road_class,
                        "snr_db": "none" if snr is None else snr,
                        "mass_factor": mass,
                        "spectral_over_first_pass": spectral.gd_n0_ / level,
                        "mac_spectral": mac[0],
                        "mac_first_pass": mac[1],
                    }
                    rows.append(row)
                    print(row, flush=True)
    write_rows(rows, out)


if __name__ == "__main__":
    if sys.argv[1:2] == ["models"]:
        models(*sys.argv[2:3])
    elif sys.argv[1:2] == ["varying"]:
        varying(*map(int, sys.argv[2:3]), *sys.argv[3:4])
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 40, *sys.argv[2:3])
