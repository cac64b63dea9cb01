"""Damper friction: the vehicle files' keys, its linearisation, simulation and estimation.

Drives for the estimation: the paper's full car with Coulomb friction in every damper,
simulated by :func:`roadss.simulation.drives.simulate_drive` (2 kHz inside, sampled at 500 Hz),
20 m/s, 60 s, SNR 20 dB.
"""

import dataclasses
import warnings

import numpy as np
import pytest
from cli_runner import run
from scipy import integrate

from roadss.core.metrics import band_limit, mac
from roadss.core.validation import DataWarning
from roadss.estimate import KalmanRoadEstimator
from roadss.identify.parameters import free_parameters, scaled_vehicle
from roadss.io.sensors import observation_set
from roadss.road import paper_excitation
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle import build_model
from roadss.vehicle.characteristics import (
    FRICTION_RMS,
    FRICTION_VELOCITY,
    Bilinear,
    Table,
    friction_damping,
    friction_force,
)
from roadss.vehicle.files import read_vehicle, vehicle_from_toml, vehicle_template
from roadss.vehicle.modal import modal_analysis
from roadss.vehicle.residual import corner_keys, residual_forces
from roadss.workflows.pipeline import estimate_road

FS, V = 500.0, 20.0


def _with_friction(car, **friction):
    return dataclasses.replace(car, values={**car.values, **friction})


def _full(force):
    return _with_friction(vehicle_template("full"), friction_front=force, friction_rear=force)


def _tanh_table_car(force):
    """The paper's full car whose dampers are tables of F_c tanh(v / v_e) + c v."""
    car = vehicle_template("full")
    pos = np.concatenate([np.linspace(0.0, 4 * FRICTION_VELOCITY, 41), [0.03, 0.1, 0.3, 1.0]])
    v = np.concatenate([-pos[::-1], pos[1:]])
    table = Table(tuple(v), tuple(force * np.tanh(v / FRICTION_VELOCITY) + 1000.0 * v))
    return dataclasses.replace(car, values={**car.values, "cs_front": table, "cs_rear": table})


@pytest.mark.parametrize(
    "model, keys",
    [
        ("quarter", ("friction",)),
        ("roll", ("friction_left", "friction_right")),
        ("full", ("friction_front", "friction_rear")),
    ],
)
def test_friction_round_trips_through_the_file(tmp_path, model, keys):
    car = _with_friction(
        vehicle_template(model), **{k: 40.0 + 20.0 * i for i, k in enumerate(keys)}
    )
    if model == "full":
        car = _with_friction(car, cs_rear=Bilinear(600.0, 1600.0))
    car.write(tmp_path / "car.toml")
    back = read_vehicle(tmp_path / "car.toml")
    assert back == car and not back.linear
    assert all(f"{k} = " in car.to_toml() for k in keys)
    # a car without friction writes no friction key, as before
    assert "friction" not in vehicle_template(model).to_toml().split("[vehicle]")[1]


@pytest.mark.parametrize(
    "line, message",
    [
        ("friction_front = -5.0", "friction_front must be a Coulomb force >= 0 N"),
        ('friction_front = "60"', "friction_front must be a Coulomb force >= 0 N"),
        ("friction_frnt = 60.0", "did you mean 'friction_front'"),
    ],
)
def test_bad_friction_is_refused_naming_the_key(line, message):
    text = vehicle_template("full").to_toml() + line + "\n"
    with pytest.raises(ValueError, match=message):
        vehicle_from_toml(text)


