"""
Estimate the road from your own sensor CSV
==========================================

A sensor CSV has columns ``time`` (s), ``body_acc`` (m/s^2, heave at the centre of gravity),
``defl_fl``, ``defl_fr``, ``defl_rl``, ``defl_rr`` (m, body corner minus wheel), and optionally
``pitch_acc``, ``roll_acc``, ``wheel_acc_*``. Here one is simulated and written, then read back
as a user's file would be, estimated, classified and rated by IRI — what ``roadss estimate
sensors.csv --speed 15 --out result`` does.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import roadss
import roadss.workflows.plotting
from roadss.road import iri

folder = Path(tempfile.mkdtemp())
drive = roadss.paper_excitation("D", speed=15.0, duration=60.0, fs=200.0, random_state=11)
sim = roadss.SensorData.from_simulation(
    roadss.simulate(roadss.full_car(), drive.time, drive.inputs)
)
sim.with_noise(15.0, random_state=2).to_csv(folder / "sensors.csv")

sensors = roadss.read_sensor_csv(folder / "sensors.csv")  # validates columns, NaN, time steps
estimate = roadss.estimate_road(sensors, speed=15.0, model="full", method="rts")
written = estimate.write(folder / "result")  # profile.csv, ..., profile.erd, report.png
print((folder / "result" / "summary.json").read_text()[:1500])

true_iri = [iri(track - track.mean(), 15.0 / 200.0).iri for track in drive.inputs]
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
ax.plot(
    estimate.distance,
    1e3 * (drive.inputs[0] - drive.inputs[0].mean()),
    color="k",
    lw=1,
    label="real, front left",
)
ax.plot(estimate.distance, 1e3 * estimate.roads[0], "--", label="RTS estimate")
ax.set_xlim(200, 300)
ax.set_xlabel("distance [m]")
ax.set_ylabel("elevation [mm]")
ax.set_title(
    f"class {estimate.road_class} (true D); IRI {estimate.summary()['iri']:.2f} m/km "
    f"(true {sum(true_iri) / 4:.2f} m/km)"
)
ax.legend()

# %%
# The road report that ``roadss estimate`` writes as ``report.png``: the estimated profiles, the
# IRI of every 100 m against the FHWA's condition bands, the ISO class of each segment.
report = roadss.workflows.plotting.report_figure(estimate)
