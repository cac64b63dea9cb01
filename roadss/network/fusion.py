"""Profile fusion: the passes of one lane aligned to each other by their profiles, then averaged.

Each pass of a car along a lane (a road in one direction) gives the estimated road under its
front wheels on the pass's own chainage (:func:`pass_profiles`): the map-matched GPS position,
metres off, and the error wanders along the pass (a fix at 1 Hz every 10-25 m of road, each
metres off; :doc:`/network` has the measured figures). Averaged as placed, the passes blur
each other at the short wavelengths IRI feels; aligned first, the average of N passes has
about 1/N of a pass's noise variance.

**Alignment** (:func:`align_passes`). Each pass is compared with the others through a feature
of its two tracks: the slope of the profile band-passed to ``band_m`` (2-50 m), scaled to unit
rms. Why the slope: an ISO 8608 profile's displacement PSD falls as n^-2 (waviness 2), so its
slope has a flat PSD; the slope is the profile whitened, and every wavelength of the band weighs
alike in the correlation, where the displacement's correlation would be ruled by the long waves
that every road shares (a broad peak, a poor lag). Why that band: the estimate carries little
below 2 m (the car filters it, the noise fills it: its correlation between passes drops there)
and nothing reliable above 50 m (its drift). The lag is the peak of the masked normalised
cross-correlation (Padfield 2012: numerator and both energies over the overlap only, by FFT,
so passes covering different stretches compare fairly), the two tracks summed (one axle: one
lag), refined to a fraction of a sample by the parabola through the peak and its neighbours.

Why a curve per pass, and not one shift or a shift and a stretch: the GPS error wanders within
a pass, so one shift leaves most of it (the short waves out of phase), and so does a linear
stretch. Each pass is cut into windows of ``window`` metres (half overlapping); the windows'
correlation curves are summed, weighted by their overlap, to find the pass's lag within
+-``max_shift`` (the sum is not blurred by the wander, as one correlation of the whole pass
is); each window's own peak near that lag gives the error at the window's middle; and the
pass's error curve, linear between knots at most ``spacing`` metres apart, is fitted to them by
weighted least squares (each window weighted by its overlap times ``rho^2 / (1 - rho^2)``, the
information of a correlation; a small penalty on second differences bridges a window with no
clear peak; a window off the curve is dropped and the curve fitted again). Against what: a
first reference is chosen among the longest passes as the one that correlates best with the
others (so a bad pass is not taken as the reference); then, ``iterations`` times, each pass is
aligned to the mean of the *others* as aligned so far (the leave-one-out mean: a pass in its
own reference pulls its lag towards zero). The GPS is unbiased over many passes: at every
chainage the passes' errors are set to mean 0, so the fused profile sits where the passes' GPS
puts it on average. A pass whose correlation with the others, once placed, stays below
``min_correlation`` is not aligned and not used.

**Averaging** (:func:`fuse_passes`). The aligned passes are cut into wavelength bands
(``weight_bands``: octaves from 1 to 16 m, and the waves shorter and longer; zero-phase
Butterworth low-passes whose differences sum to the pass exactly) and each band is averaged
point by point with a weight per pass: the inverse of its own variance where each pass gives one
(``sigma``: one for every band, or one per band), else the inverse of the band's mean square
difference from the mean of the others (a pass's noise, as the others see it). Why per band: a
pass's noise depends on the wavelength through its speed and car (a slow car resolves the short
waves that a fast one smooths, and feels the long waves less), so one weight per pass gives a
pass that is good in one band and poor in another one compromise for both (measured in
:doc:`/network`). With three passes or more, a pass whose band rms difference from the
point-wise median of the passes exceeds ``outlier`` times the passes' median difference is left
out (one bad pass: a wrong car, a wrong road). Before averaging, each pass's waves longer than
the band (its difference from the consensus, smoothed over twice the band's longest wavelength)
are set to the consensus' (the estimates are zero mean over their own drives, and each drifts at
the long waves its car barely feels), so that a pass ending within the lane leaves no step
(docs/network has the figures). The fused profile keeps, at each point, the number of passes and
their weighted scatter: its ends, where a few passes remain and the cars slow for a junction,
drift at 20-50 m more than the part all passes cover.

**Its IRI** (:meth:`FusedProfile.corrected_iri`). Each pass's estimate is its smoother's gain
times the road plus its own noise (:mod:`roadss.filter.iri_correction`: IRI_est^2 =
g IRI^2 + IRI_noise^2). Averaged with weights w_kb (pass k, band b) summing to 1 over the passes,
the passes' noises are independent and add as sum_k c_k IRI_noise,k^2 with
c_k = sum_b w_kb^2 f_kb, f_kb the share of pass k's noise that the golden car feels in band b
(its difference from the others through the golden car's response, band by band); the gains,
which every pass shares, stay: sqrt(g) = sum_k w_k sqrt(g_k), with w_k = sum_b w_kb h_b the
pass's weight on the fused road's IRI (h_b the fused road's share alike). With one weight per
pass these are sum w_k^2 IRI_noise,k^2 and sum w_k sqrt(g_k). A single pass's noise and gain
roughly cancel on its IRI; the fused profile's IRI, the noise averaged away, reads low by the
gain unless it is corrected.
"""

from __future__ import annotations

import json
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import fft, signal

from roadss.core.files import write_text
from roadss.core.registry import WEIGHT_BANDS
from roadss.core.validation import check_positive
from roadss.road.files import write_erd
from roadss.road.roughness import golden_car_response, iri

__all__ = [
    "ALIGNMENT_COLUMNS",
    "FusedProfile",
    "PassProfile",
    "align_passes",
    "fuse_passes",
    "fuse_lanes",
    "pass_profiles",
    "write_fused",
]

#: The columns of :func:`align_passes`'s table, one row per pass.
ALIGNMENT_COLUMNS = (
    "drive",
    "vehicle",
    "shift",
    "warp",
    "correlation",
    "aligned",
    "knots",
    "shifts",
)
_MIN_WINDOWS = 3  # windows' lags needed to fit a shift curve
_REFERENCE_CANDIDATES = 4  # longest passes tried as the first reference
_SMOOTH = 0.1  # penalty on a shift curve's second differences, relative to a window's weight
_FRONT_ROADS = ("road_fl", "road_fr")  # the estimate's roads under the left and right tracks


@dataclass(frozen=True)
class PassProfile:
    """One pass's estimated left and right wheel tracks along one lane, on its own chainage.

    Attributes
    ----------
    road_id : str
        The road.
    direction : int
        +1 along the road's digitisation, -1 against it.
    first : int
        Index of the first grid point: sample k lies at chainage ``(first + k) * dx`` [m] on
        the pass's own (GPS-based) chainage.
    dx : float
        Grid spacing [m].
    tracks : ndarray [m], shape (2, n)
        Left and right track elevation (as seen in the direction of travel), in chainage order.
    time : ndarray [s], shape (n,)
        When the front axle passed each grid point, on the drive's time base.
    drive, vehicle, period : str
        The drive, its car and its period ("" when unknown).
    sigma : float, array_like or None
        The pass's own standard deviation of elevation error [m], where known: the averaging
        weighs by its inverse square. One number for every band of :func:`fuse_passes`'
        ``weight_bands``, or one per band, shape (n_bands,), the shortest waves first (a
        pass's error depends on the wavelength through its speed and car).
    iri_noise : ndarray or None
        Per track, shape (2,), the IRI^2 [(m/km)^2] that the estimate's noise adds at the
        pass's mean speed (:meth:`~roadss.filter.iri_correction.IRICorrection.noise_iri`
        squared), where the estimate gives it.
    iri_gain : ndarray or None
        Per track, shape (2,), the squared IRI's gain of the road through the smoother
        (:meth:`~roadss.filter.iri_correction.IRICorrection.gain`), likewise.
    """

    road_id: str
    direction: int
    first: int
    dx: float
    tracks: np.ndarray
    time: np.ndarray
    drive: str = ""
    vehicle: str = ""
    period: str = ""
    sigma: float | np.ndarray | None = None
    iri_noise: np.ndarray | None = None
    iri_gain: np.ndarray | None = None

    @property
    def chainage(self) -> np.ndarray:
        """The grid's chainage [m], shape (n,)."""
        return (self.first + np.arange(self.tracks.shape[1])) * self.dx

    @property
    def length(self) -> float:
        """The chainage covered [m]."""
        return (self.tracks.shape[1] - 1) * self.dx


