"""The tyre: footprint (moving average, its inverse), unilateral contact, lift-off detection."""

import dataclasses
import json
import warnings

import numpy as np
import pytest

from roadss.core.validation import DataWarning
from roadss.estimate import KalmanRoadEstimator
from roadss.estimate.tyre_footprint import contact_lengths, roads_without_footprint
from roadss.filter.lift_off import detect_lift_off
from roadss.io.sensors import observation_set
from roadss.road.footprint import (
    UNDONE_WAVELENGTH,
    footprint_average,
    footprint_transfer,
    undo_footprint,
)
from roadss.simulation.drives import simulate_drive
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle.files import linear_vehicle, read_vehicle, vehicle_from_toml, vehicle_template
from roadss.vehicle.models import build_model
from roadss.vehicle.params import QuarterCarParams
from roadss.vehicle.tyre_contact import GRAVITY, static_loads
from roadss.workflows.pipeline import estimate_road

FS = 500.0


def with_contact(car, length):
    """``car`` with contact length ``length`` [m] in every tyre."""
    values = {**car.values, "tyre_contact_front": length, "tyre_contact_rear": length}
    return dataclasses.replace(car, values=values)


# -- footprint --------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_footprint_transfer_is_sinc(seed):
    """The average of sines of random wavelengths over random lengths is sinc(n L) times the
    sine (closed form of a centred moving average), within the linear interpolant's own error:
    a sampled sine's interpolant is off by at most dx^2/8 max|y''| = (pi n dx)^2 / 2."""
    rng = np.random.default_rng(seed)
    dx = rng.uniform(0.005, 0.02)
    x = np.arange(40_000) * dx
    inner = slice(2000, -2000)  # away from the held ends
    for _ in range(5):
        length, wavelength = rng.uniform(0.1, 0.3), rng.uniform(0.15, 5.0)
        n, phase = 1.0 / wavelength, rng.uniform(0, 2 * np.pi)
        sine = np.sin(2 * np.pi * n * x + phase)
        expected = footprint_transfer(n, length) * sine
        bound = (np.pi * n * dx) ** 2 / 2
        err = np.max(np.abs(footprint_average(sine, dx, length) - expected)[inner])
        assert err <= bound + 1e-12, (length, wavelength, err, bound)


def test_footprint_average_of_a_line_and_a_point_contact():
    """A straight road is its own average (exact for a piecewise-linear interpolant); a point
    contact returns the road; a zero of the transfer (wavelength L) averages a sine away."""
    dx, length = 0.01, 0.23
    x = np.arange(3000) * dx
    line = 0.3 * x - 1.0
    inner = slice(100, -100)
    np.testing.assert_allclose(footprint_average(line, dx, length)[inner], line[inner], atol=1e-12)
    np.testing.assert_array_equal(footprint_average(line, dx, 0.0), line)
    # a sine of wavelength L = 100 dx exactly: its piecewise-linear interpolant averages to 0
    sine = np.sin(2 * np.pi * x / 1.0)
    assert np.max(np.abs(footprint_average(sine, dx, 1.0)[inner])) < 1e-12


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_undo_footprint_where_it_applies(seed):
    """A road of sines at wavelengths of 2 L and longer comes back from the averaged road within
    twice the interpolation bound of the average (test above): the inverse is exact there.
    Wavelengths shorter than 1.6 L (past the taper) stay as the tyre felt them: sinc(n L)."""
    rng = np.random.default_rng(seed)
    dx, length = 0.01, rng.uniform(0.1, 0.3)
    x = np.arange(2**15) * dx
    inner = slice(3000, -3000)
    long_waves = rng.uniform(UNDONE_WAVELENGTH * length, 40.0, 6)
    road = sum(np.sin(2 * np.pi * x / w + rng.uniform(0, 6.3)) for w in long_waves)
    back = undo_footprint(footprint_average(road, dx, length), dx, length)
    bound = 2 * sum((np.pi * dx / w) ** 2 / 2 for w in long_waves)
    assert np.max(np.abs(back - road)[inner]) <= bound + 2e-3 * np.max(np.abs(road))
    short = rng.uniform(1.1 * length, 1.5 * length)
    sine = np.sin(2 * np.pi * x / short)
    felt = footprint_average(sine, dx, length)
    np.testing.assert_allclose(
        undo_footprint(felt, dx, length)[inner], felt[inner], atol=(np.pi * dx / short) ** 2
    )


