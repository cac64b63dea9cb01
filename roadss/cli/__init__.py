"""The ``roadss`` command: parses arguments, calls the library, prints results."""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings

import numpy as np

from roadss import __version__
from roadss.core.registry import (
    CLASS_CONVENTIONS,
    GENERATORS,
    IDENTIFY,
    METHODS,
    MODEL_NAMES,
    ROAD_AMPLITUDES,
    ROAD_CLASSES,
)
from roadss.road.files import UNITS


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _vehicle(args):
    """The car of ``--vehicle FILE``, checked against ``--model`` (None without a file)."""
    if args.vehicle is None:
        return None
    from roadss.vehicle import read_vehicle

    vehicle = read_vehicle(args.vehicle)
    if vehicle.model != args.model:
        raise ValueError(
            f"--vehicle {args.vehicle} describes a {vehicle.model} car; give "
            f"--model {vehicle.model}"
        )
    if not vehicle.linear and getattr(args, "method", None) == "ica":
        from roadss.core.validation import DataWarning

        warnings.warn(
            f"{args.vehicle} has nonlinear springs or dampers: ICA uses the linearised car "
            "(mean rates); the Kalman methods (rts, kalman) use the characteristics",
            DataWarning,
            2,
        )
    return vehicle


def _vehicle_params(args):
    """The parameters of ``--vehicle FILE``'s linearised car (None without a file)."""
    vehicle = _vehicle(args)
    return None if vehicle is None else vehicle.params()


def _print_modes(name, result) -> None:
    print(f"{name} model: {len(result.damped_hz)} modes")
    print(f"{'mode':<5} {'damped Hz':>10} {'undamped Hz':>12} {'zeta':>7}  label")
    for k, label in enumerate(result.mode_labels):
        print(
            f"F{k + 1:<4} {result.damped_hz[k]:10.3f} {result.undamped_hz[k]:12.3f} "
            f"{result.damping_ratio[k]:7.3f}  {label}"
        )


def _cmd_vehicle_template(args) -> int:
    from roadss.vehicle import vehicle_template

    vehicle_template(args.model).write(args.out)
    print(
        f"{args.out}: the paper's {args.model} car; edit it, then roadss vehicle check {args.out}"
    )
    return 0


def _cmd_vehicle_check(args) -> int:
    from roadss.vehicle import build_model, modal_analysis, read_vehicle

    vehicle = read_vehicle(args.file)
    kind = (
        "linear" if vehicle.linear else "nonlinear springs or dampers; modes of the linearised car"
    )
    print(f"{args.file}: a valid {vehicle.model} car ({kind})")
    _print_modes(vehicle.model, modal_analysis(build_model(vehicle.model, vehicle.params())))
    return 0


def _cmd_modal(args) -> int:
    from roadss.vehicle import build_model, modal_analysis

    result = modal_analysis(build_model(args.model, _vehicle_params(args)))
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    _print_modes(args.model, result)
    return 0


def _write_run(write, args, pointer: str, **options) -> int:
    """Run a writer of result folders (reproduce, compare); say what it wrote, where, how fast."""
    import time

    t0 = time.perf_counter()
    written = write(args.out, quick=args.quick, progress=not args.quiet, **options)
    print(
        f"wrote {len(written)} files to {args.out}/ in {time.perf_counter() - t0:.0f} s ({pointer})"
    )
    return 0


def _cmd_reproduce(args) -> int:
    from roadss.workflows.reproduction import reproduce

    return _write_run(
        reproduce, args, f"summary: {args.out}/README.md, Table 4: {args.out}/table4.md"
    )


def _cmd_road_generate(args) -> int:
    from roadss.road import generate_road

    profile = generate_road(
        args.road_class,
        args.length,
        args.dx,
        random_state=args.seed,
        method=args.method,
        convention=args.convention,
        amplitudes=args.amplitudes,
    )
    if str(args.out).lower().endswith(".erd"):
        from roadss.road.files import write_erd

        write_erd(
            args.out,
            profile.dx,
            {"profile": profile.elevation},
            title=f"ISO 8608 class {args.road_class}, {args.method}",
        )
    else:
        profile.to_csv(args.out)
    print(
        f"{args.out}: class {args.road_class} ({args.convention}), {profile.distance.size} "
        "samples, "
        f"rms {np.std(profile.elevation) * 1e3:.2f} mm"
    )
    return 0


