"""
The paper's ICA estimator on a full-car drive
=============================================

The full car drives at 15 m/s over a class C road; the quarter-car and pitch-model observation
sets feed :class:`roadss.estimate.road_ica.RoadICA`. The paper-literal variant (ICA on
deflection and chassis acceleration) fails; the default (body displacement, model-based
resolution) works.
"""

import matplotlib.pyplot as plt

import roadss
from roadss.core.metrics import compare
from roadss.road import reduced_inputs

drive = roadss.paper_excitation("C", speed=15.0, duration=40.0, fs=200.0, random_state=3)
result = roadss.simulate(roadss.full_car(), drive.time, drive.inputs)
sensors = roadss.SensorData.from_simulation(result)

obs = roadss.observation_set(sensors, "quarter")
truth = reduced_inputs(drive.inputs, "quarter")
truth = truth - truth.mean()
literal = roadss.RoadICA("quarter", variant="paper", resolution="reference").fit(
    obs, reference=truth
)
default = roadss.RoadICA("quarter").fit(obs)

fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True, layout="constrained")
window = drive.time <= 12
for ax, est, title in ((axes[0], literal, "paper-literal"), (axes[1], default, "default")):
    m = compare(truth[0], est.road_[0], fs=200.0, speed=15.0, band_m=(1, 50))["mac"]
    ax.plot(drive.time[window], 1e3 * truth[0, window], label="real (mean of 4 wheels)")
    ax.plot(drive.time[window], 1e3 * est.road_[0, window], "--", label="ICA estimate")
    ax.set_title(f"quarter car, {title}: band MAC {m:.2f}")
    ax.set_ylabel("mm")
axes[0].legend(fontsize=8)
axes[1].set_xlabel("time [s]")