def test_contact_keys_in_vehicle_files(tmp_path):
    """The contact keys read, write back, feed the roads' lengths; bad values name the key."""
    car = with_contact(vehicle_template("full"), 0.2)
    text = car.to_toml()
    assert "tyre_contact_front = 0.2" in text
    path = tmp_path / "car.toml"
    car.write(path)
    back = read_vehicle(path)
    assert back.contact_length("kt_rear") == 0.2 and back.linear
    assert back.params() == vehicle_template("full").params()
    np.testing.assert_array_equal(contact_lengths(back), [0.2] * 4)
    for bad in ("-0.1", "1.5", '"a"'):
        with pytest.raises(ValueError, match="tyre_contact_front"):
            vehicle_from_toml(f'model = "full"\n[vehicle]\ntyre_contact_front = {bad}\n')
    with pytest.raises(ValueError, match="did you mean 'tyre_contact'"):
        vehicle_from_toml('model = "quarter"\n[vehicle]\ntyre_contac = 0.2\n')


@pytest.mark.parametrize("speed", [12.0, np.linspace(12.0, 18.0, 20_000)])
def test_roads_without_footprint_undoes_the_simulated_one(speed):
    """The estimate's inverse undoes the footprint a drive's wheels felt at constant and varying
    speed: the felt road of sines longer than 2 L comes back as the road within three linear
    interpolations' bound, A (pi dx / w)^2 / 2 each at the longest sample step dx (the samples
    to the uniform grid, back, and this test's own felt road read at the samples)."""
    car = with_contact(vehicle_template("full"), 0.25)
    t = np.arange(20_000) / FS
    v = speed if np.ndim(speed) else np.full(t.size, speed)
    d = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / FS)])
    road = np.sin(2 * np.pi * d / 3.0) + 0.5 * np.sin(2 * np.pi * d / 0.7)
    grid = np.arange(0, d[-1], 0.005)
    felt_grid = footprint_average(np.interp(grid, d, road), 0.005, 0.25)
    felt = np.tile(np.interp(d, grid, felt_grid), (4, 1))
    back = roads_without_footprint(felt, FS, speed, car)
    inner = slice(1000, -1000)
    dx = np.max(v) / FS
    bound = 3 * sum(a * (np.pi * dx / w) ** 2 / 2 for a, w in ((1.0, 3.0), (0.5, 0.7)))
    assert np.max(np.abs(back[:, inner] - road[inner])) < bound
    assert np.max(np.abs(felt[:, inner] - road[inner])) > 0.1  # what was undone


# -- unilateral contact -----------------------------------------------------------------------


@pytest.mark.parametrize("model", ["quarter", "pitch", "roll", "full"])
def test_static_loads_carry_the_weight(model, random_full_car):
    """The tyres' static loads add up to the car's weight, m g (statics), on randomised cars."""
    rng = np.random.default_rng(7)
    for _ in range(3):
        params = random_full_car(rng, 0.7, 1.4) if model == "full" else None
        vehicle = build_model(model, params)
        if model != "full":  # a randomised car of the model's own parameters
            base = vehicle.params
            vehicle = build_model(
                model,
                dataclasses.replace(
                    base,
                    **{
                        f.name: getattr(base, f.name) * rng.uniform(0.7, 1.4)
                        for f in dataclasses.fields(base)
                        if not f.name.startswith("ct")
                    },
                ),
            )
        mass = vehicle.body_inertia[0] + sum(c.mu for c in vehicle.corners)
        loads = static_loads(vehicle)
        assert np.all(loads > 0)
        np.testing.assert_allclose(loads.sum(), mass * GRAVITY, rtol=1e-12)


def test_a_wheel_over_a_drop_falls_freely():
    """A quarter car over a road that drops 0.3 m: the tyre lets go, and the wheel accelerates at
    -W / m_w (W the static load, (m_s + m_w) g: the suspension still holds its static force),
    until the wheel lands; a linear tyre pulls the wheel down at about kt 0.3 / m_w instead
    (20 W / m_w: half of that leaves room for the 1 ms of motion)."""
    car = linear_vehicle(QuarterCarParams())
    fs = 20_000.0
    t = np.arange(int(0.2 * fs)) / fs
    road = np.where(t < 0.05, 0.0, -0.3)[None, :]
    res = simulate_nonlinear(car, t, road, lift_off=True)
    p = QuarterCarParams()
    W = (p.ms + p.mu) * GRAVITY
    k = int(0.051 * fs)  # 1 ms after the drop: the suspension has barely moved
    assert res["tyre_force"][k] == 0.0
    acc = np.gradient(np.gradient(res["wheel"], 1 / fs), 1 / fs)
    assert abs(acc[k] + W / p.mu) < 0.02 * W / p.mu  # the suspension's change over 1 ms
    linear = simulate_nonlinear(car, t, road)
    assert linear["wheel_acc"][k] < -10 * W / p.mu


