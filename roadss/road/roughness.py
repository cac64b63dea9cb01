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

from roadss.core.recurrence import discrete_recurrence
from roadss.core.validation import check_choice, check_positive, check_signal

__all__ = [
    "GOLDEN_CAR",
    "IRI_SPEED",
    "golden_car_matrices",
    "golden_car_response",
    "interval_iri",
    "IRIResult",
    "iri",
    "TrackPairIRI",
    "track_pair_iri",
]

#: Golden-car parameters per unit sprung mass (ASTM E1926).
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "mu": 0.15, "c": 6.0}
IRI_SPEED = 80.0 / 3.6  #: simulated speed [m/s]
_BASE = 0.25  # moving-average base length [m]
_INIT = 11.0  # initialisation length [m]
_MAX_STEP = 0.05  # longest step of the exact computation on irregular points [m]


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


def golden_car_response(n) -> np.ndarray:
    """The IRI's response to a profile harmonic: ``z_s' - z_u'`` per unit elevation.

    The golden car at 80 km/h behind the 250 mm moving average, at ``n`` cycles/m: what makes a
    profile's IRI from its spectrum. For a Gaussian profile of one-sided PSD G(n) [m^3], IRI =
    sqrt(2 / pi) sigma / v (the mean of a rectified Gaussian), ``sigma^2 = int |H(n)|^2 G(n) dn``
    and v = :data:`IRI_SPEED`.

    Parameters
    ----------
    n : array_like
        Spatial frequencies [cycles/m].

    Returns
    -------
    ndarray of complex
        H(n) [m/s per m], shape of ``n``.
    """
    n = np.asarray(n, dtype=float)
    A, B = golden_car_matrices()
    omega = 2 * np.pi * n.ravel() * IRI_SPEED
    lam, V = np.linalg.eig(A)
    left = np.array([0.0, 1.0, 0.0, -1.0]) @ V  # z_s' - z_u' on the modes
    right = np.linalg.solve(V, B[:, 0])
    H = (left * right / (1j * omega[:, None] - lam[None, :])).sum(axis=1)
    return (H * np.sinc(n.ravel() * _BASE)).reshape(n.shape)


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


def _response(x, y, uniform_k=None):
    """Rectified ``z_s' - z_u'`` at the evaluation points of a piecewise-linear profile.

    Returns the points p (m,), the length each point stands for w (m,) and ``abs(rel)`` (m,).
    """
    A, B = golden_car_matrices()
    h = np.diff(x)
    if uniform_k is not None:  # the ASTM discrete rule: a base of k samples
        step = (x[-1] - x[0]) / (x.size - 1)
        base = uniform_k * step
    else:
        base = _BASE if np.median(h) < _BASE else None
    if base is None:  # spacing of 250 mm or more: the slope between consecutive points
        p, s = x[:-1], np.diff(y) / h
    else:
        # the 250 mm moving average of a piecewise-linear profile has the slope
        # (y(p + b) - y(p)) / b, linear between the points x_i and x_i - b
        cand = np.sort(np.concatenate([x, x - base]))
        cand = cand[(cand >= x[0] - 1e-12) & (cand <= x[-1] - base + 1e-9)]
        keep = np.concatenate([[True], np.diff(cand) > 1e-9 * max(1.0, abs(x[-1]))])
        p = cand[keep]
        s = (np.interp(p + base, x, y) - np.interp(p, x, y)) / base
    # The moving average's slope is linear between its breakpoints (a first-order hold is
    # exact); without the average it is constant over each interval (a zero-order hold is).
    # The ASTM rule on a uniform grid holds the slope constant over a step, and is kept there.
    linear = base is not None and uniform_k is None
    if uniform_k is None and p.size > 1:
        # points added inside long steps change nothing in the dynamics and let the
        # trapezoid rule follow |rel| closely
        n_sub = np.maximum(1, np.ceil(np.diff(p) / _MAX_STEP).astype(int))
        if np.any(n_sub > 1):
            frac = np.concatenate([np.arange(m) / m for m in n_sub])
            left = np.repeat(np.arange(p.size - 1), n_sub)
            fine = np.append(p[left] + frac * np.diff(p)[left], p[-1])
            s = np.interp(fine, p, s) if linear else s[np.append(left, p.size - 1)]
            p = fine
    if uniform_k is not None:
        init = min(s.size, max(1, int(round(round(_INIT / step, 6))))) * step
        init = min(init, x[-1] - x[0])
    else:
        init = min(_INIT, x[-1] - x[0])
    s0 = (np.interp(x[0] + init, x, y) - y[0]) / init
    steps = np.diff(p)
    w = np.append(steps, steps[-1] if steps.size else h[0])
    # x+ = Phi x + G0 s_j + G1 s_j+1 over each step
    dt = steps / IRI_SPEED
    big = np.zeros((steps.size, 6, 6))
    big[:, :4, :4] = A[None] * dt[:, None, None]
    big[:, :4, 4] = B[None, :, 0] * dt[:, None]
    big[:, 4, 5] = 1.0
    E = linalg.expm(big)
    Phi, G1, G2 = E[:, :4, :4], E[:, :4, 4], E[:, :4, 5]
    G0, G1 = (G1 - G2, G2) if linear else (G1, np.zeros_like(G1))
    state = np.array([s0, 0.0, s0, 0.0])
    rel = np.empty(p.size)
    for j in range(p.size):
        rel[j] = state[0] - state[2]
        if j < steps.size:
            state = Phi[j] @ state + G0[j] * s[j] + G1[j] * s[j + 1]
    rel = np.abs(rel)
    if uniform_k is None and rel.size > 1:
        # |rel| over each step by the trapezoid rule, given to the step's start point (the
        # ASTM rule on a uniform grid takes the start value alone)
        rel = np.append(0.5 * (rel[:-1] + rel[1:]), rel[-1])
    return p, w, rel


