"""The network report: a fleet store's condition as a summary to read, figures and a spreadsheet.

:func:`write_network_report` reads a fleet store (:func:`~roadss.network.store.read_store`) and
writes, into one folder, ``summary.md`` (what the store holds, the kilometres of each IRI band
per functional road class, the IRI distribution, the roughest segments with their 95 %
intervals, passes and cars, the segments that got worse between periods, the flagged cars),
PNG figures of the same, per-road strip charts of IRI along the chainage (one panel per
direction of travel, as ProVAL draws them), and ``segments.csv``, every row of the store's
``segments`` layer for a spreadsheet. Every IRI is shown in the display units of the bands
(:class:`~roadss.road.iri_bands.Bands`: m/km or in/mi), and the headers say which.

The current condition is the latest period's: a segment last measured in an earlier period is
not in it (the summary says how many there are). Kilometres are kilometres of lane: each
direction of travel of a segment that has a value counts its length once.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from roadss.core.files import atomic_path, save_figure, write_text
from roadss.network.roads import UNCLASSIFIED
from roadss.network.store import read_store, store_info
from roadss.road.iri_bands import Bands

__all__ = ["STRIP_ROADS", "write_network_report"]

#: Roads that get a strip chart by default: the ones with the most kilometres in the roughest
#: band, then the highest mean IRI (a readable number of files on a network of thousands).
STRIP_ROADS = 12

_NO_VALUE = "no value"
_NOT_MEASURED = "#d9d9d9"  # the colour of lanes without a value in the current period
_DPI = 110
_VALUES = (("mri", "MRI"), ("iri_left", "IRI left"), ("iri_right", "IRI right"))
_FIGURES = {
    "distribution": "iri_distribution.png",
    "classes": "km_per_band.png",
    "change": "change.png",
}
# the layers read: the passes and drives are counted by store_info, not read (millions of rows)
_LAYERS = ("network", "segments", "vehicles", "changes")


def write_network_report(store, out, bands=None, *, worst=20, roads=STRIP_ROADS) -> list[Path]:
    """Write a fleet store's report: ``summary.md``, PNG figures and ``segments.csv``.

    ``summary.md`` holds the store's size (roads, km, segments with values, drives, cars,
    periods), the km of lane per band and functional road class, the MRI distribution, the
    ``worst`` roughest segments with their intervals, passes and cars, the segments that got
    worse into the latest period with the change's interval, and the flagged cars with their
    bias; it links the figures: ``iri_distribution.png``, ``km_per_band.png``, ``change.png``
    (with two periods or more) and ``strip_NN_<road>.png`` (IRI along the chainage with its
    interval, one panel per direction; for the ``roads`` roads with the most km in the
    roughest band). ``segments.csv`` holds every row of the store's ``segments`` layer, the
    latest period first and the roughest first within a period. A store without a usable pass
    gives a summary that says so and a CSV of headers. Each file is written atomically; a file
    of an earlier report that this one does not write is left as it was.

    Parameters
    ----------
    store : str or Path
        The fleet store (:func:`~roadss.network.store.create_store`).
    out : str or Path
        The folder to write into; created if missing.
    bands : roadss.road.iri_bands.Bands, optional
        The IRI bands and their display units; default the federal good/fair/poor in m/km.
    worst : int
        How many of the roughest segments, and of the most worsened ones, the summary lists.
    roads : int
        How many roads get a strip chart.

    Returns
    -------
    list of Path
        The files written, ``summary.md`` first.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out: {str(out)!r} is a file; expected a folder for the report")
    bands = Bands() if bands is None else bands
    if not isinstance(bands, Bands):
        raise TypeError(f"bands: expected an iri_bands.Bands, got {type(bands).__name__}")
    worst = _count("worst", worst)
    roads = _count("roads", roads)
    fleet = read_store(store, layers=_LAYERS)
    info = store_info(store)
    out.mkdir(parents=True, exist_ok=True)
    rows = _rows(fleet, bands)
    written = [out / "summary.md", out / "segments.csv"]
    _write_csv(rows, bands, written[1])
    if rows.empty:
        write_text(written[0], _empty_summary(fleet, info, Path(store)))
        return written
    latest = _latest(rows)
    current = rows[_in_period(rows, latest)]
    figures = {
        "distribution": _distribution_figure(current, bands, latest),
        "classes": _classes_figure(_km_table(fleet, current, bands), bands, latest),
    }
    changes = _latest_changes(fleet, rows, latest)
    if len(changes):
        figures["change"] = _change_figure(changes, bands, fleet.metadata["aggregation"]["rise"])
    figures = {k: _save(fig, out / _FIGURES[k]) for k, fig in figures.items()}
    chosen = _strip_roads(current, bands, roads)
    strips = []
    for rank, road_id in enumerate(chosen["road_id"], 1):
        fig = _strip_figure(fleet, rows, road_id, bands, latest)
        strips.append(_save(fig, out / f"strip_{rank:02d}_{_safe(road_id)}.png"))
    summary = _summary(
        fleet,
        info,
        Path(store),
        rows,
        current,
        changes,
        bands,
        latest,
        worst,
        figures,
        strips,
        chosen,
    )
    write_text(written[0], summary)
    return written + list(figures.values()) + strips


