"""The simulated fleet: same seed same bytes, the truth recomputed, drives against their routes."""

from __future__ import annotations

import hashlib

import numpy as np
import pandas as pd
import pyproj
import pytest
import shapely
from scipy import signal
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from roadss.io.gps import read_gps
from roadss.io.sensors import read_sensor_csv
from roadss.network.fleet import simulate_fleet, synthetic_network
from roadss.network.referencing import point_at
from roadss.network.roads import RoadNetwork, read_network
from roadss.road import iri
from roadss.road.files import read_profile
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle import full_car
from roadss.vehicle.characteristics import Bilinear, Linear
from roadss.vehicle.files import read_vehicle

TINY = dict(km=2.0, n_vehicles=2, n_drives=4, n_periods=2, route_km=(0.5, 1.0))
# every section deteriorates, every drive has a tunnel, no sensor noise, the sensors at the
# simulation's own rate (2000 Hz): the drives can be simulated again exactly
EXACT = dict(
    TINY,
    fs=2000.0,
    snr_db=None,
    deterioration=1.0,
    tunnel_fraction=1.0,
    gps_cells="empty",
    gps_rate=2.0,
    bilinear_fraction=0.5,
    route_km=(0.6, 0.9),
)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    return simulate_fleet(tmp_path_factory.mktemp("fleet"), random_state=11, **TINY)


@pytest.fixture(scope="module")
def exact(tmp_path_factory):
    return simulate_fleet(tmp_path_factory.mktemp("exact"), random_state=12, **EXACT)


def _digests(folder):
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_same_seed_same_bytes(fleet, tmp_path):
    again = simulate_fleet(tmp_path / "again", random_state=11, **TINY)
    first, second = _digests(fleet.folder), _digests(again.folder)
    assert first == second
    assert any(k.endswith(".gpkg") for k in first)  # the GeoPackages too (fixed timestamps)
    other = simulate_fleet(tmp_path / "other", random_state=13, **dict(TINY, n_drives=1))
    assert _digests(other.folder)["drives/drive_000.csv"] != first["drives/drive_000.csv"]


def test_synthetic_network():
    for seed in (1, 2):
        network = synthetic_network(5.0, seed)
        # the coordinates are scaled to the asked length: exact up to rounding
        assert network.lengths.sum() == pytest.approx(5000.0, rel=1e-9)
        assert network.crs.to_epsg() == 32631  # longitude 4.9 lies in UTM zone 31 (0-6 E)
        assert network.oneway.any() and not network.oneway.all()
        ends = np.array([[line.coords[0], line.coords[-1]] for line in network.lines])
        _, node = np.unique(np.round(ends.reshape(-1, 2), 3), axis=0, return_inverse=True)
        node = node.ravel()
        start, end = node[0::2], node[1::2]
        two = ~network.oneway
        frm = np.concatenate([start, end[two]])
        to = np.concatenate([end, start[two]])
        graph = coo_matrix((np.ones(frm.size), (frm, to)), shape=(node.max() + 1,) * 2)
        # every junction reachable from every other along the one-way roads' directions
        assert connected_components(graph, directed=True, connection="strong")[0] == 1


def test_network_file_reads_back(fleet):
    network = read_network(
        fleet.folder / "network.gpkg", oneway_field="oneway", crs=fleet.network.crs
    )
    assert network.road_ids == fleet.network.road_ids
    np.testing.assert_array_equal(network.oneway, fleet.network.oneway)
    np.testing.assert_allclose(network.lengths, fleet.network.lengths, rtol=1e-12)


