"""The paper's studies: Table 2 (natural frequencies) and the reproduction driver."""

from __future__ import annotations

from pathlib import Path

from .files import save_figure, write_table
from .modal import PAPER_TABLE2_HZ, modal_analysis
from .models import MODEL_NAMES, build_model
from .plotting import bode_figure

__all__ = ["table2", "reproduce"]


def table2() -> list:
    """The paper's Table 2 beside ours: one row per model and mode.

    Columns: ``model``, ``mode`` (F1...), ``label``, ``damped_hz``, ``undamped_hz``,
    ``damping_ratio``, ``paper_hz``, ``rel_diff`` ((damped - paper) / paper). The paper's
    frequencies are matched to ours in ascending order.
    """
    rows = []
    for name in MODEL_NAMES:
        modes = modal_analysis(build_model(name))
        paper = PAPER_TABLE2_HZ[name]
        for k in range(len(modes.damped_hz)):
            fd = float(modes.damped_hz[k])
            rows.append({
                "model": name,
                "mode": f"F{k + 1}",
                "label": modes.mode_labels[k],
                "damped_hz": fd,
                "undamped_hz": float(modes.undamped_hz[k]),
                "damping_ratio": float(modes.damping_ratio[k]),
                "paper_hz": paper[k],
                "rel_diff": (fd - paper[k]) / paper[k],
            })
    return rows


def reproduce(out, quick: bool = False) -> list:
    """Write the reproduction's tables and figures into ``out``; return the written paths.

    Parameters
    ----------
    out : str or Path
        Output folder (created if missing).
    quick : bool
        Reduced version (fewer seeds, shorter records).
    """
    out = Path(out)
    written = list(write_table(table2(), out / "table2.csv"))
    fig = bode_figure([build_model(m) for m in MODEL_NAMES])
    written.append(save_figure(fig, out / "fig08_bode.png"))
    return written
