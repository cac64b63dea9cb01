"""Matplotlib figures. Each function returns a ``matplotlib.figure.Figure`` (no pyplot state)."""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import ListedColormap, to_hex, to_rgb
from matplotlib.container import BarContainer
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle

from roadss.core.metrics import band_limit, psd
from roadss.core.registry import ROAD_CLASSES
from roadss.road.iri_bands import FHWA_EDGES, Bands
from roadss.road.iso8608 import ESTIMATE_BAND
from roadss.vehicle.modal import frequency_response

__all__ = [
    "JOIN_MIN_POINTS",
    "mac_series",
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


#: Fewest distinct x values that a series joins by lines; fewer are drawn as points with error
#: bars, side by side (a line between two payloads claims values in between that never ran).
JOIN_MIN_POINTS = 4

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_LINESTYLES = ("-", "--", "-.", ":")


def mac_series(ax, series: dict, snr_axis: bool = False) -> list:
    """Draw MAC (or any score) series on ``ax``, each with its own colour, marker and line style.

    A series is joined by a line only when the axis has at least :data:`JOIN_MIN_POINTS` x
    values; otherwise its points stand alone with error bars, the series side by side so that
    none hides another. On an SNR axis an x of None (noise-free sensors) is drawn as a point of
    its own right of the SNR scale, past a dotted separator, at a tick "clean": noise-free has
    no SNR to stand at, and no line joins it to the noisy points.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    series : dict
        {label: (x, mean, std)}: x values (None: noise-free, with ``snr_axis`` only), the means
        and their standard deviations (None for no error bars), sequences of one length.
    snr_axis : bool
        The x values are SNRs [dB]: set the ticks, with "clean" for noise-free.

    Returns
    -------
    list
        One legend handle per series, in order (``fig.legend(handles, labels)``).
    """
    every_x = [v for x, _, _ in series.values() for v in x]
    xs = sorted({float(v) for v in every_x if v is not None})
    has_clean = any(v is None for v in every_x)
    if has_clean and not snr_axis:
        raise ValueError("an x of None (noise-free) needs snr_axis=True")
    join = len(xs) >= JOIN_MIN_POINTS
    span = (xs[-1] - xs[0]) if len(xs) > 1 else 1.0
    clean_x = (xs[-1] if xs else 0.0) + 0.25 * span
    n = len(series)
    # points that would stand on one another (the clean ones; all, when nothing is joined) are
    # set side by side, 1.5 % of the axis apart
    step = 0.015 * (clean_x - xs[0] if has_clean and xs else span)
    handles = []
    for i, (label, (x, mean, std)) in enumerate(series.items()):
        style = {
            "color": f"C{i % 10}",
            "marker": _MARKERS[i % len(_MARKERS)],
            "markersize": 7.5 - 0.7 * (i % 4),
            "markerfacecolor": f"C{i % 10}" if i % 2 == 0 else "white",
            "capsize": 3,
            "zorder": 3 + i,
        }
        off = (i - (n - 1) / 2) * step
        keep = [k for k, v in enumerate(x) if v is not None]
        clean = [k for k, v in enumerate(x) if v is None]
        handle = None
        if keep:
            handle = ax.errorbar(
                [float(x[k]) + (0.0 if join else off) for k in keep],
                [mean[k] for k in keep],
                yerr=None if std is None else [std[k] for k in keep],
                linestyle=_LINESTYLES[i % len(_LINESTYLES)] if join else "none",
                label=label,
                **style,
            )
            handle.lines[0].set_gid("series")
        for k in clean:
            drawn = ax.errorbar(
                [clean_x + off],
                [mean[k]],
                yerr=None if std is None else [std[k]],
                linestyle="none",
                label=label if handle is None else "_nolegend_",
                **style,
            )
            drawn.lines[0].set_gid("clean")
            handle = handle or drawn
        handles.append(handle)
    if snr_axis:
        ticks, names = list(xs), [f"{v:g}" for v in xs]
        if has_clean:
            sep = 0.5 * ((xs[-1] if xs else clean_x - 1.0) + clean_x)
            ax.axvline(sep, color="0.45", lw=0.9, ls=(0, (1, 2)), gid="clean separator")
            ticks.append(clean_x)
            names.append("clean")
        ax.set_xticks(ticks, names)
        lo = xs[0] if xs else clean_x
        ax.set_xlim(lo - 0.06 * span, clean_x + 0.1 * span)
    elif not join and xs:
        ax.set_xticks(xs, [f"{v:g}" for v in xs])
        ax.set_xlim(xs[0] - 0.15 * span, xs[-1] + 0.15 * span)
    return handles


#: How much of a band's colour tints its span behind the IRI bars (the rest is white).
_BAND_TINT = 0.14


def _envelope(x, y, bins: int = 4000):
    """A long line as the minimum and maximum of each of ``bins`` stretches, in order: the
    same picture at a page's resolution, without drawing every point."""
    if y.size <= 2 * bins:
        return x, y
    edges = np.linspace(0, y.size, bins + 1).astype(int)
    lo, hi = np.minimum.reduceat(y, edges[:-1]), np.maximum.reduceat(y, edges[:-1])
    xs = x[(edges[:-1] + edges[1:]) // 2]
    return np.repeat(xs, 2), np.column_stack([lo, hi]).ravel()


def _in_class_band(roads, dx: float):
    """The roads band-passed to the class band (:data:`~roadss.road.iso8608.ESTIMATE_BAND`),
    zero phase, with the words that say so; unfiltered, mean removed, on a grid too coarse or a
    record too short for it."""
    lo, hi = ESTIMATE_BAND
    band_m = (1.0 / hi, 1.0 / lo)
    try:
        shown = band_limit(roads, 1.0 / dx, 1.0, band_m)  # in distance: fs [1/m], speed 1
    except ValueError:
        roads = np.asarray(roads, dtype=float)
        return roads - roads.mean(axis=-1, keepdims=True), "as estimated, mean removed"
    return shown, f"band-passed to wavelengths {band_m[0]:g}-{band_m[1]:g} m (the class band)"


def _bars(ax, left, heights, width, colours, label):
    """``ax.bar(left, heights, width, align="edge", color=colours, edgecolor="0.25",
    linewidth=0.4, label=label, zorder=2)``, drawn the same, without its cost on long roads.

    ``Axes.bar`` adds each bar by ``add_patch``, which updates the data limits from the
    patch's path through its transform, about 1 ms a bar on these shared axes (0.8 s for the
    800 bars of a 20 km drive's four tracks). Here the same rectangles (no legend label, stuck
    to zero, as ``bar`` makes them) go in with ``add_artist`` and the data limits take their
    corners at once; ``ax.containers`` holds them as ``bar`` leaves them.
    """
    patches = []
    for x, h, w, c in zip(left, heights, width, colours):
        r = Rectangle(
            (x, 0.0),
            w,
            h,
            facecolor=c,
            edgecolor="0.25",
            linewidth=0.4,
            label="_nolegend_",
            zorder=2,
        )
        r.sticky_edges.y.append(0.0)
        ax.add_artist(r)
        patches.append(r)
    if patches:
        x0, x1 = np.asarray(left, dtype=float), np.add(left, width, dtype=float)
        h = np.asarray(heights, dtype=float)
        ax.update_datalim(np.column_stack([np.r_[x0, x1], np.r_[np.zeros_like(h), h]]))
    ax.add_container(BarContainer(patches, datavalues=heights, orientation="vertical", label=label))


def _profile_panels(estimate):
    """(title, ((road, side), ...)) per panel: one per track pair, left and right, then one per
    road that is in no pair."""
    meaning = estimate.summary()["roads"]
    panels, paired = [], set()
    for axle, pair in (estimate.track_pairs or {}).items():
        panels.append((axle, ((pair["left"], "left"), (pair["right"], "right"))))
        paired |= {pair["left"], pair["right"]}
    for name in estimate.road_names:
        if name not in paired:
            panels.append((meaning.get(name, name), ((name, None),)))
    return panels


#: ISO 8608 classes, A (smoothest) to H, light to dark purple: a scale of its own, apart from
#: the condition bands' green to red.
_CLASS_COLOURS = [
    to_hex(colormaps["Purples"](0.12 + 0.83 * i / (len(ROAD_CLASSES) - 1)))
    for i in range(len(ROAD_CLASSES))
]
_SIDE_STYLE = {"left": {"color": "#202020", "lw": 0.8}, "right": {"color": "#2f7fc1", "lw": 0.8}}


def report_figure(estimate, bands: Bands | None = None) -> Figure:
    """A road report: profiles per axle, IRI per segment against condition bands, class per segment.

    The profiles are shown band-passed to the class band, wavelengths 1-50 m
    (:data:`roadss.road.iso8608.ESTIMATE_BAND`), the band the class and the car's responses
    carry: longer waves (the estimate's slow drift, a start transient) are not the road's
    roughness. One panel per axle with its left and right tracks (full car; the roll model's
    two tracks in one), or one per road. The IRI bars are coloured by condition band, with the
    bands and their source in the key, and the ISO classes have a key of their own. Also what
    the estimate assumed: method, model, speed, identified payload.

    Parameters
    ----------
    estimate : RoadEstimate
        An estimate (:func:`roadss.workflows.pipeline.estimate_road`).
    bands : Bands or None
        The condition bands (:class:`~roadss.road.iri_bands.Bands`, edges in m/km); None for the
        US federal good, fair and poor (:data:`~roadss.road.iri_bands.FHWA_EDGES`). Agencies'
        bands differ: give yours.

    Returns
    -------
    matplotlib.figure.Figure
        The profile panels, the IRI panel and the class strip, sharing the distance axis,
        which ends where the data end.
    """
    return _report_figure(estimate, bands or Bands(), estimate.on_distance_grid())


def _save_report(estimate, path, distance_grid, dpi: int = 110) -> None:
    """:func:`report_figure` saved as PNG, with the roads on the distance grid already computed
    (``(grid, roads)`` of :meth:`~roadss.workflows.pipeline.RoadEstimate.on_distance_grid`).

    The constrained layout is solved here, at the dpi of the image, and the figure drawn once:
    ``savefig`` with a layout engine draws the whole figure twice, once with drawing disabled to
    lay it out, then to render it. The image is the same, pixel for pixel
    (``tests/test_write_speed_paths.py``).
    """
    fig = _report_figure(estimate, Bands(), distance_grid)
    fig.set_dpi(dpi)  # laid out at the dpi it is drawn at, as savefig's own pass does
    fig.get_layout_engine().execute(fig)
    # without an engine, savefig draws once; "none" (an rc file's autolayout would put a layout
    # in None's place) keeps this layout but savefig's extra pass
    fig.set_layout_engine(None)
    if fig.get_layout_engine() is not None:
        fig.set_layout_engine("none")
    fig.savefig(path, dpi=dpi, format="png")


def _report_figure(estimate, bands, distance_grid) -> Figure:
    """:func:`report_figure` given the roads on the distance grid, ``(grid, roads)``."""
    grid, on_grid = distance_grid
    names = list(estimate.road_names)
    shown, band_words = _in_class_band(on_grid, float(grid[1] - grid[0]))
    shown = dict(zip(names, shown))
    panels = _profile_panels(estimate)
    segments = estimate.iri_segments[names[0]]
    fig = Figure(figsize=(10.5, 1.9 * len(panels) + 4.2 + 0.3 * len(names)), layout="constrained")
    axes = fig.subplots(
        len(panels) + 2,
        1,
        sharex=True,
        height_ratios=(*[1.9] * len(panels), 2.6, 0.35 + 0.3 * len(names)),
    )
    *ax_profiles, ax_i, ax_c = axes
    reach = 1.1e3 * max(float(np.max(np.abs(v))) for v in shown.values()) or 1.0
    for ax, (title, roads) in zip(ax_profiles, panels):
        for name, side in roads:
            style = _SIDE_STYLE.get(side, _SIDE_STYLE["left"])
            label = name if side is None else f"{side} ({name})"
            ax.plot(*_envelope(grid, 1e3 * shown[name]), label=label, **style)
        ax.set_label("profile")
        ax.set_ylim(-reach, reach)
        ax.set_ylabel("elevation [mm]")
        ax.set_title(f"{title}: {band_words}", fontsize=8.5, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, ncol=2, loc="upper right")

    iri_values = [s["iri"] for n in names for s in estimate.iri_segments[n]]
    edges = list(bands.edges)
    top = max(edges[-1] * 1.4, np.nanmax(iri_values) * 1.22 if np.isfinite(iri_values).any() else 0)
    for lo, hi, colour in zip([0.0] + edges, edges + [top], bands.colours):
        tint = _BAND_TINT * np.array(to_rgb(colour)) + (1 - _BAND_TINT)
        ax_i.axhspan(lo, hi, color=tint, lw=0, zorder=0)
    for limit in edges:
        ax_i.axhline(limit, color="0.4", lw=0.8, ls="--", zorder=1)
    tags = len(names) > 1 and len(names) * len(segments) <= 80
    for j, name in enumerate(names):
        segs = estimate.iri_segments[name]
        width = [(s["end"] - s["start"]) / (len(names) + 1) for s in segs]
        left = [s["start"] + (j + 0.5) * w for s, w in zip(segs, width)]
        values = [s["iri"] for s in segs]
        colours = [bands.colours[b] if b >= 0 else "0.6" for b in bands.band_of(values)]
        _bars(ax_i, left, values, width, colours, name)
        for x, w, v in zip(left, width, values) if tags else ():
            tag = name.removeprefix("road_")
            ax_i.text(x + w / 2, v, tag, ha="center", va="bottom", fontsize=6.5)
    ax_i.set_ylim(0, top)
    ax_i.set_ylabel("IRI per segment [m/km]")
    ax_i.set_label("iri")
    order = ", ".join(n.removeprefix("road_") for n in names)
    seg_len = segments[0]["end"] - segments[0]["start"]
    ax_i.set_title(
        f"IRI of every {seg_len:.0f} m"
        + (f", bars of each segment left to right: {order}" if len(names) > 1 else ""),
        fontsize=8.5,
        loc="left",
    )
    other = "in/mi" if bands.units == "m/km" else "m/km"
    band_handles = [
        Patch(facecolor=colour, edgecolor="0.25", label=f"{label} ({extra.split(' ', 1)[1]})")
        for colour, label, extra in zip(bands.colours, bands.labels(), bands.labels(other))
    ]
    ax_i.legend(
        handles=band_handles,
        title="US federal bands (23 CFR 490)"
        if np.allclose(bands.edges, FHWA_EDGES, rtol=1e-9)
        else "condition bands (as given)",
        fontsize=7,
        title_fontsize=7.5,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0,
    )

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
        cmap=ListedColormap(_CLASS_COLOURS),
        vmin=-0.5,
        vmax=len(ROAD_CLASSES) - 0.5,
        shading="flat",
        edgecolor="white",
        linewidth=0.5,
    )
    for i, name in enumerate(names):
        # the class letters where they can be read: up to 40 segments across the page
        for seg in estimate.class_segments[name] if len(segments) <= 40 else ():
            dark = seg["road_class"] and ROAD_CLASSES.index(seg["road_class"]) >= 4
            ax_c.text(
                0.5 * (seg["start"] + seg["end"]),
                i + 0.5,
                seg["road_class"] or "-",
                ha="center",
                va="center",
                fontsize=9,
                color="white" if dark else "black",
            )
    ax_c.set_yticks(np.arange(len(names)) + 0.5, names, fontsize=8)
    ax_c.set_label("class")
    key = [
        Patch(facecolor=g, edgecolor="0.5", label=c) for c, g in zip(ROAD_CLASSES, _CLASS_COLOURS)
    ]
    half = (len(key) + 1) // 2
    ax_c.legend(
        # two rows read A-D, E-H: a legend fills its columns first
        handles=[h for pair in zip(key[:half], key[half:]) for h in pair],
        title="ISO 8608 class, 1-50 m",
        fontsize=7,
        title_fontsize=7.5,
        ncol=half,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0,
        handlelength=1.2,
        columnspacing=0.8,
    )
    ax_c.set_xlim(grid[0], grid[-1])  # shared: every panel ends where the data end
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
        f"{speed}{payload}; class {estimate.road_class} overall (wavelengths 1-50 m), "
        f"IRI {s['iri']:.2f} m/km",
        fontsize=10,
    )
    return fig
