"""Vehicle logs: MDF4 and Parquet, channel maps, units, multi-rate channels, gaps, time base."""

import json
import subprocess
import sys

import numpy as np
import pytest
from cli_runner import run

from roadss.io.logs import ChannelMap, read_channel_map, read_log
from roadss.io.sensors import SensorData

MAP = """[channels]
body_acc = "AccZ_Body"
defl_fl = "SuspTravel_FL"
defl_fr = "SuspTravel_FR"
defl_rl = "SuspTravel_RL"
defl_rr = "SuspTravel_RR"
speed = "GPS_Speed"
"""
NAMES = {
    "body_acc": "AccZ_Body",
    "defl_fl": "SuspTravel_FL",
    "defl_fr": "SuspTravel_FR",
    "defl_rl": "SuspTravel_RL",
    "defl_rr": "SuspTravel_RR",
    "speed": "GPS_Speed",
}


def _write_mdf(path, channels):
    """channels: {name: (timestamps, samples, unit)}; each channel its own group (own rate)."""
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    for name, (t, x, unit) in channels.items():
        mdf.append([Signal(samples=np.asarray(x), timestamps=np.asarray(t), name=name, unit=unit)])
    mdf.save(path, overwrite=True)
    mdf.close()


def _sines(t0=100.0, duration=20.0):
    """Closed-form channels: acc in g at 500 Hz, deflections in mm at 250 Hz, speed in km/h at
    10 Hz, on a logger time base starting at t0."""
    t_acc = t0 + np.arange(int(duration * 500) + 1) / 500
    t_defl = t0 + 0.001 + np.arange(int(duration * 250)) / 250  # not aligned with the IMU
    t_gps = t0 - 0.05 + np.arange(int(duration * 10) + 2) / 10

    def acc(t):
        return 0.1 * np.sin(2 * np.pi * 1.3 * t)  # g

    def defl(t, k):
        return 10.0 * np.sin(2 * np.pi * (1.5 + 0.2 * k) * t + k)  # mm

    def kmh(t):
        return 72.0 + 3.6 * np.sin(2 * np.pi * 0.05 * t)

    channels = {"AccZ_Body": (t_acc, acc(t_acc), "g")}
    for k, c in enumerate(("FL", "FR", "RL", "RR")):
        channels[f"SuspTravel_{c}"] = (t_defl, defl(t_defl, k), "mm")
    channels["GPS_Speed"] = (t_gps, kmh(t_gps), "km/h")
    return channels, acc, defl, kmh


def test_mdf4_multi_rate_units_and_time_base(tmp_path):
    # The slowest measured channel, the 250 Hz deflections (offset by 1 ms from the IMU), is the
    # time base; the 500 Hz acceleration is low-passed (8th order at 100 Hz: a 1.3 Hz sine
    # passes to 1e-12) and interpolated by a cubic spline, whose error bound (w h)^4 / 384 of
    # the amplitude is below 1e-9 here; the 10 Hz speed's below 1e-7: both recombine to 1e-6.
    channels, acc, defl, kmh = _sines()
    _write_mdf(tmp_path / "log.mf4", channels)
    (tmp_path / "map.toml").write_text(MAP)
    sensors, report = read_log(tmp_path / "log.mf4", read_channel_map(tmp_path / "map.toml"))
    t = sensors.time
    assert report["fs"] == pytest.approx(250.0) and sensors.fs == pytest.approx(250.0)
    assert report["time_base"] == "the slowest channel (SuspTravel_FL)"
    # the common span only (deflections 100.001-119.997 s), on the deflections' own samples
    assert t[0] == pytest.approx(100.001) and t[-1] == pytest.approx(119.997)
    assert report["start_time"] == pytest.approx(t[0])
    inner = slice(25, -25)  # the zero-phase filter's end transients, 0.1 s
    err = np.abs(sensors["body_acc"] - 9.80665 * acc(t))[inner].max()
    assert err <= 1e-6 * 9.80665 * 0.1
    for k, c in enumerate(("fl", "fr", "rl", "rr")):
        np.testing.assert_allclose(sensors[f"defl_{c}"], 1e-3 * defl(t, k), rtol=0, atol=1e-15)
    assert np.abs(sensors.speed - kmh(t) / 3.6).max() <= 1e-6 * 20.0
    assert report["channels"]["body_acc"]["resampled"] == "low-passed and interpolated"
    assert report["channels"]["defl_fl"] == {
        "name": "SuspTravel_FL",
        "unit": "mm",
        "rate_hz": pytest.approx(250.0),
        "resampled": "as recorded",
    }
    assert report["deflection_band_hz"] == pytest.approx(125.0)


