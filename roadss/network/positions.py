"""A drive's position at the sensors' rate: the GPS fixes fused with the speed channel.

The state is the position (x, y) [m] in a metric CRS, the heading psi [rad], the path's curvature
kappa [1/m] and the speed scale c (the true distance over the speed channel's), and the speed
channel is the input: over a step in which the speed channel covers du metres, the car moves
c·du along the heading, the heading turns by kappa·c·du, and the curvature walks at random with
the distance (a road is made of lines, arcs and clothoids: piecewise-linear curvature). The GPS
fixes measure (x, y). An iterated extended Kalman filter and Rauch-Tung-Striebel smoother (a
Gauss-Newton solution of the whole drive, Bell 1994, with a line search on its cost, Sarkka and
Svensson 2020) gives every state and its covariance.

Why this state, and not the constant-velocity (x, y, vx, vy) model or distance along a path:
the speed channel measures the speed's magnitude at 100-500 Hz far better than GPS, but nothing
of its direction. Taken as the input, its integral carries the along-track position between fixes
exactly, the GPS fixes stay a linear measurement, and the speed-scale error is a state of its own,
estimated with its uncertainty by the same smoother (in a constant-velocity model the speed is a
nonlinear measurement, the velocity's norm, and the scale has no place; along a path, the path
must be known before the positions are). Only the heading enters nonlinearly (cos, sin), which
the iterations resolve, starting from the fixes averaged in fives.

The smoother runs on nodes every :data:`NODE_STEP` seconds of the sensors' time (a fix between two
nodes is measured from the earlier node through the speed channel's distance to the fix); between
nodes the path is the cubic Hermite curve with the nodes' headings, placed by that distance. The
curvature noise is chosen by the fixes' likelihood unless given. Positions carry the covariance
the model implies: GPS errors are taken as white, while a real receiver's errors are correlated
over tens of seconds, so on real data the along-track sigma is a lower bound (:doc:`/network`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pyproj
from scipy import ndimage

from roadss.core.validation import check_positive
from roadss.io.gps import GpsTrack
from roadss.network.roads import RoadNetwork, utm_crs

__all__ = ["NODE_STEP", "CURVATURE_NOISES", "Positions", "fuse_positions"]

#: Spacing of the smoother's nodes [s].
NODE_STEP = 0.5
#: The curvature noises [1/m^3] that ``curvature_noise="auto"`` chooses from.
CURVATURE_NOISES = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4)
_MAX_ITERATIONS = 20
_MAX_HALVINGS = 6
_EYE2 = np.eye(2)
# added to every step's process noise: 1 cm of position, 1e-4 rad of heading, 1e-6 of
# curvature and scale per step, negligible beside the model's own but keeping it invertible
# for the cost of the line search (a car at rest adds no heading or curvature noise)
_FLOOR = np.diag([1e-4, 1e-4, 1e-8, 1e-12, 1e-12])
_TOLERANCE = 1e-3  # [m]: largest change of a node's position that ends the iterations


@dataclass(frozen=True, eq=False)
class Positions:
    """A drive's smoothed positions at the sensors' rate (:func:`fuse_positions`).

    Attributes
    ----------
    time : ndarray [s], shape (n,)
        The sensors' time.
    x, y : ndarray [m], shape (n,)
        Easting and northing in ``crs``.
    sigma : ndarray [m], shape (n,)
        Standard deviation of the position per axis (the root mean square of ``sigma_along``
        and ``sigma_across``), the 1-sigma error a map matcher takes.
    sigma_along, sigma_across : ndarray [m], shape (n,)
        Standard deviation along and across the heading.
    heading : ndarray [rad], shape (n,)
        Direction of travel, counter-clockwise from the x (east) axis, in (-pi, pi].
    distance : ndarray [m], shape (n,)
        Distance travelled from the first sample: the speed channel's distance times
        ``speed_scale``.
    crs : pyproj.CRS
        The metric CRS of ``x``, ``y``.
    speed_scale : float
        GPS distance over the speed channel's distance (1 for a true speed channel).
    speed_scale_sigma : float
        Standard deviation of ``speed_scale``.
    gps_residual_rms : float
        Root mean square per axis [m] of the fixes about the smoothed positions: close to the
        GPS error given when that error is right.
    speed_source : str
        ``"speed"`` (the speed channel) or ``"gps_speed"`` (the GPS speed, interpolated).
    curvature_noise : float
        The curvature's random-walk rate [1/m^3] used (given, or chosen by likelihood).
    """

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    sigma: np.ndarray
    sigma_along: np.ndarray
    sigma_across: np.ndarray
    heading: np.ndarray
    distance: np.ndarray
    crs: pyproj.CRS
    speed_scale: float
    speed_scale_sigma: float
    gps_residual_rms: float
    speed_source: str
    curvature_noise: float


def fuse_positions(
    track: GpsTrack,
    time,
    speed=None,
    network: RoadNetwork = None,
    crs=None,
    gps_sigma=3.0,
    speed_noise: float = 0.05,
    curvature_noise="auto",
    heading_noise: float = 1e-6,
) -> Positions:
    """Fuse GPS fixes with the speed into one position per sensor sample, with its uncertainty.

    See the module docstring for the model.

    Parameters
    ----------
    track : GpsTrack
        The fixes (:func:`~roadss.io.gps.read_gps`); those outside ``time`` are not used.
    time : array_like [s], shape (n,)
        The sensors' time, strictly increasing, on the GPS clock.
    speed : array_like [m/s], shape (n,), optional
        The speed channel (>= 0). Default: the track's ``gps_speed`` interpolated to ``time``.
    network : RoadNetwork, optional
        Project the fixes with :meth:`~roadss.network.roads.RoadNetwork.to_metric` (into the
        network's CRS).
    crs : anything pyproj.CRS accepts, optional
        A metric CRS to project to when there is no ``network``; default the UTM zone of the
        fixes (:func:`~roadss.network.roads.utm_crs`).
    gps_sigma : float or array_like [m], shape (n_fixes,)
        Standard deviation of a fix per axis (e.g. a receiver's error times ``track.hdop``).
    speed_noise : float [m/s]
        Standard deviation of the speed channel's error averaged over one second (white).
    curvature_noise : float [1/m^3] or "auto"
        Rate of the curvature's random walk: its variance grows by this much per metre. With
        ``"auto"``, the value of :data:`CURVATURE_NOISES` under which the fixes are most likely
        (the innovations' likelihood, among the values whose iterations converge; searched
        upwards until the likelihood falls): small on rural roads and highways (1e-7:
        curvature changes of 0.003 1/m per 100 m, a 300 m radius), large in towns (1e-6 and
        more: junction turns).
    heading_noise : float [rad^2/m]
        Rate of the heading's own random walk (lane changes, slip) per metre.

    Returns
    -------
    Positions
        The positions, their standard deviations, the distance and the speed scale.
    """
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or time.size < 2 or not np.all(np.isfinite(time)):
        raise ValueError("time: expected at least 2 finite times [s], shape (n,)")
    if np.any(np.diff(time) <= 0):
        raise ValueError("time: must be strictly increasing")
    if not isinstance(track, GpsTrack):
        raise TypeError(f"track: expected a GpsTrack, got {type(track).__name__}")
    if speed is None:
        if track.gps_speed is None:
            raise ValueError(
                "speed: no speed channel and the GPS track has no gps_speed; give one of them"
            )
        speed, source = np.interp(time, track.time, track.gps_speed), "gps_speed"
    else:
        speed, source = np.asarray(speed, dtype=float), "speed"
        if speed.shape != time.shape:
            raise ValueError(
                f"speed: expected shape {time.shape} (one per time), got {speed.shape}"
            )
        if not np.all(np.isfinite(speed)) or np.any(speed < 0):
            raise ValueError("speed: expected finite values >= 0 [m/s]")
    if isinstance(curvature_noise, str):
        if curvature_noise != "auto":
            raise ValueError(
                f"curvature_noise: expected a rate > 0 or 'auto', got {curvature_noise!r}"
            )
    else:
        curvature_noise = check_positive("curvature_noise", curvature_noise)
    noise = {
        "speed_noise": check_positive("speed_noise", speed_noise),
        "heading_noise": check_positive("heading_noise", heading_noise),
    }
    inside = (track.time >= time[0]) & (track.time <= time[-1])
    sigma_fix = np.broadcast_to(np.asarray(gps_sigma, dtype=float), track.time.shape)
    if not np.all(np.isfinite(sigma_fix)) or np.any(sigma_fix <= 0):
        raise ValueError("gps_sigma: expected values > 0 [m]")
    if inside.sum() < 2:
        raise ValueError(
            f"track: {int(inside.sum())} fix(es) between {time[0]:g} s and {time[-1]:g} s; at "
            "least 2 are needed"
        )
    if network is not None and crs is not None:
        raise ValueError("crs: give a network or a crs, not both (the network's crs is used)")
    if network is not None:
        target = network.crs
        fx, fy = network.to_metric(track.longitude[inside], track.latitude[inside])
    else:
        target = (
            utm_crs(track.longitude, track.latitude)
            if crs is None
            else pyproj.CRS.from_user_input(crs)
        )
        if not target.is_projected:
            raise ValueError(f"crs: expected a projected (metric) CRS, got {target.name!r}")
        to_crs = pyproj.Transformer.from_crs("EPSG:4326", target, always_xy=True)
        fx, fy = (
            np.asarray(v) for v in to_crs.transform(track.longitude[inside], track.latitude[inside])
        )
    fixes = np.column_stack([fx, fy])
    # the speed channel's distance (trapezoids), at the samples and at the fixes
    u = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(time))))
    step = max(1, int(round(NODE_STEP / np.median(np.diff(time)))))
    nodes = np.arange(0, time.size, step)
    if nodes[-1] != time.size - 1:
        nodes = np.append(nodes, time.size - 1)
    t_fix = track.time[inside]
    node_of_fix = np.clip(np.searchsorted(time[nodes], t_fix, side="right") - 1, 0, nodes.size - 1)
    du_fix = np.interp(t_fix, time, u) - u[nodes[node_of_fix]]
    candidates = CURVATURE_NOISES if isinstance(curvature_noise, str) else (curvature_noise,)
    start = _nominal(fixes, du_fix + u[nodes[node_of_fix]], u[nodes])
    # a broad prior: the first fix's region and heading, a straight road, a scale of 1 +- 10 %
    prior = start[0] * [1, 1, 1, 0, 0] + [0, 0, 0, 0, 1], np.diag([50.0, 50.0, 0.5, 0.02, 0.1]) ** 2
    best = None
    for value in candidates:
        run = _smooth(
            fixes,
            sigma_fix[inside],
            node_of_fix,
            du_fix,
            u[nodes],
            time[nodes],
            {**noise, "curvature_noise": value},
            prior,
            start,
        )
        if best is None or (run[3], run[2]) > (best[0][3], best[0][2]):  # converged first
            best = run, value
        elif run[3] and best[0][3]:
            break  # past the likelihood's peak
        start = best[0][0]  # the next value starts from the likeliest solution so far
    (smoothed, covariance, _, converged), chosen = best
    if not converged:
        warnings.warn(
            f"fuse_positions: the smoother's iterations did not converge in {_MAX_ITERATIONS} "
            "steps; the positions may be poor (check the fixes and gps_sigma)",
            RuntimeWarning,
            stacklevel=2,
        )
    predicted = _advance(smoothed[node_of_fix], du_fix)[0][:, :2]
    residual = fixes - predicted
    at = _at_samples(smoothed, covariance, nodes, u, time)
    scale = float(smoothed[0, 4])
    return Positions(
        time=time.copy(),
        x=at["x"],
        y=at["y"],
        sigma=np.sqrt(0.5 * (at["sigma_along"] ** 2 + at["sigma_across"] ** 2)),
        sigma_along=at["sigma_along"],
        sigma_across=at["sigma_across"],
        heading=at["heading"],
        distance=scale * u,
        crs=target,
        speed_scale=scale,
        speed_scale_sigma=float(np.sqrt(covariance[0, 4, 4])),
        gps_residual_rms=float(np.sqrt(np.mean(residual**2))),
        speed_source=source,
        curvature_noise=chosen,
    )


def _at_samples(smoothed, covariance, nodes, u, time) -> dict:
    """Positions, heading and sigmas at every sample from the nodes': the path between two nodes
    is the cubic Hermite curve with the nodes' headings, the variances are interpolated."""
    k = np.clip(np.searchsorted(nodes, np.arange(time.size), side="right") - 1, 0, nodes.size - 2)
    span = u[nodes[k + 1]] - u[nodes[k]]
    by_time = (time - time[nodes[k]]) / (time[nodes[k + 1]] - time[nodes[k]])
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(span > 0, (u - u[nodes[k]]) / span, by_time)
    psi = smoothed[:, 2]
    along = np.column_stack([np.cos(psi), np.sin(psi)])
    across = np.column_stack([-np.sin(psi), np.cos(psi)])
    pxy = covariance[:, :2, :2]
    var_along = np.einsum("ki,kij,kj->k", along, pxy, along)
    var_across = np.einsum("ki,kij,kj->k", across, pxy, across)
    length = (smoothed[k, 4] * span)[:, None]  # the arc between the nodes [m]
    h00, h10 = 2 * w**3 - 3 * w**2 + 1, w**3 - 2 * w**2 + w
    h01, h11 = -2 * w**3 + 3 * w**2, w**3 - w**2
    xy = (
        h00[:, None] * smoothed[k, :2]
        + h10[:, None] * length * along[k]
        + h01[:, None] * smoothed[k + 1, :2]
        + h11[:, None] * length * along[k + 1]
    )

    def between(values):
        return (1 - w) * values[k] + w * values[k + 1]

    return {
        "x": xy[:, 0],
        "y": xy[:, 1],
        "heading": np.angle(np.exp(1j * between(psi))),
        "sigma_along": np.sqrt(between(var_along)),
        "sigma_across": np.sqrt(between(var_across)),
    }


def _advance(states, du):
    """The states (..., 5) after the speed channel covers ``du`` [m] (...), and the Jacobians
    (..., 5, 5)."""
    x, y, psi, kappa, c = np.moveaxis(states, -1, 0)
    s = c * du
    a = psi + 0.5 * kappa * s
    cos_a, sin_a = np.cos(a), np.sin(a)
    out = np.stack([x + s * cos_a, y + s * sin_a, psi + kappa * s, kappa, c], axis=-1)
    jac = np.broadcast_to(np.eye(5), states.shape + (5,)).copy()
    jac[..., 0, 2], jac[..., 1, 2] = -s * sin_a, s * cos_a
    jac[..., 0, 3], jac[..., 1, 3] = -s * sin_a * 0.5 * s, s * cos_a * 0.5 * s
    jac[..., 0, 4] = du * cos_a - s * sin_a * 0.5 * kappa * du
    jac[..., 1, 4] = du * sin_a + s * cos_a * 0.5 * kappa * du
    jac[..., 2, 3], jac[..., 2, 4] = s, kappa * du
    return out, jac


def _process_noise(states, du, dt, noise) -> np.ndarray:
    """Covariances (..., 5, 5) the model adds over node steps of ``du`` [m] and ``dt`` [s]."""
    ds = np.abs(states[..., 4] * du)
    q = np.zeros(states.shape + (5,))
    cos, sin = np.cos(states[..., 2]), np.sin(states[..., 2])
    var = noise["speed_noise"] ** 2 * dt  # [m^2/s^2 * s * s]
    q[..., 0, 0], q[..., 1, 1] = var * cos * cos, var * sin * sin
    q[..., 0, 1] = q[..., 1, 0] = var * cos * sin
    qk = noise["curvature_noise"]
    q[..., 2, 2] = qk * ds**3 / 3 + noise["heading_noise"] * ds
    q[..., 2, 3] = q[..., 3, 2] = qk * ds**2 / 2
    q[..., 3, 3] = qk * ds
    return q + _FLOOR


def _nominal(fixes, u_fix, u_nodes):
    """A first trajectory (n_nodes, 5) to linearise about: the fixes averaged in fives, placed by
    the speed channel's distance; their heading; no curvature; the ratio of lengths as scale."""
    path = ndimage.uniform_filter1d(fixes, 5, axis=0, mode="nearest")
    ahead = np.clip(np.arange(len(path)) + 2, 0, len(path) - 1)
    behind = np.clip(np.arange(len(path)) - 2, 0, len(path) - 1)
    chord = path[ahead] - path[behind]
    moving = np.hypot(*chord.T) > 1.0  # [m]: a heading only where the car moved
    psi = np.arctan2(chord[:, 1], chord[:, 0])
    if moving.any():
        psi = np.interp(u_fix, u_fix[moving], np.unwrap(psi[moving]))
    else:
        psi = np.zeros(len(path))
    length = np.sum(np.hypot(*np.diff(path, axis=0).T))
    span = u_fix[-1] - u_fix[0]
    scale = length / span if span > 1.0 and length > 0 else 1.0
    nominal = np.zeros((u_nodes.size, 5))
    nominal[:, 0] = np.interp(u_nodes, u_fix, path[:, 0])
    nominal[:, 1] = np.interp(u_nodes, u_fix, path[:, 1])
    nominal[:, 2] = np.interp(u_nodes, u_fix, psi)
    nominal[:, 4] = scale
    return nominal


def _smooth(fixes, sigma, node_of_fix, du_fix, u_nodes, t_nodes, noise, prior, start):
    """The iterated extended RTS smoother with a line search (Gauss-Newton on the whole drive's
    cost, halving a step that does not lower it): states (K, 5), covariances (K, 5, 5), the
    log-likelihood of the fixes (the last forward pass's innovations), and whether it
    converged."""
    du_nodes, dt_nodes = np.diff(u_nodes), np.diff(t_nodes)
    order = np.argsort(node_of_fix, kind="stable")
    first = np.searchsorted(node_of_fix[order], np.arange(u_nodes.size + 1))
    steps = (du_nodes, dt_nodes, noise)
    measured = (fixes, sigma, node_of_fix, du_fix, order, first)

    def cost(states):
        r0 = states[0] - prior[0]
        r = states[1:] - _advance(states[:-1], du_nodes)[0]
        q = _process_noise(states[:-1], *steps)
        e = (fixes - _advance(states[node_of_fix], du_fix)[0][:, :2]) / sigma[:, None]
        return 0.5 * (
            r0 @ np.linalg.solve(prior[1], r0)
            + np.sum(r * np.linalg.solve(q, r[..., None])[..., 0])
            + np.sum(e**2)
        )

    nominal, current = start, cost(start)
    for _ in range(_MAX_ITERATIONS):
        ms, ps, loglik = _linear_smoother(nominal, prior, steps, measured)
        if np.max(np.abs(ms[:, :2] - nominal[:, :2])) < _TOLERANCE:
            return ms, ps, loglik, True
        for halving in range(_MAX_HALVINGS + 1):
            trial = nominal + 0.5**halving * (ms - nominal)
            value = cost(trial)
            if value <= current:
                break
        else:
            return nominal, ps, loglik, False  # no step lowers the cost
        nominal, current = trial, value
    return nominal, ps, loglik, False


def _linear_smoother(nominal, prior, steps, measured):
    """One Kalman filter and RTS smoother of the model linearised about ``nominal`` (K, 5)."""
    du_nodes, dt_nodes, noise = steps
    fixes, sigma, node_of_fix, du_fix, order, first = measured
    n_nodes = nominal.shape[0]
    f_value, f_jac = _advance(nominal[:-1], du_nodes)
    q = _process_noise(nominal[:-1], du_nodes, dt_nodes, noise)
    h_value, h_jac = _advance(nominal[node_of_fix], du_fix)
    h_value, h_jac = h_value[:, :2], h_jac[:, :2]
    loglik = 0.0
    mf, pf = np.empty((n_nodes, 5)), np.empty((n_nodes, 5, 5))
    mp, pp = np.empty((n_nodes, 5)), np.empty((n_nodes, 5, 5))
    m, p = prior[0].copy(), prior[1].copy()
    for k in range(n_nodes):
        mp[k], pp[k] = m, p
        for i in order[first[k] : first[k + 1]]:
            h = h_jac[i]
            innovation = fixes[i] - h_value[i] - h @ (m - nominal[k])
            s = h @ p @ h.T + sigma[i] ** 2 * _EYE2
            gain = np.linalg.solve(s, h @ p).T
            loglik -= 0.5 * (
                np.linalg.slogdet(s)[1]
                + innovation @ np.linalg.solve(s, innovation)
                + 2 * np.log(2 * np.pi)
            )
            m = m + gain @ innovation
            p = p - gain @ s @ gain.T
        mf[k], pf[k] = m, 0.5 * (p + p.T)
        if k < n_nodes - 1:
            m = f_value[k] + f_jac[k] @ (m - nominal[k])
            p = f_jac[k] @ pf[k] @ f_jac[k].T + q[k]
    ms, ps = mf.copy(), pf.copy()
    for k in range(n_nodes - 2, -1, -1):
        gain = np.linalg.solve(pp[k + 1], f_jac[k] @ pf[k]).T
        ms[k] = mf[k] + gain @ (ms[k + 1] - mp[k + 1])
        ps[k] = pf[k] + gain @ (ps[k + 1] - pp[k + 1]) @ gain.T
    return ms, ps, loglik
