"""OpenStreetMap extracts as road networks: which ways are roads, one-way rules, geometry, errors.

References: every file is written here with pyosmium's own writer from known node coordinates,
multiples of 1e-7 degree (OSM's fixed precision, so that the file holds them exactly); the
expected lines are those coordinates projected in the test with pyproj to the UTM zone of the
standard 6-degree rule (13.4 E, 52.5 N: zone 33 north, EPSG 32633).
"""

import argparse
import re
import subprocess
import sys
import warnings

import numpy as np
import osmium  # in the test extra: a missing osmium fails these tests, it does not skip them
import pyproj
import pytest
import shapely
from osmium.osm.mutable import Node, Relation, Way

from roadss.cli import main
from roadss.cli.map import _read_network
from roadss.core.validation import DataWarning
from roadss.network.fleet import synthetic_network
from roadss.network.osm import DRIVABLE, read_osm_roads
from roadss.network.roads import read_network, write_network

UTM33 = pyproj.CRS.from_epsg(32633)
# node id -> (longitude, latitude) [deg]; nodes 98 and 99 are referenced but not in the file
NODES = {
    1: (13.4000000, 52.5000000),
    2: (13.4050000, 52.5010000),
    3: (13.4100000, 52.5030000),
    4: (13.4150000, 52.5000000),
    5: (13.4200000, 52.4990000),
    6: (13.4300000, 52.5100000),
    7: (13.4310000, 52.5105000),
    8: (13.4305000, 52.5112000),
    9: (13.4400000, 52.5200000),
    10: (13.4500000, 52.5250000),
    11: (13.4000000, 52.5200000),
    12: (13.4010000, 52.5200000),
    13: (13.4010000, 52.5210000),
}
# way id -> (node ids, tags)
WAYS = {
    100: ([1, 2, 3], {"highway": "primary", "name": "Main Street", "ref": "B1"}),
    101: ([3, 2], {"highway": "residential", "oneway": "yes", "ref": "R1"}),
    102: ([3, 4, 5], {"highway": "secondary", "oneway": "-1", "name": "Back Lane"}),
    103: ([6, 7, 8, 6], {"highway": "tertiary", "junction": "roundabout"}),
    104: ([9, 10], {"highway": "motorway", "ref": "A10"}),
    105: ([10, 9], {"highway": "motorway", "oneway": "no"}),
    106: ([4, 5], {"highway": "unclassified", "oneway": "true"}),
    107: ([1, 11], {"highway": "footway", "name": "Path"}),
    108: ([2, 99], {"highway": "residential"}),
    109: ([1, 2, 98, 4], {"highway": "residential", "name": "Cut Road"}),
    110: ([11, 12, 13, 11], {"highway": "residential", "area": "yes"}),
    111: ([11, 12], {"highway": "service"}),
    112: ([5, 5], {"highway": "residential"}),
}
# what the default kinds read: way id -> (located nodes along the road, one-way, name, class)
EXPECTED = {
    100: ([1, 2, 3], False, "Main Street", "primary"),
    101: ([3, 2], True, "R1", "residential"),
    102: ([5, 4, 3], True, "Back Lane", "secondary"),  # oneway=-1: reversed
    103: ([6, 7, 8, 6], True, None, "tertiary"),  # a roundabout is one-way
    104: ([9, 10], True, "A10", "motorway"),  # a motorway is one-way
    105: ([10, 9], False, None, "motorway"),  # unless oneway=no
    106: ([4, 5], True, None, "unclassified"),
    109: ([1, 2], False, "Cut Road", "residential"),  # its longest located run
}
SUFFIXES = [".osm.pbf", ".osm"]


def _write_osm(path, nodes, ways, relations=()):
    """An OSM file written by pyosmium itself (the format by the suffix)."""
    with osmium.SimpleWriter(str(path)) as writer:
        for node_id, location in nodes.items():
            writer.add_node(Node(id=node_id, location=location, tags={}))
        for way_id, (refs, tags) in ways.items():
            writer.add_way(Way(id=way_id, nodes=refs, tags=tags))
        for relation in relations:
            writer.add_relation(relation)
    return path


