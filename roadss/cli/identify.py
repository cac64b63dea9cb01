"""``roadss identify``: your car's parameters from its own drive."""

from __future__ import annotations

import roadss.road
from roadss.cli.options import (
    UNITS,
    accelerometer_option,
    print_form,
    print_identified,
    read_sensors,
    sensor_options,
    vehicle,
    vehicle_option,
    warn_data,
)
from roadss.core.registry import MODEL_NAMES

__all__ = ["add_parser"]


def _identify(args) -> int:
    """Identify a car from a drive; write its vehicle file and report, print the parameters."""
    from roadss.estimate import KalmanRoadEstimator  # heavy: loads NumPy/SciPy/control
    from roadss.estimate.sensor_checks import check_units, undo_gains  # heavy: NumPy/SciPy
    from roadss.identify import identify_vehicle  # heavy: loads NumPy/SciPy/control
    from roadss.identify.identification import auto_likelihood  # heavy: NumPy/SciPy
    from roadss.identify.parameters import (  # heavy: NumPy
        GAIN,
        POSITIONS,
        deflection_gains,
        split_friction,
    )
    from roadss.io.sensors import observation_set  # heavy: loads NumPy/control

    sensors, _ = read_sensors(args)
    prior = vehicle(args)
    if prior is not None:  # the channels as right sensors read them (the file's [gains])
        sensors = undo_gains(sensors, prior.gains)
    check_units(sensors)
    reference = None
    if args.reference is not None:
        reference = roadss.road.read_profile(args.reference, units=args.units)
    speed = args.speed if args.speed is not None else sensors.speed
    friction, rest = split_friction(args.model, args.free)
    observations = observation_set(sensors, args.model)
    if friction and (rest == "none" or reference is not None):
        raise ValueError(
            "--free: damper friction is searched around an identification from the "
            "responses alone: name what else is free beside it (e.g. "
            "payload,friction_front,friction_rear), without --reference"
        )
    # all from the responses: the car roadss estimate --identify all finds (its form freed
    # where the data contradict it, the wheelbase read without a file); friction is searched
    # around the likelihood by the estimate (estimate.friction_search)
    extra = {}
    if friction or (args.free == "all" and reference is None and args.likelihood == "auto"):
        estimator = KalmanRoadEstimator(
            args.model, vehicle=prior, identify=args.free, fixed=args.fix
        ).fit(observations, speed)
        found, check = estimator.identification_, estimator.model_check_
        for name in ("model_form", "wheelbase_read"):
            if getattr(estimator, name + "_", None) is not None:
                extra[name] = getattr(estimator, name + "_")
    else:
        likelihood = args.likelihood
        if likelihood == "auto":
            likelihood = auto_likelihood(observations, speed, prior is not None, reference)
        free = args.free
        if prior is not None and likelihood == "whittle":
            # all reads the deflections' gains relative to each other, as roadss estimate
            # --identify all does on a described car (but those the file's [gains] declares)
            free = deflection_gains(free, observations.names, prior.gains)
        found = identify_vehicle(
            observations,
            speed,
            prior,
            free=free,
            fixed=args.fix,
            reference=reference,
            likelihood=likelihood,
        )
        # does the identified car explain the drive? (a wrong --speed, a sensor off, a car
        # the free parameters cannot describe: the fit is still a maximum, of the wrong model)
        read = undo_gains(sensors, found.gains)
        estimator = KalmanRoadEstimator(args.model, vehicle=found.vehicle, identify="none")
        check = estimator.fit(observation_set(read, args.model), speed).model_check_
    written = found.write(args.out, extra)
    how = "with the reference road" if reference is not None else "from the responses alone"
    state = "converged" if found.converged else "NOT converged"
    # a car's rates free: one of them is held, or the car's scale is not identifiable
    others = ("payload", "gd_n0") + tuple(POSITIONS)
    rates = [p.name for p in found.parameters if p.name not in others]
    rates = [n for n in rates if not n.startswith(GAIN) and not n.endswith("_ratio")]
    held = f" ({found.fixed} held for the scale)" if rates else ""
    print(
        f"identified {how}, {found.fs:g} Hz, {found.iterations} iterations, {state}; "
        f"log-likelihood {found.log_likelihood:.1f}{held}"
    )
    print_identified(found.summary())
    print_form(extra)
    if not check.passed:
        warn_data(
            f"the identified car does not explain the data: {'; '.join(check.findings)}; its "
            "parameters are uncertain: check the speed (--speed), the sensors (units, "
            "positions, timing) and the prior vehicle file, or free more of the car"
        )
    if found.at_bounds:
        warn_data(
            f"{', '.join(found.at_bounds)} ended at a bound (a factor 1/3 or 3 on the prior, or a "
            "road level beyond classes A-H): check the prior vehicle file and the sensors"
        )
    print("-> " + ", ".join(str(p) for p in written))
    return 0


