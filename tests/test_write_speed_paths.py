"""The fast paths of the estimate's files and figures against the formulations they replaced.

Each fast path must give the same bytes, bits or pixels as its reference: the compiled CSV writer
against pyarrow's writer (``_write_columns_arrow``, the writer before it), the IRI's segments by
bisection against a mask per segment, the per-segment classes of equal-length segments together
against ``classify_road`` one segment at a time, the track pairs from the per-road IRI against
``track_pair_iri``, the report laid out and drawn once against ``report_figure(...).savefig``,
and the study's coordinator working beside its spawned workers against one worker. No timings:
``benchmarks/`` measures them.
"""

import io

import numpy as np
import pytest

from roadss.core import files
from roadss.core.files import _write_columns_arrow, write_columns
from roadss.road import roughness
from roadss.road.distance import along_distance
from roadss.road.iso8608 import ESTIMATE_BAND, _classify_each, classify_road
from roadss.road.roughness import iri, track_pair_iri
from roadss.simulation.scenario import DriveSettings, drive
from roadss.workflows import pipeline
from roadss.workflows.pipeline import estimate_road


def _values(rng, n):
    """Values over 50 decades and every kind the writer distinguishes."""
    x = rng.standard_normal(n) * 10.0 ** rng.integers(-25, 26, n)
    special = [0.0, -0.0, 1.0, -2.5, 123456789.0, 0.1234567885, 1.0000000005, 1e25, np.nan]
    special += [-np.nan, np.inf, -np.inf, 5e-324, -5e-324, 2.2250738585072014e-308]
    special += [1.7976931348623157e308, -1.7976931348623157e308, 1e22, 1e23, 999999999.5]
    special += [9999999995.0, 0.5, 1e-6, 9.9999999995e-7, 1e-7, 1e9, 1e10, 12345678950.0]
    x[: len(special)] = special
    return x


def _ties(rng):
    """Exact halves at every digit count (odd integers / 2, exact in binary) and near them."""
    t = np.concatenate([(2 * rng.integers(1, 10**d, 500) + 1) * 0.5 for d in range(1, 13)])
    near = np.concatenate([np.nextafter(t, 0), np.nextafter(t, np.inf)])
    return np.concatenate([t, -t, near, [0.125, 0.375, 2.5, 3.5, 0.0009765625]])


def _powers():
    """Powers of ten and their neighbours: where the decimal exponent is decided."""
    p = 10.0 ** np.arange(-30, 31)
    return np.concatenate([np.nextafter(p, 0), p, np.nextafter(p, np.inf)])


def _same_text(tmp_path, columns, **options):
    write_columns(tmp_path / "fast.csv", columns, **options)
    digits, delimiter = options.get("digits", 9), options.get("delimiter", ",")
    head = options.get("preamble") or delimiter.join(columns) + "\n"
    with np.errstate(all="ignore"):  # the reference's scaling overflows past 1e300
        _write_columns_arrow(tmp_path / "ref.csv", columns, digits, delimiter, head)
    fast, ref = (tmp_path / "fast.csv").read_bytes(), (tmp_path / "ref.csv").read_bytes()
    assert fast == ref


@pytest.mark.parametrize("digits", [1, 4, 9, 10, 12, 13, 15])
def test_compiled_writer_prints_what_pyarrow_printed(tmp_path, digits):
    rng = np.random.default_rng(digits)
    x, ties, powers = _values(rng, 20000), _ties(rng), _powers()
    n = 3000
    columns = {
        "x": x[:n],
        "ties": np.resize(ties, n),
        "powers": np.resize(powers, n),
        "time": np.arange(n) / 1000.0,
        "ints": rng.integers(-(10**12), 10**12, n).astype(float),
    }
    for delimiter in (",", " "):
        _same_text(tmp_path, columns, digits=digits, delimiter=delimiter)
    _same_text(tmp_path, {"x": x}, digits=digits)
    _same_text(tmp_path, {"ties": ties}, digits=digits)


def test_compiled_writer_across_blocks_and_calls(tmp_path, monkeypatch):
    # Tiny blocks and a buffer of one block per call: every return of the compiled loop, the
    # blocks it hands to Python (values it leaves undecided: below 1e-14, or near a half from
    # 1e9 on) at their first and last rows, and a last short block.
    monkeypatch.setattr(files, "_BLOCK_ROWS", 7)
    monkeypatch.setattr(files, "_BUFFER_BYTES", 0)
    rng = np.random.default_rng(3)
    n = 200
    a = rng.standard_normal(n) * 1e-3
    undecided = [3e-17, -12345678950.0, 4.5e-300, 12345678950.0, 1e-15, 5e-324, 2e-16]
    a[[0, 6, 7, 13, 14, 99, n - 1]] = undecided
    b = rng.standard_normal(n) * 10.0
    b[[6, 7, 50]] = [np.nan, 0.125, -0.0]
    _same_text(tmp_path, {"a": a, "b": b})
    _same_text(tmp_path, {"a": a}, digits=10, delimiter=" ", preamble="ERD\nEND\n")


