"""Damper friction found from the drive: the search, its parsing, and on simulated drives."""

import dataclasses
import json

import numpy as np
import pytest

from roadss.cli import main
from roadss.core.metrics import band_limit, mac
from roadss.core.validation import DataWarning
from roadss.estimate import KalmanRoadEstimator
from roadss.estimate.friction_search import GRID, search_friction
from roadss.filter.model_check import ModelCheck
from roadss.identify.parameters import scaled_vehicle, split_friction
from roadss.io.sensors import observation_set
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.simulation.sensor_effects import SensorEffects
from roadss.vehicle.files import read_vehicle, vehicle_template
from roadss.workflows.pipeline import estimate_road

FS, V = 500.0, 20.0


def _car(front, rear):
    car = vehicle_template("full")
    return dataclasses.replace(
        car, values={**car.values, "friction_front": front, "friction_rear": rear}
    )


def test_the_search_finds_a_known_minimum():
    # A cost with a known minimum (a bowl at 83 N front, 121 N rear, and its coupling): the
    # common value first, then each key alone, to the search's resolution.
    def cost(v):
        a, b = v["friction_front"] - 83.0, v["friction_rear"] - 121.0
        return a**2 + b**2 + 0.3 * a * b

    found = search_friction(cost, ("friction_front", "friction_rear"), tolerance=0.5)
    # coordinate descent on a coupled bowl stops within the coupling's share of the start's
    # distance (0.15 of it per sweep): a few newtons
    assert found.values["friction_front"] == pytest.approx(83.0, abs=5.0)
    assert found.values["friction_rear"] == pytest.approx(121.0, abs=5.0)
    assert found.deviance == pytest.approx(cost(found.values))
    one = search_friction(lambda v: abs(v["friction"] - 57.0), ("friction",), tolerance=0.5)
    assert one.values["friction"] == pytest.approx(57.0, abs=1.0)
    assert len({tuple(v.values()) for v, _ in one.evaluations}) == len(one.evaluations)


def test_the_search_refuses_what_it_cannot_search():
    with pytest.raises(ValueError, match="keys: expected one friction key"):
        search_friction(lambda v: 0.0, ())
    with pytest.raises(ValueError, match="grid: expected 3 or more ascending"):
        search_friction(lambda v: 0.0, ("friction",), grid=(0.0, 50.0, 40.0))


def test_split_friction():
    assert split_friction("full", "payload,friction_front,friction_rear") == (
        ("friction_front", "friction_rear"),
        "payload",
    )
    assert split_friction("full", ["friction_rear"]) == (("friction_rear",), "none")
    assert split_friction("full", "all") == ((), "all")
    assert split_friction("roll", "friction_left") == (("friction_left",), "none")
    with pytest.raises(ValueError, match="friction keys are friction_front, friction_rear"):
        split_friction("full", "friction_left")
    with pytest.raises(ValueError, match="named twice"):
        split_friction("full", "friction_front,friction_front")


def test_the_deviance_is_the_whittle_deviance_of_the_power_ratios():
    ratios = np.array([[1.0, 2.0], [0.5, 1.0]])
    check = ModelCheck(("a", "b"), ((0.5, 1.0), (1.0, 2.0)), ratios, np.full((2, 2), 3.0))
    expected = np.mean([0.0, 2.0 - np.log(2.0) - 1.0, 0.5 - np.log(0.5) - 1.0, 0.0])
    assert check.deviance == pytest.approx(expected, rel=1e-12)
    assert ModelCheck(("a",), ((0.5, 1.0),), np.ones((1, 1)), np.ones((1, 1))).deviance == 0.0


def _scores(drive, estimator):
    est = estimator.fit(observation_set(drive.sensors, "full"), V)
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = est.road_ - est.road_.mean(axis=1, keepdims=True)
    worst = float(np.min(mac(band_limit(truth, FS, V), band_limit(road, FS, V))))
    dx = V / FS
    errors = [iri(est.road_[i], dx).iri / iri(drive.roads[i], dx).iri - 1 for i in (0, 1)]
    return est, worst, 100 * float(np.max(np.abs(errors)))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("friction", "road_class", "seed"), [(60.0, "C", 2), (150.0, "B", 1), (100.0, "D", 3)]
)
def test_friction_found_from_the_drive(friction, road_class, seed):
    # The real-car targets for an effect not declared: IRI within 2 % (3 % for 150 N on class
    # B) and, on C and D, band MAC >= 0.99 per wheel; not declared at all, the same drives read
    # -5 %, -20 % and -2.5 %. The friction itself within 15 % (what it moves the IRI by: about
    # 0.1 % per percent on class B). The rest of the car is the paper's, its payload free.
    drive = simulate_drive(
        _car(friction, friction), road_class, seed, speed=V, duration=60.0, fs=FS, snr_db=20.0
    )
    free = "payload,friction_front,friction_rear"
    prior = vehicle_template("full")
    est, worst, error = _scores(drive, KalmanRoadEstimator("full", vehicle=prior, identify=free))
    assert error <= (3.0 if road_class == "B" else 2.0)
    if road_class != "B":
        assert worst >= 0.99
    for key in ("friction_front", "friction_rear"):
        assert est.friction_search_.values[key] == pytest.approx(friction, rel=0.15)
        assert est.vehicle_.values[key] == est.friction_search_.values[key]
    # the channels are in step: whatever delays the lock reads as by the car found (0.3-1.1 ms
    # on 150 N class B, seed 1: significant there) explain the data worse shifted back, and are
    # left alone
    assert not est.channel_delays_.applied
    if road_class == "B":
        assert est.channel_delays_.significant
    _, _, undeclared = _scores(
        drive, KalmanRoadEstimator("full", vehicle=prior, identify="payload")
    )
    assert error < undeclared


