"""Compiled loops: numba's ``njit`` with its on-disk cache where the install allows one."""

from __future__ import annotations

__all__ = ["jit"]


def jit(function):
    """``function`` compiled by numba (no Python objects; released GIL).

    The compiled code is cached beside the module when that location is writable; otherwise
    it is compiled once per process.

    Parameters
    ----------
    function : callable
        A numba-compatible function.

    Returns
    -------
    callable
        The compiled function (compiled on its first call).
    """
    from numba import njit  # heavy: numba loads (and compiles) only when a kernel is first called

    try:
        return njit(cache=True, nogil=True)(function)
    except RuntimeError:  # no writable cache location (read-only install, no home)
        return njit(nogil=True)(function)
