"""Grey-box identification: the scale ambiguity, recovery of random cars, calibration."""

import json

import numpy as np
import pytest

from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.identify import (
    FIXED,
    free_parameters,
    identify_vehicle,
    log_likelihood,
    scaled_vehicle,
)
from roadss.identify.identification import auto_likelihood
from roadss.identify.likelihood import stationary_pieces
from roadss.io.sensors import SensorData, observation_set
from roadss.road import paper_excitation
from roadss.road.distance import distance_from_speed
from roadss.road.files import ProfileData
from roadss.road.iso8608 import class_gd_n0
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.vehicle import build_model, modal_analysis, read_vehicle, vehicle_template

V, FS = 20.0, 200.0
WHEEL_FIELDS = ("mu_front", "mu_rear", "ks_front", "ks_rear", "cs_front", "cs_rear")
TYRES = ("kt_front", "kt_rear")


def random_car(seed):
    """The paper's car with springs, dampers, tyres and wheel masses off by up to 25 % and a
    10-40 % payload."""
    rng = np.random.default_rng(seed)
    factors = dict(zip(WHEEL_FIELDS + TYRES, rng.uniform(0.75, 1.25, 8)))
    factors["payload"] = rng.uniform(1.1, 1.4)
    return scaled_vehicle(vehicle_template("full"), factors)


def band_macs(estimate, roads, speed):
    return np.array(
        [
            mac(band_limit(r_hat, FS, speed), band_limit(r, FS, speed))
            for r_hat, r in zip(estimate, roads)
        ]
    )


def reference_of(drive, speed):
    """The road under the front wheels as a profile: front axle at 0 m at the first sample."""
    t = drive.sensors.time - drive.sensors.time[0]
    return ProfileData(speed * t, {"left": drive.roads[0], "right": drive.roads[1]}, "reference")


def scan_in_standard_errors(obs, prior, p, gd, likelihood):
    """A 1-D likelihood scan of parameter ``p`` over +-3 of its standard errors: the parabola's
    maximum and its curvature's standard error, both in units of the reported one."""
    x = np.linspace(-3, 3, 13)
    scan = [
        log_likelihood(
            obs,
            V,
            scaled_vehicle(prior, {p.name: (p.value + xi * p.standard_error) / p.prior}),
            gd,
            likelihood=likelihood,
        )
        for xi in x
    ]
    a, b, _ = np.polyfit(x, scan, 2)
    return -b / (2 * a), np.sqrt(-1 / (2 * a))


@pytest.fixture(scope="module")
def drives():
    """Three random cars, each on a 60 s class C drive at 20 dB."""
    out = []
    for seed in (11, 12, 13):
        car = random_car(seed)
        drive = simulate_drive(car, "C", seed, speed=V, duration=60.0, fs=FS, snr_db=20.0)
        out.append((car, drive))
    return out


