"""Sensor geometry: body accelerometers anywhere on the body, gyros, wheel accelerometers as
outputs of the model, declared in vehicle files, read from sensor files and simulated."""

import numpy as np
import pytest
from cli_runner import run

from roadss.vehicle.accelerometers import check_positions, is_body_accelerometer
from roadss.vehicle.models import FULL_CORNERS, build_model


def _acceleration_of(model, row_c):
    """Second formulation: the acceleration of a position output p x (no feedthrough, no
    tyre damping), from the state equations: p A^2 x + p A B u (p B = 0 on positions)."""
    A, B = model.state_matrices()
    return row_c @ A @ A, row_c @ A @ B


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_accelerometer_at_a_corner_reads_the_corner_s_acceleration(seed, random_full_car):
    # the body corner moves by defl + wheel (deflection = body corner - wheel): an accelerometer
    # placed at each corner's (x, y) must read that sum differentiated twice through the state
    # equations, whatever the lever signs of the accelerometer rows are
    p = random_full_car(np.random.default_rng(seed), 0.7, 1.4)
    spots = {"fl": (p.a1, p.b2), "fr": (p.a1, -p.b1), "rl": (-p.a2, p.b2), "rr": (-p.a2, -p.b1)}
    placed = {f"body_acc_{c}": spots[c] for c in FULL_CORNERS}
    model = build_model("full", p, placed)
    names, C, D = model.output_matrices()
    n = model.n_dof
    for c in FULL_CORNERS:
        corner = C[names.index(f"defl_{c}")] + C[names.index("tyre_defl_" + c)]
        # tyre_defl = wheel - road: its state part is the wheel's displacement
        c2, d2 = _acceleration_of(model, corner)
        row = names.index(f"body_acc_{c}")
        scale = np.linalg.norm(c2) + np.linalg.norm(d2)
        # both are sums of the same matrix products: equal to rounding
        assert np.linalg.norm(C[row] - c2) + np.linalg.norm(D[row] - d2) <= 1e-10 * scale
        assert np.allclose(corner[n:], 0.0)  # a position output, as the formulation needs


@pytest.mark.parametrize("seed", [0, 1])
def test_gyros_read_the_rates_of_pitch_and_roll(seed, random_full_car):
    p = random_full_car(np.random.default_rng(seed), 0.7, 1.4)
    model = build_model("full", p)
    names, C, D = model.output_matrices()
    A, B = model.state_matrices()
    for angle in ("pitch", "roll"):
        # the rate is the angle's output differentiated once through the state equations
        row = names.index(f"{angle}_rate")
        np.testing.assert_allclose(C[row], C[names.index(angle)] @ A, atol=1e-12)
        np.testing.assert_allclose(D[row], C[names.index(angle)] @ B, atol=1e-12)


def test_the_centre_of_gravity_default_and_the_reduced_models_levers():
    nominal = build_model("full")
    names, C, D = nominal.output_matrices()
    moved = build_model("full", None, {"body_acc": (0.4, -0.2)})
    names2, C2, D2 = moved.output_matrices()
    assert names2 == names
    i = names.index("body_acc")
    expected = C[i] + 0.4 * C[names.index("pitch_acc")] - 0.2 * C[names.index("roll_acc")]
    np.testing.assert_allclose(C2[i], expected, rtol=1e-12, atol=1e-12 * np.abs(C[i]).max())
    # the pitch model has the forward lever only; the quarter car none
    pitch = build_model("pitch", None, {"body_acc": (0.4, -0.2)})
    pn, pc, _ = pitch.output_matrices()
    base = build_model("pitch").output_matrices()
    np.testing.assert_allclose(
        pc[pn.index("body_acc")],
        base[1][base[0].index("body_acc")] + 0.4 * base[1][base[0].index("pitch_acc")],
    )
    quarter = build_model("quarter", None, {"body_acc": (0.4, -0.2)}).output_matrices()
    np.testing.assert_allclose(quarter[1], build_model("quarter").output_matrices()[1])


