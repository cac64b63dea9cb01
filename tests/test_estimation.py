import json
import warnings

import numpy as np
import pytest

from roadss.core.validation import DataWarning
from roadss.io.sensors import read_sensor_csv
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.scenario import DriveSettings, drive
from roadss.workflows.comparison import ComparisonConfig, headline_table, run_comparison
from roadss.workflows.pipeline import METHOD_IRI, estimate_road, fit_road


@pytest.fixture(scope="module")
def sensors():
    s, _ = drive("C", 31, DriveSettings(duration=30.0))
    return s.with_noise(15.0, random_state=1)


@pytest.mark.parametrize(
    "model,columns",
    [
        ("quarter", ["time", "distance", "road"]),
        ("pitch", ["time", "distance", "road_front", "road_rear"]),
        ("roll", ["time", "distance", "road_left", "road_right"]),
        ("full", ["time", "distance", "road_fl", "road_fr", "road_rl", "road_rr"]),
    ],
)
def test_estimate_writes_profile_and_summary(sensors, tmp_path, model, columns):
    est = estimate_road(sensors, 15.0, model=model, method="rts")
    profile, spatial, summary, *_ = est.write(tmp_path / model)
    positions = [f"position_{road}" for road in columns[2:]]
    data = json.loads(summary.read_text())
    # the full model flags wheels off the road (this drive's linear tyres pull for a few ms)
    lifted = any(v["fraction"] > 0 for v in data.get("lift_off", {}).values())
    flags = [f"lift_off_{road}" for road in columns[2:]] if lifted else []
    assert profile.read_text().splitlines()[0].split(",") == columns + positions + flags
    assert spatial.read_text().splitlines()[0].split(",") == columns[1:] + positions
    for key in ("method", "model", "speed", "road_class", "gd_n0", "elapsed_s", "start_time"):
        assert key in data
    assert data["model"] == model and data["speed"] == 15.0
    assert set(data["roads"]) == set(columns[2:]) == set(data["road_offsets"])
    assert not list((tmp_path / model).glob(".*"))
    with pytest.raises(ValueError, match="is a file; expected a folder"):
        est.write(profile)


def test_full_rts_finds_the_class_and_distance(sensors):
    est = estimate_road(sensors, 15.0, model="full", method="rts")
    assert est.road_class == "C"
    np.testing.assert_allclose(est.distance, 15.0 * est.time)


def test_the_fit_alone_is_the_estimates_roads(sensors):
    """fit_road is estimate_road before its summaries: the same roads, distance and speed (one
    computation, deterministic with nothing identified), and the summaries left to the caller."""
    fit = fit_road(sensors, 15.0, identify="none")
    est = estimate_road(sensors, 15.0, identify="none")
    np.testing.assert_array_equal(fit.roads, est.roads)
    np.testing.assert_array_equal(fit.distance, est.distance)
    assert fit.road_names == est.road_names and fit.speed == est.speed == 15.0
    assert fit.model_check is not None and not hasattr(fit, "iri")


def test_iri_per_segment(sensors):
    # 30 s at 15 m/s, dx = 0.075 m: the IRI's slopes (over its 250 mm base, 3 samples) cover
    # (n - 3) dx = 449.85 m, in segments of 90 m; the last one, 89.85 m, is kept (over half a
    # segment)
    est = estimate_road(sensors, 15.0, model="full", method="rts", segment_length=90.0)
    summary = est.summary()
    dx = 15.0 / sensors.fs
    covered = (est.time.size - round(0.25 / dx)) * dx
    for name in est.road_names:
        segs = summary["iri_segments"][name]
        assert [(s["start"], s["end"]) for s in segs][:4] == [
            (0, 90),
            (90, 180),
            (180, 270),
            (270, 360),
        ]
        assert len(segs) == 5 and segs[-1]["end"] == pytest.approx(covered, abs=1e-6)
        # the profile's whole-record IRI is the length-weighted mean of its segments'; the
        # road's are each the profile's corrected on its own, so their mean is the whole's
        # within the correction's curvature over the segments' spread (3e-5 here)
        lengths = np.array([s["end"] - s["start"] for s in segs])
        mean = np.dot(lengths, [s["iri"] for s in segs]) / lengths.sum()
        assert mean == pytest.approx(summary["iri_per_road"][name], rel=1e-3)
    with pytest.raises(ValueError, match="segment_length"):
        estimate_road(sensors, 15.0, model="quarter", method="kalman", segment_length=0.0)