def test_a_given_rate_interpolates_the_slower_channels(tmp_path):
    # --fs 500 puts every channel on a 500 Hz grid from the common start: the 250 Hz
    # deflections are interpolated by a cubic spline (error bound below 1e-7 of the amplitude)
    channels, acc, defl, kmh = _sines()
    _write_mdf(tmp_path / "log.mf4", channels)
    (tmp_path / "map.toml").write_text(MAP)
    cmap = read_channel_map(tmp_path / "map.toml")
    sensors, report = read_log(tmp_path / "log.mf4", cmap, fs=500.0)
    t = sensors.time
    assert report["time_base"] == "given" and sensors.fs == pytest.approx(500.0)
    for k, c in enumerate(("fl", "fr", "rl", "rr")):
        assert np.abs(sensors[f"defl_{c}"] - 1e-3 * defl(t, k)).max() <= 1e-6 * 1e-2
    assert report["channels"]["defl_fl"]["resampled"] == "interpolated"


def test_a_faster_channel_is_low_passed_before_decimation(tmp_path):
    # 1 kHz acceleration onto a 200 Hz base: a 300 Hz tone would alias to 100 Hz; the 8th-order
    # filter at 80 Hz takes it down by (300/80)^8 ~ 4e4, while the 2 Hz content passes (1e-6).
    t = 50.0 + np.arange(10001) / 1000
    slow = np.sin(2 * np.pi * 2.0 * t)
    channels = {"AccZ_Body": (t, slow + 0.5 * np.sin(2 * np.pi * 300.0 * t), "m/s^2")}
    for c in ("FL", "FR", "RL", "RR"):
        channels[f"SuspTravel_{c}"] = (t, 0.01 * slow, "m")
    _write_mdf(tmp_path / "log.mf4", channels)
    cmap = ChannelMap({k: v for k, v in NAMES.items() if k != "speed"}, {})
    sensors, report = read_log(tmp_path / "log.mf4", cmap, fs=200.0)
    truth = np.sin(2 * np.pi * 2.0 * sensors.time)
    inner = slice(20, -20)  # the zero-phase filter's end transients, 0.1 s
    assert np.abs(sensors["body_acc"] - truth)[inner].max() <= 1e-4
    assert report["channels"]["body_acc"]["resampled"] == "low-passed and interpolated"
    assert report["time_base"] == "given"