def add_parser(subparsers) -> None:
    """Add the ``identify`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "identify",
        help="identify your car (payload, springs, dampers, tyres) from a drive",
        description="Identify a car's parameters from its own drive by maximum likelihood of "
        "the road-augmented model, starting from --vehicle (default the paper's car), or over a "
        "profiled calibration section with --reference. Writes the identified vehicle file OUT "
        "and beside it OUT's .json (each parameter: prior, value, standard error; correlations, "
        "log-likelihood, iterations, converged). Use the file on other drives with roadss "
        "estimate --vehicle OUT --identify none.",
    )
    sensor_options(p)
    p.add_argument(
        "--model", choices=MODEL_NAMES, default="full", help="vehicle model (default: full)"
    )
    vehicle_option(p, "the prior: where the identification starts and what it leaves fixed")
    accelerometer_option(p, "the identification models each there")
    p.add_argument(
        "--free",
        default="all",
        metavar="NAMES",
        help="what to identify: all (default: every mass, spring, damper and tyre rate but "
        "--fix; with --vehicle and the whittle likelihood also the deflections' gains relative "
        "to each other, but those the file's [gains] declares; from the responses alone with "
        "the likelihood auto, the car roadss estimate --identify all finds: its form freed "
        "where the data contradict it, the wheelbase read without --vehicle), payload, or "
        "comma-separated "
        "names (ks_front,cs_rear,payload,...; tyre damping ct_front, ct_rear only by name, "
        "best with --likelihood whittle; the body "
        "accelerometer's position body_acc_x,body_acc_y [m], e.g. all,body_acc_x,body_acc_y; "
        "a channel's gain gain_<channel>: with the car held, or two or more relative to each "
        "other beside the car's parameters; the dampers' friction "
        "friction_front,friction_rear beside other names, searched for the car the drive "
        "contradicts least, e.g. payload,friction_front,friction_rear; the speed channel's "
        "scale speed_scale, by the Whittle likelihood: with --vehicle)",
    )
    p.add_argument(
        "--fix",
        default=None,
        metavar="NAME",
        help="the parameter held for the scale no drive can tell (default the front wheel mass)",
    )
    p.add_argument(
        "--reference",
        metavar="ROAD",
        default=None,
        help="profile of the road driven (distance, left, right in m; front axle at distance 0 "
        "at the first sample): calibration over a known road",
    )
    p.add_argument("--units", choices=UNITS, default=None, help="--reference's elevation unit")
    p.add_argument(
        "--likelihood",
        choices=("auto", "exact", "whittle"),
        default="auto",
        help="exact (time domain, independent wheel roads) or whittle (frequency domain, the "
        "rear wheels following the front wheels' road; constant speed): use whittle to free ix "
        "and iy; auto (the default): whittle where it applies (full and pitch cars with "
        "--vehicle, at a constant speed, no --reference), exact elsewhere",
    )
    p.add_argument("--out", required=True, help="identified vehicle file (.toml) to write")
    p.set_defaults(func=_identify)
