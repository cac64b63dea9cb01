"""Compiled evaluation of the residual forces' piecewise-linear curves (numba).

Importing this module compiles nothing; each function compiles on its first call and is
cached on disk (:func:`roadss.core.compiled.jit`). It is imported where the curves are evaluated,
so that ``import roadss`` does not import numba. The functions are module-level, not closures:
numba keys its disk cache on a closure's captured values, and a captured compiled function
differs in every process, so a closure would be compiled again by every process.
"""

from __future__ import annotations

from roadss.core.compiled import jit

__all__ = ["curve", "evaluate"]


@jit
def curve(x, j, knots, forces, counts, below, above):
    """``(value, slope)`` of curve ``j`` at ``x``: linear between its ``counts[j]`` knots,
    with the slopes ``below[j]`` and ``above[j]`` outside them."""
    n = counts[j]
    if x <= knots[j, 0]:
        return forces[j, 0] + below[j] * (x - knots[j, 0]), below[j]
    if x >= knots[j, n - 1]:
        return forces[j, n - 1] + above[j] * (x - knots[j, n - 1]), above[j]
    lo, hi = 0, n - 1  # bisection: knots[lo] < x < knots[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if knots[j, mid] <= x:
            lo = mid
        else:
            hi = mid
    slope = (forces[j, hi] - forces[j, lo]) / (knots[j, hi] - knots[j, lo])
    return forces[j, lo] + slope * (x - knots[j, lo]), slope


@jit
def evaluate(p, knots, forces, counts, below, above, out):
    """``out[j, k]`` = curve j at ``p[j, k]``; p and out of shape (n_curves, n_time)."""
    for j in range(p.shape[0]):
        for k in range(p.shape[1]):
            out[j, k] = curve(p[j, k], j, knots, forces, counts, below, above)[0]
