"""``roadss simulate``: a drive of your car, as a sensor CSV and the true road."""

from __future__ import annotations

import argparse

import roadss.road
from roadss.cli.options import (
    UNITS,
    accelerometer_option,
    positive_float,
    positive_int,
    read_profile_args,
    vehicle,
    vehicle_option,
)
from roadss.core.registry import ROAD_CLASSES

__all__ = ["add_parser"]


def _fleet(args) -> int:
    """Simulate a fleet over ``--network`` or a synthetic one; write its folder."""
    from roadss.network.fleet import simulate_fleet  # heavy: loads NumPy/SciPy/shapely
    from roadss.network.roads import read_network  # heavy: loads NumPy/shapely/pyproj

    network = None
    if args.network is not None:
        if args.synthetic is not None:
            raise ValueError("give --network or --synthetic KM, not both")
        network = read_network(args.network, id_field=args.id_field)
    fleet = simulate_fleet(
        args.out,
        network=network,
        km=20.0 if args.synthetic is None else args.synthetic,
        n_vehicles=args.vehicles,
        n_drives=args.drives,
        n_periods=args.periods,
        random_state=args.seed,
        fs=args.fs,
        snr_db=args.snr_db,
        gps_rate=args.gps_rate,
        gps_sigma=args.gps_sigma,
    )
    km = fleet.network.lengths.sum() / 1000
    print(
        f"{len(fleet.manifest)} drives of {len(fleet.vehicles)} cars over {km:.1f} km of road, "
        f"{args.periods} period(s) -> {args.out}/manifest.csv (the truth: {args.out}/truth.gpkg)"
    )
    return 0


def _simulate(args) -> int:
    """Simulate a full car over ``--class`` or ``--road``; write sensors.csv and truth.csv."""
    if args.what == "fleet":
        return _fleet(args)
    fleet_only = [o for o in ("network", "synthetic") if getattr(args, o) is not None]
    if fleet_only:
        raise ValueError(f"--{fleet_only[0]} is an option of roadss simulate fleet")
    from roadss.simulation.drives import simulate_drive  # heavy: loads NumPy/SciPy/control
    from roadss.simulation.sensor_effects import SensorEffects  # heavy: loads NumPy

    args.model = "full"
    road_class = args.road_class or "C"
    tracks = None
    if args.road is not None:
        profile, named = read_profile_args(args, args.road)
        distance = profile.distance - profile.distance[0]
        left, right = (list(named.values()) * 2)[:2]  # one track drives both
        tracks = (roadss.road.RoadProfile(distance, left), roadss.road.RoadProfile(distance, right))
    car = vehicle(args, only_full=True)
    placed = {} if car is None else dict(car.sensors)
    effects = SensorEffects(
        accelerometer=placed.pop("body_acc", (0.0, 0.0)),
        speed_scale=args.speed_scale,
        delays=dict(args.delay),
        gains={**({} if car is None else car.gains), **dict(args.gain)},
        accelerometers=placed,
        gyros=args.gyros,
        wheel_accelerometers=args.wheel_accelerometers,
    )
    drive = simulate_drive(
        car,
        road_class=road_class,
        seed=args.seed,
        tracks=tracks,
        speed=args.speed,
        duration=args.duration,
        fs=args.fs,
        snr_db=args.snr_db,
        settle=args.settle,
        effects=None if effects.none else effects,
        lift_off=args.lift_off,
    )
    written = drive.write(args.out)
    road = f"--road {args.road}" if tracks is not None else f"class {road_class}"
    noise = "clean" if args.snr_db is None else f"SNR {args.snr_db:g} dB"
    print(
        f"{drive.sensors.time[-1]:.1f} s at {args.speed:g} m/s over {road}, {args.fs:g} Hz, "
        f"{noise} (after a {args.settle:g} s run-up)"
    )
    if drive.tyre_forces is not None:
        lifted = (drive.tyre_forces <= 0).mean(axis=1)
        print(
            "wheels off the road: "
            + ", ".join(f"{c} {100 * f:.2g} %" for c, f in zip(("fl", "fr", "rl", "rr"), lifted))
            + " of the samples"
        )
    print("-> " + ", ".join(str(p) for p in written))
    return 0


def _assignment(text):
    """``CHANNEL=NUMBER`` as a pair."""
    name, _, value = text.partition("=")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected CHANNEL=NUMBER, got {text!r}") from None