@dataclass(frozen=True)
class FusedProfile:
    """A lane's fused left and right tracks, with the passes behind each point.

    Attributes
    ----------
    road_id : str
        The road.
    direction : int
        +1 along the road's digitisation, -1 against it.
    period : str
        The passes' period ("" when unknown).
    first : int
        Index of the first grid point: sample k lies at chainage ``(first + k) * dx`` [m].
    dx : float
        Grid spacing [m].
    tracks : ndarray [m], shape (2, n)
        Fused left and right track, in chainage order (NaN where no pass is used).
    n_passes : ndarray of int, shape (n,)
        Passes averaged at each point.
    scatter : ndarray [m], shape (2, n)
        Weighted standard deviation of those passes about the fused track (NaN below 2).
    alignment : pandas.DataFrame
        One row per pass (:data:`ALIGNMENT_COLUMNS`), with its ``band_weights`` (one per
        band of ``fuse_passes``' ``weight_bands``, the shortest first, each band's summing to
        1 over the passes used), its ``weight`` on the fused profile's IRI (the band weights,
        each band as much as the fused road's IRI lies in it; summing to 1), ``used`` and
        ``reason`` (why a pass is left out: ``unaligned``, ``outlier``; "" when used).
    iri_noise : ndarray or None
        Per track, shape (2,), the IRI^2 [(m/km)^2] that the passes' noise adds to the fused
        track, sum_k c_k IRI_noise,k^2 (module docstring); None unless every pass used gives
        its own.
    iri_gain : ndarray or None
        Per track, shape (2,), the squared IRI's gain of the road through the passes'
        smoothers, (sum w_k sqrt(g_k))^2; likewise.
    top_speed : ndarray [m/s] or None
        Per point, shape (n,), the speed of the fastest pass used there (from each pass's
        ``time``; NaN where none): where every pass was slow, the fused profile's long waves
        carry an error the passes share and averaging does not remove (at a constant 5 m/s
        one car's errors above 25 m correlate at 0.3 between noise draws: :doc:`/network`).
    weight_bands : tuple of float
        The wavelengths [m] at which the passes were cut into bands (``band_weights`` has one
        more entry: the waves shorter than the first, between each two, longer than the last).
    """

    road_id: str
    direction: int
    period: str
    first: int
    dx: float
    tracks: np.ndarray
    n_passes: np.ndarray
    scatter: np.ndarray
    alignment: pd.DataFrame = field(repr=False)
    iri_noise: np.ndarray | None = None
    iri_gain: np.ndarray | None = None
    top_speed: np.ndarray | None = None
    weight_bands: tuple = ()

    @property
    def chainage(self) -> np.ndarray:
        """The grid's chainage [m], shape (n,)."""
        return (self.first + np.arange(self.tracks.shape[1])) * self.dx

    def corrected_iri(self, iri) -> np.ndarray:
        """The road's IRI from the fused tracks' own, sqrt((IRI^2 - IRI_noise^2) / g).

        Parameters
        ----------
        iri : array_like, shape (2,) or (2, n)
            IRI [m/km] of the fused left and right tracks (over the whole profile or over
            intervals of it: :func:`~roadss.road.roughness.interval_iri`).

        Returns
        -------
        ndarray
            The road's IRI [m/km], the shape of ``iri``; 0 where the noise explains all of it.

        Raises
        ------
        ValueError
            When the passes gave no noise and gain (:func:`pass_profiles` without
            ``correction``).
        """
        if self.iri_noise is None or self.iri_gain is None:
            raise ValueError(
                "the fused profile has no IRI correction: its passes came without one (give "
                "pass_profiles the estimate's iri_correction)"
            )
        iri = np.asarray(iri, dtype=float)
        if iri.shape[:1] != (2,):
            raise ValueError(f"iri: expected shape (2,) or (2, n) (left, right), got {iri.shape}")
        shape = (2,) + (1,) * (iri.ndim - 1)
        noise, gain = self.iri_noise.reshape(shape), self.iri_gain.reshape(shape)
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.maximum(iri**2 - noise, 0.0) / gain)