def _segments(q, w, rel, segment_length):
    """Length-weighted IRI [m/km] of consecutive segments of the positions q (from 0).

    q is increasing, so the points of a segment, ``start - 1e-9 <= q < end - 1e-9``, are one
    run of indices, found by bisection (:func:`numpy.searchsorted`) instead of a mask over
    the whole profile per segment; the run is copied, so the sums see the same contiguous
    values a mask would select, and give the same bits.
    """
    segments, start, total = [], 0.0, q[-1] + w[-1]
    while start < total - 1e-9:
        end = min(start + segment_length, total)
        if end - start >= 0.5 * segment_length or not segments:
            a, b = np.searchsorted(q, (start - 1e-9, end - 1e-9), side="left")
            ws, rs = w[a:b].copy(), rel[a:b].copy()
            value = 1000 * np.dot(ws, rs) / ws.sum()
            segments.append({"start": float(start), "end": float(end), "iri": float(value)})
        start = end
    return segments


def iri(
    elevation,
    dx: float = None,
    segment_length: float = 100.0,
    distance=None,
    start: str = "continuous",
) -> IRIResult:
    """IRI of a longitudinal profile, whole and per segment, on any sampling.

    The profile is taken as piecewise linear between its points. On a uniform grid the ASTM
    E1926 rule applies as it stands (a moving average over the k samples nearest 250 mm, the
    slope held between samples). Given irregular ``distance``, the same model is solved
    exactly on the points given, without resampling: the slope of the 250 mm moving average of
    the piecewise-linear profile is evaluated at every point and every point less 250 mm, held
    over each step, and the golden car advanced by the matrix exponential of each step; each
    point weighs the length of its step. On uniform points both agree to rounding.

    Parameters
    ----------
    elevation : array_like, shape (n,)
        Profile elevation [m] (absolute elevations and grade are fine).
    dx : float, optional
        Sample spacing [m] of a uniform profile (ASTM E1926 asks for 0.25 m or finer).
    segment_length : float
        Segment length [m] for the per-segment IRI; a last, shorter segment is kept when at
        least half as long.
    distance : array_like, shape (n,), optional
        Distance of each point [m], strictly increasing, regular or not (instead of ``dx``).
    start : {"continuous", "segment"}
        ``"continuous"``: one run over the whole profile, started from the slope of its first
        11 m (ASTM E1926); segments are parts of that run. ``"segment"``: every segment is run
        on its own, started from the slope of its own first 11 m, as if profiled alone.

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
    check_positive("segment_length", segment_length)
    check_choice("start", start, ("continuous", "segment"))
    if (dx is None) == (distance is None):
        raise ValueError("give either dx (a uniform profile) or distance (any sampling), not both")
    if distance is None:
        check_positive("dx", dx)
        x = np.arange(y.size) * float(dx)
    else:
        x = check_signal("distance", distance, ndim=1, min_length=2)
        if x.size != y.size:
            raise ValueError(f"distance holds {x.size} points, elevation {y.size}")
        if np.any(np.diff(x) <= 0):
            raise ValueError("distance must be strictly increasing")
        x = x - x[0]
    if x[-1] <= _INIT:
        raise ValueError(
            f"elevation covers {x[-1]:.3g} m; the IRI needs more than the {_INIT:g} m "
            "of its start-up (ASTM E1926)"
        )
    step = x[-1] / (x.size - 1)
    # Points within 1e-4 of a step of a uniform grid are that grid (distances printed to 7
    # digits, or time x speed from a time column): the ASTM rule applies as it stands, where
    # the exact route would see each point and its neighbour less 250 mm a rounding apart.
    uniform = bool(np.max(np.abs(x - step * np.arange(x.size))) <= 1e-4 * step)
    if uniform:
        x = step * np.arange(x.size)
    # samples in the 250 mm base; 0.25 / dx rounded first, so that a uniform grid read from
    # a file (steps equal to ~1e-13) gets the k of its nominal step
    k = max(1, int(round(round(_BASE / step, 6)))) if uniform else None
    if uniform and start == "continuous":
        p, w, rel = _uniform_response(y, step, k)
    else:
        p, w, rel = _response(x, y, k)
    segments = _segments(p - p[0], w, rel, segment_length)
    if start == "segment":  # every segment run on its own points, from its own first 11 m
        weighted, length = 0.0, 0.0
        for seg in segments:
            inside = (x >= seg["start"] + p[0] - 1e-9) & (x <= seg["end"] + p[0] + 1e-9)
            if x[inside][-1] - x[inside][0] <= _INIT:
                raise ValueError(
                    f"segment {seg['start']:g}-{seg['end']:g} m is too short to start on its own "
                    f"{_INIT:g} m (start='segment')"
                )
            _, ws, rs = _response(x[inside], y[inside], k)
            seg["iri"] = float(1000 * np.dot(ws, rs) / ws.sum())
            weighted, length = weighted + np.dot(ws, rs), length + ws.sum()
        return IRIResult(float(1000 * weighted / length), segments)
    return IRIResult(float(1000 * np.dot(w, rel) / w.sum()), segments)


def interval_iri(elevation, dx: float, edges) -> np.ndarray:
    """IRI [m/km] of consecutive intervals of one continuous run over a uniform profile.

    The golden car runs once over the whole profile (ASTM E1926, started from its first 11 m),
    and each interval's IRI is that run's rectified slope averaged over the interval: what a
    profiler reports for sections of one pass, and the same as the run up to the interval's
    end less the run up to its start. An interval needs the profile to reach past its end by
    the 250 mm base.

    Parameters
    ----------
    elevation : array_like [m], shape (n,)
        Profile elevation on a uniform grid.
    dx : float
        Sample spacing [m] (0.25 m or finer).
    edges : array_like [m], shape (m + 1,)
        Interval edges, increasing, in metres from the first sample; within the profile.

    Returns
    -------
    ndarray [m/km], shape (m,)
        Each interval's IRI.

    Examples
    --------
    A sine of 5 mm at 10 m wavelength, two 100 m intervals of a 500 m run:

    >>> import numpy as np
    >>> x = np.arange(0.0, 500.0, 0.05)
    >>> z = 0.005 * np.sin(2 * np.pi * x / 10.0)
    >>> np.round(interval_iri(z, 0.05, [100.0, 200.0, 300.0]), 2)
    array([2.52, 2.52])
    """
    y = check_signal("elevation", elevation, ndim=1, min_length=2)
    dx = check_positive("dx", dx)
    edges = np.asarray(edges, dtype=float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError("edges: expected at least two increasing distances [m]")
    k = max(1, int(round(round(_BASE / dx, 6))))
    reach = (y.size - 1 - k) * dx + dx
    if edges[0] < 0 or edges[-1] > reach + 1e-9:
        raise ValueError(
            f"edges: expected distances within the profile's 0-{reach:.6g} m (its length less "
            f"the 250 mm base), got {edges[0]:.6g}-{edges[-1]:.6g} m"
        )
    if reach <= _INIT:
        raise ValueError(
            f"elevation covers {reach:.3g} m; the IRI needs more than the {_INIT:g} m of its "
            "start-up (ASTM E1926)"
        )
    p, w, rel = _uniform_response(y, dx, k)
    total = np.concatenate([[0.0], np.cumsum(w * rel)])
    index = np.searchsorted(p, edges - 1e-9 * dx, side="left")
    count = np.diff(index)
    with np.errstate(invalid="ignore", divide="ignore"):
        return 1000 * np.diff(total[index]) / (count * dx)


def _uniform_response(y, dx, k):
    """The ASTM E1926 computation on a uniform grid, by the compiled recurrence."""
    slope = (y[k:] - y[:-k]) / (k * dx)  # 250 mm moving average, as a slope (m/m)
    n_init = min(slope.size, max(1, int(round(_INIT / dx))))
    s0 = (y[min(n_init, y.size - 1)] - y[0]) / (min(n_init, y.size - 1) * dx)
    A, B = golden_car_matrices()
    dt = dx / IRI_SPEED
    big = np.zeros((5, 5))
    big[:4, :4], big[:4, 4:] = A * dt, B * dt
    E = linalg.expm(big)  # zero-order hold on the slope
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
    return np.arange(slope.size) * dx, np.full(slope.size, dx), rel


@dataclass(frozen=True)
class TrackPairIRI:
    """IRI of two wheel tracks and the two-track measures road agencies report.

    Attributes
    ----------
    left, right : IRIResult
        IRI of each track.
    mean_track : IRIResult
        IRI of the mean of the two tracks (its ``iri`` is the HRI).
    """

    left: IRIResult
    right: IRIResult
    mean_track: IRIResult

    @property
    def mri(self) -> float:
        """Mean Roughness Index [m/km]: the mean of the two tracks' IRI."""
        return 0.5 * (self.left.iri + self.right.iri)

    @property
    def hri(self) -> float:
        """Half-car Roughness Index [m/km]: the IRI of the mean of the two tracks."""
        return self.mean_track.iri

    def to_dict(self) -> dict:
        """The measures as a JSON-ready dict.

        Returns
        -------
        dict
            ``iri_left``, ``iri_right``, ``mri``, ``hri`` [m/km] and ``segments``: per segment
            ``start``, ``end`` [m] and the same four values.
        """
        segments = [
            {
                "start": a["start"],
                "end": a["end"],
                "iri_left": a["iri"],
                "iri_right": b["iri"],
                "mri": 0.5 * (a["iri"] + b["iri"]),
                "hri": m["iri"],
            }
            for a, b, m in zip(self.left.segments, self.right.segments, self.mean_track.segments)
        ]
        return {
            "iri_left": self.left.iri,
            "iri_right": self.right.iri,
            "mri": self.mri,
            "hri": self.hri,
            "segments": segments,
        }


