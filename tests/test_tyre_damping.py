"""Tyre damping: the model against closed forms and a second integrator, simulation, files,
estimation."""

import dataclasses

import control
import numpy as np
import pytest

from roadss import read_vehicle
from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.filter import augment
from roadss.identify import free_parameters
from roadss.io.sensors import observation_set
from roadss.road import class_gd_n0, paper_excitation
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle import FullCarParams, QuarterCarParams, build_model, full_car, quarter_car
from roadss.vehicle.characteristics import Bilinear
from roadss.vehicle.files import vehicle_template

CT = {"ct_front": 300.0, "ct_rear": 400.0}


def _car(**values):
    car = vehicle_template("full")
    return dataclasses.replace(car, values={**car.values, **CT, **values})


def test_quarter_car_transfer_matches_the_closed_form():
    # ms zs'' = -ks (zs - zu) - cs (zs' - zu'), mu zu'' = ks (zs - zu) + cs (zs' - zu')
    # + kt (r - zu) + ct (r' - zu'): Z_s / R = (cs s + ks)(ct s + kt) / den, Z_u / R =
    # (ms s^2 + cs s + ks)(ct s + kt) / den, den = (ms s^2 + cs s + ks)(mu s^2 + (cs + ct) s
    # + ks + kt) - (cs s + ks)^2. Every output of the state space within 1e-10 of it.
    p = dataclasses.replace(QuarterCarParams(), ct=300.0)
    sys = quarter_car(p).statespace()
    names = sys.output_labels
    assert "wheel_acc" not in names  # it would hold the road's rate
    ms, mu, ks, cs, kt, ct = p.ms, p.mu, p.ks, p.cs, p.kt, p.ct
    for f in (0.3, 1.2, 9.0, 40.0):
        s = 2j * np.pi * f
        den = (ms * s**2 + cs * s + ks) * (mu * s**2 + (cs + ct) * s + ks + kt) - (cs * s + ks) ** 2
        zs = (cs * s + ks) * (ct * s + kt) / den
        zu = (ms * s**2 + cs * s + ks) * (ct * s + kt) / den
        expected = {
            "body_disp": zs,
            "body_vel": s * zs,
            "body_acc": s * s * zs,
            "defl": zs - zu,
            "defl_vel": s * (zs - zu),
            "tyre_defl": zu - 1.0,
        }
        H = sys(s)[:, 0]
        for name, value in expected.items():
            assert abs(H[names.index(name)] - value) <= 1e-10 * abs(value), (name, f)


def test_no_tyre_damping_is_the_model_without_it():
    plain, zero = full_car(), full_car(dataclasses.replace(FullCarParams(), ct_front=0.0))
    for a, b in zip(plain.state_matrices(), zero.state_matrices()):
        np.testing.assert_array_equal(a, b)
    assert not np.any(plain.state_matrices()[1][: plain.n_dof])
    assert "wheel_acc_fl" in plain.output_matrices()[0]


def test_newmark_agrees_with_lsim_at_second_order():
    # The second formulation: Newmark on M q'' + C q' + K q = B r + B_rate r' (r' by central
    # differences) against the exact FOH solution of the state space; a smooth road, so each
    # halving of the step divides the error by 4 (order 2 +- 0.3).
    car = full_car(dataclasses.replace(FullCarParams(), **CT))
    errors = []
    for fs in (500.0, 1000.0, 2000.0):
        t = np.arange(int(5 * fs) + 1) / fs
        u = np.vstack([0.01 * np.sin(2 * np.pi * f * t) * np.minimum(t, 1) for f in (1, 2, 7, 11)])
        ref = simulate(car, t, u, "lsim")
        new = simulate(car, t, u, "newmark")
        errors.append(np.abs(new.outputs - ref.outputs).max() / np.abs(ref.outputs).max())
    orders = -np.diff(np.log2(errors))
    assert np.all(np.abs(orders - 2.0) <= 0.3), (errors, orders)


