"""``roadss study`` and ``roadss study-report``: studies over many scenarios."""

from __future__ import annotations

import sys

from roadss.cli.options import positive_int
from roadss.core.registry import SCHEDULERS

__all__ = ["add_parser"]


def _study(args) -> int:
    """Run the scenarios of a study file not yet in ``--out``; 130 when interrupted."""
    from roadss.workflows.study import load_study, read_results, run_study  # heavy: NumPy/SciPy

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


def _study_report(args) -> int:
    """Write a study folder's tables and figures; print their paths."""
    from roadss.workflows.study_report import study_report  # heavy: loads NumPy/matplotlib

    for path in study_report(args.folder):
        print(path)
    return 0


def add_parser(subparsers) -> None:
    """Add the ``study`` and ``study-report`` commands.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "study",
        help="run a study over many scenarios (resumable, parallel)",
        description="Run every scenario of a TOML study grid (see docs: Running studies). "
        "Finished scenarios are appended to OUT/results.jsonl; a rerun skips them.",
    )
    p.add_argument("config", help="study TOML file with a [study] table")
    p.add_argument("--out", required=True, help="study folder")
    p.add_argument(
        "--workers", type=positive_int, default=1, help="local worker processes (default 1)"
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
    p.set_defaults(func=_study)

    p = subparsers.add_parser(
        "study-report",
        help="aggregate tables and figures of a study folder",
        description="Write summary.csv/.md, results.csv, mac_vs_snr.png and mac_vs_mass.png.",
    )
    p.add_argument("folder", help="study folder (with results.jsonl)")
    p.set_defaults(func=_study_report)
