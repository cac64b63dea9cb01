"""A noisy log at several rates: the estimate on the slowest channel's time base."""

import numpy as np
import pytest

from roadss.core.metrics import band_limit, mac
from roadss.io.logs import read_channel_map, read_log
from roadss.io.sensors import SensorData
from roadss.simulation.drives import simulate_drive
from roadss.workflows.pipeline import estimate_road

MAP = """
[channels]
body_acc = "AccZ_Body"
defl_fl = "SuspTravel_FL"
defl_fr = "SuspTravel_FR"
defl_rl = "SuspTravel_RL"
defl_rr = "SuspTravel_RR"
"""


def _write_mdf(path, channels):
    """channels: {name: (timestamps, samples, unit)}; each channel its own group (own rate)."""
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    for name, (t, x, unit) in channels.items():
        mdf.append([Signal(samples=np.asarray(x), timestamps=np.asarray(t), name=name, unit=unit)])
    mdf.save(path, overwrite=True)
    mdf.close()


@pytest.mark.parametrize("seed", [2])
def test_a_noisy_multi_rate_log_estimates_as_the_same_drive_at_one_rate(tmp_path, seed):
    # The paper's car at 20 dB, IMU at 500 Hz, potentiometers at 250 Hz (each channel's noise
    # white at its own rate). On the potentiometers' 250 Hz base the estimate must be the one of
    # the same samples given at one rate (a second formulation; 2e-3 band MAC allowed for the
    # IMU's low-pass), and the profile's rms that of the true road (5 %: the band MAC 0.997+
    # leaves less). Interpolated up to 500 Hz, the potentiometers' noise would be missing above
    # 125 Hz, where the noise floor is read: measured 0.985-0.995 and 26-36 mm against 15.6 mm.
    drive = simulate_drive(speed=20.0, duration=40.0, fs=500.0, seed=seed, snr_db=20.0)
    t = 100.0 + drive.sensors.time
    channels = {"AccZ_Body": (t, drive.sensors["body_acc"], "m/s^2")}
    for c in ("fl", "fr", "rl", "rr"):
        channels[f"SuspTravel_{c.upper()}"] = (t[::2], drive.sensors[f"defl_{c}"][::2], "m")
    _write_mdf(tmp_path / "drive.mf4", channels)
    (tmp_path / "map.toml").write_text(MAP)
    sensors, report = read_log(tmp_path / "drive.mf4", read_channel_map(tmp_path / "map.toml"))
    assert report["fs"] == pytest.approx(250.0)
    keep = np.isin(np.round(t, 6), np.round(sensors.time, 6))
    truth = drive.roads[:, keep] - drive.roads[:, keep].mean(axis=1, keepdims=True)
    est = estimate_road(sensors, 20.0).roads
    s = drive.sensors
    same = estimate_road(SensorData(s.time[keep], s.signals[:, keep], s.names), 20.0).roads

    def band_mac(roads):
        roads = roads - roads.mean(axis=1, keepdims=True)
        return mac(band_limit(truth, 250.0, 20.0), band_limit(roads, 250.0, 20.0))

    assert np.all(band_mac(est) >= band_mac(same) - 2e-3), (band_mac(est), band_mac(same))
    rms = est.std(axis=1) / truth.std(axis=1)
    assert np.all(np.abs(rms - 1) < 0.05), rms