def track_pair_iri(
    left,
    right,
    dx: float = None,
    segment_length: float = 100.0,
    distance=None,
    start: str = "continuous",
) -> TrackPairIRI:
    """IRI of a left and a right wheel track, their MRI and their HRI, whole and per segment.

    Parameters
    ----------
    left, right : array_like, shape (n,)
        The two tracks' elevations [m], on the same points.
    dx : float, optional
        Sample spacing [m] of uniform tracks.
    segment_length : float
        Segment length [m].
    distance : array_like, shape (n,), optional
        Distance of each point [m] (instead of ``dx``).
    start : {"continuous", "segment"}
        Initialisation (see :func:`iri`).

    Returns
    -------
    TrackPairIRI
        Both tracks' IRI, the MRI and the HRI.

    Examples
    --------
    Identical tracks have HRI = MRI = their IRI; tracks in anti-phase have an HRI near 0:

    >>> import numpy as np
    >>> x = np.arange(0.0, 300.0, 0.05)
    >>> z = 0.004 * np.sin(2 * np.pi * x / 8.0)
    >>> same, opposite = track_pair_iri(z, z, dx=0.05), track_pair_iri(z, -z, dx=0.05)
    >>> round(same.hri - same.mri, 9), round(opposite.hri, 9)
    (0.0, 0.0)
    """
    a = check_signal("left", left, ndim=1)
    b = check_signal("right", right, ndim=1)
    if a.shape != b.shape:
        raise ValueError(f"left and right must hold the same points, got {a.size} and {b.size}")
    options = dict(dx=dx, segment_length=segment_length, distance=distance, start=start)
    return TrackPairIRI(iri(a, **options), iri(b, **options), iri(0.5 * (a + b), **options))
