"""Options and helpers that several ``roadss`` commands share.

The parser class, argument types, the profile, vehicle and sensor options, and what the
commands print and warn in common. Nothing here loads NumPy at import: ``roadss.road`` and
``roadss.vehicle`` export their names lazily, so a name is loaded when a command first uses it.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import roadss.road
import roadss.vehicle
from roadss.core.registry import LENGTH_UNITS

__all__ = [
    "UNITS",
    "Parser",
    "accelerometer_option",
    "accelerometer_position",
    "positive_float",
    "positive_int",
    "print_form",
    "print_identified",
    "print_modes",
    "profile_options",
    "read_profile_args",
    "read_sensors",
    "sensor_options",
    "vehicle",
    "vehicle_option",
    "warn_data",
    "warn_implausible_profile",
    "write_run",
]

#: Length units of profile files (the registry's names).
UNITS = tuple(LENGTH_UNITS)

#: Beyond these a profile read as metres is no road: IRI of rough unpaved roads stays near
#: 20 m/km (Sayers' IRI scale); Gd(n0) beyond class H's band.
_MAX_IRI = 50.0


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line on stderr and exit status 2.

    Parameters
    ----------
    *args, **kwargs
        Those of :class:`argparse.ArgumentParser`.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)

    def error(self, message):
        """Print ``prog: error: message`` on stderr and exit with status 2.

        Parameters
        ----------
        message : str
            What is wrong with the arguments.
        """
        self.exit(2, f"{self.prog}: error: {message}\n")


def positive_int(text):
    """An argument that must be a positive integer.

    Parameters
    ----------
    text : str
        The argument as given.

    Returns
    -------
    int
        Its value, at least 1.
    """
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def positive_float(text):
    """An argument that must be a finite positive number.

    Parameters
    ----------
    text : str
        The argument as given.

    Returns
    -------
    float
        Its value, finite and above 0.
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def profile_options(p) -> None:
    """Add a profile file and the options that read it (column, units, speed, resampling).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    p.add_argument(
        "profile",
        help="profile file: ERD, CSV with a header, or text columns "
        "(distance, then elevations; comma or whitespace)",
    )
    p.add_argument(
        "--column",
        action="append",
        default=None,
        metavar="NAME",
        help="elevation column (default: the first; e.g. road_fl of an estimate's files); "
        "repeat it for a left and a right track (--column road_fl --column road_fr)",
    )
    p.add_argument(
        "--units",
        choices=UNITS,
        default=None,
        help="unit of the elevations where the file does not say (default m; ERD files say)",
    )
    p.add_argument(
        "--distance-units",
        choices=UNITS,
        default="m",
        help="unit of a CSV or text file's distance column (default m)",
    )
    p.add_argument(
        "--speed",
        type=positive_float,
        default=None,
        help="m/s: read a record in time (a time column and no distance column, as roadss "
        "simulate's truth.csv) at distance = speed x time",
    )
    p.add_argument(
        "--resample",
        action="store_true",
        help="road classify: accept a non-uniform distance and resample it uniformly (the IRI "
        "needs no resampling)",
    )


def vehicle_option(p, what="") -> None:
    """Add ``--vehicle FILE``, the car of a command.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    what : str
        What the file is for in this command, appended to the help.
    """
    p.add_argument(
        "--vehicle",
        metavar="FILE",
        default=None,
        help="your car as a vehicle file (roadss vehicle template); default the paper's car"
        + (f"; {what}" if what else ""),
    )


def accelerometer_position(text):
    """``[NAME=]X,Y`` as ``(name, (x, y))`` [m]; the name defaults to ``body_acc``.

    Parameters
    ----------
    text : str
        E.g. ``0.4,0.2`` or ``body_acc_2=-1.2,0.7``.

    Returns
    -------
    tuple
        ``(name, (x, y))``.
    """
    name, _, pair = text.rpartition("=")
    try:
        x, y = (float(v) for v in pair.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected [NAME=]X,Y (m from the centre of gravity, forward and left), got {text!r}"
        ) from None
    return (name.strip() or "body_acc"), (x, y)


def accelerometer_option(p, what: str) -> None:
    """Add ``--accelerometer [NAME=]X,Y`` (repeatable): where a body accelerometer sits.

    Parameters
    ----------
    p : argparse.ArgumentParser or argument group
        The command's parser.
    what : str
        What the position does in this command, for the help.
    """
    p.add_argument(
        "--accelerometer",
        type=accelerometer_position,
        action="append",
        default=[],
        metavar="[NAME=]X,Y",
        help="where a body accelerometer sits, m from the centre of gravity, forward and left "
        f"(NAME body_acc unless given, e.g. body_acc_2=-1.2,0.7; repeat): {what}; adds to or "
        "moves the vehicle file's [sensors]",
    )


def read_profile_args(args, path=None, speed=None):
    """Read a command's profile file and the tracks its ``--column`` options name.

    Without ``--column``, a file of one or two tracks gives them all; of more, the first, and a
    warning names it (and the others).

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments: ``profile``, ``column``, ``units``, ``distance_units``.
    path : str, optional
        The file; default ``args.profile``.
    speed : float, optional
        Speed [m/s] at which a record in time (a ``time`` column, no ``distance``) is read.

    Returns
    -------
    profile : roadss.road.files.ProfileData
        The file's contents.
    tracks : dict
        Track name -> elevations: one track, or a left and a right.
    """
    path = args.profile if path is None else path
    profile = roadss.road.read_profile(
        path, units=args.units, distance_units=args.distance_units, speed=speed
    )
    columns = args.column
    if not columns:
        columns = list(profile.names) if len(profile.names) <= 2 else [profile.names[0]]
        if len(profile.names) > 2:
            warn_data(
                f"{path}: reading column {columns[0]}, the first of {', '.join(profile.names)} "
                "(--column NAME chooses one, twice for a left and a right track)"
            )
    if len(columns) > 2:
        raise ValueError(f"--column names {len(columns)} tracks; give one, or a left and a right")
    return profile, {name: profile.track(name) for name in columns}


def warn_data(message: str) -> None:
    """Warn the user about their data (a ``DataWarning``: one line on stderr).

    Parameters
    ----------
    message : str
        The warning.
    """
    from roadss.core.validation import DataWarning  # heavy: validation loads NumPy

    warnings.warn(message, DataWarning, 3)


def vehicle(args, only_full: bool = False):
    """The car of ``--vehicle FILE``, checked against ``--model``.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments: ``vehicle``, ``model`` and, where the command has it, ``method``.
    only_full : bool
        The command has no ``--model``: it takes a full car only (``roadss simulate``).

    Returns
    -------
    roadss.vehicle.files.Vehicle or None
        The car, with the body accelerometers of ``--accelerometer`` where the command has it
        (the paper's car with them without a file); None without either.
    """
    placed = dict(getattr(args, "accelerometer", None) or [])
    if args.vehicle is None:
        if not placed:
            return None
        template = roadss.vehicle.vehicle_template("full" if only_full else args.model)
        return template.with_sensors(placed)
    vehicle = roadss.vehicle.read_vehicle(args.vehicle).with_sensors(placed)
    if only_full and vehicle.model != "full":
        raise ValueError(
            f"--vehicle {args.vehicle} describes a {vehicle.model} car; this command drives a "
            "full car (four wheel tracks): write one with roadss vehicle template --model full "
            "--out car.toml"
        )
    if vehicle.model != args.model:
        raise ValueError(
            f"--vehicle {args.vehicle} describes a {vehicle.model} car; give "
            f"--model {vehicle.model}"
        )
    if not vehicle.linear and getattr(args, "method", None) == "ica":
        warn_data(
            f"{args.vehicle} has nonlinear springs or dampers: ICA uses the linearised car "
            "(roadss vehicle check prints its modes); the Kalman methods (rts, kalman) use the "
            "characteristics"
        )
    return vehicle


def print_modes(name, result) -> None:
    """Print a model's modes: damped and undamped frequency, damping ratio, label.

    Parameters
    ----------
    name : str
        The model's name.
    result : roadss.vehicle.modal.ModalResult
        Its modal analysis.
    """
    print(f"{name} model: {len(result.damped_hz)} modes")
    print(f"{'mode':<5} {'damped Hz':>10} {'undamped Hz':>12} {'zeta':>7}  label")
    for k, label in enumerate(result.mode_labels):
        print(
            f"F{k + 1:<4} {result.damped_hz[k]:10.3f} {result.undamped_hz[k]:12.3f} "
            f"{result.damping_ratio[k]:7.3f}  {label}"
        )


def print_identified(summary) -> None:
    """Print one line per identified parameter: prior, value, standard error, road class.

    Parameters
    ----------
    summary : dict
        An identification's summary, with its ``parameters``, the ``likelihood`` maximised
        and, where the friction was searched, its ``friction``.
    """
    how = {
        "whittle": "the Whittle likelihood: the rear wheels follow the front ones",
        "exact": "the exact likelihood: the four wheels' roads independent",
    }.get(summary.get("likelihood"))
    if how:
        print(f"  by {how}")
    for name, p in summary.get("parameters", {}).items():
        level = (
            f", the road's level: class {roadss.road.class_from_gd(p['value'])}"
            if name == "gd_n0"
            else ""
        )
        change = (  # a position [m] moves, the other parameters scale
            f"{p['value'] - p['prior']:+.3f} m"
            if name.startswith("body_acc")
            else f"x{p['value'] / p['prior']:.3f}{level}"
        )
        print(
            f"  {name:<9} {p['prior']:12.5g} -> {p['value']:12.5g} +- {p['standard_error']:.2g}"
            f"  ({change})"
        )
    search = summary.get("friction")
    for name, value in (search or {}).get("values", {}).items():
        print(
            f"  {name:<9} {value:12.5g} N  (the innovations' deviance least of "
            f"{search['evaluations']} estimates: {search['deviance']:.3g})"
        )


def print_form(extra) -> None:
    """Print what an identification found beyond the car's parameters, one line each.

    Parameters
    ----------
    extra : dict
        An estimator's ``model_form`` (the car's form freed where the data contradicted it)
        and ``wheelbase_read`` (without a vehicle file), where there are any.
    """
    form = extra.get("model_form")
    if form is not None:
        why = (
            "failed its model check"
            if form["findings"]
            else "explained the data less well than with damper friction"
        )
        tried = " | ".join(", ".join(step["freed"]) for step in form["tried"])
        kept = ", ".join(form["kept"]) if form["kept"] else "none: the car alone"
        print(f"  the car alone {why}; its form freed in turn: {tried}; kept: {kept}")
    read = extra.get("wheelbase_read")
    if read is not None:
        deviance = read["deviance"]
        which = "kept" if read["kept"] == "whittle" else "not kept"
        print(
            f"  wheelbase read from the drive: {read['wheelbase']:.3f} m, {which} (the model "
            f"check's deviance {deviance['whittle']:.3g}; {deviance['exact']:.3g} with the "
            "paper's wheelbase)"
        )


def warn_implausible_profile(gd_n0=None, waviness=None, iri=None) -> None:
    """Warn, in one line, about a profile's measures that no road in metres would give.

    Parameters
    ----------
    gd_n0 : float, optional
        The fitted Gd(n0) [m^3].
    waviness : float, optional
        The fitted waviness.
    iri : float, optional
        The IRI [m/km].
    """
    beyond_h = 4 * roadss.road.class_gd_n0("H")  # a class above the top class's geometric mean
    if (gd_n0 is not None and gd_n0 > beyond_h) or (iri is not None and iri > _MAX_IRI):
        what = f"IRI {iri:.4g} m/km" if iri is not None else f"Gd(n0) {gd_n0:.3g} m^3"
        warn_data(f"{what} is beyond any road's: are the elevations in mm? (--units mm)")
    if waviness is not None and not 1.0 <= waviness <= 3.0:
        warn_data(
            f"the PSD falls with waviness {waviness:.2f}, far from ISO 8608's 2: the class "
            "describes random roads, and this profile may not be one (a sine, a step?)"
        )


def sensor_options(p) -> None:
    """Add a drive's file and what :func:`read_sensors` reads it with (map, rate, speed).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    p.add_argument("sensors", help="sensor CSV, or a vehicle log (.mf4, .mdf, .parquet, .csv)")
    p.add_argument(
        "--channels",
        metavar="MAP",
        default=None,
        help="channel map (TOML): which log channel is body_acc, defl_fl, ..., speed, and units",
    )
    p.add_argument(
        "--fs",
        type=positive_float,
        default=None,
        help="rate of a log's common time base, Hz (default: its slowest measured channel's)",
    )
    p.add_argument(
        "--speed",
        type=positive_float,
        help="constant vehicle speed in m/s (default: the file's speed channel; this overrides it)",
    )


