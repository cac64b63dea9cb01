"""Checks before a fit against silent wrong answers: a unit that keeps a plausible magnitude
(an accelerometer in g), deflection columns at the wrong corners, a speed in the wrong unit, and
flips that do not make a drive consistent.

Every case is run on several randomised cars (``random_full_car``: every mass, stiffness,
damping and length 0.7-1.3 x the paper's), classes, speeds and noise levels, and on the
issue's car (1250 kg, 28/32 kN/m springs, bilinear 600/1800 N s/m dampers) read from a vehicle
file and simulated as ``roadss simulate`` does. The margins and detection rates behind the
thresholds were measured on 150 further drives (docs/own_data.rst).
"""

import dataclasses

import numpy as np
import pytest

from roadss.core.validation import DataWarning
from roadss.estimate import sensor_checks as sc
from roadss.estimate import wheelbase_checks as wc
from roadss.io.sensors import SensorData
from roadss.road import paper_excitation
from roadss.simulation.drives import simulate_drive
from roadss.simulation.linear import simulate
from roadss.vehicle import FullCarParams, full_car
from roadss.vehicle.files import vehicle_from_toml
from roadss.workflows.pipeline import estimate_road

DEFL = ("defl_fl", "defl_fr", "defl_rl", "defl_rr")

#: The issue's car, as a user writes it from ``roadss vehicle template``.
USER_CAR = """
model = "full"
[vehicle]
ms = 1250.0
ks_front = 28000.0
ks_rear = 32000.0
cs_front = { compression = 600, rebound = 1800 }
cs_rear = { compression = 600, rebound = 1800 }
"""

#: Column layouts as ``{column: corner whose data it holds}``.
SWAPS = {
    "front and rear": dict(zip(DEFL, ("defl_rl", "defl_rr", "defl_fl", "defl_fr"))),
    "front axle left and right": dict(zip(DEFL, ("defl_fr", "defl_fl", "defl_rl", "defl_rr"))),
    "rear axle left and right": dict(zip(DEFL, ("defl_fl", "defl_fr", "defl_rr", "defl_rl"))),
    "diagonals": dict(zip(DEFL, ("defl_rr", "defl_rl", "defl_fr", "defl_fl"))),
    "left side front and rear": dict(zip(DEFL, ("defl_rl", "defl_fr", "defl_fl", "defl_rr"))),
}
MIRROR = dict(zip(DEFL, ("defl_fr", "defl_fl", "defl_rr", "defl_rl")))


