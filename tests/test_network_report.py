"""The network report (roadss.workflows.network_report) and the roads' functional class.

The references are computed here from the store's own tables (read with
:func:`~roadss.network.store.read_store`), not from the report's code: the km of lane from each
segment's start and end, the bands by :meth:`~roadss.road.iri_bands.Bands.band_of`, the roughest
segments by sorting the store's MRI, the unit conversion from the inch (0.0254 m) and the mile
(1609.344 m): 1 m/km = 63360 / 1000 in/mi = 63.36 in/mi. Which segments got worse and which car
is biased comes from how the passes were made (a rise of 60 % on known segments, a car reading
30 % high), well beyond the noise (3 % per pass) and the store's rules (a rise of 20 %, a bias of
3 %).
"""

import hashlib
import re
import sqlite3

import numpy as np
import pandas as pd
import pyogrio
import pyproj
import pytest
import shapely
from matplotlib.image import imread

from roadss.network.fleet import synthetic_network
from roadss.network.roads import RoadNetwork, read_network, write_network
from roadss.network.store import add_passes, create_store, read_store
from roadss.road.iri_bands import Bands, parse_bands
from roadss.workflows.network_report import write_network_report

CRS = pyproj.CRS.from_epsg(32633)
X0, Y0 = 500000.0, 5800000.0
IN_PER_MI = 63360 / 1000  # inches in a mile over metres in a km
KEY = ["road_id", "segment", "direction"]
WORSENED = [("a", s, 1) for s in range(4)]  # their passes in February read 60 % higher
BIASED = "car9"  # reads 30 % high


def make_network():
    """Road a: 1 km east, arterial (10 segments of 100 m); b: 600 m north, one way, local (6);
    c: 1.25 km north, no class (13, the last 50 m); d: 400 m west, local, never driven."""
    lines = (
        shapely.LineString([(X0, Y0), (X0 + 1000, Y0)]),
        shapely.LineString([(X0 + 1000, Y0), (X0 + 1000, Y0 + 600)]),
        shapely.LineString([(X0, Y0), (X0, Y0 + 1250)]),
        shapely.LineString([(X0, Y0), (X0 - 400, Y0)]),
    )
    oneway = np.array([False, True, False, False])
    classes = ("arterial", "local", None, "local")
    return RoadNetwork(("a", "b", "c", "d"), lines, oneway, (None,) * 4, CRS, classes)


def truth(road, segment, direction, month):
    """A known MRI [m/km] per segment, direction and month: 0.8 to 4.4, across the bands."""
    base = {"a": 0.8 + 0.3 * segment, "b": 2.2 + 0.1 * segment, "c": 1.2 + 0.25 * segment}[road]
    base += 0.15 * (direction < 0)
    return base * (1.6 if month == 2 and (road, segment, direction) in WORSENED else 1.0)


ROUTES = {
    1: [("a", range(10), 1), ("a", range(10), -1), ("b", range(6), 1), ("c", range(13), 1)],
    2: [("a", range(10), 1), ("c", range(8), 1), ("c", range(8), -1)],
}


def batch(month, cars, seed):
    """Drives of ``cars`` in ``month`` of 2026 over ROUTES[month], and their passes."""
    rng = np.random.default_rng(seed)
    drives, passes = [], []
    for k, car in enumerate(cars):
        drive = f"m{month}-{car}"
        drives.append(
            {
                "drive": drive,
                "vehicle": car,
                "file": f"/data/{drive}.csv",
                "sha256": hashlib.sha256(drive.encode()).hexdigest(),
                "start": f"2026-{month:02d}-{k + 3:02d}T08:00:00",
            }
        )
        gain = 1.3 if car == BIASED else 1.0
        for road, segments, direction in ROUTES[month]:
            for segment in segments:
                true = truth(road, segment, direction, month) * gain
                left, right = true * (1 + rng.normal(0, 0.03, 2))
                passes.append(
                    {
                        "drive": drive,
                        "road_id": road,
                        "segment": segment,
                        "direction": direction,
                        "iri_left": left,
                        "iri_right": right,
                        "mri": (left + right) / 2,
                    }
                )
    return pd.DataFrame(drives), pd.DataFrame(passes)


