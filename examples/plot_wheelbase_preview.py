"""
The rear wheels roll over the front wheels' road
================================================

A full car's rear wheels meet every bump the front wheels met, a wheelbase later. The
road-augmented Kalman model cannot say so (a delay has no finite state), so the exact RTS
smoother estimates the four wheel roads as if they were independent; the wheelbase-preview
smoother (:mod:`roadss.filter.preview`, the default) lets both axles' responses tell every
wheel's road. Here the car drives 60 s over a class C road at 20 dB, once at a constant 20 m/s
and once accelerating from 10 to 25 m/s, where the delay changes along the drive and the
preview is solved by conjugate gradients. The figure shows the error of the rear left road at
the wavelengths the car carries (1-50 m).
"""

import matplotlib.pyplot as plt
import numpy as np

import roadss
from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.io.sensors import SensorData, observation_set
from roadss.road import paper_excitation
from roadss.simulation.linear import simulate

fs = 200.0
t = np.arange(int(60 * fs) + 1) / fs
drives = {
    "constant 20 m/s": np.full(t.size, 20.0),
    "accelerating 10 to 25 m/s": 10.0 + 15.0 * t / t[-1],
}
fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), layout="constrained")
for ax, (label, speed) in zip(axes, drives.items()):
    exc = paper_excitation("C", speed=speed, fs=fs, random_state=4)
    result = simulate(roadss.full_car(), exc.time, exc.inputs)
    sensors = SensorData.from_simulation(result, speed=speed).with_noise(20.0, random_state=5)
    obs = observation_set(sensors, "full")
    print(label)
    for preview, style in ((False, ":"), (True, "-")):
        est = KalmanRoadEstimator("full", preview=preview).fit(obs, speed)
        macs = [
            mac(band_limit(e, fs, speed.mean()), band_limit(r, fs, speed.mean()))
            for e, r in zip(est.road_, exc.inputs)
        ]
        name = "wheelbase preview" if preview else "independent wheel roads"
        print(f"  {name:24} band MAC fl fr rl rr: " + "  ".join(f"{m:.4f}" for m in macs))
        error = band_limit(est.road_[2], fs, speed.mean()) - band_limit(
            exc.inputs[2], fs, speed.mean()
        )
        window = (t >= 20) & (t <= 40)
        ax.plot(
            t[window], 1e3 * error[window], style, lw=1, label=f"{name} (band MAC {macs[2]:.4f})"
        )
    ax.set(
        title=f"{label}: error of the rear left road, wavelengths 1-50 m",
        xlabel="time [s]",
        ylabel="error [mm]",
    )
    ax.legend(fontsize=8, loc="upper right")
plt.show()
