"""Road networks: GeoJSON, GeoPackage and Shapefile read and written back, the metric CRS, the
UTM zone, and each bad input's message.

References: the UTM zones are the standard 6-degree zones (zone = floor((lon + 180) / 6) + 1, EPSG
326zz north, 327zz south); projected coordinates are checked against pyproj's transformation of
the same degrees, made in the test."""

import warnings

import numpy as np
import pyogrio.raw
import pyproj
import pytest
import shapely

from roadss.network.roads import RoadNetwork, read_network, utm_crs, write_network

WGS84 = pyproj.CRS.from_epsg(4326)
# three roads near Berlin (UTM zone 33 north), in degrees
DEGREE_LINES = [
    [(13.400, 52.500), (13.405, 52.501), (13.410, 52.503)],
    [(13.410, 52.503), (13.415, 52.500)],
    [(13.410, 52.503), (13.412, 52.510), (13.409, 52.515)],
]


def _write_raw(path, lines, fields, crs="EPSG:4326", layer=None):
    """A vector file written by GDAL itself (not by the code under test)."""
    single = all(isinstance(g, shapely.LineString) for g in lines)
    with warnings.catch_warnings():  # GDAL warns of a file without CRS, which some tests want
        warnings.filterwarnings("ignore", "'crs' was not provided", UserWarning)
        pyogrio.raw.write(
            path,
            shapely.to_wkb(np.asarray(lines, dtype=object)),
            [np.asarray(v, dtype=object) for v in fields.values()],
            list(fields),
            crs=crs,
            layer=layer,
            geometry_type="LineString" if single else "Unknown",
        )


def _degree_fields():
    return {"id": ["A1", "A2", "B7"], "oneway": ["yes", "no", None], "name": ["Main", None, "Hill"]}


def _projected(lines, crs):
    to = pyproj.Transformer.from_crs(WGS84, crs, always_xy=True)
    return [np.column_stack(to.transform(*np.asarray(line).T)) for line in lines]


@pytest.mark.parametrize(
    ("lon", "lat", "epsg"),
    [([13.4], [52.5], 32633), ([151.2], [-33.9], 32756), ([-0.1, 0.1], [51.5, 51.5], 32631)],
)
def test_utm_zone_of_the_centroid(lon, lat, epsg):
    assert utm_crs(lon, lat).to_epsg() == epsg


def test_utm_zone_across_the_antimeridian():
    # centroid on 180 degrees: zone 60 (its eastern edge), not the mean longitude 0 (zone 31)
    assert utm_crs([179.9, -179.9], [-10.0, -10.0]).to_epsg() == 32760


@pytest.mark.parametrize("suffix", [".geojson", ".gpkg", ".shp"])
def test_a_file_in_degrees_is_projected_to_its_utm_zone(tmp_path, suffix):
    path = tmp_path / f"roads{suffix}"
    _write_raw(path, [shapely.LineString(c) for c in DEGREE_LINES], _degree_fields())
    network = read_network(path, oneway_field="oneway", name_field="name")
    assert network.crs.to_epsg() == 32633
    assert network.road_ids == ("A1", "A2", "B7")
    np.testing.assert_array_equal(network.oneway, [True, False, False])
    assert network.names == ("Main", None, "Hill")
    for line, expected in zip(network.lines, _projected(DEGREE_LINES, network.crs)):
        np.testing.assert_allclose(shapely.get_coordinates(line), expected, rtol=0, atol=1e-6)


@pytest.mark.parametrize("suffix", [".geojson", ".gpkg"])
def test_write_and_read_back(tmp_path, suffix):
    crs = pyproj.CRS.from_epsg(25833)
    lines = tuple(shapely.LineString(c) for c in _projected(DEGREE_LINES, crs))
    network = RoadNetwork(("r1", "r2", "r3"), lines, np.array([False, True, False]),
                          ("Ring", None, "Hill"), crs)  # fmt: skip
    path = write_network(network, tmp_path / f"out{suffix}")
    back = read_network(path, oneway_field="oneway", name_field="name", crs=crs)
    assert back.road_ids == network.road_ids and back.names == network.names
    np.testing.assert_array_equal(back.oneway, network.oneway)
    assert back.crs == crs
    for a, b in zip(back.lines, network.lines):
        np.testing.assert_allclose(
            shapely.get_coordinates(a), shapely.get_coordinates(b), rtol=0, atol=1e-6
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"out{suffix}"]  # no temporary left