def _count(name, value) -> int:
    """A positive whole number of rows or files, checked."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name}: expected a whole number >= 1, got {value!r}")
    return int(value)


def _save(fig, path) -> Path:
    """A figure saved as PNG, atomically, drawn once: its constrained layout solved first at the
    image's dpi (``savefig`` with a layout engine draws the figure twice, once to lay it out)."""
    fig.set_dpi(_DPI)
    fig.get_layout_engine().execute(fig)
    fig.set_layout_engine(None)
    if fig.get_layout_engine() is not None:  # an rc file's autolayout put one in None's place
        fig.set_layout_engine("none")
    return save_figure(fig, path, _DPI)


def _safe(road_id) -> str:
    """A road id as a piece of a file name: letters, digits, dots, dashes and underscores."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(road_id)).strip("._")[:40] or "road"


# ---------------------------------------------------------------------------------------------
# the tables


def _rows(fleet, bands) -> pd.DataFrame:
    """The ``segments`` layer with each road's functional class, the length [km], the MRI's band
    and the change of MRI into the row's period; the latest period first, the roughest first."""
    rows = pd.DataFrame(fleet.segments.drop(columns="geometry"))
    classes = pd.DataFrame(fleet.network[["road_id", "segment", "functional_class"]])
    rows = rows.merge(classes, on=["road_id", "segment"], how="left")
    rows["functional_class"] = rows["functional_class"].fillna(UNCLASSIFIED)
    rows["km"] = (rows["end"] - rows["start"]) / 1000.0
    rows["band"] = bands.band_of(rows["mri"].to_numpy(dtype=float))
    rows["band_name"] = [bands.names[b] if b >= 0 else _NO_VALUE for b in rows["band"]]
    changes = _changes(fleet).rename(columns={"period_to": "period"})
    keep = ["road_id", "segment", "direction", "period", "change", "change_low", "change_high"]
    rows = rows.merge(changes[keep + ["worse"]], on=keep[:4], how="left")
    rows["order"] = rows["period"].fillna("")
    rows = rows.sort_values(
        ["order", "mri", "road_id", "segment", "direction"],
        ascending=[False, False, True, True, True],
        na_position="last",
        kind="stable",
    )
    return rows.drop(columns="order").reset_index(drop=True)


def _changes(fleet) -> pd.DataFrame:
    """The store's changes of MRI between periods: the key, ``period_from``, ``period_to``,
    ``change``, ``change_low``, ``change_high`` [m/km], ``relative`` and ``worse``."""
    names = {
        "mri": "change",
        "mri_low": "change_low",
        "mri_high": "change_high",
        "mri_relative": "relative",
        "mri_worse": "worse",
    }
    columns = ["road_id", "segment", "direction", "period_from", "period_to", *names]
    return pd.DataFrame(fleet.changes[columns]).rename(columns=names)


def _latest(rows):
    """The latest period of the rows, or None in a store without periods."""
    periods = rows["period"].dropna()
    return max(periods) if len(periods) else None


def _in_period(rows, period) -> pd.Series:
    """The rows of a period (of no period, for None)."""
    return rows["period"].isna() if period is None else rows["period"] == period


def _latest_changes(fleet, rows, latest) -> pd.DataFrame:
    """The changes into the latest period, with the MRI before and now and the chainage."""
    changes = _changes(fleet)
    if latest is None:
        return changes.iloc[:0]
    changes = changes[(changes["period_to"] == latest) & np.isfinite(changes["change"])]
    key = ["road_id", "segment", "direction"]
    before = rows[key + ["period", "mri"]].rename(columns={"period": "period_from"})
    now = rows[key + ["period", "mri", "start", "end", "functional_class"]]
    changes = changes.merge(before.rename(columns={"mri": "mri_from"}), on=key + ["period_from"])
    changes = changes.merge(
        now.rename(columns={"period": "period_to", "mri": "mri_to"}), on=key + ["period_to"]
    )
    return changes.sort_values(["change", *key], ascending=[False, True, True, True])


