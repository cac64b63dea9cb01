"""Every subcommand turns bad input into one line on stderr, exit status 2, and no output file."""

import subprocess
import sys

import numpy as np
import pytest
from cli_runner import run

HEADER = "time,body_acc,defl_fl,defl_fr,defl_rl,defl_rr"


def _sensor_rows(n=600, dt=0.01):
    rng = np.random.default_rng(0)
    return [
        f"{i * dt:.4f}," + ",".join(f"{v:.6g}" for v in rng.standard_normal(5) * 1e-3)
        for i in range(n)
    ]


def _profile_rows(n=400, dx=0.1):
    rng = np.random.default_rng(1)
    return [f"{i * dx:.3f},{v:.6g}" for i, v in enumerate(np.cumsum(rng.standard_normal(n)) * 1e-3)]


def _write(path, header, rows):
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


SENSOR_CASES = {
    "missing": lambda p: p / "nope.csv",
    "folder": lambda p: (p / "dir.csv").mkdir() or p / "dir.csv",
    "binary": lambda p: (p / "bin.csv").write_bytes(b"PK\x03\x04\x00\x00" * 300) or p / "bin.csv",
    "duplicate": lambda p: _write(
        p / "dup.csv", HEADER + ",defl_fl", [r + ",0" for r in _sensor_rows()]
    ),
    "slow": lambda p: _write(p / "slow.csv", HEADER, _sensor_rows(dt=0.2)),  # 5 Hz
    "empty": lambda p: (p / "empty.csv").write_text("") or p / "empty.csv",
    "columns": lambda p: _write(
        p / "cols.csv", "time,body_acc,defl_fl", [r.rsplit(",", 3)[0] for r in _sensor_rows()]
    ),
    "nan": lambda p: _write(
        p / "nan.csv", HEADER, _sensor_rows()[:10] + ["0.1000,nan,0,0,0,0"] + _sensor_rows()[11:]
    ),
    "text": lambda p: _write(
        p / "text.csv", HEADER, _sensor_rows()[:10] + ["0.1000,abc,0,0,0,0"] + _sensor_rows()[11:]
    ),
    "nonuniform": lambda p: _write(
        p / "nonu.csv", HEADER, _sensor_rows()[:10] + ["0.1050,0,0,0,0,0"] + _sensor_rows()[11:]
    ),
    "short": lambda p: _write(p / "short.csv", HEADER, _sensor_rows(n=100)),
    "speed": lambda p: _write(
        p / "speed.csv", HEADER + ",speed", [r + ",0" for r in _sensor_rows()]
    ),
    "directory": lambda p: p,
}

PROFILE_CASES = {
    "missing": lambda p: p / "nope.csv",
    "empty": lambda p: (p / "empty.csv").write_text("") or p / "empty.csv",
    "duplicate": lambda p: _write(
        p / "dup.csv", "distance,elevation,elevation", [r + ",0" for r in _profile_rows()]
    ),
    "ragged": lambda p: _write(
        p / "ragged.csv",
        "distance,elevation",
        _profile_rows()[:10] + ["1.0,0,3"] + _profile_rows()[11:],
    ),
    "folder": lambda p: (p / "dir.csv").mkdir() or p / "dir.csv",
    "binary": lambda p: (p / "bin.csv").write_bytes(b"\x00\x01\x02" * 400) or p / "bin.csv",
    "erd_count": lambda p: _write(
        p / "bad.erd",
        "ERDFILEV2.00\n      1,    100,     -1,      1,      5,       0.2500,     -1,\n"
        "SHORTNAMleft\nUNITSNAMmm\nEND",
        [f"{0.1 * i:.3f}" for i in range(99)],
    ),
    "erd_units": lambda p: _write(
        p / "units.erd",
        "ERDFILEV2.00\n      1,    100,     -1,      1,      5,       0.2500,     -1,\n"
        "SHORTNAMleft\nUNITSNAMfurlong\nEND",
        [f"{0.1 * i:.3f}" for i in range(100)],
    ),
    "nan": lambda p: _write(
        p / "nan.csv",
        "distance,elevation",
        _profile_rows()[:10] + ["1.000,nan"] + _profile_rows()[11:],
    ),
    "text": lambda p: _write(
        p / "text.csv",
        "distance,elevation",
        _profile_rows()[:10] + ["1.000,abc"] + _profile_rows()[11:],
    ),
    "decreasing": lambda p: _write(
        p / "dec.csv",
        "distance,elevation",
        _profile_rows()[:10] + ["0.850,0"] + _profile_rows()[11:],
    ),
    "short": lambda p: _write(p / "short.csv", "distance,elevation", _profile_rows(n=20)),
}


