"""Positions from GPS and the speed channel, on simulated drives with a known truth.

The drive: a curved road (straights and arcs of 400, 300 and 1000 m radius, about 6 km), a speed of
20 +- 3 m/s, GPS fixes at 1 Hz with 3 m white noise per axis, and a speed channel at 100-500 Hz
that reads 1.5 % low (true distance / speed-channel distance = 1.015) with white noise.

Where the thresholds come from:

- The smoother's own along-track sigma is checked over six seeds: with the sigma right, the
  error over sigma has a mean square of 1. The along-track error of one drive is made of a few
  slow components (its offset, the scale, a slow wander), some 3-5 independent values, so over
  six drives the mean square is a chi-square of about 24 degrees of freedom over 24: standard
  deviation 0.29, that of the rms 0.145, and 0.55-1.45 is 3 standard deviations. Beyond 3 sigma
  lie 0.27 % of a Gaussian's samples; 2 % allows for the few components (a regression guard:
  0-1 % measured).
- A lower bound in closed form: were the path known exactly, along-track position and scale would
  be a straight-line fit to N fixes (offset and slope), whose error has an rms of
  sigma_gps sqrt(2 / N) over the drive and whose slope (the scale) has a standard deviation of
  sigma_gps sqrt(12 / N) / D (D the length driven). The smoother, which must find the path too,
  cannot state less.
"""

import numpy as np
import pyproj
import pytest
import shapely

from roadss.io.gps import GpsTrack
from roadss.network.positions import fuse_positions
from roadss.network.roads import RoadNetwork

SCALE = 1.015  # true distance / speed-channel distance
GPS_SIGMA = 3.0  # [m] per axis
SPEED_NOISE = 0.2  # [m/s] per sample of the speed channel
DURATION = 300.0  # [s]
CRS = pyproj.CRS.from_epsg(32633)


