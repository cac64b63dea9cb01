import numpy as np
import pytest

from roadss import full_car
from roadss.io.sensors import SensorData, add_noise, observation_set, read_sensor_csv
from roadss.road import paper_excitation
from roadss.simulation.linear import simulate


@pytest.fixture(scope="module")
def sensors():
    exc = paper_excitation("D", speed=15.0, duration=5.0, fs=200.0, random_state=4)
    return SensorData.from_simulation(
        simulate(full_car(), exc.time, exc.inputs), optional=("pitch_acc",)
    )


def test_observation_sets_follow_the_paper(sensors):
    q = observation_set(sensors, "quarter")
    assert q.names == ("defl", "body_acc")
    np.testing.assert_allclose(
        q.signals[0], np.mean([sensors[f"defl_{c}"] for c in ("fl", "fr", "rl", "rr")], axis=0)
    )
    p = observation_set(sensors, "pitch")
    assert p.names == ("defl_front", "defl_rear", "body_acc")
    np.testing.assert_allclose(p.signals[1], (sensors["defl_rl"] + sensors["defl_rr"]) / 2)
    r = observation_set(sensors, "roll")
    assert r.names == ("defl_left", "defl_right", "body_acc")
    np.testing.assert_allclose(r.signals[0], (sensors["defl_fl"] + sensors["defl_rl"]) / 2)
    f = observation_set(sensors, "full")
    assert f.names[-1] == "pitch_acc"


def test_noise_has_requested_power():
    rng = np.random.default_rng(0)
    x = np.vstack([np.sin(np.linspace(0, 300, 200000)), 5 * rng.standard_normal(200000)])
    for snr in (0.9, 5.0, 9.5):
        noisy = add_noise(x, snr, random_state=1)
        measured = 10 * np.log10(np.var(x, axis=1) / np.var(noisy - x, axis=1))
        # 2e5 samples: the noise variance estimate has relative std sqrt(2/2e5) = 0.3 % = 0.014 dB
        np.testing.assert_allclose(measured, snr, atol=0.05)
    assert np.array_equal(add_noise(x, 3.0, random_state=5), add_noise(x, 3.0, random_state=5))


def test_csv_round_trip(sensors, tmp_path):
    sensors.to_csv(tmp_path / "s.csv")
    back = read_sensor_csv(tmp_path / "s.csv")
    assert back.names == sensors.names
    np.testing.assert_allclose(back.signals, sensors.signals, rtol=1e-8, atol=1e-14)


def test_the_logger_time_base_is_kept(sensors, tmp_path):
    """A logger's clock does not start at 0; the estimate's rows keep its times."""
    from roadss.workflows.pipeline import estimate_road

    logged = SensorData(sensors.time + 3600.0, sensors.signals, sensors.names)
    logged.to_csv(tmp_path / "logged.csv")
    back = read_sensor_csv(tmp_path / "logged.csv")
    np.testing.assert_allclose(back.time, sensors.time + 3600.0, rtol=1e-12)
    est = estimate_road(back, 15.0, model="quarter", method="kalman")
    assert est.time[0] == pytest.approx(3600.0) and est.distance[0] == 0.0
    assert est.summary()["start_time"] == pytest.approx(3600.0)


def test_speed_column_round_trip_and_untouched_by_noise(sensors, tmp_path):
    v = np.linspace(10.0, 20.0, sensors.time.size)
    with_speed = SensorData(sensors.time, sensors.signals, sensors.names, v)
    with_speed.with_noise(5.0, random_state=0).to_csv(tmp_path / "v.csv")
    back = read_sensor_csv(tmp_path / "v.csv")
    assert (
        back.names == sensors.names
    )  # speed is not a sensor channel: observation sets never see it
    np.testing.assert_allclose(back.speed, v, rtol=1e-9)
    sensors.to_csv(tmp_path / "s.csv")
    assert read_sensor_csv(tmp_path / "s.csv").speed is None


def test_accelerometer_only_csv(tmp_path):
    header = "time,body_acc,wheel_acc_fl,wheel_acc_fr,wheel_acc_rl,wheel_acc_rr,pitch_acc"
    rows = [f"{i * 0.01},0.1,0.2,0.3,0.4,0.5,0.01" for i in range(300)]
    s = read_sensor_csv(_write(tmp_path, header, rows))
    assert s.names == (
        "body_acc",
        "pitch_acc",
        "wheel_acc_fl",
        "wheel_acc_fr",
        "wheel_acc_rl",
        "wheel_acc_rr",
    )
    assert observation_set(s, "full").names == s.names
    with pytest.raises(
        ValueError, match="quarter model's observation set needs the four suspension deflections"
    ):
        observation_set(s, "quarter")
    # neither the deflections nor all four wheel accelerations: named
    with pytest.raises(ValueError, match=r"lacks column\(s\) defl_fl.*or wheel_acc_fl"):
        read_sensor_csv(
            _write(
                tmp_path, "time,body_acc,wheel_acc_fl", [f"{i * 0.01},0.1,0.2" for i in range(300)]
            )
        )


def _write(tmp_path, header, rows):
    path = tmp_path / "bad.csv"
    path.write_text(header + "\n" + "\n".join(rows) + ("\n" if rows else ""))
    return path


HEADER = "time,body_acc,defl_fl,defl_fr,defl_rl,defl_rr"


def _rows(n=500, dt=0.01):
    return [f"{i * dt},0.1,0.01,0.02,0.03,0.04" for i in range(n)]


@pytest.mark.parametrize(
    "case,match",
    [
        ("missing", "does not exist"),
        ("empty", "empty"),
        ("columns", "lacks column"),
        ("nan", "NaN"),
        ("text", "non-numeric"),
        ("decreasing", "strictly increasing"),
        ("nonuniform", "uniformly"),
        ("short", "at least 2 s"),
        ("speed", "must be >= 0 \\(m/s; the model drives forwards\\), got -1 at row 12"),
    ],
)
def test_reader_rejects_bad_files(tmp_path, case, match):
    rows = _rows()
    if case == "missing":
        path = tmp_path / "nope.csv"
    elif case == "empty":
        path = tmp_path / "empty.csv"
        path.write_text("")
    elif case == "columns":
        path = _write(tmp_path, "time,body_acc,defl_fl", [r.rsplit(",", 3)[0] for r in rows])
    elif case == "nan":
        rows[10] = "0.1,nan,0.01,0.02,0.03,0.04"
        path = _write(tmp_path, HEADER, rows)
    elif case == "text":
        rows[10] = "0.1,abc,0.01,0.02,0.03,0.04"
        path = _write(tmp_path, HEADER, rows)
    elif case == "decreasing":
        rows[10], rows[11] = rows[11], rows[10]
        path = _write(tmp_path, HEADER, rows)
    elif case == "nonuniform":
        rows[10] = "0.1005,0.1,0.01,0.02,0.03,0.04"
        path = _write(tmp_path, HEADER, rows)
    elif case == "speed":
        rows = [r + ",12.5" for r in rows]
        rows[10] = rows[10][:-4] + "-1"
        path = _write(tmp_path, HEADER + ",speed", rows)
    else:
        path = _write(tmp_path, HEADER, _rows(n=150))
    with pytest.raises(ValueError, match=match):
        read_sensor_csv(path)
