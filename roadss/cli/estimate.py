"""``roadss estimate``: the road from a sensor CSV or a vehicle log."""

from __future__ import annotations

import dataclasses

import roadss.road
from roadss.cli.options import (
    accelerometer_option,
    positive_float,
    print_identified,
    read_sensors,
    sensor_options,
    vehicle,
    vehicle_option,
    warn_data,
)
from roadss.core.registry import IDENTIFY, METHODS, MODEL_NAMES

__all__ = ["add_parser"]

_SWITCH = {"auto": "auto", "on": True, "off": False}


def _estimate(args) -> int:
    """Estimate the road of a drive, write its files and print its summary."""
    from roadss.workflows.pipeline import estimate_road  # heavy: loads NumPy/SciPy/control

    sensors, source = read_sensors(args)
    est = estimate_road(
        sensors,
        args.speed,
        model=args.model,
        method=args.method,
        identify=args.identify,
        segment_length=args.segment,
        flip=args.flip,
        check_signs=not args.no_sign_check,
        vehicle=vehicle(args),
        correct_speed=_SWITCH[args.speed_correction],
        correct_delays=_SWITCH[args.delay_correction],
    )
    if source is not None:
        est = dataclasses.replace(est, source=source)
    written = est.write(args.out, format=args.format)
    s = est.summary()
    speed = (
        f"{s['speed']:.1f} m/s"
        if s["speed_min"] == s["speed_max"]
        else f"{s['speed_min']:.1f}-{s['speed_max']:.1f} m/s"
    )
    roads = "the road" if len(est.road_names) == 1 else f"the {len(est.road_names)} roads together"
    print(
        f"{args.method} on the {args.model} model, {s['distance_m']:.0f} m at {speed}, "
        f"{s['elapsed_s']:.2f} s: class {s['road_class']} of {roads} "
        f"(Gd(n0) = {s['gd_n0'] * 1e6:.0f}e-6 m^3)"
    )
    if "identified" in s:
        found = s["identified"]
        names = [*found.get("parameters", {}), *found.get("friction", {}).get("values", {})]
        print(f"identified from the drive ({', '.join(names)}):")
        print_identified(s["identified"])
        _check_level(s)
    for name in est.road_names:
        print(f"  {name:<11} IRI {s['iri_per_road'][name]:6.2f} m/km  ({s['roads'][name]})")
    for axle, pair in s["track_pairs"].items():
        print(
            f"  {axle}: MRI {pair['mri']:.2f} m/km, HRI {pair['hri']:.2f} m/km "
            f"({pair['left']} and {pair['right']})"
        )
    print("-> " + ", ".join(str(p) for p in written))
    return 0


def _check_level(summary) -> None:
    """Warn when the identified road level's class is not the estimated profile's class.

    The identification fits the road's level with the car; the class is fitted to the profile
    that car then estimates. A car that explains the drive gives both the same level (to the
    band each is fitted over); a class apart, the identified car does not explain the drive.
    """
    level = summary["identified"].get("parameters", {}).get("gd_n0")
    if level is None or summary["road_class"] is None:
        return
    identified = roadss.road.class_from_gd(level["value"])
    if identified != summary["road_class"]:
        warn_data(
            f"the identified road level Gd(n0) = {level['value'] * 1e6:.0f}e-6 m^3 is class "
            f"{identified}, the estimated profile class {summary['road_class']}: the identified "
            "car does not explain the drive; describe the car (--vehicle) or identify more of it "
            "(--identify all), and read the class with care"
        )


def add_parser(subparsers) -> None:
    """Add the ``estimate`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "estimate",
        help="estimate the road from a sensor CSV or a vehicle log (MDF4, Parquet)",
        description="Estimate the road profile from full-car sensor data (CSV columns time, "
        "body_acc, defl_fl, defl_fr, defl_rl, defl_rr; optional pitch_acc, roll_acc, "
        "wheel_acc_*, speed; without deflection sensors, the four wheel_acc_* instead, full model "
        "only), or a vehicle log (MDF4 .mf4, Parquet, CSV) with its own channel names, units "
        "and rates through --channels map.toml. Writes DIR/profile.csv, "
        "DIR/profile_distance.csv, DIR/summary.json, DIR/profile.erd and DIR/report.png, on the "
        "input's time base.",
    )
    sensor_options(p)
    p.add_argument(
        "--format",
        choices=("csv", "parquet"),
        default="csv",
        help="format of profile and profile_distance (default csv)",
    )
    p.add_argument(
        "--model", choices=MODEL_NAMES, default="full", help="vehicle model (default: full)"
    )
    p.add_argument(
        "--method",
        choices=list(METHODS),
        default="rts",
        help="ICA (the paper), Kalman filter, or RTS smoother (default)",
    )
    p.add_argument(
        "--identify",
        default=None,
        metavar="|".join(IDENTIFY) + "|NAMES",
        help="Kalman methods: identify from the drive first (maximum likelihood): nothing, the "
        "payload (default: sprung mass and inertias), all (every mass, spring, damper and "
        "tyre rate but the front wheel mass; with --vehicle, the deflections' gains relative "
        "to each other too; where the data contradict that car, what nothing "
        "declares of its form too: the body accelerometer's position, then the dampers' "
        "friction), or comma-separated names (roadss identify "
        "--free; body_acc_x,body_acc_y: the body accelerometer's position, e.g. "
        "all,body_acc_x,body_acc_y; gain_<channel>: a channel's gain, e.g. "
        "gain_defl_fl,gain_defl_rr, beside the car's parameters two or more relative to each "
        "other; friction_front,friction_rear: the dampers' friction, "
        "searched for the estimate the model contradicts least, e.g. "
        "payload,friction_front,friction_rear); ignored default for ica",
    )
    p.add_argument(
        "--payload-search",
        action="store_const",
        dest="identify",
        const="payload",
        help="the same as --identify payload",
    )
    p.add_argument(
        "--segment",
        type=positive_float,
        default=100.0,
        help="segment length in m of the per-segment IRI in summary.json (default 100)",
    )
    p.add_argument(
        "--flip",
        action="append",
        default=[],
        metavar="CHANNEL",
        help="negate a channel whose sign is the opposite of the convention (repeat for several; "
        "e.g. the four defl_* of compression-positive sensors)",
    )
    vehicle_option(p)
    accelerometer_option(p, "the estimate reads each there")
    p.add_argument(
        "--no-sign-check",
        action="store_true",
        help="skip the sign check: neither refuse channels whose sign the model finds flipped "
        "nor re-check a --flip against the data (magnitudes, units, layout and speed are "
        "still checked)",
    )
    for name, what in (
        (
            "--speed-correction",
            "scale the speed by the one the wheelbase delay of the estimated roads measures "
            "when they differ by 0.3 %% or more",
        ),
        (
            "--delay-correction",
            "full model: find each channel's delay against body_acc by the car's model and "
            "shift the channels out of step back first",
        ),
    ):
        p.add_argument(
            name,
            choices=tuple(_SWITCH),
            default="auto",
            help=f"Kalman methods: {what}: auto (default) when the car is described "
            "(--vehicle), on, or off; summary.json says what was read",
        )
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_estimate)