def test_a_force_at_a_corner_reaches_a_placed_accelerometer_by_its_levers():
    model = build_model("full", None, {"body_acc_2": (0.5, 0.3)})
    names, _, _ = model.output_matrices()
    _, D_f = model.force_matrices()
    expected = (
        D_f[names.index("body_acc")]
        + 0.5 * D_f[names.index("pitch_acc")]
        + 0.3 * D_f[names.index("roll_acc")]
    )
    np.testing.assert_allclose(D_f[names.index("body_acc_2")], expected, rtol=1e-12)


@pytest.mark.parametrize(
    "positions, message",
    [
        ({"wheel_acc_fl": (0.0, 0.0)}, "not a body accelerometer"),
        ({"body_acc": (0.4,)}, "position"),
        ({"body_acc_2": "0.4,0.2"}, "position"),
        ({"body_acc_2": (0.4, float("nan"))}, "position"),
        ({"body_acc_2": (True, 0.2)}, "position"),
    ],
)
def test_bad_positions_are_refused_by_name(positions, message):
    with pytest.raises(ValueError, match=message):
        check_positions(positions, "[sensors]")


def test_names_of_body_accelerometers():
    assert is_body_accelerometer("body_acc") and is_body_accelerometer("body_acc_fl")
    assert not is_body_accelerometer("body_acc_") and not is_body_accelerometer("pitch_acc")


# ------------------------------------------------------------------ declared in files


def test_a_vehicle_file_places_its_accelerometers_and_reads_back(tmp_path):
    from roadss.vehicle.files import read_vehicle, vehicle_template

    car = vehicle_template("full").with_sensors(
        {"body_acc": (0.4, 0.2), "body_acc_2": (-1.2, -0.7)}
    )
    back = read_vehicle(car.write(tmp_path / "car.toml"))
    assert back.sensors == {"body_acc": (0.4, 0.2), "body_acc_2": (-1.2, -0.7)}
    assert back.linear_model().accelerometers == (
        ("body_acc", 0.4, 0.2),
        ("body_acc_2", -1.2, -0.7),
    )
    # a file without [sensors] keeps its meaning: body_acc at the centre of gravity
    assert read_vehicle(vehicle_template("full").write(tmp_path / "plain.toml")).sensors == {}


@pytest.mark.parametrize(
    "table, message",
    [
        ("[sensors]\nbody_acc = [0.4]\n", r"\[sensors\]: body_acc must be a position"),
        ("[sensors]\ngyro = [0.4, 0.2]\n", "'gyro' is not a body accelerometer"),
        ("sensors = 3\n", r"\[sensors\] must be a table"),
    ],
)
def test_a_bad_sensors_table_is_refused_by_name(tmp_path, table, message):
    from roadss.vehicle.files import read_vehicle

    path = tmp_path / "car.toml"
    path.write_text('model = "full"\n' + table)
    with pytest.raises(ValueError, match=message):
        read_vehicle(path)


def test_sensor_files_and_logs_carry_more_accelerometers_and_gyros(tmp_path):
    from roadss.io.logs import read_channel_map, read_log
    from roadss.io.sensors import observation_set, read_sensor_csv

    n = 1000
    t = np.arange(n) / 200.0
    columns = ["time", "body_acc", "defl_fl", "defl_fr", "defl_rl", "defl_rr"]
    columns += ["body_acc_2", "pitch_rate", "roll_rate"]
    rng = np.random.default_rng(0)
    data = np.column_stack([t, rng.standard_normal((n, len(columns) - 1))])
    path = tmp_path / "drive.csv"
    np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="")
    sensors = read_sensor_csv(path)
    assert sensors.names[-3:] == ("pitch_rate", "roll_rate", "body_acc_2")
    assert observation_set(sensors, "full").names[-3:] == ("pitch_rate", "roll_rate", "body_acc_2")
    # a channel map names them, with the gyros in deg/s converted
    log = tmp_path / "log.csv"
    np.savetxt(log, data, delimiter=",", header=",".join(columns), comments="")
    mapping = tmp_path / "map.toml"
    mapping.write_text(
        "[channels]\n"
        + "".join(f'{c} = "{c}"\n' for c in columns[:6])
        + 'body_acc_2 = { name = "body_acc_2", unit = "g" }\n'
        + 'pitch_rate = { name = "pitch_rate", unit = "deg/s" }\n'
    )
    read, _ = read_log(log, read_channel_map(mapping))
    assert read.names[-2:] == ("pitch_rate", "body_acc_2")
    np.testing.assert_allclose(read["pitch_rate"], data[:, 7] * np.pi / 180, rtol=1e-12)
    np.testing.assert_allclose(read["body_acc_2"], data[:, 6] * 9.80665, rtol=1e-12)