def _check(res, out_dir=None):
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    assert res.stderr.count("\n") == 1, res.stderr
    assert "Traceback" not in res.stderr and res.stderr.startswith("roadss")
    if out_dir is not None:
        assert not out_dir.exists() or not any(out_dir.iterdir()), list(out_dir.iterdir())


@pytest.mark.parametrize("case", sorted(SENSOR_CASES))
def test_estimate_bad_files(tmp_path, case):
    path = SENSOR_CASES[case](tmp_path)
    out = tmp_path / "out"
    _check(run("estimate", str(path), "--speed", "15", "--out", str(out)), out)


@pytest.mark.parametrize(
    "args",
    [
        ("--speed", "0"),
        ("--speed", "-3"),
        ("--speed", "fast"),
        ("--model", "bus", "--speed", "15"),
        ("--method", "neural", "--speed", "15"),
        (),
        ("--method", "ica", "--payload-search", "--speed", "15"),
    ],
)
def test_estimate_bad_options(tmp_path, args):
    path = _write(tmp_path / "ok.csv", HEADER, _sensor_rows())
    out = tmp_path / "out"
    _check(run("estimate", str(path), "--out", str(out), *args), out)


@pytest.mark.parametrize("command", ["classify", "iri"])
@pytest.mark.parametrize("case", sorted(PROFILE_CASES))
def test_profile_commands_bad_files(tmp_path, command, case):
    path = PROFILE_CASES[case](tmp_path)
    args = ("road", "classify", str(path)) if command == "classify" else ("iri", str(path))
    _check(run(*args))


@pytest.mark.parametrize(
    "args",
    [
        ("iri", "x.csv", "--segment", "0"),
        ("road", "classify", "x.csv", "--convention", "astm"),
        ("road", "generate", "--class", "Z", "--out", "r.csv"),
        ("road", "generate", "--class", "A", "--dx", "0", "--out", "r.csv"),
        ("road", "generate", "--class", "A", "--length", "-1", "--out", "r.csv"),
        ("road", "generate", "--class", "F", "--convention", "paper", "--out", "r.csv"),
        ("modal", "--model", "truck"),
        ("modal", "--json", "extra"),
        ("study", "missing.toml", "--out", "s"),
        ("study", "missing.toml", "--out", "s", "--workers", "0"),
        ("study-report", "nowhere"),
    ],
)
def test_bad_options(tmp_path, args):
    _check(run(*args, cwd=tmp_path))
    assert not (tmp_path / "r.csv").exists()


def test_good_estimate_writes_both_files(tmp_path):
    path = _write(tmp_path / "ok.csv", HEADER, _sensor_rows())
    res = run(
        "estimate",
        str(path),
        "--speed",
        "15",
        "--model",
        "quarter",
        "--method",
        "kalman",
        "--out",
        str(tmp_path / "out"),
    )
    assert res.returncode == 0, res.stderr
    assert {p.name for p in (tmp_path / "out").iterdir()} == {
        "profile.csv",
        "profile_distance.csv",
        "summary.json",
        "profile.erd",
        "report.png",
    }


def test_estimate_without_speed_names_the_option(tmp_path):
    path = _write(tmp_path / "ok.csv", HEADER, _sensor_rows())
    res = run("estimate", str(path), "--out", str(tmp_path / "out"))
    _check(res, tmp_path / "out")
    assert "--speed is required" in res.stderr and "'speed' column" in res.stderr