def test_nonlinear_simulator_with_tyre_damping():
    # A linear car: the simulator is the FOH discretisation, forced_response's too (1e-10 of
    # each output's range, as without tyre damping). A bilinear car: order 2 through the kinks.
    exc = paper_excitation("C", speed=15.0, duration=6.0, fs=500.0, random_state=1)
    car = _car()
    res = simulate_nonlinear(car, exc.time, exc.inputs)
    ref = control.forced_response(
        build_model("full", car.params()).statespace(), T=exc.time, U=exc.inputs
    )
    n_out = ref.outputs.shape[0]
    scale = np.abs(ref.outputs).max(axis=1)
    assert np.all(np.abs(res.outputs[:n_out] - ref.outputs).max(axis=1) <= 1e-10 * scale)
    bilinear = _car(cs_front=Bilinear(500.0, 1500.0), cs_rear=Bilinear(500.0, 1500.0))
    runs = []
    for fs in (500.0, 1000.0, 2000.0, 4000.0):
        t = np.arange(int(3 * fs) + 1) / fs
        u = np.vstack([0.02 * np.sin(2 * np.pi * f * t + f) for f in (1.3, 2.1, 7.0, 11.0)])
        runs.append(simulate_nonlinear(bilinear, t, u).states[:, :: int(fs // 500)])
    errors = [np.sqrt(np.mean((r - runs[-1]) ** 2)) for r in runs[:-1]]
    # against the finest run, the errors e_h - e_h/8 fall by 4 per halving when the order is 2
    orders = -np.diff(np.log2(errors))
    assert np.all(np.abs(orders - 2.0) <= 0.4), (errors, orders)


def test_vehicle_files_carry_tyre_damping(tmp_path):
    car = _car()
    car.write(tmp_path / "car.toml")
    text = (tmp_path / "car.toml").read_text()
    assert "ct_front = 300.0  # front tyre damping (optional) [N s/m]" in text
    assert read_vehicle(tmp_path / "car.toml") == car
    (tmp_path / "bad.toml").write_text('model = "full"\n[vehicle]\nct_rear = -5\n')
    with pytest.raises(ValueError, match="ct_rear must be >= 0 N s/m"):
        read_vehicle(tmp_path / "bad.toml")
    # left out, there is none: the paper's car
    (tmp_path / "plain.toml").write_text('model = "full"\n[vehicle]\n')
    assert read_vehicle(tmp_path / "plain.toml").params() == FullCarParams()


def test_wheel_accelerations_and_identification_are_refused_with_the_reason():
    model = full_car(dataclasses.replace(FullCarParams(), **CT))
    with pytest.raises(ValueError, match="wheel_acc_.*tyre damping"):
        augment(model, ("body_acc", "wheel_acc_fl"), 200.0, 15.0, class_gd_n0("C"))
    with pytest.raises(ValueError, match="ct_front is 0 in the prior car"):
        free_parameters("full", "ct_front", vehicle=vehicle_template("full"))
    assert not any(n.startswith("ct") for n in free_parameters("full", "all"))


def _band_mac(truth, road, fs, speed):
    truth = truth - truth.mean(axis=1, keepdims=True)
    road = road - road.mean(axis=1, keepdims=True)
    return mac(band_limit(truth, fs, speed), band_limit(road, fs, speed))


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("kind", ["linear", "bilinear"])
def test_estimating_with_tyre_damping(seed, kind):
    # Drives of a car with tyre damping (300 / 400 N s/m), clean, 200 Hz. With its file the
    # RTS smoother must do as well as on the same car without tyre damping on its own drive
    # (same road; within 0.001 per wheel), and better than the file without the tyre damping
    # on every wheel. Measured: 0.9988-0.9998 with it, 0.9974-0.9985 without (the gain
    # 0.0011-0.0016 per wheel); the undamped car's own drive 0.9984-0.9998.
    speed, fs = 15.0, 200.0
    extra = {"cs_front": Bilinear(500.0, 1500.0), "cs_rear": Bilinear(500.0, 1500.0)}
    car = _car(**(extra if kind == "bilinear" else {}))
    undamped = dataclasses.replace(car, values={**car.values, "ct_front": 0.0, "ct_rear": 0.0})
    drive = simulate_drive(car, "C", seed, speed=speed, duration=40.0, fs=fs)
    obs = observation_set(drive.sensors, "full")
    got = KalmanRoadEstimator("full", vehicle=car, identify="none").fit(obs, speed)
    without = KalmanRoadEstimator("full", vehicle=undamped, identify="none").fit(obs, speed)
    own = simulate_drive(undamped, "C", seed, speed=speed, duration=40.0, fs=fs)
    plain = KalmanRoadEstimator("full", vehicle=undamped, identify="none").fit(
        observation_set(own.sensors, "full"), speed
    )
    with_ct = _band_mac(drive.roads, got.road_, fs, speed)
    without_ct = _band_mac(drive.roads, without.road_, fs, speed)
    reference = _band_mac(own.roads, plain.road_, fs, speed)
    assert np.all(with_ct >= reference - 0.001), (with_ct, reference)
    assert np.all(with_ct > without_ct), (with_ct, without_ct)


@pytest.mark.parametrize("seed", [1, 2])
def test_tyre_damping_is_identified_with_the_wheelbase_preview_likelihood(seed):
    # Tyre damping named with the payload, prior 150 N s/m on both axles, true 300 / 400, a
    # drive at 20 dB. The Whittle likelihood (whose road model has the rear wheels a wheelbase
    # behind) must find both within 3 standard errors (302 +- 5 and 399-403 +- 5 measured; the
    # exact likelihood, whose wheel roads are independent, reads them 20-45 % low). A reference
    # road: the front within 3 SE (296-298 +- 3.6), the rear within 5 % (388-391 +- 3.8, 2.3-3.2
    # SE low at 200 Hz; 397-398 +- 2.6 at 500 Hz).
    from roadss.identify import identify_vehicle
    from roadss.road.files import ProfileData

    true = _car()
    prior = dataclasses.replace(true, values={**true.values, "ct_front": 150.0, "ct_rear": 150.0})
    drive = simulate_drive(true, "C", seed, speed=20.0, duration=60.0, fs=200.0, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    free = "payload,ct_front,ct_rear"
    found = identify_vehicle(obs, 20.0, prior, free=free, likelihood="whittle")
    got = {p.name: p for p in found.parameters}
    for name, value in CT.items():
        assert abs(got[name].value - value) <= 3 * got[name].standard_error, got[name]
    t = drive.sensors.time
    reference = ProfileData(20.0 * t, {"left": drive.roads[0], "right": drive.roads[1]}, "ref")
    calibrated = identify_vehicle(obs, 20.0, prior, free=free, reference=reference)
    got = {p.name: p for p in calibrated.parameters}
    front = got["ct_front"]
    assert abs(front.value - CT["ct_front"]) <= 3 * front.standard_error, front
    assert got["ct_rear"].value == pytest.approx(CT["ct_rear"], rel=0.05)
