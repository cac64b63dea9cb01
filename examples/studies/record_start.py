"""How far into a record the smoother's start-up reaches: the estimate's error by time from the
record's start, which :func:`roadss.network.fusion.pass_profiles` leaves out (``record_margin``).

The paper's car told, class C, at a constant 10 and 20 m/s, 60 s at 200 Hz, the car in motion
at the first sample (``simulate_drive``'s run-up), seeds 1-3, without noise and at 20 dB: per
window of time from the start, the rms error of the four wheels' roads in the 4-50 m band
over the true road's in that band, for the estimate as ``estimate_road`` makes it (with the
wheelbase preview) and for the exact smoother alone.

    python examples/studies/record_start.py [out]
"""

import json
import sys
from pathlib import Path

import numpy as np

from roadss.core.files import write_text
from roadss.core.metrics import band_limit
from roadss.estimate import KalmanRoadEstimator
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template

FS = 200.0  # [Hz]
SPEEDS = (10.0, 20.0)  # [m/s]
SEEDS = (1, 2, 3)
WINDOWS = ((0.0, 2.0), (2.0, 4.0), (4.0, 8.0), (8.0, 52.0))  # [s] from the record's start
BAND = (4.0, 50.0)  # [m]


def _errors(car, drive, speed, sensors, preview) -> list:
    """The relative band error [-] per window of ``WINDOWS``."""
    obs = observation_set(sensors, "full")
    est = KalmanRoadEstimator("full", vehicle=car, preview=preview).fit(obs, speed)
    error = band_limit(est.road_ - drive.roads, FS, speed, BAND)
    road = band_limit(drive.roads, FS, speed, BAND)
    out = []
    for a, b in WINDOWS:
        at = slice(int(a * FS), int(b * FS))
        out.append(float(np.sqrt(np.mean(error[:, at] ** 2) / np.mean(road[:, at] ** 2))))
    return out


def main(out="docs/network_survey"):
    """Measure as the module says; write ``out``/record_start.json."""
    car = vehicle_template("full")
    rows = []
    for speed in SPEEDS:
        for seed in SEEDS:
            drive = simulate_drive(car, "C", seed, speed=speed, duration=60.0, fs=FS)
            for noise in ("none", "20 dB"):
                sensors = drive.sensors
                if noise != "none":
                    sensors = sensors.with_noise(20.0, random_state=seed)
                for preview in (True, False):
                    rows.append(
                        {
                            "speed_m_per_s": speed,
                            "seed": seed,
                            "noise": noise,
                            "estimate": "with the preview" if preview else "exact smoother",
                            "error_by_window": _errors(car, drive, speed, sensors, preview),
                        }
                    )
    summary = {"windows_s": [list(w) for w in WINDOWS], "band_m": list(BAND), "rows": rows}
    ranges = {}
    for noise in ("none", "20 dB"):
        for estimate in ("with the preview", "exact smoother"):
            chosen = [
                r["error_by_window"]
                for r in rows
                if (r["noise"], r["estimate"]) == (noise, estimate)
            ]
            ranges[f"{estimate}, noise {noise}"] = [
                [float(np.min(c)), float(np.max(c))] for c in np.array(chosen).T
            ]
    summary["range_by_window"] = ranges
    write_text(Path(out) / "record_start.json", json.dumps(summary, indent=2) + "\n")
    print(json.dumps(ranges, indent=1))
    return summary


if __name__ == "__main__":
    main(*sys.argv[1:])
