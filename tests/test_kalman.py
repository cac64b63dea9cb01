import numpy as np
import pytest
from scipy import integrate, linalg, signal

import roadss
from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.filter import SteadyStateFilter, augment, filterpy_filter, noise_floor
from roadss.filter.steady_state import _riccati_doubling, steady_state_covariance
from roadss.io.sensors import observation_set
from roadss.road import class_gd_n0, paper_excitation, reduced_inputs
from roadss.simulation.linear import simulate
from roadss.simulation.scenario import DriveSettings, drive

FS, V = 200.0, 15.0
CFG = DriveSettings(duration=40.0, fs=FS, speed=V)


def _band_mac(truth, est):
    truth = truth - truth.mean(axis=-1, keepdims=True)
    est = est - est.mean(axis=-1, keepdims=True)
    return mac(band_limit(truth, FS, V), band_limit(est, FS, V))


def test_van_loan_process_noise_matches_numerical_integral():
    # Qd = int_0^dt e^{A s} G Qc G^T e^{A^T s} ds with Qc = 1/2, by adaptive quadrature.
    aug = augment(roadss.quarter_car(), ("defl", "body_acc"), FS, V, class_gd_n0("C"))
    model = roadss.quarter_car()
    A, B = model.state_matrices()
    alpha, beta = 2 * np.pi * 0.011 * V, 2 * np.pi * 0.1 * np.sqrt(class_gd_n0("C") * V)
    Aa = np.block([[A, B], [np.zeros((1, 4)), np.array([[-alpha]])]])
    G = np.vstack([np.zeros((4, 1)), [[beta]]])
    Qd, _ = integrate.quad_vec(
        lambda s: linalg.expm(Aa * s) @ G @ G.T @ linalg.expm(Aa.T * s) * 0.5,
        0,
        1 / FS,
        epsabs=0,
        epsrel=1e-12,
    )
    # quad_vec's error (epsrel 1e-12) is relative to the norm of the whole matrix, whose
    # entries span ten decades: compared relative to that norm (measured: 5e-16 of it)
    np.testing.assert_allclose(aug.Q, Qd, rtol=0, atol=1e-10 * np.abs(Qd).max())
    # F two ways (Van Loan's block exponential, the plain one): its entries span 19 decades,
    # and an exponential's rounding is relative to its norm (measured: 1 eps of it)
    F = linalg.expm(Aa / FS)
    np.testing.assert_allclose(aug.F, F, rtol=0, atol=1e-13 * np.abs(F).max())


def test_road_state_stationary_variance():
    # The road state alone is an OU process: stationary variance beta^2 / (4 alpha).
    aug = augment(roadss.full_car(), ("body_acc",), FS, V, 64e-6)
    P = linalg.solve_discrete_lyapunov(aug.F, aug.Q)
    alpha, beta = 2 * np.pi * 0.011 * V, 2 * np.pi * 0.1 * np.sqrt(64e-6 * V)
    np.testing.assert_allclose(np.diag(P)[aug.road_index], beta**2 / (4 * alpha), rtol=1e-6)


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_dare_and_doubling_agree_and_solve_the_riccati_equation(model):
    m = roadss.build_model(model)
    sensors = (
        ("defl", "body_acc")
        if model == "quarter"
        else ("defl_fl", "defl_fr", "defl_rl", "defl_rr", "body_acc")
    )
    aug = augment(m, sensors, FS, V, class_gd_n0("C"))
    R = np.diag(np.full(len(sensors), 1e-6))
    P = steady_state_covariance(aug, R)
    F, H, Q = aug.F, aug.H, aug.Q
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    residual = F @ (P - K @ H @ P) @ F.T + Q - P
    assert np.linalg.norm(residual) < 1e-8 * np.linalg.norm(P)
    Pd = _riccati_doubling(F, H, Q, R)
    assert np.linalg.norm(Pd - P) < 1e-5 * np.linalg.norm(P)


