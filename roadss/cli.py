"""The ``roadss`` command: parses arguments, calls the library, prints results."""

from __future__ import annotations

import argparse
import json
import sys

from . import __version__
from .experiments import reproduce
from .modal import modal_analysis
from .models import MODEL_NAMES, build_model


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _cmd_modal(args) -> int:
    result = modal_analysis(build_model(args.model))
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    print(f"{args.model} model: {len(result.damped_hz)} modes")
    print(f"{'mode':<5} {'damped Hz':>10} {'undamped Hz':>12} {'zeta':>7}  label")
    for k, label in enumerate(result.mode_labels):
        print(f"F{k + 1:<4} {result.damped_hz[k]:10.3f} {result.undamped_hz[k]:12.3f} "
              f"{result.damping_ratio[k]:7.3f}  {label}")
    return 0


def _cmd_reproduce(args) -> int:
    for path in reproduce(args.out, quick=args.quick):
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``roadss`` command."""
    parser = _Parser(prog="roadss", description="Road profile estimation from vehicle responses.")
    parser.add_argument("--version", action="version", version=f"roadss {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")

    p = sub.add_parser("modal", help="natural frequencies, damping and mode labels of a model",
                       description="Modal analysis of one vehicle model (the paper's Table 2).")
    p.add_argument("--model", choices=MODEL_NAMES, default="full", help="vehicle model (default: full)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_modal)

    p = sub.add_parser("reproduce", help="reproduce the paper's tables and figures",
                       description="Reproduce the paper's tables (CSV + Markdown) and figures (PNG).")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--quick", action="store_true", help="reduced run: fewer seeds, shorter records")
    p.set_defaults(func=_cmd_reproduce)
    return parser


def main(argv=None) -> int:
    """Entry point; returns the exit status (2 on bad input, with one line on stderr)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, OSError) as exc:
        print(f"roadss {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