def _write_csv(rows, bands, path) -> Path:
    """Every row of the ``segments`` layer for a spreadsheet, IRI in the bands' units."""
    units = bands.units
    table = pd.DataFrame(
        {
            "road_id": rows["road_id"],
            "segment": rows["segment"],
            "direction": rows["direction"],
            "period": rows["period"],
            "start [m]": rows["start"],
            "end [m]": rows["end"],
            "functional_class": rows["functional_class"],
        }
    )
    for value, _ in _VALUES:
        for stat in ("", "_low", "_high"):
            table[f"{value}{stat} [{units}]"] = bands.shown(rows[f"{value}{stat}"])
    table["passes"] = rows["mri_passes"].astype("Int64")
    table["vehicles"] = rows["vehicles"].astype("Int64")
    table["iso_class"] = rows["road_class"]
    table["band"] = rows["band_name"]
    for stat in ("", "_low", "_high"):
        table[f"change{stat} [{units}]"] = bands.shown(rows[f"change{stat}"])
    table["worse"] = rows["worse"].astype("boolean")
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False, lineterminator="\n")
    return path


def _lane_km(network) -> pd.Series:
    """The km of lane of each functional class: a two-way road's length twice."""
    lanes = np.where(network["oneway"].to_numpy(dtype=bool), 1.0, 2.0)
    km = (network["end"] - network["start"]).to_numpy() / 1000.0 * lanes
    return pd.Series(km, index=network["functional_class"].to_numpy()).groupby(level=0).sum()


def _km_table(fleet, current, bands) -> pd.DataFrame:
    """Km of lane per functional class (rows, the most km first) and band (columns), with the
    km without a value (where the passes give none, and where no pass was made)."""
    lanes = _lane_km(fleet.network)
    km = current.pivot_table(
        index="functional_class", columns="band_name", values="km", aggfunc="sum", fill_value=0.0
    )
    columns = list(bands.names) + ([_NO_VALUE] if _NO_VALUE in km.columns else [])
    table = km.reindex(index=lanes.index, columns=columns, fill_value=0.0).astype(float)
    table["not measured"] = (lanes - table.sum(axis=1)).clip(lower=0.0)
    return table.loc[lanes.sort_values(ascending=False, kind="stable").index]


def _strip_roads(current, bands, roads) -> pd.DataFrame:
    """The roads of the strip charts: the most km in the roughest band, then the highest mean
    MRI; ``road_id``, ``km``, ``rough_km`` and ``mean`` [m/km] of each."""
    rated = current[current["band"] >= 0]
    rough = rated["band"] == len(bands.names) - 1
    frame = rated.assign(rough_km=rated["km"] * rough, weighted=rated["km"] * rated["mri"])
    per_road = frame.groupby("road_id")[["km", "rough_km", "weighted"]].sum().reset_index()
    per_road["mean"] = per_road["weighted"] / per_road["km"]
    per_road = per_road.sort_values(
        ["rough_km", "mean", "road_id"], ascending=[False, False, True], kind="stable"
    )
    return per_road.drop(columns="weighted").head(roads).reset_index(drop=True)


# ---------------------------------------------------------------------------------------------
# the figures


def _in(latest) -> str:
    """`` in <period>`` for a figure's words, nothing in a store without periods."""
    return "" if latest is None else f" in {latest}"


def _band_handles(bands) -> list:
    return [
        Patch(facecolor=c, edgecolor="0.3", label=t) for c, t in zip(bands.colours, bands.labels())
    ]