def test_compiled_writer_empty_and_one_row(tmp_path):
    _same_text(tmp_path, {"a": np.array([0.1]), "b": np.array([-3.0])})
    write_columns(tmp_path / "e.csv", {"a": np.array([]), "b": np.array([])})
    assert (tmp_path / "e.csv").read_text() == "a,b\n"
    with pytest.raises(ValueError, match="equal length"):
        write_columns(tmp_path / "e.csv", {"a": np.zeros(3), "b": np.zeros(2)})
    with pytest.raises(ValueError, match="digits"):
        write_columns(tmp_path / "e.csv", {"a": np.zeros(3)}, digits=0)


def _segments_by_mask(q, w, rel, segment_length):
    """The IRI's segments as computed before: a mask over the whole profile per segment."""
    segments, start, total = [], 0.0, q[-1] + w[-1]
    while start < total - 1e-9:
        end = min(start + segment_length, total)
        if end - start >= 0.5 * segment_length or not segments:
            sel = (q >= start - 1e-9) & (q < end - 1e-9)
            value = 1000 * np.dot(w[sel], rel[sel]) / w[sel].sum()
            segments.append({"start": float(start), "end": float(end), "iri": float(value)})
        start = end
    return segments


@pytest.mark.parametrize("seed", range(4))
def test_iri_segments_by_bisection_are_those_of_the_masks(seed):
    rng = np.random.default_rng(seed)
    n = 20000
    uniform = seed % 2 == 0
    q = np.arange(n) * 0.05 if uniform else np.cumsum(rng.uniform(0.001, 0.2, n))
    q -= q[0]
    w = np.append(np.diff(q), 0.05)
    rel = np.abs(rng.standard_normal(n)) * 1e-3
    for length in (100.0, 37.5, 0.05 * 250, q[-1] * 2):
        assert roughness._segments(q, w, rel, length) == _segments_by_mask(q, w, rel, length)


@pytest.fixture(scope="module")
def drive_c():
    sensors, _ = drive("C", 1, DriveSettings(duration=60.0), snr_db=20.0)
    return sensors


@pytest.fixture(scope="module")
def estimate(drive_c):
    return estimate_road(drive_c, speed=15.0, segment_length=50.0)


def test_segment_classes_together_are_those_of_each_segment(estimate, drive_c):
    # bit for bit: each segment's Gd(n0) and class as classify_road gives them alone
    dx, on_grid = along_distance(estimate.roads, drive_c.fs, 15.0)  # as estimate_road has them
    rng = np.random.default_rng(0)
    rows = np.cumsum(rng.standard_normal((60, 4001)), axis=1) * 1e-3
    rows -= rows.mean(axis=1, keepdims=True)
    together = _classify_each(rows, 0.025, band=ESTIMATE_BAND)
    alone = [classify_road(r, 0.025, band=ESTIMATE_BAND) for r in rows]
    assert [(f.road_class, f.gd_n0, f.waviness) for f in together] == [
        (f.road_class, f.gd_n0, f.waviness) for f in alone
    ]
    for name, road in zip(estimate.road_names, on_grid):
        segments = estimate.iri_segments[name]
        expected = []
        for seg in segments:
            part = road[int(round(seg["start"] / dx)) : int(round(seg["end"] / dx)) + 1]
            fit = classify_road(part - part.mean(), dx, band=ESTIMATE_BAND)
            expected.append({**seg, "road_class": fit.road_class, "gd_n0": fit.gd_n0})
            expected[-1].pop("iri")
            expected[-1].pop("lift_off", None)  # an IRI segment's own, not the class's
        assert estimate.class_segments[name] == expected


def test_a_segment_that_cannot_be_classified_is_none_alone():
    # a flat stretch has no spectrum: it alone gets None, the others of its length their class
    rng = np.random.default_rng(1)
    road = np.cumsum(rng.standard_normal(8000)) * 1e-3
    road[2000:4001] = road[2000]  # the second segment, 50-100 m
    segments = [{"start": s, "end": s + 50.0, "iri": 1.0} for s in (0.0, 50.0, 100.0, 150.0)]
    classes = pipeline._segment_classes(road, 0.025, segments)
    assert [c["road_class"] is None for c in classes] == [False, True, False, False]
    for seg, c in zip(segments, classes):
        if c["road_class"] is not None:
            part = road[int(round(seg["start"] / 0.025)) : int(round(seg["end"] / 0.025)) + 1]
            assert c["gd_n0"] == classify_road(part - part.mean(), 0.025, band=ESTIMATE_BAND).gd_n0