def pass_profiles(
    road,
    direction,
    chainage,
    time,
    tracks,
    speed,
    road_ids,
    dx: float = 0.05,
    min_speed: float = 8.0,
    min_length: float = 50.0,
    max_step: float = 1.0,
    record_margin: float = 4.0,
    *,
    drive: str = "",
    vehicle: str = "",
    period: str = "",
    correction=None,
) -> list:
    """A drive's estimated tracks cut into its passes of each lane, each on a chainage grid.

    The samples are cut where the road or direction changes, where consecutive chainages are
    more than ``max_step`` apart (a gap) and where the speed is below ``min_speed`` (the
    estimate is poor there: :mod:`roadss.network.passes`); the first and last
    ``record_margin`` seconds of the record are left out (the smoother's start-up, whose error
    every pass that starts or ends there would bring to the fused profile); each stretch of at
    least ``min_length`` metres is interpolated linearly onto the grid points ``k * dx`` inside
    its chainage range.

    Parameters
    ----------
    road : array_like of int, shape (n,)
        The front axle's road position per sample (-1: off the network).
    direction : array_like of int, shape (n,)
        +1 along the road's digitisation, -1 against it.
    chainage : array_like [m], shape (n,)
        The front axle's chainage per sample (NaN off the network).
    time : array_like [s], shape (n,)
        The samples' times.
    tracks : array_like [m], shape (2, n)
        The estimated road under the front left and front right wheels.
    speed : array_like [m/s], shape (n,)
        The speed per sample.
    road_ids : sequence of str
        The network's road ids, by road position.
    dx : float
        Grid spacing [m].
    min_speed : float
        Least speed [m/s] of a sample kept.
    min_length : float
        Shortest stretch kept [m].
    max_step : float
        Largest chainage step [m] within a stretch.
    record_margin : float
        Time [s] left out at each end of the record, >= 0. The smoother starts from its prior
        and ends on one side's data: on the paper's car at 10-20 m/s and 20 dB its error was
        8-23 % of the road's 4-50 m band in the record's first 2 s and 2-12 % at 2-4 s,
        against 2-4 % beyond 8 s (:doc:`/network`).
    drive, vehicle, period : str
        Labels carried by every pass.
    correction : IRICorrection, optional
        The estimate's (``iri_correction``, its roads ``road_fl`` and ``road_fr`` the tracks):
        each pass then carries its noise and gain on the IRI at its mean speed
        (``PassProfile.iri_noise``, ``iri_gain``).

    Returns
    -------
    list of PassProfile
        The passes, in the order of the drive.
    """
    road = np.asarray(road)
    direction = np.asarray(direction)
    chainage = np.asarray(chainage, dtype=float)
    time = np.asarray(time, dtype=float)
    tracks = np.asarray(tracks, dtype=float)
    speed = np.asarray(speed, dtype=float)
    if tracks.ndim != 2 or tracks.shape[0] != 2:
        raise ValueError(f"tracks: expected shape (2, n) (left, right), got {tracks.shape}")
    sizes = (road.size, direction.size, chainage.size, time.size, tracks.shape[1], speed.size)
    if len(set(sizes)) != 1:
        raise ValueError(
            "road, direction, chainage, time, tracks, speed: expected one value per sample, "
            f"got {', '.join(map(str, sizes))}"
        )
    dx = check_positive("dx", dx)
    check_positive("min_length", min_length)
    check_positive("max_step", max_step)
    if not record_margin >= 0:
        raise ValueError(f"record_margin: expected seconds >= 0, got {record_margin!r}")
    keep = (road >= 0) & np.isfinite(chainage) & (np.abs(direction) == 1) & (speed >= min_speed)
    if time.size:
        keep &= (time >= time[0] + record_margin) & (time <= time[-1] - record_margin)
    new = np.ones(road.size, dtype=bool)
    new[1:] = (
        (road[1:] != road[:-1])
        | (direction[1:] != direction[:-1])
        | ~keep[:-1]
        | (np.abs(np.diff(np.where(keep, chainage, 0.0))) > max_step)
    )
    stretch = np.cumsum(new)
    out = []
    for label in np.unique(stretch[keep]):
        at = np.flatnonzero((stretch == label) & keep)
        d = int(direction[at[0]])
        along = np.maximum.accumulate(d * chainage[at])  # never backwards within a stretch
        forward = np.concatenate([[True], np.diff(along) > 0])
        along, at = along[forward], at[forward]
        if along.size < 2 or along[-1] - along[0] < min_length:
            continue
        c, order = d * along, slice(None, None, d)  # chainage, and the samples in its order
        first = int(np.ceil(c.min() / dx - 1e-9))
        last = int(np.floor(c.max() / dx + 1e-9))
        grid = np.arange(first, last + 1) * dx
        xs = c[order]
        values = np.vstack([np.interp(grid, xs, tracks[k, at][order]) for k in range(2)])
        noise = gain = None
        if correction is not None:
            mean_speed = float(np.mean(speed[at]))
            noise = np.array([correction.noise_iri(r, mean_speed) ** 2 for r in _FRONT_ROADS])
            gain = np.array([correction.gain(r, mean_speed) for r in _FRONT_ROADS])
        out.append(
            PassProfile(
                road_id=str(road_ids[int(road[at[0]])]),
                direction=d,
                first=first,
                dx=dx,
                tracks=values,
                time=np.interp(grid, xs, time[at][order]),
                drive=drive,
                vehicle=vehicle,
                period=period,
                iri_noise=noise,
                iri_gain=gain,
            )
        )
    return out


def _check_passes(passes) -> list:
    """The passes as a list, checked to be of one lane and grid."""
    passes = list(passes)
    if not passes:
        raise ValueError("passes: expected at least one PassProfile, got none")
    for p in passes:
        if not isinstance(p, PassProfile):
            raise TypeError(f"passes: expected PassProfile items, got {type(p).__name__}")
        if p.tracks.ndim != 2 or p.tracks.shape[0] != 2 or p.tracks.shape[1] < 2:
            raise ValueError(
                f"passes: pass {p.drive!r} has tracks of shape {p.tracks.shape}; expected (2, n)"
            )
        if not np.all(np.isfinite(p.tracks)):
            raise ValueError(f"passes: pass {p.drive!r} has non-finite elevations")
    lanes = {(p.road_id, p.direction) for p in passes}
    if len(lanes) != 1:
        raise ValueError(f"passes: expected passes of one road and direction, got {sorted(lanes)}")
    steps = {p.dx for p in passes}
    if len(steps) != 1:
        raise ValueError(f"passes: expected one grid spacing dx, got {sorted(steps)}")
    return passes


def _band(x, dx, band_m):
    """``x`` band-passed to ``band_m`` (a 2nd-order Butterworth, zero phase) along its last axis.

    Extended at each end by its odd reflection over the longest wavelength: the filter's memory
    (a default pad of a few samples leaves a transient at each end as large as the signal).
    """
    short, long_ = band_m
    sos = signal.butter(2, [1.0 / long_, 1.0 / short], btype="bandpass", fs=1.0 / dx, output="sos")
    pad = min(x.shape[-1] - 1, int(round(long_ / dx)))
    return signal.sosfiltfilt(sos, x, axis=-1, padlen=pad)


def _feature(p: PassProfile, band_m) -> np.ndarray:
    """The pass's band-passed slope per track, unit rms over both: shape (2, n)."""
    band = _band(np.gradient(p.tracks, p.dx, axis=1), p.dx, band_m)
    rms = np.sqrt(np.mean(band**2))
    return band / rms if rms > 0 else band


def _correlate(a, b, size):
    """Cross-correlation ``c[L] = sum_x a(x + L) b(x)`` along the last axis, summed over the
    axis before it (the tracks), lags mod ``size``."""
    spectrum = np.sum(fft.rfft(a, size, axis=-1) * np.conj(fft.rfft(b, size, axis=-1)), axis=-2)
    return fft.irfft(spectrum, size, axis=-1)


def _ncc(a, ma, b, mb, max_lag, min_overlap):
    """Masked normalised cross-correlation of ``a`` (mask ``ma``) against ``b`` (mask ``mb``)
    at lags ``-max_lag..max_lag`` [samples]: the numerator and both energies over the overlap
    only. ``a`` and ``b`` are ``(..., tracks, n)``, the masks ``(..., n)``; returns the lags, and
    the correlation and the overlap [samples], ``(..., lags)``."""
    size = fft.next_fast_len(max(a.shape[-1], b.shape[-1]) + max_lag + 1)  # no wrap-around
    lags = np.arange(-max_lag, max_lag + 1)
    ma, mb = ma[..., None, :], mb[..., None, :]
    num = _correlate(a * ma, b * mb, size)[..., lags]
    ea = _correlate(a**2 * ma, np.broadcast_to(mb, b.shape), size)[..., lags]
    eb = _correlate(np.broadcast_to(ma, a.shape), b**2 * mb, size)[..., lags]
    overlap = _correlate(ma, mb, size)[..., lags]
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = num / np.sqrt(ea * eb)
    rho[~np.isfinite(rho) | (overlap < min_overlap - 0.5)] = -np.inf
    return lags, rho, overlap


def _peak(lags, rho):
    """The lag [samples] at the peak, refined by a parabola, and the peak's value."""
    k = int(np.argmax(rho))
    if not np.isfinite(rho[k]):
        return np.nan, -np.inf
    if 0 < k < rho.size - 1 and np.isfinite(rho[k - 1]) and np.isfinite(rho[k + 1]):
        y0, y1, y2 = rho[k - 1], rho[k], rho[k + 1]
        curvature = y0 - 2 * y1 + y2
        if curvature < 0:
            delta = 0.5 * (y0 - y2) / curvature
            return lags[k] + delta, y1 - 0.25 * (y0 - y2) * delta
    return float(lags[k]), float(rho[k])