def test_sensor_csv_round_trip_through_estimate(sensors, tmp_path):
    sensors.to_csv(tmp_path / "s.csv")
    est = estimate_road(read_sensor_csv(tmp_path / "s.csv"), 15.0, model="quarter", method="ica")
    assert est.roads.shape == (1, sensors.time.size)


def test_bad_method(sensors):
    with pytest.raises(ValueError, match="method must be one of"):
        estimate_road(sensors, 15.0, method="neural")


def test_comparison_rows_and_headline():
    cfg = ComparisonConfig(
        models=("quarter", "full"),
        classes=("C",),
        snr_db=(None, 5.0),
        mass_factors=(1.0, 1.4),
        n_seeds=1,
        drive=DriveSettings(duration=20.0),
    )
    rows = run_comparison(cfg, progress=False)
    # quarter: 1 road; full: 4 roads + mean; 4 methods; 2 SNR x 2 masses
    assert len(rows) == 4 * 4 * (1 + 5)
    table = headline_table(rows)
    assert len(table) == 8
    full_rts = next(r for r in table if r["model"] == "full" and r["method"] == "rts")
    full_ica = next(r for r in table if r["model"] == "full" and r["method"] == "ica")
    # The ordering is the claim (docs/comparison.rst); 0.97 is a regression guard on this one
    # 20 s drive (0.978 measured before the exact start, now 0.9988; 0.9995 over the 60 s drives
    # of docs/comparison).
    assert full_rts["clean_mac_band_road"] > 0.97
    # regression guard on the margin: 0.9988 against ICA's 0.486 measured (a gap of 0.51)
    assert full_rts["clean_mac_band_road"] > full_ica["clean_mac_band_road"] + 0.3
    payload = next(r for r in table if r["model"] == "full" and r["method"] == "rts-payload")
    assert payload["payload40_snr5_mac_band_road"] > full_rts["payload40_snr5_mac_band_road"]


def test_default_identifies_the_payload():
    heavy, _ = drive("C", 32, DriveSettings(duration=30.0), 1.4)
    est = estimate_road(
        heavy.with_noise(15.0, random_state=3),
        15.0,
        model="full",
        method="rts",
    )
    # the default identifies the payload: 1.4 within 5 % (a 5 % error in the sprung mass
    # alone moves the body mode by 2.5 %); summary.json says what was identified
    summary = est.summary()
    assert summary["mass_factor"] == pytest.approx(1.4, rel=0.05)
    assert set(summary["identified"]["parameters"]) == {"payload", "gd_n0"}
    assert summary["identified"]["converged"]
    nominal = estimate_road(heavy, 15.0, model="full", method="rts", identify="none")
    assert nominal.summary()["mass_factor"] == 1.0 and "identified" not in nominal.summary()


@pytest.fixture(scope="module")
def accelerating():
    """A full-car drive accelerating from 8 to 22 m/s over 60 s, class C, 20 dB noise."""
    from roadss import full_car
    from roadss.io.sensors import SensorData
    from roadss.road import paper_excitation
    from roadss.simulation.linear import simulate

    fs = 200.0
    t = np.arange(int(60 * fs) + 1) / fs
    v = 8.0 + 14.0 * t / t[-1]
    exc = paper_excitation("C", speed=v, fs=fs, random_state=3)
    sens = SensorData.from_simulation(
        simulate(full_car(), exc.time, exc.inputs), speed=v
    ).with_noise(20.0, random_state=4)
    return exc, sens


