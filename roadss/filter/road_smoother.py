"""The road smoother of a known car: Kalman filter or RTS smoother on its augmented model.

What :class:`~roadss.estimate.kalman.KalmanRoadEstimator` runs once the car is known (given or
identified), and what the identification of a nonlinear car alternates with
(:func:`roadss.identify.identification.identify_vehicle`): the road level from the data (the
measurements' spectrum for a linear car, a first pass for a nonlinear one), the passes of a
nonlinear car's residual-force correction, and the wheelbase preview.

A car with damper friction, or with damper tables, is smoothed on its equivalent linear car:
each such damper taken as the damping of its statistical linearisation
(:func:`~roadss.vehicle.characteristics.friction_damping`,
:meth:`~roadss.vehicle.characteristics.Table.equivalent_rate`) at the drive's own rms deflection
rate, read from the measured deflections low-passed at :data:`RATE_BAND` (without them, at the
car's own rate: :meth:`RoadSmoother.equivalent_car`). The residual-force passes then correct
the waveform: the residual of a damper is its curve less that damping, evaluated (as expected
values over the smoothed states' error covariance) at the smoothed deflection rates.
The lock (a stick phase): the smoothed rate then lies within the ramp's few mm/s, where the
residual gives back the equivalent damping's force, so the corrected measurements carry the
lock as far as the passes resolve it; but the linear smoother weighs the measurements as if the
damper never locked, and a stick shorter than the rates' error is smeared over the ramp. With
``linearised`` (the estimate of a car with friction or damper tables), the passes' states are
where an iterated posterior-linearisation smoother starts
(:mod:`roadss.filter.linearised_smoother`: the residual forces linearised at every sample over
the posterior, a damper in the lock as stiff as its ramp); the final pass, and the preview, then
run on the car that takes those dampers by their far slopes alone, the rest residual
(:meth:`~roadss.vehicle.files.Vehicle.dampers_as_residual`), on the measurements less the
response to the residual forces expected under that posterior.

Before the preview, the speed's scale is measured on the smoother's roads, whose wheels are
independent (:func:`~roadss.filter.wheelbase_scale.wheelbase_scale`: the lag between each
track's front and rear roads); with ``correct_speed``, a significant scale re-runs the preview,
the blend and the class fit at the corrected speed.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import control
import numpy as np
from scipy import signal

from roadss.core.resampling import band_factor, decimate
from roadss.core.threads import background
from roadss.core.validation import check_positive
from roadss.filter.augment import augment
from roadss.filter.iri_correction import causal_iri_correction, iri_correction
from roadss.filter.lift_off import detect_lift_off
from roadss.filter.linearised_smoother import linearised_smoothing
from roadss.filter.model_check import check_innovations
from roadss.filter.noise import measurement_covariance
from roadss.filter.preview import (
    PREVIEW_TRACKS,
    blend_ends,
    moving_pieces,
    preview_roads,
    preview_roads_varying,
    preview_transfer,
)
from roadss.filter.residual_response import ResidualResponse
from roadss.filter.road_level import band_spectrum, road_level, track_response
from roadss.filter.steady_state import SteadyStateFilter, filterpy_filter
from roadss.filter.wheelbase_scale import LIFTED_BAND, wheelbase_scale
from roadss.road.distance import along_distance, speed_profile
from roadss.road.iso8608 import ESTIMATE_BAND, classify_roads
from roadss.vehicle.files import friction_key
from roadss.vehicle.residual import corner_keys

__all__ = [
    "CLASS_FIT_RATE",
    "PASS_TOLERANCE",
    "RATE_BAND",
    "SETTLE",
    "Record",
    "RoadSmoother",
    "Smoothing",
]

#: Low-pass cut-off [Hz] of the measured deflections whose rates set a friction's equivalent
#: damping (the body and wheel-hop modes pass; the sensors' broadband noise does not).
RATE_BAND = 15.0

#: Seconds of the final pass's innovations left out of its model check: the filter's start.
SETTLE = 2.0

#: A nonlinear car's correction passes stop early once a pass has moved the corrected
#: measurements by less than this fraction of each channel's noise (rms): each pass shrinks the
#: move about eightfold, so the next would move them by a hundredth of the noise.
PASS_TOLERANCE = 0.1

#: A fast record's roads are decimated to about this rate [Hz] for their class fit (the class
#: band lies well below it at road speeds).
CLASS_FIT_RATE = 200.0


def _speeds(speed, n_speeds: int = 6) -> np.ndarray:
    """The speeds [m/s] at which a drive's IRI correction is evaluated: its one speed, or
    ``n_speeds`` quantiles of its moving speed (above 1 m/s)."""
    speed = np.asarray(speed, dtype=float)
    moving = speed[speed > 1.0] if speed.ndim else speed[None]
    if moving.size == 0:
        moving = np.array([max(float(np.max(speed)), 1.0)])
    return np.unique(np.quantile(moving, np.linspace(0.0, 1.0, n_speeds)))


@dataclass(frozen=True)
class Record:
    """A drive's measurements as the smoother reads them (:meth:`RoadSmoother.record`).

    Attributes
    ----------
    z : ndarray, shape (n_z, n_time)
        The measurements, offsets and drifts left in.
    detrended : ndarray, shape (n_z, n_time)
        Each channel less its linear trend.
    names : tuple of str
        The channels' output names.
    fs : float
        Sample rate [Hz].
    speed : float
        Mean speed [m/s]: the road filter's.
    profile : float or ndarray, shape (n_time,)
        The speed as given [m/s], constant or per sample: the class fits' distance grid.
    noise : concurrent.futures.Future
        The measurement-noise covariance, shape (n_z, n_z), being computed on the worker
        thread (:func:`~roadss.filter.noise.measurement_covariance`).
    """

    z: np.ndarray
    detrended: np.ndarray
    names: tuple
    fs: float
    speed: float
    profile: object
    noise: object


@dataclass(frozen=True)
class Smoothing:
    """What :meth:`RoadSmoother.smooth` found.

    Attributes
    ----------
    states : ndarray, shape (n_states, n_time)
        The augmented states (smoothed, or filtered for the causal filter), a nonlinear car's
        residual response added back, the road rows those of ``road``.
    road : ndarray, shape (n_roads, n_time)
        The road elevation(s) [m].
    gd_n0 : float
        Road level of the final pass's road filter [m^3].
    level : float or None
        Gd(n0) [m^3] of the class fit on ``road`` (None without summaries).
    log_likelihood : float
        Innovation log-likelihood of the final pass.
    R : ndarray, shape (n_z, n_z)
        Measurement-noise covariance used.
    linear_measurements : ndarray, shape (n_z, n_time)
        The measurements less the response to a nonlinear car's residual forces at the final
        states (the measurements themselves for a linear car).
    observer : control.StateSpace
        The final pass's causal filter as a discrete system
        (:meth:`~roadss.filter.steady_state.SteadyStateFilter.observer`).
    model_check : callable
        ``model_check()`` tests the final pass's innovations against their model
        (:func:`~roadss.filter.model_check.check_innovations`) and returns the
        :class:`~roadss.filter.model_check.ModelCheck`: computed when asked, not by the fit.
    speed_scale : WheelbaseScale or None
        The speed's scale by the wheelbase delay
        (:func:`~roadss.filter.wheelbase_scale.wheelbase_scale`; ``applied`` when the preview,
        the blend and the class fit ran at the corrected speed); None without the preview.
    iri_correction : IRICorrection or None
        What the smoother's noise and gain do to the IRI of ``road``
        (:func:`~roadss.filter.iri_correction.iri_correction`), at the drive's speeds; None for
        the causal filter and without summaries.
    rate_rms : dict or None
        ``{friction key: rms deflection rate [m/s]}`` at which the car's friction and damper
        tables were linearised (:meth:`RoadSmoother.equivalent_car`); None for a car without
        them.
    """

    states: np.ndarray
    road: np.ndarray
    gd_n0: float
    level: float
    log_likelihood: float
    R: np.ndarray
    linear_measurements: np.ndarray
    observer: control.StateSpace
    model_check: object
    speed_scale: object = None
    iri_correction: object = None
    rate_rms: dict = None


class RoadSmoother:
    """The road passes for a known car: road level, nonlinear correction, preview.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        Vehicle model whose road inputs are estimated.
    smoother : bool
        RTS smoother (True) or causal Kalman filter.
    preview : bool
        Take the full or pitch smoother's roads from the wheelbase preview (records of 10 s or
        more).
    n_low : float
        Shaping-filter cut-off [cycles/m].
    class_band : (float, float)
        Spatial-frequency band [cycles/m] of the class fits.
    backend : {"fast", "filterpy"}
        Steady-state LTI recurrences, or filterpy's KalmanFilter and rts_smoother.
    nonlinear_passes : int
        Most passes of the residual-force correction for a nonlinear car (fewer once settled:
        :data:`PASS_TOLERANCE`).
    correct_speed : bool
        Correct the speed by its scale from the wheelbase delay when significant (only right
        for a car described: a wrong car's roads give a wrong lag).

    Notes
    -----
    :class:`~roadss.estimate.kalman.KalmanRoadEstimator` documents each setting and what the
    passes do.
    """

    def __init__(
        self,
        model="full",
        smoother=True,
        preview=True,
        n_low=0.011,
        class_band=ESTIMATE_BAND,
        backend="fast",
        nonlinear_passes=4,
        correct_speed=False,
    ):
        self.model = model
        self.smoother = smoother
        self.preview = preview
        self.n_low = n_low
        self.class_band = class_band
        self.backend = backend
        self.nonlinear_passes = nonlinear_passes
        self.correct_speed = correct_speed

    @staticmethod
    def record(observations, speed, noise_floor_rel) -> Record:
        """The measurements as the smoother reads them; their noise covariance starts on the
        worker thread.

        Parameters
        ----------
        observations : Observations
            Measured outputs of the model.
        speed : float or array_like, shape (n_time,)
            Speed [m/s], constant or per sample.
        noise_floor_rel : float
            Lower bound of each channel's noise variance relative to its variance.

        Returns
        -------
        Record
            The record.
        """
        # The model describes deviations from static equilibrium: a sensor's offset (gravity in
        # an accelerometer, a deflection sensor's zero) and linear drift are fitted with the
        # road (_pass); the noise levels are those of the detrended channels.
        z = np.asarray(observations.signals, dtype=float)
        detrended = SteadyStateFilter.detrend(z)
        fs = 1.0 / float(observations.time[1] - observations.time[0])
        if np.ndim(speed) == 0:
            mean = profile = check_positive("speed", speed)
        else:  # the road filter at the mean speed; class fits on the distance grid
            profile = speed_profile(speed, z.shape[1])
            mean = float(profile.mean())
        noise = background().submit(measurement_covariance, detrended, fs, noise_floor_rel)
        return Record(z, detrended, observations.names, fs, mean, profile, noise)

    def smooth(
        self,
        record: Record,
        car,
        gd: float,
        auto: bool,
        summaries: bool = True,
        preview_roads: bool = True,
        linearised: bool = False,
    ) -> Smoothing:
        """The roads under ``car`` from ``record``.

        Parameters
        ----------
        record : Record
            The measurements.
        car : Vehicle
            The car (linear, or with nonlinear springs or dampers).
        gd : float
            Road level [m^3] of the road filter, or its starting value when ``auto``.
        auto : bool
            Read the road level from the data: for a linear car from the measurements'
            spectrum, for a nonlinear one from a first pass's road.
        summaries : bool
            Also fit the road's class and compute the IRI correction (False: a round of
            identification, which needs the states alone; ``level`` and ``iri_correction`` are
            then None, a tenth of a nonlinear car's round).
        preview_roads : bool
            Run the wheelbase preview where it applies (False: the roads are the smoother's
            own, and the speed's scale is read as with the preview, from the same states: a
            read of the speed alone, before an identification, at the cost of the smoother's
            passes).
        linearised : bool
            A nonlinear car, smoothed (RTS): after the residual-force passes, smooth it with
            its residual forces linearised at every sample
            (:func:`~roadss.filter.linearised_smoother.linearised_smoothing`: the lock of a
            friction damper) and take the final pass on the measurements less the response to
            the residuals expected there.

        Returns
        -------
        Smoothing
            The roads, states and what the final pass used.
        """
        z, zd, names, fs = record.z, record.detrended, record.names, record.fs
        speed, profile = record.speed, record.profile
        car = self.equivalent_car(car, zd, names, fs)
        rates = dict(car.rate_rms) if not car.linear and car.rate_dependent_dampers else None
        previews = self._previews(fs, z.shape[1])
        # a nonlinear car smoothed through its lock: the final pass's car is another (below)
        refine = linearised and not car.linear and self.smoother
        preview = None
        if previews and preview_roads and not refine:
            # the car is known: the preview's transfer on the worker, beside the road level
            preview = self._preview(car, names, fs, profile, z.shape[1])
        if auto and car.linear:
            gd, auto = self._spectral_level(car, names, zd, fs, profile, record.noise), False
        R = record.noise.result()
        first = None  # the first smoothed states: where a nonlinear car's correction starts
        if auto:
            aug, _, _, xs, _, _, _ = self._run(z, names, R, fs, speed, gd, car, True, False, zd=zd)
            gd = self._road_level(xs[aug.road_index], fs, profile)
            first = xs if self.smoother else None
        response, z_fit, added = None, z, 0.0
        if not car.linear:
            check_positive("nonlinear_passes", self.nonlinear_passes)
            model = car.linear_model(self.model)
            response = ResidualResponse(car, model, names, fs)
            if first is not None:
                z_fit, added = self._correct(z, response, first, aug.road_index)
                # the road level again: the linearised car's first road is too rough (it
                # carries the residual forces' response)
                aug, _, _, xs, _, _, _ = self._run(z_fit, names, R, fs, speed, gd, car, True, False)
                gd = self._road_level(xs[aug.road_index], fs, profile)
        # the preview needs the last pass's trends only: it runs alongside that pass's smoother
        passes = 0 if response is None else int(self.nonlinear_passes) - (first is not None)
        run = None if preview is None else functools.partial(preview[0], gd=gd, R=R)
        side = None if passes or refine else run
        aug, ss, xf, xs, ll, trends, ahead = self._run(
            z_fit,
            names,
            R,
            fs,
            speed,
            gd,
            car,
            self.smoother,
            alongside=side,
            zd=zd if z_fit is z else None,
        )
        if response is not None:
            n = response.n_states
            cov = ss.smoothed_covariance() if self.smoother else ss.P_post
            # each pass is causal for the filter (filtered states in, filtered states out)
            noise = np.sqrt(np.diag(R))
            for k in range(passes):
                est = (xs if self.smoother else xf).copy()
                est[:n] += added
                z_next, added = self._correct(z, response, est, aug.road_index, cov)
                # settled: the correction moved by less than PASS_TOLERANCE of the noise
                moved = np.sqrt(np.mean((z_next - z_fit) ** 2, axis=1))
                last = k == passes - 1 or bool(np.all(moved < PASS_TOLERANCE * noise))
                z_fit = z_next
                xf, xs, ll, trends, ahead = self._pass(
                    ss, z_fit, self.smoother, alongside=run if last and not refine else None
                )
                if last:
                    break
            if refine:
                # the friction wholly a residual: the final pass's car is the bare one
                start = xs.copy()
                start[:n] += added
                bare = car.dampers_as_residual()
                model = bare.linear_model(self.model)
                aug = augment(model, names, fs, speed, gd, self.n_low)
                ss = SteadyStateFilter(aug, R)
                bare_response = ResidualResponse(bare, model, names, fs)
                z_fit, added, road = self._linearised(
                    z, response, bare_response, aug, ss, R, start, cov, trends
                )
                if auto:  # the road level of the linearised smoother's road
                    gd = self._road_level(road, fs, profile)
                    aug = augment(model, names, fs, speed, gd, self.n_low)
                    ss = SteadyStateFilter(aug, R)
                response, car = bare_response, bare
                if previews and preview_roads:  # the preview of the bare car
                    preview = self._preview(car, names, fs, profile, z.shape[1])
                    run = functools.partial(preview[0], gd=gd, R=R)
                xf, xs, ll, trends, ahead = self._pass(ss, z_fit, True, alongside=run)
        states = xs if self.smoother else xf
        if response is not None:
            states[: response.n_states] += added
        rows = aug.road_index
        scale = None
        if previews:  # the states do not depend on the preview: the scale is read without it
            scale = self._speed_scale(car, states, rows, fs, profile)
            if scale is not None and scale.significant and self.correct_speed:
                profile, speed = profile * scale.scale, speed * scale.scale
                scale = dataclasses.replace(scale, applied=True)
                if preview is not None:  # the preview again, on the same data, at that speed
                    preview = self._preview(car, names, fs, profile, z.shape[1])
                    ahead = preview[0](z_fit - trends, gd=gd, R=R)
        if preview is None:
            road = states[rows]
            level = self._road_level(road, fs, profile) if summaries else None
        elif isinstance(ahead, list):  # pieces between slow stretches, each blended on its own
            _, q, f_max = preview
            road = states[rows].copy()
            for piece, interior in ahead:
                at = slice(piece.start * q, min((piece.stop - 1) * q + 1, road.shape[1]))
                road[:, at] = blend_ends(
                    interior, road[:, at], fs, self._preview_band(speed), factor=q, f_pass=f_max
                )[0]
            level = self._road_level(road, fs, profile) if summaries else None
            states[rows] = road
        else:  # the class from the blend at the preview's rate
            _, q, f_max = preview
            coarse_speed = profile if np.ndim(profile) == 0 else profile[::q]
            road, _, level = blend_ends(
                ahead,
                states[rows],
                fs,
                self._preview_band(speed),
                factor=q,
                f_pass=f_max,
                on_coarse=(lambda c: self._road_level(c, fs / q, coarse_speed))
                if summaries
                else None,
            )
            states[rows] = road
        check = functools.partial(self._check, ss, z_fit - trends, xf, fs, names)
        correction = None
        if summaries and self.smoother:
            band = None if preview is None else np.array(self._preview_band(1.0))
            correction = iri_correction(
                car.linear_model(self.model), names, R, gd, _speeds(profile), fs, self.n_low, band
            )
        elif summaries:  # the causal filter's gain and noise are its own
            correction = causal_iri_correction(
                car.linear_model(self.model),
                names,
                ss.K,
                ss.aug,
                ss.R,
                gd,
                _speeds(profile),
                fs,
                self.n_low,
            )
        return Smoothing(
            states, road, gd, level, ll, R, z_fit, ss.observer(), check, scale, correction, rates
        )

    def _speed_scale(self, car, states, rows, fs, speed):
        """The speed's scale by the lag between the front and rear roads of each track; not read
        where the full car's wheels were off the road too long (their road is invented:
        :data:`~roadss.filter.wheelbase_scale.MAX_LIFTED` bounds the share of the samples whose
        tyre force, low-passed at its ``LIFTED_BAND``, pulls)."""
        model = car.linear_model(self.model)
        tracks = PREVIEW_TRACKS[self.model]
        lifted = None
        if self.model == "full":
            lifted = detect_lift_off(model, states, fs, LIFTED_BAND, margin=0.0).lifted
        wheelbase = model.params.wheelbase
        return wheelbase_scale(
            states[rows], model.input_names, fs, speed, wheelbase, tracks, lifted
        )

    def equivalent_car(self, car, detrended, names, fs):
        """The car with each damper's friction and table linearised at the drive's rms rate.

        Parameters
        ----------
        car : Vehicle
            The car.
        detrended : ndarray, shape (n_z, n_time)
            The detrended measurements.
        names : sequence of str
            Their output names; the deflections (``defl_fl``, ...) are read.
        fs : float
            Sample rate [Hz].

        Returns
        -------
        Vehicle
            ``car`` itself without friction or damper tables
            (:attr:`~roadss.vehicle.files.Vehicle.rate_dependent_dampers`); otherwise
            :meth:`~roadss.vehicle.files.Vehicle.linearised_at` the rms rate of the deflections
            low-passed at :data:`RATE_BAND` (an axle whose deflections are not all measured
            keeps the car's rate, :data:`~roadss.vehicle.characteristics.FRICTION_RMS` for a
            file's car).
        """
        if car.linear:
            return car
        model = car.linear_model(self.model)
        sos = signal.butter(4, min(RATE_BAND, 0.4 * fs), fs=fs, output="sos")
        groups = self._rate_corners(car, model)
        rates = {}
        for key, corners in groups.items():
            channels = [f"defl_{c}".rstrip("_") for c in corners]
            if not all(c in names for c in channels):
                continue
            low = signal.sosfiltfilt(sos, detrended[[names.index(c) for c in channels]], axis=1)
            rates[key] = float(np.sqrt(np.mean(np.gradient(low, 1.0 / fs, axis=1) ** 2)))
        return car.linearised_at({k: v for k, v in rates.items() if v > 0}) if rates else car

    @staticmethod
    def _rate_corners(car, model):
        """``{friction key: the model's corner names}`` of the rate-dependent dampers."""
        groups, dependent = {}, car.rate_dependent_dampers
        for corner, (_, damper) in zip(model.corner_names, corner_keys(model)):
            if damper in dependent:
                groups.setdefault(friction_key(damper), []).append(corner)
        return groups

    @staticmethod
    def _check(ss, z, xf, fs, names):
        """The model check of the final pass: its innovations on the data it ran on, ``z``
        (trends removed), from its filtered states ``xf``, after :data:`SETTLE` seconds."""
        skip = min(int(SETTLE * fs), z.shape[1] // 2)
        e = ss.innovations(z, xf)[:, skip:]
        return check_innovations(e, ss.S, fs, names)

    def _run(self, z, names, R, fs, speed, gd, car, smooth, trend=True, alongside=None, zd=None):
        aug = augment(car.linear_model(self.model), names, fs, speed, gd, self.n_low)
        ss = SteadyStateFilter(aug, R)
        return (aug, ss) + self._pass(ss, z, smooth, trend, alongside, zd)

    def _pass(self, ss, z, smooth, trend=True, alongside=None, zd=None):
        """Filtered states, smoothed states (or None), log-likelihood of measurements z, the
        sensor trends fitted or removed, and ``alongside(z - trends)`` (None without it);
        ``zd``, when given, is ``z`` detrended already.

        The fast smoother is the exact one for a record that starts as a stationary draw, with
        each sensor's offset and linear drift fitted with the states; filterpy's smoother
        starts from the stationary covariance on detrended data (it has no trend terms); the
        causal filter runs on detrended data from rest with the steady-state gain. Without
        ``trend`` (a first pass, whose road only sets the road level) the fast smoother too
        runs on detrended data. ``alongside`` runs in a second thread while the fast smoother
        filters and smooths (the preview: it needs the trends, not the states)."""
        if self.backend == "fast" and smooth and trend:  # smooth_stationary, step by step
            m, trends, ll = ss.start(z, trend=1, detrended=zd)
            zc = z - trends
            side = None if alongside is None else background().submit(alongside, zc)
            xf = ss.filter(zc, m)
            xs = ss.smooth(xf)
            return xf, xs, ll, trends, (None if side is None else side.result())
        detrended = SteadyStateFilter.detrend(z) if zd is None else zd
        removed = z - detrended
        side = None if alongside is None else alongside(detrended)
        if self.backend == "fast" and smooth:
            return ss.smooth_stationary(detrended)[:3] + (removed, side)
        if self.backend == "filterpy":
            P0 = ss.stationary_covariance() if smooth else ss.P_post
            out = filterpy_filter(ss.aug, ss.R, detrended, P0, smooth=smooth)
            return out + (removed, side)
        xf = ss.filter(detrended)
        return xf, None, ss.log_likelihood(detrended, xf), removed, side

    def _spectral_level(self, car, names, detrended, fs, speed, pending):
        """Gd(n0) [m^3] of the road from the measurements' spectrum
        (:func:`~roadss.filter.road_level.road_level`; ``speed`` constant or per sample). At
        constant speed the record's transform and the car's transfer at its frequencies are
        computed while the noise covariance still is (``pending``, on the worker)."""
        band, model = self.class_band, car.linear_model(self.model)
        given = {}
        if np.ndim(speed) == 0:
            spectrum = band_spectrum(detrended, fs, speed, band)
            given = {
                "spectrum": spectrum,
                "transfer": track_response(model, names, spectrum[1], speed),
            }
        args = (model, names, detrended, fs, speed, pending.result(), self.n_low, band)
        return road_level(*args, **given)[0]

    def _preview_band(self, speed):
        """Frequencies [Hz] between which the preview's roads are kept: from the class band's
        longest wavelength to half its shortest; outside, the exact smoother's (the car does
        not carry the long wavelengths, and the crossfade near the ends then joins two
        comparable estimates)."""
        return self.class_band[0] * speed, 2 * self.class_band[1] * speed

    def _previews(self, fs, n_time) -> bool:
        """Whether the final roads come from the wheelbase preview: the fast smoother of a
        model with a wheelbase, on a record of 10 s or more."""
        return bool(
            self.preview
            and self.smoother
            and self.backend == "fast"
            and self.model in PREVIEW_TRACKS
            and n_time / fs >= 10.0
        )

    def _preview(self, car, names, fs, speed, n_time):
        """The wheelbase-preview smoother (where :meth:`_previews`):
        a function of the detrended measurements, the road level and the noise covariance
        (``run(zd, gd, R)``) that returns the preview's roads at ``fs / factor``, the factor,
        and the highest frequency [Hz] of those roads. At constant speed the car's transfer is
        computed meanwhile on the worker thread.

        The roads stop at twice the preview band's top, ``f_max``, so the record is solved at the
        lowest whole fraction of ``fs`` that keeps three samples per period of ``f_max``
        (:mod:`roadss.core.resampling`); :func:`~roadss.filter.preview.blend_ends` meets it
        there."""
        model = car.linear_model(self.model)
        wheelbase, mean = model.params.wheelbase, float(np.mean(speed))
        f_max = 2 * self._preview_band(mean)[1]
        q = band_factor(fs, f_max)
        if np.ndim(speed) == 0 or np.ptp(speed) <= 0.01 * mean:
            # the preview runs on the worker too, later: the transfer is done by then
            n_coarse = -(-n_time // q)
            args = (model, names, n_coarse, fs / q, mean, wheelbase, f_max)
            transfer = background().submit(preview_transfer, *args)

            def solve(zq, gd, Rq):
                return preview_roads(
                    model,
                    names,
                    zq,
                    fs / q,
                    mean,
                    gd,
                    Rq,
                    wheelbase,
                    self.n_low,
                    f_max,
                    transfer=transfer.result(),
                )
        else:
            coarse_speed = np.asarray(speed, dtype=float)[::q]
            pieces = moving_pieces(coarse_speed, fs / q)
            if not pieces:
                return None

            def piece_roads(zq, gd, Rq, piece):
                return preview_roads_varying(
                    model,
                    names,
                    zq[:, piece],
                    fs / q,
                    coarse_speed[piece],
                    gd,
                    Rq,
                    wheelbase,
                    self.n_low,
                    f_max,
                )

            if pieces == [slice(0, coarse_speed.size)]:
                solve = functools.partial(piece_roads, piece=pieces[0])
            else:

                def solve(zq, gd, Rq):
                    return [(p, piece_roads(zq, gd, Rq, p)) for p in pieces]

        def run(zd, gd, R):
            # white noise of variance r per sample at fs has r / q per sample at fs / q
            return solve(decimate(zd, q, fs, f_max), gd, np.asarray(R) / q)

        return run, q, f_max

    @staticmethod
    def _linearised(z, response, bare, aug, ss, R, start, cov, trends):
        """Measurements less the response of the ``bare`` car (its friction a residual alone)
        to the residual forces expected under the linearised smoother's posterior
        (:mod:`roadss.filter.linearised_smoother`), started from a linear pass's full states
        ``start`` and their covariance ``cov`` under ``response``'s car; that response's
        states, and the roads smoothed."""
        n, rows = response.n_states, list(aug.road_index)
        P = np.hstack([response.P, response.P_u])
        at = list(range(n)) + rows
        std = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", P, cov[np.ix_(at, at)], P), 0.0))
        states, std = linearised_smoothing(
            bare, aug, z - trends, R, start, std, ss.P_post, aug.road_index
        )
        added, outputs = bare(states[:n], roads=states[rows], std=std)
        return z - outputs, added, states[rows]

    @staticmethod
    def _correct(z, response, states, road_index, covariance=None):
        """Measurements less the response to the residual forces at the augmented ``states``
        (expected over their ``covariance``); that response's states."""
        rows = list(range(response.n_states)) + list(road_index)
        cov = None if covariance is None else covariance[np.ix_(rows, rows)]
        n = response.n_states
        added, outputs = response(states[:n], cov, states[list(road_index)])
        return z - outputs, added

    def _road_level(self, roads, fs, speed):
        """Gd(n0) [m^3] of the class fit on ``roads``; a fast record's roads decimated to about
        200 Hz first, by a filter that keeps the class band (:mod:`roadss.core.resampling`)."""
        f_top = self.class_band[1] * float(np.max(speed))  # the class band's top [Hz]
        q = min(int(fs // CLASS_FIT_RATE), band_factor(fs, f_top))
        if q > 1:
            roads = decimate(roads, q, fs, f_top)
            fs, speed = fs / q, speed if np.ndim(speed) == 0 else speed[::q]
        dx, on_grid = along_distance(roads, fs, speed)
        return classify_roads(on_grid, dx, band=self.class_band).gd_n0