def _on_grid(values, p: PassProfile, start, size, knots, shifts):
    """A pass's rows placed on the common grid (``start`` its first index): the value at
    chainage c is the pass's at c + e(c), e interpolated linearly between ``knots`` [m] and held
    beyond them (NaN where the pass does not reach)."""
    c = (start + np.arange(size)) * p.dx
    s = c + np.interp(c, knots, shifts)
    x = p.chainage
    return np.vstack([np.interp(s, x, row, left=np.nan, right=np.nan) for row in values])


class _Lane:
    """The passes' features on one common grid, and the alignment's bookkeeping."""

    def __init__(self, passes, band_m, max_shift):
        self.passes = passes
        self.dx = passes[0].dx
        self.features = [_feature(p, band_m) for p in passes]
        margin = int(np.ceil(max_shift / self.dx)) + 1
        self.start = min(p.first for p in passes) - margin
        self.size = max(p.first + p.tracks.shape[1] for p in passes) + margin - self.start

    def raw(self, k):
        """Pass k's feature and mask on the common grid, as placed by its own chainage."""
        p = self.passes[k]
        a = np.zeros((2, self.size))
        m = np.zeros(self.size)
        i = p.first - self.start
        a[:, i : i + p.tracks.shape[1]] = self.features[k]
        m[i : i + p.tracks.shape[1]] = 1.0
        return a, m

    def aligned(self, k, knots, shifts):
        """Pass k's feature placed by its shift curve, zero outside, and its mask."""
        a = _on_grid(self.features[k], self.passes[k], self.start, self.size, knots, shifts)
        m = np.isfinite(a[0]).astype(float)
        return np.nan_to_num(a), m


def _padded(x, lo, hi):
    """``x[..., lo:hi]``, zeros where ``lo:hi`` reaches outside ``x``."""
    out = np.zeros(x.shape[:-1] + (hi - lo,))
    a, b = max(lo, 0), min(hi, x.shape[-1])
    if b > a:
        out[..., a - lo : b - lo] = x[..., a:b]
    return out


def _window_curves(lane, k, ref, ref_mask, max_lag, n_win, around=0):
    """Correlation curves of pass k's windows with the reference, at lags ``around - max_lag..
    around + max_lag`` [samples].

    A window of the pass at samples ``lo:lo + n`` is correlated over slices of both, the pass's
    ``lo - max_lag:lo + n + max_lag`` (masked to the window) and the reference's from
    ``lo - max_lag - around`` (lag l of the slices is lag ``around + l`` of the whole). Returns
    the lags [samples], and per window its first sample, its correlation curve and its overlap
    [samples] at each lag.
    """
    p = lane.passes[k]
    a, _ = lane.raw(k)
    i0, n = p.first - lane.start, p.tracks.shape[1]
    n_win = min(n_win, n)
    starts = list(range(i0, i0 + n - n_win + 1, max(1, n_win // 2)))
    if starts[-1] != i0 + n - n_win:  # the last window ends with the pass
        starts.append(i0 + n - n_win)
    mask = np.zeros(n_win + 2 * max_lag)
    mask[max_lag : max_lag + n_win] = 1.0
    spans = [(lo - max_lag, lo + n_win + max_lag) for lo in starts]
    lags, rho, overlap = _ncc(
        np.stack([_padded(a, *span) for span in spans]),
        np.broadcast_to(mask, (len(spans), mask.size)),
        np.stack([_padded(ref, lo - around, hi - around) for lo, hi in spans]),
        np.stack([_padded(ref_mask, lo - around, hi - around) for lo, hi in spans]),
        max_lag,
        n_win // 2,
    )
    return lags + around, n_win, list(zip(starts, rho, overlap))


def _knots(p: PassProfile, spacing) -> np.ndarray:
    """Chainages [m] of a pass's shift curve: its ends and evenly between, ``spacing`` or less
    apart."""
    lo, hi = p.first * p.dx, p.first * p.dx + p.length
    return np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / spacing)) + 1))


def _fit_curve(knots, centres, lags, weights, smooth):
    """Shifts at ``knots`` through the windows' lags: weighted least squares on the hat functions
    of the knots, with a penalty ``smooth`` (relative to the mean weight) on second differences
    (a knot no window informs takes its neighbours' line); a window off the curve by more than
    three times the median (and 0.5 m) is dropped and the curve fitted again."""
    c, y, w = (np.asarray(v, dtype=float) for v in (centres, lags, weights))
    n = knots.size
    hats = np.vstack([np.interp(c, knots, np.eye(n)[j]) for j in range(n)]).T
    second = np.diff(np.eye(n), 2, axis=0)
    for _ in range(2):
        scale = smooth * w.mean()
        design = np.vstack([hats * np.sqrt(w)[:, None], np.sqrt(scale) * second])
        target = np.concatenate([y * np.sqrt(w), np.zeros(second.shape[0])])
        shifts, *_ = np.linalg.lstsq(design, target, rcond=None)
        resid = np.abs(y - hats @ shifts)
        good = resid <= max(0.5, 3.0 * np.median(resid))
        if good.all() or good.sum() < _MIN_WINDOWS:
            break
        hats, y, w = hats[good], y[good], w[good]
    return shifts


def _lag_model(lane, k, ref, ref_mask, max_lag, n_win, search, spacing, min_correlation, around=0):
    """Pass k's shift curve against the reference (knots [m], shifts [m]) and its correlation.

    The lag is the peak of the windows' correlation curves summed, each weighted by its
    overlap (a pass's drift blurs the lag of the whole, not a window's); then each window's own
    peak within ``search`` samples of it gives the shift at the window's middle, weighted by its
    overlap times ``rho^2 / (1 - rho^2)`` (the information of a correlation), and the curve
    through them has knots ``spacing`` metres apart (:func:`_fit_curve`; ``spacing`` None:
    one shift for the whole pass). Lags are searched within ``max_lag`` of ``around``.
    """
    lags, n_win, curves = _window_curves(lane, k, ref, ref_mask, max_lag, n_win, around)
    total = sum(np.where(np.isfinite(rho), rho, 0.0) * overlap for _, rho, overlap in curves)
    weight = sum(np.where(np.isfinite(rho), overlap, 0.0) for _, rho, overlap in curves)
    with np.errstate(invalid="ignore", divide="ignore"):
        summed = np.where(weight > 0, total / weight, -np.inf)
    lag, _ = _peak(lags, summed)
    p = lane.passes[k]
    ends = _knots(p, np.inf)
    if not np.isfinite(lag):
        return ends, np.zeros(2), -np.inf
    knots, shifts = ends, np.full(2, lag * lane.dx)
    if spacing is not None and len(curves) >= _MIN_WINDOWS:
        near = np.abs(lags - lag) <= search
        centres, found, weights = [], [], []
        for lo, rho, overlap in curves:
            local, peak = _peak(lags[near], rho[near])
            if not np.isfinite(local) or peak < min_correlation:
                continue
            peak = min(peak, 0.99)  # the parabola may overshoot 1
            found.append(local * lane.dx)
            centres.append((lane.start + lo + 0.5 * n_win) * lane.dx - local * lane.dx)
            weights.append(overlap[lags == round(local)][0] * peak**2 / (1.0 - peak**2))
        if len(found) >= _MIN_WINDOWS:
            knots = _knots(p, spacing)
            shifts = _fit_curve(knots, centres, found, weights, _SMOOTH)
    return knots, shifts, _aligned_correlation(lane, k, knots, shifts, ref, ref_mask)


