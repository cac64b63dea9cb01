"""Map matching (roadss.network.matching) on simulated drives with known truth.

The drives run over synthetic networks built here (a grid with junctions, bent and one-way roads;
two parallel roads 10 m apart; a dead end for a U-turn) at 1 Hz with 3 m GPS noise per axis, the
conditions of the targets: >= 99.5 % of fixes on the right road and direction, chainage error
<= 2 m rms. Several seeds each.
"""

import numpy as np
import pyproj
import pytest
import shapely

from roadss.network import matching
from roadss.network.matching import MapMatcher, MatchedTrace
from roadss.network.roads import RoadNetwork

CRS = pyproj.CRS.from_epsg(32633)
SIGMA = 3.0  # GPS error per axis [m], the targets' condition
JUNCTION = SIGMA  # [m] within the GPS error a junction's road is undefined
SEEDS = [1, 2, 3]


def grid_network(n=11, spacing=100.0, oneway_every=7, bend_every=3):
    """A square grid of ``n`` x ``n`` junctions: one road between each pair of neighbours.

    Every ``bend_every``-th road has a vertex 6 m off its middle (a bend, so chainage is not a
    straight-line distance); every ``oneway_every``-th road is one-way.
    """
    lines = []
    for j in range(n):
        for i in range(n - 1):
            for a, b in (((i, j), (i + 1, j)), ((j, i), (j, i + 1))):
                lines.append((np.array(a, float) * spacing, np.array(b, float) * spacing))
    geoms = []
    for k, (a, b) in enumerate(lines):
        if k % bend_every == 0:
            d = (b - a) / np.linalg.norm(b - a)
            mid = 0.5 * (a + b) + 6.0 * np.array([-d[1], d[0]])
            geoms.append(shapely.LineString([a, mid, b]))
        else:
            geoms.append(shapely.LineString([a, b]))
    oneway = np.arange(len(geoms)) % oneway_every == 0
    return make_network(geoms, oneway)


def make_network(geoms, oneway=None):
    """A RoadNetwork of shapely lines in a UTM CRS, ids ``r0``, ``r1``, ..."""
    n = len(geoms)
    oneway = np.zeros(n, bool) if oneway is None else np.asarray(oneway, bool)
    return RoadNetwork(
        road_ids=tuple(f"r{k}" for k in range(n)),
        lines=tuple(geoms),
        oneway=oneway,
        names=(None,) * n,
        crs=CRS,
    )


def _ends(network):
    """Rounded start and end coordinates of every road (junction keys)."""
    lines = np.asarray(network.lines, dtype=object)
    start = shapely.get_coordinates(shapely.get_point(lines, 0)).round(3)
    end = shapely.get_coordinates(shapely.get_point(lines, -1)).round(3)
    return [tuple(p) for p in start], [tuple(p) for p in end]


def random_route(network, n_roads, rng, first=None):
    """A legal route of ``n_roads`` (road, direction) steps: no U-turns, one-way roads forward."""
    start, end = _ends(network)
    leaving = {}  # junction -> [(road, direction)] that leave it legally
    for k, (s, e) in enumerate(zip(start, end)):
        leaving.setdefault(s, []).append((k, 1))
        if not network.oneway[k]:
            leaving.setdefault(e, []).append((k, -1))
    road, direction = first if first is not None else (int(rng.integers(len(start))), 1)
    route = [(road, direction)]
    while len(route) < n_roads:
        at = end[road] if direction > 0 else start[road]
        options = [o for o in leaving.get(at, []) if o[0] != road] or leaving.get(at, [])
        road, direction = options[int(rng.integers(len(options)))]
        route.append((road, direction))
    return route


def place(network, route, s):
    """Road, direction, chainage and point of each path distance ``s`` [m] along ``route``."""
    lines = np.asarray(network.lines, dtype=object)
    lengths = network.lengths
    roads = np.array([r for r, _ in route])
    dirs = np.array([d for _, d in route])
    begin = np.concatenate([[0.0], np.cumsum(lengths[roads])])
    k = np.clip(np.searchsorted(begin, s, side="right") - 1, 0, roads.size - 1)
    along = s - begin[k]
    chain = np.where(dirs[k] > 0, along, lengths[roads[k]] - along)
    xy = shapely.get_coordinates(shapely.line_interpolate_point(lines[roads[k]], chain))
    return roads[k], dirs[k], chain, xy


