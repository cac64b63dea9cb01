"""Whether a car is plausible: modes and dampers that no passenger car has, named.

A vehicle file can be valid and still describe no car: a sprung mass typed in grams (a bounce
mode at 0.05 Hz), damper coefficients in N s/mm, compression and rebound swapped. Estimation on
such a car runs and returns a wrong road without a word, so ``roadss vehicle check`` names each
finding. The ranges are wide bounds around what the literature gives for road vehicles
(Gillespie, *Fundamentals of Vehicle Dynamics*, 1992, ch. 5-6: body ride frequencies 1-1.5 Hz
on passenger cars, up to 2-2.5 Hz on sports cars; wheel hop 10-12 Hz; body damping ratios
0.2-0.4; dampers 2-3 times stiffer in rebound than in compression, their force growing with
their rate), so that a real car never meets them and a unit mistake always does.
"""

from __future__ import annotations

import numpy as np

from roadss.vehicle.modal import ModalResult

__all__ = ["BODY_HZ", "WHEEL_HOP_HZ", "MIN_BODY_DAMPING", "implausible"]

#: Natural frequencies [Hz] of the body's modes (bounce, pitch, roll) that road vehicles have.
BODY_HZ = (0.5, 3.0)
#: Natural frequencies [Hz] of the wheel-hop modes that road vehicles have.
WHEEL_HOP_HZ = (5.0, 25.0)
#: The least damping ratio of a body mode with working dampers.
MIN_BODY_DAMPING = 0.05
_BODY_LABELS = ("bounce", "pitch", "roll")
_RATE = 0.3  # m/s: a damper's rebound and compression coefficients compared at this rate


def implausible(values: dict, modes: ModalResult) -> list:
    """The findings that no road vehicle would give, one sentence each.

    Parameters
    ----------
    values : dict
        A vehicle file's ``{field: number or characteristic}``
        (``Vehicle.values`` of :mod:`roadss.vehicle.files`); dampers are the ``cs*`` fields.
    modes : ModalResult
        The modal analysis of its linearised car.

    Returns
    -------
    list of str
        Empty for a plausible car.
    """
    findings = []
    for k, label in enumerate(modes.mode_labels):
        hz, zeta = float(modes.undamped_hz[k]), float(modes.damping_ratio[k])
        body = label in _BODY_LABELS
        low, high = BODY_HZ if body else WHEEL_HOP_HZ
        if not low <= hz <= high:
            kind = "body" if body else "wheel-hop"
            findings.append(
                f"the {label} mode at {hz:.3g} Hz is outside road vehicles' {kind} range "
                f"{low:g}-{high:g} Hz: a mass, spring or tyre in the wrong unit?"
            )
        if body and zeta < MIN_BODY_DAMPING:
            findings.append(
                f"the {label} mode's damping ratio {zeta:.3f} is below {MIN_BODY_DAMPING:g} "
                "(cars: 0.2-0.4): dampers in N s/mm or missing, or a mass in the wrong unit?"
            )
    for field, damper in values.items():
        if not field.startswith("cs") or not hasattr(damper, "force_at"):
            continue
        rebound = float(damper.force_at(_RATE)) / _RATE
        compression = -float(damper.force_at(-_RATE)) / _RATE
        if np.isfinite(rebound) and rebound < compression:
            findings.append(
                f"{field}: rebound {rebound:.4g} N s/m is softer than compression "
                f"{compression:.4g} N s/m at {_RATE:g} m/s; car dampers are 2-3 times stiffer "
                "in rebound (extension, deflection rate > 0): are the two swapped?"
            )
        falling = _falling(damper)
        if falling is not None:
            (v0, f0), (v1, f1) = falling
            findings.append(
                f"{field}: the force falls from {f0:.4g} N at {v0:g} m/s to {f1:.4g} N at "
                f"{v1:g} m/s; a damper's force grows with its rate (a blow-off valve flattens "
                "it): a point mistyped?"
            )
    return findings


def _falling(damper):
    """The first pair of a damper table's points, ((v, f), (v, f)), between which the force falls
    with the rate; None for a table that never falls, and for other characteristics."""
    x, f = np.asarray(getattr(damper, "x", ())), np.asarray(getattr(damper, "force", ()))
    if getattr(damper, "kind", "damper") != "damper" or x.size < 2:
        return None
    drop = np.flatnonzero(np.diff(f) < 0)
    if not drop.size:
        return None
    i = int(drop[0])
    return (float(x[i]), float(f[i])), (float(x[i + 1]), float(f[i + 1]))
