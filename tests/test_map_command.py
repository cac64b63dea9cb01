"""roadss simulate fleet, map build, add, info, export: a small fleet end to end, and bad input
(one line on stderr, exit 2, no store or the store unchanged)."""

import hashlib
import json

import geopandas
import numpy as np
import pandas as pd
import pytest
from cli_runner import run

from roadss.network.fleet import simulate_fleet


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet")
    simulate_fleet(out, km=2.0, n_vehicles=2, n_drives=4, n_periods=1, random_state=3)
    return out


def _bad(res):
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr


def test_build_info_add_export(fleet, tmp_path):
    store = tmp_path / "net.gpkg"
    res = run(
        "map",
        "build",
        str(fleet / "manifest.csv"),
        "--network",
        str(fleet / "network.gpkg"),
        "--out",
        str(store),
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("4 drives added (0 already in)")
    info = json.loads(run("map", "info", str(store), "--json").stdout)
    assert info["drives"] == 4 and info["vehicles"] == 2 and info["periods"] == ["2026-01"]
    res = run("map", "add", str(store), str(fleet / "manifest.csv"))
    assert res.returncode == 0 and res.stdout.startswith("0 drives added (4 already in)"), res
    assert json.loads(run("map", "info", str(store), "--json").stdout)["passes"] == info["passes"]
    out = tmp_path / "segments.geojson"
    assert (
        run("map", "export", str(store), "--format", "geojson", "--out", str(out)).returncode == 0
    )
    segments = geopandas.read_file(out)
    truth = geopandas.read_file(fleet / "truth.gpkg")
    key = ["road_id", "segment", "direction", "period"]
    both = segments.merge(truth[key + ["mri"]], on=key, suffixes=("", "_true"))
    assert len(both) == len(segments) >= 20
    error = np.abs(both["mri"] / both["mri_true"] - 1)
    # a regression guard: one or two passes per segment of cars told right read a median
    # 1.0-1.3 % (measured on other fleets); a placement or sign mistake reads tens of %
    assert np.median(error) < 0.05, np.median(error)


def test_simulate_fleet_command(tmp_path):
    res = run(
        "simulate",
        "fleet",
        "--synthetic",
        "1.5",
        "--vehicles",
        "1",
        "--drives",
        "1",
        "--periods",
        "1",
        "--fs",
        "200",
        "--out",
        str(tmp_path / "f"),
    )
    assert res.returncode == 0, res.stderr
    manifest = pd.read_csv(tmp_path / "f" / "manifest.csv")
    assert len(manifest) == 1 and (tmp_path / "f" / manifest["file"][0]).is_file()
    _bad(run("simulate", "--synthetic", "2", "--out", str(tmp_path / "g")))


def _manifest(folder, fleet, **change):
    rows = pd.read_csv(fleet / "manifest.csv").head(1)
    rows["file"] = [str(fleet / f) for f in rows["file"]]
    rows["vehicle_file"] = [str(fleet / f) for f in rows["vehicle_file"]]
    for column, value in change.items():
        rows[column] = value
    rows.to_csv(folder / "m.csv", index=False)
    return folder / "m.csv"


def test_bad_input_leaves_no_store(fleet, tmp_path):
    network = str(fleet / "network.gpkg")
    store = tmp_path / "net.gpkg"
    missing = _manifest(tmp_path, fleet, file=str(tmp_path / "missing.csv"))
    _bad(run("map", "build", str(missing), "--network", network, "--out", str(store)))
    assert not store.exists() and not any(tmp_path.glob(".*gpkg"))
    no_gps = pd.read_csv(fleet / pd.read_csv(fleet / "manifest.csv")["file"][0])
    no_gps.drop(columns=["latitude", "longitude"]).to_csv(tmp_path / "nogps.csv", index=False)
    manifest = _manifest(tmp_path, fleet, file=str(tmp_path / "nogps.csv"))
    res = run("map", "build", str(manifest), "--network", network, "--out", str(store))
    _bad(res)
    assert "latitude" in res.stderr and not store.exists()
    far = geopandas.read_file(fleet / "network.gpkg")
    far["geometry"] = far.translate(5000.0, 0.0)
    far.to_file(tmp_path / "far.gpkg")
    manifest = _manifest(tmp_path, fleet)
    res = run(
        "map", "build", str(manifest), "--network", str(tmp_path / "far.gpkg"), "--out", str(store)
    )
    _bad(res)
    assert "no GPS fix lies within" in res.stderr and not store.exists()


def test_a_failed_add_leaves_the_store_unchanged(fleet, tmp_path):
    store = tmp_path / "net.gpkg"
    manifest = _manifest(tmp_path, fleet)
    assert (
        run(
            "map",
            "build",
            str(manifest),
            "--network",
            str(fleet / "network.gpkg"),
            "--out",
            str(store),
        ).returncode
        == 0
    )
    before = hashlib.sha256(store.read_bytes()).hexdigest()
    missing = _manifest(tmp_path, fleet, file=str(tmp_path / "missing.csv"), drive="other")
    _bad(run("map", "add", str(store), str(missing)))
    assert hashlib.sha256(store.read_bytes()).hexdigest() == before
    _bad(
        run(
            "map",
            "build",
            str(manifest),
            "--network",
            str(fleet / "network.gpkg"),
            "--out",
            str(store),
        )
    )  # --out exists