#: Beyond these a profile read as metres is no road: IRI of rough unpaved roads stays near
#: 20 m/km (Sayers' IRI scale); Gd(n0) beyond class H's band.
_MAX_IRI = 50.0


def _warn_implausible_profile(gd_n0=None, waviness=None, iri=None) -> None:
    """Warn, in one line, about a profile's measures that no road in metres would give."""
    from roadss.core.validation import DataWarning
    from roadss.road.iso8608 import class_gd_n0

    beyond_h = 4 * class_gd_n0("H")  # a class above the top class's geometric mean
    if (gd_n0 is not None and gd_n0 > beyond_h) or (iri is not None and iri > _MAX_IRI):
        what = f"IRI {iri:.4g} m/km" if iri is not None else f"Gd(n0) {gd_n0:.3g} m^3"
        warnings.warn(
            f"{what} is beyond any road's: are the elevations in mm (use m)?", DataWarning, 2
        )
    if waviness is not None and not 1.0 <= waviness <= 3.0:
        warnings.warn(
            f"the PSD falls with waviness {waviness:.2f}, far from ISO 8608's 2: the class "
            "describes random roads, and this profile may not be one (a sine, a step?)",
            DataWarning,
            2,
        )


def _cmd_road_classify(args) -> int:
    from roadss.road import classify_road
    from roadss.road.distance import to_uniform_distance

    profile, tracks = _read_profile_args(args)
    if not profile.uniform and not args.resample:
        raise ValueError(
            f"distance in {args.profile!r} must increase with a uniform step for the "
            "class fit (--resample interpolates a non-uniform one)"
        )
    fits = {}
    for name, z in tracks.items():
        grid, z = to_uniform_distance(profile.distance, z)
        fits[name] = fit = classify_road(z, grid[1] - grid[0], convention=args.convention)
        _warn_implausible_profile(gd_n0=fit.gd_n0, waviness=fit.waviness)
    if args.json:
        out = {n: f.to_dict() for n, f in fits.items()}
        print(json.dumps(next(iter(out.values())) if len(out) == 1 else out, indent=2))
        return 0
    for name, fit in fits.items():
        label = f"{name}: " if len(fits) > 1 else ""
        print(
            f"{label}class {fit.road_class}: Gd(n0) = {fit.gd_n0 * 1e6:.1f}e-6 m^3, waviness "
            f"{fit.waviness:.2f} (fit over {fit.band[0]:.3g}-{fit.band[1]:.3g} cycles/m)"
        )
    return 0


def _read_sensors(args):
    """The sensors of ``args.sensors`` (a sensor CSV or a vehicle log) and the log's report."""
    from pathlib import Path

    from roadss.io.sensors import read_sensor_csv

    source = None
    if args.channels is not None or Path(args.sensors).suffix.lower() != ".csv" or args.fs:
        from roadss.io.logs import read_channel_map, read_log

        channels = None if args.channels is None else read_channel_map(args.channels)
        sensors, source = read_log(args.sensors, channels, fs=args.fs)
    else:
        sensors = read_sensor_csv(args.sensors)
    if args.speed is None and sensors.speed is None:
        raise ValueError(f"--speed is required: {args.sensors} has no 'speed' column")
    return sensors, source


def _print_identified(summary) -> None:
    """One line per identified parameter: prior, value, standard error."""
    for name, p in summary["parameters"].items():
        print(
            f"  {name:<9} {p['prior']:12.5g} -> {p['value']:12.5g} +- {p['standard_error']:.2g}"
            f"  (x{p['value'] / p['prior']:.3f})"
        )


