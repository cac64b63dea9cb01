"""The ``roadss`` command: parses arguments, calls the library, prints results.

Each command group is a module of this package that adds its parser and holds its handler;
:mod:`roadss.cli.options` holds what several commands share. The library layers that load
NumPy and SciPy are imported when a command runs, so ``roadss --help`` stays fast.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from roadss import __version__
from roadss.cli import (
    compare,
    estimate,
    identify,
    iri,
    modal,
    reproduce,
    road,
    score,
    simulate,
    study,
    vehicle,
)
from roadss.cli import map as network_map  # the module of ``roadss map``, not the builtin
from roadss.cli.options import Parser

__all__ = ["build_parser", "main"]

#: The command modules, in the order of ``roadss --help``.
_COMMANDS = (
    modal,
    vehicle,
    road,
    iri,
    simulate,
    estimate,
    score,
    identify,
    compare,
    study,
    network_map,
    reproduce,
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``roadss`` command.

    Returns
    -------
    argparse.ArgumentParser
        The parser, with every command; a parsed command's handler is its ``func``.
    """
    parser = Parser(prog="roadss", description="Road profile estimation from vehicle responses.")
    parser.add_argument("--version", action="version", version=f"roadss {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=Parser, metavar="COMMAND"
    )
    for command in _COMMANDS:
        command.add_parser(sub)
    return parser


#: The optional dependencies and the extra of pyproject.toml that installs each.
_EXTRAS = {
    "shapely": "network",
    "pyproj": "network",
    "pyogrio": "network",
    "geopandas": "network",
    "osmium": "network",
    "dask": "dask",
    "distributed": "dask",
}


def main(argv=None) -> int:
    """Entry point; returns the exit status (2 on bad input, with one line on stderr).

    Parameters
    ----------
    argv : list of str, optional
        The arguments; default the command line's.

    Returns
    -------
    int
        0 on success, 2 on bad input, 141 when the reader of the output went away, 130 when a
        study is interrupted.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    import numpy as np  # heavy: loads NumPy only when a command runs, not for --help

    from roadss.core.threads import one_blas_thread  # heavy: NumPy, SciPy, threadpoolctl
    from roadss.core.validation import DataWarning  # heavy: validation loads NumPy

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
    except ModuleNotFoundError as exc:  # an optional dependency: name the extra that brings it
        extra = _EXTRAS.get((exc.name or "").split(".")[0])
        hint = f' (pip install ".[{extra}]" from the repository)' if extra else ""
        print(f"roadss {command}: error: {exc.name} is not installed{hint}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError) as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"roadss {command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
