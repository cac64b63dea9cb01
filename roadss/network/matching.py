"""Map matching: the road, direction and chainage of every GPS fix of a drive.

A hidden Markov model after Newson & Krumm (2009). The states of a fix are the roads within a
search radius of it (at most ``max_candidates``, the nearest first), each at the fix's projection
onto the road and in each direction of travel the road allows. A state's emission is Gaussian in
the distance from the fix to the road; a transition between the states of consecutive fixes is
exponential in ``|route distance - straight-line distance|``, with the route found on the
network's topology (junctions where road ends meet each other or another road's line, one-way
roads only along their digitisation); turning back on a road costs a fixed penalty. Viterbi
picks the most likely sequence. Candidates, emissions and transitions are computed for all fixes at
once with shapely 2's vectorised functions and ``(n, K, K)`` arrays; only the Viterbi recursion
is a compiled loop over the fixes.

The direction of travel is the chosen state's, and the chainage is smoothed along each run: the
distance travelled is a smooth function of time, the projection of a noisy fix is not. The
smoothing is a discrete smoothing spline (a Whittaker smoother: squared residuals over
``gps_sigma`` plus squared accelerations over ``accel_sigma``), solved as one banded system.

Measured accuracies and speeds, and why the maintained Python matchers are not used, are in
``docs/network_matching.rst`` and ``benchmarks/bench_matching.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.linalg import solveh_banded
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from roadss.core.compiled import jit
from roadss.core.validation import check_positive
from roadss.network.roads import RoadNetwork

__all__ = ["MapMatcher", "MatchedTrace"]

#: Fixes whose transitions are computed together (bounds the (n, K, K) arrays' memory).
_CHUNK = 4096
#: Largest number of route-table entries computed per Dijkstra call (sources x network nodes).
_DIJKSTRA_CELLS = 20_000_000


@dataclass(frozen=True, eq=False)
class MatchedTrace:
    """The roads a drive ran on: each GPS fix's road, direction, chainage and offset.

    Fixes with no road within the search radius (a car park, a private yard) are off the network:
    their road is -1 and they end the matched run they interrupt. A run is a stretch of fixes
    linked by the model's transitions; :meth:`at` interpolates within a run only.

    Attributes
    ----------
    network : RoadNetwork
        The network matched on.
    time : ndarray [s], shape (n,)
        The fixes' times.
    road : ndarray of int, shape (n,)
        Index of each fix's road in ``network`` (-1: off the network).
    direction : ndarray of int8, shape (n,)
        +1 when travelling along the road's digitisation, -1 against it, 0 off the network.
    chainage : ndarray [m], shape (n,)
        Smoothed distance along the road from its start (NaN off the network).
    offset : ndarray [m], shape (n,)
        Signed distance from the road to the fix, positive to the left of the digitised direction
        (NaN off the network).
    run : ndarray of int, shape (n,)
        Index of each fix's matched run (-1 off the network).
    travelled : ndarray [m], shape (n,)
        Smoothed distance travelled since the start of the fix's run (NaN off the network).
    leave_chainage, enter_chainage : ndarray [m], shape (n,)
        Chainage on the fix's road of the junction by which the route to the next fix leaves
        it, and of the one by which the route from the previous fix entered it (NaN where the
        route stays on the road, at a run's ends and off the network).
    odometer : ndarray [m], shape (n,) or None
        The speed channel's distance at each fix (:meth:`MapMatcher.match`'s ``odometer``),
        None without one.
    """

    network: RoadNetwork
    time: np.ndarray
    road: np.ndarray
    direction: np.ndarray
    chainage: np.ndarray
    offset: np.ndarray
    run: np.ndarray
    travelled: np.ndarray
    leave_chainage: np.ndarray
    enter_chainage: np.ndarray
    odometer: np.ndarray | None = None

    @property
    def road_id(self) -> np.ndarray:
        """Each fix's road id, None off the network; object array, shape (n,)."""
        ids = np.empty(self.road.size, dtype=object)
        on = self.road >= 0
        ids[on] = np.asarray(self.network.road_ids, dtype=object)[self.road[on]]
        return ids

    @property
    def n_fixes(self) -> int:
        """Number of fixes in the trace."""
        return int(self.road.size)

    @property
    def n_matched(self) -> int:
        """Number of fixes matched to a road."""
        return int(np.count_nonzero(self.road >= 0))

    @property
    def n_off_network(self) -> int:
        """Number of fixes dropped: no road within the search radius."""
        return self.n_fixes - self.n_matched

    @property
    def n_runs(self) -> int:
        """Number of matched runs."""
        return int(self.run.max()) + 1 if self.n_matched else 0

    def at(self, time, odometer=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Road, direction and chainage at sample times, interpolated within matched runs.

        Between two fixes of a run the travelled distance is interpolated linearly in time (in
        the speed channel's distance where the trace and the call both give it) and placed on
        the first fix's road up to its end, then on the second fix's road; a sample on a road
        passed wholly between two fixes is not placed.

        Parameters
        ----------
        time : array_like [s], shape (m,)
            Sample times, e.g. a drive's sensor samples.
        odometer : array_like [m], shape (m,), optional
            The speed channel's distance at those times, on the origin of the trace's own
            ``odometer`` (between fixes 10-25 m apart a car's speed changes: in time, the
            distance between them is placed as if it did not).

        Returns
        -------
        road : ndarray of int, shape (m,)
            Road index per sample (-1: outside a matched run, or on a road not resolved).
        direction : ndarray of int8, shape (m,)
            +1 or -1 as in ``direction``, 0 where ``road`` is -1.
        chainage : ndarray [m], shape (m,)
            Chainage along ``road`` (NaN where ``road`` is -1).
        """
        t = np.asarray(time, dtype=float)
        if t.ndim != 1:
            raise ValueError(f"time: expected a 1-D array of sample times, got shape {t.shape}")
        on = np.flatnonzero(self.road >= 0)
        road = np.full(t.size, -1, dtype=np.int64)
        direction = np.zeros(t.size, dtype=np.int8)
        chainage = np.full(t.size, np.nan)
        if on.size == 0:
            return road, direction, chainage
        tf = self.time[on]
        i = np.clip(np.searchsorted(tf, t, side="right") - 1, 0, on.size - 1)
        exact = tf[i] == t
        j = np.minimum(i + 1, on.size - 1)
        a, b = on[i], on[j]
        inside = exact | ((t > tf[i]) & (j > i) & (self.run[a] == self.run[b]))
        a, b, t_in, ex = a[inside], b[inside], t[inside], exact[inside]
        span = np.where(ex, 1.0, self.time[b] - self.time[a])
        frac = np.where(ex, 0.0, (t_in - self.time[a]) / span)
        if odometer is not None and self.odometer is not None:
            odometer = np.asarray(odometer, dtype=float)
            if odometer.shape != t.shape:
                raise ValueError(
                    f"odometer: expected one distance per time, shape {t.shape}; "
                    f"got {odometer.shape}"
                )
            covered = self.odometer[b] - self.odometer[a]
            moving = ~ex & (covered > 1e-3)  # standing still: in time
            frac[moving] = np.clip(
                (odometer[inside][moving] - self.odometer[a[moving]]) / covered[moving], 0.0, 1.0
            )
        s = self.travelled[a] + frac * (self.travelled[b] - self.travelled[a])
        same = ex | (self.road[a] == self.road[b])
        r = np.full(a.size, -1, dtype=np.int64)
        d = np.zeros(a.size, dtype=np.int8)
        c = np.full(a.size, np.nan)
        # Same road: chainage is linear in time between the two fixes.
        r[same] = self.road[a[same]]
        c[same] = self.chainage[a[same]] + frac[same] * (
            self.chainage[b[same]] - self.chainage[a[same]]
        )
        # the fixes' direction; across a turn back on the road, the net chainage change's
        turn = (self.direction[a] != self.direction[b]) & ~ex
        step = np.sign(self.chainage[b] - self.chainage[a]).astype(np.int8)
        d[same] = np.where(turn[same] & (step[same] != 0), step[same], self.direction[a[same]])
        # Different roads: on the first road until its end, then on the second from its entry.
        leave, enter = self.direction[a], self.direction[b]
        left = np.abs(self.leave_chainage[a] - self.chainage[a])
        entered = np.abs(self.chainage[b] - self.enter_chainage[b])
        first = ~same & (s - self.travelled[a] <= left)
        second = ~same & ~first & (self.travelled[b] - s <= entered)
        r[first], d[first] = self.road[a[first]], leave[first]
        c[first] = self.chainage[a[first]] + leave[first] * (s[first] - self.travelled[a[first]])
        r[second], d[second] = self.road[b[second]], enter[second]
        c[second] = self.chainage[b[second]] - enter[second] * (
            self.travelled[b[second]] - s[second]
        )
        road[inside], direction[inside], chainage[inside] = r, d, c
        return road, direction, chainage


class MapMatcher:
    """A hidden Markov map matcher over a road network (Newson & Krumm 2009).

    Building it indexes the roads (an STR tree) and their topology (a graph of junctions, one-way
    roads directed); :meth:`match` then matches any number of traces.

    Parameters
    ----------
    network : RoadNetwork
        The roads, in metres.
    gps_sigma : float [m]
        Standard deviation of the GPS error per axis (emission and chainage smoothing).
    radius : float [m]
        Search radius: roads farther from a fix are not candidates (Valhalla Meili's default
        is 40 m).
    beta : float [m]
        Scale of the exponential transition in ``|route - straight-line distance|``.
    max_candidates : int
        Number K of nearest roads kept per fix.
    max_route : float [m]
        Longest route searched between two consecutive fixes; a pair of states farther apart is
        not linked (a GPS gap longer than this at the drive's speed ends a run).
    max_gap : float [s]
        Longest time between consecutive fixes within one run.
    node_tolerance : float [m]
        Road ends closer than this to each other, or to another road's line, are one junction.
    accel_sigma : float [m/s^2]
        Scale of the vehicle's acceleration in the chainage smoothing (larger follows the fixes
        more closely).
    u_turn_penalty : float
        Log-likelihood cost of turning back on a road (on it or at a junction).
    odometer_sigma : float [m/s^2]
        Scale of the acceleration of the chainage less the speed channel's distance, where
        :meth:`match` is given that distance (a speed scale error, the lane's path against the
        road's line: small).
    """

    def __init__(
        self,
        network,
        gps_sigma=3.0,
        radius=40.0,
        beta=5.0,
        max_candidates=8,
        max_route=2000.0,
        max_gap=60.0,
        node_tolerance=1.0,
        accel_sigma=1.0,
        u_turn_penalty=10.0,
        odometer_sigma=0.02,
    ):
        if not isinstance(network, RoadNetwork):
            raise TypeError(f"network: expected a RoadNetwork, got {type(network).__name__}")
        self.network = network
        self.gps_sigma = check_positive("gps_sigma", gps_sigma)
        self.radius = check_positive("radius", radius)
        self.beta = check_positive("beta", beta)
        if isinstance(max_candidates, bool) or not isinstance(max_candidates, (int, np.integer)):
            raise TypeError(f"max_candidates: expected an int >= 1, got {max_candidates!r}")
        if max_candidates < 1:
            raise ValueError(f"max_candidates: expected an int >= 1, got {max_candidates}")
        self.max_candidates = int(max_candidates)
        self.max_route = check_positive("max_route", max_route)
        self.max_gap = check_positive("max_gap", max_gap)
        self.node_tolerance = check_positive("node_tolerance", node_tolerance)
        self.accel_sigma = check_positive("accel_sigma", accel_sigma)
        self.odometer_sigma = check_positive("odometer_sigma", odometer_sigma)
        self.u_turn_penalty = check_positive("u_turn_penalty", u_turn_penalty)
        self._backward = 2.0 * np.sqrt(2.0) * self.gps_sigma  # 2 sigma of a chainage step
        self._lines = np.asarray(network.lines, dtype=object)
        self._lengths = np.maximum(network.lengths, 1e-9)  # a zero-length road stays an edge
        self._tree = shapely.STRtree(self._lines)
        self._vertices = _Vertices(self._lines)
        self._graph = self._topology()

    def _topology(self):
        """The junctions along every road and the directed graph between them.

        Road ends within ``node_tolerance`` of each other are one junction, and so is a road end
        within ``node_tolerance`` of another road's line away from its ends (a T-junction). An
        edge joins consecutive junctions along a road (both ways unless it is one-way).
        """
        n, tol = self._lines.size, self.node_tolerance
        ends = np.concatenate(
            [shapely.get_point(self._lines, 0), shapely.get_point(self._lines, -1)]
        )
        pairs = shapely.STRtree(ends).query(ends, predicate="dwithin", distance=tol)
        same = coo_matrix((np.ones(pairs.shape[1]), (pairs[0], pairs[1])), shape=(2 * n, 2 * n))
        n_nodes, node = connected_components(same, directed=False)
        self._node_xy = np.zeros((n_nodes, 2))
        self._node_xy[node] = shapely.get_coordinates(ends)
        end, road = self._tree.query(ends, predicate="dwithin", distance=tol)
        chain = shapely.line_locate_point(self._lines[road], ends[end])
        inner = (road != end % n) & (chain > tol) & (chain < self._lengths[road] - tol)
        on_road = np.concatenate([np.arange(n), np.arange(n), road[inner]])
        at = np.concatenate([np.zeros(n), self._lengths, chain[inner]])
        junction = np.concatenate([node[:n], node[n:], node[end[inner]]])
        order = np.lexsort((at, on_road))
        on_road, at, junction = on_road[order], at[order], junction[order]
        # one increasing key over all roads' junctions: chainage plus an offset per road
        self._road_base = np.concatenate([[0.0], np.cumsum(self._lengths)[:-1]])
        self._road_base += 2.0 * np.arange(n) + 1.0
        self._node_key = self._road_base[on_road] + at
        self._node_chain, self._node_id = at, junction
        self._road_first = np.searchsorted(on_road, np.arange(n))
        self._road_last = np.searchsorted(on_road, np.arange(n), side="right") - 1
        step = on_road[1:] == on_road[:-1]
        u, v = junction[:-1][step], junction[1:][step]
        weight = np.maximum(np.diff(at)[step], 1e-9)
        two_way = ~self.network.oneway[on_road[:-1][step]]
        src = np.concatenate([u, v[two_way]])
        dst = np.concatenate([v, u[two_way]])
        weight = np.concatenate([weight, weight[two_way]])
        # Parallel edges between the same junctions: keep the shortest (a sparse matrix would
        # add them up).
        order = np.lexsort((weight, dst, src))
        src, dst, weight = src[order], dst[order], weight[order]
        first = np.ones(src.size, dtype=bool)
        first[1:] = (src[1:] != src[:-1]) | (dst[1:] != dst[:-1])
        first &= src != dst
        return coo_matrix(
            (weight[first], (src[first], dst[first])), shape=(n_nodes, n_nodes)
        ).tocsr()

    def _exits(self, roads, chain, dirs):
        """The junctions a state heads for and comes from: indices into the junction arrays.

        Parameters
        ----------
        roads, chain, dirs : ndarray, same shape
            The states' road (a valid one), chainage [m] and direction.

        Returns
        -------
        ahead, behind : ndarray of int, same shape
            The next junction along the road in the direction of travel, and the last one.
        """
        key = self._road_base[roads] + chain
        lo, hi = self._road_first[roads], self._road_last[roads]
        after = np.clip(np.searchsorted(self._node_key, key, side="left"), lo, hi)
        before = np.clip(np.searchsorted(self._node_key, key, side="right") - 1, lo, hi)
        return np.where(dirs > 0, after, before), np.where(dirs > 0, before, after)

    def _node_distances(self, nodes):
        """Route distances [m] between junctions ``nodes``, inf beyond ``max_route``.

        A route no longer than ``max_route`` stays within that distance of its start, so the
        search runs on the junctions within ``max_route`` of the box around ``nodes``.
        """
        xy = self._node_xy  # one road end's point per junction: within node_tolerance of it
        margin = self.max_route + self.node_tolerance
        lo, hi = xy[nodes].min(axis=0) - margin, xy[nodes].max(axis=0) + margin
        near = np.flatnonzero(np.all((xy >= lo) & (xy <= hi), axis=1))
        graph = self._graph[near][:, near]
        local = np.searchsorted(near, nodes)
        batch = max(1, _DIJKSTRA_CELLS // near.size)
        rows = [
            dijkstra(graph, indices=local[k : k + batch], limit=self.max_route)[:, local]
            for k in range(0, local.size, batch)
        ]
        return np.concatenate(rows, axis=0)

    def _candidates(self, x, y):
        """The K nearest roads of every fix: road, chainage, distance (padded with -1, inf)."""
        n, k_max = x.size, self.max_candidates
        points = shapely.points(x, y)
        fix, road = self._tree.query(points, predicate="dwithin", distance=self.radius)
        dist = shapely.distance(points[fix], self._lines[road])
        order = np.lexsort((dist, fix))
        fix, road, dist = fix[order], road[order], dist[order]
        first = np.searchsorted(fix, np.arange(n))
        rank = np.arange(fix.size) - first[fix]
        keep = rank < k_max
        fix, road, dist, rank = fix[keep], road[keep], dist[keep], rank[keep]
        k_max = int(rank.max()) + 1 if rank.size else 1  # no wider than the trace needs
        roads = np.full((n, k_max), -1, dtype=np.int64)
        dists = np.full((n, k_max), np.inf)
        chain = np.zeros((n, k_max))
        roads[fix, rank] = road
        dists[fix, rank] = dist
        chain[fix, rank] = shapely.line_locate_point(self._lines[road], points[fix])
        return roads, chain, dists

    def _routes(self, roads, chain, dirs):
        """Route distance [m] from each state of fix t - 1 to each state of fix t.

        Parameters
        ----------
        roads, chain, dirs : ndarray, shape (m, S)
            The states' road (-1: none), chainage [m] and direction.

        Returns
        -------
        route : ndarray [m], shape (m - 1, S, S)
            Shortest legal route (inf: none within ``max_route``; negative: back along the road
            within the GPS noise).
        along : ndarray of bool, shape (m - 1, S, S)
            The route runs along the one road (no junction).
        u_turn : ndarray of bool, shape (m - 1, S, S)
            The route turns back on the road (on it or at a junction).
        """
        valid = roads >= 0
        r = np.where(valid, roads, 0)
        # Leave road a by the junction it heads for, enter road b by the one it comes from.
        ahead, behind = self._exits(r, chain, dirs)
        nodes = np.unique(
            np.concatenate([self._node_id[ahead[valid]], self._node_id[behind[valid]]])
        )
        local = np.zeros(self._graph.shape[0], dtype=np.int64)
        local[nodes] = np.arange(nodes.size)
        dist_nodes = self._node_distances(nodes)
        leave = np.abs(self._node_chain[ahead] - chain)[:-1, :, None]
        enter = np.abs(chain - self._node_chain[behind])[1:, None, :]
        exit_node = local[self._node_id[ahead]][:-1, :, None]
        entry_node = local[self._node_id[behind]][1:, None, :]
        ra, rb = r[:-1, :, None], r[1:, None, :]
        ca, cb = chain[:-1, :, None], chain[1:, None, :]
        da, db = dirs[:-1, :, None], dirs[1:, None, :]
        route = leave + dist_nodes[exit_node, entry_node] + enter
        same = ra == rb
        step = cb - ca
        # Along the road: forward, or back by no more than the GPS noise of the two fixes (a
        # negative route, which the transition penalises by twice the step).
        along = same & (da == db) & (da * step > -self._backward)
        turn_here = same & (da != db) & (np.abs(step) < route)
        u_turn = turn_here | (same & (da != db) & (exit_node == entry_node))
        route = np.where(along, da * step, np.where(turn_here, np.abs(step), route))
        usable = valid[:-1, :, None] & valid[1:, None, :]
        return np.where(usable, route, np.inf), along & usable, u_turn & usable

    def match(self, time, x, y, sigma=None, odometer=None) -> MatchedTrace:
        """Match one trace of GPS fixes to the network.

        Parameters
        ----------
        time : array_like [s], shape (n,)
            The fixes' times, strictly increasing.
        x, y : array_like [m], shape (n,)
            The fixes' easting and northing in the network's CRS (see
            :meth:`~roadss.network.roads.RoadNetwork.to_metric`).
        sigma : array_like [m], shape (n,), optional
            Each fix's position error per axis (e.g. ``Positions.sigma`` of
            :func:`~roadss.network.positions.fuse_positions`), in the emission and the chainage
            smoothing; ``gps_sigma`` for every fix when None.
        odometer : array_like [m], shape (n,), optional
            The distance the speed channel gives at each fix (its integral, any origin). The
            chainage along a run is then smoothed as the odometer plus a smooth correction
            (``odometer_sigma``), not as a smooth curve of time: the speed channel carries the
            distance from fix to fix far better than two fixes 3 m off each, so the chainage's
            error is nearly one offset over hundreds of metres instead of one per fix.

        Returns
        -------
        MatchedTrace
            Each fix's road, direction, chainage and offset, with the counts.
        """
        time, x, y = _check_trace(time, x, y)
        sigma = _check_sigma(sigma, time.size, self.gps_sigma)
        if odometer is not None:
            odometer = np.asarray(odometer, dtype=float)
            if odometer.shape != time.shape or not np.all(np.isfinite(odometer)):
                raise ValueError(
                    f"odometer: expected a finite distance per fix, shape {time.shape}; "
                    f"got shape {odometer.shape}"
                )
        roads, chain, dists = self._candidates(x, y)
        on = np.flatnonzero(roads[:, 0] >= 0)
        # A fix off the network ends the run it interrupts, as does a long gap in time.
        brk = np.ones(on.size, dtype=bool)
        brk[1:] = (np.diff(on) > 1) | (np.diff(time[on]) > self.max_gap)
        # Two states per candidate road: along its digitisation and against it (not one-way).
        roads = np.repeat(roads[on], 2, axis=1)
        chain = np.repeat(chain[on], 2, axis=1)
        dists = np.repeat(dists[on], 2, axis=1)
        m, n_states = roads.shape
        dirs = np.tile(np.array([1, -1], dtype=np.int8), (m, n_states // 2))
        roads = np.where((dirs < 0) & self.network.oneway[np.maximum(roads, 0)], -1, roads)
        emission = np.where(roads >= 0, -0.5 * (dists / sigma[on, None]) ** 2, -np.inf)
        straight = np.hypot(np.diff(x[on]), np.diff(y[on]))
        back = np.zeros((m, n_states), dtype=np.int64)
        scores = np.zeros((m, n_states))
        linked = np.zeros(m, dtype=bool)
        score = np.full(n_states, -np.inf)
        for lo in range(0, m, _CHUNK):
            hi = min(m, lo + _CHUNK + 1)  # fixes lo..hi-1, transitions into lo+1..hi-1
            route, _, u_turn = self._routes(roads[lo:hi], chain[lo:hi], dirs[lo:hi])
            log_t = -np.abs(route - straight[lo : hi - 1, None, None]) / self.beta
            log_t -= np.where(u_turn, self.u_turn_penalty, 0.0)
            score = _viterbi_forward(
                emission[lo:hi], log_t, brk[lo:hi], score, 0 if lo == 0 else 1,
                back[lo:hi], scores[lo:hi], linked[lo:hi],
            )  # fmt: skip
        state = _viterbi_back(back, scores, linked)[:, None]
        road = np.take_along_axis(roads, state, 1)
        chosen_chain = np.take_along_axis(chain, state, 1)
        direction = np.take_along_axis(dirs, state, 1)
        return self._assemble(
            time, x, y, sigma, on, road[:, 0], chosen_chain[:, 0], direction[:, 0], linked, odometer
        )

    def _path(self, road, chain, direction, linked):
        """Route lengths [m] between consecutive fixes, and where they leave and enter roads.

        Returns the (m - 1,) route lengths and whether each runs along one road, and the (m,)
        chainages [m] where the route to the next fix leaves the fix's road and where the
        route from the previous fix entered it (NaN along one road or at a run's ends).
        """
        m = road.size
        leave_at, enter_at = np.full(m, np.nan), np.full(m, np.nan)
        if m < 2:
            return np.zeros(0), np.zeros(0, dtype=bool), leave_at, enter_at
        route, along = np.empty(m - 1), np.empty(m - 1, dtype=bool)
        for lo in range(0, m - 1, _CHUNK):  # blocks bound the junction distance table
            hi = min(m, lo + _CHUNK + 1)
            r, a, _ = self._routes(road[lo:hi, None], chain[lo:hi, None], direction[lo:hi, None])
            route[lo : hi - 1], along[lo : hi - 1] = r[:, 0, 0], a[:, 0, 0]
        ahead, behind = self._exits(road, chain, direction)
        across = linked[1:] & ~along
        leave_at[:-1] = np.where(across, self._node_chain[ahead[:-1]], np.nan)
        enter_at[1:] = np.where(across, self._node_chain[behind[1:]], np.nan)
        return route, along, leave_at, enter_at

    def _assemble(self, time, x, y, sigma, on, road, chain, direction, linked, odometer=None):
        """The trace of the chosen states: chainage smoothed along each run, offsets, runs."""
        route, along, leave_at, enter_at = self._path(road, chain, direction, linked)
        run = np.cumsum(~linked) - 1
        step = chain[1:] - chain[:-1]
        # Distance travelled along each run: the signed chainage change along one road
        # (telescoping, so one fix's error does not accumulate), the route across junctions.
        ds = np.where(linked[1:], np.where(along, direction[1:] * step, route), 0.0)
        raw = np.concatenate([[0.0], np.cumsum(ds)])
        raw = raw - raw[np.searchsorted(run, run)]
        if odometer is None:
            smooth = _smooth_runs(time[on], raw, run, sigma[on], self.accel_sigma)
        else:  # the odometer's distance since the run's start, and a smooth correction to it
            moved = odometer[on] - odometer[on][np.searchsorted(run, run)]
            smooth = moved + _smooth_runs(
                time[on], raw - moved, run, sigma[on], self.odometer_sigma
            )
        chosen_road = road
        road, chainage, direction = _across_junctions(
            road, chain, direction, smooth - raw, self._lengths, route, leave_at, enter_at
        )
        _, _, leave_at, enter_at = self._path(road, chainage, direction, linked)
        # The offset from the fix's own projection, onto the road it ends on.
        foot = chain.copy()
        moved = road != chosen_road
        foot[moved] = shapely.line_locate_point(
            self._lines[road[moved]], shapely.points(x[on][moved], y[on][moved])
        )
        px, py, tx, ty = self._vertices.at(road, foot)
        dx, dy = x[on] - px, y[on] - py
        offset = np.where(tx * dy - ty * dx < 0, -1.0, 1.0) * np.hypot(dx, dy)
        full = _Full(time.size, on)
        return MatchedTrace(
            network=self.network,
            time=time,
            road=full(road, -1),
            direction=full(direction, 0),
            chainage=full(chainage, np.nan),
            offset=full(offset, np.nan),
            run=full(run, -1),
            travelled=full(smooth, np.nan),
            leave_chainage=full(leave_at, np.nan),
            enter_chainage=full(enter_at, np.nan),
            odometer=odometer,
        )


def _across_junctions(road, chain, direction, delta, lengths, route, leave_at, enter_at):
    """Each fix moved by its smoothing correction ``delta`` [m] along its run's route.

    A fix whose corrected position lies past the junction by which the route leaves its road
    (or before the one by which it entered) moves onto the next (previous) fix's road when the
    route goes straight from one road to the other there: the projection of a noisy fix near a
    junction often picks the wrong road. ``route`` [m] is the route length to the next fix,
    ``leave_at`` and ``enter_at`` [m] the chainages where it leaves and enters roads (NaN along
    one road). Returns the fixes' road, chainage and direction.
    """
    m = road.size
    ahead = direction * (leave_at - chain)  # to the junction the route leaves by
    behind = direction * (chain - enter_at)  # from the junction it entered by
    gap_next = np.full(m, np.inf)  # route between the two junctions (0: the same one)
    gap_next[:-1] = route - ahead[:-1] - behind[1:]
    gap_next[np.isnan(gap_next)] = np.inf
    gap_prev = np.concatenate([[np.inf], gap_next[:-1]])
    meet = 1e-3  # [m]: the route is the sum of the two pieces where they share a junction
    over = (delta > ahead) & (gap_next <= meet)
    under = (-delta > behind) & (gap_prev <= meet) & ~over
    new_road, new_dir = road.copy(), direction.copy()
    moved = chain + direction * delta
    b = np.flatnonzero(over) + 1
    new_road[over], new_dir[over] = road[b], direction[b]
    moved[over] = enter_at[b] + direction[b] * (delta[over] - ahead[over])
    a = np.flatnonzero(under) - 1
    new_road[under], new_dir[under] = road[a], direction[a]
    moved[under] = leave_at[a] - direction[a] * (-delta[under] - behind[under])
    return new_road, np.clip(moved, 0.0, lengths[new_road]), new_dir


class _Full:
    """Scatter values of the matched fixes into arrays over all fixes."""

    def __init__(self, n, on):
        self.n, self.on = n, on

    def __call__(self, values, fill):
        out = np.full(self.n, fill, dtype=np.result_type(values, np.asarray(fill)))
        out[self.on] = values
        return out


def _check_trace(time, x, y):
    """The trace as float arrays, checked."""
    arrays = []
    for name, value in (("time", time), ("x", x), ("y", y)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"{name}: expected a numeric array, got {value!r:.60}") from None
        if arr.ndim != 1:
            raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: contains NaN or infinite values")
        arrays.append(arr)
    time, x, y = arrays
    if time.size == 0:
        raise ValueError("time: the trace is empty; expected at least one GPS fix")
    if not (x.size == y.size == time.size):
        raise ValueError(
            f"x, y: expected one value per fix ({time.size}), got {x.size} and {y.size}"
        )
    if np.any(np.diff(time) <= 0):
        raise ValueError("time: expected strictly increasing fix times")
    return time, x, y


def _check_sigma(sigma, n, default):
    """Each fix's position error [m], shape (n,): ``default`` for all when ``sigma`` is None."""
    if sigma is None:
        return np.full(n, default)
    try:
        arr = np.asarray(sigma, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"sigma: expected a numeric array, got {sigma!r:.60}") from None
    if arr.shape != (n,):
        raise ValueError(f"sigma: expected one value per fix, shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr) & (arr > 0)):
        raise ValueError("sigma: expected finite values > 0 [m]")
    return arr


def _fill_within_runs(direction, run):
    """Zeros replaced by the previous non-zero value of the same run, else by the next one."""
    return _fill_forward(_fill_forward(direction, run)[::-1], run[::-1])[::-1]


def _fill_forward(values, run):
    """Zeros replaced by the previous non-zero value of the same run."""
    idx = np.where(values != 0, np.arange(values.size), 0)
    np.maximum.accumulate(idx, out=idx)
    out = values.copy()
    take = (values == 0) & (run[idx] == run)
    out[take] = values[idx[take]]
    return out


def _smooth_runs(t, s, run, sigma, accel_sigma):
    """Whittaker smoother of the distance travelled ``s`` [m] at times ``t`` [s], per run.

    ``sigma`` [m] is each fix's error (shape of ``s``).

    Minimises sum((u - s) / sigma)^2 + sum(a / accel_sigma)^2 with ``a`` the second divided
    difference of u (the acceleration) over each three consecutive fixes of a run.
    """
    m = s.size
    if m < 3:
        return s.copy()
    h = np.diff(t)
    h1, h2 = h[:-1], h[1:]
    rows = (run[:-2] == run[2:])[:, None]
    # a_j = w1 u_j - (w1 + w2) u_{j+1} + w2 u_{j+2}, divided differences over the two steps
    w1 = 2.0 / (h1 * (h1 + h2))
    w2 = 2.0 / (h2 * (h1 + h2))
    coef = np.where(rows, np.stack([w1, -(w1 + w2), w2], axis=1), 0.0) / accel_sigma
    # A = I / sigma^2 + D^T D in symmetric upper banded form (bandwidth 2)
    ab = np.zeros((3, m))
    ab[2] = 1.0 / sigma**2
    for p in range(3):
        for q in range(p, 3):
            prod = coef[:, p] * coef[:, q]
            col = np.arange(prod.size) + q
            np.add.at(ab[2 - (q - p)], col, prod)
    return solveh_banded(ab, s / sigma**2)


class _Vertices:
    """The roads' vertices as arrays: points and directions at chainages, without shapely."""

    def __init__(self, lines):
        self.xy, index = shapely.get_coordinates(lines, return_index=True)
        step = np.hypot(*np.diff(self.xy, axis=0).T)
        step[np.diff(index) != 0] = 0.0
        total = np.concatenate([[0.0], np.cumsum(step)])
        self.first = np.searchsorted(index, np.arange(lines.size))
        self.last = np.searchsorted(index, np.arange(lines.size), side="right") - 1
        self.chain = total - total[self.first[index]]  # each vertex's chainage on its road
        # one increasing key over all roads: chainage plus an offset per road
        self.base = total[self.first] + 2.0 * np.arange(lines.size) + 1.0
        self.key = self.chain + self.base[index]

    def at(self, road, chain):
        """Point (x, y) [m] at ``chain`` [m] on ``road`` and the unit tangent (tx, ty) there."""
        k = np.searchsorted(self.key, chain + self.base[road], side="right") - 1
        k = np.clip(k, self.first[road], self.last[road] - 1)
        a, b = self.xy[k], self.xy[k + 1]
        span = np.maximum(self.chain[k + 1] - self.chain[k], 1e-12)
        frac = np.clip((chain - self.chain[k]) / span, 0.0, 1.0)
        px, py = (a + frac[:, None] * (b - a)).T
        tx, ty = ((b - a) / span[:, None]).T
        return px, py, tx, ty


@jit
def _viterbi_forward(emission, log_t, brk, score, start, back, scores, linked):
    """Viterbi's forward pass over fixes ``start..``; fills ``back``, ``scores``, ``linked``.

    ``log_t[t - 1]`` links fix t - 1 to fix t. A fix starts a new run where ``brk`` says so or
    where no state of it can be reached from the previous fix. Returns the last fix's scores.
    """
    m, k_max = emission.shape
    if start == 0:
        score = emission[0].copy()
        scores[0] = score
        linked[0] = False
        start = 1
    for t in range(start, m):
        new = np.full(k_max, -np.inf)
        reached = False
        if not brk[t]:
            for k in range(k_max):
                best, arg = -np.inf, 0
                for j in range(k_max):
                    v = score[j] + log_t[t - 1, j, k]
                    if v > best:
                        best, arg = v, j
                back[t, k] = arg
                new[k] = best + emission[t, k]
                if new[k] > -np.inf:
                    reached = True
        linked[t] = reached
        score = new if reached else emission[t].copy()
        scores[t] = score
    return score


@jit
def _viterbi_back(back, scores, linked):
    """The most likely state of every fix, backtracked from the best end of each run."""
    m = scores.shape[0]
    state = np.zeros(m, dtype=np.int64)
    for t in range(m - 1, -1, -1):
        if t == m - 1 or not linked[t + 1]:
            state[t] = np.argmax(scores[t])
        else:
            state[t] = back[t + 1, state[t + 1]]
    return state
