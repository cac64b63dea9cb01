"""GPS channels: the fixes of sensor CSVs written both ways a logger writes them, of Parquet and
MDF4 logs through a channel map, and the messages of bad input.

The references are the fixes the tests write (exact values, so equality is exact up to the
CSV's printed digits)."""

import numpy as np
import pandas as pd
import pytest

from roadss.io.gps import GpsTrack, read_gps
from roadss.io.logs import ChannelMap, read_channel_map, read_log
from roadss.io.sensors import read_sensor_csv
from roadss.vehicle.models import FULL_CORNERS

FS = 100.0  # sensor rate [Hz]
GPS_RATE = 5.0  # fixes per second


def _fixes(seed, duration=10.0):
    """Fix times on the sensor grid and their positions, speeds, hdop (a drive near Berlin)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / GPS_RATE) + 0.03
    lat = 52.5 + 1e-5 * np.arange(t.size) + 1e-6 * rng.standard_normal(t.size)
    lon = 13.4 + 2e-5 * np.arange(t.size) + 1e-6 * rng.standard_normal(t.size)
    return {
        "time": t,
        "latitude": lat,
        "longitude": lon,
        "gps_speed": 20 + rng.standard_normal(t.size),
        "hdop": rng.uniform(0.8, 2.0, t.size),
    }


def _sensor_frame(fixes, style, duration=10.0):
    """A roadss sensor CSV's table at FS with the GPS columns held or empty between fixes."""
    t = np.round(np.arange(0.0, duration, 1.0 / FS), 6)
    frame = pd.DataFrame({"time": t, "body_acc": np.sin(t)})
    for c in ("fl", "fr", "rl", "rr"):
        frame[f"defl_{c}"] = 0.01 * np.cos(t)
    frame["speed"] = 20.0
    index = np.searchsorted(t, fixes["time"] - 1e-9)  # the first sample at or after each fix
    for name in ("latitude", "longitude", "gps_speed", "hdop"):
        column = np.full(t.size, np.nan)
        column[index] = fixes[name]
        if style == "held":  # the last fix until the next; nothing before the first
            column = pd.Series(column).ffill().to_numpy()
        frame[name] = column
    return frame, t[index]


@pytest.mark.parametrize("style", ["held", "empty"])
@pytest.mark.parametrize("seed", [0, 1])
def test_sensor_csv_of_both_logger_styles(tmp_path, style, seed):
    fixes = _fixes(seed)
    frame, times = _sensor_frame(fixes, style)
    path = tmp_path / "drive.csv"
    frame.to_csv(path, index=False, float_format="%.12g")
    track = read_gps(path)
    np.testing.assert_allclose(track.time, times, rtol=0, atol=1e-9)
    for name in ("latitude", "longitude", "gps_speed", "hdop"):
        np.testing.assert_allclose(getattr(track, name), fixes[name], rtol=1e-11)
    assert track.altitude is None and track.heading is None
    assert read_sensor_csv(path).time.size == frame.shape[0]  # the sensor reader ignores them


