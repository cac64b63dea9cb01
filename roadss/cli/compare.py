"""``roadss compare``: ICA vs Kalman filter vs RTS smoother on the same drives."""

from __future__ import annotations

from roadss.cli.options import vehicle, vehicle_option, write_run

__all__ = ["add_parser"]


def _compare(args) -> int:
    """Run the comparison of the estimators and write its tables and figure."""
    from roadss.workflows.comparison import write_comparison  # heavy: loads NumPy/SciPy/sklearn

    args.model = "full"
    return write_run(
        write_comparison,
        args,
        f"headline: {args.out}/compare_headline.md",
        vehicle=vehicle(args),
    )


def add_parser(subparsers) -> None:
    """Add the ``compare`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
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
    vehicle_option(p, "drives of your car (a full car; the full model only)")
    p.set_defaults(func=_compare)