def _golden_car_sums(z, dx):
    """|z_s' - z_u'| [m/m] per slope sample of a profile: ASTM E1926 written out with scipy.

    An independent formulation of the IRI (the test's own): the 250 mm moving average as a
    slope, the golden car (k1 = 653, k2 = 63.3, mu = 0.15, c = 6.0 per unit sprung mass) at
    80 km/h discretised by scipy's zero-order hold, started at the mean slope of the first 11 m.
    """
    k1, k2, mu, c = 653.0, 63.3, 0.15, 6.0
    A = np.array(
        [[0, 1, 0, 0], [-k2, -c, k2, c], [0, 0, 0, 1], [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]]
    )
    B, C, D = np.array([[0], [0], [0], [k1 / mu]]), np.array([[1.0, 0, -1, 0]]), np.zeros((1, 1))
    k = int(round(0.25 / dx))
    slope = (z[k:] - z[:-k]) / (k * dx)
    n_init = int(round(11.0 / dx))
    s0 = (z[n_init] - z[0]) / (n_init * dx)
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), dx / (80 / 3.6), method="zoh")
    # started at rest on the slope s0 = started at 0 on the slope less s0 (a constant slope is
    # the car's equilibrium and z_s' - z_u' is 0 there): a plain filter from zero state
    b, a = signal.ss2tf(Ad, Bd, Cd, Dd)
    return np.abs(signal.lfilter(b[0], a, slope - s0))


@pytest.mark.parametrize("which", ["fleet", "exact"])
def test_truth_is_the_iri_of_the_written_profiles(which, request):
    fleet = request.getfixturevalue(which)
    truth = fleet.truth
    lengths = fleet.network.lengths
    checked = 0
    for period in sorted(truth["period"].unique()):
        for road in range(len(fleet.network.road_ids)):
            data = read_profile(fleet.folder / "profiles" / period / f"road_{road:04d}.erd")
            dx = float(data.distance[1] - data.distance[0])
            for direction, tag in ((1, "fwd"), (-1, "rev")):
                rows = truth[
                    (truth["period"] == period)
                    & (truth["road"] == road)
                    & (truth["direction"] == direction)
                ]
                if rows.empty:
                    assert f"{tag}_l" not in data.names  # a one-way road has one lane
                    continue
                left, right = data.track(f"{tag}_l"), data.track(f"{tag}_r")
                order = slice(None, None, direction)  # the lane in its order of travel
                travel = np.arange(left.size - int(round(0.25 / dx))) * dx
                end = data.distance[-1]
                for name, z in (
                    ("iri_left", left),
                    ("iri_right", right),
                    ("hri", 0.5 * (left + right)),
                ):
                    rel = _golden_car_sums(z[order], dx)
                    for _, row in rows.iterrows():
                        a, b = row["start"], min(row["end"], end)
                        if direction < 0:
                            a, b = end - b, end - a
                        inside = (travel >= a - 1e-9) & (travel < b - 1e-9)
                        expected = 1000.0 * rel[inside].mean()
                        # the written profile has 10 significant digits: 1e-7 is far above that
                        assert row[name] == pytest.approx(expected, rel=1e-7), (row, name)
                        checked += 1
                if direction > 0:  # iri's own segments from chainage 0, but the last
                    whole = iri(left, dx=dx, segment_length=100.0).segments
                    for (_, row), seg in zip(rows.iloc[:-1].iterrows(), whole[:-1]):
                        assert row["iri_left"] == pytest.approx(seg["iri"], rel=1e-7)
            # the grid ends on a whole 0.25 m piece (fleet.PIECE) at or before the road's end
            assert 0 <= lengths[road] - data.distance[-1] < 0.25
    np.testing.assert_allclose(truth["mri"], 0.5 * (truth["iri_left"] + truth["iri_right"]))
    assert checked > 3 * len(truth) // 2 - 1