def _extract(tmp_path, suffix):
    route = Relation(id=1, members=[("w", 100, ""), ("w", 102, "")], tags={"type": "route"})
    return _write_osm(tmp_path / f"extract{suffix}", NODES, WAYS, [route])


def _utm33(node_ids):
    lon, lat = np.array([NODES[n] for n in node_ids]).T
    to = pyproj.Transformer.from_crs("EPSG:4326", UTM33, always_xy=True)
    return np.column_stack(to.transform(lon, lat))


def _read(path, **kwargs):
    with pytest.warns(DataWarning) as caught:
        network = read_network(path, **kwargs)
    return network, str(caught[0].message)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_the_drivable_ways_are_read_with_their_tags_and_one_way_rules(tmp_path, suffix):
    network, _ = _read(_extract(tmp_path, suffix))
    assert network.crs == UTM33
    assert network.road_ids == tuple(f"way/{w}" for w in EXPECTED)
    assert network.names == tuple(e[2] for e in EXPECTED.values())
    assert network.functional_classes == tuple(e[3] for e in EXPECTED.values())
    np.testing.assert_array_equal(network.oneway, [e[1] for e in EXPECTED.values()])
    for line, (refs, *_) in zip(network.lines, EXPECTED.values()):
        expected = _utm33(refs)
        # the same degrees through the same PROJ pipeline: equal to float rounding (1e-6 m)
        np.testing.assert_allclose(shapely.get_coordinates(line), expected, rtol=0, atol=1e-6)
        length = np.hypot(*np.diff(expected, axis=0).T).sum()
        assert line.length == pytest.approx(length, rel=1e-6)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_areas_and_ways_without_two_located_nodes_are_skipped_and_counted(tmp_path, suffix):
    path = _extract(tmp_path, suffix)
    with pytest.warns(DataWarning) as caught:
        roads = read_osm_roads(path)
    # way 108 has one located node, way 112 one position twice, way 110 is an area, way 109
    # lost its node 98
    assert (roads.skipped_unlocated, roads.skipped_areas, roads.clipped) == (2, 1, 1)
    message = str(caught[0].message)
    assert re.search(
        r"3 highway way\(s\) skipped \(2 with fewer than two located nodes, "
        r"1 area\(s\)\), 1 road\(s\) clipped",
        message,
    ), message
    # roads are in degrees here, as written
    np.testing.assert_array_equal(
        shapely.get_coordinates(roads.lines[0]), [NODES[n] for n in (1, 2, 3)]
    )


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_a_clean_extract_reads_without_a_warning(tmp_path, suffix):
    ways = {w: WAYS[w] for w in (100, 102, 104)}
    path = _write_osm(tmp_path / f"clean{suffix}", NODES, ways)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        network = read_network(path)
    assert network.road_ids == ("way/100", "way/102", "way/104")


def test_the_highway_kinds_can_be_chosen(tmp_path):
    path = _extract(tmp_path, ".osm.pbf")
    assert "service" not in DRIVABLE
    network, _ = _read(path, highways=DRIVABLE | {"service"})
    assert network.road_ids == tuple(f"way/{w}" for w in EXPECTED) + ("way/111",)
    assert network.functional_classes[-1] == "service"
    network = read_network(path, highways={"footway"})  # nothing skipped: no warning
    assert network.road_ids == ("way/107",)


def test_a_metric_crs_can_be_given(tmp_path):
    network, _ = _read(_extract(tmp_path, ".osm"), crs="EPSG:25833")
    assert network.crs == pyproj.CRS.from_epsg(25833)
    to = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:25833", always_xy=True)
    lon, lat = np.array([NODES[n] for n in (1, 2, 3)]).T
    expected = np.column_stack(to.transform(lon, lat))
    np.testing.assert_allclose(shapely.get_coordinates(network.lines[0]), expected, atol=1e-6)