def _aligned_correlation(lane, k, knots, shifts, ref, ref_mask):
    """Correlation of pass k's feature, placed by its shift curve, with the reference."""
    a, m = lane.aligned(k, knots, shifts)
    both = m * ref_mask
    num = np.sum(a * ref * both)
    den = np.sqrt(np.sum(a**2 * both) * np.sum(ref**2 * both))
    return float(num / den) if den > 0 else -np.inf


def _gauge(passes, table, used) -> list:
    """The shift curves of ``table`` less, at each chainage, the mean of the curves of the
    passes ``used`` that reach it (the GPS unbiased over many passes): new shifts per pass."""
    dx = passes[0].dx
    lo = min(table["knots"].iat[k][0] for k in used)
    hi = max(table["knots"].iat[k][-1] for k in used)
    grid = np.arange(np.floor(lo / dx), np.ceil(hi / dx) + 1) * dx
    total, count = np.zeros(grid.size), np.zeros(grid.size)
    for k in used:
        knots, shifts = table["knots"].iat[k], table["shifts"].iat[k]
        inside = (grid >= knots[0]) & (grid <= knots[-1])
        total[inside] += np.interp(grid[inside], knots, shifts)
        count[inside] += 1
    reached = count > 0
    mean = np.interp(grid, grid[reached], total[reached] / count[reached])
    return [
        np.asarray(shifts) - np.interp(knots, grid, mean)
        for knots, shifts in zip(table["knots"], table["shifts"])
    ]


def _alignment_table(passes, knots, shifts, correlation, aligned) -> pd.DataFrame:
    """The table of :func:`align_passes` from each pass's curve."""
    mean = [
        float(np.trapezoid(e, c) / (c[-1] - c[0])) if c[-1] > c[0] else float(e[0])
        for c, e in zip(knots, shifts)
    ]
    return pd.DataFrame(
        {
            "drive": [p.drive for p in passes],
            "vehicle": [p.vehicle for p in passes],
            "shift": mean,
            "warp": [float(np.max(e) - np.min(e)) for e in shifts],
            "correlation": np.asarray(correlation, dtype=float),
            "aligned": np.asarray(aligned, dtype=bool),
            "knots": [np.asarray(c, dtype=float) for c in knots],
            "shifts": [np.asarray(e, dtype=float) for e in shifts],
        },
        columns=list(ALIGNMENT_COLUMNS),
    )


def align_passes(
    passes,
    max_shift: float = 25.0,
    band_m=(2.0, 50.0),
    window: float = 20.0,
    spacing: float | None = 10.0,
    iterations: int = 3,
    min_correlation: float = 0.3,
) -> pd.DataFrame:
    """Each pass's chainage error along the lane, from its profile's correlation with the others.

    The module docstring says how. A pass's error at chainage c is e(c), linear between its
    knots: its profile's value at c + e(c) is the road's at c.

    Parameters
    ----------
    passes : sequence of PassProfile
        Passes of one road and direction, on one grid spacing.
    max_shift : float
        Largest chainage error searched [m], each way.
    band_m : (float, float)
        Shortest and longest wavelength [m] of the feature correlated.
    window : float
        Length [m] of the windows whose lags give the shift curve.
    spacing : float or None
        Largest distance [m] between the knots of a pass's shift curve; None: one shift per
        pass.
    iterations : int
        Rounds of alignment against the leave-one-out mean (>= 1).
    min_correlation : float
        Least correlation of an aligned pass with the others, once placed (and least peak of
        a window used for the curve).

    Returns
    -------
    pandas.DataFrame
        One row per pass, in order (:data:`ALIGNMENT_COLUMNS`): ``shift`` (the mean of its
        error over its chainage [m]), ``warp`` (the error's range [m]), ``correlation``,
        ``aligned``, ``knots`` and ``shifts`` (its curve: chainages and errors [m], arrays).
        At every chainage the aligned passes' errors have mean 0; a pass not aligned has
        errors NaN.
    """
    passes = _check_passes(passes)
    max_shift = check_positive("max_shift", max_shift)
    window = check_positive("window", window)
    if spacing is not None:
        spacing = check_positive("spacing", spacing)
    short, long_ = (float(v) for v in band_m)
    if not 0 < short < long_:
        raise ValueError(
            f"band_m: expected (shortest, longest) with 0 < shortest < longest, got {band_m!r}"
        )
    if not 2 * passes[0].dx < short:
        raise ValueError(
            f"band_m: the shortest wavelength {short:g} m needs a grid finer than half of it, "
            f"got dx {passes[0].dx:g} m"
        )
    if (
        isinstance(iterations, bool)
        or not isinstance(iterations, (int, np.integer))
        or iterations < 1
    ):
        raise ValueError(f"iterations: expected an integer >= 1, got {iterations!r}")
    if not 0 < min_correlation < 1:
        raise ValueError(f"min_correlation: expected a value in (0, 1), got {min_correlation!r}")
    n = len(passes)
    knots = [_knots(p, np.inf) for p in passes]
    shifts = [np.zeros(2) for _ in passes]
    peak = np.full(n, np.nan)
    aligned = np.ones(n, dtype=bool)
    if n > 1:
        lane = _Lane(passes, (short, long_), max_shift)
        max_lag = int(np.ceil(max_shift / lane.dx))
        n_win = int(round(window / lane.dx))
        search = int(np.ceil(min(max_shift, 5.0) / lane.dx))

        def model(k, ref, ref_mask, around=None):
            if around is None:  # the whole range
                return _lag_model(
                    lane, k, ref, ref_mask, max_lag, n_win, search, spacing, min_correlation
                )
            return _lag_model(  # near the pass's shift so far
                lane, k, ref, ref_mask, search, n_win, search, spacing, min_correlation, around
            )

        # the first reference: of the longest passes, the one the others agree with best
        order = np.argsort([-p.tracks.shape[1] for p in passes], kind="stable")
        best = None
        for r in order[:_REFERENCE_CANDIDATES]:
            ref, ref_mask = lane.raw(r)
            found = [
                (knots[r], np.zeros(2), 1.0) if k == r else model(k, ref, ref_mask)
                for k in range(n)
            ]
            score = np.median([f[2] for k, f in enumerate(found) if k != r])
            if best is None or score > best[0]:
                best = (score, found)
        knots, shifts, peak = (list(v) for v in zip(*best[1]))
        peak = np.array(peak)
        aligned = peak >= min_correlation
        for _ in range(iterations):
            if aligned.sum() < 2:
                break
            placed = {k: lane.aligned(k, knots[k], shifts[k]) for k in np.flatnonzero(aligned)}
            total = sum(a * m for a, m in placed.values())
            count = sum(m for _, m in placed.values())
            for k in range(n):  # each pass against the mean of the others (leave one out)
                own, own_mask = placed.get(k, (0.0, 0.0))
                others = count - own_mask
                with np.errstate(invalid="ignore", divide="ignore"):
                    ref = np.where(others > 0, (total - own * own_mask) / others, 0.0)
                around = None
                if aligned[k]:
                    around = int(round(np.mean(shifts[k]) / lane.dx))
                knots[k], shifts[k], peak[k] = model(k, ref, (others > 0).astype(float), around)
            aligned = peak >= min_correlation
            if aligned.any():
                table = _alignment_table(passes, knots, shifts, peak, aligned)
                shifts = _gauge(passes, table, np.flatnonzero(aligned))
        shifts = [e if ok else np.full(e.size, np.nan) for e, ok in zip(shifts, aligned)]
    return _alignment_table(passes, knots, shifts, peak, aligned)


