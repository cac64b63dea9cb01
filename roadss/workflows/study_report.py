"""A study's report: summary tables and figures from its ``results.jsonl``.

The study folder holds one line per scenario (:func:`roadss.workflows.study.run_study`); the
report groups them by class, SNR, payload and estimator, and draws band MAC against SNR and
against payload.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roadss.core.files import save_figure, write_table
from roadss.workflows.study import read_results

__all__ = ["study_report"]


def study_report(folder) -> list:
    """Aggregate a study folder into tables and figures.

    ``summary.csv`` (+ ``.md``: mean, std and quantiles of the band MAC by model x method x SNR x
    mass x class), ``results.csv`` (every row), and figures ``mac_vs_snr.png`` and
    ``mac_vs_mass.png``.

    Parameters
    ----------
    folder : str or Path
        Study folder with ``results.jsonl``.

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    rows = read_results(folder)
    if not rows:
        raise ValueError(
            f"study folder {str(folder)!r} holds no results (results.jsonl missing or empty)"
        )
    ok = [r for r in rows if not r["error"]]
    estimators = sorted({k.rsplit(".", 1)[0] for r in ok for k in r if k.count(".") == 2})
    columns = sorted({k for r in rows for k in r if k != "traceback"})
    written = list(
        write_table(
            [{c: r.get(c) for c in columns} for r in rows], folder / "results.csv", markdown=False
        )
    )
    summary = []
    for est in estimators:
        model, method = est.split(".")
        groups = {}
        for r in ok:
            if f"{est}.mac_band" in r:
                groups.setdefault((r["snr_db"], r["mass_factor"], r["road_class"]), []).append(
                    r[f"{est}.mac_band"]
                )
        for (snr, mass, road_class), values in sorted(
            groups.items(), key=lambda kv: (str(kv[0][0]), kv[0][1], kv[0][2])
        ):
            v = np.asarray(values)
            summary.append(
                {
                    "model": model,
                    "method": method,
                    "snr_db": "none" if snr is None else snr,
                    "mass_factor": mass,
                    "road_class": road_class,
                    "n": v.size,
                    "mac_band_mean": v.mean(),
                    "mac_band_std": v.std(ddof=1) if v.size > 1 else 0.0,
                    "mac_band_q10": np.quantile(v, 0.1),
                    "mac_band_median": np.median(v),
                    "mac_band_q90": np.quantile(v, 0.9),
                }
            )
    if summary:
        written += write_table(summary, folder / "summary.csv")
    # Each curve holds one factor fixed (the other would be averaged in): SNR at the lightest
    # payload of the study, payload at its cleanest sensors; pooled over the rest.
    lightest = min(r["mass_factor"] for r in ok)
    cleanest = None if any(r["snr_db"] is None for r in ok) else max(r["snr_db"] for r in ok)
    pooled = (
        f"{len({r['road_class'] for r in ok})} classes, "
        f"{len({r['seed'] for r in ok})} drives, speeds "
        f"{', '.join(f'{v:g}' for v in sorted({r['speed'] for r in ok}))} m/s"
    )
    for key, fixed, xlabel, title, name in (
        (
            "snr_db",
            ("mass_factor", lightest),
            "sensor SNR [dB]; clean: noise-free sensors",
            f"sprung-mass factor {lightest:g}",
            "mac_vs_snr.png",
        ),
        (
            "mass_factor",
            ("snr_db", cleanest),
            "sprung-mass factor of the real car",
            "noise-free sensors" if cleanest is None else f"SNR {cleanest:g} dB",
            "mac_vs_mass.png",
        ),
    ):
        fig = _mac_figure(ok, estimators, key, fixed, xlabel, f"{title}; pooled over {pooled}")
        written.append(save_figure(fig, folder / name))
    return written


def _mac_figure(rows, estimators, key, fixed, xlabel, title):
    """Band MAC (mean over the rows, +- std) of each estimator against ``key`` (``"snr_db"``:
    noise-free a point of its own; ``"mass_factor"``), on the rows where the other factor has
    the value ``fixed = (name, value)``; lines join four or more x values, fewer are points side
    by side (:func:`roadss.workflows.plotting.mac_series`)."""
    from matplotlib.figure import Figure  # heavy: matplotlib loads only when a figure is drawn

    from roadss.workflows.plotting import mac_series  # heavy: loads matplotlib

    series = {}
    for est in estimators:
        pts = {}
        for r in rows:
            if f"{est}.mac_band" in r and r[fixed[0]] == fixed[1]:
                pts.setdefault(r[key], []).append(r[f"{est}.mac_band"])
        xs = sorted((x for x in pts if x is not None)) + ([None] if None in pts else [])
        series[_label(est)] = (
            xs,
            [np.mean(pts[x]) for x in xs],
            [np.std(pts[x]) for x in xs],
        )
    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    ax = fig.subplots()
    mac_series(ax, series, snr_axis=key == "snr_db")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("band MAC (1-50 m), mean over roads ± std")
    ax.set_title(title, fontsize=9)
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right" if key == "snr_db" else "best")
    return fig


_MODEL_LABELS = {
    "quarter": "quarter car",
    "pitch": "pitch model",
    "roll": "roll model",
    "full": "full car",
}
_METHOD_LABELS = {
    "ica": "ICA",
    "kalman": "Kalman filter",
    "rts": "RTS smoother",
    "rts-payload": "RTS smoother, payload identified",
}


def _label(estimator: str) -> str:
    """``full.rts`` -> ``full car, RTS smoother``."""
    model, method = estimator.split(".")
    return f"{_MODEL_LABELS[model]}, {_METHOD_LABELS[method]}"