def drive(network, route, rng, fs=1.0, sigma=SIGMA, speed=(8.0, 16.0), odometer=False):
    """Fixes at ``fs`` [Hz] along ``route`` at a smoothly varying speed [m/s], with the truth.

    Returns time, x, y (with GPS noise ``sigma`` per axis) and the true road, direction and
    chainage of each fix; with ``odometer``, also the path distance [m] (an exact speed
    channel's integral).
    """
    total = network.lengths[[r for r, _ in route]].sum()
    lo, hi = speed
    t = np.arange(0.0, 4.0 * total / lo, 1.0 / fs)
    phase = rng.uniform(0, 2 * np.pi)
    v = lo + (hi - lo) * 0.5 * (1 + np.sin(2 * np.pi * t / 40.0 + phase))
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / fs)])
    t, s = t[s < total - 1e-6], s[s < total - 1e-6]
    road, direction, chain, xy = place(network, route, s)
    noisy = xy + rng.normal(0.0, sigma, xy.shape)
    if odometer:
        return t, noisy[:, 0], noisy[:, 1], road, direction, chain, s
    return t, noisy[:, 0], noisy[:, 1], road, direction, chain


def scores(network, trace_road, trace_direction, trace_chain, road, direction, chain):
    """Fraction of fixes on the right road and direction, and the chainage rms error [m] there.

    At a junction the road is undefined within the chainage error: a fix placed on the
    neighbouring road counts as right when it is within ``JUNCTION`` (the GPS error) of its true
    point and that point is within ``JUNCTION`` of where the two roads meet.
    """
    exact = (trace_road == road) & (trace_direction == direction)
    lines = np.asarray(network.lines, dtype=object)
    on = trace_road >= 0
    got = np.full((road.size, 2), np.inf)
    got[on] = shapely.get_coordinates(
        shapely.line_interpolate_point(lines[trace_road[on]], trace_chain[on])
    )
    true = shapely.get_coordinates(shapely.line_interpolate_point(lines[road], chain))
    near = np.hypot(*(got - true).T) <= JUNCTION
    # where the true and the matched roads meet (empty where they do not: distance NaN)
    meet = shapely.intersection(lines[road], lines[np.where(on, trace_road, road)])
    at_junction = shapely.distance(shapely.points(true), meet) <= JUNCTION
    right = exact | (on & near & at_junction)
    err = trace_chain[exact] - chain[exact]
    return right.mean(), float(np.sqrt(np.mean(err**2))), exact.mean()


def trace_scores(network, trace, road, direction, chain):
    """:func:`scores` of a trace's fixes."""
    return scores(network, trace.road, trace.direction, trace.chainage, road, direction, chain)


@pytest.fixture(scope="module")
def grid():
    network = grid_network()
    return network, MapMatcher(network, gps_sigma=SIGMA)


@pytest.mark.parametrize("seed", SEEDS)
def test_grid_drive_meets_the_targets(grid, seed):
    network, matcher = grid
    rng = np.random.default_rng(seed)
    t, x, y, road, direction, chain = drive(network, random_route(network, 60, rng), rng)
    trace = matcher.match(t, x, y)
    assert isinstance(trace, MatchedTrace)
    right, rms, exact = trace_scores(network, trace, road, direction, chain)
    # the targets: >= 99.5 % on the right road and direction, <= 2 m rms chainage error
    assert right >= 0.995, right
    assert rms <= 2.0, rms
    # regression guard: 98.2-99.4 % exactly on the true road (the rest within 3 m of a junction)
    assert exact >= 0.97, exact
    assert trace.n_off_network == 0 and trace.n_runs == 1
    assert np.all(trace.direction[network.oneway[trace.road]] == 1)  # one-way roads driven legally
    assert list(trace.road_id[:3]) == [f"r{r}" for r in trace.road[:3]]


def straight_roads(*rows, length=1000.0):
    """Straight west-east roads of ``length`` [m] at the northings ``rows`` [m]."""
    return [shapely.LineString([(0.0, y0), (length, y0)]) for y0 in rows]


