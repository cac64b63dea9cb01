"""What the figures show that can be checked without looking: axis ends, legends, colours by
band, which points are joined by lines.

The road report (:func:`roadss.workflows.plotting.report_figure`), the comparison
(:func:`roadss.workflows.comparison.comparison_figure`) and the study report's two figures
(:func:`roadss.workflows.study_report.study_report`).
"""

import dataclasses
import json

import numpy as np
import pytest
from matplotlib.colors import to_hex

from roadss.core.metrics import band_limit
from roadss.core.registry import ESTIMATORS, ROAD_CLASSES
from roadss.road.iri_bands import FHWA_EDGES, Bands
from roadss.simulation.scenario import DriveSettings, drive
from roadss.workflows import study_report as study_report_module
from roadss.workflows.comparison import ComparisonConfig, comparison_figure
from roadss.workflows.pipeline import estimate_road
from roadss.workflows.plotting import JOIN_MIN_POINTS, mac_series, report_figure

#: The federal bands' colour by name.
IRI_BAND_COLOURS = dict(zip(Bands().names, Bands().colours))

SETTINGS = DriveSettings(duration=20.0, speed=15.0)


def _estimate(road_class, scale=1.0, seed=5):
    """RTS on the full car (nominal mass, nothing identified) of a drive whose road is the
    class's times ``scale`` (the car is linear: its sensors scale with the road)."""
    sensors, _ = drive(road_class, seed, SETTINGS)
    sensors = dataclasses.replace(sensors, signals=scale * np.asarray(sensors.signals))
    return estimate_road(sensors, speed=SETTINGS.speed, identify="none")


@pytest.fixture(scope="module")
def rough():
    return _estimate("C")


@pytest.fixture(scope="module")
def smooth():
    # half the amplitude of a class A road: IRI about 1.1 m/km, good by the FHWA's bands
    return _estimate("A", scale=0.5)


def _axes(fig, label):
    return [ax for ax in fig.axes if ax.get_label() == label]


def _bar_colours(fig):
    (ax,) = _axes(fig, "iri")
    return [to_hex(bar.get_facecolor()) for bars in ax.containers for bar in bars]


def _legend_colour(fig, band):
    (ax,) = _axes(fig, "iri")
    legend = ax.get_legend()
    for text, handle in zip(legend.get_texts(), legend.legend_handles):
        if text.get_text().startswith(band):
            return to_hex(handle.get_facecolor())
    raise AssertionError(f"no {band!r} entry in the IRI key")


# --- the road report ---------------------------------------------------------------------


def test_report_one_profile_panel_per_axle_with_left_and_right(rough):
    fig = report_figure(rough)
    panels = _axes(fig, "profile")
    assert len(panels) == 2
    assert [ax.get_title(loc="left").split(":")[0] for ax in panels] == [
        "front axle",
        "rear axle",
    ]
    for ax, roads in zip(panels, (("road_fl", "road_fr"), ("road_rl", "road_rr"))):
        labels = [line.get_label() for line in ax.get_lines()]
        assert labels == [f"left ({roads[0]})", f"right ({roads[1]})"]
        assert ax.get_lines()[0].get_color() != ax.get_lines()[1].get_color()
        assert "wavelengths 1-50 m" in ax.get_title(loc="left")


def test_report_x_axis_ends_where_the_data_end(rough):
    fig = report_figure(rough)
    grid, _ = rough.on_distance_grid()
    for ax in fig.axes:
        assert ax.get_xlim() == pytest.approx((grid[0], grid[-1]))
        for line in ax.get_lines():
            x = np.asarray(line.get_xdata(), dtype=float)
            if x.size > 2:  # a profile, not a threshold line
                assert x.max() <= grid[-1] + 1e-9


def test_report_profiles_are_in_the_class_band(rough):
    """A long-wave drift (here a 0.3 m start transient over 20 m and a 1 m trend) is not in the
    plotted profile: what is drawn is the estimate band-passed to wavelengths 1-50 m."""
    grid, on_grid = rough.on_distance_grid()
    dx = grid[1] - grid[0]
    distance = rough.distance - rough.distance[0]
    drift = 0.3 * np.exp(-distance / 20.0) + distance / distance[-1]
    drifting = dataclasses.replace(rough, roads=rough.roads + drift)
    drawn = [ax.get_lines()[0] for ax in _axes(report_figure(drifting), "profile")]
    reach = max(np.abs(line.get_ydata()).max() for line in drawn)
    in_band = 1e3 * np.abs(band_limit(on_grid, 1.0 / dx, 1.0, (1.0, 50.0))).max()
    assert reach < 1.6 * in_band < 0.3 * 1e3  # mm: the drift of up to 1.3 m is not drawn


