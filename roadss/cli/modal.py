"""``roadss modal``: natural frequencies, damping and mode labels of a vehicle model."""

from __future__ import annotations

import json

import roadss.vehicle
from roadss.cli.options import print_modes, vehicle_option, vehicle_params
from roadss.core.registry import MODEL_NAMES

__all__ = ["add_parser"]


def _modal(args) -> int:
    """Print the modes of ``--model`` (``--vehicle``'s car, or the paper's), or their JSON."""
    model = roadss.vehicle.build_model(args.model, vehicle_params(args))
    result = roadss.vehicle.modal_analysis(model)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    print_modes(args.model, result)
    return 0


def add_parser(subparsers) -> None:
    """Add the ``modal`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    p = subparsers.add_parser(
        "modal",
        help="natural frequencies, damping and mode labels of a model",
        description="Modal analysis of one vehicle model (the paper's Table 2).",
    )
    p.add_argument(
        "--model", choices=MODEL_NAMES, default="full", help="vehicle model (default: full)"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    vehicle_option(p)
    p.set_defaults(func=_modal)