@pytest.fixture(scope="module")
def noisy_drive():
    sensors, inputs = drive("C", 21, CFG)
    return sensors.with_noise(10.0, random_state=3), inputs


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_fast_path_equals_filterpy(noisy_drive, model):
    # Same gains from the first sample (filterpy starts from the steady-state posterior):
    # the two must agree to rounding, 1e-8 relative (we see ~1e-11).
    sensors, _ = noisy_drive
    obs = observation_set(sensors, model)
    aug = augment(roadss.build_model(model), obs.names, FS, V, class_gd_n0("C"))
    R = np.diag(np.maximum(noise_floor(obs.signals, FS), 1e-3 * obs.signals.var(axis=1)))
    ss = SteadyStateFilter(aug, R)
    xf = ss.filter(obs.signals)
    xs = ss.smooth(xf)
    ref_f, ref_s, _ = filterpy_filter(aug, R, obs.signals, ss.P_post)
    assert np.abs(xf - ref_f).max() <= 1e-8 * np.abs(ref_f).max()
    assert np.abs(xs - ref_s).max() <= 1e-8 * np.abs(ref_s).max()


def test_observer_system_runs_the_causal_filter(noisy_drive):
    # The fitted causal estimator as a discrete python-control system: its forced response from
    # rest to the (detrended) measurements must be the estimator's road, to rounding.
    import control
    from scipy import signal

    sensors, _ = noisy_drive
    obs = observation_set(sensors, "full")
    est = KalmanRoadEstimator("full", smoother=False).fit(obs, V)
    sysd = est.observer_
    assert isinstance(sysd, control.StateSpace) and sysd.dt == pytest.approx(1 / FS)
    assert list(sysd.input_labels) == list(obs.names) and list(sysd.output_labels) == list(
        est.road_names_
    )
    z = signal.detrend(obs.signals, axis=1, type="linear")
    road = control.forced_response(sysd, U=z).outputs
    assert np.abs(road - est.road_).max() <= 1e-9 * np.abs(est.road_).max()
    assert np.all(np.abs(np.linalg.eigvals(sysd.A)) < 1)  # a stable filter


def test_fast_path_equals_filterpy_after_the_transient():
    # From an uninformed start (stationary covariance) filterpy's gain converges to the
    # steady-state one. Measured: 2e-4 at 20 s, 6e-8 at 60 s, 4e-10 at 80 s (100 Hz); the
    # issue's 1e-8 must hold from 80 s on.
    exc = paper_excitation("C", speed=V, duration=100.0, fs=100.0, random_state=4)
    res = simulate(roadss.quarter_car(), exc.time, reduced_inputs(exc.inputs, "quarter"))
    z = np.vstack([res["defl"], res["body_acc"]])
    z = z + 0.1 * z.std(axis=1, keepdims=True) * np.random.default_rng(0).standard_normal(z.shape)
    aug = augment(roadss.quarter_car(), ("defl", "body_acc"), 100.0, V, class_gd_n0("C"))
    R = np.diag(0.01 * z.var(axis=1))
    ss = SteadyStateFilter(aug, R)
    xf = ss.filter(z)
    ref, _, _ = filterpy_filter(
        aug, R, z, linalg.solve_discrete_lyapunov(aug.F, aug.Q), smooth=False
    )
    late = exc.time >= 80.0
    assert np.abs(xf[:, late] - ref[:, late]).max() <= 1e-8 * np.abs(ref).max()


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_stationary_start_equals_filterpy_from_the_stationary_covariance(noisy_drive, model):
    # The constant-gain smoother with the start's posterior mean is the exact smoother: it must
    # equal filterpy's time-varying filter and RTS smoother started from the stationary
    # covariance, states and log-likelihood, to rounding (1e-8 of the states' norm and 1e-10;
    # measured under three OpenBLAS kernels: 5e-11 to 1.7e-9, and 4e-13 to 3.5e-12).
    sensors, _ = noisy_drive
    obs = observation_set(sensors, model)
    z = signal.detrend(obs.signals, axis=1)
    aug = augment(roadss.build_model(model), obs.names, FS, V, class_gd_n0("C"))
    R = np.diag(1e-2 * z.var(axis=1))
    ss = SteadyStateFilter(aug, R)
    _, xs, ll, trend = ss.smooth_stationary(z)
    _, ref, ref_ll = filterpy_filter(aug, R, z, ss.stationary_covariance())
    assert np.abs(xs - ref).max() <= 1e-8 * np.abs(ref).max()
    assert ll == pytest.approx(ref_ll, rel=1e-10)
    assert not np.any(trend)


