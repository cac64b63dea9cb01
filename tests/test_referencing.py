"""Linear referencing (roadss.network.referencing): lengths, segments, chainages, covered slices.

Reference values are closed forms: 0.1 mi = 160.9344 m (the international mile, 1609.344 m);
segments are contiguous from chainage 0 to the road's length, the last piece merged when shorter
than half a segment; a straight pass at a known speed covers known segments with known samples.
"""

import numpy as np
import pyproj
import pytest
import shapely

from roadss.network.matching import MapMatcher
from roadss.network.referencing import (
    chainage_of,
    place_on_chainage,
    point_at,
    segment_length,
    segments,
)
from roadss.network.roads import RoadNetwork

CRS = pyproj.CRS.from_epsg(32633)
SEEDS = [1, 2, 3]


def make_network(geoms, oneway=None):
    """A RoadNetwork of shapely lines in a UTM CRS, ids ``a``, ``b``, ..."""
    n = len(geoms)
    return RoadNetwork(
        road_ids=tuple("abcdefghij"[:n]),
        lines=tuple(geoms),
        oneway=np.zeros(n, bool) if oneway is None else np.asarray(oneway, bool),
        names=(None,) * n,
        crs=CRS,
    )


def straight(length, y0=0.0):
    """A west-east road of ``length`` [m] at northing ``y0``."""
    return shapely.LineString([(0.0, y0), (length, y0)])


def bent(length):
    """A road of ``length`` [m] along two sides of a 3-4-5 triangle (bends at 60 % of it)."""
    corner = 0.6 * length * np.array([0.8, 0.6])
    return shapely.LineString([(0.0, 0.0), corner, corner + [0.4 * length, 0.0]])


@pytest.mark.parametrize(
    "text, metres",
    [
        ("100", 100.0),
        ("100m", 100.0),
        (" 100 m ", 100.0),
        ("0.1mi", 160.9344),  # HPMS: 0.1 international mile
        ("0.1 MI", 160.9344),
        ("0.5km", 500.0),
        ("1000ft", 304.8),
        ("1e2", 100.0),
        (100, 100.0),
        (160.9344, 160.9344),
    ],
)
def test_segment_length(text, metres):
    assert segment_length(text) == pytest.approx(metres, rel=1e-15)


@pytest.mark.parametrize(
    "text, error, message",
    [
        ("-100", ValueError, "must be positive"),
        ("-0.1mi", ValueError, "must be positive"),
        ("0", ValueError, "finite number > 0"),
        ("100 furlong", ValueError, "unknown unit 'furlong'"),
        ("ten metres", ValueError, "expected a number and an optional unit"),
        ("", ValueError, "expected a number"),
        (-5.0, ValueError, "finite number > 0"),
        (None, TypeError, "positive number"),
        (True, TypeError, "positive number"),
    ],
)
def test_bad_segment_length(text, error, message):
    with pytest.raises(error, match=message):
        segment_length(text)


@pytest.mark.parametrize(
    "road_length, length, expected_ends",
    [
        (1000.0, "100m", [100.0 * k for k in range(1, 11)]),  # whole segments
        (1030.0, "100", [100.0 * k for k in range(1, 10)] + [1030.0]),  # 30 m merged
        (1060.0, 100.0, [100.0 * k for k in range(1, 11)] + [1060.0]),  # 60 m its own
        (1050.0, 100.0, [100.0 * k for k in range(1, 11)] + [1050.0]),  # half: its own
        (40.0, 100.0, [40.0]),  # a road shorter than a segment
        # 1 km in 0.1 mi: 6 whole segments and 34.4 m (< 80.5 m) merged into the sixth
        (1000.0, "0.1mi", [160.9344 * k for k in range(1, 6)] + [1000.0]),
    ],
)
def test_segments_are_cut_from_the_start(road_length, length, expected_ends):
    for geom in (straight(road_length), bent(road_length)):
        table = segments(make_network([geom]), length)
        np.testing.assert_allclose(table["end"], expected_ends, rtol=1e-12)
        np.testing.assert_allclose(table["start"], [0.0] + expected_ends[:-1], rtol=1e-12)
        assert list(table["segment"]) == list(range(len(expected_ends)))
        assert set(table["road_id"]) == {"a"} and set(table["road"]) == {0}
        # each piece of the line is as long as its chainage span (1e-9 of the road's scale)
        np.testing.assert_allclose(
            shapely.length(table.geometry.values), table["end"] - table["start"],
            atol=1e-9 * road_length,
        )  # fmt: skip
        assert table.crs == CRS


