"""Every file an estimate writes is read back by roadss with the values it wrote."""

import json

import numpy as np
import pytest

from roadss.io.sensors import read_sensor_csv
from roadss.road.files import read_profile
from roadss.simulation.drives import simulate_drive
from roadss.workflows.pipeline import estimate_road


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("estimate")
    drive = simulate_drive(speed=15.0, duration=12.0, fs=200.0, seed=3, snr_db=30.0)
    drive.write(out / "drive")
    sensors = read_sensor_csv(out / "drive" / "sensors.csv")
    estimate = estimate_road(sensors, 15.0, identify="none")
    estimate.write(out / "result")
    return drive, sensors, estimate, out


def test_the_sensor_file_reads_back_as_written(written):
    drive, sensors, _, _ = written
    assert sensors.names == drive.sensors.names
    # written to 9 significant digits (write_columns' default): each value within half a unit
    # of its last digit (and a float64 rounding)
    for name in sensors.names:
        x = drive.sensors[name]
        assert np.all(np.abs(sensors[name] - x) <= (5e-9 + 1e-15) * np.abs(x))


def test_the_erd_and_the_distance_csv_hold_the_same_roads(written):
    _, _, estimate, out = written
    erd = read_profile(out / "result" / "profile.erd")
    csv = read_profile(out / "result" / "profile_distance.csv")
    grid, on_grid = estimate.on_distance_grid()
    assert set(erd.names) == set(estimate.road_names)
    # the ERD holds 10 significant digits, the CSV 9: each value within half a unit of its last
    for name, road in zip(estimate.road_names, on_grid):
        assert np.all(np.abs(erd.tracks[name] - road) <= (5e-10 + 1e-15) * np.abs(road))
        assert np.all(np.abs(csv.tracks[name] - road) <= (5e-9 + 1e-15) * np.abs(road))
    np.testing.assert_allclose(csv.distance, grid, rtol=0, atol=1e-9 * grid[-1])


def test_the_erd_says_where_each_track_starts(written):
    # the front wheels' roads lie a wheelbase (2.87 m, the paper's car) ahead of the rear ones'
    _, _, estimate, out = written
    header = (out / "result" / "profile.erd").read_text().split("\nEND\n")[0]
    start = float(estimate.on_distance_grid()[0][0])
    for name in estimate.road_names:
        offset = {"road_fl": 2.87, "road_fr": 2.87, "road_rl": 0.0, "road_rr": 0.0}[name]
        assert f"{name[:8]} first sample at {start + offset:.6f} m" in header


def test_the_summary_is_json_with_the_estimates_figures(written):
    _, _, estimate, out = written
    summary = json.loads((out / "result" / "summary.json").read_text())
    assert summary["iri_per_road"] == pytest.approx(estimate.iri, rel=1e-12)
    assert summary["road_offsets"] == {
        "road_fl": 2.87,
        "road_fr": 2.87,
        "road_rl": 0.0,
        "road_rr": 0.0,
    }