def test_an_accelerometer_without_a_position_is_refused_by_name():
    from roadss.filter.augment import augment

    with pytest.raises(ValueError, match=r"body_acc_2 has no position.*\[sensors\]"):
        augment(build_model("full"), ("body_acc", "body_acc_2"), 200.0, 20.0, 2.56e-4)


# -------------------------------------------------------------------------- simulated


def test_simulated_gyros_and_accelerometers_against_the_body_s_motion():
    from roadss.road import paper_excitation
    from roadss.simulation.linear import simulate
    from roadss.simulation.sensor_effects import SensorEffects, apply_sensor_effects

    # second formulation: the angles and the point's displacement differentiated by central
    # differences at 4 kHz (error ~ h^2 f^3 relative: under 1e-4 of the norm at 10 Hz)
    fs = 4000.0
    exc = paper_excitation("C", speed=20.0, duration=3.0, fs=fs, random_state=5)
    res = simulate(build_model("full"), exc.time, exc.inputs)
    for angle in ("pitch", "roll"):
        slope = (res[angle][2:] - res[angle][:-2]) * fs / 2
        rate = res[f"{angle}_rate"][1:-1]
        assert np.linalg.norm(rate - slope) <= 1e-3 * np.linalg.norm(slope)
    x, y = -1.2, 0.7
    point = res["body_disp"] + x * res["pitch"] + y * res["roll"]
    second = (point[2:] - 2 * point[1:-1] + point[:-2]) * fs**2
    angular = np.vstack([res["pitch_acc"], res["roll_acc"]])
    effects = SensorEffects(accelerometers={"body_acc_2": (x, y)})
    read = apply_sensor_effects(exc.time, res["body_acc"][None], ["body_acc_2"], angular, effects)
    assert np.linalg.norm(read[0, 1:-1] - second) <= 1e-3 * np.linalg.norm(second)


def test_a_drive_with_three_accelerometers_gyros_and_wheel_accelerometers():
    from roadss.simulation.drives import simulate_drive
    from roadss.simulation.sensor_effects import SensorEffects

    corners = {"body_acc_2": (-1.3, 0.6), "body_acc_3": (1.0, -0.6)}
    effects = SensorEffects(
        (1.0, 0.6), accelerometers=corners, gyros=True, wheel_accelerometers=True
    )
    drive = simulate_drive(duration=2.0, fs=200.0, seed=3, effects=effects)
    assert drive.sensors.names[5:] == (
        "pitch_rate",
        "roll_rate",
        "wheel_acc_fl",
        "wheel_acc_fr",
        "wheel_acc_rl",
        "wheel_acc_rr",
        "body_acc_2",
        "body_acc_3",
    )
    # each accelerometer reads what body_acc reads when it alone sits there (same seed)
    alone = simulate_drive(duration=2.0, fs=200.0, seed=3, effects=SensorEffects((-1.3, 0.6)))
    np.testing.assert_allclose(drive.sensors["body_acc_2"], alone.sensors["body_acc"], rtol=1e-9)
    # a vehicle file's [sensors] places them where no effects are given (studies, comparisons)
    from roadss.vehicle.files import vehicle_template

    told = vehicle_template("full").with_sensors({"body_acc": (-1.3, 0.6)})
    filed = simulate_drive(told, duration=2.0, fs=200.0, seed=3)
    np.testing.assert_array_equal(filed.sensors.signals, alone.sensors.signals)
    with pytest.raises(ValueError, match="body_acc is placed by accelerometer="):
        SensorEffects(accelerometers={"body_acc": (0.1, 0.0)})