@pytest.mark.parametrize("seed", [1, 2])
def test_unilateral_tyres_never_pull(seed, random_full_car):
    """On a rough fast drive of randomised cars the tyre force is >= 0 everywhere, zero where
    the linear tyre would pull, W + kt (road - wheel) where the wheel is on the road; on a smooth
    slow drive whose linear tyres never pull, the car is the linear one to rounding."""
    rng = np.random.default_rng(seed)
    car = with_contact(linear_vehicle(random_full_car(rng, 0.8, 1.25)), 0.2)
    rough = simulate_drive(car, "E", seed, speed=30.0, duration=4.0, fs=FS, lift_off=True)
    forces = rough.tyre_forces
    assert forces.min() >= 0.0 and (forces == 0).mean() > 0.05  # it does lift (exact zeros)
    smooth = simulate_drive(car, "A", seed, speed=10.0, duration=4.0, fs=FS, lift_off=True)
    assert smooth.tyre_forces.min() > 0
    bilateral = simulate_drive(car, "A", seed, speed=10.0, duration=4.0, fs=FS)
    scale = np.linalg.norm(bilateral.sensors.signals, axis=1)
    diff = np.linalg.norm(smooth.sensors.signals - bilateral.sensors.signals, axis=1)
    assert np.all(diff <= 1e-9 * scale)


def test_unilateral_force_is_the_linear_one_on_the_road():
    """Where a wheel is on the road its tyre force is W + kt (felt road - wheel) (the linear law)
    and the simulation's outputs name it; where it is off, the wheel is above the felt road less
    the static compression (the tyre's unloaded radius)."""
    car = vehicle_template("full")
    from roadss.road import paper_excitation

    exc = paper_excitation("E", speed=30.0, duration=3.0, fs=2000.0, random_state=3, wheelbase=2.87)
    res = simulate_nonlinear(car, exc.time, exc.inputs, lift_off=True)
    model = build_model("full", car.params())
    W = static_loads(model)
    for i, c in enumerate(model.corner_names):
        force, gap = res[f"tyre_force_{c}"], res[f"wheel_{c}"] - exc.inputs[i]
        on = force > 0
        kt = model.corners[i].kt
        np.testing.assert_allclose(force[on], W[i] - kt * gap[on], atol=1e-6 * W[i])
        assert np.all(gap[~on][1:] >= W[i] / kt - 1e-9)


# -- lift-off in the estimate -----------------------------------------------------------------