@pytest.mark.parametrize("seed", SEEDS)
def test_parallel_roads_10_m_apart(seed):
    # two two-way roads 10 m apart, joined only at their west ends by a 10 m link
    geoms = straight_roads(0.0, 10.0) + [shapely.LineString([(0.0, 0.0), (0.0, 10.0)])]
    network = make_network(geoms)
    rng = np.random.default_rng(seed)
    which, direction = int(rng.integers(2)), int(rng.choice([-1, 1]))
    t, x, y, road, truth_dir, chain = drive(network, [(which, direction)], rng)
    trace = MapMatcher(network, gps_sigma=SIGMA).match(t, x, y)
    right, rms, _ = trace_scores(network, trace, road, truth_dir, chain)
    assert right >= 0.995, right  # the target
    assert rms <= 2.0, rms  # the target
    # the case is hard for the fixes alone: the nearest road misses where the noise across the
    # road exceeds 5 m (P(|N(0, 3)| > 5) ~ 10 %, half of it towards the other road: ~5 %)
    nearest = np.argmin([shapely.distance(shapely.points(x, y), g) for g in geoms[:2]], axis=0)
    assert np.mean(nearest == road) < 0.995


@pytest.mark.parametrize("seed", SEEDS)
def test_dual_carriageway_one_way_roads_driven_legally(seed):
    # two one-way carriageways 10 m apart, digitised in opposite directions: only the one
    # digitised along the drive is legal, whatever the fixes' scatter between them
    east = shapely.LineString([(0.0, 0.0), (1000.0, 0.0)])
    west = shapely.LineString([(1000.0, 10.0), (0.0, 10.0)])
    network = make_network([east, west], oneway=[True, True])
    rng = np.random.default_rng(seed)
    which = int(rng.integers(2))
    t, x, y, road, direction, chain = drive(network, [(which, 1)], rng)
    trace = MapMatcher(network, gps_sigma=SIGMA).match(t, x, y)
    right, rms, exact = trace_scores(network, trace, road, direction, chain)
    assert right >= 0.995 and exact >= 0.995, (right, exact)  # the target
    assert rms <= 2.0, rms  # the target
    assert np.all(trace.direction[trace.road >= 0] == 1)  # never against a one-way road


@pytest.mark.parametrize("seed", SEEDS)
def test_u_turn_on_a_road(seed):
    # out along a 1 km road to chainage 600 m and back to 100 m: chainage 350 + 250 sin(w t),
    # at most 15 m/s, stopping at the turn
    network = make_network(straight_roads(0.0))
    rng = np.random.default_rng(seed)
    w = 15.0 / 250.0
    t = np.arange(-0.5 * np.pi / w, 1.5 * np.pi / w, 1.0)
    chain = 350.0 + 250.0 * np.sin(w * t)
    direction = np.where(np.cos(w * t) >= 0, 1, -1)
    x = chain + rng.normal(0.0, SIGMA, t.size)
    y = rng.normal(0.0, SIGMA, t.size)
    trace = MapMatcher(network, gps_sigma=SIGMA).match(t - t[0], x, y)
    assert np.all(trace.road == 0) and trace.n_runs == 1
    # where the car stops (the start and the turn) the direction is within the noise: scored
    # where the car is more than 2 sigma away from both
    clear = (np.abs(chain - 600.0) > 2.0 * SIGMA) & (np.abs(chain - 100.0) > 2.0 * SIGMA)
    assert np.mean(trace.direction[clear] == direction[clear]) >= 0.995  # the target
    rms = np.sqrt(np.mean((trace.chainage - chain) ** 2))
    assert rms <= 2.0, rms  # the target


@pytest.mark.parametrize("seed", SEEDS)
def test_tunnel_gap_is_bridged(seed):
    # 25 s without fixes (a tunnel) on a 2 km road driven at 20 m/s: one run across the gap,
    # and the samples inside it placed by interpolation
    network = make_network(straight_roads(0.0, length=2000.0))
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 95.0, 0.1)
    chain = 50.0 + 20.0 * t
    gps = (np.round(t, 6) % 1.0 == 0) & ((t < 40.0) | (t > 65.0))
    x = chain[gps] + rng.normal(0.0, SIGMA, gps.sum())
    y = rng.normal(0.0, SIGMA, gps.sum())
    trace = MapMatcher(network, gps_sigma=SIGMA).match(t[gps], x, y)
    assert trace.n_runs == 1
    road, direction, at_chain = trace.at(t)
    inside = (t >= t[gps][0]) & (t <= t[gps][-1])
    assert np.all(road[inside] == 0) and np.all(direction[inside] == 1)
    assert np.all(road[~inside] == -1) and np.all(np.isnan(at_chain[~inside]))
    rms = np.sqrt(np.mean((at_chain[inside] - chain[inside]) ** 2))
    assert rms <= 2.0, rms  # the target, within the gap too (a constant speed)