def _span(y) -> slice:
    """The span of finite values of a placed pass (one contiguous run)."""
    finite = np.flatnonzero(np.isfinite(y[0]))
    return slice(finite[0], finite[-1] + 1)


def _placed(passes, table, used, start, size, longest) -> dict:
    """The passes ``used`` placed on the common grid by their shift models, each pass's long
    waves set to the consensus' (the point-wise median): ``{k: (2, size)}``.

    A pass's difference from the consensus is smoothed by a Hann window of twice ``longest``
    [m] (the band's longest wavelength: the window's response is 1/2 at twice it and 0 at it,
    so the band is kept) and taken off. Where only a constant was taken off (each pass's mean
    level), the passes' own drifts at the long waves (a single pass's coherence with the truth
    falls to 0.94 at 50 m) made a step in the average wherever a pass began or ended.
    """
    placed = {}
    for k in used:
        row = table.iloc[k]
        y = _on_grid(passes[k].tracks, passes[k], start, size, row["knots"], row["shifts"])
        if np.isfinite(y[0]).sum() >= 2:
            placed[k] = y
    if len(placed) > 1:
        with warnings.catch_warnings():  # points no pass reaches: all NaN, as meant
            warnings.simplefilter("ignore", RuntimeWarning)
            consensus = np.nanmedian(np.stack(list(placed.values())), axis=0)
        window = np.hanning(int(round(2.0 * longest / passes[0].dx)) | 1)[None]
        for k, y in placed.items():
            difference = y - consensus
            known = np.isfinite(difference)
            total = signal.fftconvolve(np.where(known, difference, 0.0), window, "same", axes=1)
            weight = signal.fftconvolve(known.astype(float), window, "same", axes=1)
            reach = weight > 1e-6 * window.sum()  # the window's sum is its peak's scale
            level = np.nanmean(difference, axis=1, keepdims=True)
            with np.errstate(invalid="ignore", divide="ignore"):
                placed[k] = y - np.where(reach, total / weight, level)
    return placed


def _top_speed(passes, table, placed, start, size) -> np.ndarray:
    """The speed [m/s] of the fastest of the ``placed`` passes at each point of the common grid
    (each pass's from its ``time`` between grid points, placed by its shift curve; NaN where no
    pass is)."""
    top = np.full(size, np.nan)
    for k in placed:
        p = passes[k]
        with np.errstate(divide="ignore"):
            speed = np.abs(p.dx / np.gradient(p.time))
        row = table.iloc[k]
        on = _on_grid(speed[None], p, start, size, row["knots"], row["shifts"])[0]
        top = np.fmax(top, on)
    return top


def _check_edges(weight_bands, dx) -> tuple:
    """The band edges [m]: increasing, longer than the grid's shortest wave (2 ``dx``); none:
    one weight per pass."""
    try:
        if isinstance(weight_bands, (str, bytes)):
            raise TypeError
        edges = tuple(float(e) for e in weight_bands)
    except (TypeError, ValueError):
        raise TypeError(
            f"weight_bands: expected a sequence of wavelengths [m], got {weight_bands!r}"
        ) from None
    if any(not e > 2 * dx for e in edges) or np.any(np.diff(edges) <= 0):
        raise ValueError(
            f"weight_bands: expected increasing wavelengths [m] longer than twice the grid "
            f"spacing ({2 * dx:g} m), got {weight_bands!r}"
        )
    return edges


def _low(x, dx, wavelength):
    """``x`` low-passed to the waves longer than ``wavelength`` [m] along its last axis (a
    2nd-order Butterworth, zero phase), extended at each end by its mirror image over twice the
    wavelength: an odd reflection would pin the low-passed ends to the end values, and a noise
    of short waves would show at the long ones there."""
    sos = signal.butter(2, 1.0 / wavelength, btype="lowpass", fs=1.0 / dx, output="sos")
    pad = min(x.shape[-1] - 1, int(round(2.0 * wavelength / dx)))
    return signal.sosfiltfilt(sos, x, axis=-1, padtype="even", padlen=pad)


def _split(x, dx, edges) -> np.ndarray:
    """``x`` cut at the wavelengths ``edges`` [m] (increasing) into ``len(edges) + 1`` bands,
    the shortest first, that sum to ``x`` exactly: shape ``(len(edges) + 1,) + x.shape``."""
    lows = [x] + [_low(x, dx, e) for e in edges]
    return np.stack([lows[i] - lows[i + 1] for i in range(len(edges))] + [lows[-1]])


def _golden_power(x, dx, edges) -> np.ndarray:
    """The mean square of the golden car's response to ``x`` (2, n) [m] in each band of
    ``edges``, over both tracks: shape (n_bands,) [(m/s)^2]."""
    size = fft.next_fast_len(2 * x.shape[-1])
    response = golden_car_response(fft.rfftfreq(size, dx))
    y = fft.irfft(fft.rfft(x, size, axis=-1) * response, size, axis=-1)[:, : x.shape[-1]]
    return np.mean(_split(y, dx, edges) ** 2, axis=(1, 2))


def _shares(power) -> np.ndarray:
    """``power`` (n_bands,) as shares summing to 1 (even where it is all 0)."""
    return power / power.sum() if power.sum() > 0 else np.full(power.size, 1.0 / power.size)


def _own(d) -> dict:
    """Each pass's own part of a mean square of its difference from the others, per band: what
    its own noise adds to the fused profile's IRI.

    A pass's difference from the mean of the N - 1 others holds its own noise variance s_k^2
    and theirs, d_k = s_k^2 + (S - s_k^2) / (N - 1)^2 with S = sum s_j^2; summed over the
    passes, sum d_k = S N / (N - 1), so s_k^2 = (d_k (N - 1)^2 - S) / ((N - 1)^2 - 1) (the
    others taken as N - 1 wherever the pass is). Where a pass is far quieter than the others,
    the sampling scatter can make that negative: it is then a tenth of d_k.
    """
    others = len(d) - 1
    total = sum(d.values()) * others / len(d)
    return {k: np.maximum((d[k] * others**2 - total) / (others**2 - 1), 0.1 * d[k]) for k in d}


def _pass_noise(placed) -> dict:
    """Each placed pass's difference from the mean of the others over its span, the others'
    gaps set to 0: ``{k: (2, span)}`` (three passes or more: the pass's noise as they see it)."""
    total = sum(np.nan_to_num(y) for y in placed.values())
    count = sum(np.isfinite(y).astype(float) for y in placed.values())
    noise = {}
    for k, y in placed.items():
        others = count - np.isfinite(y)
        with np.errstate(invalid="ignore", divide="ignore"):
            rest = (total - np.nan_to_num(y)) / others
        diff = (y - rest)[:, _span(y)]
        noise[k] = np.where(np.all(np.isfinite(diff), axis=0), diff, 0.0)
    return noise


def _band_sigma(passes, k, n_bands) -> np.ndarray:
    """Pass ``k``'s ``sigma`` [m] per band, shape (n_bands,): one number for every band, or
    one per band."""
    sigma = passes[k].sigma
    values = np.asarray(sigma)
    numbers = values.dtype.kind in "iuf" and not isinstance(sigma, bool)
    shaped = values.ndim <= 1 and values.size in (1, n_bands)
    if not (numbers and shaped and np.all(np.isfinite(values) & (values > 0))):
        raise ValueError(
            f"sigma of pass {k} ({passes[k].drive or 'unnamed'}): expected a positive finite "
            f"number [m] or {n_bands} of them (one per band of weight_bands, the shortest "
            f"waves first), got {sigma!r}"
        )
    return np.broadcast_to(values.astype(float).ravel(), (n_bands,)).copy()


