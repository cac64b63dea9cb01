"""
From a data logger's MDF4 file to the road
==========================================

A logger records in its own names and units, each sensor at its own rate, on its own clock: here
an IMU at 500 Hz (``AccZ_Body``, in g), suspension potentiometers at 250 Hz (``SuspTravel_FL``
..., in mm) and GPS speed at 10 Hz (km/h), with a time base that starts at 100 s. A channel map
says which is which; ``read_log`` converts the units, brings the channels onto the IMU's time
base and keeps the logger's clock, so the road joins back to the log. What ``roadss estimate
drive.mf4 --channels map.toml --out result`` does.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from asammdf import MDF, Signal

import roadss
from roadss.io.logs import read_channel_map, read_log

folder = Path(tempfile.mkdtemp())
drive = roadss.simulate_drive(road_class="D", seed=3, speed=15.0, duration=40.0, fs=500.0)
t = 100.0 + drive.sensors.time  # the logger's clock
log = MDF(version="4.10")
log.append([Signal(drive.sensors["body_acc"] / 9.80665, t, name="AccZ_Body", unit="g")])
for corner in ("fl", "fr", "rl", "rr"):
    travel = 1e3 * drive.sensors[f"defl_{corner}"][::2]  # 250 Hz, mm
    log.append([Signal(travel, t[::2], name=f"SuspTravel_{corner.upper()}", unit="mm")])
log.append([Signal(np.full(t[::50].size, 54.0), t[::50], name="GPS_Speed", unit="km/h")])
log.save(folder / "drive.mf4", overwrite=True)
log.close()

(folder / "map.toml").write_text(
    "[channels]\n"
    'body_acc = "AccZ_Body"\n'
    + "".join(f'defl_{c} = "SuspTravel_{c.upper()}"\n' for c in ("fl", "fr", "rl", "rr"))
    + 'speed = "GPS_Speed"\n'
)
sensors, report = read_log(folder / "drive.mf4", read_channel_map(folder / "map.toml"))
for channel, info in report["channels"].items():
    print(
        f"{channel:>8}: {info['name']} [{info['unit']}] {info['rate_hz']:g} Hz, {info['resampled']}"
    )
print("time base:", report["time_base"], f"{report['fs']:g} Hz from {report['start_time']:.3f} s")

estimate = roadss.estimate_road(sensors)  # the speed comes from the GPS channel
keep = np.isin(np.round(t, 6), np.round(estimate.time, 6))
truth = drive.roads[0, keep] - drive.roads[0, keep].mean()

fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
window = (estimate.time > 120) & (estimate.time < 124)
ax.plot(estimate.time[window], 1e3 * truth[window], "k", lw=1.2, label="real road, front left")
ax.plot(estimate.time[window], 1e3 * estimate.roads[0, window], lw=1, label="estimate")
ax.set_xlabel("logger time [s]")
ax.set_ylabel("elevation [mm]")
ax.set_title(f"class {estimate.road_class}, IRI {estimate.iri['road_fl']:.2f} m/km (front left)")
ax.legend(fontsize=8)
plt.show()