# -------------------------------------------------------------------------- estimated

FS, SPEED = 500.0, 20.0


def _accuracy(drive, estimate):
    """Worst wheel's band MAC (1-50 m) and the front tracks' IRI errors [%] against the truth
    (as examples/studies/real_cars.py scores them)."""
    from roadss.core.metrics import band_limit, mac
    from roadss.road.roughness import iri

    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = estimate.roads - estimate.roads.mean(axis=1, keepdims=True)
    worst = float(np.min(mac(band_limit(truth, FS, SPEED), band_limit(road, FS, SPEED))))
    errors = [
        100 * (estimate.iri[n] / iri(truth[i], SPEED / FS).iri - 1)
        for i, n in enumerate(("road_fl", "road_fr"))
    ]
    return worst, np.array(errors)


def _close_to_baseline(found, baseline):
    # the target for a declared effect: within 0.002 band MAC of the centre-of-gravity
    # drive's own accuracy, and its IRI within 1 % of that drive's
    assert found[0] >= baseline[0] - 0.002
    assert np.all(np.abs(found[1] - baseline[1]) <= 1.0)


@pytest.mark.parametrize("seed", [1, 2])
def test_declared_accelerometers_give_back_the_baseline_accuracy(seed, random_full_car):
    from roadss.simulation.drives import simulate_drive
    from roadss.simulation.sensor_effects import SensorEffects
    from roadss.vehicle.files import linear_vehicle
    from roadss.workflows.pipeline import estimate_road

    car = linear_vehicle(random_full_car(np.random.default_rng(10 + seed), 0.8, 1.25))

    def run(effects, told, identify=None):
        drive = simulate_drive(
            car, "C", seed, speed=SPEED, duration=30.0, fs=FS, snr_db=20.0, effects=effects
        )
        return _accuracy(
            drive, estimate_road(drive.sensors, SPEED, vehicle=told, identify=identify)
        )

    baseline = run(None, car)
    at = (0.4, 0.2) if seed == 1 else (-0.8, -0.5)
    _close_to_baseline(run(SensorEffects(at), car.with_sensors({"body_acc": at})), baseline)
    if seed == 1:  # three body accelerometers near the corners and the gyros, declared
        corners = {"body_acc": (1.0, 0.6), "body_acc_2": (-1.3, 0.6), "body_acc_3": (1.0, -0.6)}
        effects = SensorEffects(
            corners["body_acc"], accelerometers=dict(list(corners.items())[1:]), gyros=True
        )
        _close_to_baseline(run(effects, car.with_sensors(corners)), baseline)
    else:  # not declared: the position identified with the payload
        _close_to_baseline(run(SensorEffects(at), car, "payload,body_acc_x,body_acc_y"), baseline)


def test_the_position_is_identified():
    from roadss.identify import identify_vehicle
    from roadss.io.sensors import observation_set
    from roadss.simulation.drives import simulate_drive
    from roadss.simulation.sensor_effects import SensorEffects

    for seed, at in ((3, (0.4, 0.2)), (4, (-0.8, -0.5))):
        drive = simulate_drive(
            None,
            "C",
            seed,
            speed=SPEED,
            duration=30.0,
            fs=FS,
            snr_db=20.0,
            effects=SensorEffects(at),
        )
        found = identify_vehicle(
            observation_set(drive.sensors, "full"), SPEED, free="payload,body_acc_x,body_acc_y"
        )
        # regression guard: measured within 4 mm on 60-s drives (docs/real_cars.rst); 2 cm
        # leaves room for the shorter drive's larger spread
        assert np.hypot(*(np.array(list(found.positions.values())) - at)) <= 0.02
        assert found.vehicle.sensors["body_acc"] == pytest.approx(tuple(found.positions.values()))
        assert "body_acc_x" not in found.factors