def _drive(random_full_car, k, duration=20.0, optional=(), geometry=True):
    """Drive k of a family the checks were not tuned on: a random car (its lengths kept as the
    paper's with ``geometry=False``), class A-E, 8-35 m/s, noise-free to 8 dB. The first second
    (the car starting at rest) is dropped, as a real record has no such start."""
    rng = np.random.default_rng(4200 + k)
    p = random_full_car(rng, 0.7, 1.3)
    if not geometry:
        nominal = FullCarParams()
        p = dataclasses.replace(p, **{n: getattr(nominal, n) for n in ("a1", "a2", "b1", "b2")})
    speed = float(rng.uniform(8.0, 35.0))
    exc = paper_excitation(
        "ABCDE"[k % 5], speed, duration + 1.0, 200.0, random_state=k, wheelbase=p.wheelbase
    )
    s = SensorData.from_simulation(simulate(full_car(p), exc.time, exc.inputs), optional)
    s = SensorData(s.time[200:] - s.time[200], s.signals[:, 200:], s.names)
    snr = (None, 30.0, 20.0, 12.0, 8.0)[(k // 5) % 5]
    return (s if snr is None else s.with_noise(snr, random_state=k)), speed, p


@pytest.fixture(scope="module")
def user_drive():
    """The issue's drive: its car from a vehicle file, class C at 20 m/s, 20 dB (20 s of it)."""
    car = vehicle_from_toml(USER_CAR)
    drive = simulate_drive(car, "C", seed=1, speed=20.0, duration=20.0, fs=500.0, snr_db=20.0)
    return drive.sensors, car


def _scaled(sensors, channel, factor):
    x = sensors.signals.copy()
    x[sensors.names.index(channel)] *= factor
    return SensorData(sensors.time, x, sensors.names, sensors.speed)


def _relabelled(sensors, layout):
    """The columns as a logger wired by ``layout`` writes them."""
    x = sensors.signals.copy()
    for column, corner in layout.items():
        x[sensors.names.index(column)] = sensors[corner]
    return SensorData(sensors.time, x, sensors.names, sensors.speed)


# ------------------------------------------------------------- units before signs (item 3)


@pytest.mark.parametrize("k", range(6))
def test_an_accelerometer_in_g_is_named_before_any_sign(random_full_car, k):
    """Today's sign check reads body_acc / 9.81 as flipped deflections; the unit comes first."""
    sensors, speed, p = _drive(random_full_car, k)
    in_g = _scaled(sensors, "body_acc", 1 / 9.81)
    with pytest.raises(ValueError, match=r"body_acc look like g, not m/s\^2.*multiply by 9.80665"):
        estimate_road(in_g, speed, params=p)


def test_the_issues_drive_in_g_and_the_flips_it_suggested_are_refused(user_drive):
    """The issue: body_acc in g, the sign check suggested --flip defl_rr --flip defl_fl, which
    gave class A and IRI 2.5-2.9 (true C, 8.6-8.8) without a warning."""
    sensors, car = user_drive
    in_g = _scaled(sensors, "body_acc", 1 / 9.81)
    misled = sc.check_signs(in_g, 20.0, params=car.params()).flipped  # the sign check alone
    for flip in ((), misled, ("defl_rr", "defl_fl")):
        with pytest.raises(ValueError, match="body_acc look like g"):
            estimate_road(in_g, 20.0, vehicle=car, flip=flip)


@pytest.mark.parametrize("k", range(8))
def test_si_units_are_never_converted(random_full_car, k):
    """No false alarm, with or without sign mistakes, with the car given or the paper's."""
    sensors, speed, p = _drive(random_full_car, k)
    flips = [("defl_fr",), ("body_acc",), DEFL, ()][k % 4]
    data = sc.flip_channels(sensors, flips)
    for params in (p, None):
        found = sc.check_unit_scale(data, speed, params=params)
        assert found.findings == ()
        # measured on 150 drives down to 3 dB: converting a channel in SI costs at least 0.57
        # nats per sample; UNIT_MARGIN (0.2) is the reporting threshold
        assert max(found.gains.values()) < -sc.UNIT_MARGIN


def test_data_the_model_cannot_explain_are_not_converted():
    """White noise fits the model better the more its accelerations are scaled, towards no unit
    in particular: no unit is named (the unit's factor must beat ten times more or less)."""
    x = np.random.default_rng(0).standard_normal((5, 600)) * 1e-3
    noise = SensorData(np.arange(600) * 0.01, x, ("body_acc",) + DEFL)
    found = sc.check_unit_scale(noise, 15.0)
    assert max(found.gains.values()) > sc.UNIT_MARGIN  # the conversion alone gains ...
    assert found.findings == ()  # ... but not at a unit's factor


@pytest.mark.parametrize("k", range(4))
def test_deflections_in_cm_on_a_smooth_road_are_named(random_full_car, k):
    """On a class A road at low speed deflections in cm stay under the magnitude limit
    (0.3 m rms); the model names them."""
    rng = np.random.default_rng(k)
    p = random_full_car(rng, 0.8, 1.2)
    exc = paper_excitation("A", 8.0, 11.0, 200.0, random_state=k, wheelbase=p.wheelbase)
    s = SensorData.from_simulation(simulate(full_car(p), exc.time, exc.inputs))
    s = SensorData(s.time[200:] - s.time[200], s.signals[:, 200:], s.names).with_noise(30.0, k)
    x = s.signals.copy()
    x[1:5] *= 100.0
    in_cm = SensorData(s.time, x, s.names)
    sc.check_units(in_cm)  # the magnitudes pass
    with pytest.raises(ValueError, match=r"defl_fl, defl_fr, defl_rl, defl_rr look like cm"):
        estimate_road(in_cm, 8.0, params=p)


# -------------------------------------------------------------------- flips checked again


@pytest.mark.parametrize("channel", ["defl_fl", "defl_rr", "body_acc"])
def test_a_flip_of_a_channel_of_the_right_sign_is_refused(random_full_car, channel):
    sensors, speed, p = _drive(random_full_car, 1)
    with pytest.raises(ValueError, match=rf"with --flip {channel} given.*{channel} had the right"):
        estimate_road(sensors, speed, params=p, flip=[channel])


def test_a_wrong_flip_names_the_one_the_data_need(random_full_car):
    sensors, speed, p = _drive(random_full_car, 2)
    wired = sc.flip_channels(sensors, ["defl_rr"])
    with pytest.raises(ValueError, match="give --flip defl_rr instead"):
        estimate_road(wired, speed, params=p, flip=["defl_fl"])
    estimate_road(wired, speed, params=p, flip=["defl_rr"], method="ica")  # the right flip passes


def test_a_flip_the_data_cannot_support_is_refused(random_full_car):
    """A channel the model cannot explain (here a roll accelerometer that reads only noise)
    fits the same either way: negating it is not something the data ask for."""
    sensors, speed, p = _drive(random_full_car, 3)
    noise = np.random.default_rng(0).normal(0.0, 0.5, sensors.time.size)
    with_roll = SensorData(
        sensors.time, np.vstack([sensors.signals, noise]), sensors.names + ("roll_acc",)
    )
    with pytest.raises(ValueError, match="the data do not support --flip roll_acc"):
        estimate_road(with_roll, speed, params=p, flip=["roll_acc"])


def test_flipping_an_accelerometer_that_reads_gravity_up_is_refused(random_full_car):
    """Compression-positive deflections look to the model like a flipped accelerometer; one
    that reads +9.81 m/s^2 pointed up, so negating it is the wrong fix."""
    sensors, speed, p = _drive(random_full_car, 4)
    wired = sc.flip_channels(sensors, DEFL)
    up = np.array([9.81 if n == "body_acc" else 0.0 for n in sensors.names])[:, None]
    wired = SensorData(sensors.time, wired.signals + up, sensors.names)
    with pytest.raises(ValueError, match=r"reads -9.8.* give --flip defl_fl .*not --flip body_acc"):
        estimate_road(wired, speed, params=p, flip=["body_acc"])


# -------------------------------------------------------------------- wheel layout (item 4)


@pytest.mark.parametrize("k", range(12))
def test_named_columns_pass_and_the_delay_pairs_them(random_full_car, k):
    sensors, _, p = _drive(random_full_car, k)
    delay = wc.wheelbase_delay(sensors, p)
    wc.check_layout(sensors, p, delay=delay)
    assert delay.layout == ((0, 2), (1, 3)) and delay.reliable


@pytest.mark.parametrize("swap", list(SWAPS))
@pytest.mark.parametrize("k", range(12))
def test_swapped_columns_are_found(random_full_car, swap, k):
    """Every swap of the wheelbase delay's kind, on twelve drives, some with a flipped
    deflection too (a flip changes a pair's sign, not its delay): refused, with the fix."""
    sensors, _, p = _drive(random_full_car, k)
    wired = _relabelled(sc.flip_channels(sensors, [DEFL[k % 4]] if k % 3 == 0 else []), SWAPS[swap])
    delay = wc.wheelbase_delay(wired, None)  # the paper's car: the layout needs no car
    with pytest.raises(ValueError, match="do not sit at the corners their names say"):
        wc.check_layout(wired, None, delay=delay)
    # the fix is the swap itself, or its mirror image (the delay cannot tell left from right)
    assert delay.assignment() in (SWAPS[swap], {c: MIRROR[v] for c, v in SWAPS[swap].items()})


@pytest.mark.parametrize("swap", ["front and rear", "rear axle left and right"])
@pytest.mark.parametrize("k", range(3))
def test_estimate_refuses_swapped_columns(random_full_car, swap, k):
    sensors, speed, p = _drive(random_full_car, k)
    with pytest.raises(ValueError, match="do not sit at the corners their names say"):
        estimate_road(_relabelled(sensors, SWAPS[swap]), speed, params=p)


def test_the_issues_drive_with_swapped_columns_is_refused(user_drive):
    sensors, car = user_drive
    wired = _relabelled(sensors, SWAPS["front and rear"])
    with pytest.raises(ValueError, match="defl_fl <-> defl_rl and defl_fr <-> defl_rr"):
        estimate_road(wired, 20.0, vehicle=car)


def test_a_left_right_mirror_is_invisible_with_the_body_accelerometer_alone(random_full_car):
    """The limitation the docs state: the mirror has the same delays, and with body_acc at the
    centre of gravity the model's likelihood barely changes (measured within +-0.12 nats per
    sample on 25 randomised cars, under the sign margin), so it is accepted."""
    sensors, speed, p = _drive(random_full_car, 0)
    mirrored = _relabelled(sensors, MIRROR)
    delay = wc.wheelbase_delay(mirrored, p)
    assert delay.layout == ((0, 2), (1, 3))
    wc.check_layout(mirrored, p, delay=delay)
    assert sc.check_signs(mirrored, speed, params=p).flipped == ()


@pytest.mark.parametrize("k", range(3))
def test_a_left_right_mirror_is_named_when_the_roll_acceleration_is_measured(random_full_car, k):
    """With roll_acc the mirror fits the model like a negated roll_acc (negating it gains
    0.53-1200 nats per sample on 50 mirrored drives down to 3 dB): the message says both."""
    sensors, speed, p = _drive(random_full_car, k, optional=("pitch_acc", "roll_acc"))
    with pytest.raises(ValueError, match="left and right deflection columns are swapped"):
        estimate_road(_relabelled(sensors, MIRROR), speed, params=p)


# ----------------------------------------------------------------------------- speed (item 5)


@pytest.mark.parametrize("k", range(12))
def test_the_delay_measures_the_speed(random_full_car, k):
    """With the car described, within 10 % (measured 0.95-1.10 on 150 drives down to 3 dB);
    with the paper's car standing in (lengths kept), within SPEED_TOLERANCE_NOMINAL."""
    sensors, speed, p = _drive(random_full_car, k)
    assert wc.wheelbase_delay(sensors, p).speed == pytest.approx(speed, rel=0.1)
    sensors, speed, p = _drive(random_full_car, k, geometry=False)
    ratio = wc.wheelbase_delay(sensors, None).speed / speed
    assert 1 / wc.SPEED_TOLERANCE_NOMINAL < ratio < wc.SPEED_TOLERANCE_NOMINAL
    for params in (p, None):
        wc.check_speed(sensors, speed, params)  # passes silently


@pytest.mark.parametrize("k", range(6))
def test_a_speed_in_kmh_is_refused(random_full_car, k):
    sensors, speed, p = _drive(random_full_car, k)
    with pytest.raises(ValueError, match=r"speed .* disagrees with the wheelbase delay.*km/h"):
        estimate_road(sensors, 3.6 * speed, params=p)


def test_the_issues_speeds_are_refused(user_drive):
    """--speed 72 (km/h typed as m/s) and --speed 300 gave class A, IRI 2.76, accepted."""
    sensors, car = user_drive
    with pytest.raises(
        ValueError, match=r"speed 72 m/s .* gives (19|20)\.\d m/s; did you give km/h"
    ):
        estimate_road(sensors, 72.0, vehicle=car)
    with pytest.warns(DataWarning, match="speed 300 m/s"):
        with pytest.raises(ValueError, match="speed 300 m/s disagrees"):
            estimate_road(sensors, 300.0, vehicle=car)


def test_a_speed_column_in_kmh_is_refused(random_full_car):
    sensors, speed, p = _drive(random_full_car, 0)
    column = np.full(sensors.time.size, 3.6 * speed)
    logged = SensorData(sensors.time, sensors.signals, sensors.names, column)
    with pytest.raises(ValueError, match="the speed column .* disagrees"):
        estimate_road(logged, params=p)


def test_a_given_speed_over_90_warns_as_the_column_does(random_full_car):
    sensors, _, _ = _drive(random_full_car, 0, duration=3.0)
    with pytest.warns(DataWarning, match=r"speed 100 m/s \(360 km/h\)"):
        sc.check_units(sensors, speed=100.0)


def test_a_weak_delay_only_warns():
    """Between DELAY_RELIABLE and DELAY_STRONG the delay's peak may be a noise peak (unrelated
    channels reached 14.6 in 3600 trials): a disagreement is a warning, not an error."""
    named = ((0, 2), (1, 3))
    weak = wc.WheelbaseDelay({named: 17.0}, named, 0.1435, 2.87, 30.0)
    sensors = SensorData(np.arange(3) / 200.0, np.zeros((5, 3)), ("body_acc",) + DEFL)
    with pytest.warns(DataWarning, match="72 m/s disagrees.*20 m/s.*weak"):
        wc.check_speed(sensors, 72.0, delay=weak)
    strong = wc.WheelbaseDelay({named: 40.0}, named, 0.1435, 2.87, 30.0)
    with pytest.raises(ValueError, match="did you give km/h"):
        wc.check_speed(sensors, 72.0, delay=strong)
    unreliable = wc.WheelbaseDelay({named: 9.0}, named, 0.1435, 2.87, 30.0)
    wc.check_speed(sensors, 72.0, delay=unreliable)  # no measurement: nothing said