def read_sensors(args):
    """Read the sensors of ``args.sensors``: a sensor CSV, or a vehicle log.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments: ``sensors``, ``channels``, ``fs``, ``speed``.

    Returns
    -------
    sensors : roadss.io.sensors.SensorData
        The sensors.
    source : dict or None
        A log's report of what was read from it; None for a sensor CSV.
    """
    source = None
    if args.channels is not None or Path(args.sensors).suffix.lower() != ".csv" or args.fs:
        from roadss.io.logs import read_channel_map, read_log  # heavy: loads NumPy/SciPy

        channels = None if args.channels is None else read_channel_map(args.channels)
        sensors, source = read_log(args.sensors, channels, fs=args.fs)
    else:
        from roadss.io.sensors import read_sensor_csv  # heavy: loads NumPy

        sensors = read_sensor_csv(args.sensors)
    if args.speed is None and sensors.speed is None:
        raise ValueError(f"--speed is required: {args.sensors} has no 'speed' column")
    return sensors, source


def write_run(write, args, pointer: str, **options) -> int:
    """Run a writer of result folders (reproduce, compare); say what it wrote, where, how fast.

    Parameters
    ----------
    write : callable
        ``write(out, quick=..., progress=..., **options)``, returning the files written.
    args : argparse.Namespace
        The command's arguments: ``out``, ``quick``, ``quiet``.
    pointer : str
        Where to start reading the results, printed after the count.
    **options
        Further arguments of ``write``.

    Returns
    -------
    int
        The exit status, 0.
    """
    t0 = time.perf_counter()
    written = write(args.out, quick=args.quick, progress=not args.quiet, **options)
    print(
        f"wrote {len(written)} files to {args.out}/ in {time.perf_counter() - t0:.0f} s ({pointer})"
    )
    return 0
