"""The wheelbase-preview smoother: transfer functions, the blend, and what the delay buys."""

import numpy as np
import pytest

from roadss.drive_simulation import simulate_drive
from roadss.estimate import KalmanRoadEstimator
from roadss.estimate.preview import _transfer, blend_ends
from roadss.metrics import band_limit, mac
from roadss.sensors import observation_set
from roadss.vehicle import build_model

V, FS = 20.0, 200.0


def band_macs(estimate, roads, fs=FS, speed=V):
    return np.array(
        [mac(band_limit(e, fs, speed), band_limit(r, fs, speed)) for e, r in zip(estimate, roads)]
    )


@pytest.mark.parametrize("name", ["full", "pitch"])
def test_transfer_is_python_controls_frequency_response(name):
    model = build_model(name)
    names = model.output_matrices()[0]
    sensors = [n for n in names if n.startswith(("defl", "body_acc"))]
    omega = np.array([0.5, 3.0, 10.0, 40.0, 120.0])
    T = _transfer(model, sensors, omega)
    sys = model.statespace()
    rows = [list(sys.output_labels).index(s) for s in sensors]
    reference = sys(1j * omega)  # (n_outputs, n_inputs, n_freq)
    np.testing.assert_allclose(T, np.moveaxis(reference[rows], -1, 0), rtol=1e-9, atol=1e-12)


def test_blend_keeps_the_exact_ends_and_the_long_wavelengths():
    rng = np.random.default_rng(0)
    n = 4000
    ends = np.cumsum(rng.standard_normal((2, n)), axis=1) * 1e-3
    interior = ends + 1e-3 * rng.standard_normal((2, n)) + 0.05  # another estimate, offset
    out = blend_ends(interior, ends, FS, (0.4, None))
    first = slice(0, int(FS))  # the first second is the exact smoother's
    np.testing.assert_array_equal(out[:, first], ends[:, first])
    np.testing.assert_array_equal(out[:, -int(FS) :], ends[:, -int(FS) :])
    middle = slice(int(3 * FS), n - int(3 * FS))
    # in the middle: the interior's short wavelengths, the ends' level (no 0.05 offset left)
    assert np.abs((out - ends)[:, middle].mean(axis=1)).max() < 1e-4
    assert np.std((out - interior)[:, middle] + 0.05) < 0.5e-3


@pytest.fixture(scope="module")
def drive():
    from roadss.identification import scaled_vehicle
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
    assert after[2:].min() > before[2:].min() + 0.002  # the rear wheels gain most
    assert ahead.road_.shape == plain.road_.shape
    np.testing.assert_array_equal(ahead.road_, ahead.states_[-4:])


def test_no_preview_at_varying_speed_or_for_short_records(drive):
    car, d = drive
    obs = observation_set(d.sensors, "full")
    varying = np.linspace(0.97, 1.03, obs.time.size) * V
    a = KalmanRoadEstimator("full", vehicle=car).fit(obs, varying)
    b = KalmanRoadEstimator("full", vehicle=car, preview=False).fit(obs, varying)
    np.testing.assert_array_equal(a.road_, b.road_)
    short = observation_set(d.sensors, "full")
    cut = type(short)(short.model, short.time[:1000], short.signals[:, :1000], short.names)
    a = KalmanRoadEstimator("full", vehicle=car).fit(cut, V)
    b = KalmanRoadEstimator("full", vehicle=car, preview=False).fit(cut, V)
    np.testing.assert_array_equal(a.road_, b.road_)