@pytest.mark.slow
def test_late_channels_do_not_read_as_friction():
    # Late deflections read as damping, and so as friction: the delays are read by the car
    # found and the friction searched again with the channels in step. Required: the friction
    # within 15 % and the IRI within 2 % (the real-car target for effects not declared), band
    # MAC >= 0.99; the delays found within 1 ms of 4 ms (a regression guard: the friction left
    # in the car's linearisation moves them by 0.1-0.45 ms on seeds 5 and 6).
    late = dict.fromkeys(("defl_fl", "defl_fr", "defl_rl", "defl_rr"), 0.004)
    drive = simulate_drive(
        _car(100.0, 100.0),
        "C",
        5,
        speed=V,
        duration=60.0,
        fs=FS,
        snr_db=20.0,
        effects=SensorEffects(delays=late),
    )
    free = "payload,friction_front,friction_rear"
    estimator = KalmanRoadEstimator("full", vehicle=vehicle_template("full"), identify=free)
    est, worst, error = _scores(drive, estimator)
    assert est.channel_delays_.applied
    for name in late:
        assert est.channel_delays_.delays[name] == pytest.approx(0.004, abs=1e-3)
    for key in ("friction_front", "friction_rear"):
        assert est.friction_search_.values[key] == pytest.approx(100.0, rel=0.15)
    assert error <= 2.0 and worst >= 0.99
    # both searches' estimates counted: the first's coarse grid and the second's five points
    tried = [values["friction_front"] for values, _ in est.friction_search_.evaluations]
    assert 0.0 in tried and len(tried) >= len(GRID) + 5
    assert est.friction_search_.summary()["evaluations"] == len(tried)


@pytest.mark.slow
def test_friction_found_on_a_randomised_car():
    # A car drawn within +-25 % of the paper's (masses, springs, dampers, tyres), its friction
    # drawn within 40-160 N per axle (front and rear apart), told except its friction: the same
    # targets as above (friction within 15 %, IRI within 2 %, band MAC >= 0.99 off class B).
    rng = np.random.default_rng(2027)
    fields = ("ms", "mu_front", "mu_rear", "ks_front", "ks_rear", "cs_front", "cs_rear")
    car = scaled_vehicle(
        vehicle_template("full"),
        {n: float(rng.uniform(0.75, 1.25)) for n in fields + ("kt_front", "kt_rear")},
    )
    friction = {"friction_front": rng.uniform(40, 160), "friction_rear": rng.uniform(40, 160)}
    rubbing = dataclasses.replace(car, values={**car.values, **friction})
    drive = simulate_drive(rubbing, "C", 7, speed=18.0, duration=60.0, fs=FS, snr_db=20.0)
    free = "payload,friction_front,friction_rear"
    est = KalmanRoadEstimator("full", vehicle=car, identify=free).fit(
        observation_set(drive.sensors, "full"), 18.0
    )
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = est.road_ - est.road_.mean(axis=1, keepdims=True)
    assert np.min(mac(band_limit(truth, FS, 18.0), band_limit(road, FS, 18.0))) >= 0.99
    dx = 18.0 / FS
    for i in (0, 1):
        assert abs(iri(est.road_[i], dx).iri / iri(drive.roads[i], dx).iri - 1) <= 0.02
    for key, value in friction.items():
        assert est.friction_search_.values[key] == pytest.approx(value, rel=0.15)


@pytest.mark.slow
def test_identify_command_writes_the_friction_found(tmp_path, capsys):
    # roadss identify with friction among --free: the car file holds what the estimate found
    # (the estimator's own search, tested above), its JSON the search, and friction alone or
    # with --reference is refused in one line.
    drive = simulate_drive(_car(90.0, 90.0), "C", 4, speed=V, duration=40.0, fs=FS, snr_db=20.0)
    drive.write(tmp_path / "drive")
    sensors, out = str(tmp_path / "drive" / "sensors.csv"), tmp_path / "car.toml"
    free = "payload,friction_front,friction_rear"
    assert main(["identify", sensors, "--speed", "20", "--free", free, "--out", str(out)]) == 0
    found = read_vehicle(out)
    summary = json.loads(out.with_suffix(".json").read_text())
    for key in ("friction_front", "friction_rear"):
        assert found.values[key] == pytest.approx(summary["friction"]["values"][key], abs=0.05)
        assert found.values[key] == pytest.approx(90.0, rel=0.15)
    assert "friction_front" in capsys.readouterr().out
    args = ["identify", sensors, "--speed", "20", "--free", "friction_front", "--out", str(out)]
    assert main(args) == 2
    assert "name what else is free beside it" in capsys.readouterr().err


def test_a_misfit_points_to_the_friction_search():
    # Undeclared friction (150 N on class B: the model check fails there, docs/own_vehicle):
    # the warning that the car does not explain the data names the search among the remedies
    # (identify="all" searches it itself: tests/test_model_form.py).
    drive = simulate_drive(_car(150.0, 150.0), "B", 2, speed=V, duration=30.0, fs=FS, snr_db=20.0)
    with pytest.warns(DataWarning, match="does not explain the data") as caught:
        estimate_road(drive.sensors, V, vehicle=vehicle_template("full"))
    misfit = [str(w.message) for w in caught if "does not explain" in str(w.message)]
    assert "--identify payload,friction_front,friction_rear" in misfit[0]
    # the friction bends the channels' delays and the speed's scale read through the car (no
    # channel is late and the speed is exact here: measured 1.8-5.6 ms and 2.0 %): said so
    read = [str(w.message) for w in caught if str(w.message).startswith(("channels", "the speed"))]
    assert len(read) == 2
    assert all(
        m.endswith("read through a car that does not explain the data: uncertain") for m in read
    )