def test_report_iri_bars_of_a_rough_road_are_poor(rough):
    assert all(v > FHWA_EDGES[1] for v in rough.iri.values())  # class C: about 8 m/km
    fig = report_figure(rough)
    colours = _bar_colours(fig)
    assert len(colours) == sum(len(s) for s in rough.iri_segments.values())
    assert set(colours) == {to_hex(IRI_BAND_COLOURS["poor"])}
    assert _legend_colour(fig, "poor") == to_hex(IRI_BAND_COLOURS["poor"])


def test_report_iri_bars_of_a_smooth_road_are_good(smooth):
    segments = [s["iri"] for segs in smooth.iri_segments.values() for s in segs]
    assert max(segments) < FHWA_EDGES[0]
    fig = report_figure(smooth)
    assert set(_bar_colours(fig)) == {_legend_colour(fig, "good")}
    assert _legend_colour(fig, "good") == to_hex(IRI_BAND_COLOURS["good"])
    # the same road against stricter bands of an agency: fair, and the key says whose
    strict = report_figure(smooth, Bands(edges=(0.5, 3.0)))
    assert set(_bar_colours(strict)) == {to_hex(IRI_BAND_COLOURS["fair"])}
    assert "federal" not in _axes(strict, "iri")[0].get_legend().get_title().get_text()


def test_report_keys_name_both_scales_and_the_source(rough):
    fig = report_figure(rough)
    (ax_i,) = _axes(fig, "iri")
    legend = ax_i.get_legend()
    assert legend.get_title().get_text() == "US federal bands (23 CFR 490)"
    assert [t.get_text() for t in legend.get_texts()] == [
        "good < 1.50 m/km (< 95 in/mi)",
        "fair 1.50 - 2.68 m/km (95 - 170 in/mi)",
        "poor > 2.68 m/km (> 170 in/mi)",
    ]
    (ax_c,) = _axes(fig, "class")
    key = ax_c.get_legend()
    assert "ISO 8608" in key.get_title().get_text()
    assert sorted(t.get_text() for t in key.get_texts()) == list(ROAD_CLASSES)
    # the class colours are not the condition bands' colours: two scales, two palettes
    classes = {to_hex(h.get_facecolor()) for h in key.legend_handles}
    assert not classes & {to_hex(c) for c in IRI_BAND_COLOURS.values()}


# --- comparison and study figures ---------------------------------------------------------


def _series_lines(ax):
    """The data lines of ``ax``: the noisy points' (gid "series") and the clean ones' ("clean"),
    not the error bars' caps nor the dotted clean separator."""
    return [line for line in ax.get_lines() if line.get_gid() in ("series", "clean")]


def _check_clean_stands_alone(ax, n_series):
    """Noise-free points: one per series, right of the separator, and no line joins them."""
    (sep,) = [line for line in ax.get_lines() if line.get_gid() == "clean separator"]
    x_sep = sep.get_xdata()[0]
    clean = [line for line in _series_lines(ax) if line.get_gid() == "clean"]
    assert len(clean) == n_series
    for line in clean:
        assert len(line.get_xdata()) == 1 and line.get_xdata()[0] > x_sep
        assert line.get_linestyle() == "None"
    for line in _series_lines(ax):
        if line.get_gid() != "clean":
            assert np.all(np.asarray(line.get_xdata(), dtype=float) < x_sep)
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert "clean" in labels and "50" not in labels


def _comparison_rows(cfg):
    """Rows as :func:`run_comparison` writes them, with made-up MACs; rts and rts-payload give
    the same value everywhere, so their lines lie on one another."""
    base = {"ica": 0.4, "kalman": 0.6, "rts": 0.9, "rts-payload": 0.9}
    rows = []
    for model in cfg.models:
        for method in ESTIMATORS:
            for snr in cfg.snr_db:
                for mass in cfg.mass_factors:
                    drop = 0.0 if snr is None else 0.1 / (1.0 + snr)
                    rows.append(
                        {
                            "model": model,
                            "method": method,
                            "snr_db": "none" if snr is None else snr,
                            "mass_factor": mass,
                            "road": "road",
                            "mac_band": base[method] - drop - 0.05 * (mass - 1.0),
                        }
                    )
    return rows


