"""The wheelbase-preview smoother: transfer functions, the blend, and what the delay buys."""

import control
import numpy as np
import pytest

from roadss import full_car
from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.filter.augment import augment
from roadss.filter.preview import blend_ends, memory_time, preview_roads_varying, road_transfer
from roadss.filter.steady_state import SteadyStateFilter
from roadss.io.sensors import observation_set
from roadss.simulation.drives import simulate_drive
from roadss.vehicle import build_model

V, FS = 20.0, 200.0


def band_macs(estimate, roads, fs=FS, speed=V):
    return np.array(
        [mac(band_limit(e, fs, speed), band_limit(r, fs, speed)) for e, r in zip(estimate, roads)]
    )


def accelerating_drive(fs, duration, seed):
    """The paper's car accelerating from 8 to 22 m/s over class C, SNR 20 dB: the speed per
    sample, the wheel excitation and the full-car observations."""
    from roadss import full_car
    from roadss.io.sensors import SensorData
    from roadss.road import paper_excitation
    from roadss.simulation.linear import simulate

    t = np.arange(int(duration * fs) + 1) / fs
    v = 8.0 + 14.0 * t / t[-1]
    exc = paper_excitation("C", speed=v, fs=fs, random_state=seed)
    sensors = SensorData.from_simulation(simulate(full_car(), exc.time, exc.inputs), speed=v)
    return v, exc, observation_set(sensors.with_noise(20.0, random_state=seed + 1), "full")


@pytest.mark.parametrize("name", ["full", "pitch"])
def test_transfer_is_python_controls_frequency_response(name):
    model = build_model(name)
    names = model.output_matrices()[0]
    sensors = [n for n in names if n.startswith(("defl", "body_acc"))]
    omega = np.array([0.5, 3.0, 10.0, 40.0, 120.0])
    T = road_transfer(model, sensors, omega)
    sys = model.statespace()
    rows = [list(sys.output_labels).index(s) for s in sensors]
    reference = np.moveaxis(sys(1j * omega)[rows], -1, 0)  # (n_freq, n_outputs, n_inputs)
    # to rounding per frequency, relative to the matrix's norm (its entries span up to six
    # decades): both solve (j omega I - A) X = B, whose conditioning bounds the error by
    # n eps cond (times 10 for the constants; measured: at most 2 % of the bound)
    n = sys.A.shape[0]
    for got, want, w in zip(T, reference, omega):
        cond = np.linalg.cond(1j * w * np.eye(n) - sys.A)
        bound = 10 * n * np.finfo(float).eps * cond
        assert np.linalg.norm(got - want) <= bound * np.linalg.norm(want), w


def test_blend_keeps_the_exact_ends_and_the_long_wavelengths():
    rng = np.random.default_rng(0)
    n = 4000
    ends = np.cumsum(rng.standard_normal((2, n)), axis=1) * 1e-3
    interior = ends + 1e-3 * rng.standard_normal((2, n)) + 0.05  # another estimate, offset
    out, coarse, _ = blend_ends(interior, ends, FS, (0.4, None))
    np.testing.assert_array_equal(coarse, out)  # no decimation: the same blend
    first = slice(0, int(FS))  # the first second is the exact smoother's
    np.testing.assert_array_equal(out[:, first], ends[:, first])
    np.testing.assert_array_equal(out[:, -int(FS) :], ends[:, -int(FS) :])
    middle = slice(int(3 * FS), n - int(3 * FS))
    # in the middle: the interior's short wavelengths, the ends' level (no 0.05 offset left)
    assert np.abs((out - ends)[:, middle].mean(axis=1)).max() < 1e-4
    assert np.std((out - interior)[:, middle] + 0.05) < 0.5e-3


@pytest.fixture(scope="module")
def drive():
    from roadss.identify import scaled_vehicle
    from roadss.vehicle import vehicle_template

    car = scaled_vehicle(
        vehicle_template("full"), {"mu_rear": 1.2, "kt_rear": 0.8, "ks_front": 1.1, "payload": 1.2}
    )
    return car, simulate_drive(car, "C", 12, speed=V, duration=60.0, fs=FS, snr_db=20.0)


