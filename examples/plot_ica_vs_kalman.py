"""
ICA vs Kalman filter vs RTS smoother
====================================

The same full-car drive (class C, 15 m/s, +40 % payload, 5 dB SNR on every sensor), three
estimators: RoadICA, the causal Kalman filter and the RTS smoother on the road-augmented full
car, the last also with the payload identified by likelihood.
"""

import matplotlib.pyplot as plt
import numpy as np

import roadss
from roadss.core.metrics import compare
from roadss.vehicle import FullCarParams, scale_sprung_mass

drive = roadss.paper_excitation("C", speed=15.0, duration=40.0, fs=200.0, random_state=8)
real_car = roadss.full_car(scale_sprung_mass(FullCarParams(), 1.4))
sensors = roadss.SensorData.from_simulation(
    roadss.simulate(real_car, drive.time, drive.inputs)
).with_noise(5.0, random_state=1)
obs = roadss.observation_set(sensors, "full")
truth = drive.inputs - drive.inputs.mean(axis=1, keepdims=True)

estimates = {
    "ICA": roadss.RoadICA("full").fit(obs).road_,
    "Kalman filter": roadss.KalmanRoadEstimator("full", smoother=False).fit(obs, speed=15.0).road_,
    "RTS smoother": roadss.KalmanRoadEstimator("full").fit(obs, speed=15.0).road_,
    "RTS + payload identified": roadss.KalmanRoadEstimator("full", identify="payload")
    .fit(obs, speed=15.0)
    .road_,
}

fig, axes = plt.subplots(len(estimates), 1, figsize=(9, 9), sharex=True, layout="constrained")
window = (drive.time >= 10) & (drive.time <= 20)
for ax, (name, road) in zip(axes, estimates.items()):
    road = road - road.mean(axis=1, keepdims=True)
    macs = compare(truth, road, fs=200.0, speed=15.0, band_m=(1, 50))["mac"]
    ax.plot(drive.time[window], 1e3 * truth[0, window], color="k", lw=1.2, label="real, front left")
    ax.plot(drive.time[window], 1e3 * road[0, window], "--", label=name)
    ax.set_title(f"{name}: band MAC per wheel (fl, fr, rl, rr) {np.round(macs, 3)}", fontsize=9)
    ax.set_ylabel("elevation [mm]")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
axes[-1].set_xlabel("time [s]")
