"""``roadss vehicle template`` and ``roadss vehicle check``: vehicle files (TOML)."""

from __future__ import annotations

import roadss.vehicle
from roadss.cli.options import Parser, print_modes, warn_data
from roadss.core.registry import MODEL_NAMES

__all__ = ["add_parser"]


#: The optional tables, commented out at the end of a template: what a user may add.
OPTIONAL_TABLES = """
# Optional: where the body accelerometers sit, [x forward, y left] in m from the centre of
# gravity (body_acc at the centre of gravity when left out; more as body_acc_2, ...)
# [sensors]
# body_acc = [0.4, 0.2]

# Optional: known sensor gains, the factor each channel reads by (1.03: 3 % high; a factor
# within 0.5-2), divided out before the estimate (roadss identify --free gain_defl_fl,... finds
# and writes them)
# [gains]
# defl_fl = 1.03
"""


def _template(args) -> int:
    """Write the paper's car of ``--model`` as a vehicle file to edit, the optional tables
    commented out at its end."""
    from roadss.core.files import write_text  # heavy: loads NumPy

    text = roadss.vehicle.vehicle_template(args.model).to_toml() + OPTIONAL_TABLES
    write_text(args.out, text)
    print(
        f"{args.out}: the paper's {args.model} car; edit it, then roadss vehicle check {args.out}"
    )
    return 0


#: Rms deflection rates [m/s] at which ``roadss vehicle check`` prints a rate-dependent damper's
#: equivalent damping: a smooth road's at low speed, FRICTION_RMS's, a rough road's.
_RATES = (0.05, 0.1, 0.3)


def _check(args) -> int:
    """Validate a vehicle file and print the modes of its linearised car."""
    from roadss.vehicle.characteristics import FRICTION_RMS  # heavy: loads NumPy

    vehicle = roadss.vehicle.read_vehicle(args.file)
    kind = (
        "linear" if vehicle.linear else "nonlinear springs or dampers; modes of the linearised car"
    )
    if vehicle.rate_dependent_dampers:
        kind += (
            f", its damper friction and damper tables as equivalent damping at a "
            f"{FRICTION_RMS:g} m/s rms deflection rate (an estimate takes the drive's own)"
        )
    print(f"{args.file}: a valid {vehicle.model} car ({kind})")
    for damper in vehicle.rate_dependent_dampers:
        key = roadss.vehicle.files.friction_key(damper)
        rates = [getattr(vehicle.linearised_at({key: rms}).params(), damper) for rms in _RATES]
        print(
            f"  {damper}: equivalent damping "
            + ", ".join(f"{c:.0f} N s/m at {rms:g} m/s" for c, rms in zip(rates, _RATES))
        )
    model = roadss.vehicle.build_model(vehicle.model, vehicle.params())
    modes = roadss.vehicle.modal_analysis(model)
    print_modes(vehicle.model, modes)
    for finding in roadss.vehicle.implausible(vehicle.values, modes):
        warn_data(f"{args.file}: {finding}")
    return 0


def add_parser(subparsers) -> None:
    """Add the ``vehicle`` command and its actions ``template`` and ``check``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``roadss`` parser's commands.
    """
    vehicle = subparsers.add_parser(
        "vehicle",
        help="write or check a vehicle file (TOML)",
        description="Vehicle files: the model, masses, springs, dampers, tyres and geometry of "
        "your car (see docs: Your own vehicle).",
    )
    vehicle_sub = vehicle.add_subparsers(
        dest="road_command", required=True, parser_class=Parser, metavar="ACTION"
    )
    p = vehicle_sub.add_parser(
        "template", help="write the paper's car as a commented vehicle file to edit"
    )
    p.add_argument("--model", choices=MODEL_NAMES, default="full", help="model (default: full)")
    p.add_argument("--out", required=True, help="output TOML file")
    p.set_defaults(func=_template)
    p = vehicle_sub.add_parser(
        "check", help="validate a vehicle file and print the modes of its linearised car"
    )
    p.add_argument("file", help="vehicle TOML file")
    p.set_defaults(func=_check)