def test_the_delay_helps_every_wheel(drive):
    """The rear wheels' road is the front wheels' a wheelbase later: using it lifts the rear
    wheels (0.990-0.991 to 0.995-0.997 measured on several random cars) and the front ones
    (0.996-0.997 to 0.997-0.998). The independent-roads model is the less true one, so the
    preview must not lose on any wheel (0.0005 allowed for the ends' crossfade)."""
    car, d = drive
    obs = observation_set(d.sensors, "full")
    plain = KalmanRoadEstimator("full", vehicle=car, preview=False).fit(obs, V)
    ahead = KalmanRoadEstimator("full", vehicle=car).fit(obs, V)
    before, after = band_macs(plain.road_, d.roads), band_macs(ahead.road_, d.roads)
    assert np.all(after > before - 0.0005)
    # the rear wheels gain most. Regression guard: 0.9897, 0.9911 -> 0.9958, 0.9969 measured
    # on this car (gains 0.0058-0.0061)
    assert after[2:].min() > before[2:].min() + 0.002
    assert ahead.road_.shape == plain.road_.shape
    # the preview replaces the roads only: the car's states are the exact smoother's, and so
    # are the roads' ends, which the blend keeps (blend_ends); the same passes, so equal to
    # rounding (a change of the road level or of the noise covariance would move them far more)
    rows = ahead.states_.shape[0] - 4
    car_states = np.abs(plain.states_[:rows]).max(axis=1, keepdims=True)
    assert np.all(np.abs(ahead.states_[:rows] - plain.states_[:rows]) <= 1e-9 * car_states)
    half = int(FS) // 2
    for ends in (slice(0, half), slice(-half, None)):
        np.testing.assert_allclose(
            ahead.road_[:, ends], plain.road_[:, ends], rtol=0, atol=1e-9 * np.ptp(plain.road_)
        )


def test_varying_speed_is_solved_by_conjugate_gradients():
    """8 to 22 m/s over 60 s: the rear wheels read the front wheels' road at their own distance.
    Regression guard: 0.9968-0.9971 per wheel without the preview, 0.9980-0.9985 with it
    measured (gains 0.0009-0.0017), each wheel must gain 0.0005."""
    v, exc, obs = accelerating_drive(FS, 60.0, 3)
    plain = KalmanRoadEstimator("full", preview=False).fit(obs, v)
    ahead = KalmanRoadEstimator("full").fit(obs, v)
    before = band_macs(plain.road_, exc.inputs, speed=v.mean())
    after = band_macs(ahead.road_, exc.inputs, speed=v.mean())
    assert np.all(after > before + 0.0005), (before, after)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_a_stretch_cut_from_a_drive_starts_with_the_car_in_motion(seed):
    """A record cut 20 s into a drive (8 to 22 m/s, 20 dB) finds the car in motion. Solved with
    the car's memory before it, its first 1-6 s must agree with the whole drive's solution
    there within the whole drive's own error against the truth (measured: 0.8-2 % of the road's
    band rms apart, the error 2.8-3.5 %); solved from rest they were 5.7-16 % apart."""
    v, exc, obs = accelerating_drive(FS, 60.0, seed)
    est = KalmanRoadEstimator("full", preview=False).fit(obs, v)
    model, mean = full_car(), float(v.mean())
    ss = SteadyStateFilter(augment(model, obs.names, FS, mean, est.gd_n0_), est.R_)
    z = np.asarray(obs.signals) - ss.smooth_stationary(obs.signals, trend=1)[3]
    args = (est.gd_n0_, est.R_, model.params.wheelbase, 0.011, 40.0)
    whole = preview_roads_varying(model, obs.names, z, FS, v, *args)
    cut = int(20 * FS)
    part = preview_roads_varying(model, obs.names, z[:, cut:], FS, v[cut:], *args)

    def early_band_rms(x):  # 1-50 m, in the cut record's first 1-6 s
        return np.sqrt(np.mean(band_limit(x, FS, mean)[:, int(FS) : int(6 * FS)] ** 2))

    apart = early_band_rms(part - whole[:, cut:])
    error = early_band_rms(whole[:, cut:] - exc.inputs[:, cut:])
    assert apart < error, (apart, error)