def test_comparison_clean_point_apart_one_legend_distinct_styles():
    cfg = ComparisonConfig(models=("quarter", "full"))
    fig = comparison_figure(_comparison_rows(cfg), cfg)
    assert len(fig.legends) == 1
    assert [t.get_text() for t in fig.legends[0].get_texts()] == list(ESTIMATORS)
    assert all(ax.get_legend() is None for ax in fig.axes)
    top = [ax for ax in fig.axes if "nominal mass" in ax.get_title()]
    bottom = [ax for ax in fig.axes if "SNR" in ax.get_title()]
    assert len(top) == len(bottom) == len(cfg.models)
    for ax in top:
        _check_clean_stands_alone(ax, len(ESTIMATORS))
        joined = [line for line in _series_lines(ax) if line.get_gid() != "clean"]
        assert all(line.get_linestyle() != "None" for line in joined)  # 4 SNR values: lines
        # rts and rts-payload lie on one another: they differ in marker and line style
        styles = {(line.get_marker(), line.get_linestyle()) for line in joined}
        assert len(styles) == len(ESTIMATORS)
    for ax in bottom:  # three payloads: points side by side, not joined
        assert len(cfg.mass_factors) < JOIN_MIN_POINTS
        lines = _series_lines(ax)
        assert all(line.get_linestyle() == "None" for line in lines)
        xs = [tuple(np.round(np.asarray(line.get_xdata(), dtype=float), 9)) for line in lines]
        assert len(set(xs)) == len(xs)  # no two series at the same x


def _study_folder(tmp_path):
    """A results.jsonl of a made-up study: 2 classes x 2 seeds, SNR none/20/10/5, payloads 1.0
    and 1.4, the RTS smoother on the quarter and the full car."""
    lines = []
    for road_class in "AC":
        for seed in (0, 1):
            for snr in (None, 20.0, 10.0, 5.0):
                for mass in (1.0, 1.4):
                    noise = 0.0 if snr is None else 0.2 / snr
                    lines.append(
                        {
                            "key": f"{road_class}{seed}{snr}{mass}",
                            "error": "",
                            "road_class": road_class,
                            "seed": seed,
                            "speed": 15.0,
                            "snr_db": snr,
                            "mass_factor": mass,
                            "quarter.rts.mac_band": 0.87 + 0.1 * (mass - 1.0) - noise,
                            "full.rts.mac_band": 0.999 - 0.3 * (mass - 1.0) - noise + 0.001 * seed,
                        }
                    )
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    return tmp_path


def test_study_figures(tmp_path, monkeypatch):
    figures = {}

    def keep(fig, path, dpi=120):
        figures[path.name] = fig
        return path

    monkeypatch.setattr(study_report_module, "save_figure", keep)
    study_report_module.study_report(_study_folder(tmp_path))
    assert set(figures) == {"mac_vs_snr.png", "mac_vs_mass.png"}

    (ax,) = figures["mac_vs_snr.png"].axes
    _check_clean_stands_alone(ax, 2)
    assert len(ax.get_legend().get_texts()) == 2

    (ax,) = figures["mac_vs_mass.png"].axes
    lines = _series_lines(ax)
    assert len(lines) == 2  # two series, two payloads each
    for line in lines:
        assert line.get_linestyle() == "None"  # two x values: points with error bars, no line
        assert len(line.get_xdata()) == 2
    assert len(ax.collections) >= 2  # the error bars
    assert (
        len({tuple(np.round(np.asarray(line.get_xdata(), dtype=float), 9)) for line in lines}) == 2
    )  # side by side
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "1.4"]


def test_mac_series_joins_only_enough_points():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    few = {"a": ([1.0, 2.0, 3.0], [0.5, 0.6, 0.7], None)}
    many = {"b": ([1.0, 2.0, 3.0, 4.0], [0.5, 0.6, 0.7, 0.8], [0.01] * 4)}
    mac_series(ax, few)
    assert _series_lines(ax)[-1].get_linestyle() == "None"
    ax = Figure().subplots()
    mac_series(ax, many)
    assert _series_lines(ax)[-1].get_linestyle() != "None"
    with pytest.raises(ValueError, match="snr_axis"):
        mac_series(Figure().subplots(), {"c": ([None, 5.0], [0.9, 0.8], None)})