def _band_mac_in_distance(exc, est):
    """Band MAC (1-50 m) of the front-left estimate against the left track, both in distance."""
    from roadss.core.metrics import compare

    dx = 0.05
    grid = np.arange(
        exc.wheelbase + 5.0, exc.wheelbase + est.distance[-1] - 5.0, dx
    )  # front axle positions
    true = np.interp(grid, exc.left.distance, exc.left.elevation)
    found = np.interp(grid, est.distance + exc.wheelbase, est.roads[0])
    return compare(
        true - true.mean(), found - found.mean(), fs=1 / dx, speed=1.0, band_m=(1.0, 50.0)
    )["mac"]


def test_measured_speed_puts_the_road_in_the_right_place(accelerating):
    exc, sens = accelerating
    est = estimate_road(sens, model="full", method="rts")  # speed from the sensors
    np.testing.assert_allclose(est.distance[-1] + exc.wheelbase, exc.distance[-1], rtol=1e-9)
    assert _band_mac_in_distance(exc, est) > 0.99  # regression guard: 0.9983 measured
    s = est.summary()
    assert (s["speed_min"], s["speed_max"]) == (8.0, 22.0) and s["speed"] == pytest.approx(15.0)
    assert s["road_class"] == "C" and s["distance_m"] == pytest.approx(900.0)
    # the uniform distance grid: the step is the mean speed / fs, the roads are the estimate's
    grid, on_grid = est.on_distance_grid()
    assert np.allclose(np.diff(grid), 15.0 / sens.fs)
    np.testing.assert_allclose(on_grid[0], np.interp(grid, est.distance, est.roads[0]), atol=1e-12)
    # the same data read as a constant-speed drive at the mean speed misplaces the road: what
    # is read at time t lies at 8 t + 7 t^2 / 60 m and is placed at 15 t, 7 t (1 - t / 60) m
    # beyond (up to 105 m, twice the band's longest wavelength). Regression guard: band MAC
    # 0.003 measured
    assert (
        _band_mac_in_distance(exc, estimate_road(sens, float(sens.speed.mean()), model="full"))
        < 0.2
    )


def test_speed_must_come_from_somewhere(sensors):
    with pytest.raises(ValueError, match="speed is needed"):
        estimate_road(sensors, model="quarter", method="kalman")


def test_identification_is_for_kalman_methods(sensors):
    with pytest.raises(ValueError, match="identify='payload' applies to the Kalman methods"):
        estimate_road(sensors, 15.0, model="quarter", method="ica", identify="payload")


@pytest.mark.parametrize("method,model", [("rts", "full"), ("kalman", "pitch"), ("ica", "quarter")])
def test_sensor_offsets_and_drifts_do_not_matter(sensors, method, model):
    """Gravity left in the accelerometer, arbitrary deflection-sensor zeros and linear drifts
    change nothing (untreated, offsets take the full-car RTS band MAC from 0.997 to 0.13, and a
    20 mm drift the unbanded MAC from 0.92 to 0.02)."""
    from roadss.io.sensors import SensorData

    ramp = sensors.time / sensors.time[-1]
    shifted = (
        sensors.signals
        + np.array([9.81, 0.11, 0.12, 0.10, 0.13])[:, None]
        + np.array([0.2, 0.02, -0.02, 0.01, 0.02])[:, None] * ramp
    )
    offset = SensorData(sensors.time, shifted, sensors.names)
    # the estimators themselves (the payload identification detrends first: its factor agrees
    # to 1e-9, and the road with it to 3e-8 of the range)
    a = estimate_road(sensors, 15.0, model=model, method=method, identify="none")
    b = estimate_road(offset, 15.0, model=model, method=method, identify="none")
    # only the rounding of the shifted data differs (9.81 against accelerations of ~1 m/s^2,
    # amplified by the filter): observed 9e-11 (rts), 6e-11 (kalman), 2e-14 (ica)
    assert np.abs(a.roads - b.roads).max() < 1e-8 * np.abs(a.roads).max()
    assert a.road_class == b.road_class