@pytest.mark.parametrize("seed", SEEDS)
def test_grid_drive_with_a_tunnel_gap(grid, seed):
    network, matcher = grid
    rng = np.random.default_rng(seed)
    t, x, y, road, direction, chain = drive(network, random_route(network, 40, rng), rng)
    keep = (t < 100.0) | (t >= 100.0 + 20.0 + 10.0 * rng.uniform())  # 20-30 s without fixes
    trace = matcher.match(t[keep], x[keep], y[keep])
    assert trace.n_runs == 1  # the gap is bridged
    right, rms, _ = trace_scores(network, trace, road[keep], direction[keep], chain[keep])
    assert right >= 0.995, right  # the target
    assert rms <= 2.0, rms  # the target


@pytest.mark.parametrize("seed", SEEDS)
def test_samples_between_fixes(grid, seed):
    # a drive's samples at 10 Hz between its 1 Hz fixes: road and chainage interpolated along
    # the matched route, against the truth at 10 Hz
    network, matcher = grid
    rng = np.random.default_rng(seed)
    t, x, y, road, direction, chain = drive(network, random_route(network, 40, rng), rng, fs=10)
    fixes = slice(0, None, 10)
    trace = matcher.match(t[fixes], x[fixes], y[fixes])
    inside = t <= t[fixes][-1]
    at_road, at_dir, at_chain = trace.at(t[inside])
    right, rms, _ = scores(
        network, at_road, at_dir, at_chain, road[inside], direction[inside], chain[inside]
    )
    assert right >= 0.995, right  # the target
    assert rms <= 2.0, rms  # the target


def _change_over(error, right, road, lag):
    """Rms change of the chainage error over ``lag`` samples, where both are on one road."""
    both = right[:-lag] & right[lag:] & (road[:-lag] == road[lag:])
    return float(np.sqrt(np.mean((error[lag:] - error[:-lag])[both] ** 2)))


@pytest.mark.parametrize("seed", SEEDS)
def test_the_odometer_carries_the_chainage_between_fixes(grid, seed):
    # the same drive at 10 Hz, with the speed channel's distance: the chainage is the odometer
    # plus a smooth correction, so its error is nearly one offset along a road
    network, matcher = grid
    rng = np.random.default_rng(seed)
    t, x, y, road, direction, chain, s = drive(
        network, random_route(network, 40, rng), rng, fs=10, odometer=True
    )
    fixes = slice(0, None, 10)
    inside = t <= t[fixes][-1]
    truth = road[inside], direction[inside], chain[inside]
    lag = 17  # samples: about 20 m at the drive's mean speed of 12 m/s, a fusion window
    changes, errors = [], []
    for trace, odometer in (
        (matcher.match(t[fixes], x[fixes], y[fixes]), None),
        (matcher.match(t[fixes], x[fixes], y[fixes], odometer=s[fixes]), s[inside]),
    ):
        at_road, at_dir, at_chain = trace.at(t[inside], odometer)
        right, rms, _ = scores(network, at_road, at_dir, at_chain, *truth)
        assert right >= 0.995, right  # the target
        on = (at_road == truth[0]) & (at_dir == truth[1])
        changes.append(_change_over(at_chain - truth[2], on, truth[0], lag))
        errors.append(rms)
    assert errors[1] <= min(2.0, errors[0]), errors  # the target, and no worse than in time
    # profile fusion follows a pass's misplacement by 20 m windows; 0.1 m left between passes
    # costs about 0.004 of band MAC (docs/network): measured 0.03-0.06 m, 0.6-0.75 in time
    assert changes[1] <= 0.1, changes
    assert changes[1] <= 0.2 * changes[0], changes


def test_bad_odometer(grid):
    network, matcher = grid
    rng = np.random.default_rng(1)
    t, x, y, *_ = drive(network, random_route(network, 5, rng), rng)
    with pytest.raises(ValueError, match="odometer: expected a finite distance per fix"):
        matcher.match(t, x, y, odometer=np.zeros(t.size - 1))
    trace = matcher.match(t, x, y, odometer=np.arange(t.size) * 10.0)
    with pytest.raises(ValueError, match="odometer: expected one distance per time"):
        trace.at(t, np.zeros(3))