def _band_weights(passes, placed, dx, edges) -> tuple:
    """Each pass's weight per band and its noise's share of the IRI per band, ``{k:
    (n_bands,)}`` each (even shares where a pass's weights are one number: then they do not
    matter; and below three passes, where no pass's noise can be seen)."""
    n_bands = len(edges) + 1
    even = {k: np.full(n_bands, 1.0 / n_bands) for k in placed}
    given = all(passes[k].sigma is not None for k in placed)
    weights = {k: _band_sigma(passes, k, n_bands) ** -2.0 for k in placed} if given else None
    if given and (len(placed) < 3 or all(np.ptp(w) == 0 for w in weights.values())):
        return weights, even
    if len(placed) < 3:
        return {k: np.ones(n_bands) for k in placed}, even
    noise = _pass_noise(placed)
    felt = _own({k: _golden_power(x, dx, edges) for k, x in noise.items()})
    shares = {k: _shares(v) for k, v in felt.items()}
    if given:  # each band by the passes' own sigmas; the noise's shares as the others see it
        return weights, shares
    # the weights: the inverse of the difference's mean square, the others' noise in it as
    # well, which shrinks the contrast between passes; the inverse of each pass's own part
    # (:func:`_own`) did no better on the fusion study's fleet (within its draws' scatter)
    weights = {
        k: 1.0 / np.maximum(np.mean(_split(x, dx, edges) ** 2, axis=(1, 2)), 1e-30)
        for k, x in noise.items()
    }
    return weights, shares


