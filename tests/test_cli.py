import json
import subprocess
import sys

import pytest
from cli_runner import run


def test_modal_json_keys_and_values():
    res = run("modal", "--model", "pitch", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert set(data) == {"model", "damped_hz", "undamped_hz", "damping_ratio", "mode_labels"}
    assert data["model"] == "pitch"
    assert data["damped_hz"] == sorted(data["damped_hz"])
    assert data["damped_hz"][0] == pytest.approx(1.01, rel=0.02)  # paper's Table 2


@pytest.mark.parametrize(
    "args", [("modal", "--model", "bus"), ("frobnicate",), ("modal", "--nope"), ()]
)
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


def test_road_generate_and_classify(tmp_path):
    out = tmp_path / "road.csv"
    res = run(
        "road",
        "generate",
        "--class",
        "C",
        "--length",
        "1000",
        "--dx",
        "0.05",
        "--seed",
        "1",
        "--out",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    assert out.read_text().startswith("distance,elevation\n")
    res = run("road", "classify", str(out), "--json")
    data = json.loads(res.stdout)
    assert data["road_class"] == "C" and set(data) == {"road_class", "gd_n0", "waviness"}


def test_reproduce_quick_writes_tables_and_figures(tmp_path):
    res = run("reproduce", "--quick", "--quiet", "--out", str(tmp_path / "r"))
    assert res.returncode == 0, res.stderr
    r = tmp_path / "r"
    for name in ("table2", "table3", "table4", "variants", "rotation"):
        assert (r / f"{name}.csv").is_file() and (r / f"{name}.md").is_file()
    for fig in ("fig08_bode", "fig09_traces", "fig10_psd", "fig11_noise", "fig12_mass"):
        assert (r / f"{fig}.png").stat().st_size > 10_000
    header = (r / "table4.csv").read_text().splitlines()[0].split(",")
    for col in (
        "road",
        "model",
        "excitation",
        "mac",
        "er",
        "ef",
        "paper_mac",
        "paper_er",
        "paper_ef",
    ):
        assert col in header
    assert len((r / "table4.csv").read_text().splitlines()) == 11
    assert not list(r.glob(".*"))  # no temporary files left behind


@pytest.mark.parametrize(
    "argv,registry_name",
    [
        (["modal", "--model"], "MODEL_NAMES"),
        (["estimate", "s.csv", "--out", "o", "--model"], "MODEL_NAMES"),
        (["estimate", "s.csv", "--out", "o", "--method"], "METHODS"),
        (["road", "generate", "--out", "r.csv", "--class"], "ROAD_CLASSES"),
        (["road", "generate", "--class", "C", "--out", "r.csv", "--method"], "GENERATORS"),
    ],
)
def test_cli_choices_are_the_registry(capsys, argv, registry_name):
    """A wrong choice lists exactly the registry's names (the CLI keeps no list of its own)."""
    import re

    from roadss.cli import main
    from roadss.core import registry

    with pytest.raises(SystemExit) as exit_:
        main(argv + ["no-such-choice"])
    assert exit_.value.code == 2
    listed = re.search(r"choose from (.*)\)", capsys.readouterr().err).group(1)
    assert re.findall(r"'([^']+)'", listed) == list(getattr(registry, registry_name))


def test_a_closed_pipe_ends_quietly(tmp_path):
    """``roadss iri long.csv | head -1``: the reader goes away, the command stops without a
    word (the output is larger than a pipe's buffer, so the write does fail)."""
    from roadss.road import generate_road

    generate_road("C", 10_000.0, 0.25, random_state=1).to_csv(tmp_path / "long.csv")
    cmd = [sys.executable, "-m", "roadss.cli", "iri", str(tmp_path / "long.csv"), "--segment", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.readline().startswith(b"IRI ")
    proc.stdout.close()
    assert proc.wait(timeout=60) == 141
    assert proc.stderr.read() == b""


def test_data_warnings_are_one_line_and_errors_name_the_subcommand(tmp_path):
    import numpy as np

    x = np.arange(0.0, 200.0, 0.05)
    lines = ["distance,elevation"] + [f"{d:.2f},{0.005 * np.sin(2 * np.pi * d / 7):.6e}" for d in x]
    (tmp_path / "sine.csv").write_text("\n".join(lines) + "\n")
    res = run("road", "classify", str(tmp_path / "sine.csv"))
    assert res.returncode == 0
    assert res.stderr.startswith("roadss road classify: warning: the PSD falls with waviness")
    assert len(res.stderr.splitlines()) == 1  # nothing from numpy or scipy
    res = run("road", "classify", str(tmp_path / "missing.csv"))
    assert res.returncode == 2 and res.stderr.startswith("roadss road classify: error: ")
    in_mm = ["distance,elevation"] + [f"{d:.2f},{5 * np.sin(2 * np.pi * d / 7):.6e}" for d in x]
    (tmp_path / "mm.csv").write_text("\n".join(in_mm) + "\n")
    res = run("iri", str(tmp_path / "mm.csv"))
    assert "warning: IRI" in res.stderr and "in mm" in res.stderr


def test_unit_and_scheduler_names_are_the_registry_s():
    """The CLI, the profile reader and the studies take one list each from the registry."""
    from roadss.cli.options import UNITS
    from roadss.core.registry import LENGTH_UNITS, SCHEDULERS
    from roadss.road import files
    from roadss.workflows import study

    assert UNITS == tuple(LENGTH_UNITS) and files.UNITS is LENGTH_UNITS
    assert tuple(study.SCHEDULERS) == SCHEDULERS


def test_help_loads_neither_numpy_nor_the_library():
    """``roadss --help`` and every command's parser stay light: NumPy loads when a command runs."""
    code = (
        "import sys\n"
        "from roadss.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'scipy', 'control'})\n"
        "print(heavy)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == "[]"


def test_commands_run_with_one_blas_thread_in_numpy_and_scipy():
    """The limit covers SciPy's own OpenBLAS too, though the commands load SciPy after it."""
    code = (
        "import roadss.cli.modal\n"
        "from threadpoolctl import threadpool_info\n"
        "from roadss.cli import main\n"
        "seen = []\n"
        "def handler(args):\n"
        "    import scipy.linalg  # what a command's handler loads\n"
        "    seen.extend(i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas')\n"
        "    return 0\n"
        "roadss.cli.modal._modal = handler\n"
        "assert main(['modal']) == 0\n"
        "print(sorted(set(seen)))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[1]"  # every BLAS library loaded, one thread each


def test_the_entry_point_gives_the_command_s_status_and_output(tmp_path):
    """``python -m roadss.cli`` (the other tests run the command in-process: tests/cli_runner.py)
    exits with the command's status and writes what it writes."""
    command = [sys.executable, "-m", "roadss.cli"]
    res = subprocess.run([*command, "modal", "--model", "quarter", "--json"], capture_output=True)
    assert res.returncode == 0 and json.loads(res.stdout)["model"] == "quarter", res.stderr
    missing = str(tmp_path / "missing.csv")
    res = subprocess.run([*command, "iri", missing], capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert res.stderr.startswith("roadss iri: error:") and missing in res.stderr
