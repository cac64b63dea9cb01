import numpy as np
import pytest

from roadss.estimate import RoadICA, integrate_twice, resolve_model
from roadss.io.sensors import observation_set
from roadss.road import reduced_inputs
from roadss.simulation.scenario import DriveSettings, drive
from roadss.workflows.reproduction import ReproductionConfig, estimate_scenario, table4

CFG = ReproductionConfig(n_seeds=1, drive=DriveSettings(duration=30.0))


def _burst(f0, t, centre=30.0, width=6.0):
    """A displacement burst that starts and ends at rest, and its exact acceleration."""
    e = np.exp(-(((t - centre) / width) ** 2))
    de = -2 * (t - centre) / width**2 * e
    dde = (-2 / width**2 + 4 * (t - centre) ** 2 / width**4) * e
    w = 2 * np.pi * f0
    s, ds, dds = np.sin(w * t), w * np.cos(w * t), -w * w * np.sin(w * t)
    return e * s, dde * s + 2 * de * ds + e * dds


def test_integrate_twice_recovers_displacement_and_applies_the_highpass():
    fs = 200.0
    t = np.arange(0, 60, 1 / fs)
    z, acc = _burst(1.3, t)
    # 1.3 Hz is 6.5x the 0.2 Hz corner: weight 1/sqrt(1 + 6.5^-8) = 1 - 3e-7; the burst's
    # spectrum (width ~0.05 Hz) stays far above the corner, so the round trip is exact to ~1e-6.
    np.testing.assert_allclose(
        integrate_twice(acc, fs, highpass_hz=0.2), z, atol=1e-5 * np.abs(z).max()
    )
    # At 0.1 Hz, half the corner, the order-4 weight is 1/sqrt(1 + 2^8) = 0.0624.
    z_low, acc_low = _burst(0.1, t, width=15.0)
    ratio = np.abs(integrate_twice(acc_low, fs, highpass_hz=0.2)).max() / np.abs(z_low).max()
    assert ratio == pytest.approx(0.0624, rel=0.25)  # the burst's spectrum spans 0.08-0.12 Hz


@pytest.fixture(scope="module")
def scenario():
    sensors, inputs = drive("C", 11, CFG.drive)
    return sensors, inputs


def test_paper_literal_variant_fails_displacement_variant_works(scenario):
    # The facts behind docs/reproduction.rst: the paper-literal observation set is a
    # convolutive mixture (regression guard: MAC 0.01 measured); with the body displacement and
    # the model-span resolution the quarter car reaches the paper's MAC (0.65, its Table 4).
    sensors, inputs = scenario
    obs = observation_set(sensors, "quarter")
    truth = reduced_inputs(inputs, "quarter")
    truth -= truth.mean(axis=1, keepdims=True)
    literal = RoadICA("quarter", variant="paper", resolution="reference", random_state=0).fit(
        obs, reference=truth
    )
    default = RoadICA("quarter", random_state=0).fit(obs)
    from roadss.core.metrics import mac

    assert mac(truth, literal.road_)[0] < 0.1
    assert mac(truth, default.road_)[0] > 0.65
    assert default.road_.shape == truth.shape and default.road_names_ == ("road",)


def test_blind_resolution_is_independent_of_ica_method(scenario):
    sensors, _ = scenario
    obs = observation_set(sensors, "pitch")
    a = RoadICA("pitch", method="robustica", random_state=0).fit(obs).road_
    b = RoadICA("pitch", method="fastica", random_state=0).fit(obs).road_
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9 * np.abs(a).max())


def test_estimator_errors(scenario):
    sensors, _ = scenario
    obs = observation_set(sensors, "roll")
    with pytest.raises(ValueError, match="reference"):
        RoadICA("roll", resolution="reference").fit(obs)
    with pytest.raises(ValueError, match="observations are for model"):
        RoadICA("pitch").fit(obs)
    with pytest.raises(ValueError, match="variant"):
        RoadICA("roll", variant="velocity").fit(obs)


def test_table4_rows_hold_paper_columns():
    rows = []
    for road in ("A", "E"):
        for model in ("quarter", "pitch", "roll"):
            rows += estimate_scenario(road, 3, model, CFG)
    table = table4(rows)
    assert len(table) == 10
    for key in (
        "road",
        "model",
        "excitation",
        "mac",
        "er",
        "ef",
        "paper_mac",
        "paper_er",
        "paper_ef",
    ):
        assert key in table[0]
    # each row is the paper's Eq. 11 on its own drive's road (one seed: the row's mean is that
    # drive's value), written out here (two evaluations of sums of products: 1e-9 relative)
    drives = {(d["road_class"], d["model"], d["excitation"]): d for d in rows}
    for r in table:
        d = drives[r["road"], r["model"], r["excitation"]]
        s, s_hat = d["truth"], d["estimate"]
        eq11 = np.dot(s, s_hat) ** 2 / (np.dot(s, s) * np.dot(s_hat, s_hat))
        assert r["mac"] == pytest.approx(eq11, rel=1e-9), r
    # beside the paper's Table 4 row of the same road, model and excitation (excitation 2 of
    # the roll model is the left road: MAC 0.49, Er 0.132, Ef 29.9 % on road E)
    last = table[-1]
    assert (last["road"], last["model"], last["excitation"]) == ("E", "roll", "left")
    assert (last["paper_mac"], last["paper_er"], last["paper_ef"]) == (0.49, 0.132, 29.9)


def test_resolve_model_matches_explicit_least_squares():
    """The normal-equation fit equals lstsq on the explicit std-weighted design matrix."""
    rng = np.random.default_rng(7)
    m, k, n_obs, n = 2, 3, 4, 2000
    sources = rng.standard_normal((k, n))
    G = (
        rng.standard_normal((m, k, n_obs, n)) * np.array([1.0, 10.0, 0.1, 3.0])[:, None]
    )  # channel units differ
    true_w = np.array([[0.0, 2.0, 0.0], [-1.5, 0.0, 0.0]])  # road 0 = 2 s1, road 1 = -1.5 s0
    Y = np.einsum("jk,jkct->ct", true_w, G)
    Y += 0.05 * Y.std(axis=1, keepdims=True) * rng.standard_normal(Y.shape)
    scale = Y.std(axis=1, keepdims=True)
    design = (G / scale).reshape(m * k, -1).T
    target = (Y / scale).ravel()
    coef, *_ = np.linalg.lstsq(design, target, rcond=None)
    _, weights, residual = resolve_model(sources, Y, G, span=True)
    # the normal equations against QR, relative to the solution's norm: its entries span four
    # decades (the true zeros fit the noise; measured: 1e-15 of the norm)
    coef = coef.reshape(m, k)
    np.testing.assert_allclose(weights, coef, rtol=0, atol=1e-9 * np.abs(coef).max())
    assert residual == pytest.approx(
        np.linalg.norm(target - design @ coef.ravel()) / np.linalg.norm(target), rel=1e-9
    )
    _, weights, residual = resolve_model(
        sources, Y, G, span=False
    )  # picks s1 for road 0, s0 for road 1
    assert np.flatnonzero(weights[0]).tolist() == [1] and np.flatnonzero(weights[1]).tolist() == [0]
    np.testing.assert_allclose(weights[[0, 1], [1, 0]], [2.0, -1.5], rtol=0.01)
    with pytest.raises(ValueError, match="at least 4 sources"):
        resolve_model(sources, Y, np.zeros((4, k, n_obs, n)))
