"""``roadss reproduce``: the paper's tables and figures."""

from __future__ import annotations

from roadss.cli.options import write_run

__all__ = ["add_parser"]


def _reproduce(args) -> int:
    """Reproduce the paper's Tables 2-4 and Figs. 8-12 into ``--out``."""
    from roadss.workflows.reproduction import reproduce  # heavy: loads NumPy/SciPy/matplotlib

    return write_run(
        reproduce, args, f"summary: {args.out}/README.md, Table 4: {args.out}/table4.md"
    )


def add_parser(subparsers) -> None:
    """Add the ``reproduce`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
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
    p.set_defaults(func=_reproduce)
