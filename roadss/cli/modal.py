"""``roadss modal``: natural frequencies, damping and mode labels of a vehicle model."""

from __future__ import annotations

import json

import roadss.vehicle
from roadss.cli.options import print_modes, vehicle, vehicle_option
from roadss.core.registry import MODEL_NAMES

__all__ = ["add_parser"]


def _modal(args) -> int:
    """Print the modes of ``--model`` (``--vehicle``'s car, or the paper's), or their JSON."""
    from roadss.vehicle.characteristics import FRICTION_RMS  # heavy: loads NumPy

    car = vehicle(args)
    params = None if car is None else car.params()
    model = roadss.vehicle.build_model(args.model, params)
    result = roadss.vehicle.modal_analysis(model)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    if car is not None and car.rate_dependent_dampers:
        print(
            f"{args.vehicle}: its damper friction and damper tables taken at a {FRICTION_RMS:g} "
            "m/s rms deflection rate (roadss vehicle check prints other rates' damping)"
        )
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