def test_deterioration_scales_the_iri(exact):
    """IRI is positively homogeneous: a lane stretch scaled by f has f times its IRI."""
    truth, sections = exact.truth, exact.sections
    periods = sorted(truth["period"].unique())
    key = ["road", "direction", "segment"]
    first = truth[truth["period"] == periods[0]].set_index(key)
    second = truth[truth["period"] == periods[1]].set_index(key)
    checked = 0
    for (road, direction, segment), row in second.iterrows():
        lane = sections[(sections["road"] == road) & (sections["direction"] == direction)]
        factor = lane[f"factor_{periods[1]}"].to_numpy()
        # the factor must hold from 55 m before the segment to 55 m after it: 5 m of blending
        # and 50 m over which the golden car forgets (its slowest mode decays as exp(-3 t) at
        # 22 m/s: 1e-3 after 50 m)
        near = (lane["end"] > row["start"] - 55.0) & (lane["start"] < row["end"] + 55.0)
        if np.ptp(factor[near.to_numpy()]) > 0:
            continue
        f = factor[near.to_numpy()][0]
        assert f >= 1.3  # EXACT: every section deteriorates, by 1.3-1.6
        before = first.loc[(road, direction, segment)]
        for name in ("iri_left", "iri_right", "mri", "hri"):
            assert row[name] / before[name] == pytest.approx(f, rel=2e-3)
        checked += 1
    assert checked >= 5


def test_left_and_right_tracks_are_coherent_at_long_wavelengths(tmp_path):
    # two straight 4 km roads meeting end to start (a junction), class C throughout
    crs = pyproj.CRS.from_epsg(32631)
    lines = (
        shapely.LineString([(500000.0, 5800000.0), (504000.0, 5800000.0)]),
        shapely.LineString([(504000.0, 5800000.0), (508000.0, 5800000.0)]),
    )
    network = RoadNetwork(("a", "b"), lines, np.array([False, False]), (None, None), crs)
    fleet = simulate_fleet(
        tmp_path, network, n_vehicles=1, n_drives=1, n_periods=1, random_state=3,
        classes="C", route_km=(0.3, 0.4), track_spacing=1.45,
    )  # fmt: skip
    coherences = []
    for road in (0, 1):
        data = read_profile(fleet.folder / "profiles" / "2026-01" / f"road_{road:04d}.erd")
        dx = float(data.distance[1] - data.distance[0])
        for lane in ("fwd", "rev"):
            left, right = data.track(f"{lane}_l"), data.track(f"{lane}_r")
            n, g = signal.coherence(left, right, fs=1 / dx, nperseg=4096)
            coherences.append(g)
    g = np.mean(coherences, axis=0)
    # the design's coherences of an isotropic surface for tracks 1.45 m apart: ~0.9 at 0.02
    # cycles/m, ~0.4 at 0.1. Welch's estimate over 4 lanes of 4 km in 256 m segments (about
    # 120 half-overlapping ones) has a standard deviation of sqrt(2 g (1 - g)^2 / 120): 0.012
    # at 0.9, 0.05 at 0.4; the tolerances are 4 and 3 of them
    assert np.interp(0.02, n, g) == pytest.approx(0.9, abs=0.05)
    assert np.interp(0.1, n, g) == pytest.approx(0.4, abs=0.15)
    assert np.interp(1.0, n, g) < 0.1


def _bound(vehicle, seconds):
    """exp(-sigma t): how far the slowest mode of the car (its damping at the smaller
    coefficient of each damper) has forgotten its initial state after ``seconds``."""
    values = dict(vehicle.values)
    for name, value in values.items():
        if isinstance(value, Bilinear):
            values[name] = Linear(min(value.compression, value.rebound))
    params = type(vehicle)(vehicle.model, values).params()
    sigma = -np.linalg.eigvals(np.asarray(full_car(params).statespace().A)).real.max()
    return float(np.exp(-sigma * seconds))


def _under(route, tracks, axle, side):
    """The written track ``side`` (0 left, 1 right) under an axle (``""`` front, ``"_rear"``)."""
    out = np.zeros(len(route))
    rr = route[f"road{axle}"].to_numpy()
    dd = route[f"direction{axle}"].to_numpy()
    cc = route[f"chainage{axle}"].to_numpy()
    for r, d in set(zip(rr.tolist(), dd.tolist())):
        at = (rr == r) & (dd == d)
        name = ("fwd" if d > 0 else "rev") + ("_l" if side == 0 else "_r")
        out[at] = np.interp(cc[at], tracks[r].distance, tracks[r].track(name))
    return out


