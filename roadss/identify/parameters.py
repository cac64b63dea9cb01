"""What identification frees: the parameter names a choice stands for, and the scaled car.

A car's responses are unchanged when every mass, inertia, stiffness and damping rate is scaled
by one factor, so one parameter is held at its prior value (:data:`FIXED`) and the others are
identified relative to it (:doc:`/identify_vehicle`).

The body accelerometer's position is no factor: ``body_acc_x`` and ``body_acc_y``
(:data:`POSITIONS`) are offsets [m] from the prior's position (the vehicle file's ``[sensors]``,
the centre of gravity by default), so that a drive whose accelerometer sits elsewhere is not
explained by bent springs and dampers.

Nor is a sensor's gain: ``gain_<channel>`` (e.g. ``gain_defl_fl``, :data:`GAIN`) is the factor
by which that channel reads the truth (a calibration off), a factor on its row of the model's
outputs, not on the car (:func:`gains`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadss.vehicle.characteristics import Bilinear
from roadss.vehicle.files import PARAM_CLASSES, friction_keys

__all__ = [
    "BOUNDS",
    "FIXED",
    "GEOMETRY",
    "PAYLOAD",
    "GAIN",
    "POSITIONS",
    "deflection_gains",
    "frees_position",
    "gains",
    "model_form_steps",
    "named",
    "POSITION_BOUND",
    "SPEED_SCALE",
    "SPEED_SCALE_BOUNDS",
    "TYRE_DAMPING",
    "free_parameters",
    "split_friction",
    "parameter_values",
    "relative_gains",
    "scaled_vehicle",
]

#: The parameter held at its prior value by default, per model (the scale no drive can tell).
FIXED = {"quarter": "mu", "pitch": "mu_front", "roll": "mu_left", "full": "mu_front"}

#: Fields scaled together by the ``payload`` parameter (those the model has).
PAYLOAD = ("ms", "ix", "iy")

#: Geometry: known from the drawing, never identified.
GEOMETRY = ("a1", "a2", "b1", "b2")

#: Tyre damping: the vehicle file's (none by default); identified only when named and the
#: prior has some (a factor on zero cannot move), never by ``"all"``.
TYRE_DAMPING = ("ct", "ct_front", "ct_rear", "ct_left", "ct_right")

#: Default bounds of every factor on the prior value.
BOUNDS = (1.0 / 3.0, 3.0)

#: The body accelerometer's position, forward and left [m]: each identified as an offset from
#: the prior's, and the body lever it needs (the pitch model has x only, the roll model y only).
POSITIONS = {"body_acc_x": "pitch", "body_acc_y": "roll"}

#: The speed channel's scale, a factor on its reading (the true speed over the speed read):
#: the Whittle likelihood's wheelbase delay, L / (scale x speed), measures it. Read by
#: ``identify="all"``'s friction step after its first search (:mod:`roadss.estimate.kalman`),
#: where the first reading by the wheelbase delay, through the prior car, would take a damper's
#: lock for a speed error.
SPEED_SCALE = "speed_scale"

#: Bounds of :data:`SPEED_SCALE`: a speed channel 20 % off has a wrong unit or wheel size, not
#: the 1-3 % of a worn or soft tyre.
SPEED_SCALE_BOUNDS = (0.8, 1.25)

#: Prefix of a channel's gain: ``gain_defl_fl`` is the factor by which ``defl_fl`` reads.
GAIN = "gain_"

#: Bound [m] of a position's offset from the prior: the body's half length and more.
POSITION_BOUND = 2.5

_MODEL_DOFS = {"quarter": (), "pitch": ("pitch",), "roll": ("roll",), "full": ("pitch", "roll")}


def _fields(model: str) -> tuple:
    """The field names of the model's parameter class."""
    return tuple(f.name for f in dataclasses.fields(PARAM_CLASSES[model]))


def _dynamic_fields(model: str) -> tuple:
    """The masses, springs, dampers and tyre rates: what ``"all"`` frees (but one)."""
    return tuple(n for n in _fields(model) if n not in GEOMETRY + TYRE_DAMPING)


def named(identify) -> list:
    """The names an ``identify`` choice lists, stripped, the empty ones left out.

    Parameters
    ----------
    identify : str or sequence of str or None
        ``"payload,body_acc_x"`` or a list of names.

    Returns
    -------
    list of str
        The names in order (``["all"]`` for ``"all"``; none for None).
    """
    names = identify.split(",") if isinstance(identify, str) else (identify or ())
    return [str(n).strip() for n in names if str(n).strip()]