def test_the_memory_is_the_slowest_modes_decay_to_one_percent():
    """ln(100) / sigma, sigma the smallest decay rate of python-control's poles of the car."""
    model = full_car()
    sigma = np.min(-np.real(control.poles(model.statespace())))
    assert memory_time(model) == pytest.approx(np.log(100.0) / sigma, rel=1e-9)
    assert memory_time(model, decay=0.1) == pytest.approx(np.log(10.0) / sigma, rel=1e-9)
    with pytest.raises(ValueError, match="decay"):
        memory_time(model, decay=1.5)


def test_the_two_solvers_agree_at_constant_speed(drive):
    from roadss.filter.augment import augment
    from roadss.filter.preview import preview_roads, preview_roads_varying
    from roadss.filter.steady_state import SteadyStateFilter

    car, d = drive
    obs = observation_set(d.sensors, "full")
    est = KalmanRoadEstimator("full", vehicle=car, preview=False).fit(obs, V)
    model = build_model("full", car.params())
    ss = SteadyStateFilter(augment(model, obs.names, FS, V, est.gd_n0_), est.R_)
    z = np.asarray(obs.signals) - ss.smooth_stationary(obs.signals, trend=1)[3]
    args = (est.gd_n0_, est.R_, car.params().wheelbase, 0.011, 80.0)
    closed = preview_roads(model, obs.names, z, FS, V, *args)
    # the car's transfer computed beforehand gives the same roads
    from roadss.filter.preview import preview_transfer

    transfer = preview_transfer(model, obs.names, z.shape[1], FS, V, args[2], args[4])
    given = preview_roads(model, obs.names, z, FS, V, *args, transfer=transfer)
    np.testing.assert_array_equal(given, closed)
    iterated = preview_roads_varying(model, obs.names, z, FS, np.full(z.shape[1], V), *args)
    middle = slice(int(3 * FS), -int(3 * FS))
    # the same estimate in the band (their priors differ only in how the record is extended)
    np.testing.assert_allclose(
        band_macs(iterated[:, middle], d.roads[:, middle]),
        band_macs(closed[:, middle], d.roads[:, middle]),
        atol=5e-4,
    )


def test_no_preview_for_short_records(drive):
    car, d = drive
    short = observation_set(d.sensors, "full")
    cut = type(short)(short.model, short.time[:1000], short.signals[:, :1000], short.names)
    a = KalmanRoadEstimator("full", vehicle=car).fit(cut, V)
    b = KalmanRoadEstimator("full", vehicle=car, preview=False).fit(cut, V)
    np.testing.assert_array_equal(a.road_, b.road_)