def test_scaling_the_whole_car_leaves_the_likelihood_unchanged():
    car = vehicle_template("full")
    drive = simulate_drive(car, "C", 4, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    fields = [n for n in car.values if n not in ("a1", "a2", "b1", "b2")]
    bigger = scaled_vehicle(car, {n: 1.3 for n in fields})
    base = log_likelihood(obs, V, car)
    # the same equations of motion divided by 1.3: equal to rounding (2e-9 nats measured)
    assert log_likelihood(obs, V, bigger) == pytest.approx(base, abs=1e-6)
    # while 1 % on the sprung mass alone is seen. Regression guard: 3.8 nats measured (17.6 for
    # -1 %: on this drive the payload's maximum lies at +0.35 %, standard error 0.22 %)
    assert base - log_likelihood(obs, V, scaled_vehicle(car, {"ms": 1.01})) > 1.0
    # and freeing every parameter is refused with the reason
    with pytest.raises(ValueError, match="scale undetermined"):
        free_parameters("full", ["payload", "mu_front", "mu_rear", *WHEEL_FIELDS[2:], *TYRES])


def test_free_parameter_choices():
    assert free_parameters("full", "none") == ()
    assert free_parameters("full", "payload") == ("payload",)
    everything = free_parameters("full", "all")
    assert everything[0] == "payload" and FIXED["full"] not in everything
    assert set(everything) == {"payload", "mu_rear", *WHEEL_FIELDS[2:], *TYRES}
    assert free_parameters("quarter", "all") == ("payload", "ks", "cs", "kt")
    assert free_parameters("full", "ks_front, cs_rear") == ("ks_front", "cs_rear")
    with pytest.raises(ValueError, match="cannot identify 'a1'"):
        free_parameters("full", ["a1"])
    with pytest.raises(ValueError, match="payload already scales ms"):
        free_parameters("full", ["payload", "ms"])
    with pytest.raises(ValueError, match="fixed must be one of"):
        free_parameters("full", "all", fixed="wheelbase")
    import dataclasses

    from roadss.vehicle import Bilinear

    base = vehicle_template("full")
    bilinear = dataclasses.replace(base, values={**base.values, "cs_rear": Bilinear(500.0, 1500.0)})
    assert free_parameters("full", "all", vehicle=bilinear)[-1] == "cs_rear_ratio"
    with pytest.raises(ValueError, match="cannot identify 'ks_front_ratio'"):
        free_parameters("full", ["ks_front_ratio"])


def test_one_parameter_agrees_with_a_likelihood_scan():
    """The maximum and the curvature of a 1-D scan of the likelihood are where the scoring
    iteration stops and what its Fisher information says (observed and expected information
    agree asymptotically)."""
    truth = vehicle_template("full")
    prior = scaled_vehicle(truth, {"ks_front": 1.2})
    drive = simulate_drive(truth, "C", 5, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    gd = class_gd_n0("C")
    # the scan's likelihood, the exact one (the default takes Whittle's for this drive)
    found = identify_vehicle(
        obs, V, prior, free=["ks_front"], gd_n0=gd, fit_road_level=False, likelihood="exact"
    )
    assert found.converged
    p = found.parameters[0]
    peak, se = scan_in_standard_errors(obs, prior, p, gd, "exact")
    assert abs(peak) < 0.1  # the maximum, in standard errors
    assert se == pytest.approx(1.0, abs=0.1)  # the curvature's standard error
    assert abs(p.value - 1e4) < 4 * p.standard_error  # and the truth is within reach


@pytest.mark.parametrize("index", [0, 1, 2])
def test_random_cars_are_recovered(drives, index):
    """Output-only identification of a random car from the paper's car: every parameter within
    4 standard errors of the truth (in the scale of the fixed front wheel mass), the body and
    wheel modes within 5 %, and the road as good as with the true car."""
    car, drive = drives[index]
    obs = observation_set(drive.sensors, "full")
    found = identify_vehicle(obs, V, free="all")
    assert found.converged
    truth, got = car.params(), found.vehicle.params()
    scale = got.mu_front / truth.mu_front  # the identified car is the truth times this
    payload = car.values["ms"] / vehicle_template("full").values["ms"]
    for p in found.parameters[:-1]:
        true = payload if p.name == "payload" else getattr(truth, p.name)
        assert abs(p.value - true * scale) < 4 * p.standard_error, p
    true_modes = modal_analysis(build_model("full", truth))
    modes = modal_analysis(build_model("full", got))
    np.testing.assert_allclose(modes.undamped_hz, true_modes.undamped_hz, rtol=0.05)
    np.testing.assert_allclose(modes.damping_ratio, true_modes.damping_ratio, rtol=0.05)
    with_truth = KalmanRoadEstimator("full", vehicle=car).fit(obs, V)
    identified = KalmanRoadEstimator("full", vehicle=found.vehicle).fit(obs, V)
    # as good as the true car (within 3e-4 measured); the true car itself reaches 0.9886-0.993
    # on the rear wheels of these cars, 0.995-0.997 on the front ones
    assert np.all(
        band_macs(identified.road_, drive.roads, V)
        > band_macs(with_truth.road_, drive.roads, V) - 0.002
    )


def test_a_reference_road_beats_the_responses_alone(drives):
    car, drive = drives[0]
    obs = observation_set(drive.sensors, "full")
    # one likelihood for both, the exact one, which a reference needs (the default takes
    # Whittle's without one), so that the difference is the reference's
    alone = identify_vehicle(obs, V, free="all", likelihood="exact")
    calibrated = identify_vehicle(obs, V, free="all", reference=reference_of(drive, V))
    assert calibrated.reference and not alone.reference
    truth, payload = car.params(), car.values["ms"] / vehicle_template("full").values["ms"]

    def errors(found):
        scale = found.vehicle.params().mu_front / truth.mu_front
        return np.array(
            [
                p.value / ((payload if p.name == "payload" else getattr(truth, p.name)) * scale) - 1
                for p in found.parameters[:-1]
            ]
        )

    se = lambda found: np.array([p.standard_error / p.value for p in found.parameters[:-1]])  # noqa: E731
    # Regression guards: standard errors 9.3-11.4 times smaller measured, the largest error 5.3
    # times smaller (1.8 % to 0.34 %)
    assert np.all(se(calibrated) < se(alone) / 3)
    assert np.abs(errors(calibrated)).max() < np.abs(errors(alone)).max() / 2


def test_a_calibrated_car_estimates_another_drive(drives, tmp_path):
    """Calibrated on one drive over its profiled road, then used on another road class and
    speed without identification: >= 0.99 band MAC on every wheel (the issue's target)."""
    car, drive = drives[1]
    found = identify_vehicle(
        observation_set(drive.sensors, "full"), V, free="all", reference=reference_of(drive, V)
    )
    toml, report = found.write(tmp_path / "identified.toml")
    summary = json.loads(report.read_text())
    assert summary["reference"] and summary["converged"]
    assert set(summary["parameters"]) == {*found.factors, "gd_n0"}
    assert np.array(summary["correlation"]).shape == (len(found.parameters),) * 2
    other = simulate_drive(car, "D", 21, speed=14.0, duration=60.0, fs=FS, snr_db=20.0)
    est = KalmanRoadEstimator("full", vehicle=read_vehicle(toml)).fit(
        observation_set(other.sensors, "full"), 14.0
    )
    assert np.all(band_macs(est.road_, other.roads, 14.0) > 0.99)


def test_reference_errors(drives):
    _, drive = drives[0]
    obs = observation_set(drive.sensors, "full")
    short = ProfileData(np.linspace(0, 2, 50), {"left": np.zeros(50), "right": np.zeros(50)}, "x")
    with pytest.raises(ValueError, match="at least 64 are needed"):
        identify_vehicle(obs, V, reference=short)
    three = ProfileData(np.linspace(0, 1300, 999), {k: np.zeros(999) for k in "abc"}, "y")
    with pytest.raises(ValueError, match="needs columns left and right"):
        identify_vehicle(obs, V, reference=three)


def test_identify_command(drives, tmp_path):
    from roadss.cli import main

    car, drive = drives[2]
    drive.write(tmp_path / "drive")
    out = tmp_path / "car.toml"
    assert (
        main(
            [
                "identify",
                str(tmp_path / "drive" / "sensors.csv"),
                "--speed",
                "20",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    identified = read_vehicle(out)
    assert identified.values["mu_front"] == vehicle_template("full").values["mu_front"]  # held
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["fixed"] == "mu_front" and not summary["reference"]
    assert (
        main(
            [
                "identify",
                str(tmp_path / "drive" / "sensors.csv"),
                "--speed",
                "20",
                "--free",
                "ks_front,wheelbase",
                "--out",
                str(out),
            ]
        )
        == 2
    )


def test_a_nonlinear_car_is_identified_through_its_residual_forces():
    """Dampers 1:3 in front and 1:4 at the rear, the prior's 1:2. The linear likelihood alone
    runs to the bounds on such a car (payload 3, tyres 1/3, band MAC 0.22-0.34 measured);
    alternating the nonlinear estimator's correction with the identification, and the ratios'
    least squares, recovers the ratios (2.97 and 3.95 measured) and a car whose road is the
    true car's (within 0.001 measured; 0.003 allowed), where holding the prior's ratios gives
    0.906-0.965."""
    import dataclasses

    from roadss.vehicle import Bilinear

    base = vehicle_template("full")

    def with_dampers(front, rear):
        return dataclasses.replace(base, values={**base.values, "cs_front": front, "cs_rear": rear})

    prior = with_dampers(Bilinear(2000 / 3, 4000 / 3), Bilinear(2000 / 3, 4000 / 3))
    rng = np.random.default_rng(1)
    factors = {**dict(zip(WHEEL_FIELDS + TYRES, rng.uniform(0.8, 1.2, 8))), "payload": 1.3}
    truth = scaled_vehicle(with_dampers(Bilinear(500.0, 1500.0), Bilinear(400.0, 1600.0)), factors)
    fs = 500.0
    drive = simulate_drive(truth, "C", 1, speed=V, duration=60.0, fs=fs, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    found = identify_vehicle(obs, V, prior, free="all")
    assert found.converged
    ratios = {p.name: p for p in found.parameters if p.name.endswith("_ratio")}
    assert ratios["cs_front_ratio"].value == pytest.approx(3.0, rel=0.05)
    assert ratios["cs_rear_ratio"].value == pytest.approx(4.0, rel=0.05)
    assert ratios["cs_front_ratio"].prior == pytest.approx(2.0)
    assert np.diag(found.covariance).size == len(found.parameters)

    def band(car):
        road = KalmanRoadEstimator("full", vehicle=car).fit(obs, V).road_
        return np.array(
            [mac(band_limit(e, fs, V), band_limit(r, fs, V)) for e, r in zip(road, drive.roads)]
        )

    assert np.all(band(found.vehicle) > band(truth) - 0.003)


def test_the_whittle_likelihood_frees_the_inertias():
    """Roll and pitch inertias off by 0-50 % on their own: the exact likelihood, whose wheel roads
    are independent, reads iy 5-10 standard errors off (band MAC 0.89-0.92 measured); the
    Whittle likelihood, whose rear wheels follow the front ones, recovers every parameter within
    4 standard errors (2.4 at most measured) and the true car's road (within 1e-4)."""
    rng = np.random.default_rng(6)
    factors = {**dict(zip(WHEEL_FIELDS + TYRES, rng.uniform(0.8, 1.2, 8))), "ms": 1.3}
    factors.update(ix=rng.uniform(1.0, 1.5), iy=rng.uniform(1.0, 1.5))
    car = scaled_vehicle(vehicle_template("full"), factors)
    drive = simulate_drive(car, "C", 6, speed=V, duration=60.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    free = ["ms", "ix", "iy", "mu_rear", *WHEEL_FIELDS[2:], *TYRES]
    found = identify_vehicle(obs, V, free=free, likelihood="whittle")
    assert found.converged
    truth = car.params()
    scale = found.vehicle.params().mu_front / truth.mu_front
    for p in found.parameters[:-1]:
        assert abs(p.value - getattr(truth, p.name) * scale) < 4 * p.standard_error, p
    road = KalmanRoadEstimator("full", vehicle=found.vehicle).fit(obs, V).road_
    true_road = KalmanRoadEstimator("full", vehicle=car).fit(obs, V).road_
    assert np.all(band_macs(road, drive.roads, V) > band_macs(true_road, drive.roads, V) - 0.002)
    with pytest.raises(ValueError, match="does not take a reference"):
        identify_vehicle(
            obs, V, free="payload", likelihood="whittle", reference=reference_of(drive, V)
        )
    swinging = 20.0 + 5.0 * np.sin(2 * np.pi * obs.time / 4.0)  # 15-25 m/s every 4 s
    with pytest.raises(ValueError, match="no piece is stationary"):
        identify_vehicle(obs, swinging, likelihood="whittle")


def test_whittle_information_matches_a_scan():
    truth = vehicle_template("full")
    prior = scaled_vehicle(truth, {"cs_rear": 0.8})
    drive = simulate_drive(truth, "C", 8, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    obs = observation_set(drive.sensors, "full")
    gd = class_gd_n0("C")
    found = identify_vehicle(
        obs, V, prior, free=["cs_rear"], gd_n0=gd, fit_road_level=False, likelihood="whittle"
    )
    peak, se = scan_in_standard_errors(obs, prior, found.parameters[0], gd, "whittle")
    assert abs(peak) < 0.1
    assert se == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("seed", [1, 2])
def test_the_estimator_identifies_the_whole_car_without_bias(seed):
    """``identify="all"`` on a car the model describes, at 40 dB: the road as good as the true
    car's (the baseline within 0.002 band MAC, IRI within 1 %: the real-car targets for what is
    declared). The exact likelihood's independent wheel roads read the payload, springs and
    dampers 12-26 % low against the held wheel mass (500 Hz drives) and the IRI 5-6 % low here;
    the estimator takes the Whittle likelihood at a constant speed (within 0.23 % measured)."""
    car = vehicle_template("full")
    drive = simulate_drive(car, "C", seed, speed=V, duration=60.0, fs=FS, snr_db=40.0)
    obs = observation_set(drive.sensors, "full")
    found = KalmanRoadEstimator("full", vehicle=car, identify="all").fit(obs, V)
    told = KalmanRoadEstimator("full", vehicle=car).fit(obs, V)
    assert found.identification_.likelihood == "whittle"
    # the paper's car standing in (no vehicle): its wheelbase may not be the car's, the
    # exact likelihood has none to be wrong about (docs/identify_vehicle)
    standing_in = KalmanRoadEstimator("full", identify="payload").fit(obs, V)
    assert standing_in.identification_.likelihood == "exact"
    dx = V / FS
    for k in (0, 1):  # the front tracks
        error = iri(found.road_[k], dx).iri / iri(drive.roads[k], dx).iri - 1
        assert abs(error) < 0.01, (k, error)
    assert np.all(
        band_macs(found.road_, drive.roads, V) > band_macs(told.road_, drive.roads, V) - 0.002
    )


def test_the_whittle_likelihood_takes_a_varying_speed_piece_by_piece():
    """16-20 m/s over 90 s: the Whittle likelihood over 10 s pieces, each at its own speed
    (likelihood="auto" takes it), identifies the whole car; the IRI on the distance within 1 %
    (the real-car target for a varying speed; 0.02-0.45 % measured on three seeds, where the
    exact likelihood read -1.3 ... -2.6 %)."""
    t = np.arange(int(90 * FS) + 1) / FS
    v = 18.0 + 2.0 * np.sin(2 * np.pi * t / 90 + 2)
    exc = paper_excitation("C", speed=v, fs=FS, random_state=2)
    car = vehicle_template("full")
    result = simulate(car.linear_model(), exc.time, exc.inputs)
    obs = observation_set(SensorData.from_simulation(result, speed=v).with_noise(30, 12), "full")
    pieces = stationary_pieces(v, t.size, FS)  # every piece steady within 10 %: all kept
    assert len(pieces) == 9 and sum(p.stop - p.start for p, _ in pieces) == t.size
    found = identify_vehicle(obs, v, car, free="all")
    assert found.likelihood == "whittle"
    swinging = 18.0 + 4.0 * np.sin(2 * np.pi * t / 20)  # no 10 s piece steady within 10 %
    assert identify_vehicle(obs, swinging, car, free="payload").likelihood == "exact"
    road = KalmanRoadEstimator("full", vehicle=found.vehicle).fit(obs, v).road_
    x = distance_from_speed(v, FS)
    grid = np.arange(x[0], x[-1], 0.05)
    for k in (0, 1):
        error = (
            iri(np.interp(grid, x, road[k]), 0.05).iri
            / iri(np.interp(grid, x, exc.inputs[k]), 0.05).iri
            - 1
        )
        assert abs(error) < 0.01, (k, error)


def test_a_start_at_the_maximum_gives_it_back_in_fewer_iterations(drives):
    # identify_vehicle's start (a friction search's neighbouring candidate): started at the
    # maximum found from the prior, the scoring stops at once and returns the same maximum, to
    # the scoring's tolerance (an expected gain of 1e-3 nats: about 0.05 standard errors)
    car, drive = drives[0]
    obs = observation_set(drive.sensors, "full")
    prior = vehicle_template("full")
    cold = identify_vehicle(obs, V, prior, free="all")
    warm = identify_vehicle(obs, V, prior, free="all", start=cold)
    assert cold.converged and warm.converged
    assert warm.iterations < cold.iterations
    for a, b in zip(cold.parameters, warm.parameters):
        assert b.value == pytest.approx(a.value, abs=0.1 * a.standard_error)
    with pytest.raises(ValueError, match="start: identifies no ks_front"):
        identify_vehicle(
            obs, V, prior, free=["ks_front"], start=identify_vehicle(obs, V, prior, free="payload")
        )
    with pytest.raises(TypeError, match="start must be an Identification"):
        identify_vehicle(obs, V, prior, free="payload", start=car)


def test_the_auto_likelihood(drives):
    # identify_vehicle's "auto" choice, which the estimator asks too (it reads the speed first
    # only for the Whittle likelihood, whose rear roads follow the front ones by the wheelbase)
    _, drive = drives[0]
    obs = observation_set(drive.sensors, "full")
    n = obs.signals.shape[1]
    assert auto_likelihood(obs, V, True) == "whittle"
    assert auto_likelihood(obs, V, False) == "exact"
    assert auto_likelihood(obs, V, True, reference=reference_of(drive, V)) == "exact"
    # stop and go: 2-22 m/s every 8 s, no 10 s piece within 10 % of its mean
    stop_and_go = 12.0 + 10.0 * np.sin(2 * np.pi * np.arange(n) / (8.0 * FS))
    assert auto_likelihood(obs, stop_and_go, True) == "exact"