@pytest.mark.parametrize("seed", SEEDS)
def test_fix_off_the_network_is_dropped_and_counted(grid, seed):
    network, matcher = grid
    rng = np.random.default_rng(seed)
    t, x, y, road, direction, chain = drive(network, random_route(network, 20, rng), rng)
    k = t.size // 2
    x, y = x.copy(), y.copy()
    x[k], y[k] = 5000.0, 5000.0  # a car park 4 km off the grid
    trace = matcher.match(t, x, y)
    assert trace.n_off_network == 1 and trace.n_matched == t.size - 1
    assert trace.road[k] == -1 and trace.road_id[k] is None and trace.direction[k] == 0
    assert np.isnan(trace.chainage[k]) and trace.run[k] == -1
    assert trace.n_runs == 2  # the run it interrupts ends there
    # the samples around it are outside a run
    at_road, _, _ = trace.at([t[k - 1] + 0.5, t[k], t[k] + 0.5])
    assert np.all(at_road == -1)
    keep = np.arange(t.size) != k
    right, _, _ = trace_scores(
        network,
        trace,
        np.where(keep, road, -1),
        np.where(keep, direction, 0),
        chain,
    )
    assert right >= 0.995 * (t.size - 1) / t.size


def test_trace_wholly_off_the_network(grid):
    network, matcher = grid
    trace = matcher.match([0.0, 1.0, 2.0], [-500.0, -501.0, -502.0], [0.0, 0.0, 0.0])
    assert trace.n_matched == 0 and trace.n_off_network == 3 and trace.n_runs == 0
    road, direction, chainage = trace.at([0.5, 1.5])
    assert np.all(road == -1) and np.all(direction == 0) and np.all(np.isnan(chainage))


def test_single_fix():
    network = make_network(straight_roads(0.0))
    trace = MapMatcher(network).match([0.0], [50.0], [1.0])
    assert trace.n_matched == 1 and trace.n_runs == 1
    assert trace.chainage[0] == pytest.approx(50.0, abs=1e-6)  # its projection
    assert trace.offset[0] == pytest.approx(1.0, abs=1e-9)  # left of an eastbound road


def test_offset_sign_and_size():
    # a road digitised eastward: a fix 4 m north is 4 m to its left, one 4 m south -4 m
    network = make_network(straight_roads(0.0))
    trace = MapMatcher(network).match(
        np.arange(4.0), [100.0, 110.0, 120.0, 130.0], [4.0, -4.0, 4.0, -4.0]
    )
    np.testing.assert_allclose(trace.offset, [4.0, -4.0, 4.0, -4.0], atol=1e-9)


@pytest.mark.parametrize(
    "args, message",
    [
        (([], [], []), "time: the trace is empty"),
        (([0.0, 1.0], [0.0], [0.0, 1.0]), "x, y: expected one value per fix"),
        (([0.0, 0.0], [0.0, 1.0], [0.0, 1.0]), "time: expected strictly increasing"),
        (([0.0, 1.0], [0.0, np.nan], [0.0, 1.0]), "x: contains NaN"),
        (([[0.0, 1.0]], [0.0, 1.0], [0.0, 1.0]), "time: expected a 1-D array"),
    ],
)
def test_bad_trace(grid, args, message):
    _, matcher = grid
    with pytest.raises(ValueError, match=message):
        matcher.match(*args)


def test_bad_settings(grid):
    network, _ = grid
    with pytest.raises(TypeError, match="network: expected a RoadNetwork"):
        MapMatcher("roads.gpkg")
    with pytest.raises(ValueError, match="gps_sigma"):
        MapMatcher(network, gps_sigma=-3.0)
    with pytest.raises(ValueError, match="max_candidates: expected an int >= 1"):
        MapMatcher(network, max_candidates=0)
    with pytest.raises(ValueError, match="time: expected a 1-D array"):
        MapMatcher(network).match([0.0], [0.0], [0.0]).at([[0.0]])


