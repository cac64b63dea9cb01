"""The Kalman road estimator: filter or RTS smoother on the road-augmented model.

The road level (ISO class) and, optionally, the payload or the whole car
(:mod:`roadss.identify.identification`) are found from the data.
"""

from __future__ import annotations

import functools

import numpy as np
from sklearn.base import BaseEstimator

from roadss.core.threads import background
from roadss.core.validation import check_positive
from roadss.filter.augment import augment
from roadss.filter.noise import measurement_covariance
from roadss.filter.steady_state import SteadyStateFilter, filterpy_filter
from roadss.road.iso8608 import ESTIMATE_BAND

__all__ = ["KalmanRoadEstimator"]


class KalmanRoadEstimator(BaseEstimator):
    """Road profile(s) by Kalman filtering or RTS smoothing on the road-augmented model.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        Vehicle model; its road inputs are estimated.
    smoother : bool
        True: RTS smoother (offline, uses the whole record); False: causal Kalman filter.
    road_class : str
        ``"auto"`` (default): the road level is read from the data. For a known linear car, by
        the Whittle likelihood of the measurements' spectrum over the class band
        (:func:`roadss.filter.road_level.road_level`; at varying speed over pieces of about
        10 s); for a car with nonlinear springs or dampers, a first pass with class C, whose
        road's class fit (:func:`roadss.road.iso8608.classify_roads`) sets the road filter for
        the final pass; an identified car brings the likelihood's level. Or an ISO class
        letter, or ignored when ``gd_n0`` is given.
    gd_n0 : float, optional
        Road level [m^3] of the shaping filter (overrides ``road_class``).
    noise_floor_rel : float, optional
        Lower bound of each channel's noise variance in the road passes, relative to the
        channel's variance (the noise itself comes from
        :func:`roadss.filter.noise.noise_floor`): the filter never trusts a channel beyond
        what the model's accuracy supports; it binds only on data cleaner than that. Default
        1e-4 (40 dB) for the full model's smoother, 1e-3 (30 dB) for the reduced models (they
        average a car's corners) and for the causal filter (it loses with less: on a clean
        full-car drive 0.87-0.96 per wheel at 1e-3, 0.54-0.96 at 1e-4). Identification holds
        1e-3: its likelihood would otherwise fit the model's errors (two clean drives of cars
        off by up to 15 %, ``identify="all"``: band MAC 0.997 / 0.998 at 1e-3, 0.997 / 0.984 at
        1e-4, 0.56 / 0.84 at 1e-5).
    identify : {"none", "payload", "all"} or sequence of str
        Parameters identified from the drive by maximum likelihood before estimating
        (:func:`roadss.identify.identification.identify_vehicle`): ``"payload"`` a factor on the sprung
        mass and inertias, ``"all"`` every mass, spring, damper and tyre rate but ``fixed``.
        For a linear car the identified road level then sets the road filter.
    fixed : str, optional
        The parameter held for the scale when identifying (default
        :data:`roadss.identify.identification.FIXED`).
    preview : bool
        RTS smoother of the full or pitch model, on records of 10 s or more: take the roads
        from the wheelbase-preview smoother (:mod:`roadss.filter.preview`; in closed form at
        constant speed, within 1 %, by conjugate gradients at varying speed), in which the rear
        wheels follow the front wheels' road a wheelbase later, keeping the exact smoother's
        roads in the first and last second (crossfaded over the next), at wavelengths longer
        than ``class_band``'s and shorter than half its shortest.
    n_low : float
        Shaping-filter cut-off [cycles/m].
    class_band : (float, float)
        Spatial-frequency band [cycles/m] of the class fit on the estimate: wavelengths 1-50 m,
        where a car's responses carry the road (the ISO band 0.011-2.83 would read the
        estimator's prior at its ends).
    backend : {"fast", "filterpy"}
        Steady-state LTI recurrences, or filterpy's KalmanFilter and rts_smoother.
    params : dataclass, optional
        Nominal parameters of the model (default: the paper's).
    vehicle : Vehicle, optional
        The car as a vehicle file describes it (:func:`roadss.vehicle.files.read_vehicle`),
        instead of ``params``. Nonlinear springs or dampers are estimated through the
        linearised car: the model's response to the residual suspension forces, evaluated at
        the smoothed states, is subtracted from the measurements and the road smoothed again
        (:mod:`roadss.filter.residual_response`), ``nonlinear_passes`` times.
    nonlinear_passes : int
        Passes of that correction for a nonlinear ``vehicle``.

    Attributes
    ----------
    road_ : ndarray, shape (n_roads, n_time)
        Estimated road elevation(s) [m].
    road_names_ : tuple of str
        Names of the rows of ``road_``.
    states_ : ndarray, shape (n_states, n_time)
        Estimated augmented states.
    gd_n0_ : float
        Road level used by the final pass [m^3].
    road_class_ : str
        ISO class fitted to the estimated roads (geometric mean of their Gd(n0)). For reduced
        models each road is a mean of wheel tracks, whose level is lower than one track's
        (about 1/5 for the quarter car's mean of four independent-left/right wheels).
    mass_factor_ : float
        Payload factor used by the final pass (1 unless the payload was identified).
    identification_ : Identification or None
        What was identified (:class:`roadss.identify.identification.Identification`).
    vehicle_ : Vehicle
        The car the final pass used.
    R_ : ndarray, shape (n_z, n_z)
        Measurement-noise covariance used.
    log_likelihood_ : float
        Innovation log-likelihood of the final pass.
    linear_measurements_ : ndarray, shape (n_z, n_time)
        The measurements less the modelled response to a nonlinear car's residual suspension
        forces at the final states (what the linearised car explains); the measurements
        themselves for a linear car.
    observer_ : control.StateSpace
        The final pass's causal filter as a discrete system, measurements in, road elevations
        out (:meth:`roadss.filter.steady_state.SteadyStateFilter.observer`): a fixed-gain
        estimator to run in real time.
        Feed it measurements without their static offsets (``fit`` removes each channel's
        linear trend first).

    Examples
    --------
    >>> from roadss.simulation.scenario import DriveSettings, drive
    >>> from roadss.io.sensors import observation_set
    >>> sensors, inputs = drive("C", 1, DriveSettings(duration=20.0), snr_db=20.0)
    >>> smoother = KalmanRoadEstimator("full").fit(observation_set(sensors, "full"), speed=15.0)
    >>> smoother.road_.shape, smoother.road_class_
    ((4, 4001), 'C')
    """

    def __init__(
        self,
        model="full",
        smoother=True,
        road_class="auto",
        gd_n0=None,
        noise_floor_rel=None,
        identify="none",
        fixed=None,
        preview=True,
        n_low=0.011,
        class_band=ESTIMATE_BAND,
        backend="fast",
        params=None,
        vehicle=None,
        nonlinear_passes=4,
    ):
        self.model = model
        self.smoother = smoother
        self.road_class = road_class
        self.gd_n0 = gd_n0
        self.noise_floor_rel = noise_floor_rel
        self.identify = identify
        self.fixed = fixed
        self.preview = preview
        self.n_low = n_low
        self.class_band = class_band
        self.backend = backend
        self.params = params
        self.vehicle = vehicle
        self.nonlinear_passes = nonlinear_passes

    def _prior(self):
        """The car before identification, as a vehicle."""
        from roadss.vehicle.files import linear_vehicle
        from roadss.vehicle.models import build_model

        if self.vehicle is None:
            return linear_vehicle(build_model(self.model, self.params).params)
        if self.params is not None:
            raise ValueError("give params or vehicle, not both")
        if self.vehicle.model != self.model:
            raise ValueError(
                f"vehicle describes a {self.vehicle.model} car; the estimator's model is "
                f"{self.model!r}"
            )
        return self.vehicle

    def _run(self, z, names, R, fs, speed, gd, car, smooth, trend=True, alongside=None, zd=None):
        from roadss.vehicle.models import build_model

        aug = augment(build_model(self.model, car.params()), names, fs, speed, gd, self.n_low)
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

    def fit(self, observations, speed=None, reference=None):
        """Estimate the road(s) from an observation set.

        Parameters
        ----------
        observations : Observations
            Measured outputs of the model (:func:`roadss.io.sensors.observation_set`; any names
            that are outputs of the model). Sensor offsets and linear drifts do not matter: the
            smoother fits each channel's offset and drift with the road, the causal filter
            runs on detrended channels.
        speed : float or array_like, shape (n_time,)
            Vehicle speed [m/s], constant or per sample (required). The road filter is built
            for the mean speed (the vehicle dynamics do not depend on speed; the road prior's
            time scale does); class fits use the estimate resampled on a uniform distance grid.
        reference : None
            Ignored: the Kalman methods need no true road (the argument keeps one ``fit``
            signature for every estimator).

        Returns
        -------
        KalmanRoadEstimator
            ``self``, fitted.
        """
        from roadss.core.validation import check_choice
        from roadss.io.sensors import Observations
        from roadss.road.distance import speed_profile
        from roadss.road.iso8608 import class_from_gd, class_gd_n0
        from roadss.vehicle.models import build_model

        if not isinstance(observations, Observations):
            raise TypeError(
                "observations must be an Observations object (see roadss.io.sensors.observation_set)"
            )
        check_choice("backend", self.backend, ("fast", "filterpy"))
        if speed is None:
            raise ValueError(
                "speed is required by the Kalman methods: a number or one value per sample (m/s)"
            )
        # The model describes deviations from static equilibrium: a sensor's offset (gravity in
        # an accelerometer, a deflection sensor's zero) and linear drift are fitted with the
        # road (_pass); the noise levels are those of the detrended channels.
        z = np.asarray(observations.signals, dtype=float)
        detrended = SteadyStateFilter.detrend(z)
        names = observations.names
        fs = 1.0 / float(observations.time[1] - observations.time[0])
        if np.ndim(speed) == 0:
            speed = profile = check_positive("speed", speed)
        else:  # the road filter at the mean speed; class fits on the distance grid
            profile = speed_profile(speed, z.shape[1])
            speed = float(profile.mean())
        floor = self.noise_floor_rel
        if floor is None:
            floor = 1e-4 if self.smoother and self.model == "full" else 1e-3
        if self.gd_n0 is not None:
            gd = check_positive("gd_n0", self.gd_n0)
        elif self.road_class == "auto":
            gd = class_gd_n0("C")
        else:
            gd = class_gd_n0(self.road_class)
        car, found, auto = self._prior(), None, self.gd_n0 is None and self.road_class == "auto"
        # A car identified first brings its own road level; a known linear car has it from the
        # measurements' spectrum (road_level), a nonlinear one from a first pass (below).
        known = self.identify == "none" and auto and car.linear
        # the noise levels in a second thread, meanwhile the road level or the identification
        pending = background().submit(measurement_covariance, detrended, fs, floor)
        if self.identify != "none":
            from roadss.identify.identification import identify_vehicle

            found = identify_vehicle(
                observations,
                profile,
                car,
                free=self.identify,
                fixed=self.fixed,
                n_low=self.n_low,
                gd_n0=gd,
            )
            car = found.vehicle
            if auto and car.linear:  # the likelihood's road level: no class pass needed
                gd, auto = found.gd_n0, False
        # the car is known: the preview's transfer on the worker, beside the road level
        preview = self._preview(car, names, fs, profile, z.shape[1])
        if known:
            gd, auto = self._spectral_level(car, names, detrended, fs, profile, pending), False
        R = pending.result()
        first = None  # the first smoothed states: where a nonlinear car's correction starts
        if auto:
            aug, _, _, xs, _, _, _ = self._run(
                z, names, R, fs, speed, gd, car, True, False, zd=detrended
            )
            gd = self._road_level(xs[aug.road_index], fs, profile)
            first = xs if self.smoother else None
        response, z_fit, added = None, z, 0.0
        if not car.linear:
            from roadss.filter.residual_response import ResidualResponse

            check_positive("nonlinear_passes", self.nonlinear_passes)
            model = build_model(self.model, car.params())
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
        side = None if passes else run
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
            zd=detrended if z_fit is z else None,
        )
        if response is not None:
            n = response.n_states
            cov = ss.smoothed_covariance() if self.smoother else ss.P_post
            # each pass is causal for the filter (filtered states in, filtered states out)
            for k in range(passes):
                est = (xs if self.smoother else xf).copy()
                est[:n] += added
                z_fit, added = self._correct(z, response, est, aug.road_index, cov)
                last = run if k == passes - 1 else None
                xf, xs, ll, trends, ahead = self._pass(ss, z_fit, self.smoother, alongside=last)
        self.log_likelihood_ = ll
        if response is not None:
            (xs if self.smoother else xf)[: response.n_states] += added
        self.R_, self.linear_measurements_ = R, z_fit
        self.states_ = xs if self.smoother else xf
        rows = aug.road_index
        if preview is None:
            self.road_ = self.states_[rows]
            level = self._road_level(self.road_, fs, profile)
        else:  # the class from the blend at the preview's rate
            from roadss.filter.preview import blend_ends

            _, q, f_max = preview
            coarse_speed = profile if np.ndim(profile) == 0 else profile[::q]
            self.road_, _, level = blend_ends(
                ahead,
                self.states_[rows],
                fs,
                self._preview_band(speed),
                factor=q,
                f_pass=f_max,
                on_coarse=lambda coarse: self._road_level(coarse, fs / q, coarse_speed),
            )
            self.states_[rows] = self.road_
        self.road_names_ = build_model(self.model).input_names
        self.gd_n0_, self.vehicle_, self.identification_ = gd, car, found
        self.mass_factor_ = 1.0 if found is None else found.factors.get("payload", 1.0)
        self.road_class_ = class_from_gd(level)
        self.observer_ = ss.observer()
        return self

    def _spectral_level(self, car, names, detrended, fs, speed, pending):
        """Gd(n0) [m^3] of the road from the measurements' spectrum
        (:func:`~roadss.filter.road_level.road_level`; ``speed`` constant or per sample). At
        constant speed the record's transform and the car's transfer at its frequencies are
        computed while the noise covariance still is (``pending``, on the worker)."""
        from roadss.filter.road_level import band_spectrum, road_level, track_response
        from roadss.vehicle.models import build_model

        band, model = self.class_band, build_model(self.model, car.params())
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

    def _preview(self, car, names, fs, speed, n_time):
        """The wheelbase-preview smoother, or None when the final roads do not come from it:
        a function of the detrended measurements, the road level and the noise covariance
        (``run(zd, gd, R)``) that returns the preview's roads at ``fs / factor``, the factor,
        and the highest frequency [Hz] of those roads. At constant speed the car's transfer is
        computed meanwhile on the worker thread.

        The roads stop at twice the preview band's top, ``f_max``, so the record is solved at the
        lowest whole fraction of ``fs`` that keeps three samples per period of ``f_max``
        (:mod:`roadss.core.resampling`); :func:`~roadss.filter.preview.blend_ends` meets it there."""
        from roadss.core.resampling import band_factor, decimate
        from roadss.filter.preview import (
            PREVIEW_TRACKS,
            preview_roads,
            preview_roads_varying,
            preview_transfer,
        )
        from roadss.vehicle.models import build_model

        long_enough = n_time / fs >= 10.0
        if not (
            self.preview
            and self.smoother
            and self.backend == "fast"
            and self.model in PREVIEW_TRACKS
            and long_enough
        ):
            return None
        model = build_model(self.model, car.params())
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

            def solve(zq, gd, Rq):
                return preview_roads_varying(
                    model, names, zq, fs / q, coarse_speed, gd, Rq, wheelbase, self.n_low, f_max
                )

        def run(zd, gd, R):
            # white noise of variance r per sample at fs has r / q per sample at fs / q
            return solve(decimate(zd, q, fs, f_max), gd, np.asarray(R) / q)

        return run, q, f_max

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
        from roadss.core.resampling import band_factor, decimate
        from roadss.identify.identification import IDENTIFY_RATE
        from roadss.road.distance import along_distance
        from roadss.road.iso8608 import classify_roads

        f_top = self.class_band[1] * float(np.max(speed))  # the class band's top [Hz]
        q = min(int(fs // IDENTIFY_RATE), band_factor(fs, f_top))
        if q > 1:
            roads = decimate(roads, q, fs, f_top)
            fs, speed = fs / q, speed if np.ndim(speed) == 0 else speed[::q]
        dx, on_grid = along_distance(roads, fs, speed)
        return classify_roads(on_grid, dx, band=self.class_band).gd_n0