def test_track_pairs_are_those_of_track_pair_iri(estimate, drive_c):
    """The summary's IRI, MRI and HRI are track_pair_iri's of the estimated profiles, each value
    the road's by the estimate's correction (at the drive's one speed)."""
    dx, on_grid = along_distance(estimate.roads, drive_c.fs, 15.0)  # as estimate_road has them
    roads = dict(zip(estimate.road_names, on_grid))
    fix = estimate.iri_correction
    for pair in estimate.track_pairs.values():
        left, right = pair["left"], pair["right"]
        expected = track_pair_iri(roads[left], roads[right], dx, 50.0).to_dict()
        both = {left: 0.5, right: 0.5}
        for got, want in zip(pair["segments"], expected["segments"]):
            road_left = fix.correct(want["iri_left"], left, 15.0)
            road_right = fix.correct(want["iri_right"], right, 15.0)
            assert got["iri_left"] == pytest.approx(road_left, rel=1e-12)
            assert got["iri_right"] == pytest.approx(road_right, rel=1e-12)
            assert got["mri"] == pytest.approx(0.5 * (road_left + road_right), rel=1e-12)
            assert got["hri"] == pytest.approx(fix.correct(want["hri"], both, 15.0), rel=1e-12)
        road_left = fix.correct(expected["iri_left"], left, 15.0)
        road_right = fix.correct(expected["iri_right"], right, 15.0)
        assert pair["mri"] == pytest.approx(0.5 * (road_left + road_right), rel=1e-12)
        assert pair["hri"] == pytest.approx(fix.correct(expected["hri"], both, 15.0), rel=1e-12)
    for name in estimate.road_names:
        assert estimate.profile_iri[name] == iri(roads[name], dx, 50.0).iri
        whole = fix.correct(estimate.profile_iri[name], name, 15.0)
        assert estimate.iri[name] == pytest.approx(whole, rel=1e-12)


def _pixels(png):
    from PIL import Image  # matplotlib's own dependency

    return np.asarray(Image.open(io.BytesIO(png)))


@pytest.mark.parametrize("model", ["full", "quarter", "roll"])
def test_report_drawn_once_is_the_same_image(model):
    from roadss.workflows.plotting import _save_report, report_figure

    sensors, _ = drive("D", 2, DriveSettings(duration=40.0), snr_db=20.0)
    est = estimate_road(sensors, speed=15.0, model=model, segment_length=30.0)
    reference, fast = io.BytesIO(), io.BytesIO()
    report_figure(est).savefig(reference, dpi=110, format="png")
    _save_report(est, fast, est.on_distance_grid(), dpi=110)
    assert np.array_equal(_pixels(reference.getvalue()), _pixels(fast.getvalue()))


def test_written_files_are_those_of_the_writers_alone(tmp_path, estimate):
    # the tables written on a second thread while the report is drawn: the same bytes as
    # each writer gives alone
    paths = estimate.write(tmp_path / "out")
    grid, on_grid = estimate.on_distance_grid()
    roads, flags = dict(zip(estimate.road_names, estimate.roads)), {}
    if estimate.lifted is not None and estimate.lifted.any():  # NaN under a lifted wheel
        roads = {n: np.where(f, np.nan, r) for (n, r), f in zip(roads.items(), estimate.lifted)}
        flags = {f"lift_off_{n}": f.astype(float) for n, f in zip(roads, estimate.lifted)}
    frame = {
        "time": estimate.time,
        "distance": estimate.distance,
        **roads,
        **estimate._positions(estimate.distance),
        **flags,
    }
    _write_columns_arrow(tmp_path / "p.csv", frame, 9, ",", ",".join(frame) + "\n")
    assert paths[0].read_bytes() == (tmp_path / "p.csv").read_bytes()
    spatial = {
        "distance": grid,
        **dict(zip(estimate.road_names, on_grid)),
        **estimate._positions(grid),
    }
    _write_columns_arrow(tmp_path / "s.csv", spatial, 9, ",", ",".join(spatial) + "\n")
    assert paths[1].read_bytes() == (tmp_path / "s.csv").read_bytes()
    assert [p.name for p in tmp_path.joinpath("out").iterdir() if p.name.startswith(".")] == []


def test_the_coordinator_works_beside_its_workers(tmp_path):
    from roadss.workflows.study import StudyConfig, read_results, run_study

    small = StudyConfig(
        road_classes=("B", "D"),
        seeds=2,
        duration=6.0,
        settle=1.0,
        models=("quarter",),
        methods=("ica", "rts"),
    )
    run_study(small, tmp_path / "one", workers=1, progress=False)
    run_study(small, tmp_path / "three", workers=3, progress=False)

    def metrics(rows):
        return {
            r["key"]: {k: v for k, v in r.items() if not k.endswith("_s") and k != "traceback"}
            for r in rows
        }

    one, three = read_results(tmp_path / "one"), read_results(tmp_path / "three")
    assert len(three) == len({r["key"] for r in three}) == 4
    assert metrics(one) == metrics(three)
