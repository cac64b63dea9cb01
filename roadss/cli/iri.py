"""``roadss iri``: the International Roughness Index of a profile file."""

from __future__ import annotations

import json

import roadss.road
from roadss.cli.options import (
    positive_float,
    profile_options,
    read_profile_args,
    warn_implausible_profile,
)

__all__ = ["add_parser"]


def _iri(args) -> int:
    """Print the IRI of a profile's track, whole and per segment (with two tracks MRI, HRI)."""
    profile, tracks = read_profile_args(args, speed=args.speed)
    options = dict(distance=profile.distance, segment_length=args.segment, start=args.start)
    length = profile.distance[-1] - profile.distance[0]
    if len(tracks) == 2:
        (left, zl), (right, zr) = tracks.items()
        pair = roadss.road.track_pair_iri(zl, zr, **options)
        warn_implausible_profile(iri=max(pair.left.iri, pair.right.iri))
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
    result = roadss.road.iri(z, **options)
    warn_implausible_profile(iri=result.iri)
    if args.json:
        print(json.dumps({"column": name, **result.to_dict()}, indent=2))
        return 0
    print(f"IRI {result.iri:.3f} m/km over {length:.1f} m")
    for seg in result.segments:
        print(f"  {seg['start']:9.1f} - {seg['end']:9.1f} m   {seg['iri']:7.3f} m/km")
    return 0


def add_parser(subparsers) -> None:
    """Add the ``iri`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "iri",
        help="International Roughness Index of a profile file",
        description="IRI (ASTM E1926, golden car at 80 km/h, 250 mm moving average) of a profile "
        "(ERD, CSV or text columns; any sampling, no resampling), whole and per segment; with two "
        "tracks also MRI (their mean IRI) and HRI (the IRI of their mean).",
    )
    profile_options(p)
    p.add_argument(
        "--start",
        choices=("continuous", "segment"),
        default="continuous",
        help="continuous: one run from the first 11 m's slope (ASTM E1926); segment: each "
        "segment run on its own (default: continuous)",
    )
    p.add_argument(
        "--segment", type=positive_float, default=100.0, help="segment length in m (default 100)"
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print JSON (iri or iri_left, iri_right, mri, hri; segments)",
    )
    p.set_defaults(func=_iri)
