import control
import numpy as np
import pytest

from roadss import build_model, full_car, quarter_car
from roadss.road import paper_excitation, reduced_inputs
from roadss.simulation.linear import SimulationResult, series_system, simulate, simulate_outputs


@pytest.fixture(scope="module")
def drive():
    return paper_excitation("C", speed=15.0, duration=8.0, fs=500.0, random_state=2)


@pytest.mark.parametrize("name", ["quarter", "pitch", "roll", "full"])
def test_fast_matches_lsim_to_1e9(drive, name):
    model = build_model(name)
    u = reduced_inputs(drive.inputs, name)
    ref = simulate(model, drive.time, u, method="lsim")
    fast = simulate(model, drive.time, u, method="fast")
    scale = np.abs(ref.outputs).max(axis=1)
    assert np.max(np.abs(fast.outputs - ref.outputs).max(axis=1) / scale) < 1e-9
    np.testing.assert_allclose(
        fast.states, ref.states, rtol=0, atol=1e-9 * np.abs(ref.states).max()
    )


def test_outputs_alone_match_lsim(drive):
    sys = full_car().statespace()
    ref = simulate(sys, drive.time, drive.inputs, method="lsim").outputs
    out = simulate_outputs(sys, drive.time, drive.inputs)
    assert out.shape == ref.shape
    assert np.max(np.abs(out - ref).max(axis=1) / np.abs(ref).max(axis=1)) < 1e-9
    with pytest.raises(ValueError, match="u must have shape"):
        simulate_outputs(sys, drive.time, drive.inputs[:2])
    with pytest.raises(TypeError, match="control.StateSpace"):
        simulate_outputs(full_car(), drive.time, drive.inputs)


def test_newmark_agrees_with_lsim(drive):
    # Newmark average acceleration is second order with period error (w dt)^2 / 12: at the
    # 10 Hz wheel hop and dt = 2 ms that is 1.3e-3 rad per radian, a few per cent of phase
    # drift on the wheel-hop content over the record. Tolerances: 2 % of the peak for the
    # acceleration, 1 % for deflections; halving dt must cut the error about 4x (order 2).
    model = full_car()
    ref = simulate(model, drive.time, drive.inputs, method="lsim")
    nm = simulate(model, drive.time, drive.inputs, method="newmark")
    for name, tol in (("body_acc", 0.02), ("defl_fl", 0.01), ("body_disp", 0.005)):
        err = np.abs(nm[name] - ref[name]).max() / np.abs(ref[name]).max()
        assert err < tol, (name, err)
    fine = paper_excitation("C", speed=15.0, duration=8.0, fs=1000.0, random_state=2)
    e1 = np.abs(
        simulate(model, fine.time, fine.inputs, "newmark")["defl_fl"]
        - simulate(model, fine.time, fine.inputs, "lsim")["defl_fl"]
    ).max()
    e2 = np.abs(nm["defl_fl"] - ref["defl_fl"]).max()
    assert 2.5 < e2 / e1 < 6.0


def test_result_names_dataframe_and_csv(drive, tmp_path):
    res = simulate(quarter_car(), drive.time, reduced_inputs(drive.inputs, "quarter"))
    assert isinstance(res, SimulationResult)
    assert res.outputs.shape == (len(res.output_names), drive.time.size)
    frame = res.to_dataframe()
    assert list(frame.columns[:3]) == ["time", "road", "body_disp"]
    res.to_csv(tmp_path / "sim.csv")
    assert (tmp_path / "sim.csv").read_text().startswith("time,road,body_disp")
    with pytest.raises(KeyError):
        res["nothing"]


def test_simulate_errors(drive):
    model = full_car()
    with pytest.raises(ValueError, match="method must be one of"):
        simulate(model, drive.time, drive.inputs, method="rk4")
    with pytest.raises(ValueError, match="u must have shape"):
        simulate(model, drive.time, drive.inputs[:2])
    with pytest.raises(ValueError, match="uniformly"):
        simulate(model, np.r_[0.0, 0.1, 0.3], np.zeros((4, 3)))
    with pytest.raises(ValueError, match="newmark"):
        simulate(model.statespace(), drive.time, drive.inputs, method="newmark")
    with pytest.raises(ValueError, match="NaN"):
        bad = drive.inputs.copy()
        bad[0, 5] = np.nan
        simulate(model, drive.time, bad)


def test_series_quarter_car_matches_analytic_psd():
    # Quarter car on the ISO filter: the output PSD of body_acc equals |H_car|^2 |H_road|^2
    # (one-sided unit noise) -- checked on the frequency response of the combined system.
    model = quarter_car()
    sys = series_system(model, 256e-6, 15.0)
    f = np.array([0.5, 1.0, 5.0, 10.0])
    combined = sys["body_acc", "noise"](2j * np.pi * f)
    from roadss.road import shaping_filter

    road = shaping_filter(256e-6, 15.0)(2j * np.pi * f)
    car = model.statespace()["body_acc", "road"](2j * np.pi * f)
    np.testing.assert_allclose(np.squeeze(combined), np.squeeze(road * car), rtol=1e-9)


def test_series_full_car_rear_is_delayed_front():
    # Pade cascade (24th order): phase error below 0.03 rad up to 10 Hz at 15 m/s.
    sys = series_system(full_car(), 256e-6, 15.0)
    f = np.array([1.0, 5.0, 10.0])
    resp = control.frequency_response(sys, 2 * np.pi * f).complex
    out = list(sys.output_labels)
    ratio = resp[out.index("road_rl"), 0] / resp[out.index("road_fl"), 0]
    delay = full_car().params.wheelbase / 15.0
    np.testing.assert_allclose(np.abs(ratio), 1.0, atol=1e-9)
    assert np.all(np.abs(np.angle(ratio * np.exp(2j * np.pi * f * delay))) < 0.03)
    assert sys.input_labels == ["noise_left", "noise_right"]
