"""A pass's IRI per segment, against the true profile's run cut at the segments' ends."""

import numpy as np
import pyproj
import pytest
import shapely

from roadss.network.passes import segment_passes
from roadss.network.referencing import segments
from roadss.network.roads import RoadNetwork
from roadss.road import generate_road
from roadss.road.roughness import interval_iri

DX = 0.05


def _network():
    line = shapely.LineString([(0.0, 0.0), (1000.0, 0.0)])
    crs = pyproj.CRS.from_epsg(32631)
    return RoadNetwork(("main",), (line,), np.array([False]), (None,), crs)


def _drive(speed_of, direction, fs=500.0, seed=1):
    """A pass over the whole road: true tracks on a 0.05 m grid, sampled at the axle's chainage."""
    left = generate_road("C", 1000.0, DX, random_state=seed).elevation
    right = generate_road("C", 1000.0, DX, random_state=seed + 10).elevation
    grid = DX * np.arange(left.size)
    along = [0.0]
    while along[-1] < 999.0:
        along.append(along[-1] + speed_of(along[-1]) / fs)
    along = np.array(along[:-1])
    chainage = along if direction > 0 else 1000.0 - along
    if direction < 0:  # driving against the digitisation: the tracks swap sides, run backwards
        left, right = right[::-1], left[::-1]
    tracks = np.vstack([np.interp(along, grid, left), np.interp(along, grid, right)])
    truth = [interval_iri(t, DX, np.arange(0.0, 1000.0, 100.0)[:10]) for t in (left, right)]
    speed = np.array([speed_of(a) for a in along])
    n = along.size
    return (
        np.zeros(n, int),
        np.full(n, direction),
        chainage,
        along,
        tracks,
        speed,
        truth,
        (left, right),
    )


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("seed", [1, 2])
def test_a_pass_reads_each_segment_s_iri(direction, seed):
    table = segments(_network(), 100.0)
    road, d, chainage, along, tracks, speed, _, lanes = _drive(
        lambda a: 18 + 4 * np.sin(a / 90), direction, seed=seed
    )
    found = segment_passes(table, road, d, chainage, along, tracks, speed)
    assert (found["excluded"] == "").all() and len(found) >= 8
    # the truth: the lane's continuous run from its start, cut at the segments (along travel)
    for _, row in found.iterrows():
        lo, hi = row["segment"] * 100.0, row["segment"] * 100.0 + 100.0
        edges = [lo, hi] if direction > 0 else [1000.0 - hi, 1000.0 - lo]
        truth = [interval_iri(lane, DX, edges)[0] for lane in lanes]
        # the estimate's samples (4 cm apart at 20 m/s) interpolated back on 5 cm: the 250 mm
        # average sees the linear interpolation's smoothing; measured < 1 % on class C
        assert row["iri_left"] == pytest.approx(truth[0], rel=0.01)
        assert row["iri_right"] == pytest.approx(truth[1], rel=0.01)


def test_slow_and_stopping_segments_are_excluded_with_their_reason():
    table = segments(_network(), 100.0)

    def speed_of(a):
        if 300 <= a < 400:
            return 5.0  # slow through segment 3
        if 600 <= a < 700:
            return max(1.0, 20.0 * abs(a - 650) / 50)  # a stop in segment 6
        return 20.0

    found = segment_passes(table, *_drive(speed_of, 1)[:6]).set_index("segment")
    assert found.loc[3, "excluded"] == "slow" and np.isnan(found.loc[3, "mri"])
    assert found.loc[6, "excluded"] == "stop"
    assert (found.drop(index=[3, 6])["excluded"] == "").all()


def test_bad_input():
    table = segments(_network(), 100.0)
    road, d, chainage, along, tracks, speed = _drive(lambda a: 20.0, 1)[:6]
    with pytest.raises(ValueError, match="tracks"):
        segment_passes(table, road, d, chainage, along, tracks[0], speed)
    with pytest.raises(ValueError, match="one value per sample"):
        segment_passes(table, road, d, chainage, along, tracks, speed[:-1])
    with pytest.raises(ValueError, match="never decreasing"):
        segment_passes(table, road, d, chainage, along[::-1], tracks, speed)