def _random_car_filter(rng, random_full_car):
    """The augmented model and steady-state filter of a random full car (every parameter
    x0.7-1.4) with four deflections and the body acceleration, noise levels drawn too."""
    params = random_full_car(rng, 0.7, 1.4)
    sensors = ("defl_fl", "defl_fr", "defl_rl", "defl_rr", "body_acc")
    aug = augment(roadss.build_model("full", params), sensors, FS, V, class_gd_n0("C"))
    R = np.diag(rng.uniform(0.5, 2.0, 5) * [1e-6, 1e-6, 1e-6, 1e-6, 1e-2])
    return aug, SteadyStateFilter(aug, R)


@pytest.mark.parametrize("trend", [0, 1])
def test_start_normal_matrix_equals_the_sums_of_the_innovation_responses(trend, random_full_car):
    # The start's least squares by its definition: the innovations of the filter from rest to
    # each trend term of each channel (Psi, one recurrence each) and to the start (H M^k), their
    # sums of products over the record, and Psi' S^-1 e for data e; against the closed system
    # (one quadratic sum by doubling, the right-hand side by the adjoint). A random car
    # (every parameter x0.7-1.4), 3000 samples.
    from roadss.core.recurrence import free_response

    rng = np.random.default_rng(7 + trend)
    aug, ss = _random_car_filter(rng, random_full_car)
    n, nz, N = aug.F.shape[0], 5, 3000
    M, A, C0, basis = ss._start_system(N, trend)
    Sinv = np.linalg.inv(ss.S)
    Psi = np.array(
        [ss._innovations_of(M, np.outer(np.eye(nz)[i], b)) for i in range(nz) for b in basis]
    )
    HM = np.array([free_response(M, np.eye(n)[j], N, C=aug.H) for j in range(n)])
    G = np.einsum("aik,ij,bjk->ab", HM, Sinv, HM)
    G_mc = np.einsum("aik,ij,cjk->ac", HM, Sinv, Psi)
    gram = np.einsum("cik,ij,djk->cd", Psi, Sinv, Psi)
    ref = np.block([[np.eye(n) + G @ C0, G_mc], [G_mc.T @ C0, gram]])
    assert np.abs(A - ref).max() <= 1e-9 * np.abs(ref).max()
    e = rng.standard_normal((nz, N))
    start, rhs, quadratic = ss._back(M, e, basis)
    # the entries span decades (a tiny one is the difference of large sums): the rounding of
    # 3000-term sums is bounded relative to the vector's norm, not to each entry
    for got, want in (
        (start, np.einsum("aik,ij,jk->a", HM, Sinv, e)),
        (rhs, np.einsum("cik,ij,jk->c", Psi, Sinv, e)),
    ):
        assert np.linalg.norm(got - want) <= 1e-9 * np.linalg.norm(want)
    assert quadratic == pytest.approx(np.einsum("ik,ij,jk->", e, Sinv, e), rel=1e-12)


@pytest.mark.parametrize("trend", [0, 1])
def test_the_starts_likelihood_is_the_filters(trend, random_full_car):
    # The start's log-likelihood comes from its least squares' minimum; by its definition it is
    # the Gaussian log-likelihood of the innovations of the filter from m on the measurements
    # less the fitted trends, less half of m' C0^-1 m and of log det A (the start's prior
    # term and the marginalisation). Both on a random car, offsets of 1e3 times the signals.
    rng = np.random.default_rng(11 + trend)
    aug, ss = _random_car_filter(rng, random_full_car)
    R = ss.R
    N = 4000
    z = rng.standard_normal((5, N)) * np.sqrt(np.diag(R))[:, None] * 30
    z += np.sqrt(np.diag(R))[:, None] * 3e4 * rng.standard_normal((5, 1))
    m, trends, ll = ss.start(z, trend)
    xf = ss.filter(z - trends, m)
    _, A, C0, _ = ss._start_system(N, trend)
    y = np.linalg.lstsq(C0, m, rcond=None)[0]  # m = C0 y
    _, logdet_A = np.linalg.slogdet(A)
    reference = ss.log_likelihood(z - trends, xf, m) - 0.5 * (m @ y + logdet_A)
    assert ll == pytest.approx(reference, rel=1e-9)