def _cmd_estimate(args) -> int:
    import dataclasses

    from roadss.workflows.pipeline import estimate_road

    sensors, source = _read_sensors(args)
    est = estimate_road(
        sensors,
        args.speed,
        model=args.model,
        method=args.method,
        identify=args.identify,
        segment_length=args.segment,
        flip=args.flip,
        check_signs=not args.no_sign_check,
        vehicle=_vehicle(args),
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
        print(f"identified from the drive ({', '.join(s['identified']['parameters'])}):")
        _print_identified(s["identified"])
    for name in est.road_names:
        print(f"  {name:<11} IRI {s['iri_per_road'][name]:6.2f} m/km  ({s['roads'][name]})")
    for axle, pair in s["track_pairs"].items():
        print(
            f"  {axle}: MRI {pair['mri']:.2f} m/km, HRI {pair['hri']:.2f} m/km "
            f"({pair['left']} and {pair['right']})"
        )
    print("-> " + ", ".join(str(p) for p in written))
    return 0


def _cmd_identify(args) -> int:
    from roadss.estimate.sensor_checks import check_units
    from roadss.identify import identify_vehicle
    from roadss.io.sensors import observation_set

    sensors, _ = _read_sensors(args)
    check_units(sensors)
    reference = None
    if args.reference is not None:
        from roadss.road.files import read_profile

        reference = read_profile(args.reference, units=args.units)
    speed = args.speed if args.speed is not None else sensors.speed
    found = identify_vehicle(
        observation_set(sensors, args.model),
        speed,
        _vehicle(args),
        free=args.free,
        fixed=args.fix,
        reference=reference,
        likelihood=args.likelihood,
    )
    written = found.write(args.out)
    how = "with the reference road" if reference is not None else "from the responses alone"
    state = "converged" if found.converged else "NOT converged"
    print(
        f"identified {how}, {found.fs:g} Hz, {found.iterations} iterations, {state}; "
        f"log-likelihood {found.log_likelihood:.1f} ({found.fixed} held for the scale)"
    )
    _print_identified(found.summary())
    if found.at_bounds:
        from roadss.core.validation import DataWarning

        warnings.warn(
            f"{', '.join(found.at_bounds)} ended at a bound (a factor 1/3 or 3 on the prior, or a "
            "road level beyond classes A-H): check the prior vehicle file and the sensors",
            DataWarning,
            2,
        )
    print("-> " + ", ".join(str(p) for p in written))
    return 0


def _cmd_simulate(args) -> int:
    from roadss.simulation.drives import simulate_drive

    args.model = "full"
    tracks = None
    if args.road is not None:
        from roadss.road import RoadProfile

        profile, named = _read_profile_args(args, args.road)
        distance = profile.distance - profile.distance[0]
        left, right = (list(named.values()) * 2)[:2]  # one track drives both
        tracks = (RoadProfile(distance, left), RoadProfile(distance, right))
    drive = simulate_drive(
        _vehicle(args),
        road_class=args.road_class,
        seed=args.seed,
        tracks=tracks,
        speed=args.speed,
        duration=args.duration,
        fs=args.fs,
        snr_db=args.snr_db,
        settle=args.settle,
    )
    written = drive.write(args.out)
    road = f"--road {args.road}" if tracks is not None else f"class {args.road_class}"
    noise = "clean" if args.snr_db is None else f"SNR {args.snr_db:g} dB"
    print(
        f"{drive.sensors.time[-1]:.1f} s at {args.speed:g} m/s over {road}, {args.fs:g} Hz, "
        f"{noise} (after a {args.settle:g} s run-up)"
    )
    print("-> " + ", ".join(str(p) for p in written))
    return 0


def _cmd_compare(args) -> int:
    from roadss.workflows.comparison import write_comparison

    args.model = "full"
    return _write_run(
        write_comparison,
        args,
        f"headline: {args.out}/compare_headline.md",
        vehicle=_vehicle(args),
    )


def _cmd_iri(args) -> int:
    from roadss.road import iri, track_pair_iri

    profile, tracks = _read_profile_args(args)
    options = dict(distance=profile.distance, segment_length=args.segment, start=args.start)
    length = profile.distance[-1] - profile.distance[0]
    if len(tracks) == 2:
        (left, zl), (right, zr) = tracks.items()
        pair = track_pair_iri(zl, zr, **options)
        _warn_implausible_profile(iri=max(pair.left.iri, pair.right.iri))
        if args.json:
            print(json.dumps({"left": left, "right": right, **pair.to_dict()}, indent=2))
            return 0
        print(
            f"{left} IRI {pair.left.iri:.3f}, {right} IRI {pair.right.iri:.3f}, "
            f"MRI {pair.mri:.3f}, HRI {pair.hri:.3f} m/km over {length:.1f} m"
        )
        print(f"  {'start':>9}   {'end':>9}   {left[:11]:>11} {right[:11]:>11}      MRI      HRI")
        for seg in pair.to_dict()["segments"]:
            print(
                f"  {seg['start']:9.1f} - {seg['end']:9.1f} m {seg['iri_left']:11.3f} "
                f"{seg['iri_right']:11.3f} {seg['mri']:8.3f} {seg['hri']:8.3f}"
            )
        return 0
    ((name, z),) = tracks.items()
    result = iri(z, **options)
    _warn_implausible_profile(iri=result.iri)
    if args.json:
        print(json.dumps({"column": name, **result.to_dict()}, indent=2))
        return 0
    print(f"IRI {result.iri:.3f} m/km over {length:.1f} m")
    for seg in result.segments:
        print(f"  {seg['start']:9.1f} - {seg['end']:9.1f} m   {seg['iri']:7.3f} m/km")
    return 0


def _cmd_study(args) -> int:
    from roadss.workflows.study import load_study, run_study

    cfg = load_study(args.config)
    address = args.address
    if args.scheduler == "dask" and address is None:
        raise ValueError("--scheduler dask needs --address tcp://host:port")
    try:
        counts = run_study(
            cfg,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            address=address,
            progress=not args.quiet,
        )
    except KeyboardInterrupt:
        from roadss.workflows.study import read_results

        print(
            f"roadss study: interrupted; {len(read_results(args.out))} scenarios are saved "
            f"in {args.out}/results.jsonl, "
            "rerun the same command to finish",
            file=sys.stderr,
        )
        return 130
    print(
        f"{counts['run']} scenarios run ({counts['errors']} with errors), "
        f"{counts['already_done']} already done, "
        f"{counts['total']} in the study -> {args.out}/results.jsonl"
    )
    return 0


def _cmd_study_report(args) -> int:
    from roadss.workflows.study import study_report

    for path in study_report(args.folder):
        print(path)
    return 0


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _profile_options(p) -> None:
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
        "give two for a left and a right track",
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
        "--resample",
        action="store_true",
        help="road classify: accept a non-uniform distance and resample it uniformly (the IRI "
        "needs no resampling)",
    )


