import json
import subprocess
import sys

import pytest


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "roadss.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_modal_json_keys_and_values():
    res = run("modal", "--model", "pitch", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert set(data) == {"model", "damped_hz", "undamped_hz", "damping_ratio", "mode_labels"}
    assert data["model"] == "pitch"
    assert data["damped_hz"] == sorted(data["damped_hz"])
    assert data["damped_hz"][0] == pytest.approx(1.01, rel=0.02)  # paper's Table 2


@pytest.mark.parametrize("args", [("modal", "--model", "bus"), ("frobnicate",), ("modal", "--nope"), ()])
def test_bad_arguments_give_one_line_and_status_2(args):
    res = run(*args)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1, res.stderr
    assert "Traceback" not in res.stderr


def test_help_reads():
    res = run("--help")
    assert res.returncode == 0
    for command in ("modal", "reproduce"):
        assert command in res.stdout
        assert run(command, "--help").returncode == 0