@pytest.mark.parametrize("sigma", [0.03, 0.1, 0.3])
def test_equivalent_damping_against_the_closed_form_and_draws(sigma):
    # Coulomb friction F sign(v) for v ~ N(0, sigma^2): E[v f] / E[v^2] = F sqrt(2 / pi) / sigma
    # (closed form). The ramp over v_e changes it by (v_e / sigma)^2 / 6 to first order (the
    # Taylor term of 2 Phi(r) - 1); allow 1.5 times that.
    force = 150.0
    closed = force * np.sqrt(2 / np.pi) / sigma
    ratio = FRICTION_VELOCITY / sigma
    assert abs(friction_damping(force, sigma) / closed - 1) <= 1.5 * ratio**2 / 6
    # and the statistical linearisation of the ramp itself, against 1e6 draws (5 standard errors)
    v = sigma * np.random.default_rng(int(sigma * 100)).standard_normal(1_000_000)
    num = v * friction_force(force, v)
    estimate = num.mean() / np.mean(v * v)
    se = num.std() / np.sqrt(v.size) / np.mean(v * v)
    assert abs(estimate - friction_damping(force, sigma)) <= 5 * se


def test_the_linearised_car_with_friction_oscillates():
    # The ramp's slope at zero (F / v_e = 30 kN s/m at 150 N) would make the modes overdamped;
    # the linearised car takes the equivalent damping at FRICTION_RMS, and its modes oscillate.
    car = _full(150.0)
    p = car.params()
    assert p.cs_front == pytest.approx(1000.0 + friction_damping(150.0, FRICTION_RMS))
    result = modal_analysis(build_model("full", p))
    assert np.all(result.damping_ratio < 1.0)
    # at a drive's own rate the damping follows it
    fast = car.linearised_at({"friction_front": 0.28, "friction_rear": 0.28}).params()
    assert fast.cs_rear == pytest.approx(1000.0 + friction_damping(150.0, 0.28))


@pytest.mark.parametrize("sigma", [0.003, 0.03, 0.1, 0.3, np.inf])
def test_a_damper_table_is_linearised_at_the_rate_it_meets(sigma):
    # A table that is the ramp itself (knots at +-v_e, c v + F_c clip(v / v_e)) is the linear
    # damper with friction exactly: its statistical linearisation must be c + friction_damping
    # (closed form, to rounding); an infinite rms leaves the far slopes' mean, c.
    c, force = 1000.0, 150.0
    v = np.array([-1.0, -FRICTION_VELOCITY, 0.0, FRICTION_VELOCITY, 1.0])
    ramp = Table(tuple(v), tuple(c * v + friction_force(force, v)))
    closed = c + (friction_damping(force, sigma) if np.isfinite(sigma) else 0.0)
    assert ramp.equivalent_rate(sigma) == pytest.approx(closed, rel=1e-12)


def test_a_knee_table_is_linearised_as_draws_say():
    # A digressive damper (steep to 0.1 m/s, then flat; rebound twice compression): Stein's
    # E f'(v) against E[v f(v)] / E[v^2] over 1e6 draws (5 standard errors), and the limits.
    table = Table((-1.0, -0.1, 0.0, 0.1, 1.0), (-720.0, -160.0, 0.0, 320.0, 1440.0))
    for sigma in (0.05, 0.2, 0.6):
        v = sigma * np.random.default_rng(int(sigma * 100)).standard_normal(1_000_000)
        num = v * table.force_at(v)
        se = num.std() / np.sqrt(v.size) / np.mean(v * v)
        assert abs(num.mean() / np.mean(v * v) - table.equivalent_rate(sigma)) <= 5 * se
    assert table.equivalent_rate(1e-6) == pytest.approx(table.linear_rate(), rel=1e-9)
    with pytest.raises(ValueError, match="rms must be an rms amplitude > 0"):
        table.equivalent_rate(0.0)


def test_friction_written_as_a_table_is_the_friction_key():
    # The case: 60 tanh(v / 5 mm/s) + 1000 v as damper tables. Its slope at zero
    # (13 kN s/m) made every mode overdamped; linearised at the same rms as the friction key
    # (0.1 m/s without a drive), it must read what the key reads, within what tanh and the ramp
    # differ by inside the ramp (0.03 % measured), and its modes oscillate.
    tanh_car = _tanh_table_car(60.0)
    assert tanh_car.rate_dependent_dampers == ("cs_front", "cs_rear")
    assert tanh_car.params().cs_front == pytest.approx(_full(60.0).params().cs_front, rel=1e-3)
    assert np.all(modal_analysis(build_model("full", tanh_car.params())).damping_ratio < 1.0)
    fast = tanh_car.linearised_at({"friction_rear": 0.28}).params()
    assert fast.cs_rear == pytest.approx(1000.0 + friction_damping(60.0, 0.28), rel=1e-3)
    # taken by its far slopes, the rest residual: the friction-free rate
    assert tanh_car.dampers_as_residual().params().cs_front == pytest.approx(1000.0, rel=1e-9)