@pytest.mark.parametrize("seed", SEEDS)
def test_samples_at_the_fixes_are_the_fixes(grid, seed):
    # a second formulation of the interpolation's end points: at a fix's own time, `at` gives
    # the fix's road, direction and chainage
    network, matcher = grid
    rng = np.random.default_rng(seed)
    t, x, y, *_ = drive(network, random_route(network, 20, rng), rng)
    trace = matcher.match(t, x, y)
    road, direction, chainage = trace.at(t)
    np.testing.assert_array_equal(road, trace.road)
    np.testing.assert_array_equal(direction, trace.direction)
    np.testing.assert_allclose(chainage, trace.chainage, rtol=0, atol=1e-9)


def drive_pieces(network, pieces, rng, speed=12.0, sigma=SIGMA):
    """1 Hz fixes at a constant ``speed`` [m/s] over ``pieces`` (road, from, to chainage [m])."""
    lines = np.asarray(network.lines, dtype=object)
    span = np.array([abs(c1 - c0) for _, c0, c1 in pieces])
    begin = np.concatenate([[0.0], np.cumsum(span)])
    s = np.arange(0.0, begin[-1], speed)
    k = np.searchsorted(begin, s, side="right") - 1
    road = np.array([p[0] for p in pieces])[k]
    c0 = np.array([p[1] for p in pieces])[k]
    direction = np.sign([p[2] - p[1] for p in pieces]).astype(int)[k]
    chain = c0 + direction * (s - begin[k])
    xy = shapely.get_coordinates(shapely.line_interpolate_point(lines[road], chain))
    noisy = xy + rng.normal(0.0, sigma, xy.shape)
    return np.arange(s.size, dtype=float), noisy[:, 0], noisy[:, 1], road, direction, chain


@pytest.mark.parametrize("seed", SEEDS)
def test_roads_joining_another_between_its_ends(seed):
    # a 1 km road not split at its junctions: one side road ends on it at 300 m from the
    # south, another starts on it at 500 m to the north; north up the first, east along the
    # main road, north up the second (a matcher joining road ends only: 92 %, three runs)
    main = shapely.LineString([(0.0, 0.0), (1000.0, 0.0)])
    north = shapely.LineString([(500.0, 0.0), (500.0, 400.0)])
    south = shapely.LineString([(300.0, -400.0), (300.0, 0.0)])
    network = make_network([main, north, south])
    rng = np.random.default_rng(seed)
    pieces = [(2, 0.0, 400.0), (0, 300.0, 500.0), (1, 0.0, 400.0)]
    t, x, y, road, direction, chain = drive_pieces(network, pieces, rng)
    trace = MapMatcher(network, gps_sigma=SIGMA).match(t, x, y)
    assert trace.n_runs == 1  # the turns are routes, not breaks
    right, rms, _ = trace_scores(network, trace, road, direction, chain)
    assert right >= 0.995, right  # the target
    assert rms <= 2.0, rms  # the target


def test_blocks_do_not_change_the_match(grid, monkeypatch):
    # a second formulation: the transitions computed in blocks of 37 fixes (the Viterbi scores
    # carried across) give the same trace as in one block
    network, matcher = grid
    rng = np.random.default_rng(4)
    t, x, y, *_ = drive(network, random_route(network, 30, rng), rng)
    whole = matcher.match(t, x, y)
    monkeypatch.setattr(matching, "_CHUNK", 37)
    blocks = matcher.match(t, x, y)
    np.testing.assert_array_equal(blocks.road, whole.road)
    np.testing.assert_array_equal(blocks.direction, whole.direction)
    np.testing.assert_allclose(blocks.chainage, whole.chainage, rtol=0, atol=1e-9)


def test_sigma_per_fix(grid):
    # a second formulation: gps_sigma for every fix given as an array is the default itself
    network, matcher = grid
    rng = np.random.default_rng(5)
    t, x, y, *_ = drive(network, random_route(network, 20, rng), rng)
    default = matcher.match(t, x, y)
    given = matcher.match(t, x, y, sigma=np.full(t.size, SIGMA))
    np.testing.assert_array_equal(given.road, default.road)
    np.testing.assert_array_equal(given.chainage, default.chainage)
    with pytest.raises(ValueError, match=r"sigma: expected one value per fix, shape \(3,\)"):
        matcher.match([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.0] * 3, sigma=[1.0, 2.0])
    with pytest.raises(ValueError, match="sigma: expected finite values > 0"):
        matcher.match([0.0, 1.0], [0.0, 1.0], [0.0, 0.0], sigma=[1.0, -2.0])