def _distribution_figure(current, bands, latest) -> Figure:
    """A histogram of the current MRI, km of lane per bin, each bin's km split by band."""
    rated = current[current["band"] >= 0]
    shown = bands.shown(rated["mri"].to_numpy(dtype=float))
    edges = bands.shown(np.asarray(bands.edges))
    top = max(1.04 * float(shown.max()), 1.25 * float(edges[-1]))
    bins = np.linspace(0.0, top, 41)
    fig = Figure(figsize=(8.5, 4.0), layout="constrained")
    ax = fig.subplots()
    parts = [rated["band"].to_numpy() == b for b in range(len(bands.names))]
    ax.hist(
        [shown[p] for p in parts],
        bins=bins,
        weights=[rated["km"].to_numpy()[p] for p in parts],
        stacked=True,
        color=list(bands.colours),
        edgecolor="0.25",
        linewidth=0.4,
    )
    for edge in edges:
        ax.axvline(edge, color="0.3", lw=0.9, ls="--")
    ax.set_xlim(0.0, top)
    ax.set_xlabel(f"MRI per segment and direction [{bands.units}]")
    ax.set_ylabel("km of lane")
    ax.set_title(
        f"MRI{_in(latest)}: {len(rated)} segments and directions, {rated['km'].sum():.1f} km of "
        "lane",
        fontsize=10,
    )
    ax.grid(axis="y", alpha=0.3)
    ax.legend(
        handles=_band_handles(bands), fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0)
    )
    return fig