def _drive(seed, fs, duration=DURATION, gap=None):
    """The truth at the sensor rate, the GPS track (in degrees) and the speed channel."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / fs)
    v = 20.0 + 3.0 * np.sin(2 * np.pi * t / 60.0 + seed)
    s = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / fs)))
    grid = np.linspace(0.0, s[-1] + 10.0, 200001)
    kappa = np.select(
        [grid < 500, grid < 1500, grid < 2500, grid < 3500, grid < 4500],
        [0.0, 1 / 400, 0.0, -1 / 300, 1 / 1000],
        0.0,
    )
    step = grid[1] - grid[0]
    psi = 0.3 + seed + np.concatenate(([0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * step)))
    xg = 500000.0 + np.concatenate(([0.0], np.cumsum(np.cos(psi[:-1]) * step)))
    yg = 5800000.0 + np.concatenate(([0.0], np.cumsum(np.sin(psi[:-1]) * step)))
    t_fix = np.arange(0.37, duration - 1.0, 1.0)  # not on the sensors' samples
    if gap is not None:
        t_fix = t_fix[(t_fix < gap[0]) | (t_fix > gap[1])]
    s_fix = np.interp(t_fix, t, s)
    fx = np.interp(s_fix, grid, xg) + GPS_SIGMA * rng.standard_normal(t_fix.size)
    fy = np.interp(s_fix, grid, yg) + GPS_SIGMA * rng.standard_normal(t_fix.size)
    lon, lat = pyproj.Transformer.from_crs(CRS, "EPSG:4326", always_xy=True).transform(fx, fy)
    gps_speed = np.interp(t_fix, t, v) + 0.1 * rng.standard_normal(t_fix.size)
    track = GpsTrack(t_fix, np.asarray(lat), np.asarray(lon), gps_speed=gps_speed)
    speed = v / SCALE + SPEED_NOISE * rng.standard_normal(t.size)
    truth = {
        "x": np.interp(s, grid, xg),
        "y": np.interp(s, grid, yg),
        "heading": np.interp(s, grid, psi),
        "distance": s,
    }
    return track, t, speed, truth


def _errors(positions, truth):
    ex, ey = positions.x - truth["x"], positions.y - truth["y"]
    h = truth["heading"]
    return ex * np.cos(h) + ey * np.sin(h), -ex * np.sin(h) + ey * np.cos(h)


@pytest.fixture(scope="module")
def runs():
    out = []
    for seed, fs in enumerate([100.0, 200.0, 500.0, 100.0, 250.0, 200.0]):
        track, t, speed, truth = _drive(seed, fs)
        p = fuse_positions(track, t, speed, crs=CRS, speed_noise=SPEED_NOISE / np.sqrt(fs))
        out.append((track, t, speed, truth, p))
    return out


def test_along_track_sigma_covers_the_error(runs):
    along = np.concatenate([_errors(p, truth)[0] for *_, truth, p in runs])
    sigma = np.concatenate([p.sigma_along for *_, p in runs])
    assert 0.55 < np.sqrt(np.mean((along / sigma) ** 2)) < 1.45
    assert np.mean(np.abs(along) > 3 * sigma) < 0.02


def test_along_track_error_well_under_the_gps_noise(runs):
    for track, _, _, truth, p in runs:
        along, across = _errors(p, truth)
        bound = GPS_SIGMA * np.sqrt(2.0 / track.time.size)  # the known-path fit (docstring)
        stated = np.sqrt(np.mean(p.sigma_along**2))
        assert stated >= bound
        # regression guard: the stated sigma is 1.6-1.8 times the known-path bound (0.39-0.44 m)
        assert stated < 2.5 * bound
        assert np.sqrt(np.mean(along**2)) < 0.2 * GPS_SIGMA
        assert np.sqrt(np.mean(across**2)) < GPS_SIGMA
        assert p.crs == CRS and p.speed_source == "speed"


def test_speed_scale_within_its_uncertainty(runs):
    for track, t, _, truth, p in runs:
        assert abs(p.speed_scale - SCALE) < 3 * p.speed_scale_sigma
        length = truth["distance"][-1]
        assert p.speed_scale_sigma >= GPS_SIGMA * np.sqrt(12.0 / track.time.size) / length
        # the distance is the speed channel's times the scale: its error is the scale's error
        # times the distance plus the speed noise's integral (sd SPEED_NOISE sqrt(t / fs))
        fs = 1.0 / (t[1] - t[0])
        u = p.distance / p.speed_scale
        sd = np.hypot(p.speed_scale_sigma * u, SPEED_NOISE * np.sqrt(t / fs))
        assert np.all(np.abs(p.distance - truth["distance"]) <= 3 * sd + 1e-9)


def _junction(seed, fs=100.0, duration=120.0, radius=15.0):
    """A town drive: 14 m/s, slowing to 8 m/s for a 90-degree turn of 15 m radius at 50 s."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / fs)
    v = 11.0 + 3.0 * np.tanh((np.abs(t - 50.0) - 10.0) / 2.0)
    s = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / fs)))
    start = np.interp(50.0, t, s) - radius * np.pi / 4
    grid = np.linspace(0.0, s[-1] + 10.0, 100001)
    kappa = np.where((grid > start) & (grid < start + radius * np.pi / 2), 1 / radius, 0.0)
    step = grid[1] - grid[0]
    psi = np.concatenate(([0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * step)))
    xg = 500000.0 + np.concatenate(([0.0], np.cumsum(np.cos(psi[:-1]) * step)))
    yg = 5800000.0 + np.concatenate(([0.0], np.cumsum(np.sin(psi[:-1]) * step)))
    t_fix = np.arange(0.37, duration - 1.0, 1.0)
    s_fix = np.interp(t_fix, t, s)
    fx = np.interp(s_fix, grid, xg) + GPS_SIGMA * rng.standard_normal(t_fix.size)
    fy = np.interp(s_fix, grid, yg) + GPS_SIGMA * rng.standard_normal(t_fix.size)
    lon, lat = pyproj.Transformer.from_crs(CRS, "EPSG:4326", always_xy=True).transform(fx, fy)
    track = GpsTrack(t_fix, np.asarray(lat), np.asarray(lon))
    speed = v / SCALE + SPEED_NOISE * rng.standard_normal(t.size)
    truth = {"x": np.interp(s, grid, xg), "y": np.interp(s, grid, yg)}
    truth["heading"] = np.interp(s, grid, psi)
    return track, t, speed, truth


