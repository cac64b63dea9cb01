"""
Natural frequencies and Bode diagrams of the four vehicle models
================================================================

The quarter car (2 DOF), the pitch and roll half cars (4 DOF) and the full car (7 DOF) are
built from the paper's Appendix A. Their modes reproduce the paper's Table 2 for the reduced
models; the full car's body modes differ from the printed ones (see the modal page).
"""

import matplotlib.pyplot as plt
import numpy as np

import roadss
from roadss.workflows.plotting import bode_figure

models = [roadss.build_model(name) for name in roadss.MODEL_NAMES]
for model in models:
    modes = roadss.modal_analysis(model)
    print(
        f"{model.name:8s}",
        ", ".join(f"{f:.2f} Hz ({label})" for f, label in zip(modes.damped_hz, modes.mode_labels)),
    )

# %%
# Heave transmissibility: body displacement per metre of road, all wheels in phase.
fig = bode_figure(models)

# %%
# Mode shapes of the full car: kinetic-energy share of each coordinate per mode.
full = roadss.full_car()
modes = roadss.modal_analysis(full)
energy = full.mass_matrix.diagonal()[:, None] * modes.mode_shapes**2
energy /= energy.sum(axis=0)
fig2, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
im = ax.imshow(energy.T, cmap="viridis", vmin=0, vmax=1, aspect="auto")
for k in range(full.n_dof):  # the share in each cell, readable at the published size
    for i in range(full.n_dof):
        if energy[i, k] >= 0.05:
            color = "k" if energy[i, k] > 0.6 else "w"
            ax.text(i, k, f"{energy[i, k]:.2f}", ha="center", va="center", fontsize=9, color=color)
ax.set_yticks(
    range(full.n_dof),
    [
        f"F{k + 1}  {f:.2f} Hz  {lab}"
        for k, (f, lab) in enumerate(zip(modes.damped_hz, modes.mode_labels))
    ],
    fontsize=9,
)
ax.set_xticks(range(full.n_dof), full.dof_names, fontsize=9)
ax.set_xlabel("coordinate")
fig2.colorbar(im, ax=ax, label="share of the mode's kinetic energy")
ax.set_title("Full car: which coordinate moves in which mode")
print("largest share per mode:", np.round(energy.max(axis=0), 2))