def _classes_figure(table, bands, latest) -> Figure:
    """Stacked bars of the km of lane per band, one bar per functional road class."""
    colours = list(bands.colours) + (["#969696"] if _NO_VALUE in table.columns else [])
    colours.append(_NOT_MEASURED)
    fig = Figure(figsize=(8.5, 1.6 + 0.45 * len(table)), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(table))[::-1]
    left = np.zeros(len(table))
    widest = float(table.sum(axis=1).max()) or 1.0
    labels = list(bands.labels()) + list(table.columns[len(bands.names) :])
    for column, colour, label in zip(table.columns, colours, labels):
        km = table[column].to_numpy()
        ax.barh(y, km, left=left, color=colour, edgecolor="0.25", linewidth=0.4, label=label)
        for yi, x0, w in zip(y, left, km):
            if w > 0.06 * widest:
                ax.text(x0 + w / 2, yi, f"{w:.1f}", ha="center", va="center", fontsize=8)
        left = left + km
    ax.set_yticks(y, table.index)
    ax.set_xlabel("km of lane (each direction of a two-way road counted)")
    ax.set_title(f"Km of lane per band and road class{_in(latest)}", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    fig.legend(fontsize=8, loc="outside lower center", ncol=min(len(labels), 3))
    return fig


def _change_figure(changes, bands, rise) -> Figure:
    """The MRI before and now of every segment measured in both, and each change with its
    interval, the segments that got worse in the roughest band's colour."""
    worse = changes["worse"].to_numpy(dtype=bool)
    red, grey = bands.colours[-1], "0.45"
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    ax_b, ax_c = fig.subplots(1, 2, width_ratios=(1, 1.6))
    before, now = bands.shown(changes["mri_from"]), bands.shown(changes["mri_to"])
    top = 1.05 * max(float(np.nanmax(before)), float(np.nanmax(now)))
    ax_b.plot([0, top], [0, top], color="0.3", lw=0.8, ls=":")
    for edge in bands.shown(np.asarray(bands.edges)):
        ax_b.axhline(edge, color="0.6", lw=0.7, ls="--")
        ax_b.axvline(edge, color="0.6", lw=0.7, ls="--")
    ax_b.scatter(before[~worse], now[~worse], s=9, color=grey, label="not worse")
    ax_b.scatter(before[worse], now[worse], s=14, color=red, label="worse")
    ax_b.set_xlim(0, top)
    ax_b.set_ylim(0, top)
    ax_b.set_aspect("equal")
    ax_b.set_xlabel(f"MRI in the earlier period [{bands.units}]")
    ax_b.set_ylabel(f"MRI in {changes['period_to'].iloc[0]} [{bands.units}]")
    ax_b.legend(fontsize=8, loc="upper left")
    ax_b.grid(alpha=0.3)
    order = np.argsort(changes["change"].to_numpy(), kind="stable")
    change = bands.shown(changes["change"].to_numpy()[order])
    low = bands.shown(changes["change_low"].to_numpy()[order])
    high = bands.shown(changes["change_high"].to_numpy()[order])
    rank = np.arange(1, len(order) + 1)
    colours = np.where(worse[order], red, grey)
    ax_c.vlines(rank, low, high, colors=colours, lw=1.0, alpha=0.6)
    ax_c.scatter(rank, change, s=8, c=colours, zorder=3)
    ax_c.axhline(0.0, color="0.2", lw=0.8)
    ax_c.set_xlim(0, len(order) + 1)
    ax_c.set_xlabel("segments and directions, by their change")
    ax_c.set_ylabel(f"change of MRI, 95 % interval [{bands.units}]")
    ax_c.grid(alpha=0.3)
    fig.suptitle(
        f"Change into {changes['period_to'].iloc[0]}: {int(worse.sum())} of {len(worse)} "
        f"segments and directions got worse (interval above 0 and a rise of {100 * rise:g} % or "
        "more)",
        fontsize=10,
    )
    return fig


def _steps(start, end, value):
    """A value per segment as a step line: x, y with a NaN where a segment does not start at
    the previous one's end."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    x = np.column_stack([start, end]).ravel()
    y = np.repeat(np.asarray(value, float), 2)
    gaps = 2 * (np.flatnonzero(~np.isclose(start[1:], end[:-1], rtol=0, atol=1e-6)) + 1)
    return np.insert(x, gaps, np.nan), np.insert(y, gaps, np.nan)


_DIRECTIONS = {1: "direction +1, along the digitisation", -1: "direction -1, against it"}


def _strip_figure(fleet, rows, road_id, bands, latest) -> Figure:
    """A road's MRI along its chainage with the 95 % interval as a band, one panel per direction
    of travel with values, and the previous period's MRI where there is one."""
    mine = rows[rows["road_id"] == road_id]
    road = fleet.network[fleet.network["road_id"] == road_id]
    length = float(road["end"].max())
    periods = sorted(p for p in mine["period"].dropna().unique() if latest is None or p < latest)
    previous = periods[-1] if periods else None
    directions = sorted(set(mine["direction"]), reverse=True)
    edges = bands.shown(np.asarray(bands.edges))
    shown = bands.shown(mine[["mri", "mri_high"]].to_numpy(dtype=float))
    top = max(float(np.nanmax(shown)) * 1.08, 1.3 * float(edges[-1]))
    fig = Figure(figsize=(10, 0.9 + 2.2 * len(directions)), layout="constrained")
    axes = fig.subplots(len(directions), 1, sharex=True, squeeze=False)[:, 0]
    for ax, direction in zip(axes, directions):
        lower = 0.0
        for upper, colour in zip([*edges, top], bands.colours):
            ax.axhspan(lower, upper, color=to_rgba(colour, 0.13), lw=0, zorder=0)
            lower = upper
        for edge in edges:
            ax.axhline(edge, color="0.45", lw=0.7, ls="--", zorder=1)
        side = mine[mine["direction"] == direction]
        if previous is not None:
            was = side[side["period"] == previous].sort_values("start")
            x, y = _steps(was["start"], was["end"], bands.shown(was["mri"]))
            ax.plot(x, y, color="0.35", lw=0.9, ls="--", label=f"MRI in {previous}", zorder=2)
        now = side[_in_period(side, latest)].sort_values("start")
        if now.empty:
            words = f"not measured{_in(latest)}"
            ax.text(0.5, 0.5, words, transform=ax.transAxes, ha="center", color="0.3")
        x, y = _steps(now["start"], now["end"], bands.shown(now["mri"]))
        _, low = _steps(now["start"], now["end"], bands.shown(now["mri_low"]))
        _, high = _steps(now["start"], now["end"], bands.shown(now["mri_high"]))
        ax.fill_between(x, low, high, color="0.3", alpha=0.28, lw=0, label="95 % interval")
        ax.plot(x, y, color="black", lw=1.3, label=f"MRI{_in(latest)}", zorder=3)
        middle = 0.5 * (now["start"] + now["end"])
        colours = [bands.colours[b] if b >= 0 else "white" for b in now["band"]]
        ax.scatter(
            middle, bands.shown(now["mri"]), c=colours, s=16, edgecolor="0.2", lw=0.4, zorder=4
        )
        ax.set_ylim(0, top)
        ax.set_ylabel(f"MRI [{bands.units}]")
        ax.set_title(_DIRECTIONS[int(direction)], fontsize=9, loc="left")
        ax.grid(alpha=0.25)
    axes[-1].set_xlim(0, length)
    axes[-1].set_xlabel("chainage from the road's start [m]")
    name = road["name"].iloc[0]
    title = f"road {road_id}" + ("" if pd.isna(name) else f" ({name})")
    fig.suptitle(
        f"{title}, {road['functional_class'].iloc[0]}, {length / 1000:.2f} km: MRI per "
        f"segment{_in(latest)}; no band where one pass gives no interval",
        fontsize=10,
    )
    lines = {}  # each line's legend once, whichever panel drew it
    for ax in axes:
        lines.update(zip(*reversed(ax.get_legend_handles_labels())))
    handles = list(lines.values()) + _band_handles(bands)
    fig.legend(handles=handles, fontsize=7.5, loc="outside lower center", ncol=len(handles))
    return fig


# ---------------------------------------------------------------------------------------------
# the summary


def _table(header, lines) -> str:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out)


