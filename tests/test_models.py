import dataclasses

import control
import numpy as np
import pytest

from roadss import FullCarParams, QuarterCarParams, build_model, full_car, quarter_car

MODELS = ["quarter", "pitch", "roll", "full"]


@pytest.mark.parametrize("name", MODELS)
def test_matrices_symmetric_and_definite(name):
    m = build_model(name)
    M, C, K = m.mass_matrix, m.damping_matrix, m.stiffness_matrix
    for X in (M, C, K):
        np.testing.assert_allclose(X, X.T, rtol=0, atol=1e-9)
    assert np.linalg.eigvalsh(M).min() > 0
    assert np.linalg.eigvalsh(K).min() > 0  # tyres ground every coordinate
    assert np.linalg.eigvalsh(C).min() > -1e-9 * np.abs(C).max()  # dampers: semi-definite


def test_full_car_matches_papers_printed_entries_that_are_not_typos():
    # Source: the paper's Appendix A.1.2, entries with the paper's sign convention for the
    # lever arms; our roll is positive left-up, our y = +b2 for left corners.
    p = FullCarParams()
    K = full_car(p).stiffness_matrix
    assert K[0, 0] == pytest.approx(2 * p.ks_front + 2 * p.ks_rear)
    assert K[1, 1] == pytest.approx(
        2 * p.ks_front * p.a1**2 + 2 * p.ks_rear * p.a2**2
    )  # k33 (pitch)
    assert K[2, 2] == pytest.approx((p.b1**2 + p.b2**2) * (p.ks_front + p.ks_rear))  # k22 (roll)
    assert abs(K[0, 1]) == pytest.approx(abs(2 * p.a2 * p.ks_rear - 2 * p.a1 * p.ks_front))  # k13
    # The paper prints K(6,6) = k_f + k_tr; the rear wheel carries k_r.
    assert K[5, 5] == pytest.approx(p.ks_rear + p.kt_rear)


@pytest.mark.parametrize("name", MODELS)
def test_constant_road_raise_lifts_everything_and_leaves_deflections_zero(name):
    # Static equilibrium: with every road input raised by h, every coordinate rises by h.
    sys = build_model(name).statespace()
    dc = np.atleast_2d(control.dcgain(sys)) @ np.ones(sys.ninputs)
    outputs = dict(zip(sys.output_labels, dc))
    for label, value in outputs.items():
        if (
            label.startswith(("defl", "tyre_defl"))
            or label.endswith(("_acc", "_vel"))
            or label in ("pitch", "roll")
        ):
            assert abs(value) < 1e-9, label
        elif label == "body_disp":
            assert value == pytest.approx(1.0, abs=1e-9)


def test_left_right_symmetric_car_responds_symmetrically():
    p = FullCarParams(b1=0.725, b2=0.725)
    sys = full_car(p).statespace()
    t = np.linspace(0, 5, 1001)
    rng = np.random.default_rng(0)
    left = np.cumsum(rng.standard_normal(t.size)) * 1e-4
    right = np.cumsum(rng.standard_normal(t.size)) * 1e-4
    a = control.forced_response(sys, t, np.vstack([left, right, left, right]))
    b = control.forced_response(sys, t, np.vstack([right, left, right, left]))
    ya = dict(zip(sys.output_labels, a.outputs))
    yb = dict(zip(sys.output_labels, b.outputs))
    np.testing.assert_allclose(ya["defl_fl"], yb["defl_fr"], atol=1e-12)
    np.testing.assert_allclose(ya["roll"], -yb["roll"], atol=1e-12)
    np.testing.assert_allclose(ya["body_acc"], yb["body_acc"], atol=1e-10)
    # Identical left and right tracks: no roll at all.
    c = control.forced_response(sys, t, np.vstack([left, left, left, left]))
    assert np.abs(dict(zip(sys.output_labels, c.outputs))["roll"]).max() < 1e-12


def test_quarter_car_undamped_frequencies_closed_form():
    # Closed form of the undamped 2-DOF system: w^4 - (a + b + c) w^2 + a c = 0 with
    # a = ks/ms, b = ks/mu, c = kt/mu.
    p = QuarterCarParams(cs=0.0)
    from roadss import modal_analysis

    res = modal_analysis(quarter_car(p))
    a, b, c = p.ks / p.ms, p.ks / p.mu, p.kt / p.mu
    s = a + b + c
    w2 = np.array([(s - np.sqrt(s * s - 4 * a * c)) / 2, (s + np.sqrt(s * s - 4 * a * c)) / 2])
    np.testing.assert_allclose(res.undamped_hz, np.sqrt(w2) / (2 * np.pi), rtol=1e-10)
    np.testing.assert_allclose(res.damping_ratio, 0.0, atol=1e-10)


def test_named_signals():
    sys = full_car().statespace()
    assert sys.input_labels == ["road_fl", "road_fr", "road_rl", "road_rr"]
    for name in (
        "body_disp",
        "body_vel",
        "body_acc",
        "pitch",
        "pitch_acc",
        "roll",
        "roll_acc",
        "defl_fl",
        "tyre_defl_rr",
        "wheel_acc_rl",
    ):
        assert name in sys.output_labels
    assert quarter_car().statespace().input_labels == ["road"]
    assert build_model("pitch").input_names == ("road_front", "road_rear")
    assert build_model("roll").input_names == ("road_left", "road_right")


def test_deflection_sign_convention():
    # Front-left corner raised: body corner moves up less than the wheel -> negative deflection
    # at first (compression), tyre compressed (wheel below road).
    sys = full_car().statespace()
    t = np.linspace(0, 0.05, 501)
    u = np.zeros((4, t.size))
    u[0] = 0.01
    out = dict(zip(sys.output_labels, control.forced_response(sys, t, u).outputs))
    assert out["defl_fl"][-1] < 0
    assert out["tyre_defl_fl"][100] < 0  # t = 10 ms: the wheel has not yet caught up
    assert out["roll"][-1] > 0  # left side up
    assert out["pitch"][-1] > 0  # nose up


def test_build_model_rejects_unknown_and_wrong_params():
    with pytest.raises(ValueError, match="model must be one of"):
        build_model("bus")
    with pytest.raises(TypeError, match="FullCarParams"):
        full_car(QuarterCarParams())


def test_mass_variant_lowers_body_frequency():
    from roadss import modal_analysis

    nominal = modal_analysis(quarter_car()).damped_hz[0]
    heavy = modal_analysis(quarter_car(dataclasses.replace(QuarterCarParams(), ms=350))).damped_hz[
        0
    ]
    assert heavy < nominal
