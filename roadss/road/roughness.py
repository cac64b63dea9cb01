"""International Roughness Index (ASTM E1926, Sayers' golden car).

The golden car, normalised by its sprung mass (k1 = kt/ms = 653 s^-2, k2 = ks/ms = 63.3 s^-2,
mu = mu/ms = 0.15, c = cs/ms = 6.0 s^-1), runs at 80 km/h over the profile. Following ASTM
E1926, the profile is smoothed by a 250 mm moving average and fed as a slope, which is constant
between samples, so the zero-order-hold discretisation over one sample spacing is exact. The
states start from the mean slope of the first 11 m (the standard initialisation) and
IRI = mean ``abs(z_s' - z_u')`` over the profile, in m/km.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from ..recurrence import discrete_recurrence
from ..validation import check_positive, check_signal

__all__ = ["GOLDEN_CAR", "IRI_SPEED", "golden_car_matrices", "IRIResult", "iri"]

#: Golden-car parameters per unit sprung mass (ASTM E1926).
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "mu": 0.15, "c": 6.0}
IRI_SPEED = 80.0 / 3.6  #: simulated speed [m/s]
_BASE = 0.25  # moving-average base length [m]
_INIT = 11.0  # initialisation length [m]


def golden_car_matrices():
    """``(A, B)`` of the golden car, states [z_s, z_s_dot, z_u, z_u_dot], input road elevation.

    Returns
    -------
    A : ndarray, shape (4, 4)
        State matrix [s^-1, s^-2].
    B : ndarray, shape (4, 1)
        Input matrix.
    """
    k1, k2, mu, c = (GOLDEN_CAR[k] for k in ("k1", "k2", "mu", "c"))
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-k2, -c, k2, c],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu],
        ]
    )
    B = np.array([[0.0], [0.0], [0.0], [k1 / mu]])
    return A, B


@dataclass(frozen=True)
class IRIResult:
    """IRI of a profile, whole and per segment.

    Attributes
    ----------
    iri : float
        IRI over the whole profile [m/km].
    segments : list of dict
        ``{"start", "end", "iri"}`` per segment (m, m, m/km).
    """

    iri: float
    segments: list

    def to_dict(self) -> dict:
        """JSON-ready dict with keys ``iri`` and ``segments``.

        Returns
        -------
        dict
            Keys ``iri`` and ``segments``.
        """
        return {"iri": self.iri, "segments": self.segments}


def iri(elevation, dx: float, segment_length: float = 100.0) -> IRIResult:
    """IRI of a longitudinal profile, whole and per segment.

    Parameters
    ----------
    elevation : array_like, shape (n,)
        Profile elevation [m], uniformly sampled.
    dx : float
        Sample spacing [m] (ASTM E1926 asks for 0.25 m or finer).
    segment_length : float
        Segment length [m] for the per-segment IRI; a last, shorter segment is kept when at
        least half as long.

    Returns
    -------
    IRIResult
        IRI [m/km] of the whole profile and of each segment.

    Examples
    --------
    A sine of amplitude 5 mm and wavelength 10 m, in 100 m segments:

    >>> import numpy as np
    >>> x = np.arange(0.0, 500.0, 0.05)
    >>> result = iri(0.005 * np.sin(2 * np.pi * x / 10.0), dx=0.05)
    >>> round(result.iri, 2), len(result.segments)
    (2.51, 5)
    """
    y = check_signal("elevation", elevation, ndim=1, min_length=2)
    check_positive("dx", dx)
    check_positive("segment_length", segment_length)
    k = max(1, int(round(_BASE / dx)))
    if (y.size - 1) * dx <= _INIT:
        raise ValueError(
            f"elevation covers {(y.size - 1) * dx:.3g} m; the IRI needs more than the {_INIT:g} m "
            "of its start-up (ASTM E1926)"
        )
    slope = (y[k:] - y[:-k]) / (k * dx)  # 250 mm moving average, as a slope (m/m)
    n_init = min(slope.size, max(1, int(round(_INIT / dx))))
    s0 = (y[min(n_init, y.size - 1)] - y[0]) / (min(n_init, y.size - 1) * dx)
    A, B = golden_car_matrices()
    dt = dx / IRI_SPEED
    big = np.zeros((5, 5))
    big[:4, :4], big[:4, 4:] = A * dt, B * dt
    E = linalg.expm(big)  # zero-order hold on the slope: exact for a piecewise-linear profile
    # z_s' - z_u' [m/m]: in the slope formulation the states are slopes
    rel = np.abs(
        discrete_recurrence(
            E[:4, :4],
            E[:4, 4:],
            np.zeros((4, 1)),
            slope[None, :],
            x0=[s0, 0.0, s0, 0.0],
            C=[[1.0, 0.0, -1.0, 0.0]],
        )[0]
    )
    distance = np.arange(slope.size) * dx
    segments = []
    start = 0.0
    total = slope.size * dx
    while start < total - 1e-9:
        end = min(start + segment_length, total)
        if end - start >= 0.5 * segment_length or not segments:
            sel = (distance >= start - 1e-9) & (distance < end - 1e-9)
            segments.append(
                {"start": float(start), "end": float(end), "iri": float(1000 * rel[sel].mean())}
            )
        start = end
    return IRIResult(float(1000 * rel.mean()), segments)