def frees_position(identify) -> bool:
    """Whether an ``identify`` choice frees the body accelerometer's position.

    Parameters
    ----------
    identify : str or sequence of str or None
        As :func:`free_parameters` takes it (``"payload,body_acc_x"``, a list of names).

    Returns
    -------
    bool
        True when it names one of :data:`POSITIONS`.
    """
    return any(n in POSITIONS for n in named(identify))


def model_form_steps(model: str, vehicle=None, channels=()) -> tuple:
    """What ``identify="all"`` frees beyond the car when the data contradict the car identified.

    The model-form parameters that nothing declares: the body accelerometer's position
    (:data:`POSITIONS`, when ``body_acc`` is measured and the vehicle file's ``[sensors]`` does
    not place it), then the dampers' friction (the friction keys the vehicle file leaves out;
    a key written as 0 declares none) searched with it.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.
    vehicle : Vehicle, optional
        The car as its file declares it; None: nothing declared.
    channels : sequence of str
        The measured channels' names.

    Returns
    -------
    tuple of tuple of str
        The names each step adds to ``"all"``, in order (none when everything is declared).
    """
    values = {} if vehicle is None else vehicle.values
    placed = {} if vehicle is None else vehicle.sensors
    positions = ()
    if "body_acc" in channels and "body_acc" not in placed:
        positions = tuple(n for n, dof in POSITIONS.items() if dof in _MODEL_DOFS[model])
    friction = tuple(k for k in friction_keys(model) if k not in values)
    steps = (positions,) if positions else ()
    return steps + ((friction + positions,) if friction else ())


def deflection_gains(identify, channels, declared=()) -> str:
    """An ``identify`` choice with ``"all"`` and the deflection channels' gains beside it.

    ``"all"`` on a car its vehicle file describes, in the Whittle likelihood: each rear wheel
    meets its front wheel's road a wheelbase later and the body's heave and roll tie left to
    right, so the deflections' gains relative to each other are read from the drive
    (:func:`relative_gains`; the common factor stays the car's). A gain the file's
    ``[gains]`` declares is not freed.

    Parameters
    ----------
    identify : str
        The choice past :func:`split_friction`: ``"all"``, ``"all,body_acc_x,..."`` or
        another.
    channels : sequence of str
        The measured channels' names.
    declared : iterable of str
        The channels whose gain the vehicle file declares.

    Returns
    -------
    str
        ``identify`` with ``gain_<channel>`` for each undeclared deflection channel (``defl_``)
        when it names ``"all"`` and two or more are left; else ``identify`` as it is.
    """
    names = named(identify)
    if "all" not in names:
        return identify
    free = [
        f"{GAIN}{c}"
        for c in channels
        if c.startswith("defl_") and c not in set(declared) and f"{GAIN}{c}" not in names
    ]
    return ",".join(names + free) if len(free) >= 2 else identify


def split_friction(model: str, identify) -> tuple:
    """An ``identify`` choice's damper friction keys apart from what else it names.

    Friction is not a parameter of the likelihood (:func:`free_parameters` refuses it): the
    estimator searches it around the identification
    (:mod:`roadss.estimate.friction_search`).

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.
    identify : {"none", "payload", "all"} or sequence of str
        As :func:`free_parameters` takes it, friction keys
        (:func:`~roadss.vehicle.files.friction_keys` of the model) among the names.

    Returns
    -------
    (tuple of str, str or tuple of str)
        The friction keys named, and the rest of the choice (``"none"`` when nothing is left).
    """
    if isinstance(identify, str) and identify in ("none", "payload", "all"):
        return (), identify
    names = named(identify)
    friction = tuple(n for n in names if n.startswith("friction"))
    known = friction_keys(model)
    for name in friction:
        if name not in known:
            raise ValueError(
                f"cannot identify {name!r} of a {model} car: its friction keys are "
                f"{', '.join(known)}"
            )
    if len(set(friction)) != len(friction):
        raise ValueError(f"a parameter is named twice in {', '.join(names)}")
    rest = tuple(n for n in names if not n.startswith("friction"))
    if not friction:
        return (), identify
    return friction, (",".join(rest) if rest else "none")