def _vehicle_option(p, what="") -> None:
    p.add_argument(
        "--vehicle",
        metavar="FILE",
        default=None,
        help="your car as a vehicle file (roadss vehicle template); default the paper's car"
        + (f"; {what}" if what else ""),
    )


def _read_profile_args(args, path=None):
    """The profile file of a command (``path``, default ``args.profile``) and the tracks it
    names (one, or a left and a right)."""
    from roadss.road.files import read_profile

    path = args.profile if path is None else path
    profile = read_profile(path, units=args.units, distance_units=args.distance_units)
    columns = args.column or (
        list(profile.names) if len(profile.names) == 2 else [profile.names[0]]
    )
    if len(columns) > 2:
        raise ValueError(f"--column names {len(columns)} tracks; give one, or a left and a right")
    return profile, {name: profile.track(name) for name in columns}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``roadss`` command."""
    from roadss.workflows.study import SCHEDULERS

    parser = _Parser(prog="roadss", description="Road profile estimation from vehicle responses.")
    parser.add_argument("--version", action="version", version=f"roadss {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, metavar="COMMAND"
    )

    p = sub.add_parser(
        "modal",
        help="natural frequencies, damping and mode labels of a model",
        description="Modal analysis of one vehicle model (the paper's Table 2).",
    )
    p.add_argument(
        "--model", choices=MODEL_NAMES, default="full", help="vehicle model (default: full)"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    _vehicle_option(p)
    p.set_defaults(func=_cmd_modal)

    vehicle = sub.add_parser(
        "vehicle",
        help="write or check a vehicle file (TOML)",
        description="Vehicle files: the model, masses, springs, dampers, tyres and geometry of "
        "your car (see docs: Your own vehicle).",
    )
    vehicle_sub = vehicle.add_subparsers(
        dest="road_command", required=True, parser_class=_Parser, metavar="ACTION"
    )
    p = vehicle_sub.add_parser(
        "template", help="write the paper's car as a commented vehicle file to edit"
    )
    p.add_argument("--model", choices=MODEL_NAMES, default="full", help="model (default: full)")
    p.add_argument("--out", required=True, help="output TOML file")
    p.set_defaults(func=_cmd_vehicle_template)
    p = vehicle_sub.add_parser(
        "check", help="validate a vehicle file and print the modes of its linearised car"
    )
    p.add_argument("file", help="vehicle TOML file")
    p.set_defaults(func=_cmd_vehicle_check)

    road = sub.add_parser(
        "road",
        help="generate or classify ISO 8608 road profiles",
        description="ISO 8608 random road profiles (CSV columns distance,elevation in m).",
    )
    road_sub = road.add_subparsers(
        dest="road_command", required=True, parser_class=_Parser, metavar="ACTION"
    )
    p = road_sub.add_parser(
        "generate",
        help="write a random profile of a class",
        description="Random ISO 8608 profile, written as distance,elevation (m).",
    )
    p.add_argument(
        "--class", dest="road_class", required=True, choices=ROAD_CLASSES, help="road class"
    )
    p.add_argument(
        "--length", type=_positive_float, default=1000.0, help="profile length in m (default 1000)"
    )
    p.add_argument(
        "--dx", type=_positive_float, default=0.05, help="sample spacing in m (default 0.05)"
    )
    p.add_argument("--seed", type=int, default=None, help="random seed (default: fresh randomness)")
    p.add_argument(
        "--method",
        choices=GENERATORS,
        default="spectral",
        help="spectral synthesis, ISO shaping filter, or the paper's literal Eq. 10 "
        "(default: spectral)",
    )
    p.add_argument(
        "--convention",
        choices=CLASS_CONVENTIONS,
        default="iso",
        help="class values: ISO 8608 Gd(n0) or the paper's Table 1 (default: iso)",
    )
    p.add_argument(
        "--amplitudes",
        choices=ROAD_AMPLITUDES,
        default="fixed",
        help="spectral synthesis: every harmonic at the ISO level, or Rayleigh amplitudes (a "
        "Gaussian process realisation, whose rms varies with the seed) (default: fixed)",
    )
    p.add_argument("--out", required=True, help="output file: CSV, or ERD when it ends in .erd")
    p.set_defaults(func=_cmd_road_generate)
    p = road_sub.add_parser(
        "classify",
        help="ISO class of a profile file",
        description="Fit Gd(n0) (w = 2) over 0.011-2.83 cycles/m and name the class.",
    )
    _profile_options(p)
    p.add_argument(
        "--convention",
        choices=CLASS_CONVENTIONS,
        default="iso",
        help="class values: ISO 8608 Gd(n0) or the paper's Table 1 (default: iso)",
    )
    p.add_argument("--json", action="store_true", help="print JSON (road_class, gd_n0, waviness)")
    p.set_defaults(func=_cmd_road_classify)

    p = sub.add_parser(
        "iri",
        help="International Roughness Index of a profile file",
        description="IRI (ASTM E1926, golden car at 80 km/h, 250 mm moving average) of a profile "
        "(ERD, CSV or text columns; any sampling, no resampling), whole and per segment; with two "
        "tracks also MRI (their mean IRI) and HRI (the IRI of their mean).",
    )
    _profile_options(p)
    p.add_argument(
        "--start",
        choices=("continuous", "segment"),
        default="continuous",
        help="continuous: one run from the first 11 m's slope (ASTM E1926); segment: each "
        "segment run on its own (default: continuous)",
    )
    p.add_argument(
        "--segment", type=_positive_float, default=100.0, help="segment length in m (default 100)"
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print JSON (iri or iri_left, iri_right, mri, hri; segments)",
    )
    p.set_defaults(func=_cmd_iri)

    p = sub.add_parser(
        "simulate",
        help="simulate a drive of your car: sensor CSV and true road, as test data",
        description="Simulate a full car (your vehicle file, nonlinear parts included) driving "
        "over an ISO 8608 road or a measured profile. Writes DIR/sensors.csv (time, body_acc, "
        "defl_fl, defl_fr, defl_rl, defl_rr: what roadss estimate reads) and DIR/truth.csv "
        "(time, road_fl, road_fr, road_rl, road_rr). A run-up (--settle) is simulated and "
        "dropped, so the record starts in steady state.",
    )
    _vehicle_option(p)
    road = p.add_mutually_exclusive_group()
    road.add_argument(
        "--class",
        dest="road_class",
        choices=ROAD_CLASSES,
        default="C",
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
    p.add_argument("--speed", type=_positive_float, default=15.0, help="m/s (default 15)")
    p.add_argument(
        "--duration",
        type=_positive_float,
        default=None,
        help="record length in s after the run-up (default 60, or all of --road)",
    )
    p.add_argument(
        "--fs", type=_positive_float, default=500.0, help="sample rate, Hz (default 500)"
    )
    p.add_argument(
        "--snr-db",
        type=float,
        default=None,
        help="sensor noise on every channel, dB (default none)",
    )
    p.add_argument(
        "--settle", type=float, default=3.0, help="run-up simulated and dropped, s (default 3)"
    )
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser(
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
    p.add_argument("sensors", help="sensor CSV, or a vehicle log (.mf4, .mdf, .parquet, .csv)")
    p.add_argument(
        "--channels",
        metavar="MAP",
        default=None,
        help="channel map (TOML): which log channel is body_acc, defl_fl, ..., speed, and units",
    )
    p.add_argument(
        "--fs",
        type=_positive_float,
        default=None,
        help="rate of a log's common time base, Hz (default: its fastest mapped channel's)",
    )
    p.add_argument(
        "--format",
        choices=("csv", "parquet"),
        default="csv",
        help="format of profile and profile_distance (default csv)",
    )
    p.add_argument(
        "--speed",
        type=_positive_float,
        help="constant vehicle speed in m/s (default: the file's speed channel; this overrides it)",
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
        choices=IDENTIFY,
        default=None,
        help="Kalman methods: identify from the drive first (maximum likelihood): nothing, the "
        "payload (default: sprung mass and inertias), or all (every mass, spring, damper and "
        "tyre rate but the front wheel mass); ignored default for ica",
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
        type=_positive_float,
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
    _vehicle_option(p)
    p.add_argument(
        "--no-sign-check",
        action="store_true",
        help="do not refuse channels whose sign the model finds flipped",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_cmd_estimate)

    p = sub.add_parser(
        "identify",
        help="identify your car (payload, springs, dampers, tyres) from a drive",
        description="Identify a car's parameters from its own drive by maximum likelihood of "
        "the road-augmented model, starting from --vehicle (default the paper's car), or over a "
        "profiled calibration section with --reference. Writes the identified vehicle file OUT "
        "and beside it OUT's .json (each parameter: prior, value, standard error; correlations, "
        "log-likelihood, iterations, converged). Use the file on other drives with roadss "
        "estimate --vehicle OUT --identify none.",
    )
    p.add_argument("sensors", help="sensor CSV, or a vehicle log (.mf4, .mdf, .parquet, .csv)")
    p.add_argument("--channels", metavar="MAP", default=None, help="a log's channel map (TOML)")
    p.add_argument(
        "--fs", type=_positive_float, default=None, help="rate of a log's common time base, Hz"
    )
    p.add_argument(
        "--speed",
        type=_positive_float,
        help="constant vehicle speed in m/s (default: the file's speed channel)",
    )
    p.add_argument(
        "--model", choices=MODEL_NAMES, default="full", help="vehicle model (default: full)"
    )
    _vehicle_option(p, "the prior: where the identification starts and what it leaves fixed")
    p.add_argument(
        "--free",
        default="all",
        metavar="NAMES",
        help="what to identify: all (default: every mass, spring, damper and tyre rate but "
        "--fix), payload, or comma-separated names (ks_front,cs_rear,payload,...; tyre "
        "damping ct_front, ct_rear only by name, best with --likelihood whittle)",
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
        choices=("exact", "whittle"),
        default="exact",
        help="exact (time domain, the default) or whittle (frequency domain, the rear wheels "
        "following the front wheels' road; constant speed): use whittle to free ix and iy",
    )
    p.add_argument("--out", required=True, help="identified vehicle file (.toml) to write")
    p.set_defaults(func=_cmd_identify)

    p = sub.add_parser(
        "compare",
        help="ICA vs Kalman filter vs RTS smoother on the same drives",
        description="Compare the estimators on full-car drives over road classes, sensor SNR "
        "and payload; writes compare_runs.csv, compare_headline.csv/.md and compare.png.",
    )
    p.add_argument(
        "--out", default="results/compare", help="output folder (default: results/compare)"
    )
    p.add_argument(
        "--quick", action="store_true", help="reduced grid: classes A, C, E, 1 seed, 30 s records"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _vehicle_option(p, "drives of your car (a full car; the full model only)")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "study",
        help="run a study over many scenarios (resumable, parallel)",
        description="Run every scenario of a TOML study grid (see docs: Running studies). "
        "Finished scenarios are appended to OUT/results.jsonl; a rerun skips them.",
    )
    p.add_argument("config", help="study TOML file with a [study] table")
    p.add_argument("--out", required=True, help="study folder")
    p.add_argument(
        "--workers", type=_positive_int, default=1, help="local worker processes (default 1)"
    )
    p.add_argument(
        "--scheduler",
        choices=SCHEDULERS,
        default="processes",
        help="local process pool (default) or a Dask distributed cluster",
    )
    p.add_argument(
        "--address", default=None, help="Dask scheduler address, e.g. tcp://10.0.0.5:8786"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_study)

    p = sub.add_parser(
        "study-report",
        help="aggregate tables and figures of a study folder",
        description="Write summary.csv/.md, results.csv, mac_vs_snr.png and mac_vs_mass.png.",
    )
    p.add_argument("folder", help="study folder (with results.jsonl)")
    p.set_defaults(func=_cmd_study_report)

    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's tables and figures",
        description="Reproduce the paper's Tables 2-4 (CSV + Markdown, with the paper's values "
        "beside ours) and Figs. 8-12 (PNG): 5 seeds per scenario, 60 s records.",
    )
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="reduced run: 2 seeds, 30 s records, 3 SNR values",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)
    return parser


def main(argv=None) -> int:
    """Entry point; returns the exit status (2 on bad input, with one line on stderr)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from roadss.core.threads import one_blas_thread
    from roadss.core.validation import DataWarning

    command = " ".join(c for c in (args.command, getattr(args, "road_command", None)) if c)

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"roadss {command}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"), one_blas_thread():
            # numpy's and scipy's warnings are not for the user; roadss's own are one line
            warnings.simplefilter("ignore")
            warnings.simplefilter("always", DataWarning)
            warnings.showwarning = show
            return args.func(args)
    except BrokenPipeError:  # the reader went away (roadss iri ... | head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (ValueError, TypeError, OSError) as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"roadss {command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