def _detect(car, road_class, speed, seed):
    drive = simulate_drive(
        car, road_class, seed, speed=speed, duration=20.0, fs=FS, snr_db=20.0, lift_off=True
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        result = estimate_road(drive.sensors, speed=speed, vehicle=car, identify="none")
    return drive.tyre_forces <= 0, result


@pytest.mark.parametrize("seed", [1, 2])
def test_lift_off_found_and_no_false_alarm(seed, random_full_car):
    """Randomised cars. Class E at 30 m/s lifts the wheels in every second (the simulation's
    truth): every second of it is flagged, at every wheel (the study measures 1.00 on 6 drives;
    0.95 here is a regression guard), with at least a third of the lifted samples (study:
    0.45-0.51). Class A at 25 m/s and class B at 10 m/s, whose wheels stay on the road: nothing
    flagged (a false alarm rate of ~0 is the requirement)."""
    rng = np.random.default_rng(seed)
    car = with_contact(linear_vehicle(random_full_car(rng, 0.8, 1.25)), 0.2)
    lifted, result = _detect(car, "E", 30.0, seed)
    flags = result.lifted
    n = flags.shape[1] // int(FS)
    seconds = flags[:, : n * int(FS)].reshape(4, n, -1).any(axis=2)
    truth = lifted[:, : n * int(FS)].reshape(4, n, -1).any(axis=2)
    assert truth.all()
    assert seconds.mean() >= 0.95
    assert flags[lifted].mean() > 1 / 3
    for road_class, speed in (("A", 25.0), ("B", 10.0)):
        lifted, result = _detect(car, road_class, speed, seed)
        assert not lifted.any()  # the drive is one without lift-off
        assert not result.lifted.any()
        assert all(v["fraction"] == 0 for v in result.lift_off.values())


@pytest.mark.parametrize("seed", [3, 4])
def test_short_lifts_flagged_by_their_second(seed, random_full_car):
    """Randomised cars on class C at 25 m/s, whose wheels leave the road for milliseconds over
    sharp bumps. The issue asks for every second that holds a lift to be flagged: of those off
    the road 10 ms or more in all, 0.9 (the study: 0.98-1.00 by the longest lift; this car,
    seed 4, misses 3 of 38, one where the estimate's force stayed at 0.27 W), and of all 0.8
    (the study: 0.97 pooled, 0.94-0.995 per drive at 20 dB): regression guards. Without the
    margin fewer (0.62 in the study). A second flagged without a lift is one whose true tyre
    force came near zero (below half the static load: the study's came within 0.26 W)."""
    rng = np.random.default_rng(seed)
    car = with_contact(linear_vehicle(random_full_car(rng, 0.8, 1.25)), 0.2)
    drive = simulate_drive(
        car, "C", seed, speed=25.0, duration=20.0, fs=FS, snr_db=20.0, lift_off=True
    )
    estimator = KalmanRoadEstimator("full", vehicle=car).fit(
        observation_set(drive.sensors, "full"), 25.0
    )
    model = build_model("full", estimator.vehicle_.params())
    n = drive.tyre_forces.shape[1] // int(FS)

    def seconds(samples):
        return samples[:, : n * int(FS)].reshape(4, n, -1)

    lifted = seconds(drive.tyre_forces <= 0).sum(axis=2)
    truth = lifted > 0
    assert 0.2 < truth.mean() < 1  # a drive with short lifts, and seconds without
    flagged = seconds(detect_lift_off(model, estimator.states_, FS).lifted).any(axis=2)
    assert flagged[lifted >= 0.01 * FS].mean() >= 0.9
    assert flagged[truth].mean() >= 0.8
    nearest = seconds(drive.tyre_forces / static_loads(model)[:, None]).min(axis=2)
    assert np.all(nearest[flagged & ~truth] < 0.5)
    without = detect_lift_off(model, estimator.states_, FS, margin=0.0).lifted
    assert seconds(without).any(axis=2)[truth].mean() < flagged[truth].mean()
    with pytest.raises(ValueError, match="margin"):
        detect_lift_off(model, estimator.states_, FS, margin=-1.0)


def test_detect_lift_off_checks_its_states():
    """States of another shape are refused, naming the argument."""
    model = build_model("full")
    with pytest.raises(ValueError, match="states must have the model's 14 states and 4 road"):
        detect_lift_off(model, np.zeros((14, 100)), FS)


@pytest.mark.filterwarnings("ignore:the car does not explain the data")  # the model check's
def test_lift_off_in_the_outputs(tmp_path):
    """A drive with lift-off: a warning naming the wheels, summary.json's lift_off and each
    segment's fraction, profile.csv's lift_off_<road> flags with the road NaN under them."""
    car = with_contact(vehicle_template("full"), 0.2)
    drive = simulate_drive(car, "E", 1, speed=30.0, duration=12.0, fs=FS, lift_off=True)
    with pytest.warns(DataWarning, match="wheels off the road.*road_fl"):
        result = estimate_road(drive.sensors, speed=30.0, vehicle=car, identify="none")
    paths = result.write(tmp_path)
    summary = json.loads(paths[2].read_text())
    assert set(summary["lift_off"]) == {"road_fl", "road_fr", "road_rl", "road_rr"}
    assert 0 < summary["lift_off"]["road_fl"]["fraction"] < 1
    assert all("lift_off" in seg for seg in summary["iri_segments"]["road_fl"])
    import pandas as pd  # heavy: only to read the table back

    table = pd.read_csv(paths[0])
    flags = table["lift_off_road_fl"].to_numpy() == 1
    assert flags.any() and np.isnan(table["road_fl"].to_numpy()[flags]).all()
    assert np.isfinite(table["road_fl"].to_numpy()[~flags]).all()
    np.testing.assert_allclose(flags.mean(), summary["lift_off"]["road_fl"]["fraction"])