def fuse_passes(
    passes,
    align: bool = True,
    max_shift: float = 25.0,
    band_m=(2.0, 50.0),
    window: float = 20.0,
    spacing: float | None = 10.0,
    outlier: float = 3.0,
    min_correlation: float = 0.3,
    weight_bands=WEIGHT_BANDS,
) -> FusedProfile:
    """The fused left and right tracks of a lane's passes: aligned, levelled, averaged.

    The module docstring says how.

    Parameters
    ----------
    passes : sequence of PassProfile
        Passes of one road and direction (and period), on one grid spacing.
    align : bool
        Align the passes by their profiles (:func:`align_passes`); False averages them as
        their own chainage places them (the GPS alone).
    max_shift : float
        Largest chainage error searched [m], each way.
    band_m : (float, float)
        Wavelength band [m] of the alignment's feature and of the passes' differences that
        find an outlier.
    window : float
        Length [m] of the windows whose lags give a pass's shift curve.
    spacing : float or None
        Largest distance [m] between the knots of a pass's shift curve; None: one shift per
        pass.
    outlier : float
        A pass whose band rms difference from the passes' point-wise median exceeds this
        multiple of the passes' median difference is left out (three passes or more).
    min_correlation : float
        Least correlation of an aligned pass with the others.
    weight_bands : sequence of float
        Wavelengths [m], increasing, at which the passes are cut into bands (the shortest
        below the first, the longest above the last), each band averaged with weights of its
        own per pass: the inverse of the pass's noise in the band. Empty: one weight per pass,
        from its whole difference from the others. Each longer than twice the grid spacing.
        With fewer than three passes there is no "others" to see a pass's noise: the passes
        weigh alike (unless each gives its ``sigma``).

    Returns
    -------
    FusedProfile
        The fused tracks over the chainage the passes used cover, with the number of passes
        and their scatter at each point and the alignment table. Where no two passes agree
        (none aligned), each is placed by its own chainage.
    """
    passes = _check_passes(passes)
    outlier = check_positive("outlier", outlier)
    edges = _check_edges(weight_bands, passes[0].dx)
    if align:
        table = align_passes(
            passes, max_shift, band_m, window, spacing, min_correlation=min_correlation
        )
    else:
        ends = [_knots(p, np.inf) for p in passes]
        table = _alignment_table(
            passes, ends, [np.zeros(2)] * len(passes), [np.nan] * len(passes), [True] * len(passes)
        )
    table["reason"] = np.where(table["aligned"], "", "unaligned")
    dx = passes[0].dx
    used = np.flatnonzero(table["aligned"].to_numpy())
    if used.size == 0:  # no two passes agree: each placed by its own chainage
        used = np.arange(len(passes))
        table["shifts"] = [np.zeros(c.size) for c in table["knots"]]
        table[["shift", "warp"]] = 0.0
        table["reason"] = ""
    start = min(passes[k].first for k in used) - int(np.ceil(max_shift / dx))
    size = max(passes[k].first + passes[k].tracks.shape[1] for k in used) - start
    size += 2 * int(np.ceil(max_shift / dx))
    placed = _placed(passes, table, used, start, size, band_m[1])
    if len(placed) >= 3:  # an outlier: far from the point-wise median of the passes
        with warnings.catch_warnings():  # points no pass reaches: all NaN, as meant
            warnings.simplefilter("ignore", RuntimeWarning)
            median = np.nanmedian(np.stack(list(placed.values())), axis=0)
        spread = {}
        for k, y in placed.items():
            s = _span(y)
            spread[k] = np.sqrt(np.mean(_band((y - median)[:, s], dx, band_m) ** 2))
        typical = np.median(list(spread.values()))
        out = [k for k in placed if spread[k] > outlier * typical]
        if out:
            table.loc[out, "reason"] = "outlier"
            used = [k for k in placed if k not in out]
            if align:  # the mean error 0 over the passes used
                shifts = _gauge(passes, table, used)
                table = _alignment_table(
                    passes, table["knots"], shifts, table["correlation"], table["aligned"]
                ).assign(reason=table["reason"])
            placed = _placed(passes, table, used, start, size, band_m[1])
    bands, noise_shares = _band_weights(passes, placed, dx, edges)
    total = sum(bands.values())
    share = {k: bands[k] / total for k in placed}  # each band's weights sum to 1 over passes
    sum_w = np.zeros((len(edges) + 1, 2, size))
    sum_wy = np.zeros((len(edges) + 1, 2, size))
    count = np.zeros(size, dtype=np.int64)
    for k, y in placed.items():
        finite = np.isfinite(y)
        parts = np.zeros((len(edges) + 1, 2, size))
        parts[:, :, _span(y)] = _split(y[:, _span(y)], dx, edges)
        sum_w += bands[k][:, None, None] * finite
        sum_wy += bands[k][:, None, None] * parts
        count += finite[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        fused = np.sum(sum_wy / sum_w, axis=0)
    top_speed = _top_speed(passes, table, placed, start, size)
    covered = np.flatnonzero(count > 0)
    if covered.size == 0:
        covered = np.array([0])
    s = slice(covered[0], covered[-1] + 1)
    # each pass's weight on the fused profile's IRI: its band weights, each band as much as the
    # fused road's IRI lies in it
    road_shares = _shares(
        _golden_power(np.where(np.isfinite(fused[:, s]), fused[:, s], 0.0), dx, edges)
    )
    weight = {k: float(share[k] @ road_shares) for k in placed}
    table["used"] = [k in placed for k in range(len(table))]
    table["weight"] = [weight.get(k, 0.0) for k in range(len(table))]
    table["band_weights"] = pd.Series(
        [share.get(k, np.zeros(len(edges) + 1)) for k in range(len(table))], dtype=object
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        total_w = sum(weight[k] * np.isfinite(y) for k, y in placed.items())
        second = sum(weight[k] * np.nan_to_num(y - fused) ** 2 for k, y in placed.items())
        scatter = np.sqrt(second / total_w * count / (count - 1))
    scatter[:, count < 2] = np.nan
    table = table[list(ALIGNMENT_COLUMNS) + ["weight", "band_weights", "used", "reason"]]
    iri_noise = iri_gain = None
    if all(passes[k].iri_noise is not None and passes[k].iri_gain is not None for k in placed):
        # the noise of band b comes through pass k's weight there, squared
        kept = {k: float(share[k] ** 2 @ noise_shares[k]) for k in placed}
        iri_noise = sum(kept[k] * np.asarray(passes[k].iri_noise) for k in placed)
        iri_gain = sum(weight[k] * np.sqrt(passes[k].iri_gain) for k in placed) ** 2
    return FusedProfile(
        road_id=passes[0].road_id,
        direction=passes[0].direction,
        period=passes[0].period,
        first=start + covered[0],
        dx=dx,
        tracks=fused[:, s],
        n_passes=count[s],
        scatter=scatter[:, s],
        alignment=table,
        iri_noise=iri_noise,
        iri_gain=iri_gain,
        top_speed=top_speed[s],
        weight_bands=edges,
    )


def fuse_lanes(profiles, min_passes: int = 1, **options) -> list:
    """Every lane's fused profile from the passes of many drives, per period.

    Parameters
    ----------
    profiles : iterable of PassProfile
        Passes of any roads, directions and periods (e.g. every drive's from
        :func:`roadss.workflows.survey.survey` with ``keep_profiles=True``).
    min_passes : int
        Least number of passes of a lane fused.
    **options
        Passed to :func:`fuse_passes`.

    Returns
    -------
    list of FusedProfile
        One per period, road and direction with at least ``min_passes`` passes, in that order.
    """
    if isinstance(min_passes, bool) or not isinstance(min_passes, (int, np.integer)):
        raise TypeError(f"min_passes: expected an integer, got {min_passes!r}")
    if min_passes < 1:
        raise ValueError(f"min_passes: expected at least 1, got {min_passes}")
    lanes = {}
    for p in profiles:
        if not isinstance(p, PassProfile):
            raise TypeError(f"profiles: expected PassProfile items, got {type(p).__name__}")
        lanes.setdefault((p.period, p.road_id, -p.direction), []).append(p)
    return [
        fuse_passes(lanes[key], **options) for key in sorted(lanes) if len(lanes[key]) >= min_passes
    ]


def _spread(values) -> dict | None:
    """The least, median and most of the finite ``values`` (None where there are none)."""
    values = np.asarray(values, dtype=float) if values is not None else np.array([])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    return {
        "min": float(values.min()),
        "median": float(np.median(values)),
        "max": float(values.max()),
    }


def _file_stem(fused: FusedProfile) -> str:
    """``<road id>_fwd`` or ``<road id>_rev``, the id kept to characters safe in a file name."""
    road = re.sub(r"[^A-Za-z0-9_.-]", "_", str(fused.road_id))
    return f"{road}_{'fwd' if fused.direction > 0 else 'rev'}"


def write_fused(fused: FusedProfile, folder) -> tuple:
    """Write a fused profile as an ERD file of its two tracks and a JSON of its passes.

    The ERD (:func:`roadss.road.files.write_erd`) holds tracks ``left`` and ``right`` in chainage
    order from the first fused point (its chainage in a ``HISTORY`` line; a lane against the
    digitisation is driven from the last sample to the first, left and right as seen driving
    it, as the fleet simulator's true profiles are); a stretch no pass covers is bridged by a
    straight line and listed in the JSON, with the lane's IRI per track [m/km] (the golden car
    run in the lane's direction of travel) as the profile reads (``iri.profile_m_per_km``) and,
    where the passes carried their estimates' terms, corrected for their noise and gain
    (``corrected_m_per_km``; ``noise_iri2`` [(m/km)^2] and ``gain`` to correct an interval's IRI
    the same way: :meth:`FusedProfile.corrected_iri`), the fastest pass's speed at each point
    (``top_speed_m_per_s``: least, median, most; ``FusedProfile.top_speed``), and each
    pass's row of the alignment table (its ``band_weights`` in the bands that ``weight_bands``
    [m] bound, the shortest first).
    Files ``<folder>/<period>/<road>_<fwd|rev>.erd`` and ``.json`` (no period folder when the
    period is "").

    Parameters
    ----------
    fused : FusedProfile
        The lane's fused profile.
    folder : str or Path
        Output folder (created if missing).

    Returns
    -------
    (Path, Path)
        The ERD and the JSON file.
    """
    if not isinstance(fused, FusedProfile):
        raise TypeError(f"fused: expected a FusedProfile, got {type(fused).__name__}")
    folder = Path(folder) / fused.period if fused.period else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stem = _file_stem(fused)
    x = fused.chainage
    covered = fused.n_passes > 0
    tracks = {
        name: np.interp(x, x[covered], row[covered])
        for name, row in zip(("left", "right"), fused.tracks)
    }
    way = "along" if fused.direction > 0 else "against"
    # the lane's IRI over the ERD's tracks driven in the lane's direction, as the profile reads
    # and corrected for the passes' noise and gain (FusedProfile.corrected_iri) where they
    # carried theirs
    travel = slice(None, None, 1 if fused.direction > 0 else -1)
    own = np.array([iri(tracks[name][travel], fused.dx).iri for name in ("left", "right")])
    lane_iri = {"profile_m_per_km": dict(zip(("left", "right"), own.tolist()))}
    if fused.iri_gain is not None:
        lane_iri["corrected_m_per_km"] = dict(
            zip(("left", "right"), fused.corrected_iri(own).tolist())
        )
        lane_iri["noise_iri2"] = dict(zip(("left", "right"), np.asarray(fused.iri_noise).tolist()))
        lane_iri["gain"] = dict(zip(("left", "right"), np.asarray(fused.iri_gain).tolist()))
    erd = write_erd(
        folder / f"{stem}.erd",
        fused.dx,
        tracks,
        title=f"roadss fused profile: road {fused.road_id} {way} its digitisation, chainage order",
        x0=float(x[0]),
    )
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (~covered).astype(int), [0]])))
    gaps = [[float(x[a]), float(x[b - 1])] for a, b in zip(edges[::2], edges[1::2])]
    rows = json.loads(fused.alignment.to_json(orient="records"))
    summary = {
        "road_id": str(fused.road_id),
        "direction": int(fused.direction),
        "period": fused.period,
        "first_chainage": float(x[0]),
        "dx": fused.dx,
        "n_points": int(x.size),
        "order": "chainage",
        "tracks": ["left", "right"],
        "weight_bands": list(fused.weight_bands),
        "passes_used": int(fused.alignment["used"].sum()),
        "n_passes": {
            "min": int(fused.n_passes.min()),
            "median": float(np.median(fused.n_passes)),
            "max": int(fused.n_passes.max()),
        },
        "gaps": gaps,
        "top_speed_m_per_s": _spread(fused.top_speed),
        "iri": lane_iri,
        "passes": rows,
    }
    info = write_text(folder / f"{stem}.json", json.dumps(summary, indent=2) + "\n")
    return erd, info
