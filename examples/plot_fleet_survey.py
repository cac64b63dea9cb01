"""
From a small fleet to each segment's IRI
========================================

Simulate a fleet with a known answer (a 2.5 km synthetic network, three cars, six drives with
1 Hz GPS at 3 m), survey it as ``roadss map build`` does (each drive map-matched, its road
estimated with its car's vehicle file, each covered 100 m segment's IRI), keep the passes in a
fleet store, and print the worst segments with their intervals beside the true MRI. What
``roadss simulate fleet`` and ``roadss map build`` do on the command line.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from roadss.network.fleet import simulate_fleet
from roadss.network.referencing import segments
from roadss.network.store import add_passes, create_store, read_store
from roadss.workflows.survey import read_manifest, survey

folder = Path(tempfile.mkdtemp())
fleet = simulate_fleet(
    folder / "fleet", km=2.5, n_vehicles=3, n_drives=6, n_periods=1, random_state=4, snr_db=20.0
)
print(fleet.manifest[["drive", "vehicle", "length", "duration"]])

table = segments(fleet.network, 100.0)
drives, passes = survey(read_manifest(folder / "fleet" / "manifest.csv"), fleet.network, table)
create_store(folder / "network.gpkg", fleet.network, 100.0, "month")
add_passes(folder / "network.gpkg", drives, passes)
print(passes["excluded"].replace("", "kept").value_counts())

# %%
# The worst segments, with their 95 % intervals and the true MRI
# --------------------------------------------------------------
key = ["road_id", "segment", "direction", "period"]
store = read_store(folder / "network.gpkg")
seg = pd.DataFrame(store.segments.drop(columns="geometry")).merge(
    pd.DataFrame(fleet.truth.drop(columns="geometry"))[key + ["mri"]],
    on=key,
    suffixes=("", "_true"),
)
worst = seg.sort_values("mri", ascending=False).head(10)
print(worst[key[:3] + ["mri_passes", "mri", "mri_low", "mri_high", "mri_true"]].round(2))
error = seg["mri"] / seg["mri_true"] - 1
print(f"{len(seg)} segments: median |error| {100 * np.median(np.abs(error)):.1f} %")

fig, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
several = seg["mri_passes"] >= 2
ax.errorbar(
    seg.loc[several, "mri_true"],
    seg.loc[several, "mri"],
    yerr=[
        seg.loc[several, "mri"] - seg.loc[several, "mri_low"],
        seg.loc[several, "mri_high"] - seg.loc[several, "mri"],
    ],
    fmt="o",
    ms=4,
    capsize=2,
    label="two passes or more: mean and 95 % interval",
)
ax.plot(seg.loc[~several, "mri_true"], seg.loc[~several, "mri"], "x", label="one pass")
top = float(seg[["mri", "mri_true"]].max().max()) * 1.05
ax.plot([0, top], [0, top], "k:", lw=1, label="estimate = truth")
ax.set(
    xlabel="true MRI per 100 m [m/km]", ylabel="surveyed MRI [m/km]", xlim=(0, top), ylim=(0, top)
)
ax.legend(loc="upper left", fontsize=8)
ax.set_title("Each segment and direction of a simulated fleet survey")
