"""Vehicle files: templates, characteristics, validation, and estimating with a user's car."""

import dataclasses

import numpy as np
import pytest
from cli_runner import run

from roadss import MODEL_NAMES, read_vehicle, vehicle_template
from roadss.vehicle import Bilinear, FullCarParams, Linear, Table, full_car, vehicle_from_toml


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_every_template_round_trips_exactly(tmp_path, model):
    car = vehicle_template(model)
    car.write(tmp_path / "car.toml")
    back = read_vehicle(tmp_path / "car.toml")
    assert back == car and back.linear
    assert dataclasses.asdict(back.params()) == dataclasses.asdict(car.params())


def test_nonlinear_characteristics_round_trip_and_linearise(tmp_path):
    text = vehicle_template("full").to_toml()
    text = text.replace("cs_front = 1000.0", "cs_front = { compression = 500.0, rebound = 1500.0 }")
    text = text.replace(
        "ks_rear = 13000.0",
        "ks_rear = { deflection = [-0.1, 0.0, 0.05, 0.1], force = [-1500.0, 0.0, 650.0, 2000.0] }",
    )
    (tmp_path / "nl.toml").write_text(text)
    car = read_vehicle(tmp_path / "nl.toml")
    assert not car.linear
    assert car.values["cs_front"] == Bilinear(500.0, 1500.0)
    # linearised: the mean damping (500 + 1500) / 2; the mean of the slopes either side of zero,
    # 1500 / 0.1 and 650 / 0.05
    assert car.params().cs_front == 1000.0 and car.params().ks_rear == pytest.approx(14000.0)
    car.write(tmp_path / "again.toml")
    assert read_vehicle(tmp_path / "again.toml") == car


def test_numpy_values_of_a_scaled_car_write_a_readable_file(tmp_path):
    # identification scales characteristics by NumPy factors: every kind of value must still be
    # written as a plain TOML number and read back to the same value (float64 equals float)
    from roadss.identify import scaled_vehicle

    text = vehicle_template("full").to_toml()
    text = text.replace("cs_front = 1000.0", "cs_front = { compression = 500.0, rebound = 1500.0 }")
    text = text.replace(
        "ks_rear = 13000.0",
        "ks_rear = { deflection = [-0.1, 0.0, 0.05, 0.1], force = [-1500.0, 0.0, 650.0, 2000.0] }",
    )
    car = vehicle_from_toml(text)
    factors = {"cs_front": np.float64(1.1), "ks_rear": np.float64(0.9), "ms": np.float64(1.2)}
    factors["cs_rear_ratio"] = np.float64(2.5)  # a linear damper made bilinear
    scaled = scaled_vehicle(car, factors)
    path = scaled.write(tmp_path / "scaled.toml")
    assert "np." not in path.read_text()
    back = read_vehicle(path)
    assert back == scaled
    assert back.values["cs_rear"].rebound / back.values["cs_rear"].compression == pytest.approx(
        2.5, rel=1e-12
    )


def test_characteristic_forces():
    assert Linear(1000.0).force_at(0.2) == pytest.approx(200.0)
    np.testing.assert_allclose(
        Bilinear(500.0, 1500.0).force_at([-0.2, 0.0, 0.2]), [-100.0, 0.0, 300.0]
    )
    spring = Table((-0.1, 0.0, 0.05), (-1500.0, 0.0, 650.0), "spring")
    # linear between the points, extended by the end slopes (13000 N/m above 0.05 m)
    np.testing.assert_allclose(
        spring.force_at([-0.2, -0.05, 0.025, 0.1]), [-3000.0, -750.0, 325.0, 1300.0]
    )


