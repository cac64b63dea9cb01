import dataclasses

import control
import numpy as np
import pytest
from scipy import integrate

from roadss.road import paper_excitation
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle import build_model
from roadss.vehicle.characteristics import Bilinear, Linear, Table
from roadss.vehicle.files import vehicle_template
from roadss.vehicle.residual import corner_keys, residual_forces

TABLE_DAMPER = Table((-1.0, -0.1, 0.0, 0.1, 1.0), (-800.0, -150.0, 0.0, 300.0, 1600.0))
TABLE_SPRING = Table((-0.1, -0.05, 0.0, 0.05, 0.1), (-3000.0, -1000.0, 0.0, 1000.0, 2600.0))


def _car(**values):
    car = vehicle_template("full")
    return dataclasses.replace(car, values={**car.values, **values})


def _mixed_car():
    # bilinear front dampers, a damper table with knees at the rear, a progressive rear spring
    return _car(
        cs_front=Bilinear(500.0, 1500.0),
        cs_rear=TABLE_DAMPER,
        ks_rear=TABLE_SPRING,
    )


def test_linear_car_reproduces_forced_response():
    # A linear car has no residual force: the scheme is the exact FOH discretisation, and
    # control.forced_response (an exact FOH discretisation too) must agree to rounding, 1e-10
    # of each output's range (we see ~1e-15).
    exc = paper_excitation("C", speed=15.0, duration=6.0, fs=500.0, random_state=1)
    car = vehicle_template("full")
    res = simulate_nonlinear(car, exc.time, exc.inputs)
    model = build_model("full", car.params())
    ref = control.forced_response(model.statespace(), T=exc.time, U=exc.inputs)
    n_out = ref.outputs.shape[0]
    scale = np.abs(ref.outputs).max(axis=1)
    assert np.all(np.abs(res.outputs[:n_out] - ref.outputs).max(axis=1) <= 1e-10 * scale)
    assert not np.any(res.outputs[n_out:])  # the residual forces


def test_residual_forces_are_the_characteristics_less_the_linear_rates():
    car = _mixed_car()
    res = residual_forces(car)
    model = res.model
    rng = np.random.default_rng(0)
    d = rng.uniform(-0.15, 0.15, (4, 200))
    v = rng.uniform(-1.5, 1.5, (4, 200))
    expected = np.empty_like(d)
    for i, (corner, (ks, cs)) in enumerate(zip(model.corners, corner_keys(model))):
        spring, damper = car.values[ks], car.values[cs]
        expected[i] = spring.force_at(d[i]) - corner.ks * d[i] + damper.force_at(v[i])
        expected[i] -= corner.cs * v[i]
    np.testing.assert_allclose(res.at(d, v), expected, rtol=1e-12, atol=1e-9)
    assert residual_forces(vehicle_template("full")).linear


def test_expected_residual_matches_monte_carlo():
    # E r(X) for Gaussian X, in closed form, against 4e5 draws: within 5 standard errors.
    res = residual_forces(_mixed_car())
    rng = np.random.default_rng(1)
    mean_d, mean_v = np.full((4, 1), 0.01), np.full((4, 1), -0.05)
    std = np.array([0.03] * 4 + [0.2] * 4)
    n = 400_000
    d = mean_d + std[:4, None] * rng.standard_normal((4, n))
    v = mean_v + std[4:, None] * rng.standard_normal((4, n))
    draws = res.at(d, v)
    closed = res.at(mean_d, mean_v, std=std)[:, 0]
    se = draws.std(axis=1) / np.sqrt(n)
    assert np.all(np.abs(closed - draws.mean(axis=1)) <= 5 * se)
    # with zero spread the expectation is the value itself
    np.testing.assert_allclose(res.at(mean_d, mean_v, std=np.zeros(8)), res.at(mean_d, mean_v))