def test_estimate_reads_the_speed_column(tmp_path):
    import json

    rows = [r + f",{10 + 10 * i / 599:.6f}" for i, r in enumerate(_sensor_rows())]
    path = _write(tmp_path / "v.csv", HEADER + ",speed", rows)
    res = run(
        "estimate",
        str(path),
        "--model",
        "quarter",
        "--method",
        "kalman",
        "--identify",
        "none",
        "--out",
        str(tmp_path / "out"),
    )
    assert res.returncode == 0, res.stderr
    assert "10.0-20.0 m/s" in res.stdout
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (summary["speed_min"], summary["speed_max"]) == (10.0, 20.0)
    assert summary["distance_m"] == pytest.approx(15.0 * 5.99, rel=1e-6)
    # the estimate's profile.csv is not uniform in distance: iri reads it as it is (the class
    # fit needs --resample). The summary's profile IRI is the ASTM rule on the uniform
    # resampling, whose 0.15 m step makes the moving average 2 samples = 0.30 m long instead of
    # 0.25 m: 1.5 % apart on this white-noise road, so a 3 % bound (the summary's IRI is the
    # road's, the filter's gain and noise undone)
    profile = tmp_path / "out" / "profile.csv"
    _check(run("road", "classify", str(profile), "--column", "road"))
    res = run("iri", str(profile), "--column", "road", "--json")
    assert res.returncode == 0, res.stderr
    own = summary["iri_correction"]["road"]["profile_iri"]
    assert json.loads(res.stdout)["iri"] == pytest.approx(own, rel=0.03)
    # profile_distance.csv already is: the same IRI without --resample
    res = run("iri", str(tmp_path / "out" / "profile_distance.csv"), "--column", "road", "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["iri"] == pytest.approx(own, rel=1e-6)


def test_estimate_from_accelerometers_only(tmp_path):
    header = "time,body_acc,pitch_acc,roll_acc,wheel_acc_fl,wheel_acc_fr,wheel_acc_rl,wheel_acc_rr"
    rng = np.random.default_rng(2)
    rows = [
        f"{i * 0.01:.4f}," + ",".join(f"{v:.6g}" for v in rng.standard_normal(7))
        for i in range(600)
    ]
    path = _write(tmp_path / "acc.csv", header, rows)
    res = run(
        "estimate", str(path), "--speed", "15", "--model", "full", "--out", str(tmp_path / "out")
    )
    assert res.returncode == 0, res.stderr
    out = tmp_path / "quarter"
    res = run("estimate", str(path), "--speed", "15", "--model", "quarter", "--out", str(out))
    _check(res, out)
    assert "needs the four suspension deflections" in res.stderr


def test_out_that_is_the_wrong_kind_of_path(tmp_path):
    """A file where a folder is expected, or a folder where a file is: one clear line."""
    (tmp_path / "taken").write_text("x")
    (tmp_path / "folder").mkdir()
    res = run("road", "generate", "--class", "C", "--out", str(tmp_path / "folder"))
    assert res.returncode == 2 and "is a folder; expected a file name" in res.stderr
    res = run("reproduce", "--quick", "--quiet", "--out", str(tmp_path / "taken"))
    assert res.returncode == 2 and "is a file; expected a folder" in res.stderr
    path = _write(tmp_path / "ok.csv", HEADER, _sensor_rows())
    res = run("estimate", str(path), "--speed", "15", "--out", str(tmp_path / "taken"))
    assert res.returncode == 2 and "is a file; expected a folder" in res.stderr
    assert (tmp_path / "taken").read_text() == "x"


def _quarter_car(p):
    assert (
        run("vehicle", "template", "--model", "quarter", "--out", str(p / "q.toml")).returncode == 0
    )
    return ("simulate", "--vehicle", str(p / "q.toml"), "--out", str(p / "out"))


# Each message says what is wrong in the user's terms (and no message names an option the
# command does not have).
MESSAGES = {
    "folder as log": (
        lambda p: ("estimate", str(p), "--speed", "15", "--out", str(p / "out")),
        "is a folder; expected a file",
    ),
    "semicolons": (
        lambda p: (
            "estimate",
            str(
                _write(
                    p / "s.csv",
                    HEADER.replace(",", ";"),
                    [r.replace(",", ";") for r in _sensor_rows()],
                )
            ),
            "--speed",
            "15",
            "--out",
            str(p / "out"),
        ),
        "separates its columns with semicolons",
    ),
    "quarter car to simulate": (_quarter_car, "this command drives a full car"),
    "sensor file to iri": (
        lambda p: ("iri", str(_write(p / "s.csv", HEADER, _sensor_rows()))),
        "roadss estimate reads it",
    ),
}


@pytest.mark.parametrize("case", sorted(MESSAGES))
def test_messages_say_what_is_wrong(tmp_path, case):
    make, expected = MESSAGES[case]
    res = run(*make(tmp_path))
    _check(res, tmp_path / "out")
    assert expected in res.stderr, res.stderr
    assert "give --model" not in res.stderr, res.stderr


def test_a_missing_optional_dependency_names_its_extra(tmp_path):
    """The network commands need the ``network`` extra (pyproject.toml): without shapely the
    command says so in one line, not with a traceback."""
    code = (
        "import sys; sys.modules['shapely'] = None\n"  # as if shapely were not installed
        "from roadss.cli import main\n"
        "raise SystemExit(main(['map', 'info', 'store.gpkg']))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        'roadss map: error: shapely is not installed (pip install ".[network]" from the repository)'
    ]
