"""``roadss road generate`` and ``roadss road classify``: ISO 8608 road profiles."""

from __future__ import annotations

import json

import roadss.road
from roadss.cli.options import (
    Parser,
    positive_float,
    profile_options,
    read_profile_args,
    warn_implausible_profile,
)
from roadss.core.registry import CLASS_CONVENTIONS, GENERATORS, ROAD_AMPLITUDES, ROAD_CLASSES

__all__ = ["add_parser"]


def _generate(args) -> int:
    """Write a random profile of ``--class``: CSV, or ERD when ``--out`` ends in ``.erd``."""
    profile = roadss.road.generate_road(
        args.road_class,
        args.length,
        args.dx,
        random_state=args.seed,
        method=args.method,
        convention=args.convention,
        amplitudes=args.amplitudes,
    )
    if str(args.out).lower().endswith(".erd"):
        roadss.road.write_erd(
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
        f"rms {profile.elevation.std() * 1e3:.2f} mm"
    )
    return 0


def _classify(args) -> int:
    """Print the ISO class of each track of a profile file (or their JSON)."""
    profile, tracks = read_profile_args(args, speed=args.speed)
    if not profile.uniform and not args.resample:
        raise ValueError(
            f"distance in {args.profile!r} must increase with a uniform step for the "
            "class fit (--resample interpolates a non-uniform one)"
        )
    fits = {}
    for name, z in tracks.items():
        grid, z = roadss.road.to_uniform_distance(profile.distance, z)
        fits[name] = fit = roadss.road.classify_road(
            z, grid[1] - grid[0], convention=args.convention
        )
        warn_implausible_profile(gd_n0=fit.gd_n0, waviness=fit.waviness)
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


def add_parser(subparsers) -> None:
    """Add the ``road`` command and its actions ``generate`` and ``classify``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    road = subparsers.add_parser(
        "road",
        help="generate or classify ISO 8608 road profiles",
        description="ISO 8608 random road profiles (CSV columns distance,elevation in m).",
    )
    road_sub = road.add_subparsers(
        dest="road_command", required=True, parser_class=Parser, metavar="ACTION"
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
        "--length", type=positive_float, default=1000.0, help="profile length in m (default 1000)"
    )
    p.add_argument(
        "--dx", type=positive_float, default=0.05, help="sample spacing in m (default 0.05)"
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
    p.set_defaults(func=_generate)
    p = road_sub.add_parser(
        "classify",
        help="ISO class of a profile file",
        description="Fit Gd(n0) (w = 2) over 0.011-2.83 cycles/m and name the class.",
    )
    profile_options(p)
    p.add_argument(
        "--convention",
        choices=CLASS_CONVENTIONS,
        default="iso",
        help="class values: ISO 8608 Gd(n0) or the paper's Table 1 (default: iso)",
    )
    p.add_argument("--json", action="store_true", help="print JSON (road_class, gd_n0, waviness)")
    p.set_defaults(func=_classify)