def test_sensor_offsets_and_drifts_do_not_change_the_road():
    # The smoother fits each channel's offset and drift with the states, so adding them (an
    # accelerometer reading gravity, a deflection sensor's zero, slow drifts) changes nothing:
    # by linearity the road must be the same to rounding (1e-6 of its range; we see 1e-8,
    # the offsets being 10^4 times the signals' scale).
    sensors, _ = drive("C", 21, CFG)
    obs = observation_set(sensors, "full")
    est = KalmanRoadEstimator("full", road_class="C").fit(obs, V)
    offsets = np.array([9.81, 0.01, -0.02, 0.015, 0.0])[:, None]
    drifts = np.array([0.002, 1e-4, 0.0, -2e-4, 5e-5])[:, None]
    z = obs.signals + offsets + drifts * obs.time
    shifted = KalmanRoadEstimator("full", road_class="C").fit(
        type(obs)(obs.model, obs.time, z, obs.names), V
    )
    assert np.abs(shifted.road_ - est.road_).max() <= 1e-6 * np.ptp(est.road_)


def test_matched_model_recovers_the_road():
    # Quarter car measured by itself (no model mismatch, no noise), after 5 s of settling: the
    # exact smoother recovers the road; what is left comes from the 40 dB noise floor it
    # assumes (noise_floor_rel) and from its ISO prior on a spectral road. Regression guard:
    # band MAC 0.99999 measured (0.9962 when the smoother started at rest and detrended).
    exc = paper_excitation("D", speed=V, duration=65.0, fs=FS, random_state=5)
    u = reduced_inputs(exc.inputs, "quarter")
    res = simulate(roadss.quarter_car(), exc.time, u)
    keep = exc.time >= 5.0
    from roadss.io.sensors import Observations

    obs = Observations(
        "quarter",
        exc.time[keep] - 5.0,
        np.vstack([res["defl"], res["body_acc"]])[:, keep],
        ("defl", "body_acc"),
    )
    est = KalmanRoadEstimator("quarter", road_class="D").fit(obs, V)
    assert _band_mac(u[:, keep], est.road_)[0] > 0.9999


def test_full_car_rts_per_wheel_and_class(noisy_drive):
    # Full-car data (SNR 10 dB on every sensor), full-car model. Regression guard: per-wheel
    # band MAC 0.970-0.982 measured. The class is the drive's own (C), found from the data.
    sensors, inputs = noisy_drive
    est = KalmanRoadEstimator("full").fit(observation_set(sensors, "full"), V)
    assert np.all(_band_mac(inputs, est.road_) > 0.95)
    assert est.road_class_ == "C"
    assert est.road_names_ == ("road_fl", "road_fr", "road_rl", "road_rr")


def test_payload_identification_finds_the_payload():
    # +40 % sprung mass and inertia, SNR 5 dB: maximum likelihood finds the true factor (1.4)
    # within 5 % (1.417 measured, standard error 0.012), and beats the nominal model.
    # Regression guards, measured with the maximum-likelihood identification: per-wheel band
    # MAC 0.978-0.980 (0.857-0.862 nominal), mean road 0.977 (0.903 nominal), mean per-wheel
    # gain 0.118, log-likelihood 972 nats above the nominal model's.
    sensors, inputs = drive("C", 5, DriveSettings(duration=60.0), 1.4)
    obs = observation_set(sensors.with_noise(5.0, random_state=2), "full")
    nominal = KalmanRoadEstimator("full").fit(obs, V)
    search = KalmanRoadEstimator("full", identify="payload").fit(obs, V)
    assert search.mass_factor_ == pytest.approx(1.4, rel=0.05)
    assert np.all(_band_mac(inputs, search.road_) > 0.9)
    assert _band_mac(inputs.mean(axis=0), search.road_.mean(axis=0)) > 0.95
    assert search.log_likelihood_ > nominal.log_likelihood_
    assert _band_mac(inputs, search.road_).mean() > _band_mac(inputs, nominal.road_).mean() + 0.05


def test_estimator_errors(noisy_drive):
    sensors, _ = noisy_drive
    obs = observation_set(sensors, "quarter")
    with pytest.raises(ValueError, match="speed"):
        KalmanRoadEstimator("quarter").fit(obs, 0.0)
    with pytest.raises(ValueError, match="backend"):
        KalmanRoadEstimator("quarter", backend="pykalman").fit(obs, V)
    with pytest.raises(ValueError, match="not outputs of the pitch model"):
        KalmanRoadEstimator("pitch").fit(obs, V)
    with pytest.raises(TypeError, match="Observations"):
        KalmanRoadEstimator("quarter").fit(obs.signals, V)