def free_parameters(model: str, identify="payload", fixed: str = None, vehicle=None) -> tuple:
    """The parameters a choice of ``identify`` frees, checked.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.
    identify : {"none", "payload", "all"} or sequence of str
        ``"payload"``: the sprung mass and its inertias by one factor; ``"all"``: the payload
        and every wheel mass, spring, damper and tyre rate but ``fixed`` (``"all"`` among
        names: those and the names, e.g. ``"all,body_acc_x,body_acc_y"``); or field names of the
        model's parameters (:mod:`roadss.vehicle.params`), ``"payload"`` among them if wanted
        (the inertias ``ix``, ``iy`` on their own are biased: module docstring), and
        ``<damper>_ratio`` (e.g. ``cs_front_ratio``) for a damper's rebound-to-compression
        ratio; tyre damping (``ct_front``, ...) when the prior car has some; the body
        accelerometer's position ``body_acc_x``, ``body_acc_y`` (:data:`POSITIONS`, the models
        with that lever); a measured channel's gain, ``gain_<channel>`` (:data:`GAIN`; with
        the car held, each gain itself; beside the car's parameters, two or more relative to
        each other, their product 1: a gain common to the deflections reads as the payload or
        the springs, :func:`relative_gains`; which channels are measured is checked by
        :func:`~roadss.identify.identification.identify_vehicle`); the speed channel's
        scale, :data:`SPEED_SCALE` (the Whittle likelihood only).
    fixed : str, optional
        The parameter held for the scale (default :data:`FIXED` of the model).
    vehicle : Vehicle, optional
        The prior car: with ``"all"``, each of its bilinear dampers' ratios is free too.

    Returns
    -------
    tuple of str
        The free parameters.
    """
    dynamic = _dynamic_fields(model)
    fixed = FIXED[model] if fixed is None else fixed
    if fixed not in dynamic:
        raise ValueError(f"fixed must be one of {', '.join(dynamic)}; got {fixed!r}")
    if isinstance(identify, str):
        if identify == "none":
            return ()
        if identify == "payload":
            return ("payload",)
        if identify == "all":
            ratios = tuple(
                f"{n}_ratio"
                for n in dynamic
                if vehicle is not None and isinstance(vehicle.values[n], Bilinear)
            )
            if fixed in PAYLOAD:
                return tuple(n for n in dynamic if n != fixed) + ratios
            rest = tuple(n for n in dynamic if n not in PAYLOAD and n != fixed)
            return ("payload",) + rest + ratios
    names = tuple(named(identify))
    if "all" in names:  # "all" and more: the body accelerometer's position, a damper's ratio
        rest = tuple(n for n in names if n != "all")
        names = free_parameters(model, "all", fixed, vehicle) + rest
    dampers = [f"{n}_ratio" for n in dynamic if n.startswith("cs")]
    tyres = [n for n in _fields(model) if n in TYRE_DAMPING]
    positions = [n for n, dof in POSITIONS.items() if dof in _MODEL_DOFS[model]]
    for name in names:
        if name in positions or name.startswith(GAIN) or name == SPEED_SCALE:
            continue
        if name.startswith("friction"):
            raise ValueError(
                f"{name} is not a parameter of the likelihood: the linearised car holds damper "
                "friction only as damping, with the damper's rate (one direction for both); "
                "declare it in the vehicle file, or search it around the rest "
                "(KalmanRoadEstimator(identify=...), roadss estimate --identify or roadss "
                "identify --free payload,friction_front,friction_rear; own_vehicle.rst, Damper "
                "friction)"
            )
        if name in tyres:
            if vehicle is None or not vehicle.values[name] > 0:
                raise ValueError(
                    f"{name} is 0 in the prior car: a factor cannot move it; give the vehicle "
                    f"file a prior value (N s/m) to identify it"
                )
        elif name not in dynamic and name != "payload" and name not in dampers:
            raise ValueError(
                f"cannot identify {name!r} of a {model} car: choose among payload, "
                f"{', '.join(dynamic + tuple(dampers + tyres + positions))} (geometry is not "
                "identified)"
            )
    if relative_gains(names) and sum(n.startswith(GAIN) for n in names) < 2:
        raise ValueError(
            "a channel's gain beside the car's parameters is identified relative to the other "
            "gains named (their product held at 1: a gain common to the deflections is the "
            "payload's or the springs' twin); name two gains or more (e.g. "
            "gain_defl_fl,gain_defl_fr,gain_defl_rl,gain_defl_rr), or hold the car"
        )
    if len(set(names)) != len(names):
        raise ValueError(f"a parameter is named twice in {', '.join(names)}")
    covered = {n for n in names if not n.startswith(GAIN)} - {"payload"} - set(dampers)
    covered -= set(POSITIONS) | {SPEED_SCALE}
    if "payload" in names:
        both = covered & set(PAYLOAD)
        if both:
            raise ValueError(
                f"payload already scales {', '.join(sorted(both))}: name one or the other"
            )
        covered |= set(PAYLOAD) & set(dynamic)
    if covered == set(dynamic):
        raise ValueError(
            "these free parameters leave the scale undetermined: the responses do not change when "
            "every mass, stiffness and damping rate is scaled together, so one must stay fixed "
            f"(e.g. leave out {fixed})"
        )
    return names


