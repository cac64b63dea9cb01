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


def test_a_damper_table_whose_force_falls_is_named():
    # the newcomer's mistyped point: 600 N at 0.5 m/s, 550 N at 1 m/s; a digressive table
    # (its force growing ever more slowly) and the tanh friction table are plausible
    car = vehicle_template("full")
    table = "{ velocity = [-1.0, -0.5, 0.0, 0.5, 1.0], force = [-400.0, -250.0, 0.0, 600.0, %s] }"
    (finding,) = _findings(_with(car, cs_rear=table % "550.0"))
    assert finding.startswith("cs_rear: the force falls from 600 N at 0.5 m/s to 550 N at 1 m/s")
    assert _findings(_with(car, cs_rear=table % "800.0")) == []
    v = np.concatenate([-np.geomspace(2.0, 1e-4, 30), [0.0], np.geomspace(1e-4, 2.0, 30)])
    force = 60.0 * np.tanh(v / 0.005) + 1000.0 * v
    tanh = "{ velocity = [%s], force = [%s] }" % (
        ", ".join(repr(float(x)) for x in v),
        ", ".join(repr(float(x)) for x in force),
    )
    assert _findings(_with(car, cs_front=tanh, cs_rear=tanh)) == []


def test_vehicle_check_warns_on_stderr(tmp_path):
    car = vehicle_template("quarter")
    (tmp_path / "q.toml").write_text(_with(car, ms=repr(1000 * car.values["ms"])).to_toml())
    res = run("vehicle", "check", str(tmp_path / "q.toml"))
    assert res.returncode == 0, res.stderr
    assert "warning:" in res.stderr and "bounce mode at" in res.stderr