def test_a_given_crs_and_a_contiguous_multilinestring(tmp_path):
    path = tmp_path / "roads.gpkg"
    multi = shapely.MultiLineString([DEGREE_LINES[0], DEGREE_LINES[2]])  # end of one = start
    _write_raw(path, [multi, shapely.LineString(DEGREE_LINES[1])], {"id": [1, 2]})
    network = read_network(path, crs="EPSG:25833")
    assert network.road_ids == ("1", "2") and network.crs.to_epsg() == 25833
    merged = np.concatenate(_projected([DEGREE_LINES[0], DEGREE_LINES[2][1:]], network.crs))
    np.testing.assert_allclose(shapely.get_coordinates(network.lines[0]), merged, atol=1e-6)


def test_a_shapefile_without_crs_in_degrees_is_wgs84(tmp_path):
    path = tmp_path / "roads.shp"
    _write_raw(path, [shapely.LineString(c) for c in DEGREE_LINES], {"id": ["a", "b", "c"]}, None)
    assert not path.with_suffix(".prj").exists()
    network = read_network(path)
    assert network.crs.to_epsg() == 32633
    np.testing.assert_allclose(
        shapely.get_coordinates(network.lines[1]),
        _projected([DEGREE_LINES[1]], network.crs)[0],
        atol=1e-6,
    )


def _bad_file(tmp_path, case):
    path = tmp_path / "bad.gpkg"
    lines = [shapely.LineString(c) for c in DEGREE_LINES]
    fields = _degree_fields()
    crs = "EPSG:4326"
    if case == "metres without crs":
        path, crs = tmp_path / "bad.shp", None
        lines = [shapely.LineString(c) for c in _projected(DEGREE_LINES, "EPSG:32633")]
    elif case == "duplicate ids":
        fields["id"] = ["A1", "B7", "B7"]
    elif case == "gap":
        lines[0] = shapely.MultiLineString([DEGREE_LINES[0], DEGREE_LINES[1][::-1]])
    elif case == "polygon":
        lines[2] = shapely.Polygon(DEGREE_LINES[2])
    elif case == "oneway":
        fields["oneway"] = ["yes", "maybe", "no"]
    _write_raw(path, lines, fields, crs)
    return path


@pytest.mark.parametrize(
    ("case", "kwargs", "match"),
    [
        (
            None,
            {"id_field": "road"},
            "id_field: .* has no field 'road'; its fields: id, oneway, name",
        ),
        (None, {"name_field": "label"}, "name_field: .* no field 'label'"),
        ("duplicate ids", {}, "repeats the id.* B7; every road needs its own id"),
        ("gap", {}, "road 'A1': its MultiLineString has 2 pieces that do not join"),
        ("polygon", {}, "road 'B7': expected a LineString .* got a Polygon"),
        ("oneway", {"oneway_field": "oneway"}, "road 'A2': oneway is 'maybe'"),
        ("metres without crs", {}, "has no CRS and its coordinates .* are not WGS84 degrees"),
        (None, {"crs": "EPSG:4326"}, "crs: expected a projected CRS in metres"),
        (None, {"crs": "not a crs"}, "crs: 'not a crs' is not a coordinate reference system"),
    ],
)
def test_bad_input_names_the_problem(tmp_path, case, kwargs, match):
    with pytest.raises(ValueError, match=match):
        read_network(_bad_file(tmp_path, case), **kwargs)


def test_missing_file_several_layers_and_a_wrong_suffix(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        read_network(tmp_path / "none.gpkg")
    path = tmp_path / "two.gpkg"
    for layer in ("roads", "junctions"):
        _write_raw(path, [shapely.LineString(DEGREE_LINES[0])], {"id": ["a"]}, layer=layer)
    with pytest.raises(ValueError, match="holds layers roads, junctions; name one with layer="):
        read_network(path)
    assert read_network(path, layer="junctions").road_ids == ("a",)
    network = read_network(path, layer="roads")
    with pytest.raises(ValueError, match="path: .* expected .gpkg, .geojson or .json"):
        write_network(network, tmp_path / "roads.shp")
