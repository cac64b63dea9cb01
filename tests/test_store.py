"""The fleet store (roadss.network.store): the stored condition against aggregating every pass,
drives skipped by their content, bad input refused, a killed update rolled back, GDAL's reading
of every layer and the exports' round trips.

References: the stored statistics are compared with
:func:`~roadss.network.aggregation.aggregate_passes` over all the store's passes (an independent
path: one call on everything, not the store's rows rewritten batch by batch); hashes with
:mod:`hashlib`; the file's soundness with SQLite's own ``PRAGMA integrity_check`` and GDAL's
GeoPackage driver (which warns about any inconsistency it finds: the warnings are errors here).
"""

import hashlib
import os
import pickle
import signal
import sqlite3
import struct
import subprocess
import sys
import textwrap
import time
import warnings

import geopandas
import numpy as np
import pandas as pd
import pyogrio
import pyproj
import pytest
import shapely

from roadss.network.aggregation import aggregate_passes, period_of
from roadss.network.roads import RoadNetwork, write_network
from roadss.network.store import (
    LAYERS,
    VALUES,
    add_passes,
    create_store,
    export_store,
    read_store,
    store_info,
)

CRS = pyproj.CRS.from_epsg(32633)
X0, Y0 = 500000.0, 5800000.0
STATS = ("passes", "iri", "low", "high", "tau", "outliers", "flagged")
# exact: the store keeps IEEE doubles and aggregates the passes in the order they were added
RTOL = 1e-12


def make_network():
    """Road a: 1 km east (10 segments of 100 m); b: 600 m north, one way (6); c: 2.41 km
    north then north-east (24)."""
    lines = (
        shapely.LineString([(X0, Y0), (X0 + 1000, Y0)]),
        shapely.LineString([(X0 + 1000, Y0), (X0 + 1000, Y0 + 600)]),
        shapely.LineString([(X0, Y0), (X0, Y0 + 1000), (X0 + 1000, Y0 + 2000)]),
    )
    return RoadNetwork(("a", "b", "c"), lines, np.array([False, True, False]), (None,) * 3, CRS)


def truth_of(road_id, segment, direction):
    """A known IRI [m/km] per segment and direction: 1.5 to 5.1."""
    return 1.5 + 0.1 * (ord(road_id) - ord("a")) * 10 + 0.07 * segment + 0.2 * (direction < 0)


