"""
A drive at varying speed
========================

A car accelerates from 8 to 22 m/s over 60 s on a class C road. Its sensors record the speed with
the accelerations and deflections (the CSV's optional ``speed`` column). The road is estimated in
time, as the car felt it, and placed in distance by the integral of the measured speed; class and
IRI come from the estimate resampled to a uniform distance grid. Reading the same data as a
constant-speed drive at the mean speed puts the road in the wrong place.
"""

import matplotlib.pyplot as plt
import numpy as np

import roadss
from roadss.core.metrics import compare

fs = 200.0
t = np.arange(int(60 * fs) + 1) / fs
speed = 8.0 + 14.0 * t / t[-1]  # m/s, per sample
drive = roadss.paper_excitation("C", speed=speed, fs=fs, random_state=3)
sensors = roadss.SensorData.from_simulation(
    roadss.simulate(roadss.full_car(), drive.time, drive.inputs), speed=speed
).with_noise(20.0, random_state=4)

measured = roadss.estimate_road(sensors, model="full", method="rts")  # speed from the sensors
assumed = roadss.estimate_road(sensors, float(speed.mean()), model="full", method="rts")
print(measured.summary())

# Front-left wheel: it stands at distance + wheelbase on the left track.
dx = 0.05
grid = np.arange(drive.wheelbase + 5.0, drive.wheelbase + measured.distance[-1] - 5.0, dx)
true = np.interp(grid, drive.left.distance, drive.left.elevation)
true -= true.mean()


def on_grid(est):
    road = np.interp(grid, est.distance + drive.wheelbase, est.roads[0])
    return road - road.mean()


def band_mac(road):
    return compare(true, road, fs=1 / dx, speed=1.0, band_m=(1.0, 50.0))["mac"]


fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8, 5.5), layout="constrained", height_ratios=(1, 2))
ax0.plot(t, speed, color="k")
ax0.set_xlabel("time [s]")
ax0.set_ylabel("speed [m/s]")
ax0.set_title(
    f"{measured.summary()['distance_m']:.0f} m at {speed.min():.0f}-{speed.max():.0f} m/s, "
    f"class {measured.road_class} (true C)"
)
ax1.plot(grid, 1e3 * true, color="k", lw=1.2, label="real, front left")
ax1.plot(
    grid,
    1e3 * on_grid(measured),
    "--",
    label=f"RTS, measured speed (band MAC {band_mac(on_grid(measured)):.3f})",
)
ax1.plot(
    grid,
    1e3 * on_grid(assumed),
    ":",
    label=f"RTS, mean speed assumed (band MAC {band_mac(on_grid(assumed)):.2f})",
)
ax1.set_xlim(600, 660)
ax1.set_xlabel("distance [m]")
ax1.set_ylabel("elevation [mm]")
ax1.legend(loc="lower left", fontsize=8)
plt.show()
