"""The Kalman road estimator: filter or RTS smoother on the road-augmented model.

The road level (ISO class) and, optionally, the payload or the whole car
(:mod:`roadss.identify.identification`) are found from the data.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from sklearn.base import BaseEstimator, clone

from roadss.core.threads import one_blas_thread
from roadss.core.validation import check_choice, check_positive
from roadss.estimate.friction_search import GRID, search_friction
from roadss.filter.channel_delays import channel_delays
from roadss.filter.model_check import ModelCheck
from roadss.filter.road_smoother import RoadSmoother
from roadss.filter.wheelbase_scale import SMALLEST, WheelbaseScale
from roadss.identify import identify_vehicle
from roadss.identify.identification import auto_likelihood
from roadss.identify.parameters import (
    SPEED_SCALE,
    deflection_gains,
    frees_position,
    model_form_steps,
    named,
    split_friction,
)
from roadss.io.sensors import Observations
from roadss.road.iso8608 import ESTIMATE_BAND, class_from_gd, class_gd_n0
from roadss.vehicle.files import friction_keys, linear_vehicle
from roadss.vehicle.models import build_model

__all__ = ["PROBE_FRICTION", "KalmanRoadEstimator"]


def _with_friction(car, values):
    """``car`` (a vehicle) with the friction ``values`` [N] per key."""
    return dataclasses.replace(car, values={**car.values, **values})


def _with_lengths(car, factor):
    """``car`` (a vehicle) with its centre of gravity's distances to the axles times
    ``factor``: its wheelbase so, its weight shared by the axles as before."""
    values = {k: car.values[k] * factor for k in ("a1", "a2")}
    return dataclasses.replace(car, values={**car.values, **values})


def _identifies_all(identify):
    """Whether ``identify`` is ``"all"`` (the car and, where the data contradict it, its form)."""
    return isinstance(identify, str) and identify == "all"


#: Damper friction [N] of the one candidate that ``identify="all"`` tries beside the car alone
#: when the vehicle declares none: where the innovations contradict that car less, the data
#: hold friction, and the car's form is freed as on a failed check. Measured on the real-car
#: drives (no file, two seeds): 40 N raised the deviance 1.3-1.8 times on frictionless cars
#: (gain errors included) and lowered it 2.4-3.5 times on 60 N, where the check had passed
#: with the IRI 11 % high.
PROBE_FRICTION = 40.0


def _likelihood_scale(found, record):
    """The speed's scale an identification read (``speed_scale`` free) on ``record`` (the
    drive at the speed as given), as a WheelbaseScale: significant beyond three standard errors
    and :data:`~roadss.filter.wheelbase_scale.SMALLEST`, as the wheelbase delay's reading."""
    (read,) = [p for p in found.parameters if p.name == SPEED_SCALE]
    sigma = read.standard_error if np.isfinite(read.standard_error) else 0.0
    return WheelbaseScale(
        scale=read.value,
        sigma=sigma,
        metres=float(np.sum(np.broadcast_to(record.profile, record.z.shape[1])) / record.fs),
        significant=bool(abs(read.value - 1.0) > max(3 * sigma, SMALLEST)),
        applied=True,
    )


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
        average a car's corners) and for the causal filter (it loses with less). Identification
        holds 1e-3: its likelihood would otherwise fit the model's errors. Measured in
        :doc:`/own_vehicle`.
    identify : {"none", "payload", "all"} or sequence of str
        Parameters identified from the drive by maximum likelihood before estimating
        (:func:`roadss.identify.identification.identify_vehicle`): ``"payload"`` a factor on
        the sprung mass and inertias, ``"all"`` every mass, spring, damper and tyre rate but
        ``fixed``; a channel's gain ``gain_<channel>`` (a calibration off: the channel is
        divided by it before the roads are estimated). The likelihood is
        :func:`~roadss.identify.identification.identify_vehicle`'s ``"auto"`` choice for a
        described car (``params`` or ``vehicle``: the Whittle one, whose rear wheels follow the
        front ones by the car's wheelbase, where the speed is steady), the exact one for the
        paper's car standing in (``identification_.likelihood`` says which); in the Whittle
        one ``"all"`` frees the deflections' gains too, relative to each other, but those the
        vehicle file's ``[gains]`` declares
        (:func:`~roadss.identify.parameters.deflection_gains`), and its friction step reads
        the speed's scale after the first search (``speed_scale`` freed beside the car at the
        friction found), searching again at that speed where it is off. For a linear car
        the identified road level then sets the road filter. Damper friction keys among the
        names
        (``"payload,friction_front,friction_rear"``) are searched around that: each candidate
        friction's car identified and its road estimated, the one whose innovations the model
        contradicts least kept (:mod:`roadss.estimate.friction_search`; ``friction_search_``).
        ``"all"`` on data its car does not explain (the model check fails) frees the car's
        form too, what nothing declares, in turn: the body accelerometer's position, then the
        dampers' friction searched with it; the step the innovations contradict least is kept
        if they contradict it less than the car alone (``model_form_``). Where the vehicle
        declares no friction and the check passes, the car is also fitted with
        :data:`PROBE_FRICTION` in every damper, and the form freed the same way when the
        innovations contradict that car less than the car alone (a car bent to absorb friction
        can pass the check). A car that the
        data do not contradict costs that one fit more; one that they do, a friction search
        (dozens of identifications) unless the vehicle declares the friction. ``"all"``
        without a vehicle, at a steady speed, fits the car a second time, all of it again: the
        paper's car with the wheelbase the first car's roads read by their lag (the speed
        channel's scale taken as right), in the Whittle likelihood and with the gains so;
        it is kept where the model contradicts its innovations less than the exact
        likelihood's car's (``wheelbase_read_``).
    fixed : str, optional
        The parameter held for the scale when identifying (default
        :data:`roadss.identify.parameters.FIXED`).
    preview : bool
        RTS smoother of the full or pitch model, on records of 10 s or more: take the roads
        of the wheelbase-preview smoother (:mod:`roadss.filter.preview`; in closed form at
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
        (:mod:`roadss.filter.residual_response`), ``nonlinear_passes`` times. A car with
        damper friction or damper tables (the car given, or the one identified), smoothed, is
        then smoothed once more with its residual forces linearised at every sample
        (:mod:`roadss.filter.linearised_smoother`: a damper's lock, a table's steep low-speed
        part), and the road taken from that; the identification and the friction search
        compare their candidates by the passes alone.
    nonlinear_passes : int
        Passes of that correction for a nonlinear ``vehicle``.
    correct_speed : {"auto", True, False}
        With the preview: correct the speed by its scale from the wheelbase delay, the lag
        between each track's front and rear roads
        (:mod:`roadss.filter.wheelbase_scale`), when it is significant. ``"auto"`` corrects
        when the car is described (``params`` or ``vehicle`` given): the paper's car standing
        in for another one, even identified (``identify="all"`` leaves the lengths), reads
        the lag percents off (:doc:`/real_cars`), so there the scale is only measured. With
        an identification (not a friction search) the scale is read first, by the prior car,
        and the car identified at the corrected speed: the Whittle likelihood ties the rear
        roads to the front ones by wheelbase / speed, and ``identify="all"`` at a speed 2 %
        high bent the car to take up the delay (the IRI +1.7 ... +2.3 % at 1.5 %, the scale
        read after it 0.996 for 0.980).
    correct_delays : {"auto", True, False}
        Full model: estimate each channel's time offset against ``body_acc`` (a logger's
        channels that arrive late) by the car's model
        (:func:`~roadss.filter.channel_delays.channel_delays`) and shift the channels that are
        significantly out of step back before anything else (identification included).
        ``"auto"``: when the car is described, as for ``correct_speed`` (a wrong car reads
        the delays up to 2 ms off). Never while ``identify`` frees the body accelerometer's
        position (the delay would take up its phase), unless it searches friction too: then
        the delays are read by the car found, position and all. With a friction search the
        delays are read after it, by the car found, and where that car explains the channels
        shifted back better than as they came, the friction is searched again near that value
        on the channels in step (late channels read as friction; friction the car's
        linearisation leaves out reads as delays).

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
        What was identified (:class:`roadss.identify.results.Identification`).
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
    friction_search_ : FrictionSearch or None
        The friction found and every candidate tried (both searches' when the channels' delays
        were shifted after the first), where ``identify`` names friction keys.
    model_form_ : dict or None
        With ``identify="all"`` on data its car does not explain, or that the friction probe
        explains better: the first check's ``findings`` and ``deviance``, the ``probe``'s
        ``friction`` and ``deviance`` (when it ran, on a check that passed, and explained
        them better), the steps ``tried``
        (the names each ``freed``, its ``deviance`` and whether it ``passed``) and the names of
        the step ``kept`` (None: the car alone kept); None otherwise.
    wheelbase_read_ : dict or None
        With ``identify="all"`` and no vehicle, where the roads' lag was read at a steady
        speed: the ``wheelbase`` [m] read, the ``scale`` (the paper's wheelbase over it), each
        fit's model-check ``deviance`` (``exact``: the paper's car; ``whittle``: with that
        wheelbase) and which was ``kept``; None otherwise.
    model_check_ : ModelCheck
        The final pass's innovations against their model, per channel and octave band
        (:mod:`roadss.filter.model_check`): where the car or the sensors are not what the model
        says, ``model_check_.findings`` names the channel and the band.
    speed_scale_ : WheelbaseScale or None
        The speed's scale by the wheelbase delay
        (:class:`~roadss.filter.wheelbase_scale.WheelbaseScale`: ``scale`` multiplies the
        speed, ``applied`` says whether the roads are at the corrected speed; the distance of
        ``road_``'s samples is then the corrected speed's); None without the preview.
    iri_correction_ : IRICorrection or None
        The smoother's or the causal filter's noise and gain on the IRI of ``road_``
        (:class:`~roadss.filter.iri_correction.IRICorrection`): ``correct(iri, road, speed)``
        gives the road's IRI from the estimate's.
    channel_delays_ : ChannelDelays or None
        The channels' delays (:class:`~roadss.filter.channel_delays.ChannelDelays`;
        ``applied`` when the fit ran on the shifted channels); None when not estimated.
    rate_rms_ : dict or None
        ``{friction key: rms deflection rate [m/s]}`` at which the car's damper friction and
        tables were linearised, read from the drive's deflections
        (:meth:`~roadss.filter.road_smoother.RoadSmoother.equivalent_car`); None for a car
        without them.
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
        correct_speed="auto",
        correct_delays="auto",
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
        self.correct_speed = correct_speed
        self.correct_delays = correct_delays

    @property
    def model_check_(self) -> ModelCheck:
        """The final pass's innovations against their model, computed on first use.

        Returns
        -------
        ModelCheck
            Per channel and octave band the innovation power over the model's
            (:mod:`roadss.filter.model_check`); ``findings`` names where the car or the sensors
            are not what the model says.
        """
        return self._model_check()

    @property
    def _stand_in_read(self) -> bool:
        """Whether the paper's car stands in with the wheelbase a drive read."""
        return getattr(self, "_stand_in", None) is not None

    @property
    def _described(self) -> bool:
        """Whether the car is described (``params`` or ``vehicle``): its lengths, the wheelbase
        among them, are its own and not the paper's car's standing in."""
        return self.params is not None or self.vehicle is not None

    def _prior(self):
        """The car before identification, as a vehicle (the paper's car standing in with the
        wheelbase a drive read, :meth:`_read_wheelbase`)."""
        if self._stand_in_read:
            return self._stand_in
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

    def _delays(self, smoother, observations, record, car, speed, floor):
        """The channels' delays against ``body_acc`` by ``car`` (its friction linearised at
        the drive's rates), and the observations and record shifted back when they are
        significant."""
        linear = smoother.equivalent_car(car, record.detrended, record.names, record.fs)
        delays = channel_delays(
            record.detrended,
            record.names,
            record.fs,
            record.speed,
            linear.linear_model(self.model),
            record.noise.result(),
            self.n_low,
        )
        if delays.significant:  # the channels back in step, then everything else
            signals = delays.shift(observations.signals, record.fs)
            observations = dataclasses.replace(observations, signals=signals)
            record = smoother.record(observations, speed, floor)
            delays = dataclasses.replace(delays, applied=True)
        return delays, observations, record

    def _search_friction(
        self, smoother, observations, record, car, gd, auto, free, speed, floor, friction, grid
    ):
        """The search of the friction keys ``friction`` on ``car`` (:func:`search_friction`
        over ``grid``), and the run of :meth:`_fit_car` at the friction found. Each candidate's
        identification starts from that of the nearest candidate tried (its car differs in the
        friction alone)."""
        best = {}  # the run of least deviance so far (only it is kept: runs are large)
        found = {}  # each candidate's identification, by its friction values

        def deviance(values):
            point = np.array([values[k] for k in friction])
            near = min(found, key=lambda p: np.sum(np.abs(point - p)), default=None)
            run = self._fit_car(
                smoother,
                observations,
                record,
                _with_friction(car, values),
                gd,
                auto,
                free,
                speed,
                floor,
                start=found.get(near),
            )
            found[tuple(point)] = run[2]
            value = run[0].model_check().deviance
            if not best or value < best["deviance"]:
                best.update(deviance=value, run=run)
            return value

        # dozens of small estimates: BLAS threads only contend there, beside other processes
        # most of all (core.threads)
        with one_blas_thread():
            return search_friction(deviance, friction, grid), best["run"]

    def _fit_car(
        self, smoother, observations, record, car, gd, auto, free, speed, floor, start=None
    ):
        """Identify what ``free`` names of ``car`` (if anything; from ``start``'s values, an
        identification of a car like it, when given), then smooth: the result, the car, the
        identification (or None), the record, the observations and the road level."""
        found = None
        if free != "none":
            found = identify_vehicle(
                observations,
                record.profile,
                car,
                free=free,
                fixed=self.fixed,
                n_low=self.n_low,
                gd_n0=gd,
                # the Whittle likelihood ties the rear roads to the front ones by the wheelbase:
                # only a described car's, or the one a drive read (likelihood="auto")
                likelihood="auto" if self._described or self._stand_in_read else "exact",
                start=start,
            )
            car = found.vehicle
            if SPEED_SCALE in found.factors:  # the roads at the speed the likelihood read
                speed = record.profile * found.factors[SPEED_SCALE]
            if found.gains:  # each channel as the truth: read back by its identified gain
                read = np.array([found.gains.get(n, 1.0) for n in observations.names])
                observations = dataclasses.replace(
                    observations, signals=observations.signals / read[:, None]
                )
            if found.gains or SPEED_SCALE in found.factors:  # the record of what changed
                record = smoother.record(observations, speed, floor)
            if auto and car.linear:  # the likelihood's road level: no class pass needed
                gd, auto = found.gd_n0, False
        result = smoother.smooth(record, car, gd, auto)
        return result, car, found, record, observations, gd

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
        if not isinstance(observations, Observations):
            raise TypeError(
                "observations must be an Observations object "
                "(see roadss.io.sensors.observation_set)"
            )
        check_choice("backend", self.backend, ("fast", "filterpy"))
        if speed is None:
            raise ValueError(
                "speed is required by the Kalman methods: a number or one value per sample (m/s)"
            )
        self._fit(observations, speed, self.identify)
        self.model_form_ = self.wheelbase_read_ = None
        if _identifies_all(self.identify):
            self._fit_form(observations, speed)
            if not (self._described or self._stand_in_read):
                self._read_wheelbase(observations, speed)
        return self

    def _fit_form(self, observations, speed):
        """``identify="all"``'s steps past the car alone: its form freed where the data
        contradict it, or where the friction probe explains them better."""
        probe = self._friction_probe
        rubs = probe is not None and probe[1] < self.model_check_.deviance
        if rubs or not self.model_check_.passed:  # the data contradict the car: its form
            self._free_model_form(observations, speed, probe if rubs else None)

    def _read_wheelbase(self, observations, speed):
        """``identify="all"`` with the paper's car standing in: the car identified again,
        its wheelbase the one the roads' lag reads at the speed channel's scale, in the Whittle
        likelihood (which ties the rear roads to the front ones and so reads the deflections'
        gains; :func:`~roadss.identify.parameters.deflection_gains`); kept where the model
        contradicts its innovations less than the exact likelihood's car's. The speed's scale
        is not read so (the lag reads the wheelbase over the scale, and the wheelbase is not
        known), nor are the channels' delays (the stand-in's responses are the paper's car's).
        ``wheelbase_read_`` says what was read and which car was kept."""
        scale = self.speed_scale_
        if scale is None or auto_likelihood(observations, speed, True) != "whittle":
            return
        prior = self._prior()
        trial = clone(self)
        trial._stand_in = _with_lengths(prior, 1.0 / scale.scale)
        trial._fit(observations, speed, trial.identify)
        trial.model_form_ = trial.wheelbase_read_ = None
        trial._fit_form(observations, speed)
        exact, whittle = self.model_check_.deviance, trial.model_check_.deviance
        kept = whittle < exact
        if kept:  # its fitted attributes (ending in "_", and the cached check)
            fitted = {k: v for k, v in vars(trial).items() if k.endswith("_")}
            self.__dict__.update(fitted, _model_check=trial._model_check)
        self.wheelbase_read_ = {
            "wheelbase": build_model(self.model, trial._stand_in.params()).params.wheelbase,
            "scale": scale.scale,
            "deviance": {"exact": exact, "whittle": whittle},
            "kept": "whittle" if kept else "exact",
        }

    def _free_model_form(self, observations, speed, probe=None):
        """``identify="all"`` on data that contradict the car identified: the model-form
        parameters that nothing declares freed too, in turn
        (:func:`~roadss.identify.parameters.model_form_steps`: the body accelerometer's
        position, then the dampers' friction searched with it); the step whose innovations the
        model contradicts least is kept if it contradicts them less than the car alone
        (``model_form_`` says what was tried). Every step is tried, not only up to the first
        whose check passes: with the position free the channels' delays are not read, and on
        60 N of friction not told that alone passed the check at band MAC 0.990, where the
        friction searched gives 0.997."""
        first = self.model_check_
        tried, best, kept = [], None, None
        for names in model_form_steps(self.model, self.vehicle, observations.names):
            trial = clone(self).set_params(identify=("all",) + names)
            trial._stand_in = getattr(self, "_stand_in", None)
            trial._fit(observations, speed, trial.identify)
            check = trial.model_check_
            tried.append({"freed": list(names), "deviance": check.deviance, "passed": check.passed})
            if check.deviance < (first.deviance if best is None else best.model_check_.deviance):
                best, kept = trial, list(names)
        if best is not None:  # its fitted attributes (ending in "_", and the cached check)
            fitted = {k: v for k, v in vars(best).items() if k.endswith("_")}
            self.__dict__.update(fitted, _model_check=best._model_check)
        self.model_form_ = {
            "findings": list(first.findings),
            "deviance": first.deviance,
            **({} if probe is None else {"probe": {"friction": probe[0], "deviance": probe[1]}}),
            "tried": tried,
            "kept": kept,
        }

    def _fit(self, observations, speed, identify):
        """:meth:`fit` past its checks, with ``identify`` for ``self.identify``."""
        self._friction_probe = None  # (friction [N], deviance) with "all" and none declared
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
        check_choice("correct_speed", self.correct_speed, ("auto", True, False))
        check_choice("correct_delays", self.correct_delays, ("auto", True, False))
        described = self._described
        correct = described if self.correct_speed == "auto" else bool(self.correct_speed)
        in_step = described if self.correct_delays == "auto" else bool(self.correct_delays)
        smoother = RoadSmoother(
            self.model,
            self.smoother,
            self.preview,
            self.n_low,
            self.class_band,
            self.backend,
            self.nonlinear_passes,
            correct_speed=correct,
        )
        # the noise levels in a second thread, meanwhile the road level or the identification
        record = smoother.record(observations, speed, floor)
        in_step = in_step and self.model == "full" and len(observations.names) > 1
        # with body_acc's position free the model does not know where it sits yet: its delay
        # against the deflections would take up the position's phase (a friction search reads
        # the delays by the car it found, position and all)
        align = in_step and not frees_position(identify)
        friction, free = split_friction(self.model, identify)
        lengths = described or self._stand_in_read
        whittle = lengths and auto_likelihood(observations, speed, True) == "whittle"
        if whittle:
            # the rear deflections repeat the front ones' road: their gains can be read too
            declared = () if self.vehicle is None else self.vehicle.gains
            free = deflection_gains(free, observations.names, declared)
            # "all"'s friction step reads the speed's scale in the likelihood after its first
            # search: the prior car would take the lock for a speed error (the first reading
            # below is skipped), and the whole car freed takes a speed error up
            read_speed = correct and bool(friction) and "all" in named(free)
        else:
            read_speed = False
        delays = search = None
        if align and not friction:
            delays, observations, record = self._delays(
                smoother, observations, record, car, speed, floor
            )
        first_scale = None
        identified = correct and described and free != "none" and not friction
        if identified and whittle:
            # the Whittle likelihood ties the rear roads to the front ones by wheelbase / speed:
            # the speed as the wheelbase delay reads it, before the identification (the exact
            # likelihood's wheel roads are independent: a stop-and-go drive's identification)
            read = smoother.smooth(record, car, gd, auto, summaries=False, preview_roads=False)
            first_scale = read.speed_scale
            if first_scale is not None and first_scale.applied:
                speed = record.profile * first_scale.scale
                record = smoother.record(observations, speed, floor)
            else:
                first_scale = None
        if friction:  # each candidate's car identified and its road estimated
            prior, grid, tried = car, GRID, []
            for first in (True, False):
                search, run = self._search_friction(
                    smoother,
                    observations,
                    record,
                    prior,
                    gd,
                    auto,
                    free,
                    speed,
                    floor,
                    friction,
                    grid,
                )
                tried += search.evaluations  # the summary counts both searches' estimates
                search = dataclasses.replace(search, evaluations=list(tried))
                if not (first and (in_step or read_speed)):
                    break
                corrected = False
                if in_step:  # the delays by the car found (identified, with its friction)
                    delays, shifted, moved = self._delays(
                        smoother, observations, record, run[1], speed, floor
                    )
                if in_step and delays.applied:
                    # kept only where that car explains the channels shifted back better than
                    # as they came: friction its linearisation leaves out reads as delays too
                    # (150 N on class B: 0.3-1.4 ms, and a second search 60 % more
                    # contradicted)
                    again = self._fit_car(
                        smoother,
                        shifted,
                        moved,
                        _with_friction(prior, search.values),
                        gd,
                        auto,
                        free,
                        speed,
                        floor,
                        start=run[2],
                    )
                    if again[0].model_check().deviance >= search.deviance:
                        delays = dataclasses.replace(delays, applied=False)
                    else:
                        observations, record, corrected = shifted, moved, True
                if read_speed:  # the speed's scale in the likelihood, at the friction found
                    reading = self._fit_car(
                        smoother,
                        observations,
                        record,
                        _with_friction(prior, search.values),
                        gd,
                        auto,
                        f"{free},{SPEED_SCALE}",
                        speed,
                        floor,
                    )
                    scale = _likelihood_scale(reading[2], record)
                    if scale.significant:  # searched again at that speed, held
                        first_scale, corrected = scale, True
                        speed = record.profile * scale.scale
                        record = smoother.record(observations, speed, floor)
                if not corrected:
                    break
                # channels out of step or a speed off read as friction: searched again, with
                # them corrected, near the value found
                common = float(np.mean(list(search.values.values())))
                grid = tuple(max(common, GRID[1]) * np.linspace(0.5, 1.5, 5))
            result, car, found, record, observations, gd = run
            if found is not None:  # the identification around which the friction was found
                found = dataclasses.replace(found, friction=search.summary())
            check = functools.cache(result.model_check)
        else:
            prior, level = car, gd
            result, car, found, record, observations, gd = self._fit_car(
                smoother, observations, record, car, gd, auto, free, speed, floor
            )
            check = functools.cache(result.model_check)
            undeclared = [k for k in friction_keys(self.model) if k not in prior.values]
            if _identifies_all(identify) and undeclared and found and check().passed:
                # one candidate friction beside the car alone (PROBE_FRICTION): a failed
                # check frees the car's form without it
                probe = dict.fromkeys(undeclared, PROBE_FRICTION)
                run = self._fit_car(
                    smoother,
                    observations,
                    record,
                    _with_friction(prior, probe),
                    level,
                    auto,
                    free,
                    speed,
                    floor,
                    start=found,
                )
                self._friction_probe = (PROBE_FRICTION, run[0].model_check().deviance)
        if self.smoother and car.rate_dependent_dampers:
            # the estimate of a car with friction or damper tables: linearised at every sample
            result = smoother.smooth(record, car, gd, auto, linearised=True)
            check = functools.cache(result.model_check)
        self.road_, self.states_ = result.road, result.states
        self.road_names_ = build_model(self.model).input_names
        self.log_likelihood_, self.R_ = result.log_likelihood, result.R
        self.linear_measurements_ = result.linear_measurements
        self.gd_n0_, self.vehicle_, self.identification_ = result.gd_n0, car, found
        self.mass_factor_ = 1.0 if found is None else found.factors.get("payload", 1.0)
        self.road_class_ = class_from_gd(result.level)
        self.observer_ = result.observer
        self.rate_rms_ = result.rate_rms
        scale = result.speed_scale
        if first_scale is not None:  # the speed was scaled before the identification
            again = scale.scale if scale is not None and scale.applied else 1.0
            scale = dataclasses.replace(
                first_scale if scale is None else scale,
                scale=first_scale.scale * again,
                significant=True,
                applied=True,
            )
        if found is not None and SPEED_SCALE in found.factors:  # named: the likelihood's
            read = _likelihood_scale(found, record)
            again = scale.scale if scale is not None and scale.applied else 1.0
            scale = dataclasses.replace(read, scale=read.scale * again)
        self.speed_scale_ = scale
        self.iri_correction_ = result.iri_correction
        self.channel_delays_ = delays
        self.friction_search_ = search
        self._model_check = check
        return self
