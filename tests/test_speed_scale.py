"""The speed channel's scale against the GPS distance (roadss.network.speed_scale), in a survey.

References: the simulated drive's speed channel is exact, so its measured scale is 1 and a
channel multiplied by 1.02 has the scale 1 / 1.02, each to the matched distance's own error:
with fixes of 3 m noise at each end of a run of L >= 1 km, a standard deviation of at most
3 m * sqrt(2) / 1 km = 0.42 %, so 1.3 % holds three of them. With the speed corrected the drive's
passes are those of the exact channel, to the IRI's own change with a 0.1-0.2 % speed error
(about half of it, docs/real_cars.rst): within 0.5 %.
"""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from roadss.network.fleet import simulate_fleet
from roadss.network.referencing import segments
from roadss.network.speed_scale import speed_scale
from roadss.workflows.survey import read_manifest, survey_drive


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet")
    fleet = simulate_fleet(out, km=1.5, n_vehicles=1, n_drives=1, n_periods=1, random_state=11)
    row = read_manifest(out / "manifest.csv").iloc[0].to_dict()
    return fleet, row, segments(fleet.network, 100.0)


def test_a_speed_channel_off_by_2_percent_is_measured_and_corrected(drive, tmp_path):
    fleet, row, table = drive
    exact = survey_drive(row, fleet.network, table)
    assert abs(exact.record["speed_scale"] - 1.0) < 0.013
    assert not any("speed channel reads" in w for w in exact.record["warnings"])
    data = pd.read_csv(row["file"])
    data["speed"] *= 1.02
    scaled_file = tmp_path / "scaled.csv"
    data.to_csv(scaled_file, index=False)
    scaled = survey_drive(dict(row, file=str(scaled_file)), fleet.network, table)
    assert abs(scaled.record["speed_scale"] * 1.02 - 1.0) < 0.013
    (message,) = [w for w in scaled.record["warnings"] if "speed channel reads" in w]
    assert "+2." in message and "the speed is scaled by" in message
    both = exact.passes.merge(scaled.passes, on=["road_id", "segment", "direction"])
    kept = both[(both["excluded_x"] == "") & (both["excluded_y"] == "")]
    assert len(kept) >= 5
    assert np.median(np.abs(kept["mri_y"] / kept["mri_x"] - 1)) < 0.005


def test_no_run_long_enough_gives_no_scale():
    matched = SimpleNamespace(
        run=np.array([0, 0, -1]),
        time=np.array([0.0, 1.0, 2.0]),
        travelled=np.array([0.0, 15.0, np.nan]),
    )
    scale = speed_scale(matched, np.linspace(0, 2, 201), np.full(201, 15.0))
    assert np.isnan(scale.scale) and not scale.significant and scale.runs == 0
    with pytest.raises(ValueError, match="time and speed"):
        speed_scale(matched, np.zeros(3), np.zeros(4))
