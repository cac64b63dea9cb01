"""Matplotlib figures. Each function returns a ``matplotlib.figure.Figure`` (no pyplot state)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .modal import frequency_response

__all__ = ["bode_figure"]


def bode_figure(models, output: str = "body_disp", freqs_hz=None) -> Figure:
    """Bode diagram (magnitude and phase) of ``output`` per metre of road, one curve per model.

    Like the paper's Fig. 8: every wheel of a model is driven by the same road elevation.

    Parameters
    ----------
    models : sequence of VehicleModel
        Models to compare.
    output : str
        Output name present in every model (default ``"body_disp"``, heave at the CG).
    freqs_hz : array_like, optional
        Frequencies [Hz]; default 200 log-spaced points over 0.1-50 Hz.
    """
    f = np.logspace(-1, np.log10(50), 200) if freqs_hz is None else np.asarray(freqs_hz, float)
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax_mag, ax_ph = fig.subplots(2, 1, sharex=True)
    for model in models:
        h = frequency_response(model, output, f)
        ax_mag.loglog(f, np.abs(h), label=f"{model.name} ({model.n_dof} DOF)")
        ax_ph.semilogx(f, np.degrees(np.unwrap(np.angle(h))))
    ax_mag.set_ylabel(f"|{output}| per m of road")
    ax_mag.set_title(f"Road elevation to {output} (all wheels in phase)")
    ax_mag.grid(True, which="both", alpha=0.3)
    ax_mag.legend()
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_xlabel("frequency [Hz]")
    ax_ph.grid(True, which="both", alpha=0.3)
    return fig