def test_drives_are_their_cars_on_their_routes(exact):
    """Each drive's sensors are the simulation of its car over its true route."""
    lengths = exact.network.lengths
    dampers = set()
    for _, entry in exact.manifest.iterrows():
        sensors = read_sensor_csv(exact.folder / entry["file"])
        route = pd.read_csv(exact.folder / entry["route"])
        vehicle = read_vehicle(exact.folder / entry["vehicle_file"])
        dampers.add(vehicle.linear)
        wheelbase = vehicle.params().wheelbase
        road = route["road"].to_numpy()
        # both axles on one lane (not across a junction, nor across a U-turn at a dead end)
        same = (road == route["road_rear"].to_numpy()) & (
            route["direction"].to_numpy() == route["direction_rear"].to_numpy()
        )
        ahead = route["direction"].to_numpy() * (
            route["chainage"].to_numpy() - route["chainage_rear"].to_numpy()
        )
        np.testing.assert_allclose(ahead[same], wheelbase, atol=1e-6)  # 10 digits of chainage
        # distance is the trapezoidal integral of the speed channel (the sensors' own rate)
        step = np.diff(route["distance"].to_numpy())
        trapezoid = 0.5 * (sensors.speed[1:] + sensors.speed[:-1]) / sensors.fs
        np.testing.assert_allclose(step, trapezoid, atol=1e-7)
        assert np.all(sensors.speed >= 0.5)
        period = entry["period"]
        tracks = {
            r: read_profile(exact.folder / "profiles" / period / f"road_{r:04d}.erd")
            for r in np.unique(np.concatenate([road, route["road_rear"].to_numpy()]))
        }
        inputs = np.vstack(
            [_under(route, tracks, axle, side) for axle in ("", "_rear") for side in (0, 1)]
        )
        assert np.all(route["chainage"].between(0, lengths[road] + 1e-6))
        again = simulate_nonlinear(vehicle, sensors.time, inputs)
        # the fleet's car started 3 s before the record, this one at its start: compare once
        # the slowest mode has forgotten (its decay bound, with a margin of 10 for the
        # difference of the two states' sizes)
        late = sensors.time >= 8.0
        assert late.sum() > 1000
        bound = 10 * _bound(vehicle, 8.0)
        for name in ("defl_fl", "defl_fr", "defl_rl", "defl_rr", "body_acc"):
            a, b = sensors[name][late], again[name][late]
            assert np.sqrt(np.mean((a - b) ** 2)) <= bound * np.sqrt(np.mean(b**2)) + 1e-9
    assert dampers == {True, False}  # EXACT: a linear car and a bilinear one


@pytest.mark.parametrize("which", ["fleet", "exact"])
def test_gps_within_its_noise_of_the_route(which, request):
    fleet = request.getfixturevalue(which)
    errors, gaps = [], []
    rate = 1.0 if which == "fleet" else EXACT["gps_rate"]
    for _, entry in fleet.manifest.iterrows():
        gps = read_gps(fleet.folder / entry["file"])
        route = pd.read_csv(fleet.folder / entry["route"])
        x, y = fleet.network.to_metric(gps.longitude, gps.latitude)
        at = np.searchsorted(route["time"].to_numpy(), gps.time - 1e-9)
        np.testing.assert_allclose(route["time"].to_numpy()[at], gps.time, atol=1e-9)
        tx, ty = point_at(
            fleet.network, route["road"].to_numpy()[at], route["chainage"].to_numpy()[at]
        )
        errors.append(np.concatenate([x - tx, y - ty]))
        gap = np.diff(gps.time).max()
        if entry["tunnel"]:
            assert 20.0 <= gap <= 60.0 + 1.0 / rate
        else:
            assert gap == pytest.approx(1.0 / rate, abs=1e-6)
        gaps.append(gap)
    errors = np.concatenate(errors)
    n = errors.size
    # white Gaussian errors of 3 m per axis: the sample sd within 5 standard errors
    # (sd / sqrt(2 n)), the mean within 5 sd / sqrt(n)
    assert np.std(errors) == pytest.approx(3.0, abs=5 * 3.0 / np.sqrt(2 * n))
    assert abs(np.mean(errors)) < 5 * 3.0 / np.sqrt(n)
    if which == "exact":
        assert fleet.manifest["tunnel"].sum() >= 1