def test_residual_forces_hold_the_friction():
    car = _with_friction(_full(80.0), cs_front=Bilinear(500.0, 1500.0))
    res = residual_forces(car)
    model = res.model
    v = np.random.default_rng(3).uniform(-0.05, 0.05, (4, 300))
    d = np.zeros_like(v)
    expected = np.empty_like(v)
    for i, (corner, (_, cs)) in enumerate(zip(model.corners, corner_keys(model))):
        force = car.values[cs].force_at(v[i]) + friction_force(80.0, v[i])
        expected[i] = force - corner.cs * v[i]
    np.testing.assert_allclose(res.at(d, v), expected, rtol=1e-12, atol=1e-9)


def test_simulation_against_an_ode_solver():
    # The quarter car with 150 N of friction on a class B road, against DOP853 (rtol 1e-10) on
    # the equations of motion written from the damper's law. The ramp's kinks are not located,
    # and a ramp crossed within one step is a force jump placed up to a step off: the order lies
    # between 1 and 2 (measured here 1.8e-3 and 4.0e-4 of the deflection's RMS at 1 and 2 kHz,
    # order 2.2; 1.2-2.4 between other rates and spans). Allowed: 2e-3 at 2 kHz and an order
    # above 1.
    force = 150.0
    car = _with_friction(vehicle_template("quarter"), friction=force)
    p = car.values
    ms, mu, ks, cs, kt = p["ms"], p["mu"], p["ks"].rate, p["cs"].rate, p["kt"]
    exc = paper_excitation("B", speed=V, duration=1.0, fs=2000.0, random_state=1)
    t, r = exc.time, exc.inputs[0]

    def rhs(tt, y):
        zs, zu, vs, vu = y
        suspension = ks * (zs - zu) + cs * (vs - vu) + friction_force(force, vs - vu)
        return [vs, vu, -suspension / ms, (suspension - kt * (zu - np.interp(tt, t, r))) / mu]

    sol = integrate.solve_ivp(
        rhs,
        (t[0], t[-1]),
        np.zeros(4),
        t_eval=t,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        max_step=1 / 2000,
    )
    truth = sol.y[0] - sol.y[1]
    errors = []
    for q in (2, 1):
        out = simulate_nonlinear(car, t[::q], exc.inputs[:1, ::q])
        d = out.outputs[out.output_names.index("defl")]
        errors.append(np.sqrt(np.mean((d - truth[::q]) ** 2) / np.mean(truth**2)))
    assert errors[1] <= 2e-3
    assert np.log2(errors[0] / errors[1]) > 1.0


def _scores(drive, car):
    est = KalmanRoadEstimator("full", vehicle=car).fit(observation_set(drive.sensors, "full"), V)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = est.road_ - est.road_.mean(axis=1, keepdims=True)
    worst = float(np.min(mac(band_limit(truth, FS, V), band_limit(road, FS, V))))
    dx = V / FS
    error = np.mean([iri(est.road_[i], dx).iri / iri(drive.roads[i], dx).iri - 1 for i in (0, 1)])
    return worst, 100 * float(error)


