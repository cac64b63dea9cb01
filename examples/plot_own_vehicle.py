"""
Your own car, with asymmetric dampers
=====================================

Write a vehicle file for a car whose dampers are three times stiffer in rebound than in
compression (500 / 1500 N s/m, the paper's car otherwise), simulate a drive of it, and estimate
the road twice: with the linearised car (each damper at its mean, 1000 N s/m), as an estimator
that knows only linear models would, and with the vehicle file's characteristics. What
``roadss vehicle template``, ``roadss simulate --vehicle car.toml`` and
``roadss estimate --vehicle car.toml`` do on the command line.
"""

import dataclasses
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import roadss
from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.io.sensors import observation_set
from roadss.vehicle import Bilinear, read_vehicle, vehicle_template

folder = Path(tempfile.mkdtemp())
car = vehicle_template("full")
damper = Bilinear(compression=500.0, rebound=1500.0)
car = dataclasses.replace(car, values={**car.values, "cs_front": damper, "cs_rear": damper})
car.write(folder / "car.toml")
print((folder / "car.toml").read_text())
car = read_vehicle(folder / "car.toml")  # what roadss reads: validated, round-trip exact

fs, speed = 500.0, 20.0
drive = roadss.simulate_drive(car, "C", seed=2, speed=speed, duration=60.0, fs=fs, snr_db=20.0)
obs = observation_set(drive.sensors, "full")
linearised = KalmanRoadEstimator("full", params=car.params()).fit(obs, speed)
aware = KalmanRoadEstimator("full", vehicle=car).fit(obs, speed)


def centred(x):
    return x - x.mean(axis=-1, keepdims=True)


truth = centred(drive.roads)
for name, est in (("linearised car", linearised), ("vehicle file", aware)):
    band = mac(band_limit(truth, fs, speed), band_limit(centred(est.road_), fs, speed))
    print(f"{name:>15}: band MAC per wheel", np.round(band, 3))

distance = speed * drive.sensors.time
window = (distance > 300) & (distance < 340)
fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), layout="constrained", sharex=True)
axes[0].plot(distance[window], 1e3 * truth[0, window], "k", lw=1.2, label="real road")
axes[0].plot(
    distance[window], 1e3 * centred(linearised.road_)[0, window], lw=1, label="linearised car"
)
axes[0].plot(distance[window], 1e3 * centred(aware.road_)[0, window], lw=1, label="vehicle file")
axes[0].set_ylabel("front left [mm]")
axes[0].legend(loc="upper right", fontsize=8)
axes[0].set_title("bilinear dampers 3:1, class C, 20 m/s, SNR 20 dB")
for est, label in ((linearised, "linearised car"), (aware, "vehicle file")):
    error = band_limit(centred(est.road_) - truth, fs, speed)[0]
    axes[1].plot(distance[window], 1e3 * error[window], lw=1, label=label)
axes[1].set_ylabel("error, 1-50 m band [mm]")
axes[1].set_xlabel("distance [m]")
axes[1].legend(loc="upper right", fontsize=8)
plt.show()
