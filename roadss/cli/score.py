"""``roadss score``: an estimate against the true road of a simulated drive."""

from __future__ import annotations

import json

from roadss.cli.options import positive_float

__all__ = ["add_parser"]


def _score(args) -> int:
    """Print each road's band MAC and IRI error; with ``--json``, the score as JSON."""
    from roadss.workflows.scoring import score_estimate  # heavy: loads NumPy and SciPy

    score = score_estimate(args.truth, args.result, speed=args.speed, band_m=tuple(args.band))
    if args.json:
        print(json.dumps(score, indent=2))
        return 0
    low, high = score["band_m"]
    print(
        f"{args.result} against {args.truth}: {score['distance_m']:.0f} m, "
        f"{score['seconds']:.1f} s; band MAC over {low:g}-{high:g} m wavelengths"
    )
    print(f"  {'road':<9} {'band MAC':>9} {'IRI true':>9} {'estimated':>10} {'error':>8}")
    for name, s in score["roads"].items():
        empty = f"  ({100 * s['empty']:.2g} % empty: off the road)" if s["empty"] else ""
        print(
            f"  {name:<9} {s['band_mac']:9.4f} {s['iri_true']:9.3f} {s['iri_estimated']:10.3f} "
            f"{s['iri_error_pct']:+7.2f} %{empty}"
        )
    return 0


def add_parser(subparsers) -> None:
    """Add the ``score`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "score",
        help="an estimate against the true road of a simulated drive",
        description="Per road, the band MAC over 1-50 m wavelengths and the IRI the estimate "
        "reports against the true road's: what roadss simulate's truth.csv says of roadss "
        "estimate's result (the measures of the docs' tables, for your own car and logger).",
    )
    p.add_argument("truth", help="roadss simulate's truth.csv, or its folder")
    p.add_argument("result", help="roadss estimate's --out folder (profile.csv, summary.json)")
    p.add_argument(
        "--speed",
        type=positive_float,
        default=None,
        help="the true speed in m/s, for the truth's IRI (default: the estimate's distance)",
    )
    p.add_argument(
        "--band",
        type=positive_float,
        nargs=2,
        default=(1.0, 50.0),
        metavar=("SHORTEST", "LONGEST"),
        help="wavelengths of the band MAC in m (default 1 50)",
    )
    p.add_argument("--json", action="store_true", help="print the score as JSON")
    p.set_defaults(func=_score)