@pytest.mark.parametrize("seed", [1, 2])
def test_declared_friction_beats_undeclared(seed):
    # The prototype's figures (the statistical linearisation alone, worst wheel): 60 N on class
    # C, band MAC 0.979 -> 0.994 and IRI -5 % -> +0.9 %; 150 N on class B, IRI -20 % -> -0.5 %,
    # band MAC 0.61 -> 0.82. Required here: declared at least as good as those figures (band MAC
    # >= 0.994 and |IRI| <= 1 % on C; |IRI| <= 3 % and band MAC >= 0.82 on B), and above the
    # undeclared estimate by at least half the prototype's gain (0.0075 on C, 0.1 on B).
    drive = simulate_drive(_full(60.0), "C", seed, speed=V, duration=60.0, fs=FS, snr_db=20.0)
    declared, undeclared = _scores(drive, _full(60.0)), _scores(drive, vehicle_template("full"))
    assert declared[0] >= 0.994 and abs(declared[1]) <= 1.0
    assert declared[0] >= undeclared[0] + 0.0075
    drive = simulate_drive(_full(150.0), "B", seed, speed=V, duration=60.0, fs=FS, snr_db=20.0)
    declared, undeclared = _scores(drive, _full(150.0)), _scores(drive, vehicle_template("full"))
    assert declared[0] >= 0.82 and abs(declared[1]) <= 3.0
    assert declared[0] >= undeclared[0] + 0.1