def add_parser(subparsers) -> None:
    """Add the ``simulate`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "simulate",
        help="simulate a drive of your car: sensor CSV and true road, as test data",
        description="Simulate a full car (your vehicle file, nonlinear parts included) driving "
        "over an ISO 8608 road or a measured profile. Writes DIR/sensors.csv (time, body_acc, "
        "defl_fl, defl_fr, defl_rl, defl_rr: what roadss estimate reads) and DIR/truth.csv "
        "(time, road_fl, road_fr, road_rl, road_rr). A run-up (--settle) is simulated and "
        "dropped, so the record starts in steady state. roadss simulate fleet: many cars "
        "(random parameters, some bilinear, some loaded) driving many routes over a network "
        "(yours or a synthetic one) with GPS, over periods in which some sections deteriorate; "
        "writes DIR/manifest.csv for roadss map build, the network, the cars' vehicle files "
        "and the truth (DIR/truth.gpkg: each segment's true IRI per direction and period).",
    )
    p.add_argument(
        "what",
        nargs="?",
        choices=("drive", "fleet"),
        default="drive",
        help="drive (default): one drive of your car; fleet: many drives of many cars over a "
        "road network with GPS, and the truth (a manifest for roadss map build)",
    )
    vehicle_option(p)
    road = p.add_mutually_exclusive_group()
    road.add_argument(
        "--class",
        dest="road_class",
        choices=ROAD_CLASSES,
        # None, read as C: argparse sees --class beside --road only when its value is not the
        # default's own object, and main(["simulate", "--class", "C", ...]) passes that object
        default=None,
        help="ISO class of a random road (default C)",
    )
    road.add_argument(
        "--road",
        metavar="FILE",
        default=None,
        help="measured profile (ERD, CSV, text columns, as roadss iri reads): distance and "
        "one elevation column (both tracks) or two (left, right); its first settle x speed "
        "metres are the run-up",
    )
    p.add_argument("--seed", type=int, default=1, help="road and noise seed (default 1)")
    p.add_argument(
        "--column", action="append", default=None, metavar="NAME", help="--road's track column(s)"
    )
    p.add_argument("--units", choices=UNITS, default=None, help="--road's elevation unit")
    p.add_argument(
        "--distance-units", choices=UNITS, default="m", help="--road's distance unit (default m)"
    )
    p.add_argument("--speed", type=positive_float, default=15.0, help="m/s (default 15)")
    p.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        help="record length in s after the run-up (default 60, or all of --road)",
    )
    p.add_argument("--fs", type=positive_float, default=500.0, help="sample rate, Hz (default 500)")
    p.add_argument(
        "--snr-db",
        type=float,
        default=None,
        help="sensor noise on every channel, dB (default none)",
    )
    p.add_argument(
        "--settle", type=float, default=3.0, help="run-up simulated and dropped, s (default 3)"
    )
    sensors = p.add_argument_group("what the sensors get wrong (roadss simulate drive)")
    accelerometer_option(
        sensors,
        "the drive writes each as a column (body_acc at 0,0 unless given)",
    )
    sensors.add_argument(
        "--gyros", action="store_true", help="write the gyros' pitch_rate and roll_rate, rad/s"
    )
    sensors.add_argument(
        "--wheel-accelerometers",
        action="store_true",
        help="write wheel_acc_fl ... wheel_acc_rr, m/s^2 (a car without tyre damping)",
    )
    sensors.add_argument(
        "--speed-scale",
        type=positive_float,
        default=None,
        help="write a speed column reading this times the true speed (e.g. 1.015)",
    )
    sensors.add_argument(
        "--delay",
        type=_assignment,
        action="append",
        default=[],
        metavar="CHANNEL=S",
        help="a channel this many seconds late (repeat; e.g. defl_fl=0.004)",
    )
    sensors.add_argument(
        "--gain",
        type=_assignment,
        action="append",
        default=[],
        metavar="CHANNEL=F",
        help="a channel's gain off by this factor (repeat; e.g. defl_rr=1.03); it replaces "
        "that channel's gain in the vehicle file's [gains], which the other channels keep",
    )
    tyres = p.add_argument_group(
        "the tyres (roadss simulate drive; footprints: the vehicle file's tyre_contact_* keys)"
    )
    tyres.add_argument(
        "--lift-off",
        action="store_true",
        help="unilateral tyres: a tyre's force never pulls, its wheel leaves the road instead "
        "(default: linear tyres that hold on to the road)",
    )
    fleet = p.add_argument_group("fleet")
    fleet.add_argument(
        "--network", metavar="FILE", default=None, help="roads (GeoJSON, GeoPackage, Shapefile)"
    )
    fleet.add_argument("--id-field", default="id", help="--network's road id field (default id)")
    fleet.add_argument(
        "--synthetic",
        metavar="KM",
        type=positive_float,
        default=None,
        help="a synthetic network of this many km (default 20, without --network)",
    )
    fleet.add_argument("--vehicles", type=positive_int, default=10, help="cars (default 10)")
    fleet.add_argument("--drives", type=positive_int, default=300, help="drives (default 300)")
    fleet.add_argument("--periods", type=positive_int, default=2, help="months (default 2)")
    fleet.add_argument(
        "--gps-rate", type=positive_float, default=1.0, help="GPS fixes per s (default 1)"
    )
    fleet.add_argument(
        "--gps-sigma", type=positive_float, default=3.0, help="GPS noise per axis, m (default 3)"
    )
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_simulate)