def test_bad_paths_and_files_name_the_argument(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        read_network(tmp_path / "missing.osm.pbf")
    with pytest.raises(ValueError, match=r"^path: OSM file .* does not exist"):
        read_osm_roads(tmp_path / "missing.osm")
    for name, text in (("text.osm.pbf", "not a PBF file"), ("text.osm", "not XML at all")):
        (tmp_path / name).write_text(text)
        with pytest.raises(ValueError, match=r"^path: .* is not a readable OSM file"):
            read_network(tmp_path / name)
    footway = _write_osm(tmp_path / "paths.osm", NODES, {107: WAYS[107]})
    with pytest.raises(ValueError, match=r"^path: OSM file .* holds no way tagged highway="):
        read_network(footway)


def test_field_arguments_with_an_osm_file_are_errors_naming_them(tmp_path):
    path = _extract(tmp_path, ".osm.pbf")
    for argument, value in (
        ("id_field", "osm_id"),
        ("oneway_field", "oneway"),
        ("name_field", "name"),
        ("class_field", "highway"),
        ("layer", "lines"),
    ):
        with pytest.raises(ValueError, match=rf"^{argument}: '{value}' given with the "):
            read_network(path, **{argument: value})
    with pytest.raises(TypeError, match="^highways: expected a collection"):
        read_network(path, highways="primary")
    with pytest.raises(ValueError, match="^highways: expected non-empty"):
        read_network(path, highways=set())


def test_highways_with_another_network_file_is_an_error(tmp_path):
    network, _ = _read(_extract(tmp_path, ".osm.pbf"))
    gpkg = write_network(network, tmp_path / "roads.gpkg")
    with pytest.raises(ValueError, match="^highways: only an OpenStreetMap extract"):
        read_network(gpkg, highways={"primary"})


def test_reading_another_network_file_does_not_load_osmium(tmp_path):
    network, _ = _read(_extract(tmp_path, ".osm.pbf"))
    gpkg = write_network(network, tmp_path / "roads.gpkg")
    code = (
        "import sys; from roadss.network.roads import read_network; "
        f"read_network({str(gpkg)!r}); print('osmium' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_synthetic_network_written_as_osm_reads_back_as_the_same_roads(tmp_path):
    original = synthetic_network(3, random_state=1)
    to_wgs84 = pyproj.Transformer.from_crs(original.crs, "EPSG:4326", always_xy=True)
    node_of, nodes, ways = {}, {}, {}
    for k, line in enumerate(original.lines):
        xy = shapely.get_coordinates(line)
        lonlat = np.column_stack(to_wgs84.transform(xy[:, 0], xy[:, 1]))
        fixed = np.round(lonlat * 1e7).astype(np.int64)  # what the file holds: 1e-7 degree
        refs = []
        for key in map(tuple, fixed):
            if key not in node_of:  # a junction is one node, shared by its roads
                node_of[key] = len(node_of) + 1
                nodes[node_of[key]] = (key[0] / 1e7, key[1] / 1e7)
            refs.append(node_of[key])
        tags = {
            "highway": "primary" if original.functional_classes[k] == "arterial" else "residential",
            "name": original.road_ids[k],
        }
        if original.oneway[k]:
            tags["oneway"] = "yes"
        ways[k + 1] = (refs, tags)
    n_vertices = sum(len(line.coords) for line in original.lines)
    assert len(nodes) < n_vertices  # junctions are shared
    path = _write_osm(tmp_path / "synthetic.osm.pbf", nodes, ways)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        network = read_network(path)  # the UTM zone of the same place: the original's

    assert network.crs == original.crs
    assert network.road_ids == tuple(f"way/{k + 1}" for k in range(len(original.road_ids)))
    assert network.names == original.road_ids
    np.testing.assert_array_equal(network.oneway, original.oneway)
    classes = {"primary": "arterial", "residential": "local"}
    assert tuple(classes[c] for c in network.functional_classes) == original.functional_classes
    # against the file's own degrees, projected here: the reader loses nothing (float rounding)
    to_metric = pyproj.Transformer.from_crs("EPSG:4326", original.crs, always_xy=True)
    for line, (refs, _) in zip(network.lines, ways.values()):
        lon, lat = np.array([nodes[n] for n in refs]).T
        expected = np.column_stack(to_metric.transform(lon, lat))
        np.testing.assert_allclose(shapely.get_coordinates(line), expected, rtol=0, atol=1e-6)
        length = np.hypot(*np.diff(expected, axis=0).T).sum()
        assert line.length == pytest.approx(length, rel=1e-6)
    # against the original metres: OSM keeps 1e-7 degree, so each vertex moves by at most half
    # of it on each axis, 5.6 mm north-south and 3.4 mm east-west at 52.4 N (|d| <= 6.6 mm);
    # a road's length by at most twice that per segment (measured: vertices 6.2 mm at most,
    # lengths 9.1 mm at most and 3.5 mm rms; 1 mm is not reachable through an OSM file)
    half_step = 0.5e-7 * np.pi / 180 * 6378137.0 * np.array([np.cos(np.radians(52.4)), 1.0])
    bound = float(np.hypot(*half_step))
    for line, before in zip(network.lines, original.lines):
        moved = np.hypot(*(shapely.get_coordinates(line) - shapely.get_coordinates(before)).T)
        assert moved.max() <= 1.01 * bound  # 1 %: the UTM scale factor and the ellipsoid's axes
        assert abs(line.length - before.length) <= 2 * (len(before.coords) - 1) * bound
    # a junction read back is still one point where its roads meet
    ends = {}
    for line, (refs, _) in zip(network.lines, ways.values()):
        for ref, xy in ((refs[0], line.coords[0]), (refs[-1], line.coords[-1])):
            assert ends.setdefault(ref, xy) == xy


def test_map_build_reads_an_osm_network_and_refuses_its_field_options(tmp_path, capsys):
    path = _extract(tmp_path, ".osm.pbf")
    (tmp_path / "drive.csv").write_text("time\n0.0\n")  # a drive the survey refuses
    manifest = tmp_path / "manifest.csv"
    manifest.write_text("file\ndrive.csv\n")
    out = tmp_path / "store.gpkg"
    build = ["map", "build", str(manifest), "--network", str(path), "--out", str(out)]
    assert main([*build, "--id-field", "osm_id"]) == 2
    assert (
        "error: id_field: 'osm_id' given with the OpenStreetMap extract" in capsys.readouterr().err
    )
    # the network is read (its one warning line), then the drive is what stops the build
    assert main(build) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("roadss map: warning: OSM file extract.osm.pbf: 3 highway way(s)")
    assert "drive.csv" in err[-1] and "lacks column" in err[-1]
    assert not out.exists()


def test_map_build_highways_option(tmp_path, capsys):
    """``--highways drivable,service`` reads the service way (111) the default leaves out; with
    a network file that is not OSM the option is refused."""
    path = _extract(tmp_path, ".osm.pbf")
    args = argparse.Namespace(
        network=str(path), id_field="id", oneway_field=None, name_field=None, crs=None,
        class_field=None, highways=None,
    )  # fmt: skip
    default = _read_network(args)
    args.highways = "drivable,service"
    more = _read_network(args)
    assert set(more.road_ids) - set(default.road_ids) == {"way/111"}
    args.highways = "service"
    assert set(_read_network(args).road_ids) == {"way/111"}
    gpkg = tmp_path / "roads.gpkg"
    write_network(default, gpkg)
    args.network, args.highways = str(gpkg), "drivable"
    with pytest.raises(ValueError, match="highways: only an OpenStreetMap extract"):
        _read_network(args)