def test_parquet_log_through_a_channel_map_with_units(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    fixes = _fixes(2)
    speed_field = pa.field("GNSS_Speed", pa.float64(), metadata={"unit": "km/h"})
    table = pa.table(
        {
            "t": fixes["time"] + 1000.0,  # a logger's clock
            "GNSS_Lat": np.radians(fixes["latitude"]),
            "GNSS_Lon": np.radians(fixes["longitude"]),
            "GNSS_Speed": pa.array(3.6 * fixes["gps_speed"]),
            "AccZ": np.zeros(fixes["time"].size),
        }
    ).cast(
        pa.schema(
            [
                ("t", pa.float64()),
                ("GNSS_Lat", pa.float64()),
                ("GNSS_Lon", pa.float64()),
                speed_field,
                ("AccZ", pa.float64()),
            ]
        )
    )
    pq.write_table(table, tmp_path / "log.parquet")
    channels = ChannelMap(
        {
            "time": "t",
            "latitude": "GNSS_Lat",
            "longitude": "GNSS_Lon",
            "gps_speed": "GNSS_Speed",
            "body_acc": "AccZ",  # not a GPS channel: ignored
        },
        {"latitude": "rad", "longitude": "rad"},
    )
    track = read_gps(tmp_path / "log.parquet", channels)
    np.testing.assert_allclose(track.time, fixes["time"] + 1000.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(track.latitude, fixes["latitude"], rtol=1e-13)
    np.testing.assert_allclose(track.longitude, fixes["longitude"], rtol=1e-13)
    np.testing.assert_allclose(track.gps_speed, fixes["gps_speed"], rtol=1e-13)


def test_csv_log_through_a_channel_map(tmp_path):
    fixes = _fixes(4)
    frame = pd.DataFrame(
        {"t_s": fixes["time"], "Lat": fixes["latitude"], "Lon": fixes["longitude"]}
    )
    frame.to_csv(tmp_path / "log.csv", index=False, float_format="%.12g")
    channels = ChannelMap({"time": "t_s", "latitude": "Lat", "longitude": "Lon"}, {})
    track = read_gps(tmp_path / "log.csv", channels)
    np.testing.assert_allclose(track.latitude, fixes["latitude"], rtol=1e-11)
    np.testing.assert_allclose(track.time, fixes["time"], rtol=0, atol=1e-9)


def test_mdf4_log_with_its_own_names(tmp_path):
    from asammdf import MDF, Signal

    fixes = _fixes(3)
    mdf = MDF(version="4.10")
    mdf.append(
        [
            Signal(fixes["latitude"], fixes["time"], name="Lat", unit="deg"),
            Signal(fixes["longitude"], fixes["time"], name="Lon", unit="deg"),
            Signal(100 * fixes["hdop"], fixes["time"], name="Alt", unit="cm"),
        ]
    )
    mdf.save(tmp_path / "log.mf4", overwrite=True)
    mdf.close()
    channels = ChannelMap({"latitude": "Lat", "longitude": "Lon", "altitude": "Alt"}, {})
    track = read_gps(tmp_path / "log.mf4", channels)
    np.testing.assert_allclose(track.latitude, fixes["latitude"], rtol=1e-13)
    np.testing.assert_allclose(track.altitude, fixes["hdop"], rtol=1e-13)  # cm -> m


def _write(tmp_path, frame):
    path = tmp_path / "bad.csv"
    frame.to_csv(path, index=False, float_format="%.12g")
    return path


@pytest.mark.parametrize("drop", ["latitude", "longitude"])
def test_a_drive_without_gps_names_the_channel(tmp_path, drop):
    frame, _ = _sensor_frame(_fixes(0), "empty")
    with pytest.raises(ValueError, match=f"no {drop} channel: the drive has no GPS"):
        read_gps(_write(tmp_path, frame.drop(columns=drop)))


def test_a_log_map_without_gps_names_the_channel(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"time": [0.0, 1.0], "latitude": [52.0, 52.1]}), tmp_path / "l.parquet")
    with pytest.raises(ValueError, match="no longitude channel"):
        read_gps(tmp_path / "l.parquet")


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"latitude": 95.0}, r"latitude: 95 at .* outside \[-90, 90\] degrees"),
        ({"longitude": -181.0}, r"longitude: -181 at .* outside \[-180, 180\]"),
        ({"time": 0.0}, "time must be strictly increasing"),
        ({"hdop": np.nan}, "channel hdop is empty at the fix of"),
        ({"latitude": "52,5"}, "column 'latitude' holds a non-numeric value '52,5'"),
    ],
)
def test_bad_values_give_their_message(tmp_path, change, match):
    frame, _ = _sensor_frame(_fixes(0), "empty")
    row = int(np.flatnonzero(frame["latitude"].notna())[3])
    for column, value in change.items():
        frame[column] = frame[column].astype(object)
        frame.loc[row, column] = value
    with pytest.raises(ValueError, match=match):
        read_gps(_write(tmp_path, frame))


def test_no_fix_at_all(tmp_path):
    frame, _ = _sensor_frame(_fixes(0), "empty")
    frame["latitude"] = np.nan
    with pytest.raises(ValueError, match="hold no fix"):
        read_gps(_write(tmp_path, frame))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"time": [0.0, 1.0, 1.0]}, "time: must be strictly increasing"),
        ({"latitude": [1.0, np.nan, 2.0]}, "latitude: NaN or infinite value at fix 1"),
        ({"longitude": [1.0, 2.0]}, r"longitude: expected shape \(3,\)"),
        ({"gps_speed": [1.0, -1.0, 2.0]}, "gps_speed: must be >= 0"),
    ],
)
def test_track_checks(kwargs, match):
    args = {"time": [0.0, 1.0, 2.0], "latitude": [1.0, 1.1, 1.2], "longitude": [2.0, 2.1, 2.2]}
    with pytest.raises(ValueError, match=match):
        GpsTrack(**{**args, **kwargs})


def test_one_channel_map_file_serves_the_sensors_and_the_gps(tmp_path):
    # A logger's Parquet file with the sensors at 200 Hz and the fixes held between updates;
    # one TOML map names both: read_log takes the sensors, read_gps the fixes.
    import pyarrow as pa
    import pyarrow.parquet as pq

    fixes = _fixes(5)
    t = np.arange(fixes["time"][0], fixes["time"][-1] + 0.1, 0.005)
    held = np.searchsorted(fixes["time"], t, side="right") - 1
    rng = np.random.default_rng(5)
    columns = {"t": t, "AccZ": rng.normal(0, 1, t.size)}
    columns.update({f"Susp{c.upper()}": rng.normal(0, 0.01, t.size) for c in FULL_CORNERS})
    columns.update({"Lat": fixes["latitude"][held], "Lon": fixes["longitude"][held]})
    pq.write_table(pa.table(columns), tmp_path / "log.parquet")
    defl = "\n".join(f'defl_{c} = "Susp{c.upper()}"' for c in FULL_CORNERS)
    (tmp_path / "map.toml").write_text(
        f'[channels]\ntime = "t"\nbody_acc = "AccZ"\n{defl}\n'
        'latitude = { name = "Lat", unit = "deg" }\nlongitude = "Lon"\n'
    )
    channels = read_channel_map(tmp_path / "map.toml")
    sensors, _ = read_log(tmp_path / "log.parquet", channels)
    assert "latitude" not in sensors.names and sensors.time.size == t.size
    track = read_gps(tmp_path / "log.parquet", channels)
    np.testing.assert_allclose(track.latitude, fixes["latitude"], rtol=1e-13)
    np.testing.assert_allclose(track.time, fixes["time"], rtol=0, atol=0.005)
    (tmp_path / "bad.toml").write_text('[channels]\nlatitude = { name = "Lat", unit = "km" }\n')
    with pytest.raises(ValueError, match="unit 'km' is not a unit of angle"):
        read_channel_map(tmp_path / "bad.toml")
