import json
import os
import signal
import subprocess
import sys
import time

import pytest

from roadss.workflows.study import (
    StudyConfig,
    load_study,
    read_results,
    run_scenario,
    run_study,
    scenario_key,
    scenarios,
)
from roadss.workflows.study_report import study_report

SMALL = StudyConfig(
    road_classes=("B", "D"),
    seeds=2,
    duration=8.0,
    settle=2.0,
    snr_db=(None, 5.0),
    mass_factors=(1.0,),
    models=("quarter",),
    methods=("ica", "rts"),
)


def _metrics(rows):
    """Everything but timings, keyed by scenario."""
    return {
        r["key"]: {k: v for k, v in r.items() if not k.endswith("_s") and k != "traceback"}
        for r in rows
    }


def test_grid_and_keys():
    grid = scenarios(SMALL)
    assert len(grid) == 2 * 2 * 2
    keys = [scenario_key(s) for s in grid]
    assert len(set(keys)) == len(keys)
    assert scenario_key(dict(grid[0])) == keys[0]  # stable


def test_workers_do_not_change_results(tmp_path):
    run_study(SMALL, tmp_path / "one", workers=1, progress=False)
    run_study(SMALL, tmp_path / "two", workers=2, progress=False)
    one, two = read_results(tmp_path / "one"), read_results(tmp_path / "two")
    assert len(one) == len(two) == 8
    assert _metrics(one) == _metrics(two)
    assert all(r["error"] == "" for r in one)