def batch(drives, seed, noise=0.02):
    """Drives (id, car, start, [(road, segments, direction)], bias) -> the drives and passes
    tables: each pass the known IRI times (1 + bias) times (1 + a normal relative error)."""
    rng = np.random.default_rng(seed)
    rows, table = [], []
    for drive, car, start, route, bias in drives:
        table.append(
            {
                "drive": drive,
                "vehicle": car,
                "file": f"/data/{drive}.csv",
                "sha256": hashlib.sha256(drive.encode()).hexdigest(),
                "start": start,
                "km": 0.1 * sum(len(s) for _, s, _ in route),
                "matched_fraction": 0.97,
            }
        )
        for road, segments, direction in route:
            for segment in segments:
                true = truth_of(road, segment, direction) * (1 + bias)
                left, right = true * (1 + rng.normal(0, noise, 2))
                rows.append(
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
    return pd.DataFrame(table), pd.DataFrame(rows)


def reference(drives, passes, period="month"):
    """aggregate_passes over every pass, one call per value, merged as the store holds them."""
    frame = passes.merge(drives[["drive", "vehicle", "start"]], on="drive")
    if period:
        frame["period"] = period_of(frame["start"].to_numpy(), period)
    if "excluded" in frame:
        frame = frame[frame["excluded"].fillna("") == ""]
    frame = frame.assign(sd=frame["sd"] if "sd" in frame else np.nan)
    out = {}
    for value in VALUES:
        out[value] = aggregate_passes(frame, value=value, sd="sd" if value == "mri" else None)
    return out


def stored_equals_reference(store, expected):
    by = ["road_id", "segment", "direction", "period"]
    for value, condition in expected.items():
        names = {s: (value if s == "iri" else f"{value}_{s}") for s in STATS}
        want = condition.segments.sort_values(by).reset_index(drop=True)
        got = store.segments[by + ["vehicles"] + list(names.values())].rename(
            columns={v: k for k, v in names.items()}
        )
        pd.testing.assert_frame_equal(
            got.reset_index(drop=True), want[got.columns], check_dtype=False, rtol=RTOL
        )
        cars = condition.vehicles.sort_values("vehicle").reset_index(drop=True)
        stats = ["passes", "segments", "bias", "low", "high", "flagged"]
        got = store.vehicles[["vehicle"] + [f"{value}_{s}" for s in stats]]
        got.columns = ["vehicle"] + stats
        pd.testing.assert_frame_equal(got, cars[got.columns], check_dtype=False, rtol=RTOL)
        key = ["road_id", "segment", "direction", "period_from"]
        changes = condition.changes.sort_values(key).reset_index(drop=True)
        got = store.changes[key + [value, f"{value}_low", f"{value}_high", f"{value}_worse"]]
        got.columns = key + ["change", "low", "high", "worse"]
        pd.testing.assert_frame_equal(
            got.reset_index(drop=True), changes[got.columns], check_dtype=False, rtol=RTOL
        )


def valid_geopackage(path, store):
    """The file is a sound GeoPackage 1.3 that GDAL lists and reads without a warning, every
    layer with the store's rows."""
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA application_id").fetchone() == (0x47504B47,)  # "GPKG"
        assert conn.execute("PRAGMA user_version").fetchone() == (10300,)
        assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        assert conn.execute("PRAGMA foreign_key_check").fetchall() == []
        contents = dict(conn.execute("SELECT table_name, data_type FROM gpkg_contents"))
        assert set(contents) == set(LAYERS) | {"roadss_metadata"}
        columns = conn.execute("SELECT table_name, column_name, srs_id FROM gpkg_geometry_columns")
        for table, column, srs_id in columns:
            assert contents[table] == "features"
            # the GeoPackage binary header (spec 2.1.3): "GP", version 0, flags (little-endian,
            # an x-y envelope), the srs_id, the envelope minx, maxx, miny, maxy; then WKB
            for (blob,) in conn.execute(f"SELECT {column} FROM {table}"):
                magic, version, flags, srs = struct.unpack_from("<2sBBi", blob)
                assert (magic, version, flags, srs) == (b"GP", 0, 0b011, srs_id)
                envelope = struct.unpack_from("<4d", blob, 8)
                line = shapely.from_wkb(blob[40:])
                x0, y0, x1, y1 = line.bounds
                assert envelope == (x0, x1, y0, y1) and line.geom_type == "LineString"
    layers = dict(pyogrio.list_layers(path))
    assert set(layers) == set(LAYERS) | {"roadss_metadata"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # GDAL's complaints about the GeoPackage come as warnings
        metadata = pyogrio.read_dataframe(path, layer="roadss_metadata")
        assert set(metadata["key"]) >= set(store.metadata)
        for layer in LAYERS:
            frame = pyogrio.read_dataframe(path, layer=layer)
            assert len(frame) == len(getattr(store, layer)), layer
            if layer in ("network", "segments", "changes"):
                assert layers[layer] == "LineString" and frame.crs == CRS
                got = sorted(shapely.to_wkb(frame.geometry.to_numpy()))
                assert got == sorted(shapely.to_wkb(getattr(store, layer).geometry.to_numpy()))


@pytest.fixture
def store_path(tmp_path):
    path = tmp_path / "fleet.gpkg"
    create_store(path, make_network(), 100.0, period="month")
    return path


A, C = range(10), range(20)
BATCH_1 = [
    ("d1", "car0", "2026-01-04T08:00:00", [("a", A, 1), ("a", A, -1), ("c", C, 1)], 0.0),
    ("d2", "car1", "2026-01-05T09:00:00", [("a", A, 1), ("c", C, 1), ("c", C, -1)], 0.0),
    ("d3", "car2", "2026-01-06T10:00:00", [("a", A, 1), ("a", A, -1), ("c", C, -1)], 0.0),
    ("d4", "car3", "2026-01-07T11:00:00", [("a", range(1), 1)], 0.25),  # one segment: no interval
]
BATCH_2 = [  # car3 on road c: now enough segments to flag it, its passes of road a too
    ("d5", "car3", "2026-01-20T08:00:00", [("c", C, 1), ("c", C, -1)], 0.25),
    ("d6", "car0", "2026-01-21T08:00:00", [("c", C, 1), ("b", range(6), 1)], 0.0),
]
BATCH_3 = [  # a second period
    ("d7", "car1", "2026-02-02T08:00:00", [("a", A, 1), ("c", C, 1)], 0.0),
    ("d8", "car2", "2026-02-03T08:00:00", [("a", A, 1), ("c", C, 1)], 0.0),
    ("d9", "car0", "2026-02-04T08:00:00", [("a", A, 1), ("c", C, 1)], 0.0),
]


def test_stored_condition_equals_aggregating_every_pass(store_path):
    drives, passes = [], []
    for k, drives_of in enumerate((BATCH_1, BATCH_2, BATCH_3)):
        d, p = batch(drives_of, seed=k)
        update = add_passes(store_path, d, p)
        assert update.added == tuple(d["drive"]) and update.skipped == ()
        assert update.passes == len(p)
        drives.append(d)
        passes.append(p)
        store = read_store(store_path)
        expected = reference(pd.concat(drives), pd.concat(passes))
        stored_equals_reference(store, expected)
        flagged = store.vehicles.set_index("vehicle")["mri_flagged"]
        if k == 0:
            # car3's one segment gives its bias no interval: not flagged, its pass counted
            assert not flagged.any()
        else:
            # with road c, car3 is flagged; the rows of road a it drove in the first batch,
            # which the second does not touch, are rewritten with its passes left out
            assert flagged["car3"] and flagged.sum() == 1
            first = store.segments.query("road_id == 'a' and segment == 0 and direction == 1")
            assert (first.query("period == '2026-01'")["mri_flagged"] == 1).all()
    assert update.rows == 30  # batch 3's rows: a and c forward in February; no flag changed
    info = store_info(store_path)
    assert info["passes"] == sum(len(p) for p in passes) and info["drives"] == 9
    assert info["vehicles"] == 4 and info["flagged"] == ["car3"]
    assert info["periods"] == ["2026-01", "2026-02"]
    # every side of a road with a pass: a and c both ways, b forward (1, 2, 0.6 km)
    assert info["km"] == pytest.approx(2 * 1.0 + 2 * 2.0 + 0.6)
    assert info["network_km"] == pytest.approx(1.0 + 0.6 + 1000 * np.sqrt(2) / 1000 + 1.0)
    assert store.changes["mri"].notna().all() and len(store.changes) == 30  # a and c forward
    valid_geopackage(store_path, store)


def test_a_store_without_periods_and_with_excluded_passes(tmp_path):
    path = create_store(tmp_path / "s.gpkg", make_network(), "0.1km")
    d, p = batch(BATCH_1, seed=3)
    # as roadss.network.passes gives them: a reason, or empty where kept
    p["excluded"] = np.where(np.arange(len(p)) % 7 == 0, "speed below 5 m/s", "")
    p["sd"] = 0.05
    p.loc[p["excluded"] != "", ["iri_left", "iri_right", "mri"]] = np.nan  # not checked
    # given counts are kept as given; where none are given, the passes' reasons are counted
    d["exclusions"] = [{"off the network": 3, "speed below 5 m/s": 1}, None, "{}", None]
    add_passes(path, d, p)
    store = read_store(path)
    expected = reference(d, p, period=None)
    for value, condition in expected.items():
        want = condition.segments.sort_values(["road_id", "segment", "direction"])
        assert store.segments[value].to_numpy() == pytest.approx(want["iri"].to_numpy(), RTOL)
    assert store.segments["period"].isna().all() and store.changes.empty
    counts = store.drives.set_index("drive")["exclusions"]
    excluded = p[p["excluded"] != ""].groupby("drive").size()
    assert counts["d1"] == '{"off the network": 3, "speed below 5 m/s": 1}'
    assert counts["d3"] == "{}"
    for drive in ("d2", "d4"):
        n = excluded.get(drive, 0)
        assert counts[drive] == (f'{{"speed below 5 m/s": {n}}}' if n else "{}")
    assert store_info(path)["excluded"] == int((p["excluded"] != "").sum())


def test_the_class_of_a_segment_is_the_lower_median_of_its_passes(tmp_path):
    path = create_store(tmp_path / "s.gpkg", make_network(), 100.0)
    d, p = batch(BATCH_1[:3], seed=4)
    side = (p["road_id"] == "a") & (p["segment"] == 3) & (p["direction"] == 1)
    assert side.sum() == 3
    p["road_class"] = None
    p.loc[side, "road_class"] = ["c", "B", "D"]  # sorted B, C, D: the median is C
    other = (p["road_id"] == "c") & (p["segment"] == 0) & (p["direction"] == 1)
    p.loc[other & (p["drive"] == "d1"), "road_class"] = "E"  # of two passes, one gives a class
    p.loc[other & (p["drive"] == "d2"), "excluded"] = "checks failed"
    p.loc[other & (p["drive"] == "d2"), "road_class"] = "A"  # excluded: not counted
    add_passes(path, d, p)
    classes = read_store(path).segments.set_index(["road_id", "segment", "direction"])
    assert classes.loc[("a", 3, 1), "road_class"] == "C"
    assert classes.loc[("c", 0, 1), "road_class"] == "E"
    assert classes["road_class"].notna().sum() == 2
    with pytest.raises(ValueError, match="ISO 8608"):
        add_passes(
            path,
            d.assign(drive=["x1", "x2", "x3"], sha256=list("abc")),
            p.assign(road_class="Z", drive=p["drive"].str.replace("d", "x")),
        )


def test_the_same_drive_twice_is_skipped(store_path, tmp_path):
    files = []
    for k in range(3):
        files.append(tmp_path / f"drive{k}.csv")
        files[-1].write_bytes(f"time,speed\n0,{10 + k}\n".encode())
    d, p = batch(BATCH_1[:3], seed=5)
    d = d.drop(columns="sha256").assign(file=[str(f) for f in files])
    first = add_passes(store_path, d, p)
    assert first.added == ("d1", "d2", "d3")
    hashes = read_store(store_path).drives["sha256"].tolist()
    assert hashes == [hashlib.sha256(f.read_bytes()).hexdigest() for f in files]
    before = read_store(store_path)
    # the same files under new ids, and one repeated within the batch: nothing new
    again = d.assign(drive=["e1", "e2", "e3"], file=[str(files[0]), str(files[1]), str(files[1])])
    update = add_passes(
        store_path, again, p.assign(drive=p["drive"].map(dict(zip(d["drive"], again["drive"]))))
    )
    assert update.added == () and update.skipped == ("e1", "e2", "e3") and update.passes == 0
    after = read_store(store_path)
    for layer in ("segments", "passes", "vehicles", "drives"):
        pd.testing.assert_frame_equal(getattr(after, layer), getattr(before, layer))


def test_bad_input_is_refused_and_leaves_the_store_unchanged(store_path, tmp_path):
    d, p = batch(BATCH_1[:2], seed=6)
    add_passes(store_path, d, p)
    content = store_path.read_bytes()
    d2, p2 = batch(BATCH_2, seed=7)
    cases = {
        "not the store's": p2.assign(segment=p2["segment"] + 100),
        "one-way": p2.assign(direction=-1),
        "lacks column": p2.drop(columns="mri"),
        "not in drives": p2.assign(drive="d99"),
        "finite values": p2.assign(mri=-1.0),
        "differs from the car": p2.assign(vehicle="car9"),
    }
    for message, bad in cases.items():
        with pytest.raises(ValueError, match=message):
            add_passes(store_path, d2, bad)
        assert store_path.read_bytes() == content
    with pytest.raises(ValueError, match="other files"):  # a drive id taken by another file
        add_passes(
            store_path, d2[:1].assign(drive="d1"), p2.query("drive == 'd5'").assign(drive="d1")
        )
    with pytest.raises(ValueError, match="lacks column"):
        add_passes(store_path, d2.drop(columns="vehicle"), p2)
    assert store_path.read_bytes() == content
    # files that are not stores
    text = tmp_path / "notes.gpkg"
    text.write_text("not a database")
    roads = write_network(make_network(), tmp_path / "roads.gpkg")  # a GeoPackage, no metadata
    for path in (text, roads, tmp_path / "missing.gpkg"):
        with pytest.raises(ValueError, match="fleet store|not a file"):
            read_store(path)
        with pytest.raises(ValueError, match="fleet store|not a file"):
            add_passes(path, d2, p2)
    assert not (tmp_path / "missing.gpkg").exists()
    with pytest.raises(ValueError, match="exists"):
        create_store(store_path, make_network(), 100.0)
    with pytest.raises(ValueError, match="period"):
        create_store(tmp_path / "new.gpkg", make_network(), 100.0, period="week")
    assert not (tmp_path / "new.gpkg").exists()


KILLED = textwrap.dedent(
    """
    import pickle, sys
    from roadss.network.store import add_passes
    with open(sys.argv[2], "rb") as handle:
        drives, passes = pickle.load(handle)
    add_passes(sys.argv[1], drives, passes)
    """
)


def test_a_killed_update_leaves_the_store_as_it_was(store_path, tmp_path):
    d, p = batch(BATCH_1, seed=8)
    add_passes(store_path, d, p)
    before = read_store(store_path)
    # a large batch: 100 drives of 400 passes, over road c both ways ten times (40,000 passes)
    repeat = [
        (f"k{k}", f"car{k % 3}", "2026-01-10T08:00:00", [("c", C, 1), ("c", C, -1)] * 10, 0.0)
        for k in range(100)
    ]
    big = tmp_path / "big.pickle"
    big.write_bytes(pickle.dumps(batch(repeat, seed=9)))
    journal = store_path.with_name(store_path.name + "-journal")
    stat = store_path.stat()
    child = subprocess.Popen([sys.executable, "-c", KILLED, str(store_path), str(big)])
    deadline = time.monotonic() + 50
    # kill once the transaction has written pages into the store itself (the cache spilled,
    # the journal holding the pages as they were): the worst moment to die
    while time.monotonic() < deadline and child.poll() is None:
        now = store_path.stat()
        if journal.exists() and (now.st_mtime_ns, now.st_size) != (stat.st_mtime_ns, stat.st_size):
            break
        time.sleep(0.001)
    assert child.poll() is None, "the batch ended before the kill: make it larger"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert child.returncode == -signal.SIGKILL
    assert journal.exists()  # a hot journal: the store's file holds a half-written update
    # the first connection that may write rolls the journal back: roadss's own (GDAL's
    # read-only opening refuses a file with a hot journal, "attempt to write a readonly
    # database")
    assert store_info(store_path)["passes"] == len(before.passes)
    assert not journal.exists()
    after = read_store(store_path)
    for layer in LAYERS:
        pd.testing.assert_frame_equal(getattr(after, layer), getattr(before, layer))
    assert after.metadata == before.metadata
    valid_geopackage(store_path, after)
    # and the store takes the next batch
    d2, p2 = batch(BATCH_2, seed=10)
    assert add_passes(store_path, d2, p2).added == ("d5", "d6")


@pytest.mark.parametrize("layer", ["segments", "changes", "network"])
def test_exports_round_trip(store_path, tmp_path, layer):
    for k, drives in enumerate((BATCH_1, BATCH_3)):
        add_passes(store_path, *batch(drives, seed=11 + k))
    store = read_store(store_path)
    table = getattr(store, layer)
    assert len(table)
    columns = [c for c in table.columns if c != "geometry"]
    # GeoParquet: the store's CRS and every value
    back = geopandas.read_parquet(
        export_store(store_path, tmp_path / "x.parquet", "geoparquet", layer)
    )
    assert back.crs == CRS
    pd.testing.assert_frame_equal(
        pd.DataFrame(back[columns]), pd.DataFrame(table[columns]), check_dtype=False
    )
    assert shapely.equals_exact(back.geometry.to_numpy(), table.geometry.to_numpy(), 0).all()
    # GeoJSON: WGS84 (RFC 7946); back in the store's CRS within a millimetre (the projection's
    # round trip and GeoJSON's 15 significant digits of degrees: 1e-9 deg ~ 0.1 mm)
    back = geopandas.read_file(export_store(store_path, tmp_path / "x.geojson", "geojson", layer))
    assert back.crs == pyproj.CRS.from_epsg(4326)
    assert shapely.equals_exact(
        back.to_crs(CRS).geometry.to_numpy(), table.geometry.to_numpy(), 1e-3
    ).all()
    numeric = [c for c in columns if table[c].dtype.kind in "fi"]
    # GDAL writes a double's value with 15 significant digits at least: within 1e-15
    np.testing.assert_allclose(
        back[numeric].to_numpy(float), table[numeric].to_numpy(float), rtol=1e-15
    )
    # CSV: WKT in the store's CRS, the values as pandas reads them
    back = pd.read_csv(export_store(store_path, tmp_path / "x.csv", "csv", layer))
    assert list(back.columns) == columns + ["geometry"]
    np.testing.assert_array_equal(back[numeric].to_numpy(float), table[numeric].to_numpy(float))
    assert shapely.equals_exact(
        shapely.from_wkt(back["geometry"].to_numpy()), table.geometry.to_numpy(), 0
    ).all()


def test_attribute_layers_export_to_csv_only(store_path, tmp_path):
    add_passes(store_path, *batch(BATCH_1, seed=12))
    back = pd.read_csv(export_store(store_path, tmp_path / "passes.csv", "csv", "passes"))
    assert len(back) == len(read_store(store_path).passes)
    with pytest.raises(ValueError, match="no geometry"):
        export_store(store_path, tmp_path / "passes.geojson", "geojson", "passes")
    with pytest.raises(ValueError, match="format"):
        export_store(store_path, tmp_path / "x.shp", "shapefile")
    assert not (tmp_path / "passes.geojson").exists()


def test_a_car_whose_model_check_fails_is_flagged_and_an_older_store_learns_it(store_path):
    """A drive's model check (``model_check`` of the drives table) is stored; a car whose
    checked drives fail on more than half is a misfit, flagged and left out of the consensus
    though its bias is nothing (the aggregation with ``misfits`` gives the same rows). A store
    written before the column (emulated by dropping it) gains it with its next batch."""
    with sqlite3.connect(store_path) as conn:
        conn.execute("ALTER TABLE drives DROP COLUMN model_check")
        for name in ("drives_checked", "drives_failed", "misfit"):
            conn.execute(f"ALTER TABLE vehicles DROP COLUMN {name}")
    assert read_store(store_path).drives.empty
    d, p = batch(BATCH_1, seed=0)
    # car1's model fails every time; d1 was refused: no check
    checks = [None if k == "d1" else c != "car1" for k, c in zip(d["drive"], d["vehicle"])]
    d["model_check"] = pd.Series(checks, dtype=object)
    add_passes(store_path, d, p)
    store = read_store(store_path)
    assert list(store.drives["model_check"]) == list(d["model_check"])
    cars = store.vehicles.set_index("vehicle")
    assert cars.loc["car1", "misfit"] and cars.loc["car1", "mri_flagged"]
    assert cars.loc["car1", "drives_failed"] == cars.loc["car1", "drives_checked"] > 0
    assert not cars.drop(index="car1")["misfit"].any()
    expected = aggregate_passes(
        p.merge(d[["drive", "vehicle"]], on="drive").assign(period="2026-01"),
        value="mri",
        misfits={"car1"},
    )
    got = store.segments.set_index(["road_id", "segment", "direction"])["mri"]
    want = expected.segments.set_index(["road_id", "segment", "direction"])["iri"]
    np.testing.assert_allclose(got.loc[want.index], want, rtol=RTOL)


def test_drives_without_passes_are_recorded(store_path):
    d, p = batch(BATCH_1, seed=13)
    update = add_passes(store_path, d, p.iloc[:0])
    assert update.added == tuple(d["drive"]) and update.passes == update.rows == 0
    store = read_store(store_path)
    assert len(store.drives) == 4 and store.segments.empty and store.vehicles.empty
    assert store.drives["start"].iloc[0] == pd.Timestamp("2026-01-04T08:00:00", tz="UTC")
    assert store_info(store_path)["updated"] is not None


def test_a_pass_may_name_its_period(store_path, tmp_path):
    d, p = batch(BATCH_1, seed=14)
    p["period"] = np.where(p["drive"] == "d2", "2025-12", "")  # the others: their drive's start
    d.loc[d["drive"] == "d2", "start"] = None
    add_passes(store_path, d, p)
    periods = read_store(store_path).passes.groupby("drive")["period"].unique()
    assert periods["d2"].tolist() == ["2025-12"] and periods["d1"].tolist() == ["2026-01"]
    assert store_info(store_path)["periods"] == ["2025-12", "2026-01"]
    d2, p2 = batch(BATCH_2, seed=15)
    with pytest.raises(ValueError, match="no period and their drives no start"):
        add_passes(store_path, d2.assign(start=None), p2)
    plain = create_store(tmp_path / "plain.gpkg", make_network(), 100.0)
    with pytest.raises(ValueError, match="keeps no periods"):
        add_passes(plain, d, p)


def test_a_crs_without_an_epsg_code(tmp_path):
    crs = pyproj.CRS.from_proj4("+proj=tmerc +lon_0=13.1 +x_0=100000 +ellps=GRS80 +units=m")
    assert crs.to_epsg() is None
    line = shapely.LineString([(0, 0), (500, 0)])
    network = RoadNetwork(("a",), (line,), np.array([False]), (None,), crs)
    path = create_store(tmp_path / "s.gpkg", network, 100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pyogrio.read_dataframe(path, layer="network").crs.equals(crs)
    assert read_store(path).network.crs.equals(crs)