class _Numbers:
    """IRI in the bands' display units, as text: two decimals in m/km, one in in/mi."""

    def __init__(self, bands):
        self.bands = bands
        self.digits = 1 if bands.units == "in/mi" else 2

    def value(self, iri) -> str:
        v = float(self.bands.shown(iri))
        return "-" if not np.isfinite(v) else f"{v:.{self.digits}f}"

    def interval(self, iri, low, high) -> str:
        if not np.isfinite(float(low)) or not np.isfinite(float(high)):
            return f"{self.value(iri)} (no interval: one pass)"
        return f"{self.value(iri)} [{self.value(low)}, {self.value(high)}]"


def _whole(count) -> str:
    return "-" if pd.isna(count) else str(int(count))


def _chainage(row) -> str:
    return f"{row['start']:.0f}-{row['end']:.0f}"


def _direction(d) -> str:
    return "+1" if int(d) > 0 else "-1"


def _size(fleet, info, store, rows, current, latest) -> list:
    network = fleet.network
    road_km = float((network["end"] - network["start"]).sum()) / 1000.0
    periods = sorted(rows["period"].dropna().unique())
    rated = current[current["band"] >= 0]
    key = ["road_id", "segment", "direction"]
    earlier = len(rows[key].drop_duplicates()) - len(current[key].drop_duplicates())
    lines = [
        f"- **Roads:** {network['road_id'].nunique()}, {road_km:.2f} km of road "
        f"({_lane_km(network).sum():.2f} km of lane), cut into {len(network)} segments of "
        f"{fleet.metadata['segment_length']:g} m.",
        f"- **Segments with values{_in(latest)}:** {len(rated)} segments and directions, "
        f"{rated['km'].sum():.2f} km of lane"
        + (f" ({earlier} more were last measured in an earlier period)." if earlier else "."),
        f"- **Drives:** {info['drives']} by **{info['vehicles']} cars**, {info['passes']} "
        f"passes over segments ({info['excluded']} left out, each with its reason in the "
        "store's passes layer).",
        "- **Periods:** "
        + (
            ", ".join(periods) + f" (the current condition is {latest}'s)."
            if periods
            else "none (the store keeps none: every pass of a segment counts together)."
        ),
        f"- **Store:** `{store.name}`, updated {fleet.metadata.get('updated') or 'never'} "
        f"(roadss {fleet.metadata.get('roadss_version')}).",
    ]
    return lines


