"""roadss vehicle check names cars that no road vehicle is (ranges: Gillespie 1992, ch. 5-6)."""

import numpy as np
import pytest
from cli_runner import run

from roadss.vehicle import (
    Bilinear,
    build_model,
    implausible,
    modal_analysis,
    vehicle_from_toml,
    vehicle_template,
)

MODELS = ("quarter", "pitch", "roll", "full")


def _findings(vehicle):
    return implausible(vehicle.values, modal_analysis(build_model(vehicle.model, vehicle.params())))


def _with(vehicle, **changes):
    text = vehicle.to_toml()
    for key, value in changes.items():
        lines = [
            f"{key} = {value}" if line.split("=")[0].strip() == key else line
            for line in text.splitlines()
        ]
        text = "\n".join(lines)
    return vehicle_from_toml(text)


@pytest.mark.parametrize("model", MODELS)
def test_the_papers_cars_and_randomised_ones_are_plausible(model):
    car = vehicle_template(model)
    assert _findings(car) == []
    rng = np.random.default_rng(len(model))
    for _ in range(5):  # every mass, rate and length within +-25 %, as cars of one class differ
        changes = {
            k: repr(float(v.rate if hasattr(v, "rate") else v) * rng.uniform(0.75, 1.25))
            for k, v in car.values.items()
            if not k.startswith("friction")
        }
        assert _findings(_with(car, **changes)) == [], changes


@pytest.mark.parametrize("model", MODELS)
def test_unit_mistakes_are_named(model):
    car = vehicle_template(model)
    grams = _with(car, ms=repr(1000 * car.values["ms"]))  # the body in grams
    assert any("bounce mode at" in f and "wrong unit" in f for f in _findings(grams))
    dampers = {k: repr(v.rate / 1000) for k, v in car.values.items() if k.startswith("cs")}
    per_mm = _with(car, **dampers)  # N s/mm read as N s/m
    assert any("damping ratio" in f for f in _findings(per_mm))


def test_swapped_compression_and_rebound_are_named():
    car = vehicle_template("full")
    swapped = _with(car, cs_front="{ compression = 1800.0, rebound = 600.0 }")
    assert isinstance(swapped.values["cs_front"], Bilinear)
    (finding,) = _findings(swapped)
    assert finding.startswith("cs_front: rebound 600 N s/m is softer than compression 1800")
    usual = _with(car, cs_front="{ compression = 600.0, rebound = 1800.0 }")
    assert _findings(usual) == []


def test_vehicle_check_warns_on_stderr(tmp_path):
    car = vehicle_template("quarter")
    (tmp_path / "q.toml").write_text(_with(car, ms=repr(1000 * car.values["ms"])).to_toml())
    res = run("vehicle", "check", str(tmp_path / "q.toml"))
    assert res.returncode == 0, res.stderr
    assert "warning:" in res.stderr and "bounce mode at" in res.stderr