def _reference(car, t_end, road):
    """The nonlinear ODE by DOP853 at rtol 1e-12: x' = A x + B u + B_f (f(d, v) - k d - c v),
    the forces from the characteristics' own force_at (not the residual tables)."""
    model = build_model("full", car.params())
    A, B = model.state_matrices()
    Bf, _ = model.force_matrices()
    D = model._corner_vectors()
    n = model.n_dof
    keys = corner_keys(model)

    def rhs(t, x):
        d, v = D @ x[:n], D @ x[n:]
        f = np.array(
            [
                car.values[ks].force_at(d[i])
                - c.ks * d[i]
                + car.values[cs].force_at(v[i])
                - c.cs * v[i]
                for i, (c, (ks, cs)) in enumerate(zip(model.corners, keys))
            ]
        )
        return A @ x + B @ road(t) + Bf @ f

    sol = integrate.solve_ivp(
        rhs,
        (0, t_end),
        np.zeros(2 * n),
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        dense_output=True,
    )
    assert sol.success
    return sol


def _sine_road(t):
    # smooth, with deflection rates that cross zero often (the bilinear kink) and deflections
    # past the spring table's knees
    t = np.asarray(t, dtype=float)
    f = np.array([1.3, 1.7, 2.9, 3.7])
    phase = np.array([0.0, 0.5, 1.0, 1.5])
    return 0.03 * np.sin(2 * np.pi * f[:, None] * t + phase[:, None]) + 0.01 * np.sin(
        2 * np.pi * 9.0 * t + phase[:, None]
    )


@pytest.mark.parametrize(
    "car",
    [_mixed_car(), _car(cs_front=Bilinear(400.0, 1600.0), cs_rear=Bilinear(500.0, 1500.0))],
    ids=["tables", "bilinear"],
)
def test_convergence_order_is_two_through_the_kinks(car):
    # The hold of the residual forces makes the scheme second order; the kinks are not located,
    # and the order must stay 2 (module docstring). RMS error against the reference at 250,
    # 500, 1000 and 2000 Hz: each halving of the step divides it by 4 (order 2 +- 0.3).
    t_end = 2.0
    sol = _reference(car, t_end, lambda t: _sine_road(t)[:, 0])
    errors = []
    for fs in (250.0, 500.0, 1000.0, 2000.0):
        t = np.arange(int(t_end * fs) + 1) / fs
        res = simulate_nonlinear(car, t, _sine_road(t))
        ref = sol.sol(t)
        errors.append(np.sqrt(np.mean((res.states - ref) ** 2)) / np.sqrt(np.mean(ref**2)))
    orders = -np.diff(np.log2(errors))
    assert np.all(np.abs(orders - 2.0) <= 0.3), (errors, orders)
    assert errors[-1] < 1e-4
    # the residual forces are reported with the outputs
    assert res.output_names[-4:] == tuple(f"residual_force_{c}" for c in ("fl", "fr", "rl", "rr"))


def test_linear_characteristics_given_as_tables_change_nothing():
    # A table through the origin with one slope is a linear spring: same result as the number.
    t = np.arange(1001) / 500.0
    lin = simulate_nonlinear(vehicle_template("full"), t, _sine_road(t))
    k = vehicle_template("full").values["ks_front"].rate
    table = _car(ks_front=Table((-0.2, 0.0, 0.2), (-0.2 * k, 0.0, 0.2 * k)))
    tab = simulate_nonlinear(table, t, _sine_road(t))
    assert np.abs(tab.states - lin.states).max() <= 1e-10 * np.abs(lin.states).max()
    assert isinstance(vehicle_template("full").values["cs_front"], Linear)


@pytest.mark.slow
def test_a_second_process_reuses_the_compiled_step(tmp_path):
    # numba keys its disk cache on a closure's captured values, which differ in every process
    # when one of them is a compiled function: such a step was compiled (about 7 s) and added
    # to the cache by every process. A second process must find the first one's entries.
    import os
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent(
        """
        import dataclasses
        import numpy as np
        from roadss.simulation.nonlinear import simulate_nonlinear
        from roadss.vehicle.characteristics import Bilinear
        from roadss.vehicle.files import vehicle_template
        car = vehicle_template("full")
        values = {**car.values, "cs_front": Bilinear(500.0, 1500.0)}
        t = np.arange(200) / 200.0
        road = 0.01 * np.sin(2 * np.pi * t) * np.ones((4, 1))
        simulate_nonlinear(dataclasses.replace(car, values=values), t, road)
        """
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}

    def run():
        subprocess.run([sys.executable, "-c", script], env=env, check=True, capture_output=True)
        return sorted(p.name for p in tmp_path.rglob("*.nbc"))

    first = run()
    assert any("_step" in name for name in first)
    assert run() == first