def test_segments_of_several_roads_are_ordered_by_road():
    table = segments(make_network([straight(250.0), straight(120.0, 50.0)]), 100.0)
    assert list(table["road_id"]) == ["a", "a", "a", "b"]
    np.testing.assert_allclose(table["end"], [100.0, 200.0, 250.0, 120.0])


def test_segments_bad_input():
    network = make_network([straight(100.0)])
    with pytest.raises(ValueError, match="unknown unit 'yd'"):
        segments(network, "100yd")
    with pytest.raises(ValueError, match="must be positive"):
        segments(network, "-100m")
    with pytest.raises(TypeError, match="network: expected a RoadNetwork"):
        segments([straight(100.0)], 100.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_linear_referencing_round_trip(seed):
    rng = np.random.default_rng(seed)
    network = make_network([bent(1000.0), straight(700.0, 300.0), bent(250.0)])
    road = rng.integers(0, 3, 200)
    chain = rng.uniform(0.0, 1.0, road.size) * network.lengths[road]
    x, y = point_at(network, road, chain)
    scale = 1e-9 * 100.0  # 1e-9 of a 100 m segment
    np.testing.assert_allclose(chainage_of(network, road, x, y), chain, atol=scale)
    ids = np.asarray(network.road_ids)[road]
    x2, y2 = point_at(network, ids, chainage_of(network, ids, x, y))
    np.testing.assert_allclose(np.hypot(x2 - x, y2 - y), 0.0, atol=scale)
    # a point off the road comes back at its foot: 5 m left of the straight road
    assert chainage_of(network, [1], [350.0], [305.0])[0] == pytest.approx(350.0, abs=scale)


def test_linear_referencing_bad_road():
    network = make_network([straight(100.0)])
    with pytest.raises(ValueError, match="unknown road ids"):
        point_at(network, ["z"], [1.0])
    with pytest.raises(ValueError, match="road positions in 0..0"):
        chainage_of(network, [3], [0.0], [0.0])


def pass_samples(start, stop, fs=100.0, speed=20.0):
    """Chainages of a pass from ``start`` to ``stop`` [m] at ``speed`` [m/s], sampled at fs."""
    step = speed / fs * np.sign(stop - start)
    return start + step * np.arange(int(abs(stop - start) / abs(step)) + 1)


def check_slices(out, table, chainage, direction):
    """Each slice reaches from its segment's entry to its exit and no further than one sample."""
    for row, first, stop in zip(out["row"], out["first"], out["stop"]):
        a, b = table["start"].iloc[row], table["end"].iloc[row]
        c = direction * chainage[first:stop]
        enter, leave = (a, b) if direction > 0 else (-b, -a)
        assert c[0] <= enter < c[1] and c[-2] < leave <= c[-1]


@pytest.mark.parametrize("direction", [1, -1])
def test_a_pass_covers_the_segments_it_runs_over_whole(direction):
    table = segments(make_network([straight(1000.0)]), 100.0)
    a, b = (30.0, 870.0) if direction > 0 else (870.0, 30.0)
    chainage = pass_samples(a, b)
    road = np.zeros(chainage.size, dtype=int)
    out = place_on_chainage(table, road, chainage, np.full(chainage.size, direction))
    # from 30 m to 870 m: segments 1..7 ([100, 200] .. [700, 800]) are covered whole
    expected = list(range(1, 8)) if direction > 0 else list(range(7, 0, -1))
    assert list(out["segment"]) == expected and set(out["direction"]) == {direction}
    check_slices(out, table, chainage, direction)


def test_a_gap_or_an_unplaced_sample_leaves_a_segment_uncovered():
    table = segments(make_network([straight(1000.0)]), 100.0)
    chainage = pass_samples(0.0, 1000.0)
    road = np.zeros(chainage.size, dtype=int)
    direction = np.ones(chainage.size, dtype=int)
    gap = (chainage > 420.0) & (chainage < 460.0)  # 40 m without samples
    road[np.argmin(np.abs(chainage - 750.0))] = -1  # one sample not on a road
    keep = ~gap
    out = place_on_chainage(table, road[keep], chainage[keep], direction[keep])
    assert list(out["segment"]) == [0, 1, 2, 3, 5, 6, 8, 9]
    check_slices(out, table, chainage[keep], 1)


def test_a_pass_over_two_roads_in_both_directions():
    # road a eastward to its end at 300 m, then road b (digitised westward from x = 600 m to
    # x = 300 m) from its end to its start: both directions in one pass
    network = make_network([straight(300.0), shapely.LineString([(600.0, 0.0), (300.0, 0.0)])])
    table = segments(network, 100.0)
    on_a, on_b = pass_samples(0.0, 300.0), pass_samples(300.0, 0.0)
    road = np.r_[np.zeros(on_a.size, int), np.ones(on_b.size, int)]
    chainage = np.r_[on_a, on_b]
    direction = np.r_[np.ones(on_a.size, int), -np.ones(on_b.size, int)]
    out = place_on_chainage(table, road, chainage, direction)
    assert list(zip(out["road_id"], out["segment"])) == [
        ("a", 0), ("a", 1), ("a", 2), ("b", 2), ("b", 1), ("b", 0)
    ]  # fmt: skip
    assert list(out["direction"]) == [1, 1, 1, -1, -1, -1]


@pytest.mark.parametrize("seed", SEEDS)
def test_matched_pass_covers_segments(seed):
    # a 1 Hz GPS trace with 3 m noise over a 1.5 km road, matched, its 100 Hz samples placed:
    # every segment between the first and last fix is covered, and each slice's true chainages
    # reach its segment's ends within the chainage-error target (2 m)
    network = make_network([straight(1500.0)])
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 71.0, 0.01)  # fixes from 20 m to 1420 m
    chain = 20.0 + 20.0 * t
    fix = slice(0, None, 100)
    x = chain[fix] + rng.normal(0.0, 3.0, chain[fix].size)
    y = rng.normal(0.0, 3.0, chain[fix].size)
    trace = MapMatcher(network).match(t[fix], x, y)
    road, direction, chainage = trace.at(t)
    table = segments(network, "100m")
    out = place_on_chainage(table, road, chainage, direction)
    assert list(out["segment"]) == list(range(1, 14))  # [100, 200] .. [1300, 1400]
    for row, first, stop in zip(out["row"], out["first"], out["stop"]):
        assert chain[first] <= table["start"].iloc[row] + 2.0
        assert chain[stop - 1] >= table["end"].iloc[row] - 2.0


def test_place_on_chainage_bad_input():
    table = segments(make_network([straight(1000.0)]), 100.0)
    with pytest.raises(ValueError, match="one value per sample"):
        place_on_chainage(table, [0, 0], [1.0], [1, 1])
    with pytest.raises(ValueError, match="'start' column"):
        place_on_chainage(table.drop(columns="start"), [0], [1.0], [1])
    with pytest.raises(ValueError, match="max_step"):
        place_on_chainage(table, [0], [1.0], [1], max_step=-1.0)
    with pytest.raises(TypeError, match="road: expected road positions"):
        place_on_chainage(table, ["a"], [1.0], [1])
    empty = place_on_chainage(table, [-1, -1], [np.nan, np.nan], [0, 0])
    assert empty.empty and list(empty.columns) == [
        "row", "road_id", "segment", "direction", "first", "stop"
    ]  # fmt: skip
