"""Matplotlib figures. Each function returns a ``matplotlib.figure.Figure`` (no pyplot state)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from roadss.core.metrics import psd
from roadss.core.registry import ROAD_CLASSES
from roadss.vehicle.modal import frequency_response

__all__ = [
    "FHWA_IRI_BANDS",
    "bode_figure",
    "traces_figure",
    "psd_figure",
    "metric_curves_figure",
    "report_figure",
]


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

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude above, phase below.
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


_MODEL_TITLES = {"quarter": "quarter car", "pitch": "pitch model", "roll": "roll model"}


def traces_figure(rows, window_s: float = 10.0) -> Figure:
    """Real vs estimated road over time (the paper's Fig. 9): one panel per road and estimate.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`roadss.workflows.reproduction.estimate_scenario` (keys ``time``, ``truth``,
        ``estimate``, ``road_class``, ``model``, ``excitation``, ``mac_band``).
    window_s : float
        Length of the shown window [s].

    Returns
    -------
    matplotlib.figure.Figure
        One column per road class, one row per model and road.
    """
    classes = sorted({r["road_class"] for r in rows})
    keys = []
    for r in rows:
        if (r["model"], r["excitation"]) not in keys:
            keys.append((r["model"], r["excitation"]))
    fig = Figure(figsize=(5 * len(classes), 1.9 * len(keys)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(keys), len(classes), squeeze=False))
    for col, c in enumerate(classes):
        for row, (model, exc) in enumerate(keys):
            ax = axes[row, col]
            r = next(
                x
                for x in rows
                if x["road_class"] == c and x["model"] == model and x["excitation"] == exc
            )
            sel = r["time"] <= r["time"][0] + window_s
            ax.plot(r["time"][sel], 1e3 * r["truth"][sel], lw=1.2, label="real")
            ax.plot(r["time"][sel], 1e3 * r["estimate"][sel], lw=1.0, ls="--", label="estimated")
            ax.set_title(
                f"road {c}, {_MODEL_TITLES.get(model, model)} ({exc}): MAC {r['mac']:.2f}, "
                f"band {r['mac_band']:.2f}",
                fontsize=9,
            )
            ax.set_ylabel("mm")
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    return fig


def psd_figure(rows, fs: float) -> Figure:
    """PSDs of real and estimated roads of several classes (the paper's Fig. 10), a panel per model.

    Parameters
    ----------
    rows : list of dict
        Scenario rows with ``truth``, ``estimate``, ``road_class``, ``model``, ``excitation``.
    fs : float
        Sample rate [Hz].

    Returns
    -------
    matplotlib.figure.Figure
        One panel per model.
    """
    models = [m for m in ("quarter", "pitch", "roll") if any(r["model"] == m for r in rows)]
    fig = Figure(figsize=(5 * len(models), 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(models)))
    for ax, model in zip(axes, models):
        sel = [
            r for r in rows if r["model"] == model and r["excitation"] in ("mean", "front", "right")
        ]
        for i, r in enumerate(sorted(sel, key=lambda r: r["road_class"])):
            color = f"C{i}"
            f, p_true = psd(r["truth"], fs, nperseg=int(10 * fs))
            _, p_est = psd(r["estimate"], fs, nperseg=int(10 * fs))
            show = (f >= 0.1) & (f <= 30)
            ax.loglog(f[show], p_true[show], color=color, lw=1.2, label=f"real {r['road_class']}")
            ax.loglog(
                f[show],
                p_est[show],
                color=color,
                lw=1.0,
                ls="--",
                label=f"estimated {r['road_class']}",
            )
        ax.set_title(f"{_MODEL_TITLES[model]} ({sel[0]['excitation'] if sel else ''} road)")
        ax.set_xlabel("frequency [Hz]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("PSD [m$^2$/Hz]")
    axes[-1].legend(fontsize=7, ncol=2)
    return fig


def metric_curves_figure(curves: dict, values, xlabel: str, title: str) -> Figure:
    """MAC (banded and unbanded, mean +- std) against a study variable, one panel per road class.

    Parameters
    ----------
    curves : dict
        {(road, model, excitation): [(mac_band, std_band, mac, std) per value]}.
    values : sequence of float
        The study variable (x axis).
    xlabel : str
        Axis label.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per road class.
    """
    roads = sorted({k[0] for k in curves})
    fig = Figure(figsize=(5.5 * len(roads), 5.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(roads), sharey=True))
    x = np.asarray(values, dtype=float)
    for ax, road in zip(axes, roads):
        for i, ((_road, model, exc), pts) in enumerate(
            (k, v) for k, v in curves.items() if k[0] == road
        ):
            pts = np.asarray(pts)
            label = f"{_MODEL_TITLES[model]} {exc}"
            ax.errorbar(
                x,
                pts[:, 0],
                yerr=pts[:, 1],
                color=f"C{i}",
                marker="o",
                capsize=3,
                label=f"{label} (1-50 m)",
            )
            ax.plot(x, pts[:, 2], color=f"C{i}", ls=":", marker=".", label=f"{label} (unbanded)")
        ax.set_title(f"{title}, road {road}")
        ax.set_xlabel(xlabel)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("MAC")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=7)
    return fig


#: IRI condition bands of the FHWA for highways [m/km]: good below 95 in/mi (1.50 m/km),
#: acceptable to 170 in/mi (2.68 m/km), poor above (FHWA, Highway Performance Monitoring).
FHWA_IRI_BANDS = (1.50, 2.68)


def _envelope(x, y, bins: int = 4000):
    """A long line as the minimum and maximum of each of ``bins`` stretches, in order: the
    same picture at a page's resolution, without drawing every point."""
    if y.size <= 2 * bins:
        return x, y
    edges = np.linspace(0, y.size, bins + 1).astype(int)
    lo, hi = np.minimum.reduceat(y, edges[:-1]), np.maximum.reduceat(y, edges[:-1])
    xs = x[(edges[:-1] + edges[1:]) // 2]
    return np.repeat(xs, 2), np.column_stack([lo, hi]).ravel()


def report_figure(estimate, thresholds=FHWA_IRI_BANDS) -> Figure:
    """A road report: profiles, IRI per segment against condition bands, class per segment.

    Also what the estimate assumed: method, model, speed, identified payload.

    Parameters
    ----------
    estimate : RoadEstimate
        An estimate (:func:`roadss.workflows.pipeline.estimate_road`).
    thresholds : (float, float)
        IRI limits [m/km] of good/acceptable and acceptable/poor; default the FHWA's for
        highways (:data:`FHWA_IRI_BANDS`). Agencies' bands differ: give yours.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels sharing the distance axis.
    """
    good, poor = thresholds
    if not 0 < good < poor:
        raise ValueError(
            f"thresholds must be (good, poor) with 0 < good < poor m/km, got {thresholds!r}"
        )
    grid, on_grid = estimate.on_distance_grid()
    names = estimate.road_names
    segments = estimate.iri_segments[names[0]]
    fig = Figure(figsize=(10, 8.5), layout="constrained")
    ax_p, ax_i, ax_c = fig.subplots(
        3, 1, sharex=True, height_ratios=(2.2, 2.2, 0.25 + 0.3 * len(names))
    )
    for name, road in zip(names, on_grid):
        ax_p.plot(*_envelope(grid, 1e3 * road), lw=0.8, label=name)
    ax_p.set_ylabel("estimated elevation [mm]")
    ax_p.legend(fontsize=8, ncol=len(names), loc="upper right")
    ax_p.grid(alpha=0.3)
    top = max(poor * 1.4, max(s["iri"] for n in names for s in estimate.iri_segments[n]) * 1.15)
    for lo, hi, color, label in (
        (0, good, "#c8e6c9", "good"),
        (good, poor, "#fff3c4", "acceptable"),
        (poor, top, "#ffcdd2", "poor"),
    ):
        ax_i.axhspan(lo, hi, color=color, zorder=0)
        ax_i.text(
            1.002,
            (lo + min(hi, top)) / 2,
            label,
            transform=ax_i.get_yaxis_transform(),
            fontsize=8,
            va="center",
        )
    width = [(s["end"] - s["start"]) / (len(names) + 1) for s in segments]
    for j, name in enumerate(names):
        segs = estimate.iri_segments[name]
        left = [s["start"] + (j + 0.5) * w for s, w in zip(segs, width)]
        ax_i.bar(left, [s["iri"] for s in segs], width=width, align="edge", label=name, zorder=2)
    ax_i.set_ylim(0, top)
    ax_i.set_ylabel("IRI per segment [m/km]")
    ax_i.legend(fontsize=8, ncol=len(names), loc="upper left")
    classes = np.array(
        [
            [
                ROAD_CLASSES.index(c["road_class"]) if c["road_class"] else np.nan
                for c in estimate.class_segments[n]
            ]
            for n in names
        ]
    )
    edges = [s["start"] for s in segments] + [segments[-1]["end"]]
    ax_c.pcolormesh(
        edges,
        np.arange(len(names) + 1),
        classes,
        cmap="RdYlGn_r",
        vmin=0,
        vmax=len(ROAD_CLASSES) - 1,
        shading="flat",
    )
    for i, name in enumerate(names):
        # the class letters where they can be read: up to 40 segments across the page
        for seg in estimate.class_segments[name] if len(segments) <= 40 else ():
            ax_c.text(
                0.5 * (seg["start"] + seg["end"]),
                i + 0.5,
                seg["road_class"] or "-",
                ha="center",
                va="center",
                fontsize=9,
            )
    ax_c.set_yticks(np.arange(len(names)) + 0.5, names, fontsize=8)
    ax_c.set_ylabel("ISO 8608", fontsize=8)
    ahead = max(estimate.offsets.values())
    note = f" (front roads lie {ahead:.2f} m ahead)" if ahead > 0 else ""
    ax_c.set_xlabel(f"distance travelled [m]{note}")
    s = estimate.summary()
    payload = (
        f", sprung mass x{estimate.mass_factor:.2f}" if estimate.mass_factor is not None else ""
    )
    speed = (
        f"{s['speed']:.1f} m/s"
        if s["speed_min"] == s["speed_max"]
        else f"{s['speed_min']:.1f}-{s['speed_max']:.1f} m/s"
    )
    fig.suptitle(
        f"{estimate.method} on the {estimate.model} model: {s['distance_m']:.0f} m at "
        f"{speed}{payload}; class {estimate.road_class} overall (wavelengths 1-50 m)",
        fontsize=10,
    )
    ax_i.set_title(f"condition bands: good < {good:g}, poor > {poor:g} m/km", fontsize=8)
    return fig