@pytest.fixture(scope="module", params=[1, 2])
def store(request, tmp_path_factory):
    path = tmp_path_factory.mktemp(f"store{request.param}") / "fleet.gpkg"
    create_store(path, make_network(), 100.0, period="month")
    add_passes(path, *batch(1, ["car1", "car2", "car3", BIASED], request.param))
    add_passes(path, *batch(2, ["car1", "car2", "car3"], 100 + request.param))
    return path


@pytest.fixture(scope="module")
def report(store):
    out = store.parent / "report"
    return out, write_network_report(store, out, worst=8)


def md_table(text, heading):
    """The rows (cells as text) of the first Markdown table after the line ``heading``."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith(heading))
    rows = []
    for line in lines[start + 1 :]:
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip("|").split("|")])
        elif rows:
            break
    return rows[0], rows[2:]  # the header, then the rows after the --- line


def current_rows(store_path):
    """The store's latest period's segments with their lane km and functional class."""
    fleet = read_store(store_path)
    rows = fleet.segments.merge(fleet.network[["road_id", "segment", "functional_class"]])
    rows = rows[rows["period"] == rows["period"].max()].copy()
    rows["km"] = (rows["end"] - rows["start"]) / 1000.0
    return fleet, rows


def test_km_per_band_add_up_to_the_km_with_values(store, report):
    out, _ = report
    fleet, rows = current_rows(store)
    bands = Bands()
    rows["band"] = [bands.names[b] for b in bands.band_of(rows["mri"].to_numpy())]
    header, lines = md_table((out / "summary.md").read_text(), "## Condition by road class")
    table = {line[0]: dict(zip(header, line)) for line in lines}
    for name in ("arterial", "local", "unclassified", "all roads"):
        mine = rows if name == "all roads" else rows[rows["functional_class"] == name]
        for band in bands.names:
            want = mine.loc[mine["band"] == band, "km"].sum()
            # two decimals in the summary: within 0.005 km
            assert float(table[name][f"{band} [km]"]) == pytest.approx(want, abs=0.0051)
        assert float(table[name]["with a value [km]"]) == pytest.approx(mine["km"].sum(), abs=5e-3)
    # the network's lanes: two-way roads twice; d is never driven, b one way
    lanes = {"arterial": 2.0, "local": 0.6 + 0.8, "unclassified": 2.5}
    for name, km in lanes.items():
        got = float(table[name]["with a value [km]"]) + float(table[name]["not measured [km]"])
        assert got == pytest.approx(km, abs=0.011)
    csv = pd.read_csv(out / "segments.csv")
    now = csv[csv["period"] == rows["period"].iloc[0]]
    km = (now["end [m]"] - now["start [m]"]) / 1000.0
    for band in bands.names:
        want = rows.loc[rows["band"] == band, "km"].sum()
        assert km[now["band"] == band].sum() == pytest.approx(want, rel=1e-12, abs=1e-12)
    assert km.sum() == pytest.approx(rows["km"].sum(), rel=1e-12)


def test_the_worst_list_is_sorted_and_is_the_csvs_top(store, report):
    out, _ = report
    _, rows = current_rows(store)
    header, lines = md_table((out / "summary.md").read_text(), "## The 8 roughest segments")
    assert len(lines) == 8
    mri = [float(line[header.index("MRI [m/km] [95 % interval]")].split()[0]) for line in lines]
    assert mri == sorted(mri, reverse=True)
    expected = rows.sort_values("mri", ascending=False).head(8)
    np.testing.assert_allclose(mri, expected["mri"], atol=0.0051)  # two decimals
    csv = pd.read_csv(out / "segments.csv", dtype={"road_id": str})
    top = csv.head(8)
    assert [line[1] for line in lines] == list(top["road_id"])
    assert [int(line[3]) for line in lines] == list(top["direction"])
    assert [line[4] for line in lines] == [
        f"{s:.0f}-{e:.0f}" for s, e in top[["start [m]", "end [m]"]].to_numpy()
    ]
    np.testing.assert_allclose(top["mri [m/km]"], expected["mri"], rtol=1e-12)
    # each row's interval and counts as the store has them
    for line, (_, row) in zip(lines, expected.iterrows()):
        assert line[header.index("MRI [m/km] [95 % interval]")] == (
            f"{row['mri']:.2f} [{row['mri_low']:.2f}, {row['mri_high']:.2f}]"
        )
        assert int(line[header.index("passes")]) == row["mri_passes"]
        assert int(line[header.index("cars")]) == row["vehicles"]


def test_the_csv_holds_every_row_with_its_band(store, report):
    out, _ = report
    fleet = read_store(store)
    csv = pd.read_csv(out / "segments.csv", dtype={"road_id": str})
    assert len(csv) == len(fleet.segments)
    both = csv.merge(fleet.segments, on=KEY + ["period"])
    assert len(both) == len(csv)
    names = np.array(Bands().names)[Bands().band_of(both["mri"].to_numpy())]
    assert list(both["band"]) == list(names)
    np.testing.assert_allclose(both["mri [m/km]"], both["mri"], rtol=1e-12)
    np.testing.assert_allclose(both["iri_left_high [m/km]"], both["iri_left_high"], rtol=1e-12)
    classes = fleet.network.set_index(["road_id", "segment"])["functional_class"]
    assert list(both["functional_class"]) == list(
        classes.reindex(pd.MultiIndex.from_frame(both[["road_id", "segment"]]))
    )


def test_in_per_mi(store, tmp_path):
    bands = parse_bands("95,170", units="in/mi")
    write_network_report(store, tmp_path, bands, worst=5, roads=1)
    fleet = read_store(store)
    csv = pd.read_csv(tmp_path / "segments.csv", dtype={"road_id": str})
    both = csv.merge(fleet.segments, on=KEY + ["period"])
    for value in ("mri", "mri_low", "iri_right"):
        np.testing.assert_allclose(both[f"{value} [in/mi]"], both[value] * IN_PER_MI, rtol=1e-12)
    # the bands by the m/km values against the edges 95 and 170 in/mi
    mri = both["mri"].to_numpy() * IN_PER_MI
    want = np.where(mri < 95, "good", np.where(mri <= 170, "fair", "poor"))
    assert list(both["band"]) == list(want)
    summary = (tmp_path / "summary.md").read_text()
    assert "IRI is in **in/mi**" in summary and "[m/km]" not in summary
    header, lines = md_table(summary, "## The 5 roughest segments")
    first = float(lines[0][header.index("MRI [in/mi] [95 % interval]")].split()[0])
    assert first == pytest.approx(
        fleet.segments.loc[fleet.segments["period"] == "2026-02", "mri"].max() * IN_PER_MI,
        abs=0.051,
    )


def test_two_periods_give_the_change_and_the_worsened_segments(store, report):
    out, files = report
    assert out / "change.png" in files
    fleet = read_store(store)
    changes = fleet.changes[fleet.changes["period_to"] == "2026-02"]
    worse = changes[changes["mri_worse"]]
    # the made rise of 60 % is found on every worsened segment, and nowhere else
    assert sorted(map(tuple, worse[KEY].to_numpy().tolist())) == sorted(WORSENED)
    text = (out / "summary.md").read_text()
    assert f"{len(WORSENED)} of {len(changes)} segments and directions" in text
    header, lines = md_table(text, "They are:")
    assert sorted((line[0], line[3]) for line in lines) == sorted(
        ("a", f"{100 * s}-{100 * s + 100}") for _, s, _ in WORSENED
    )
    for line in lines:
        cell = line[header.index("change [m/km] [95 % interval]")]
        change, low, high = map(float, re.findall(r"[-+]?\d+\.\d+", cell))
        assert 0 < low < change < high
    # the CSV's change column holds the same changes
    csv = pd.read_csv(out / "segments.csv", dtype={"road_id": str})
    flagged = csv[csv["worse"] == True]  # noqa: E712 (empty cells read as NaN)
    assert sorted(map(tuple, flagged[KEY].to_numpy().tolist())) == sorted(WORSENED)


def test_the_biased_car_is_flagged_with_its_bias(report):
    out, _ = report
    header, lines = md_table((out / "summary.md").read_text(), "1 of 4 cars flagged")
    assert [line[0] for line in lines] == [BIASED]
    bias = float(lines[0][header.index("bias of MRI [95 % interval]")].split()[0])
    # the car reads 30 % high against the others' consensus: (1.3 - 1) within the noise
    assert bias == pytest.approx(30.0, abs=3.0)


def test_files_are_whole_and_nothing_else_is_left(report, store):
    out, files = report
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in files)
    assert files[0].name == "summary.md"
    text = files[0].read_text()
    for png in (p for p in files if p.suffix == ".png"):
        assert f"({png.name})" in text  # linked from the summary
        image = imread(png)
        assert image.ndim == 3 and min(image.shape[:2]) > 100
    strips = [p.name for p in files if p.name.startswith("strip_")]
    # roads a, b, c have values in February or January: those with February values get a chart
    assert strips == ["strip_01_c.png", "strip_02_a.png"] or strips == [
        "strip_01_a.png",
        "strip_02_c.png",
    ]
    assert "Strip charts of 2 of the 2 roads" in text


def test_an_empty_store(tmp_path):
    path = tmp_path / "empty.gpkg"
    create_store(path, make_network(), 100.0, period="month")
    files = write_network_report(path, tmp_path / "report")
    assert [p.name for p in files] == ["summary.md", "segments.csv"]
    assert "no usable pass yet" in files[0].read_text()
    assert pd.read_csv(files[1]).empty
    # passes that are all left out leave it empty too
    drives, passes = batch(1, ["car1"], 0)
    add_passes(path, drives, passes.assign(excluded="off the network"))
    text = write_network_report(path, tmp_path / "again")[0].read_text()
    assert "no usable pass yet" in text and f"{len(passes)} passes ({len(passes)} left out)" in text


def test_bad_arguments(store, tmp_path):
    file = tmp_path / "a_file"
    file.write_text("x")
    with pytest.raises(ValueError, match="out: .* is a file; expected a folder"):
        write_network_report(store, file)
    with pytest.raises(ValueError, match="worst: expected a whole number"):
        write_network_report(store, tmp_path / "r", worst=0)
    with pytest.raises(TypeError, match="bands: expected"):
        write_network_report(store, tmp_path / "r", bands=(1.5, 2.7))
    with pytest.raises(ValueError, match="path: .* does not exist; expected a fleet store"):
        write_network_report(tmp_path / "missing.gpkg", tmp_path / "r")
    assert not (tmp_path / "r").exists()


# ---------------------------------------------------------------------------------------------
# the roads' functional class


def test_a_store_without_the_class_column_reads_unclassified(tmp_path):
    path = tmp_path / "old.gpkg"
    create_store(path, make_network(), 100.0)
    assert set(read_store(path).network["functional_class"]) == {
        "arterial",
        "local",
        "unclassified",
    }
    with sqlite3.connect(path) as conn:  # as a store written before the column
        conn.execute("ALTER TABLE network DROP COLUMN functional_class")
    network = read_store(path).network
    assert len(network) == 10 + 6 + 13 + 4 and set(network["functional_class"]) == {"unclassified"}


def test_the_class_field_reads_back(tmp_path):
    path = write_network(make_network(), tmp_path / "roads.gpkg")
    back = read_network(path, class_field="functional_class", crs=CRS)
    assert back.functional_classes == ("arterial", "local", "unclassified", "local")
    assert read_network(path, crs=CRS).functional_classes == ("unclassified",) * 4
    with pytest.raises(ValueError, match="class_field: .* has no field 'kind'"):
        read_network(path, class_field="kind")
    # a class given as a number is text, an empty one unclassified
    raw = tmp_path / "raw.geojson"
    lines = [
        shapely.LineString([(13.0, 52.0), (13.01, 52.0)]),
        shapely.LineString([(13.0, 52.0), (13.0, 52.01)]),
    ]
    pyogrio.raw.write(
        raw,
        shapely.to_wkb(np.asarray(lines, dtype=object)),
        [np.array(["x", "y"], dtype=object), np.array([3, None], dtype=object)],
        ["id", "fc"],
        driver="GeoJSON",
        geometry_type="LineString",
        crs="EPSG:4326",
    )
    assert read_network(raw, class_field="fc").functional_classes == ("3", "unclassified")


def test_a_synthetic_networks_outer_ring_is_arterial():
    for seed in (1, 2):
        network = synthetic_network(8.0, seed)
        again = synthetic_network(8.0, seed)
        assert network.functional_classes == again.functional_classes
        classes = np.array(network.functional_classes)
        assert set(classes) == {"arterial", "local"}
        # the ring's roads lie nearer the grid's edge than the others: the distance of a road's
        # middle from the bounding box's nearest side
        x0, y0, x1, y1 = shapely.total_bounds(network.lines)
        middle = np.array(
            [line.interpolate(0.5, normalized=True).coords[0] for line in network.lines]
        )
        edge = np.minimum.reduce(
            [middle[:, 0] - x0, x1 - middle[:, 0], middle[:, 1] - y0, y1 - middle[:, 1]]
        )
        assert edge[classes == "arterial"].max() < edge[classes == "local"].min()