def test_dask_local_cluster_gives_identical_metrics(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    run_study(SMALL, tmp_path / "local", workers=1, progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            run_study(SMALL, tmp_path / "dask", scheduler="dask", address=client, progress=False)
    assert _metrics(read_results(tmp_path / "local")) == _metrics(read_results(tmp_path / "dask"))


def test_rerun_skips_done_and_torn_lines_are_redone(tmp_path):
    counts = run_study(SMALL, tmp_path, workers=1, progress=False, limit=3)
    assert counts["run"] == 3
    with open(tmp_path / "results.jsonl", "a") as f:
        f.write('{"key": "abc", "road_cl')  # a line cut short by a crash
    counts = run_study(SMALL, tmp_path, workers=1, progress=False)
    assert counts == {"total": 8, "already_done": 3, "run": 5, "errors": 0}
    rows = read_results(tmp_path)
    assert len(rows) == 8 and len({r["key"] for r in rows}) == 8
    assert run_study(SMALL, tmp_path, workers=1, progress=False)["run"] == 0


@pytest.mark.slow
def test_killed_study_resumes_to_exactly_all_rows(tmp_path):
    cfg = tmp_path / "study.toml"
    cfg.write_text(
        '[study]\nroad_classes = ["A", "B", "C", "D", "E"]\nseeds = 6\nduration = '
        "8.0\nsettle = 2.0\n"
        'snr_db = ["none", 5.0]\nmodels = ["quarter"]\nmethods = ["rts"]\n'
    )  # 60 scenarios
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "roadss.cli",
        "study",
        str(cfg),
        "--out",
        str(out),
        "--workers",
        "2",
        "--quiet",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    deadline = time.time() + 120
    while time.time() < deadline:
        lines = (
            (out / "results.jsonl").read_text().count("\n")
            if (out / "results.jsonl").exists()
            else 0
        )
        if lines >= 3:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = len(read_results(out))
    assert 3 <= partial < 60
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    rows = read_results(out)
    assert len(rows) == 60 and len({r["key"] for r in rows}) == 60
    raw = (out / "results.jsonl").read_text().splitlines()
    assert len({json.loads(line)["key"] for line in raw if line.strip().endswith("}")}) == 60


def test_failing_scenario_is_recorded_and_study_goes_on(tmp_path, monkeypatch):
    import roadss.workflows.study

    real = roadss.workflows.study.make_estimator

    def flaky(method, model, identify="none", random_state=0, vehicle=None):
        if random_state == 1001:  # class B (index 1), realisation 1
            raise RuntimeError("estimator exploded")
        return real(method, model, identify=identify, random_state=random_state)

    monkeypatch.setattr(roadss.workflows.study, "make_estimator", flaky)
    counts = run_study(SMALL, tmp_path, workers=1, progress=False)
    assert counts["run"] == 8 and counts["errors"] == 2  # seed 1001: class B x 2 SNR values
    bad = [r for r in read_results(tmp_path) if r["error"]]
    assert {r["seed"] for r in bad} == {1001} and "estimator exploded" in bad[0]["error"]
    written = study_report(tmp_path)
    assert any(p.name == "summary.csv" for p in written) and any(
        p.name == "mac_vs_snr.png" for p in written
    )


def test_run_scenario_never_raises():
    row = run_scenario({**scenarios(SMALL)[0], "road_class": "Z"})
    assert row["error"].startswith("ValueError") and "road_class" in row["error"]


@pytest.mark.parametrize(
    "text,match",
    [
        ("[study]\nroad_clases = ['A']\n", "unknown key"),
        ("[study\n", "not valid TOML"),
        ("[other]\nseeds = 1\n", r"needs a \[study\] table"),
        ("[study]\nseeds = 0\n", "seeds must be a positive integer"),
        ("[study]\nmethods = ['neural']\n", "methods must be one of"),
        ("[study]\nspeeds = [-5.0]\n", "speeds must be numbers > 0, got -5.0"),
        ("[study]\nsnr_db = ['clean']\n", "snr_db must be numbers .dB. or 'none', got 'clean'"),
        ("[study]\nduration = 'long'\n", "duration must be a number > 0, got 'long'"),
        ("[study]\nspeeds = 15.0\n", "speeds must be a list"),
        ("[study]\nroad_amplitudes = 'gaussian'\n", "road_amplitudes must be one of fixed, random"),
    ],
)
def test_load_study_errors(tmp_path, text, match):
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_study(path)


def test_load_study_example():
    from pathlib import Path

    cfg = load_study(Path(__file__).parents[1] / "examples" / "studies" / "robustness.toml")
    assert len(scenarios(cfg)) == 200 and cfg.snr_db[0] is None


def test_a_study_of_the_users_car(tmp_path):
    # vehicle = "car.toml" (beside the study file): the drives are that car's, bilinear
    # dampers included, and the smoother uses it. Regression guard on the band MAC (clean,
    # 10 s: 0.980-0.994 per wheel, 0.988 on average measured; the linearised car gives
    # 0.20-0.61 on this drive); the row names the car by its file's hash, and a changed car is
    # another scenario.
    from roadss.vehicle import Bilinear, vehicle_template

    car = vehicle_template("full")
    damper = Bilinear(500.0, 1500.0)
    car = type(car)(car.model, {**car.values, "cs_front": damper, "cs_rear": damper})
    car.write(tmp_path / "car.toml")
    (tmp_path / "study.toml").write_text(
        '[study]\nvehicle = "car.toml"\nroad_classes = ["C"]\nduration = 10.0\nsettle = 2.0\n'
        'methods = ["rts"]\n'
    )
    cfg = load_study(tmp_path / "study.toml")
    grid = scenarios(cfg)
    assert len(grid) == 1 and "cs_front = { compression = 500.0" in grid[0]["vehicle"]
    row = run_scenario(grid[0])
    assert row["error"] == "", row.get("traceback")
    assert len(row["vehicle"]) == 16 and "cs_front" not in json.dumps(row)
    assert row["full.rts.mac_band"] > 0.98
    other = dict(grid[0], vehicle=grid[0]["vehicle"].replace("1500.0", "1400.0"))
    assert scenario_key(other) != scenario_key(grid[0])


@pytest.mark.parametrize(
    "text, match",
    [
        ('vehicle = "missing.toml"', "missing.toml' does not exist"),
        ('vehicle = "q.toml"', "a quarter car; a study with a vehicle file needs a full car"),
        ('vehicle = "car.toml"\nmodels = ["quarter", "full"]', 'models = \\["full"\\]'),
        ("vehicle = 3", "vehicle must be a file name"),
    ],
)
def test_study_vehicle_errors(tmp_path, text, match):
    from roadss.vehicle import vehicle_template

    vehicle_template("full").write(tmp_path / "car.toml")
    vehicle_template("quarter").write(tmp_path / "q.toml")
    (tmp_path / "study.toml").write_text(f"[study]\n{text}\n")
    with pytest.raises(ValueError, match=match):
        load_study(tmp_path / "study.toml")
