"""Argument checks shared by the library: clear errors naming the argument and what was expected."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["DataWarning", "check_positive", "check_signal", "check_choice"]


class DataWarning(UserWarning):
    """Data that are accepted but look wrong: a likely unit mistake, a profile not a random road.

    The command line prints it as one line on stderr.
    """


def check_positive(name: str, value) -> float:
    """Return ``value`` as float if it is a finite number > 0, else raise ``ValueError``.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        The value to check.

    Returns
    -------
    float
        ``value``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a positive number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def check_signal(name: str, x, ndim: int = None, min_length: int = 2) -> np.ndarray:
    """Return ``x`` as a float array after checking shape and finiteness.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    x : array_like
        The signal(s), time along the last axis.
    ndim : int, optional
        Required number of dimensions (1 or 2); a 1-D input is accepted where 2 is asked and
        returned as one row.
    min_length : int
        Minimum number of samples along the last axis.

    Returns
    -------
    ndarray
        A float copy of ``x`` (one row when 2-D was asked for and 1-D given).
    """
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a numeric array: {exc}") from None
    if ndim == 2 and arr.ndim == 1:
        arr = arr[None, :]
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    if arr.shape[-1] < min_length:
        raise ValueError(f"{name} must hold at least {min_length} samples, got {arr.shape[-1]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def check_choice(name: str, value, choices) -> str:
    """Return ``value`` if it is one of ``choices``, else raise ``ValueError`` naming ``name``.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        The value to check.
    choices : iterable of str
        The valid values.

    Returns
    -------
    str
        ``value``.

    Examples
    --------
    >>> check_choice("model", "full", ("quarter", "full"))
    'full'
    """
    choices = tuple(choices)
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
    return value
