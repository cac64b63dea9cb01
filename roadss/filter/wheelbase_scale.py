"""The speed channel's scale by the wheelbase delay of the estimated roads (no GPS needed).

The rear wheels ride the road the front wheels rode a wheelbase L earlier. A speed channel that
reads 1 / s times the true speed (a worn tyre, another size than the one the channel was set
for: 1-3 % is common) puts the drive's distance at 1 / s times the true one, so that on that
distance each rear road repeats its front road L / s later. The lag d between a track's front and
rear roads, measured on the distance the speed gives, measures the scale, s = L / d, with no
GPS. The roads are the smoother's with independent wheels (the preview assumes the lag and
cannot measure it).

The lag is read from the slope of the cross-spectrum's phase (the classical time-delay estimate,
Carter 1987): the rear road shifted back by the lag so far, both tracks' cross-spectra between
front and rear (Welch's, Hann windows of :data:`SEGMENT` m, half overlapping) over the wavelengths
of :data:`BAND`, whose phase is -2 pi n e for a remaining lag e at spatial frequency n; e by
least squares weighted by the inverse variance of each phase, (1 - g^2) / (2 K g^2) for
coherence g^2 (its estimate's bias removed) and K segments, over the frequencies of coherence
:data:`MIN_COHERENCE` or more; its standard deviation from the same weights; two rounds. The
first round starts at the wheelbase, or, where the roads' cross-correlation peaks further from
it than a quarter of the shortest wavelength read (whose phase would then wrap: a speed 25 %
off or more), at that peak: a speed given 36 % low otherwise read 0.93 for 1.36.

What it needs and what can mislead it (measured in :doc:`/real_cars`):

- the car described: a wrong car's inversion puts other phases on the front and rear roads,
  and the lag is then percents off (the paper's car standing in for one within +-25 %);
- the speed right in its shape: a constant scale is what is measured;
- no time offset between the front and rear deflection channels: a rear channel late by dt
  adds v dt to the lag, which at one speed reads as a scale (at 20 m/s, 1 ms reads as 0.7 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import fft, signal

from roadss.road.distance import distance_from_speed, speed_profile

__all__ = [
    "BAND",
    "CAR_WHEELBASES",
    "LIFTED_BAND",
    "MAX_LIFTED",
    "MIN_COHERENCE",
    "SEGMENT",
    "SMALLEST",
    "WheelbaseScale",
    "wheelbase_scale",
]

#: Wheelbases [m] of passenger cars, from a city car's (2.3 m) to a long saloon's or a
#: minivan's (3.4 m), with a margin: where the paper's car stands in for an undescribed one, a
#: scale whose wheelbase at the speed given (the stand-in's over the scale) falls outside says
#: that the speed, not the car, is off (:meth:`WheelbaseScale.implausible`).
CAR_WHEELBASES = (2.2, 3.5)
#: Wavelengths [m] whose phase is read: the band where the roads are estimated best (the body
#: modes' long waves and the wheel hop's short ones carry less of the road).
BAND = (1.0, 30.0)
#: Length [m] of each Welch segment: a few of the longest wavelengths.
SEGMENT = 64.0
#: Smallest scale error corrected (relative): above the lag's bias on drives of cars described,
#: randomised (:doc:`/real_cars`), and a wheelbase's usual tolerance (8 mm in 2.7 m).
SMALLEST = 0.003
#: Lowest coherence of a spatial frequency whose phase is read: below it the phase's variance
#: (1 - g^2) / (2 K g^2) no longer holds (the phase wraps), and such bins, at the short
#: wavelengths, would weigh the most.
MIN_COHERENCE = 0.5
#: Largest share of a drive a wheel may be off the road for the lag to be read: the road under
#: a lifted wheel is invented, and the lag then reads short, by about 0.15 % per 1 % of the
#: samples flagged (tyres that never pull: 0.8 % flagged on class C at 25 m/s read -0.17 %, 8 %
#: on class D -1.2 %, 20 % on class E at 30 m/s -3.9 %; :doc:`/real_cars`). Leaving the lifted
#: stretches out does not mend it: it biases the lag by 0.2-0.5 % on drives whose wheels stay
#: on the road.
MAX_LIFTED = 0.02
#: Low-pass cut-off [Hz] of the tyre forces whose pulling samples :data:`MAX_LIFTED` counts (the
#: lift-off detector of :mod:`roadss.filter.lift_off` without its margin, as it was measured):
#: the road invented under a lifted wheel, not the seconds beside a lift that the margin flags.
LIFTED_BAND = 20.0
#: Distance grid of the roads [m]: ten points per shortest wavelength.
_STEP = 0.1
_ROUNDS = 2


@dataclass(frozen=True)
class WheelbaseScale:
    """The speed's scale by the wheelbase delay (:func:`wheelbase_scale`).

    Attributes
    ----------
    scale : float
        True distance over the distance the speed gives (multiply the speed by it).
    sigma : float
        Its standard deviation, from the phases' scatter.
    metres : float
        Distance the lag is read on [m], per track.
    significant : bool
        Whether the scale differs from 1 by more than three standard deviations and by more
        than :data:`SMALLEST`.
    applied : bool
        Whether the estimate was corrected by it (it is, when significant and the car is
        described).
    """

    scale: float
    sigma: float
    metres: float
    significant: bool
    applied: bool = False

    def describe(self) -> str:
        """One line for a warning: how far off the speed reads.

        Returns
        -------
        str
            As ``"the speed reads +1.5 % against the wheelbase delay (1.2 km, +-0.02 % at
            95 %)"``.
        """
        off = 1.0 / self.scale - 1.0
        return (
            f"the speed reads {100 * off:+.2f} % against the wheelbase delay "
            f"({self.metres / 1000:.2g} km, +-{200 * self.sigma:.2g} % at 95 %)"
        )

    def implausible(self, wheelbase: float) -> float | None:
        """The wheelbase the lag gives at the speed as given, when no car has it.

        With the paper's car standing in for an undescribed one, the scale confounds the speed's
        error with the wheelbase's: at the speed as given, the lag says the wheelbase is
        ``wheelbase / scale``. Outside :data:`CAR_WHEELBASES` no passenger car explains it, and
        the speed is off.

        Parameters
        ----------
        wheelbase : float
            The stand-in's wheelbase [m].

        Returns
        -------
        float or None
            ``wheelbase / scale`` [m] where the scale is significant and that lies outside
            :data:`CAR_WHEELBASES`; None otherwise.
        """
        implied = wheelbase / self.scale
        low, high = CAR_WHEELBASES
        return implied if self.significant and not low <= implied <= high else None

    def to_dict(self) -> dict:
        """JSON-ready: ``scale``, ``sigma``, ``metres``, ``significant``, ``applied``.

        Returns
        -------
        dict
            The attributes as plain Python values.
        """
        return {
            "scale": float(self.scale),
            "sigma": float(self.sigma),
            "metres": float(self.metres),
            "significant": bool(self.significant),
            "applied": bool(self.applied),
        }


def wheelbase_scale(road, names, fs: float, speed, wheelbase: float, tracks, lifted=None):
    """Measure the speed's scale from the lag between each track's front and rear roads.

    Parameters
    ----------
    road : ndarray, shape (n_roads, n_time)
        The wheels' roads [m], estimated with independent wheels.
    names : sequence of str
        The road rows' names.
    fs : float
        Sample rate [Hz].
    speed : float or array_like, shape (n_time,)
        The speed [m/s] whose scale is measured, constant or per sample.
    wheelbase : float
        The car's wheelbase [m].
    tracks : sequence of (str, str)
        The (front road, rear road) of each track, e.g.
        :data:`~roadss.filter.preview.PREVIEW_TRACKS`.
    lifted : ndarray of bool, shape (n_roads, n_time), optional
        Where each road's wheel was off the road (:func:`~roadss.filter.lift_off.detect_lift_off`):
        the road there is invented, and a drive with more than :data:`MAX_LIFTED` of it at a
        wheel is not read.

    Returns
    -------
    WheelbaseScale or None
        None when the drive is shorter than four segments beyond the wheelbase, when a wheel
        was off the road more than :data:`MAX_LIFTED` of the drive, or when no phase is read
        (no coherence in the band).
    """
    road = np.asarray(road, dtype=float)
    if lifted is not None and np.max(np.mean(lifted, axis=1)) > MAX_LIFTED:
        return None
    distance = distance_from_speed(speed_profile(speed, road.shape[1]), fs)
    spacing = float(np.max(np.diff(distance)))
    shortest = max(BAND[0], 6.0 * spacing)  # a wavelength the samples still resolve
    if shortest >= BAND[1]:
        return None
    per_segment = int(round(SEGMENT / _STEP))
    hop = per_segment // 2
    window = signal.get_window("hann", per_segment)
    n = fft.rfftfreq(per_segment, _STEP)
    band = (n >= 1.0 / BAND[1]) & (n <= 1.0 / shortest)
    n = n[band]
    pairs = [(list(names).index(front), list(names).index(rear)) for front, rear in tracks]
    lag = float(wheelbase)
    coarse = _coarse_lag(road, distance, pairs, lag)
    if coarse is not None and abs(coarse - lag) > shortest / 4:
        # the phase of a lag that far off wraps at the shortest wavelength: start from the peak
        lag = coarse
    for _ in range(_ROUNDS):
        grid = np.arange(0.0, distance[-1] - lag - _STEP, _STEP)
        if grid.size < 4 * per_segment:
            return None
        moment = curvature = 0.0
        for front, rear in pairs:
            a = _segment_spectra(np.interp(grid, distance, road[front]), window, hop, band)
            b = _segment_spectra(np.interp(grid + lag, distance, road[rear]), window, hop, band)
            segments = a.shape[0]  # half-overlapping Hann: nearly independent
            cross = np.mean(np.conj(a) * b, axis=0)
            power = np.mean(np.abs(a) ** 2, axis=0) * np.mean(np.abs(b) ** 2, axis=0)
            measured = np.abs(cross) ** 2 / np.maximum(power, 1e-300)
            # the estimate's bias (1 / K for unrelated signals) removed; only the bins where
            # the phase's variance formula holds are read
            coherence = np.minimum((segments * measured - 1.0) / (segments - 1.0), 1.0 - 1e-12)
            kept = coherence >= MIN_COHERENCE
            weight = 2.0 * segments * coherence[kept] / (1.0 - coherence[kept])  # 1 / var
            moment += np.sum(weight * n[kept] * np.angle(cross[kept]))
            curvature += np.sum(weight * n[kept] ** 2)
        if not curvature > 0:
            return None
        lag -= moment / (2.0 * np.pi * curvature)
        sigma_lag = 1.0 / (2.0 * np.pi * np.sqrt(curvature))
    scale = float(wheelbase / lag)
    sigma = float(scale * sigma_lag / lag)
    error = abs(scale - 1.0)
    significant = bool(error > 3.0 * sigma and error > SMALLEST)
    return WheelbaseScale(scale, sigma, float(grid[-1]), significant)


def _coarse_lag(road, distance, pairs, wheelbase):
    """The lag [m] at the peak of the front and rear roads' cross-correlation (their slopes',
    which whitens the roads' -2 spectrum), summed over the tracks, between half and twice the
    wheelbase, to a fraction of :data:`_STEP` (a parabola through the peak); None where the
    peak lies at an end of that range (no lag there)."""
    grid = np.arange(0.0, distance[-1], _STEP)
    lags = np.arange(int(0.5 * wheelbase / _STEP), int(2.0 * wheelbase / _STEP) + 1)
    if grid.size < 4 * lags[-1]:
        return None
    correlation = np.zeros(lags.size)
    for front, rear in pairs:
        a = np.diff(np.interp(grid, distance, road[front]))
        b = np.diff(np.interp(grid, distance, road[rear]))
        a, b = a / np.std(a), b / np.std(b)
        correlation += [np.mean(a[: a.size - k] * b[k:]) for k in lags]
    peak = int(np.argmax(correlation))
    if peak in (0, lags.size - 1):
        return None
    left, centre, right = correlation[peak - 1 : peak + 2]
    offset = 0.5 * (left - right) / (left - 2.0 * centre + right)
    return float((lags[peak] + offset) * _STEP)


def _segment_spectra(x, window, hop, band):
    """The transforms of x's Hann-windowed segments (each less its mean) in ``band``, shape
    (n_segments, n_band): Welch's segments, kept for the cross-spectrum and both powers."""
    frames = np.lib.stride_tricks.sliding_window_view(x, window.size)[::hop]
    frames = frames - frames.mean(axis=1, keepdims=True)
    return fft.rfft(frames * window, axis=1)[:, band]