BAD = {
    "unknown key": ('model = "full"\n[vehicle]\nks_frnt = 1.0\n', "did you mean 'ks_front'"),
    "wrong type": ('model = "full"\n[vehicle]\nms = "heavy"\n', "ms must be a number in kg"),
    "negative mass": ('model = "full"\n[vehicle]\nmu_rear = -76\n', "mu_rear must be > 0 kg"),
    "zero spring": ('model = "quarter"\n[vehicle]\nks = 0\n', "ks must be a finite number > 0 N/m"),
    "table order": (
        'model = "full"\n[vehicle]\ncs_rear = { velocity = [0.0, -1.0], force = [0, 1] }\n',
        "cs_rear.velocity must be strictly increasing",
    ),
    "table origin": (
        'model = "full"\n[vehicle]\nks_front = { deflection = [-0.1, 0.1], force = [-1, 1] }\n',
        "must pass through the origin: deflection 0 m with force 0 N, got no deflection 0 m",
    ),
    "table against": (
        'model = "full"\n[vehicle]\n'
        "cs_front = { velocity = [-1.0, 0.0, 1.0], force = [1000.0, 0.0, -1000.0] }\n",
        "cs_front: the force must have the sign of the velocity .* got 1000 N at -1 m/s; data "
        "positive in compression: negate",
    ),
    "damper keys": (
        'model = "full"\n[vehicle]\ncs_front = { bump = 1.0 }\n',
        "unknown key.s. bump",
    ),
    "model": ('model = "bus"\n', "model must be one of quarter, pitch, roll, full"),
    "no model": ("[vehicle]\nms = 1.0\n", "needs model"),
    "top level": ('model = "full"\n[car]\n', "unknown top-level key"),
    "not toml": ("model = \n", "not valid TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_vehicle_files_are_named(tmp_path, case):
    text, match = BAD[case]
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(ValueError, match=match):
        read_vehicle(tmp_path / "bad.toml")
    res = run("vehicle", "check", str(tmp_path / "bad.toml"))
    assert res.returncode == 2 and res.stderr.startswith("roadss vehicle check: error:")
    assert len(res.stderr.splitlines()) == 1


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_the_template_shows_the_optional_tables_commented_out(tmp_path, model):
    """``roadss vehicle template`` ends with [sensors] and [gains] commented out: read as
    written it is the paper's car; with them uncommented, those tables are read."""
    out = tmp_path / "car.toml"
    res = run("vehicle", "template", "--model", model, "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert read_vehicle(out).values == vehicle_template(model).values
    text = out.read_text()
    assert "# [sensors]" in text and "# [gains]" in text
    edited = text.replace("# [sensors]\n# body_acc", "[sensors]\nbody_acc").replace(
        "# [gains]\n# defl_fl", "[gains]\ndefl_fl"
    )
    car = vehicle_from_toml(edited)
    assert car.sensors == {"body_acc": (0.4, 0.2)} and car.gains == {"defl_fl": 1.03}


def test_estimating_with_the_users_car(tmp_path):
    """A car unlike the paper's in every respect, driven clean: with its vehicle file the
    smoother recovers the road as well as the paper's car's own model does on its drives, and
    better than with the paper's car assumed. The target for a linear file of another car:
    >= 0.998 per wheel clean (0.9997-0.9998 measured; 0.996-0.9996 with the former 30 dB
    noise floor)."""
    from roadss.core.metrics import compare
    from roadss.io.sensors import SensorData
    from roadss.road import paper_excitation
    from roadss.simulation.linear import simulate
    from roadss.workflows.pipeline import estimate_road

    p = FullCarParams(
        ms=1250.0,
        ix=560.0,
        iy=1900.0,
        mu_front=38.0,
        mu_rear=45.0,
        ks_front=28000.0,
        ks_rear=24000.0,
        cs_front=2400.0,
        cs_rear=2000.0,
        kt_front=250000.0,
        kt_rear=230000.0,
        a1=1.2,
        a2=1.6,
        b1=0.78,
        b2=0.8,
    )
    car = vehicle_template("full")
    car = dataclasses.replace(
        car,
        values={
            k: (Linear(getattr(p, k)) if isinstance(v, Linear) else getattr(p, k))
            for k, v in car.values.items()
        },
    )
    car.write(tmp_path / "car.toml")
    exc = paper_excitation(
        "C", speed=15.0, duration=65.0, fs=200.0, wheelbase=p.wheelbase, random_state=21
    )
    run = SensorData.from_simulation(simulate(full_car(p), exc.time, exc.inputs))
    keep = exc.time >= 5.0  # the record starts in steady state, as the drives of the comparison
    sensors = SensorData(run.time[keep], run.signals[:, keep], run.names)
    inputs = exc.inputs[:, keep]
    band = dict(fs=200.0, speed=15.0, band_m=(1.0, 50.0))

    def macs(estimate):
        return [
            compare(inputs[j] - inputs[j].mean(), estimate.roads[j], **band)["mac"]
            for j in range(4)
        ]

    own = estimate_road(sensors, 15.0, params=read_vehicle(tmp_path / "car.toml").params())
    assert min(macs(own)) >= 0.998
    assert own.offsets["road_fl"] == pytest.approx(2.8)  # the user's wheelbase
    paper = estimate_road(sensors, 15.0, check_signs=False)
    assert max(macs(paper)) < min(macs(own))


@pytest.mark.parametrize("seed", [100, 101])
def test_random_linear_cars_are_recovered_clean(seed, random_full_car):
    # Every parameter of the paper's car times 0.6-1.6 (cars not tuned for), a clean drive of
    # roadss simulate's simulator: the vehicle file's smoother must meet the target for a linear
    # car other than the paper's, >= 0.998 per wheel (0.9992-0.9998 measured on four such cars).
    from roadss.core.metrics import band_limit, mac
    from roadss.estimate import KalmanRoadEstimator
    from roadss.io.sensors import observation_set
    from roadss.simulation.drives import simulate_drive
    from roadss.vehicle.files import linear_vehicle

    car = linear_vehicle(random_full_car(np.random.default_rng(seed), 0.6, 1.6))
    drive = simulate_drive(car, "C", seed, speed=15.0, duration=40.0, fs=200.0)
    est = KalmanRoadEstimator("full", vehicle=car).fit(observation_set(drive.sensors, "full"), 15.0)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = est.road_ - est.road_.mean(axis=1, keepdims=True)
    got = mac(band_limit(truth, 200.0, 15.0), band_limit(road, 200.0, 15.0))
    assert np.all(got >= 0.998), got