def test_the_data_checks_read_gyros_and_placed_accelerometers():
    from roadss.estimate.sensor_checks import check_signs, check_unit_scale, flip_channels
    from roadss.simulation.drives import simulate_drive
    from roadss.simulation.sensor_effects import SensorEffects

    placed = {"body_acc": (0.4, 0.2), "body_acc_2": (-1.2, -0.6)}
    effects = SensorEffects((0.4, 0.2), accelerometers={"body_acc_2": (-1.2, -0.6)}, gyros=True)
    drive = simulate_drive(seed=6, duration=30.0, fs=200.0, snr_db=20.0, effects=effects)
    sensors = drive.sensors
    assert not check_signs(sensors, 15.0, accelerometers=placed).flipped
    assert check_signs(
        flip_channels(sensors, ("roll_rate",)), 15.0, accelerometers=placed
    ).flipped == ("roll_rate",)
    i = sensors.names.index("pitch_rate")
    in_degrees = sensors.signals.copy()
    in_degrees[i] *= 180.0 / np.pi
    found = check_unit_scale(
        type(sensors)(sensors.time, in_degrees, sensors.names), 15.0, accelerometers=placed
    )
    assert [f[0] for f in found.findings] == [("pitch_rate",)]


def test_the_commands_place_simulate_and_identify_accelerometers(tmp_path):
    import argparse
    import json

    from roadss.cli.options import accelerometer_position

    drive = tmp_path / "drive"
    placed = ("--accelerometer", "0.4,0.2", "--accelerometer", "body_acc_2=-1.2,0.7")
    res = run(
        "simulate",
        "--duration",
        "10",
        "--fs",
        "200",
        "--snr-db",
        "20",
        *placed,
        "--gyros",
        "--out",
        str(drive),
    )
    assert res.returncode == 0, res.stderr
    sensors = str(drive / "sensors.csv")
    res = run("estimate", sensors, "--speed", "15", "--out", str(tmp_path / "a"))
    assert res.returncode == 2 and "body_acc_2 has no position" in res.stderr
    with pytest.raises(argparse.ArgumentTypeError, match=r"expected \[NAME=\]X,Y"):
        accelerometer_position("0.4")
    assert accelerometer_position("body_acc_2=-1.2,0.7") == ("body_acc_2", (-1.2, 0.7))
    out = tmp_path / "b"
    res = run(
        "estimate",
        sensors,
        "--speed",
        "15",
        "--accelerometer",
        "body_acc_2=-1.2,0.7",
        "--identify",
        "payload,body_acc_x,body_acc_y",
        "--out",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    found = json.loads((out / "summary.json").read_text())["identified"]["parameters"]
    # regression guard: within 4 mm on 60-s drives (docs/real_cars.rst); 2 cm on 10 s
    assert abs(found["body_acc_x"]["value"] - 0.4) <= 0.02
    assert abs(found["body_acc_y"]["value"] - 0.2) <= 0.02


def test_the_position_s_names_and_coordinates():
    from roadss.identify.parameters import free_parameters, parameter_values, scaled_vehicle
    from roadss.vehicle.files import vehicle_template

    assert free_parameters("full", "all,body_acc_x,body_acc_y")[-2:] == ("body_acc_x", "body_acc_y")
    assert free_parameters("pitch", "payload,body_acc_x") == ("payload", "body_acc_x")
    with pytest.raises(ValueError, match="cannot identify 'body_acc_y' of a pitch car"):
        free_parameters("pitch", "body_acc_y")
    with pytest.raises(ValueError, match="cannot identify 'body_acc_x' of a quarter car"):
        free_parameters("quarter", "body_acc_x")
    # a position is an offset [m] from the prior's, not a factor
    values = parameter_values(("payload", "body_acc_x", "body_acc_y"), [np.log(1.2), 0.3, -0.1])
    assert values == pytest.approx({"payload": 1.2, "body_acc_x": 0.3, "body_acc_y": -0.1})
    prior = vehicle_template("full").with_sensors({"body_acc": (0.1, 0.2)})
    moved = scaled_vehicle(prior, values)
    assert moved.sensors["body_acc"] == pytest.approx((0.4, 0.1))
    assert moved.values["ms"] == pytest.approx(1.2 * prior.values["ms"])