def test_friction_written_as_a_table_estimates_as_the_friction_key():
    # A drive of the car whose dampers are 60 tanh(v / v_e) + 1000 v, told as that table or as
    # the friction key (a ramp): the target for a declared effect is within 0.002 band
    # MAC of the best estimate; the table must read as the key does (measured on this drive:
    # 0.9964-0.9989 both, alike to 1e-5, IRI alike to 0.001 points; on the 60 s drives of
    # seed 1 as well, where the table linearised by its slope at zero read 0.60-0.62, IRI +5 %).
    car = _tanh_table_car(60.0)
    drive = simulate_drive(car, "C", 3, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    key = KalmanRoadEstimator("full", vehicle=_full(60.0)).fit(obs, V).road_
    table = KalmanRoadEstimator("full", vehicle=car).fit(obs, V).road_
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    band = [
        mac(band_limit(truth, FS, V), band_limit(r - r.mean(axis=1, keepdims=True), FS, V))
        for r in (key, table)
    ]
    assert np.all(band[0] >= 0.99), band
    assert np.all(np.abs(band[1] - band[0]) <= 0.002), band
    dx = V / FS
    for j in (0, 1):
        truth_iri = iri(drive.roads[j], dx).iri
        errors = [100 * (iri(r[j], dx).iri / truth_iri - 1) for r in (key, table)]
        assert abs(errors[1] - errors[0]) <= 0.3, errors


def test_identification_keeps_the_friction_and_its_linearisation():
    # Scaling a damper for identification keeps its friction and the rates it is linearised
    # at: the likelihood's linear car is then the smoother's (c_eq at the drive's rates).
    car = _full(60.0).linearised_at({"friction_front": 0.28, "friction_rear": 0.25})
    scaled = scaled_vehicle(car, {"cs_front": 0.8})
    assert scaled.rate_rms == car.rate_rms and scaled.friction("cs_front") == 60.0
    assert scaled.params().cs_front == pytest.approx(800.0 + friction_damping(60.0, 0.28))
    # friction is not a free parameter: in the linearised car it is one direction with cs
    with pytest.raises(ValueError, match="friction_front is not a parameter of the likelihood"):
        free_parameters("full", "friction_front,cs_front", vehicle=car)


def test_identifying_a_car_with_friction_takes_the_drive_s_rates():
    # With friction linearised at a file's nominal 0.1 m/s instead of the drive's rates (0.28
    # m/s on class C), identify="all" bent the dampers: band MAC 0.978, IRI -4.4 % on seed 1.
    # Required: band MAC >= 0.99 per wheel (the real-car target for an identified car); IRI
    # within 3 %, not the target's 2 %: identify="all" on this drive reads +1.0 ... +2.5 % on
    # two seeds even with the friction known (the likelihood's bias, docs/identify_vehicle.rst).
    car = _full(60.0)
    drive = simulate_drive(car, "C", 1, speed=V, duration=60.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    est = KalmanRoadEstimator("full", vehicle=car, identify="all").fit(obs, V)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = est.road_ - est.road_.mean(axis=1, keepdims=True)
    assert np.min(mac(band_limit(truth, FS, V), band_limit(road, FS, V))) >= 0.99
    dx = V / FS
    for i in (0, 1):
        assert abs(iri(est.road_[i], dx).iri / iri(drive.roads[i], dx).iri - 1) <= 0.03


def test_vehicle_check_takes_a_friction_table_at_the_rates_it_meets(tmp_path):
    # The file of the issue's case: by its slope at zero the check refused it ("every mode must
    # oscillate"); taken at 0.1 m/s it prints the modes of the friction key's car (damped
    # 0.19-0.55 at 60 N, own_vehicle.rst) and says how the tables were linearised.
    _tanh_table_car(60.0).write(tmp_path / "tanh.toml")
    res = run("vehicle", "check", str(tmp_path / "tanh.toml"))
    assert res.returncode == 0, res.stderr
    assert "damper friction and damper tables as equivalent damping at a 0.1 m/s" in res.stdout
    zeta = modal_analysis(build_model("full", _full(60.0).params())).damping_ratio
    printed = [float(line.split()[3]) for line in res.stdout.splitlines() if line[:1] == "F"]
    np.testing.assert_allclose(sorted(printed), sorted(zeta), atol=1.5e-3)


def test_the_causal_filter_on_a_friction_car_names_itself_not_the_file():
    # The causal filter takes friction by the residual-force passes alone, and its check fails
    # on the car's own drive (88 times the deflections' power at 0.5-4 Hz, the newcomer's
    # class B drive): the warning must name the method, not ask to check a file that is right.
    car = _full(60.0)
    drive = simulate_drive(car, "B", 1, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        estimate_road(drive.sensors, V, method="kalman", vehicle=car, check_signs=False)
    (misfit,) = [str(w.message) for w in caught if "does not explain" in str(w.message)]
    assert "the causal filter (method kalman) takes the car's nonlinear" in misfit
    assert "check the vehicle file" not in misfit


def test_vehicle_check_prints_each_rate_dependent_damper_s_equivalent_damping(tmp_path):
    # The ramp's closed form, c + (F_c / v_e)(2 Phi(v_e / rms) - 1), at the three rates printed
    _full(60.0).write(tmp_path / "ramp.toml")
    res = run("vehicle", "check", str(tmp_path / "ramp.toml"))
    assert res.returncode == 0, res.stderr
    for damper in ("cs_front", "cs_rear"):
        (line,) = [s for s in res.stdout.splitlines() if s.strip().startswith(f"{damper}:")]
        for rms in (0.05, 0.1, 0.3):
            assert f"{1000.0 + friction_damping(60.0, rms):.0f} N s/m at {rms:g} m/s" in line


def test_the_summary_says_at_which_rates_friction_was_linearised():
    # per damper the drive's rms rate and the damping taken there: the friction's closed form,
    # c + (F_c / v_e)(2 Phi(v_e / rms) - 1), at that rate; nothing for a linear car
    car = _full(60.0)
    drive = simulate_drive(car, "C", 2, speed=V, duration=20.0, fs=FS, snr_db=20.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        told = estimate_road(drive.sensors, V, vehicle=car, identify="none").summary()
        plain = estimate_road(drive.sensors, V, vehicle=vehicle_template("full")).summary()
    assert set(told["linearisation"]) == {"cs_front", "cs_rear"}
    for entry in told["linearisation"].values():
        assert 0.05 < entry["rate_rms"] < 0.5  # class C at 20 m/s: 0.1-0.3 m/s measured
        closed = 1000.0 + friction_damping(60.0, entry["rate_rms"])
        assert entry["damping"] == pytest.approx(closed, rel=1e-12)
    assert "linearisation" not in plain


def test_modal_of_a_friction_car_says_at_which_rate_it_is_linearised(tmp_path):
    _full(60.0).write(tmp_path / "ramp.toml")
    res = run("modal", "--vehicle", str(tmp_path / "ramp.toml"))
    assert res.returncode == 0, res.stderr
    assert "taken at a 0.1 m/s rms deflection rate" in res.stdout.splitlines()[0]
    plain = run("modal")
    assert "rms deflection rate" not in plain.stdout
