"""Known sensor gains: the factor by which each channel reads its quantity.

A deflection sensor calibrated 3 % off reads 1.03 times the suspension's travel. A vehicle
file's ``[gains]`` table holds such factors, found once (on a calibration drive, by
``roadss identify --free gain_defl_fl,...``, which writes them there) and then known on every
drive of the car: the estimate divides each channel by its gain before anything else reads it,
so that the payload can be identified on every drive beside known gains (a gain common to the
deflections and the payload cannot be told apart on one drive, :doc:`/real_cars`).
"""

from __future__ import annotations

import difflib

import numpy as np

from roadss.vehicle.accelerometers import is_body_accelerometer
from roadss.vehicle.models import FULL_CORNERS

__all__ = ["GAIN_CHANNELS", "GAIN_RANGE", "check_gains"]

#: The factors a gain may take: a sensor's calibration is off by percents, not by a factor 2
#: (``3`` for 3 % is a mistake; a channel in another unit, cm for m, is caught by the data's
#: unit checks, :mod:`roadss.estimate.sensor_checks`).
GAIN_RANGE = (0.5, 2.0)

#: The channels other than body accelerometers (``body_acc``, ``body_acc_<k>``) that a gain can
#: name: the outputs of the models' sensors.
GAIN_CHANNELS = (
    tuple(f"defl_{c}" for c in FULL_CORNERS)
    + tuple(f"wheel_acc_{c}" for c in FULL_CORNERS)
    + ("pitch_rate", "roll_rate", "pitch_acc", "roll_acc")
)


def check_gains(gains, where: str = "gains") -> dict:
    """Sensor gains, validated.

    Parameters
    ----------
    gains : dict or None
        ``{channel: gain}``: the factor each channel reads by (measured = gain x true).
    where : str
        What holds them, for the messages (e.g. ``"[gains]"``).

    Returns
    -------
    dict
        ``{channel: gain}`` as floats, in the given order; ``{}`` for None. A ``ValueError``
        names the entry for a name that is no sensor channel or a gain that is not a number
        within :data:`GAIN_RANGE`.
    """
    checked = {}
    for name, value in (gains or {}).items():
        if not (name in GAIN_CHANNELS or is_body_accelerometer(name)):
            close = difflib.get_close_matches(str(name), GAIN_CHANNELS + ("body_acc",), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(
                f"{where}: {name!r} is not a sensor channel{hint}; expected one of "
                f"{', '.join(GAIN_CHANNELS)}, body_acc or body_acc_<k>"
            )
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(
                f"{where}: {name} = {value!r} is a {type(value).__name__}; a gain is a number "
                "(1.03: the channel reads 3 % high)"
            )
        if not (np.isfinite(value) and GAIN_RANGE[0] <= value <= GAIN_RANGE[1]):
            raise ValueError(
                f"{where}: {name} = {value!r}; a gain is a calibration's factor within "
                f"{GAIN_RANGE[0]:g}-{GAIN_RANGE[1]:g} (1.03: the channel reads 3 % high; a "
                "percentage is not a factor, and a wrong unit is the unit checks' business)"
            )
        checked[str(name)] = float(value)
    return checked