def test_accelerometers_only_full_car():
    """A car without deflection sensors: body heave, pitch and roll accelerations and the four
    wheel accelerations. The full-car smoother still finds the road; the reduced models cannot.
    Regression guard: per-wheel band MAC 0.915-0.945 measured (0.996-0.998 with deflections)."""
    from roadss import full_car
    from roadss.core.metrics import compare
    from roadss.io.sensors import OPTIONAL_COLUMNS, SensorData
    from roadss.road import paper_excitation
    from roadss.simulation.linear import simulate

    exc = paper_excitation("C", speed=15.0, duration=30.0, fs=200.0, random_state=12)
    full = SensorData.from_simulation(
        simulate(full_car(), exc.time, exc.inputs), optional=OPTIONAL_COLUMNS
    ).with_noise(20.0, random_state=2)
    keep = [i for i, n in enumerate(full.names) if not n.startswith("defl")]
    acc = SensorData(full.time, full.signals[keep], tuple(full.names[i] for i in keep))
    est = estimate_road(acc, 15.0, model="full", method="rts")
    macs = [
        compare(
            exc.inputs[j] - exc.inputs[j].mean(),
            est.roads[j],
            fs=200.0,
            speed=15.0,
            band_m=(1.0, 50.0),
        )["mac"]
        for j in range(4)
    ]
    assert min(macs) > 0.9 and est.road_class == "C"
    with pytest.raises(ValueError, match="needs the four suspension deflections"):
        estimate_road(acc, 15.0, model="pitch", method="rts")


def test_comparison_on_the_users_car():
    # --vehicle: drives of a bilinear-damped car, the estimators given it; the full model only.
    # Regression guard: the smoother's band MAC 0.998 clean measured on this 20 s drive.
    from roadss.vehicle import Bilinear, vehicle_template

    car = vehicle_template("full")
    damper = Bilinear(500.0, 1500.0)
    car = type(car)(car.model, {**car.values, "cs_front": damper, "cs_rear": damper})
    cfg = ComparisonConfig(
        models=("full",),
        classes=("C",),
        snr_db=(None,),
        mass_factors=(1.0,),
        n_seeds=1,
        drive=DriveSettings(duration=20.0),
        vehicle=car,
    )
    table = headline_table(run_comparison(cfg, progress=False))
    rts = next(r for r in table if r["method"] == "rts")
    assert rts["clean_mac_band_road"] > 0.99
    with pytest.raises(ValueError, match="models = \\('full',\\)"):
        ComparisonConfig(vehicle=car)


def test_the_methods_that_read_the_road_low_say_so():
    # The causal filter's profile and ICA read the IRI 17-27 % and 16-58 % low on simulated
    # drives (examples/studies/method_iri.py); each of their estimates says so, the smoother's
    # not. Regression guard: on the study's drive (class C, 20 m/s, seed 1: -21.0 %) the causal
    # filter's profile reads in the range the warning states.
    drive = simulate_drive(road_class="C", seed=1, speed=20.0, duration=60.0, fs=500.0,
                           snr_db=20.0)  # fmt: skip
    truth = iri(drive.roads[0] - drive.roads[0].mean(), 20.0 / 500.0).iri
    for method in ("rts", "kalman", "ica"):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DataWarning)
            est = estimate_road(drive.sensors, 20.0, method=method, check_signs=False)
        said = [str(w.message) for w in caught]
        assert (METHOD_IRI.get(method) in said) == (method != "rts"), said
        if method == "kalman":
            assert -27.0 <= 100 * (est.profile_iri["road_fl"] / truth - 1) <= -17.0