def _summary(
    fleet, info, store, rows, current, changes, bands, latest, worst, figures, strips, chosen
):
    """The text of ``summary.md``."""
    numbers = _Numbers(bands)
    units = bands.units
    rise = fleet.metadata["aggregation"]["rise"]
    text = [
        f"# Network report: {store.name}",
        "",
        "Each value is the roughness of one segment in one direction of travel: its MRI (the "
        "mean of the left and right wheel tracks' IRI, the International Roughness Index) from "
        "every usable pass of the fleet's cars, with its 95 % interval (the range that holds the "
        f"segment's true value 19 times in 20). IRI is in **{units}**. The bands: "
        + "; ".join(" ".join(label.split()) for label in bands.labels())
        + ". Kilometres are km of lane: each direction of a segment counts its length once.",
        "",
        "## What the store holds",
        "",
        *_size(fleet, info, store, rows, current, latest),
        "",
        f"## Condition by road class{_in(latest)}",
        "",
    ]
    table = _km_table(fleet, current, bands)
    measured = [c for c in table.columns if c != "not measured"]
    lines = []
    for name, row in [*table.iterrows(), ("all roads", table.sum())]:
        km = row[measured].sum()
        lines.append(
            [name, *(f"{row[c]:.2f}" for c in measured), f"{km:.2f}", f"{row['not measured']:.2f}"]
        )
    text += [
        _table(
            [
                "road class",
                *(f"{c} [km]" for c in measured),
                "with a value [km]",
                "not measured [km]",
            ],
            lines,
        ),
        "",
    ]
    total = table[list(bands.names)].sum()
    if total.sum() > 0:
        shares = ", ".join(f"{n} {100 * total[n] / total.sum():.0f} %" for n in bands.names)
        text += [f"Of the km of lane with a value: {shares}.", ""]
    text += [f"![km of lane per band and road class]({figures['classes'].name})", ""]
    # the distribution
    rated = current[current["band"] >= 0]
    quantiles = (0.0, 0.1, 0.5, 0.9, 1.0)
    lines = []
    for value, label in _VALUES:
        v = rated[value].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        q = np.quantile(v, quantiles) if v.size else np.full(len(quantiles), np.nan)
        lines.append(
            [
                f"{label} [{units}]",
                *(numbers.value(x) for x in q),
                numbers.value(v.mean() if v.size else np.nan),
            ]
        )
    text += [
        "## IRI distribution",
        "",
        f"Over the {len(rated)} segments and directions with a value{_in(latest)}:",
        "",
        _table(["", "lowest", "10 %", "median", "90 %", "highest", "mean"], lines),
        "",
        f"![MRI distribution]({figures['distribution'].name})",
        "",
    ]
    # the roughest
    top = rated.head(worst)
    lines = [
        [
            k,
            row["road_id"],
            row["functional_class"],
            _direction(row["direction"]),
            _chainage(row),
            numbers.interval(row["mri"], row["mri_low"], row["mri_high"]),
            numbers.value(row["iri_left"]),
            numbers.value(row["iri_right"]),
            _whole(row["mri_passes"]),
            _whole(row["vehicles"]),
            row["road_class"] or "-",
            row["band_name"],
        ]
        for k, (_, row) in enumerate(top.iterrows(), 1)
    ]
    text += [
        f"## The {len(top)} roughest segments{_in(latest)}",
        "",
        "By MRI, highest first (the first rows of `segments.csv`). Direction +1 runs along the "
        "road's digitisation, -1 against it; chainage from the road's start.",
        "",
        _table(
            [
                "#",
                "road",
                "class",
                "direction",
                "chainage [m]",
                f"MRI [{units}] [95 % interval]",
                f"IRI left [{units}]",
                f"IRI right [{units}]",
                "passes",
                "cars",
                "ISO 8608",
                "band",
            ],
            lines,
        ),
        "",
    ]
    text += _change_section(fleet, rows, changes, numbers, latest, worst, rise, figures)
    text += _cars_section(fleet)
    text += _strips_section(current, chosen, strips, numbers, bands, latest)
    text += [
        "## The spreadsheet",
        "",
        f"`segments.csv` holds every row of the store's segments layer ({len(rows)} rows: each "
        "segment, direction and period with passes), the latest period first and the roughest "
        f"first within a period: the chainage [m], MRI and IRI left and right [{units}] with "
        "their 95 % intervals (`_low`, `_high`), passes, cars, the ISO 8608 class, the band, "
        "the road's functional class and the change from the segment's previous period with "
        "its interval (`worse`: it got worse).",
        "",
    ]
    return "\n".join(text)


def _change_section(fleet, rows, changes, numbers, latest, worst, rise, figures) -> list:
    text = ["## Change between periods", ""]
    periods = sorted(rows["period"].dropna().unique())
    if len(periods) < 2:
        once = "One period only" if periods else "The store keeps no periods"
        return text + [f"{once}: nothing to compare yet.", ""]
    every = _changes(fleet)
    every = every[np.isfinite(every["change"])]
    lines = []
    for (start, end), pair in every.groupby(["period_from", "period_to"]):
        lines.append(
            [
                f"{start} to {end}",
                len(pair),
                int(pair["worse"].sum()),
                numbers.value(pair["change"].median()),
            ]
        )
    text += [
        f"A segment got worse when its change's 95 % interval lies above zero and its MRI rose "
        f"by {100 * rise:g} % or more (the store's setting). Each segment's change is from the "
        "previous period it was measured in.",
        "",
        _table(
            [
                "periods",
                "segments and directions in both",
                "worse",
                f"median change [{numbers.bands.units}]",
            ],
            lines,
        ),
        "",
    ]
    if not len(changes):
        return text + [f"No segment measured{_in(latest)} was measured before.", ""]
    worse = changes[changes["worse"].astype(bool)]
    bare = int(changes["change_low"].isna().sum())
    text += [
        f"{len(worse)} of {len(changes)} segments and directions measured{_in(latest)} and "
        "before got worse."
        + (
            f" {bare} changes have no interval (a single pass in a period) and cannot be "
            "called worse: see their change in `segments.csv`."
            if bare
            else ""
        ),
        "",
    ]
    if len(worse):
        lines = [
            [
                row["road_id"],
                row["functional_class"],
                _direction(row["direction"]),
                _chainage(row),
                f"{row['period_from']} to {row['period_to']}",
                numbers.value(row["mri_from"]),
                numbers.value(row["mri_to"]),
                numbers.interval(row["change"], row["change_low"], row["change_high"]),
                f"{100 * row['relative']:+.0f} %",
            ]
            for _, row in worse.head(worst).iterrows()
        ]
        units = numbers.bands.units
        text += [
            f"The {len(lines)} that worsened most:" if len(worse) > len(lines) else "They are:",
            "",
            _table(
                [
                    "road",
                    "class",
                    "direction",
                    "chainage [m]",
                    "periods",
                    f"MRI before [{units}]",
                    f"MRI now [{units}]",
                    f"change [{units}] [95 % interval]",
                    "relative",
                ],
                lines,
            ),
            "",
        ]
    return text + [f"![change between periods]({figures['change'].name})", ""]


