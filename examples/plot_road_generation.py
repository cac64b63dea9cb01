"""
ISO 8608 roads: generation, PSD and class identification
========================================================

Two generators — spectral synthesis and the shaping filter of the paper's Eq. 10 (ISO form) —
give the ISO displacement PSD Gd(n) = Gd(n0) (n / n0)^-2; the class fit recovers the class.
The paper's literal filter sits 2.5 times above the ISO level.
"""

import matplotlib.pyplot as plt
import numpy as np

from roadss.road import class_gd_n0, classify_road, generate_road, iri, iso_psd, road_psd

fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
for i, road_class in enumerate("ACE"):
    for method, style in (("spectral", "-"), ("shaping", "--"), ("shaping-paper", ":")):
        profile = generate_road(road_class, 2000.0, 0.05, random_state=i, method=method)
        n, g = road_psd(profile.elevation, profile.dx)
        fit = classify_road(profile.elevation, profile.dx)
        ax.loglog(
            n,
            g,
            style,
            color=f"C{i}",
            lw=1,
            label=f"{road_class} {method}: fitted {fit.road_class}, "
            f"IRI {iri(profile.elevation, 0.05).iri:.1f} m/km",
        )
    n = np.logspace(-2, 1, 50)
    ax.loglog(n, iso_psd(n, class_gd_n0(road_class)), color="k", lw=0.8)
ax.set_xlabel("spatial frequency n [cycles/m]")
ax.set_ylabel("Gd(n) [m$^3$]")
ax.set_title("Welch PSD of generated profiles; black: ISO 8608 class means")
ax.legend(fontsize=6)
ax.grid(True, which="both", alpha=0.3)