@pytest.mark.parametrize("seed", [0, 1])
def test_the_likelihood_tells_a_junction_from_a_rural_road(runs, seed):
    track, t, speed, truth = _junction(seed)
    p = fuse_positions(track, t, speed, crs=CRS, speed_noise=SPEED_NOISE / 10.0)
    rural = max(run[-1].curvature_noise for run in runs)
    assert p.curvature_noise > rural  # a turn of 15 m radius needs the larger curvature noise
    along, _ = _errors(p, truth)
    # regression guard: 0.36-0.90 m measured on four seeds (the Gaussian curvature walk cannot
    # turn as sharply as the junction: the cross-track error reaches 5-6 sigma there)
    assert np.sqrt(np.mean(along**2)) < 0.4 * GPS_SIGMA


def test_gps_speed_when_there_is_no_speed_channel():
    track, t, _, truth = _drive(7, 100.0)
    p = fuse_positions(track, t, crs=CRS, speed_noise=0.1, curvature_noise=1e-7)
    assert p.speed_source == "gps_speed"
    assert abs(p.speed_scale - 1.0) < 3 * p.speed_scale_sigma  # GPS speed has no scale error
    along, _ = _errors(p, truth)
    # one drive: its rms over the stated sigma is at most sqrt(chi-square(4) / 4) = 2.15 at 99.9 %
    # (the few slow components of the docstring); the GPS speed's noise makes sigma 0.47 m
    stated = np.sqrt(np.mean(p.sigma_along**2))
    assert np.sqrt(np.mean(along**2)) < 2.15 * stated
    assert stated < 0.2 * GPS_SIGMA


def test_a_gps_drop_out_is_bridged_by_the_speed():
    track, t, speed, truth = _drive(3, 100.0, gap=(120.0, 160.0))
    p = fuse_positions(
        track, t, speed, crs=CRS, speed_noise=SPEED_NOISE / 10.0, curvature_noise=1e-7
    )
    gap = (t > 125) & (t < 155)
    assert p.sigma_across[gap].max() > 2 * np.median(p.sigma_across)  # the heading drifts
    along, across = _errors(p, truth)
    assert np.all(np.abs(along[gap]) < 3 * p.sigma_along[gap])
    assert np.all(np.abs(across[gap]) < 3 * p.sigma_across[gap])


def test_the_network_sets_the_crs():
    track, t, speed, _ = _drive(0, 100.0, duration=60.0)
    line = shapely.LineString([(500000.0, 5800000.0), (501000.0, 5800000.0)])
    network = RoadNetwork(("r",), (line,), np.array([False]), (None,), CRS)
    a = fuse_positions(track, t, speed, network=network, curvature_noise=1e-7)
    b = fuse_positions(track, t, speed, crs="EPSG:32633", curvature_noise=1e-7)
    assert a.crs == CRS
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-6)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"speed": None, "no_gps_speed": True}, "speed: no speed channel and the GPS track has no"),
        ({"speed": np.ones(5)}, r"speed: expected shape \(6000,\)"),
        ({"crs": "EPSG:4326"}, "crs: expected a projected"),
        ({"time_shift": 1e4}, r"track: 0 fix\(es\) between"),
        ({"gps_sigma": -1.0}, "gps_sigma: expected values > 0"),
        ({"network": True}, "crs: give a network or a crs, not both"),
        ({"curvature_noise": "high"}, "curvature_noise: expected a rate > 0 or 'auto'"),
    ],
)
def test_bad_input(change, match):
    track, t, speed, _ = _drive(0, 100.0, duration=60.0)
    kwargs = {"crs": change.get("crs", CRS)}
    for name in ("gps_sigma", "curvature_noise"):
        if name in change:
            kwargs[name] = change[name]
    if "network" in change:
        line = shapely.LineString([(500000.0, 5800000.0), (501000.0, 5800000.0)])
        kwargs["network"] = RoadNetwork(("r",), (line,), np.array([False]), (None,), CRS)
    if change.get("no_gps_speed"):
        track = GpsTrack(track.time, track.latitude, track.longitude)
    speed = change.get("speed", speed)
    with pytest.raises(ValueError, match=match):
        fuse_positions(track, t + change.get("time_shift", 0.0), speed, **kwargs)