def _cars_section(fleet) -> list:
    cars = fleet.vehicles
    tolerance = fleet.metadata["aggregation"]["bias_tolerance"]
    text = [
        "## Cars",
        "",
        "Each car's bias is its passes' relative difference from the other cars' on the same "
        f"segments. A car whose whole 95 % interval lies beyond +-{100 * tolerance:g} % is "
        "flagged (its vehicle file or sensors are likely wrong) and its passes are left out of "
        "the segments' values.",
        "",
    ]
    flagged = cars[cars["mri_flagged"].astype(bool)]
    if flagged.empty:
        return text + [f"No car of the {len(cars)} is flagged.", ""]
    lines = [
        [
            row["vehicle"],
            _whole(row["mri_passes"]),
            _whole(row["mri_segments"]),
            f"{100 * row['mri_bias']:+.1f} % "
            f"[{100 * row['mri_low']:+.1f}, {100 * row['mri_high']:+.1f}]",
        ]
        for _, row in flagged.iterrows()
    ]
    return text + [
        f"{len(flagged)} of {len(cars)} cars flagged:",
        "",
        _table(["car", "passes", "segments", "bias of MRI [95 % interval]"], lines),
        "",
    ]


def _strips_section(current, chosen, strips, numbers, bands, latest) -> list:
    roads = current.loc[current["band"] >= 0, "road_id"].nunique()
    rough = bands.names[-1]
    text = [
        "## Roads along their chainage",
        "",
        f"Strip charts of {len(strips)} of the {roads} roads with values{_in(latest)}: those with "
        f"the most km of lane in the band '{rough}', then the highest mean MRI. Each shows the "
        "MRI per segment along the road with its 95 % interval as a band, one panel per "
        "direction, and the previous period's MRI dashed where there is one. The other roads "
        "are in `segments.csv`.",
        "",
    ]
    units = bands.units
    lines = [
        [
            k,
            row["road_id"],
            f"{row['km']:.2f}",
            f"{row['rough_km']:.2f}",
            numbers.value(row["mean"]),
            f"[{path.name}]({path.name})",
        ]
        for k, ((_, row), path) in enumerate(zip(chosen.iterrows(), strips), 1)
    ]
    text += [
        _table(["#", "road", "km of lane", f"km {rough}", f"mean MRI [{units}]", "figure"], lines),
        "",
    ]
    if strips:
        text += [f"![strip chart of road {chosen['road_id'].iloc[0]}]({strips[0].name})", ""]
    return text


def _empty_summary(fleet, info, store) -> str:
    """The text of ``summary.md`` for a store without a usable pass."""
    network = fleet.network
    km = float((network["end"] - network["start"]).sum()) / 1000.0
    return "\n".join(
        [
            f"# Network report: {store.name}",
            "",
            "**The store holds no usable pass yet: no segment has a value, so there is nothing "
            "to rate, count or draw.**",
            "",
            f"It has {network['road_id'].nunique()} roads ({km:.2f} km), cut into "
            f"{len(network)} segments of {fleet.metadata['segment_length']:g} m; "
            f"{info['drives']} drives and {info['passes']} passes ({info['excluded']} left "
            "out). Add drives with "
            "`roadss map add STORE MANIFEST.csv` and write the report again. `segments.csv` "
            "holds the columns' headers only.",
            "",
        ]
    )