def test_parquet_with_a_time_column_and_units_in_the_map(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = 3.0 + np.arange(2001) / 200
    cols = {"t": t, "acc": 0.2 * np.sin(t), **{f"d{c}": 5.0 * np.cos(t) for c in "1234"}}
    pq.write_table(pa.table(cols), tmp_path / "log.parquet")
    (tmp_path / "map.toml").write_text(
        '[channels]\ntime = "t"\nbody_acc = { name = "acc", unit = "g" }\n'
        + "".join(
            f'defl_{c} = {{ name = "d{i}", unit = "mm" }}\n'
            for i, c in zip("1234", ("fl", "fr", "rl", "rr"))
        )
    )
    sensors, report = read_log(tmp_path / "log.parquet", read_channel_map(tmp_path / "map.toml"))
    np.testing.assert_allclose(sensors.time, t)
    np.testing.assert_allclose(sensors["body_acc"], 9.80665 * 0.2 * np.sin(t), rtol=1e-12)
    np.testing.assert_allclose(sensors["defl_rr"], 5e-3 * np.cos(t), rtol=1e-12)
    assert sensors.speed is None and report["channels"]["defl_fl"]["unit"] == "mm"


@pytest.mark.parametrize(
    "change, match",
    [
        ({"SuspTravel_FL": "mm/h"}, "defl_fl: unit 'mm/h' is not a unit of length"),
        ({"AccZ_Body": "km/h"}, "body_acc: unit 'km/h' is not a unit of acceleration"),
    ],
)
def test_unknown_or_wrong_units_name_the_channel(tmp_path, change, match):
    channels, *_ = _sines(duration=4.0)
    for name, unit in change.items():
        t, x, _ = channels[name]
        channels[name] = (t, x, unit)
    _write_mdf(tmp_path / "log.mf4", channels)
    with pytest.raises(ValueError, match=match):
        read_log(tmp_path / "log.mf4", ChannelMap(NAMES, {}))


def test_map_and_file_disagreeing_on_a_unit(tmp_path):
    channels, *_ = _sines(duration=4.0)
    _write_mdf(tmp_path / "log.mf4", channels)
    with pytest.raises(ValueError, match="the file says 'mm', the map 'cm'"):
        read_log(tmp_path / "log.mf4", ChannelMap(NAMES, {"defl_fl": "cm"}))


def test_a_missing_channel_lists_the_closest_names(tmp_path):
    channels, *_ = _sines(duration=4.0)
    _write_mdf(tmp_path / "log.mf4", channels)
    names = dict(NAMES, defl_fl="SuspTravl_FL")
    with pytest.raises(ValueError, match="no channel 'SuspTravl_FL' .*closest: SuspTravel_FL"):
        read_log(tmp_path / "log.mf4", ChannelMap(names, {}))


def test_a_gap_is_an_error_with_its_times(tmp_path):
    channels, *_ = _sines(duration=6.0)
    t, x, unit = channels["SuspTravel_RL"]
    drop = (t > 102.0) & (t < 102.5)
    channels["SuspTravel_RL"] = (t[~drop], x[~drop], unit)
    _write_mdf(tmp_path / "log.mf4", channels)
    with pytest.raises(
        ValueError, match=r"'SuspTravel_RL' \(defl_rl\) has 1 gap.*101\.99\d-102\.50\d s"
    ):
        read_log(tmp_path / "log.mf4", ChannelMap(NAMES, {}))


@pytest.mark.parametrize(
    "text, match",
    [
        (
            '[channels]\nbody_ac = "x"\n',
            "unknown roadss channel 'body_ac'; did you mean 'body_acc'",
        ),
        ('[channels]\ndefl_fl = { name = "x", unit = "parsec" }\n', "defl_fl: unit 'parsec'"),
        ("[channels]\ndefl_fl = 3\n", "defl_fl must be a channel name"),
        ('[chanels]\nbody_acc = "x"\n', "needs one \\[channels\\] table"),
    ],
)
def test_channel_map_errors(tmp_path, text, match):
    (tmp_path / "map.toml").write_text(text)
    with pytest.raises(ValueError, match=match):
        read_channel_map(tmp_path / "map.toml")


def test_estimate_from_an_mdf4_log_on_the_loggers_time_base(tmp_path):
    # A drive of the paper's car logged as a data logger would: own channel names, g / mm /
    # km/h, a 500 Hz IMU, 250 Hz suspension potentiometers, 10 Hz GPS speed, time from 100 s.
    # roadss estimate with the map and no --speed: the road on the logger's time base. The
    # log's rates, units and time base cost nothing: the band MAC per wheel is the one of the
    # same drive given directly at one rate and speed (0.9992-0.9998 both, within 3e-6
    # measured; 1e-4 allowed). Regression guard: >= 0.995.
    from roadss.core.metrics import band_limit, mac
    from roadss.simulation.drives import simulate_drive
    from roadss.workflows.pipeline import estimate_road

    drive = simulate_drive(speed=15.0, duration=40.0, fs=500.0, seed=4)
    t = 100.0 + drive.sensors.time
    channels = {"AccZ_Body": (t, drive.sensors["body_acc"] / 9.80665, "g")}
    for c in ("fl", "fr", "rl", "rr"):
        channels[f"SuspTravel_{c.upper()}"] = (t[::2], 1e3 * drive.sensors[f"defl_{c}"][::2], "mm")
    t_gps = t[::50]
    channels["GPS_Speed"] = (t_gps, np.full(t_gps.size, 15.0 * 3.6), "km/h")
    _write_mdf(tmp_path / "drive.mf4", channels)
    (tmp_path / "map.toml").write_text(MAP)
    res = run(
        "estimate", str(tmp_path / "drive.mf4"), "--channels", str(tmp_path / "map.toml"),
        "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    import pandas as pd

    profile = pd.read_csv(tmp_path / "out" / "profile.csv")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert profile["time"].iloc[0] == pytest.approx(100.0, abs=0.01)
    assert summary["start_time"] == pytest.approx(profile["time"].iloc[0])
    assert summary["source"]["channels"]["defl_fl"]["rate_hz"] == pytest.approx(250.0)
    # the time base is the potentiometers' 250 Hz (the slowest measured channel): the same
    # drive given directly at that rate is the one to match
    assert summary["source"]["fs"] == pytest.approx(250.0)
    keep = np.isin(np.round(t, 6), np.round(profile["time"].to_numpy(), 6))
    truth = drive.roads[:, keep]
    est = profile[["road_fl", "road_fr", "road_rl", "road_rr"]].to_numpy().T
    # the road under a wheel off the road is not known (NaN where the lift-off detector flags,
    # near lifts included: 2 % of this class C drive's samples have a wheel flagged, and the
    # same drive with tyres that never pull lifts one in 0.2-0.5 % of them): compared where
    # every road is known, most of the drive
    known = ~np.isnan(est).any(axis=0)
    assert known.mean() > 0.95
    truth, est = truth[:, known], est[:, known]
    truth, est = truth - truth.mean(1, keepdims=True), est - est.mean(1, keepdims=True)
    band = mac(band_limit(truth, 250.0, 15.0), band_limit(est, 250.0, 15.0))
    s = drive.sensors
    at_250 = SensorData(s.time[keep], s.signals[:, keep], s.names)
    direct = estimate_road(at_250, 15.0).roads[:, known]
    direct = direct - direct.mean(1, keepdims=True)
    same = mac(band_limit(truth, 250.0, 15.0), band_limit(direct, 250.0, 15.0))
    assert np.all(band >= same - 1e-4), (band, same)
    assert np.all(band >= 0.995), band


def test_parquet_output_is_the_csv_output_at_full_precision(tmp_path):
    import pandas as pd
    import pyarrow.parquet as pq

    from roadss.simulation.drives import simulate_drive
    from roadss.workflows.pipeline import estimate_road

    drive = simulate_drive(speed=15.0, duration=10.0, fs=200.0, seed=2)
    est = estimate_road(drive.sensors, 15.0)
    csv_paths = est.write(tmp_path / "csv")
    parquet_paths = est.write(tmp_path / "pq", format="parquet")
    assert [p.name for p in parquet_paths[:2]] == ["profile.parquet", "profile_distance.parquet"]
    for a, b in zip(csv_paths[:2], parquet_paths[:2]):
        text, table = pd.read_csv(a), pq.read_table(b).to_pandas()
        assert list(text.columns) == list(table.columns)
        # the CSV's 9 significant digits round by half a unit of the last, 5e-9 relative at most
        np.testing.assert_allclose(text.to_numpy(), table.to_numpy(), rtol=5e-9, atol=1e-15)
    np.testing.assert_array_equal(pq.read_table(parquet_paths[0])["time"], drive.sensors.time)
    with pytest.raises(ValueError, match="format"):
        est.write(tmp_path / "x", format="xlsx")


def test_units_in_capitals_and_a_name_in_two_groups(tmp_path):
    channels, _, _, kmh = _sines(duration=4.0)
    t, x, _ = channels["GPS_Speed"]
    channels["GPS_Speed"] = (t, x, "KM/H")
    _write_mdf(tmp_path / "log.mf4", channels)
    sensors, report = read_log(tmp_path / "log.mf4", ChannelMap(NAMES, {}))
    assert np.abs(sensors.speed - kmh(sensors.time) / 3.6).max() <= 1e-5
    t, x, unit = channels["AccZ_Body"]
    channels["AccZ_Body_copy"] = (t, x, unit)
    _write_mdf(tmp_path / "twice.mf4", {**channels})
    from asammdf import MDF, Signal

    mdf = MDF(tmp_path / "twice.mf4")
    mdf.append([Signal(x, t, name="AccZ_Body", unit="g")])
    mdf.save(tmp_path / "twice.mf4", overwrite=True)
    mdf.close()
    with pytest.raises(ValueError, match="'AccZ_Body' .* is in several groups"):
        read_log(tmp_path / "twice.mf4", ChannelMap(NAMES, {}))


@pytest.mark.parametrize("suffix", [".mf4", ".parquet"])
def test_a_file_the_library_cannot_read(tmp_path, suffix):
    (tmp_path / f"bad{suffix}").write_bytes(b"not a log at all\x00\x01")
    with pytest.raises(ValueError, match="is not a readable"):
        read_log(tmp_path / f"bad{suffix}", ChannelMap(NAMES, {}))
    res = subprocess.run(
        [sys.executable, "-m", "roadss.cli", "estimate", str(tmp_path / f"bad{suffix}"),
         "--out", str(tmp_path / "out")],
        capture_output=True, text=True,
    )  # fmt: skip
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1, res.stderr
    assert not (tmp_path / "out").exists()


def test_a_speed_channel_that_stops_is_read_and_one_that_reverses_is_refused(tmp_path):
    """A 10 Hz speed that brakes to 0, stands 3 s and drives off: its spline on the 500 Hz
    grid dips below 0 beside the stop (a cubic's overshoot), which is the stop, not reversing;
    a recorded negative speed is refused."""
    from roadss.road.distance import STANDSTILL

    channels, *_ = _sines()
    t_gps = channels["GPS_Speed"][0]
    kmh = np.interp(t_gps - t_gps[0], [0, 6, 8, 11, 13, 21], [50, 50, 0, 0, 50, 50])
    channels["GPS_Speed"] = (t_gps, kmh, "km/h")
    _write_mdf(tmp_path / "log.mf4", channels)
    (tmp_path / "map.toml").write_text(MAP)
    sensors, _ = read_log(tmp_path / "log.mf4", read_channel_map(tmp_path / "map.toml"))
    stood = (sensors.time > t_gps[0] + 8.5) & (sensors.time < t_gps[0] + 10.5)
    assert np.all(sensors.speed[stood] == STANDSTILL) and sensors.speed.min() == STANDSTILL
    # the spline's overshoot at the kinks, above as below: within 1 % of the 50 km/h
    assert abs(sensors.speed.max() - 50 / 3.6) <= 0.01 * 50 / 3.6
    channels["GPS_Speed"] = (t_gps, np.where(t_gps > t_gps[0] + 9, -2.0, kmh), "km/h")
    _write_mdf(tmp_path / "back.mf4", channels)
    with pytest.raises(ValueError, match="channel speed must be >= 0"):
        read_log(tmp_path / "back.mf4", read_channel_map(tmp_path / "map.toml"))