def gains(factors: dict) -> dict:
    """The channels' gains among identified factors.

    Parameters
    ----------
    factors : dict
        ``{name: factor}`` (:func:`parameter_values`, or an identification's values).

    Returns
    -------
    dict
        ``{channel: gain}`` for each ``gain_<channel>``: the factor by which it reads.
    """
    return {n[len(GAIN) :]: float(v) for n, v in factors.items() if n.startswith(GAIN)}


def relative_gains(names) -> bool:
    """Whether the channels' gains among ``names`` are identified relative to each other.

    With the car free too (a parameter that is neither a gain nor a position), a gain common
    to the deflections is the payload's or the springs' twin: the gains are then identified
    with their product held at 1 (:func:`parameter_values`), and the common factor is the
    car's.

    Parameters
    ----------
    names : sequence of str
        The free parameters.

    Returns
    -------
    bool
        True when ``names`` holds gains and a parameter of the car.
    """
    gain = [n.startswith(GAIN) for n in names]
    car = [not g and n not in POSITIONS for n, g in zip(names, gain)]
    return any(gain) and any(car)


def parameter_values(names, theta) -> dict:
    """What the optimiser's coordinates stand for: a factor, or a position's offset.

    Parameters
    ----------
    names : sequence of str
        The free parameters.
    theta : array_like, shape (>= len(names),)
        Their coordinates: the log of a factor, or a position's offset [m]
        (:data:`POSITIONS`); entries beyond ``names`` are ignored. With
        :func:`relative_gains`, a gain's factor is exp of its coordinate less the mean of the
        gains' coordinates (their product 1; the likelihood is flat along their sum).

    Returns
    -------
    dict
        ``{name: factor or offset [m]}``, as :func:`scaled_vehicle` takes them.
    """
    names = list(names)
    theta = np.asarray(theta, dtype=float)[: len(names)]
    if relative_gains(names):
        gain = np.array([n.startswith(GAIN) for n in names])
        theta = theta.copy()
        theta[gain] -= theta[gain].mean()
    return {n: float(t) if n in POSITIONS else float(np.exp(t)) for n, t in zip(names, theta)}


def scaled_vehicle(vehicle, factors: dict):
    """The vehicle with parameters multiplied by factors (a spring or damper: all its forces).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    factors : dict
        ``{name: factor}``; ``"payload"`` scales the sprung mass and its inertias;
        ``"<damper>_ratio"`` is not a factor but the damper's rebound-to-compression ratio (a
        bilinear damper of the same mean rate); ``body_acc_x``, ``body_acc_y`` are offsets [m]
        of the body accelerometer from the vehicle's position of it (:data:`POSITIONS`); a
        channel's gain (``gain_<channel>``) is not the car's and is left out.

    Returns
    -------
    Vehicle
        The scaled car (its friction linearised at the same rates,
        :meth:`~roadss.vehicle.files.Vehicle.linearised_at`).
    """
    values = dict(vehicle.values)
    position = list(vehicle.sensors.get("body_acc", (0.0, 0.0)))
    for axis, name in enumerate(POSITIONS):
        position[axis] += factors.get(name, 0.0)
    for name, factor in factors.items():
        if name in POSITIONS or name.startswith(GAIN) or name == SPEED_SCALE:
            continue
        if name.endswith("_ratio"):  # a damper's rebound/compression ratio, its mean kept
            field = name[: -len("_ratio")]
            mean = values[field].linear_rate()
            values[field] = Bilinear(2 * mean / (1 + factor), 2 * mean * factor / (1 + factor))
            continue
        targets = [n for n in PAYLOAD if n in values] if name == "payload" else [name]
        for target in targets:
            value = values[target]
            values[target] = value * factor if isinstance(value, float) else value.scaled(factor)
    moved = (
        vehicle.with_sensors({"body_acc": tuple(position)})
        if set(factors) & set(POSITIONS)
        else vehicle
    )
    return dataclasses.replace(moved, values=values)