def test_the_varying_speed_preview_is_solved_at_a_lower_rate():
    """At 1 kHz the varying-speed preview is solved at 200 Hz (its roads stop at twice the
    preview band's top, 60 Hz at the mean 15 m/s) and blended there: the band MAC per wheel
    must equal the full-rate solve's within 2e-4 (within 1e-5 measured on 100 s drives at
    500 Hz and 1 kHz, in a fifth of the time)."""
    from roadss import full_car
    from roadss.filter.augment import augment
    from roadss.filter.preview import blend_ends, preview_roads_varying
    from roadss.filter.road_smoother import RoadSmoother
    from roadss.filter.steady_state import SteadyStateFilter
    from roadss.vehicle.files import linear_vehicle

    fs = 1000.0
    v, exc, obs = accelerating_drive(fs, 30.0, 5)
    est = KalmanRoadEstimator("full", preview=False).fit(obs, v)
    model, mean = full_car(), float(v.mean())
    band = (est.class_band[0] * mean, 2 * est.class_band[1] * mean)
    args = (est.gd_n0_, est.R_, model.params.wheelbase)
    ss = SteadyStateFilter(augment(model, obs.names, fs, mean, est.gd_n0_), est.R_)
    z = np.asarray(obs.signals) - ss.smooth_stationary(obs.signals, trend=1)[3]
    full = preview_roads_varying(model, obs.names, z, fs, v, *args, 0.011, 2 * band[1])
    car = linear_vehicle(model.params)
    run, q, f_max = RoadSmoother("full")._preview(car, obs.names, fs, v, z.shape[1])
    assert (q, f_max) == (5, 2 * band[1])
    low = run(z, *args[:2])
    assert low.shape == (full.shape[0], -(-full.shape[1] // q))
    got = blend_ends(low, est.road_, fs, band, factor=q, f_pass=f_max)[0]
    ref = blend_ends(full, est.road_, fs, band)[0]
    assert got.shape == ref.shape
    got, ref = (band_macs(r, exc.inputs, fs=fs, speed=mean) for r in (got, ref))
    np.testing.assert_allclose(got, ref, atol=2e-4)


def test_a_decimated_interior_gives_the_full_rate_blend():
    """The blend of an interior solved at a quarter of the rate equals the full-rate blend
    where the interior's content lies (3-15 Hz, deep in the band) and away from the ends:
    within the resampling filters' ripple, 1e-4 each way (roadss.core.resampling.ATTENUATION_DB),
    of that content. (Nearer the ends the blend's filters start from the record's ends at two
    rates: measured 5e-3 of the content at 2 s, 2e-4 at 4 s.)"""
    from roadss.core.resampling import decimate

    rng = np.random.default_rng(4)
    fs, n, q, f_pass = 1000.0, 20000, 4, 80.0
    t = np.arange(n) / fs
    ends = np.cumsum(rng.standard_normal((2, n)), axis=1) * 1e-4
    content = sum(np.sin(2 * np.pi * f * t + p) for f, p in ((3.0, 0.3), (7.0, 1.0), (15.0, 2.0)))
    interior = ends + 1e-3 * content + 0.05
    band = (0.4, 40.0)
    full, _, _ = blend_ends(interior, ends, fs, band)
    coarse_interior = decimate(interior, q, fs, f_pass)
    blend, coarse, _ = blend_ends(coarse_interior, ends, fs, band, factor=q, f_pass=f_pass)
    assert blend.shape == full.shape and coarse.shape == (2, n // q)
    middle = slice(int(5 * fs), n - int(5 * fs))
    coarse_middle = slice(middle.start // q, middle.stop // q)
    scale = 1e-3 * np.abs(content).max()
    assert np.abs(blend - full)[:, middle].max() < 2e-4 * scale
    # the coarse blend is the full-rate one decimated (the ends' content above f_pass goes)
    reference = decimate(full, q, fs, f_pass)
    assert np.abs(coarse - reference)[:, coarse_middle].max() < 2e-4 * scale
    # the first second is the exact smoother's, but for the interpolation filter's reach
    np.testing.assert_array_equal(blend[:, : int(fs) - 50], ends[:, : int(fs) - 50])
    # a function of the coarse blend, run on the worker meanwhile, sees it and changes nothing
    again, coarse_again, seen = blend_ends(
        coarse_interior, ends, fs, band, factor=q, f_pass=f_pass, on_coarse=np.copy
    )
    np.testing.assert_array_equal(seen, coarse)
    np.testing.assert_array_equal(coarse_again, coarse)
    np.testing.assert_allclose(again, blend, rtol=0, atol=1e-15 * np.abs(blend).max())


def test_per_bin_solve_is_lapacks():
    # one and two tracks by Cramer's rule, more by LAPACK: the same solutions of Hermitian
    # positive definite systems (the preview's normal equations), to rounding
    from roadss.filter.preview import _solve_per_bin

    rng = np.random.default_rng(2)
    for k in (1, 2, 3):
        G = rng.standard_normal((50, k, k)) + 1j * rng.standard_normal((50, k, k))
        A = G @ np.conj(np.swapaxes(G, 1, 2)) + 0.1 * np.eye(k)
        b = rng.standard_normal((50, k)) + 1j * rng.standard_normal((50, k))
        ref = np.linalg.solve(A, b[:, :, None])[:, :, 0]
        np.testing.assert_allclose(_solve_per_bin(A, b), ref, rtol=1e-10, atol=1e-12)


def test_the_delay_factor_is_the_mean_of_the_delays_phasors():
    """Closed forms: one delay d gives its own phasor, delays d1 and d2 in equal shares the mean
    of their phasors, within the binning's phase error (bins a quarter sample wide: |theta| / 8
    at most) and the linear interpolation's between the 2048 frequencies it is computed at
    ((step d_max)^2 / 8, step the frequencies' spacing)."""
    from roadss.filter.preview import _delay_factor

    theta = np.linspace(0.0, np.pi, 501)
    step = np.pi / 2047

    def interpolation(d_max):
        return (step * d_max) ** 2 / 8

    one = _delay_factor(np.full(300, 41.3), theta)
    assert np.all(np.abs(one - np.exp(-1j * 41.3 * theta)) <= interpolation(41.3) + 1e-12)
    mixed = _delay_factor(np.r_[np.full(200, 30.0), np.full(200, 45.0)], theta)
    want = 0.5 * (np.exp(-30j * theta) + np.exp(-45j * theta))
    assert np.all(np.abs(mixed - want) <= theta / 8 + interpolation(45.0) + 1e-12)


def test_moving_pieces_are_the_stretches_at_half_the_median_speed():
    from roadss.filter.preview import moving_pieces

    fs = 10.0
    assert moving_pieces(np.full(300, 12.0), fs) == [slice(0, 300)]
    v = np.r_[np.full(200, 20.0), np.full(50, 0.0), np.full(150, 18.0), np.full(30, 2.0)]
    v = np.r_[v, np.full(80, 15.0)]  # the last stretch, 8 s, is too short
    assert np.median(v) == 18.0
    assert moving_pieces(v, fs) == [slice(0, 200), slice(250, 400)]
    assert moving_pieces(v, fs, min_duration=8.0)[-1] == slice(430, 510)


def stop_and_go_drive(seed, duration=120.0):
    """The paper's car between 2 and 22 m/s on class C, stopping twice to a crawl of 0.5 m/s
    (20 dB): the speed, the wheel excitation and the full-car observations."""
    from roadss import full_car
    from roadss.io.sensors import SensorData
    from roadss.road import paper_excitation
    from roadss.simulation.linear import simulate

    t = np.arange(int(duration * FS) + 1) / FS
    v = np.maximum(12.0 + 10.0 * np.cos(4 * np.pi * t / duration), 0.5)
    exc = paper_excitation("C", speed=v, fs=FS, random_state=seed)
    sensors = SensorData.from_simulation(simulate(full_car(), exc.time, exc.inputs), speed=v)
    return v, exc, observation_set(sensors.with_noise(20.0, random_state=seed + 1), "full")


@pytest.mark.parametrize("seed", [3, 4])
def test_stop_and_go_previews_each_stretch_between_the_stops(seed):
    """Between the stops each stretch is previewed on its own; at a crawl the roads are the
    exact smoother's, to rounding. Regression guard: on the samples at 8 m/s or more, band MAC
    0.9913-0.9974 without the preview and 0.9932-0.9987 with it (gains 0.0006-0.0019 per wheel,
    the whole record solved at once gave the same in four times the time): each wheel must gain
    0.0003."""
    from roadss.filter.preview import moving_pieces

    v, exc, obs = stop_and_go_drive(seed)
    plain = KalmanRoadEstimator("full", preview=False).fit(obs, v)
    ahead = KalmanRoadEstimator("full").fit(obs, v)
    moving = v >= 8.0
    before = band_macs(plain.road_[:, moving], exc.inputs[:, moving], speed=v.mean())
    after = band_macs(ahead.road_[:, moving], exc.inputs[:, moving], speed=v.mean())
    assert np.all(after > before + 0.0003), (before, after)
    pieces = moving_pieces(v, FS)
    assert len(pieces) == 3  # two stops
    crawl = np.flatnonzero(v <= 1.0)
    np.testing.assert_allclose(
        ahead.road_[:, crawl], plain.road_[:, crawl], rtol=0, atol=1e-9 * np.ptp(plain.road_)
    )
