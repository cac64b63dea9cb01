"""``roadss score``: an estimate against the true road of a simulated drive."""

import json

import numpy as np
import pytest
from cli_runner import run

from roadss.core.metrics import band_limit, mac
from roadss.road.roughness import iri
from roadss.workflows.scoring import score_estimate

SPEED, FS = 20.0, 500.0


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A class B drive at 20 m/s (30 s, 20 dB: its wheels stay on the road) and its estimate,
    as the commands write them."""
    root = tmp_path_factory.mktemp("score")
    made = run(
        "simulate", "--class", "B", "--speed", "20", "--duration", "30", "--snr-db", "20",
        "--out", str(root / "drive"),
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    done = run(
        "estimate", str(root / "drive" / "sensors.csv"), "--speed", "20",
        "--out", str(root / "result"),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return root


def _table(path):
    header = path.read_text().splitlines()[0].split(",")
    values = np.loadtxt(path, delimiter=",", skiprows=1)
    return {name: values[:, i] for i, name in enumerate(header)}


def test_the_score_is_the_docs_measures_in_time(files):
    """At a constant speed the distance grid is the time grid times the speed: the score must
    be the band MAC computed in time as the studies do (the second formulation) to rounding,
    and the IRI error that of the summary's IRI against the truth's."""
    score = score_estimate(files / "drive", files / "result")
    truth, profile = _table(files / "drive" / "truth.csv"), _table(files / "result" / "profile.csv")
    summary = json.loads((files / "result" / "summary.json").read_text())
    names = [f"road_{w}" for w in ("fl", "fr", "rl", "rr")]
    true = np.array([truth[n] - truth[n].mean() for n in names])
    estimate = np.array([profile[n] - np.nanmean(profile[n]) for n in names])
    assert np.all(np.isfinite(estimate))  # no lift-off on this drive: nothing filled
    expected = mac(band_limit(true, FS, SPEED), band_limit(estimate, FS, SPEED))
    got = np.array([score["roads"][n]["band_mac"] for n in names])
    np.testing.assert_allclose(got, expected, atol=1e-6)
    assert np.all(got > 0.99)  # the smoother on the paper's car (0.995-0.999 on such drives)
    for n, row in zip(names, true):
        iri_true = iri(row, SPEED / FS).iri
        assert score["roads"][n]["iri_true"] == pytest.approx(iri_true, rel=1e-9)
        error = 100 * (summary["iri_per_road"][n] / iri_true - 1)
        assert score["roads"][n]["iri_error_pct"] == pytest.approx(error, rel=1e-9)
    assert score["distance_m"] == pytest.approx(SPEED * 30.0, rel=1e-3)


def test_the_command_prints_the_score_and_its_json(files):
    res = run("score", str(files / "drive"), str(files / "result"))
    assert res.returncode == 0, res.stderr
    assert "band MAC over 1-50 m wavelengths" in res.stdout
    assert len([line for line in res.stdout.splitlines() if line.strip().startswith("road_")]) == 4
    as_json = run("score", str(files / "drive" / "truth.csv"), str(files / "result"), "--json")
    assert json.loads(as_json.stdout)["roads"].keys() == {
        "road_fl",
        "road_fr",
        "road_rl",
        "road_rr",
    }


def test_a_wrong_speed_shows_once_the_true_one_is_given(files, tmp_path):
    """The estimate at 25 m/s of the 20 m/s drive: on its own distance the truth's IRI is read
    as long as the estimate's (the error is the band's, not the distance's); given the true
    speed, the truth's IRI is the right one and the error shows."""
    done = run(
        "estimate", str(files / "drive" / "sensors.csv"), "--speed", "25",
        "--out", str(tmp_path / "fast"),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    own = score_estimate(files / "drive", tmp_path / "fast")
    told = score_estimate(files / "drive", tmp_path / "fast", speed=SPEED)
    right = score_estimate(files / "drive", files / "result")
    for name in ("road_fl", "road_fr"):
        assert told["roads"][name]["iri_true"] == pytest.approx(
            right["roads"][name]["iri_true"], rel=1e-9
        )
        assert own["roads"][name]["iri_true"] != pytest.approx(told["roads"][name]["iri_true"])


@pytest.mark.parametrize(
    "case, match",
    [
        ("no truth", "truth .* does not exist"),
        ("no result", "result .*profile.csv does not exist"),
        ("no roads", "share no road column"),
        ("band", "band_m must be two wavelengths"),
    ],
)
def test_bad_input_is_named(files, tmp_path, case, match):
    truth, result, band = files / "drive", files / "result", (1.0, 50.0)
    if case == "no truth":
        truth = tmp_path / "missing.csv"
    elif case == "no result":
        result = tmp_path
    elif case == "no roads":
        truth = tmp_path / "other.csv"
        truth.write_text("time,height\n0,0\n0.002,0.001\n")
    else:
        band = (50.0, 1.0)
    with pytest.raises(ValueError, match=match):
        score_estimate(truth, result, band_m=band)
    res = run("score", str(truth), str(result), "--band", *map(str, band))
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1