def test_manifest_entries_exist(fleet):
    manifest = pd.read_csv(fleet.folder / "manifest.csv")
    vehicles = pd.read_csv(fleet.folder / "vehicles.csv")
    assert len(manifest) == TINY["n_drives"]
    for column in ("file", "route", "vehicle_file"):
        for name in manifest[column]:
            assert (fleet.folder / name).is_file()
    assert set(manifest["vehicle"]) <= set(vehicles["vehicle"])
    files = dict(zip(vehicles["vehicle"], vehicles["file"]))
    assert all(files[v] == f for v, f in zip(manifest["vehicle"], manifest["vehicle_file"]))
    assert manifest["period"].tolist() == ["2026-01", "2026-01", "2026-02", "2026-02"]
    start = pd.to_datetime(manifest["start"])
    assert all(s.strftime("%Y-%m") == p for s, p in zip(start, manifest["period"]))
    for _, car in vehicles.iterrows():
        params = read_vehicle(fleet.folder / car["file"]).params()
        assert params.ms == pytest.approx(car["ms"], rel=1e-9)  # the table's 10 digits
        # +-25 % of the paper's 840 kg, then a load of at most +40 %
        assert 0.75 * 840.0 <= params.ms / car["load"] <= 1.25 * 840.0
        assert 1.0 <= car["load"] <= 1.4


def test_vehicles_vary_as_stated(tmp_path):
    fleet = simulate_fleet(
        tmp_path, km=1.0, n_vehicles=12, n_drives=1, n_periods=1, random_state=5,
        route_km=(0.3, 0.4), bilinear_fraction=0.5, loaded_fraction=0.5,
    )  # fmt: skip
    kinds = set()
    for _, car in fleet.vehicles.iterrows():
        vehicle = read_vehicle(fleet.folder / car["file"])
        damper = vehicle.values["cs_front"]
        if car["dampers"] == "bilinear":
            assert isinstance(damper, Bilinear)
            assert 2.0 <= damper.rebound / damper.compression <= 3.0
            assert damper.rebound / damper.compression == pytest.approx(car["rebound_ratio"])
        else:
            assert isinstance(damper, Linear)
        assert 750.0 <= vehicle.params().cs_front <= 1250.0  # 1000 N s/m +-25 %
        kinds.add((car["dampers"], car["load"] > 1.0))
    assert len(kinds) >= 3  # of 12 cars at 50 %: linear, bilinear, loaded, unloaded


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        (dict(n_vehicles=0), "n_vehicles"),
        (dict(n_drives=0), "n_drives"),
        (dict(n_periods=0), "n_periods"),
        (dict(km=-1.0), "km"),
        (dict(fs=200.0, gps_rate=500.0), "gps_rate"),
        (dict(gps_cells="blank"), "gps_cells"),
        (dict(route_km=(2.0, 1.0)), "route_km"),
        (dict(classes="BX"), "classes"),
        (dict(dx=0.5), "dx"),
        (dict(first_period="January"), "first_period"),
    ],
)
def test_bad_input_names_the_argument(tmp_path, kwargs, argument):
    with pytest.raises((ValueError, TypeError), match=argument):
        simulate_fleet(tmp_path, **{**TINY, **kwargs})


def test_network_without_junctions(tmp_path):
    crs = pyproj.CRS.from_epsg(32631)
    lines = (
        shapely.LineString([(500000.0, 5800000.0), (500500.0, 5800000.0)]),
        shapely.LineString([(500000.0, 5800100.0), (500500.0, 5800100.0)]),
    )
    network = RoadNetwork(("a", "b"), lines, np.array([False, False]), (None, None), crs)
    with pytest.raises(ValueError, match="network: no junction"):
        simulate_fleet(tmp_path, network, n_vehicles=1, n_drives=1)
    with pytest.raises(TypeError, match="network"):
        simulate_fleet(tmp_path, "roads.gpkg", n_vehicles=1, n_drives=1)
