"""Where a car's body accelerometers sit: their names and positions on the body.

A body accelerometer is named ``body_acc`` (the one every drive has) or ``body_acc_<k>``
(``k`` letters or digits: ``body_acc_2``, ``body_acc_fl``) and sits at ``(x, y)`` [m] from the
centre of gravity, ``x`` forward and ``y`` to the left (the axes of
:mod:`roadss.vehicle.models`). Pitch is positive nose-up and roll positive left side up, so that
an accelerometer there reads ``z'' + x*theta'' + y*phi''``: 0.4 m ahead and 0.2 m to the left is
``(0.4, 0.2)``; 0.2 m to the right is ``y = -0.2``. ``body_acc`` is at the centre of gravity
unless declared; another body accelerometer must be declared. Gyros (``pitch_rate``,
``roll_rate``) read the same anywhere on the rigid body and wheel accelerometers
(``wheel_acc_<corner>``) move with their wheel: neither has a position to declare.
"""

from __future__ import annotations

import re

import numpy as np

__all__ = ["BODY_ACC", "check_positions", "is_body_accelerometer"]

#: The body accelerometer of every drive (at the centre of gravity unless declared).
BODY_ACC = "body_acc"

_NAME = re.compile(r"body_acc(_[a-z0-9]+)?")


def is_body_accelerometer(name: str) -> bool:
    """Whether ``name`` names a body accelerometer (``body_acc`` or ``body_acc_<k>``).

    Parameters
    ----------
    name : str
        A channel name.

    Returns
    -------
    bool
        True for ``body_acc``, ``body_acc_2``, ``body_acc_fl``, ...

    Examples
    --------
    >>> is_body_accelerometer("body_acc_2"), is_body_accelerometer("wheel_acc_fl")
    (True, False)
    """
    return isinstance(name, str) and _NAME.fullmatch(name) is not None


def check_positions(positions, where: str = "accelerometers") -> dict:
    """Body accelerometer positions, validated.

    Parameters
    ----------
    positions : dict or None
        ``{name: (x, y)}`` [m from the centre of gravity, forward and left].
    where : str
        What holds them, for the messages (e.g. ``"[sensors]"``).

    Returns
    -------
    dict
        ``{name: (x, y)}`` as floats, in the given order; ``{}`` for None. A ``ValueError``
        names the entry for a name that is no body accelerometer or a position that is not two
        finite numbers.
    """
    checked = {}
    for name, value in (positions or {}).items():
        if not is_body_accelerometer(name):
            raise ValueError(
                f"{where}: {name!r} is not a body accelerometer; expected body_acc or "
                "body_acc_<k> (k letters or digits), e.g. body_acc_2"
            )
        try:
            pair = [float(v) for v in value]
        except (TypeError, ValueError):
            pair = []
        if (
            isinstance(value, (str, bytes))
            or len(pair) != 2
            or any(isinstance(v, bool) for v in value)
            or not np.all(np.isfinite(pair))
        ):
            raise ValueError(
                f"{where}: {name} must be a position [x, y] in m from the centre of gravity "
                f"(forward, left), got {value!r}"
            )
        checked[name] = (pair[0], pair[1])
    return checked
