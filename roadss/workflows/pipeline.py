"""The measured-data workflow: from sensor data to an estimated road and its files.

The road under each wheel, its ISO class and its IRI per segment, written as CSV and JSON.
"""

from __future__ import annotations

import functools
import json
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from roadss.core.files import atomic_path, write_columns
from roadss.core.validation import DataWarning, check_choice, check_positive
from roadss.estimate import sensor_checks, wheelbase_checks
from roadss.estimate.factory import make_estimator
from roadss.estimate.tyre_footprint import roads_without_footprint
from roadss.filter.lift_off import detect_lift_off
from roadss.filter.wheelbase_scale import CAR_WHEELBASES
from roadss.identify.parameters import frees_position
from roadss.io.sensors import SensorData, observation_set
from roadss.road.distance import along_distance, distance_from_speed, to_uniform_distance
from roadss.road.files import write_erd
from roadss.road.iso8608 import (
    ESTIMATE_BAND,
    _classify_each,
    class_from_gd,
    classify_road,
    classify_roads,
)
from roadss.road.roughness import IRIResult, TrackPairIRI, iri
from roadss.vehicle import FullCarParams, build_model, group_matrix
from roadss.vehicle.files import friction_key, friction_keys

__all__ = [
    "METHOD_IRI",
    "ROAD_MEANING",
    "TRACK_PAIRS",
    "road_offsets",
    "RoadEstimate",
    "RoadFit",
    "estimate_road",
    "fit_road",
]


#: What the methods other than the smoother read of the road, said with every estimate of theirs
#: (``examples/studies/method_iri.py``: class C, 10-30 m/s, 20 dB; rts within 0.42 %).
METHOD_IRI = {
    "kalman": (
        "the causal Kalman filter (method kalman, for real time) lags the road and passes only "
        "part of it: its profile's own IRI reads 17-27 % low on simulated drives and its level "
        "half of the road's; the IRI and the class reported are corrected for the filter's "
        "gain and noise (the IRI within 1.6 % there, docs/methods/method_iri.csv), the profile "
        "is not; for the profile use rts, the default"
    ),
    "ica": (
        "ICA (method ica, the paper's estimator, kept for comparison) reads the IRI 16-58 % "
        "low on simulated drives (docs/methods/method_iri.csv); for the IRI and the class use "
        "rts, the default"
    ),
}


#: What each estimated road is: the wheel track(s) it stands for.
ROAD_MEANING = {
    "road": "mean of the four wheel tracks (fl, fr, rl, rr)",
    "road_front": "mean of the front wheel tracks (fl, fr)",
    "road_rear": "mean of the rear wheel tracks (rl, rr)",
    "road_left": "mean of the left wheel tracks (fl, rl)",
    "road_right": "mean of the right wheel tracks (fr, rr)",
    "road_fl": "front left wheel track",
    "road_fr": "front right wheel track",
    "road_rl": "rear left wheel track",
    "road_rr": "rear right wheel track",
}


#: Left and right tracks each model estimates, for the two-track measures (MRI, HRI).
TRACK_PAIRS = {
    "full": {"front axle": ("road_fl", "road_fr"), "rear axle": ("road_rl", "road_rr")},
    "roll": {"both axles": ("road_left", "road_right")},
}


def road_offsets(model: str, wheelbase: float) -> dict:
    """Where each road of a model lies, ahead of the rear axle [m].

    Front roads lie a wheelbase ahead of the rear ones; a mean of front and rear tracks
    (quarter, roll) is given at mid-wheelbase, although it is the mean of two places.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.
    wheelbase : float
        Front-to-rear axle distance [m].

    Returns
    -------
    dict
        ``{road name: offset [m]}``.

    Examples
    --------
    >>> road_offsets("pitch", 2.87)
    {'road_front': 2.87, 'road_rear': 0.0}
    """
    offsets = group_matrix(model) @ np.array([wheelbase, wheelbase, 0.0, 0.0])
    return {name: float(o) for name, o in zip(build_model(model).input_names, offsets)}


@dataclass(frozen=True)
class RoadEstimate:
    """An estimated road.

    A row of the estimate is one instant: at ``distance`` the rear axle is there, and each
    road lies at ``distance + offsets[road]`` (the front wheels a wheelbase ahead).

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        Time [s], on the input's time base.
    distance : ndarray, shape (n_time,)
        Distance travelled since the first sample [m] (speed x time, or the integral of a
        measured speed): the rear axle's position.
    roads : ndarray, shape (n_roads, n_time)
        Estimated elevation(s) [m], zero mean.
    road_names : tuple of str
        ``road`` (quarter), ``road_front``/``road_rear`` (pitch), ``road_left``/``road_right``
        (roll) or ``road_fl`` ... ``road_rr`` (full); see :data:`ROAD_MEANING`.
    method, model : str
        How it was estimated.
    speed : float
        Speed [m/s], the mean when it varies.
    road_class : str
        ISO 8608 class fitted to the estimated roads together (wavelengths 1-50 m).
    gd_n0 : float
        Fitted Gd(n0) [m^3].
    elapsed_s : float
        Estimation time [s].
    iri : dict
        IRI [m/km] of the road under each wheel (ASTM E1926 on a uniform grid in distance):
        for the Kalman methods the estimated road's with what their noise adds and their gain
        takes away undone (``iri_correction``), so that it is the road's and not the estimated
        profile's; for ICA the estimated road's.
    iri_segments : dict
        Per road, the IRI of consecutive segments: a list of ``{"start", "end", "iri"}``
        (m of ``distance``, m, m/km).
    offsets : dict
        Position of each road ahead of the rear axle [m] (:func:`road_offsets`).
    track_pairs : dict
        For models that estimate a left and a right track (:data:`TRACK_PAIRS`): per axle the
        two tracks' IRI, MRI and HRI, whole and per segment
        (:meth:`roadss.road.roughness.TrackPairIRI.to_dict` plus the ``left`` and ``right``
        road names).
    class_segments : dict
        Per road, the ISO class of each segment: ``{"start", "end", "road_class", "gd_n0"}``
        (fitted over wavelengths 1-50 m; None where a segment is too short to fit).
    mass_factor : float or None
        Sprung-mass factor used (Kalman methods; the payload identified, 1 without).
    speed_range : (float, float) or None
        Lowest and highest measured speed [m/s]; None at constant speed.
    source : dict or None
        How a vehicle log was read (:func:`roadss.io.logs.read_log`'s report): channels, units,
        rates, resampling.
    identified : dict or None
        What was identified from the drive
        (:meth:`roadss.identify.results.Identification.summary`).
    model_check : dict or None
        The Kalman methods' test of their innovations against the model
        (:meth:`roadss.filter.model_check.ModelCheck.to_dict`): ``passed``, and ``findings``
        naming each channel and band that the model does not explain.
    lifted : ndarray of bool, shape (n_roads, n_time), or None
        The Kalman methods on the full model: where the wheel of each road was off the road
        (:func:`roadss.filter.lift_off.detect_lift_off`); the road there is not known.
    lift_off : dict or None
        Per road, ``{"fraction", "seconds"}``: the share of the samples and the seconds its
        wheel was off the road.
    speed_scale : dict or None
        The Kalman methods with the preview: the speed's scale by the wheelbase delay
        (:meth:`roadss.filter.wheelbase_scale.WheelbaseScale.to_dict`); when ``applied``, the
        speed, the distance and every IRI are the corrected speed's.
    channel_delays : dict or None
        The Kalman methods on the full model, with the car described: each channel's delay
        against the reference (:meth:`roadss.filter.channel_delays.ChannelDelays.to_dict`);
        when ``applied``, the channels were shifted back before the estimate.
    iri_correction : IRICorrection or None
        The Kalman methods: what their noise adds to and their gain takes from the IRI of
        ``roads`` (:class:`~roadss.filter.iri_correction.IRICorrection`): every IRI above is
        ``correct(profile IRI, road, speed)``, sqrt((IRI_profile^2 - IRI_noise^2) / gain),
        each segment's at its own mean speed over distance.
    profile_iri : dict or None
        With ``iri_correction``: the IRI [m/km] of each estimated profile itself, as
        ``roadss iri`` reads ``profile.csv``.
    sensor_gains : dict or None
        The vehicle file's known gains that the channels were divided by first.
    linearisation : dict or None
        The Kalman methods on a car with damper friction or tables: per damper key, the rms
        deflection rate [m/s] read from the drive (``rate_rms``) and the equivalent damping
        [N s/m] the linear car took there (``damping``).
    """

    time: np.ndarray
    distance: np.ndarray
    roads: np.ndarray
    road_names: tuple
    method: str
    model: str
    speed: float
    road_class: str
    gd_n0: float
    elapsed_s: float
    iri: dict
    iri_segments: dict
    offsets: dict
    track_pairs: dict
    class_segments: dict
    mass_factor: float = None
    speed_range: tuple = None
    source: dict = None
    identified: dict = None
    model_check: dict = None
    lifted: np.ndarray = None
    lift_off: dict = None
    speed_scale: dict = None
    channel_delays: dict = None
    iri_correction: object = None
    profile_iri: dict = None
    sensor_gains: dict = None
    linearisation: dict = None

    def summary(self) -> dict:
        """JSON-ready summary of the estimate.

        Returns
        -------
        dict
            ``method``, ``model``, ``roads`` (what each road is), ``road_offsets`` [m],
            ``start_time`` [s], ``speed`` (mean), ``speed_min``, ``speed_max``, ``road_class``
            and ``gd_n0`` (of the roads together), ``iri_per_road``, ``iri`` (the mean of
            ``iri_per_road``, m/km), ``iri_segments``, ``track_pairs`` (MRI and HRI),
            ``class_segments``, ``elapsed_s``, ``mass_factor``, ``n_samples``, ``duration_s``,
            ``distance_m``, ``source`` for a vehicle log, and ``identified`` (what was identified
            by the drive: :meth:`roadss.identify.results.Identification.summary`),
            ``model_check`` (the Kalman methods: whether the model explains the data), and
            ``lift_off`` (the Kalman methods on the full model: per road the fraction and
            seconds its wheel was off the road; each segment of ``iri_segments`` then carries
            its ``lift_off`` fraction), ``speed_scale`` (the speed's scale by the wheelbase
            delay, and whether it was applied), ``channel_delays`` (each channel's delay
            against the reference, and whether the channels were shifted), ``iri_correction``
            (the Kalman methods: per road the noise's IRI, the gain and the estimated
            profile's own IRI, from which every IRI here is the road's), ``sensor_gains`` (the
            vehicle file's known gains that the channels were divided by), ``linearisation``
            (per damper with friction or a table, the drive's rms rate and the damping taken).
        """
        lo, hi = self.speed_range or (self.speed, self.speed)
        return {
            "method": self.method,
            "model": self.model,
            "roads": {name: ROAD_MEANING[name] for name in self.road_names},
            "road_offsets": self.offsets,
            "start_time": float(self.time[0]),
            "speed": self.speed,
            "speed_min": lo,
            "speed_max": hi,
            "road_class": self.road_class,
            "gd_n0": self.gd_n0,
            "iri_per_road": self.iri,
            "iri": float(np.mean(list(self.iri.values()))),
            "iri_segments": self.iri_segments,
            "elapsed_s": self.elapsed_s,
            "track_pairs": self.track_pairs,
            "class_segments": self.class_segments,
            "mass_factor": self.mass_factor,
            "n_samples": int(self.time.size),
            "duration_s": float(self.time[-1] - self.time[0]),
            "distance_m": float(self.distance[-1] - self.distance[0]),
            **({} if self.source is None else {"source": self.source}),
            **({} if self.identified is None else {"identified": self.identified}),
            **({} if self.model_check is None else {"model_check": self.model_check}),
            **({} if self.lift_off is None else {"lift_off": self.lift_off}),
            **({} if self.speed_scale is None else {"speed_scale": self.speed_scale}),
            **({} if self.channel_delays is None else {"channel_delays": self.channel_delays}),
            **({} if self.iri_correction is None else {"iri_correction": self._correction()}),
            **({} if not self.sensor_gains else {"sensor_gains": self.sensor_gains}),
            **({} if self.linearisation is None else {"linearisation": self.linearisation}),
        }

    def _correction(self) -> dict:
        """Per road the noise's IRI and the gain at the mean speed over distance, and the IRI of
        the estimated profile itself."""
        v = _distance_speed(np.diff(self.distance) / np.diff(self.time))
        fix = self.iri_correction
        return {
            name: {
                "noise_iri": float(fix.noise_iri(name, v)),
                "gain": float(fix.gain(name, v)),
                "profile_iri": float(value),
            }
            for name, value in self.profile_iri.items()
        }

    def on_distance_grid(self):
        """The roads on a uniform grid of ``distance``, as the class and IRI see them.

        The step is the mean speed / the sample rate.

        Returns
        -------
        distance : ndarray, shape (n_grid,)
            Distance travelled since the first sample [m] (road ``r`` lies at
            ``distance + offsets[r]``).
        roads : ndarray, shape (n_roads, n_grid)
            Elevations [m].
        """
        return to_uniform_distance(self.distance - self.distance[0], self.roads)

    def _positions(self, distance):
        return {f"position_{name}": distance + self.offsets[name] for name in self.road_names}

    def write(self, out, format: str = "csv") -> tuple:
        """Write the estimate's files into folder ``out``.

        ``profile.csv`` (time, distance, the roads, then ``position_<road>``: where each road
        lies [m]; when a wheel was off the road, ``lift_off_<road>`` too: 1 where that road's
        wheel was off the road, and the road there is empty, NaN: not known),
        ``profile_distance.csv`` (the same on a uniform grid of distance, see
        :meth:`on_distance_grid`) and ``summary.json``.

        All are written to temporary names first and renamed only when all are complete. The
        tables are written on a second thread while this one draws the report (their writer,
        :func:`roadss.core.files.write_columns`, runs without the GIL).

        Parameters
        ----------
        out : str or Path
            Output folder (created if missing).
        format : {"csv", "parquet"}
            Format of the two profile tables: CSV (9 significant digits) or Parquet (float64,
            as computed; ``profile.parquet``, ``profile_distance.parquet``).

        Returns
        -------
        tuple of Path
            ``profile.csv``, ``profile_distance.csv``, ``summary.json``, ``profile.erd`` (the
            roads of ``profile_distance.csv`` as an ERD file) and ``report.png``
            (:func:`roadss.workflows.plotting.report_figure`).
        """
        check_choice("format", format, ("csv", "parquet"))

        out = Path(out)
        if out.exists() and not out.is_dir():
            raise ValueError(
                f"out {str(out)!r} is a file; expected a folder for the estimate's files"
            )
        roads = dict(zip(self.road_names, self.roads))
        flags = {}
        if self.lifted is not None and self.lifted.any():  # the road there is not known
            roads = {n: np.where(f, np.nan, r) for (n, r), f in zip(roads.items(), self.lifted)}
            flags = {f"lift_off_{n}": f.astype(float) for n, f in zip(self.road_names, self.lifted)}
        frame = {
            "time": self.time,
            "distance": self.distance,
            **roads,
            **self._positions(self.distance),
            **flags,
        }
        grid, on_grid = self.on_distance_grid()  # once, for the tables, the ERD and the report
        spatial = {
            "distance": grid,
            **dict(zip(self.road_names, on_grid)),
            **self._positions(grid),
        }
        # heavy: matplotlib loads only when the report is drawn
        from roadss.workflows.plotting import _save_report  # heavy: matplotlib

        table = f".{format}"
        names = (
            "profile" + table,
            "profile_distance" + table,
            "summary.json",
            "profile.erd",
            "report.png",
        )
        paths = tuple(out / n for n in names)

        def tables(tmp_profile, tmp_spatial, tmp_erd):
            for tmp, columns in ((tmp_profile, frame), (tmp_spatial, spatial)):
                if format == "csv":
                    write_columns(tmp, columns)
                else:
                    import pyarrow as pa  # heavy: only for Parquet output
                    import pyarrow.parquet as pq  # heavy: only for Parquet output

                    pq.write_table(pa.table(columns), tmp)
            write_erd(
                tmp_erd,
                float(grid[1] - grid[0]),
                dict(zip(self.road_names, on_grid)),
                title=f"roadss estimate: {self.method} on the {self.model} model",
                # each road's first sample: where the rear axle started, plus the road's offset
                x0={n: float(grid[0]) + self.offsets[n] for n in self.road_names},
            )

        with (
            atomic_path(paths[0]) as tmp_profile,
            atomic_path(paths[1]) as tmp_spatial,
            atomic_path(paths[2]) as tmp_summary,
            atomic_path(paths[3]) as tmp_erd,
            atomic_path(paths[4]) as tmp_report,
            # The tables are formatted by compiled loops without the GIL (and Parquet by
            # pyarrow's): a second thread writes them while this one draws the report.
            ThreadPoolExecutor(max_workers=1) as pool,
        ):
            written = pool.submit(tables, tmp_profile, tmp_spatial, tmp_erd)
            try:
                tmp_summary.write_text(
                    json.dumps(self.summary(), indent=2) + "\n", encoding="utf-8"
                )
                _save_report(self, tmp_report, (grid, on_grid), dpi=110)
            finally:
                written.result()  # the tables' error first, if both fail
        return paths


@dataclass(frozen=True)
class RoadFit:
    """A road estimator fitted on checked data (:func:`fit_road`).

    Attributes
    ----------
    estimator : object
        The fitted estimator (:func:`~roadss.estimate.factory.make_estimator`).
    sensors : SensorData
        The data as fitted (the user's flips applied).
    observations : Observations
        The model's observation set of them.
    speed : float or ndarray, shape (n_time,)
        Speed [m/s], scaled by the wheelbase delay's reading where that was applied.
    distance : ndarray, shape (n_time,)
        Distance [m] travelled from the first sample, at ``speed``.
    roads : ndarray, shape (n_roads, n_time)
        The estimated roads [m], each less its mean, a vehicle file's tyre footprint undone.
    road_names : tuple of str
        Their names (``road_fl``, ...).
    model, method : str
        The model and method fitted.
    params : dataclass or None
        The car's parameters (a vehicle file's, linearised), None for the paper's.
    elapsed : float
        Seconds of the fit alone.
    model_check : ModelCheck or None
        The Kalman methods' test of the innovations (:mod:`roadss.filter.model_check`).
    channel_delays, speed_scale : object or None
        What the full car's Kalman methods read of the channels' delays and the speed's scale.
    sensor_gains : dict
        The vehicle file's known gains of the data's channels, which they were divided by
        (``{}`` without).
    """

    estimator: object
    sensors: SensorData
    observations: object
    speed: object
    distance: np.ndarray
    roads: np.ndarray
    road_names: tuple
    model: str
    method: str
    params: object
    elapsed: float
    model_check: object
    channel_delays: object
    speed_scale: object
    sensor_gains: dict


def fit_road(
    sensors: SensorData,
    speed=None,
    model: str = "full",
    method: str = "rts",
    identify=None,
    random_state: int = 0,
    flip=(),
    check_signs: bool = True,
    params=None,
    vehicle=None,
    correct_speed="auto",
    correct_delays="auto",
) -> RoadFit:
    """The data checked and the road estimator fitted: :func:`estimate_road` without summaries.

    The road's class, IRI and lift-off summaries are left out (a network survey takes them per
    segment of its own); the checks and warnings are :func:`estimate_road`'s.

    Parameters
    ----------
    sensors : SensorData
        Full-car sensor channels (e.g. from :func:`roadss.io.sensors.read_sensor_csv`).
    speed : float, optional
        Constant speed [m/s]; default the measured ``sensors.speed`` (per sample), which a given
        value overrides.
    model : {"quarter", "pitch", "roll", "full"}
        Model whose road inputs are estimated (the paper's observation set for it).
    method : {"ica", "kalman", "rts"}
        :class:`~roadss.estimate.road_ica.RoadICA` (defaults), Kalman filter, or RTS smoother.
    identify : {"none", "payload", "all"} or sequence of str, optional
        Kalman methods: what to identify from the drive first
        (:func:`roadss.identify.identification.identify_vehicle`); default ``"payload"`` for them
        and ``"none"`` for ICA.
    random_state : int
        ICA seed.
    flip : sequence of str
        Channels to negate first (e.g. ``("defl_fl", "defl_fr", "defl_rl", "defl_rr")`` for
        compression-positive deflection sensors). The signs are checked again after the flips:
        a flip that leaves a channel of the wrong sign, or that the data do not support, is
        refused.
    check_signs : bool
        Refuse data in which a channel's sign is the opposite of the convention, and flips the
        data do not support. When ``identify`` frees the body accelerometer's position
        (``body_acc_x``, ``body_acc_y``), the checks by the model leave ``body_acc`` out: the
        model does not know where it sits yet.
    params : dataclass, optional
        The car's parameters for ``model``; default the paper's.
    vehicle : Vehicle, optional
        The car of a vehicle file (:func:`roadss.vehicle.files.read_vehicle`), instead of
        ``params``: the Kalman methods use its nonlinear springs and dampers; each channel is
        first divided by its known gain (the file's ``[gains]``).
    correct_speed : {"auto", True, False}
        Kalman methods: correct the speed by its scale from the wheelbase delay
        (:mod:`roadss.filter.wheelbase_scale`) when it is significant; ``"auto"``: when the car
        is described (``params`` or ``vehicle``). A correction is a warning, and the
        summary's ``speed_scale`` says what was read.
    correct_delays : {"auto", True, False}
        Kalman methods on the full model: estimate each channel's delay against ``body_acc``
        and shift the channels out of step back first
        (:mod:`roadss.filter.channel_delays`); ``"auto"``: when the car is described. A
        shift is a warning, and the summary's ``channel_delays`` says what was read.

    Returns
    -------
    RoadFit
        The fitted estimator and its roads.
    """
    estimator = make_estimator(
        method,
        model,
        identify=("none" if method == "ica" else "payload") if identify is None else identify,
        random_state=random_state,
        params=params,
        vehicle=vehicle,
        correct_speed=correct_speed,
        correct_delays=correct_delays,
    )
    if vehicle is not None:
        params = vehicle.params()
    if speed is None:
        if sensors.speed is None:
            raise ValueError(
                "speed is needed: give a constant speed or sensors with a measured speed"
            )
        speed, speed_name = sensors.speed, "the speed column"
    else:
        speed, speed_name = check_positive("speed", speed), "speed"
    gains = {}
    if vehicle is not None:  # the channels as right sensors read them
        gains = {n: g for n, g in vehicle.gains.items() if n in sensors.names}
        sensors = sensor_checks.undo_gains(sensors, gains)
    if flip:
        sensors = sensor_checks.flip_channels(sensors, tuple(flip))
    placed = {} if vehicle is None else vehicle.sensors
    checked = sensors
    if frees_position(identify) and any(c.startswith("defl_") for c in sensors.names):
        # body_acc is not where the model places it until identified: the checks by the model
        # read the other channels
        checked = _without(sensors, "body_acc")
    _check_data(checked, speed, speed_name, params, placed, tuple(flip), check_signs)
    obs = observation_set(sensors, model)
    t0 = time.perf_counter()
    estimator.fit(obs, speed=speed)
    elapsed = time.perf_counter() - t0
    check = getattr(estimator, "model_check_", None)
    scale = getattr(estimator, "speed_scale_", None)
    if scale is not None and not scale.applied and scale.significant:
        # first: a wrong speed is what the warnings after it may follow from
        _warn_speed_left(scale, estimator, speed_name, speed)
    if getattr(estimator, "model_form_", None) is not None:
        warnings.warn(_model_form_message(estimator), DataWarning, 3)
    misfit = check is not None and not check.passed
    if misfit:
        warnings.warn(_misfit_message(check, estimator), DataWarning, 3)
    # the delays and the speed's scale are read through the car: one that does not explain the
    # data bends them to absorb what it leaves out (undeclared friction reads as 1 ms and 0.7 %)
    doubt = "; read through a car that does not explain the data: uncertain" if misfit else ""
    delays = getattr(estimator, "channel_delays_", None)
    rubs = vehicle is not None and any(
        vehicle.values.get(k, 0.0) > 0 for k in friction_keys(vehicle.model)
    )
    _warn_delays(delays, doubt, rubs)
    if scale is not None and scale.applied:  # the roads are at the corrected speed already
        speed = speed * scale.scale
        warnings.warn(
            f"{scale.describe()}: the speed is scaled by {scale.scale:.4f}{doubt}", DataWarning, 3
        )
    roads = estimator.road_ - estimator.road_.mean(axis=1, keepdims=True)
    if vehicle is not None:  # the road itself, not the road the tyres felt
        roads = roads_without_footprint(roads, sensors.fs, speed, vehicle)
    names = tuple(estimator.road_names_)
    if np.ndim(speed) == 0:
        distance = speed * (obs.time - obs.time[0])
    else:
        distance = distance_from_speed(speed, sensors.fs)
    return RoadFit(
        estimator,
        sensors,
        obs,
        speed,
        distance,
        roads,
        names,
        model,
        method,
        params,
        elapsed,
        check,
        delays,
        scale,
        gains,
    )


def estimate_road(
    sensors: SensorData,
    speed=None,
    model: str = "full",
    method: str = "rts",
    identify=None,
    random_state: int = 0,
    segment_length: float = 100.0,
    flip=(),
    check_signs: bool = True,
    params=None,
    vehicle=None,
    correct_speed="auto",
    correct_delays="auto",
) -> RoadEstimate:
    """Estimate the road under a vehicle from its sensor data.

    The data are checked first, and each finding is an error that names the channel or the
    argument: magnitudes that betray a unit mistake
    (:func:`~roadss.estimate.sensor_checks.check_units`), deflection columns that the wheelbase
    delay places at other corners (:func:`~roadss.estimate.wheelbase_checks.check_layout`), a speed
    that the delay contradicts (:func:`~roadss.estimate.wheelbase_checks.check_speed`), a channel in
    another unit, such as an accelerometer in g
    (:func:`~roadss.estimate.sensor_checks.check_unit_scale`), and channels whose sign is the
    opposite of the convention, after ``flip``
    (:func:`~roadss.estimate.sensor_checks.check_signs`).

    Parameters
    ----------
    sensors : SensorData
        Full-car sensor channels (e.g. from :func:`roadss.io.sensors.read_sensor_csv`).
    speed : float, optional
        Constant speed [m/s]; default the measured ``sensors.speed`` (per sample), which a given
        value overrides.
    model : {"quarter", "pitch", "roll", "full"}
        Model whose road inputs are estimated (the paper's observation set for it).
    method : {"ica", "kalman", "rts"}
        :class:`~roadss.estimate.road_ica.RoadICA` (defaults), Kalman filter, or RTS smoother.
    identify : {"none", "payload", "all"} or sequence of str, optional
        Kalman methods: what to identify from the drive first
        (:func:`roadss.identify.identification.identify_vehicle`); default ``"payload"`` for them
        and ``"none"`` for ICA.
    random_state : int
        ICA seed.
    segment_length : float
        Segment length [m] of the per-segment IRI.
    flip : sequence of str
        Channels to negate first (e.g. ``("defl_fl", "defl_fr", "defl_rl", "defl_rr")`` for
        compression-positive deflection sensors). The signs are checked again after the flips:
        a flip that leaves a channel of the wrong sign, or that the data do not support, is
        refused.
    check_signs : bool
        Refuse data in which a channel's sign is the opposite of the convention, and flips the
        data do not support. When ``identify`` frees the body accelerometer's position
        (``body_acc_x``, ``body_acc_y``), the checks by the model leave ``body_acc`` out: the
        model does not know where it sits yet.
    params : dataclass, optional
        The car's parameters for ``model``; default the paper's.
    vehicle : Vehicle, optional
        The car of a vehicle file (:func:`roadss.vehicle.files.read_vehicle`), instead of
        ``params``: the Kalman methods use its nonlinear springs and dampers; each channel is
        first divided by its known gain (the file's ``[gains]``).
    correct_speed : {"auto", True, False}
        Kalman methods: correct the speed by its scale from the wheelbase delay
        (:mod:`roadss.filter.wheelbase_scale`) when it is significant; ``"auto"``: when the car
        is described (``params`` or ``vehicle``). A correction is a warning, and the
        summary's ``speed_scale`` says what was read.
    correct_delays : {"auto", True, False}
        Kalman methods on the full model: estimate each channel's delay against ``body_acc``
        and shift the channels out of step back first
        (:mod:`roadss.filter.channel_delays`); ``"auto"``: when the car is described. A
        shift is a warning, and the summary's ``channel_delays`` says what was read.

    Returns
    -------
    RoadEstimate
        The roads, their class and IRI; :meth:`RoadEstimate.write` writes the files.

    Examples
    --------
    >>> from roadss.simulation.scenario import DriveSettings, drive
    >>> sensors, _ = drive("C", 1, DriveSettings(duration=30.0), snr_db=20.0)
    >>> estimate = estimate_road(sensors, speed=15.0)
    >>> estimate.road_names, estimate.road_class
    (('road_fl', 'road_fr', 'road_rl', 'road_rr'), 'C')
    """
    check_positive("segment_length", segment_length)
    fit = fit_road(
        sensors,
        speed,
        model,
        method,
        identify,
        random_state,
        flip,
        check_signs,
        params,
        vehicle,
        correct_speed,
        correct_delays,
    )
    if method in METHOD_IRI:
        warnings.warn(METHOD_IRI[method], DataWarning, 2)
    estimator, sensors, obs, speed, roads = (
        fit.estimator,
        fit.sensors,
        fit.observations,
        fit.speed,
        fit.roads,
    )
    params, check, delays, scale, distance = (
        fit.params,
        fit.model_check,
        fit.channel_delays,
        fit.speed_scale,
        fit.distance,
    )
    dx, on_grid = along_distance(roads, sensors.fs, speed)
    names = fit.road_names
    speed_range = None if np.ndim(speed) == 0 else (float(speed.min()), float(speed.max()))
    correction = getattr(estimator, "iri_correction_", None)
    speeds = np.broadcast_to(speed, obs.time.shape)
    road_iri = functools.partial(_road_iri, correction, distance, speeds)
    level = functools.partial(_road_level, correction, distance, speeds)
    classes = _road_classes(on_grid, dx, names, correction, level)
    roughness = {name: iri(r, dx, segment_length) for name, r in zip(names, on_grid)}
    profile_iri = {name: r.iri for name, r in roughness.items()}
    roughness = {name: road_iri(r, name) for name, r in roughness.items()}
    pairs = {}
    for axle, (left, right) in TRACK_PAIRS.get(model, {}).items():
        # track_pair_iri(left, right) with the two tracks' IRI already computed above (the
        # same call on the same rows): only the mean track's is new
        mean_track = 0.5 * (on_grid[names.index(left)] + on_grid[names.index(right)])
        mean_iri = road_iri(iri(mean_track, dx, segment_length), {left: 0.5, right: 0.5})
        pair = TrackPairIRI(roughness[left], roughness[right], mean_iri)
        pairs[axle] = {"left": left, "right": right, **pair.to_dict()}
    class_segments = {
        name: _segment_classes(r, dx, roughness[name].segments, functools.partial(level, road=name))
        for name, r in zip(names, on_grid)
    }
    lifted = _lift_off(estimator, model, sensors.fs, distance, roughness, scale is None)
    return RoadEstimate(
        obs.time,
        distance,
        roads,
        names,
        method,
        model,
        float(np.mean(speed)),
        classes.road_class,
        classes.gd_n0,
        fit.elapsed,
        {k: r.iri for k, r in roughness.items()},
        {k: r.segments for k, r in roughness.items()},
        road_offsets(model, getattr(params, "wheelbase", FullCarParams().wheelbase)),
        pairs,
        class_segments,
        getattr(estimator, "mass_factor_", None),
        speed_range,
        identified=_identified(estimator),
        model_check=None if check is None else check.to_dict(),
        lifted=None if lifted is None else lifted.lifted,
        lift_off=None if lifted is None else _lift_off_summary(lifted, sensors.fs),
        speed_scale=None if scale is None else scale.to_dict(),
        channel_delays=None if delays is None else delays.to_dict(),
        iri_correction=correction,
        profile_iri=None if correction is None else profile_iri,
        sensor_gains=fit.sensor_gains,
        linearisation=_linearisation(estimator),
    )


def _linearisation(estimator):
    """Per rate-dependent damper, the drive's rms rate and the equivalent damping taken there
    (None for a car without friction or damper tables, or an estimator that reads none)."""
    rates = getattr(estimator, "rate_rms_", None)
    car = getattr(estimator, "vehicle_", None)
    if not rates or car is None:
        return None
    linearised = car.linearised_at(rates).params()
    out = {}
    for damper in car.rate_dependent_dampers:
        key = friction_key(damper)
        if key in rates:
            out[damper] = {
                "rate_rms": float(rates[key]),
                "damping": float(getattr(linearised, damper)),
            }
    return out or None


def _distance_speed(speed) -> float:
    """The mean speed [m/s] over distance (each sample weighted by the metres it covers)."""
    speed = np.asarray(speed, dtype=float)
    return float(np.sum(speed**2) / np.sum(speed)) if np.sum(speed) > 0 else 0.0


def _road_iri(correction, distance, speed, result, road):
    """The road's IRI from the estimate's ``result`` (:class:`~roadss.road.roughness.IRIResult`
    of ``road``, a name or ``{name: weight}``), each segment corrected at its own mean speed over
    distance, the whole at the drive's; ``result`` itself without a ``correction``."""
    if correction is None:
        return result
    segments = []
    for seg in result.segments:
        inside = (distance >= seg["start"]) & (distance < seg["end"])
        v = _distance_speed(speed[inside] if inside.any() else speed)
        segments.append({**seg, "iri": float(correction.correct(seg["iri"], road, v))})
    whole = float(correction.correct(result.iri, road, _distance_speed(speed)))
    return IRIResult(whole, segments)


def _road_level(correction, distance, speed, fit, road, segment=None) -> float:
    """The road's Gd(n0) [m^3] from the class ``fit`` of its estimate (a segment's at its mean
    speed over distance, the whole at the drive's): corrected where the estimate's class band
    is not the road's (the causal filter's,
    :meth:`~roadss.filter.iri_correction.IRICorrection.correct_level`), else the fit's."""
    if correction is None or correction.level_n is None:
        return fit.gd_n0
    if segment is not None:
        inside = (distance >= segment["start"]) & (distance < segment["end"])
        speed = speed[inside] if inside.any() else speed
    return correction.correct_level(fit.gd_n0, road, _distance_speed(speed), fit.band)


def _road_classes(on_grid, dx, names, correction, level):
    """One class for the estimated roads (:func:`~roadss.road.iso8608.classify_roads`); with a
    ``correction`` of the level (the causal filter's), each road's level taken by
    ``level(fit, road)`` (:func:`_road_level`) before their geometric mean."""
    joint = classify_roads(on_grid, dx)
    if correction is None or correction.level_n is None:
        return joint
    levels = [level(classify_roads(r[None], dx), name) for r, name in zip(on_grid, names)]
    gd = float(np.exp(np.mean(np.log(np.maximum(levels, np.finfo(float).tiny)))))
    return replace(joint, road_class=class_from_gd(gd), gd_n0=gd)


def _without(sensors, name):
    """The sensors without channel ``name``."""
    keep = [i for i, n in enumerate(sensors.names) if n != name]
    names = tuple(sensors.names[i] for i in keep)
    return SensorData(sensors.time, sensors.signals[keep], names, sensors.speed)


def _warn_delays(delays, doubt="", rubs=False) -> None:
    """A warning of the channels' delays the estimate read (:mod:`roadss.filter.channel_delays`):
    shifted back, or read but left as they came, where the car found explains the channels
    better unshifted (the friction search keeps them only then); nothing when none is
    significant. ``doubt``: appended when the car does not explain the data; ``rubs``: the car
    has damper friction, whose lock reads as delays of its own."""
    if delays is None or not delays.significant:
        return
    if delays.applied:
        told = f"shifted back before the estimate{doubt}"
        if rubs:
            told += (
                " (a damper's lock reads as up to about 1 ms of delay: with a logger known to "
                "be in step, --delay-correction off)"
            )
    else:
        told = (
            "not shifted back: the car found explains them better as they came (damper "
            "friction that its linear model leaves out reads as delays too)"
        )
    warnings.warn(f"channels out of step: {delays.describe()}; {told}", DataWarning, 4)


def _warn_speed_left(scale, estimator, speed_name, speed) -> None:
    """A warning of a significant speed scale left uncorrected: always for a described car (the
    correction was switched off); for the paper's car standing in, where no passenger car's
    wheelbase explains the lag at the speed given
    (:meth:`~roadss.filter.wheelbase_scale.WheelbaseScale.implausible`), with the speed it
    implies when the speed given is one number."""
    wheelbase = estimator.vehicle_.params().wheelbase
    if estimator._described:
        warnings.warn(f"{scale.describe()}: not corrected (the correction is off)", DataWarning, 4)
        return
    implied = scale.implausible(wheelbase)
    if implied is None:
        return
    low, high = CAR_WHEELBASES
    noun = "the speed" if speed_name == "speed" else speed_name
    likely = f"x{scale.scale:.3f}"
    if np.ndim(speed) == 0:
        likely += f": {scale.scale * speed:.3g} m/s, not {speed:.3g}"
    warnings.warn(
        f"{scale.describe()} with the paper's car standing in (wheelbase {wheelbase:.3g} m): at "
        f"{noun} as given the car's wheelbase would be {implied:.3g} m, outside a car's "
        f"{low:g}-{high:g} m, so {noun} is likely off, by {likely}; check it "
        "(--speed), or give the car's file (--vehicle) to have it corrected",
        DataWarning,
        4,
    )


def _lift_off(estimator, model, fs, distance, roughness, unchecked=False):
    """The Kalman methods' lift-off on the full model (None otherwise: a reduced model's wheel
    rides a mean of tracks); each IRI segment gets its ``lift_off`` fraction, and a wheel off the
    road is a warning naming it (and, where the speed's scale was not read, ``unchecked``, that
    the speed went unchecked: a drive whose wheels are off the road too long is not read)."""
    states = getattr(estimator, "states_", None)
    if states is None or model != "full":
        return None
    found = detect_lift_off(build_model(model, estimator.vehicle_.params()), states, fs)
    for i, name in enumerate(found.road_names):
        segments = roughness[name].segments
        fractions = found.segment_fractions(distance, segments)[i]
        for seg, fraction in zip(segments, fractions):
            seg["lift_off"] = float(fraction)
    lifted = {n: f for n, f in found.fractions().items() if f > 0}
    if lifted:
        warnings.warn(
            "wheels off the road (the tyre force the estimate needs falls to zero, within "
            "its margin): "
            + ", ".join(f"{n} {100 * f:.2g} % of the drive" for n, f in lifted.items())
            + "; the road under them is not known: NaN in profile.csv, and the segments "
            "carry their lift_off fraction"
            + (
                "; nor is the speed checked by the wheelbase delay (the lag is not read on "
                "invented roads)"
                if unchecked
                else ""
            ),
            DataWarning,
            3,
        )
    return found


def _lift_off_summary(found, fs) -> dict:
    """Per road, the fraction and seconds its wheel was off the road."""
    return {
        name: {"fraction": float(f.mean()), "seconds": round(float(f.sum() / fs), 6)}
        for name, f in zip(found.road_names, found.lifted)
    }


def _check_data(sensors, speed, speed_name, params, placed, flip, signs) -> None:
    """The checks before the fit, cheapest and most basic first.

    Magnitudes (and a given speed over 90 m/s), then the wheelbase delay between the front and
    rear deflections (which columns ride which track, and the speed it measures), then units by
    the model (an accelerometer in g), then signs by the model, with the user's flips checked
    again. Each finding is a ``ValueError`` naming the channel or argument; a speed that the
    delay contradicts on a drive where the delay is weak is a warning. ``placed``: where the
    body accelerometers sit (the vehicle file's ``[sensors]``).
    """
    sensor_checks.check_units(sensors, speed=speed if speed_name == "speed" else None)
    delay = wheelbase_checks.wheelbase_delay(sensors, params)
    wheelbase_checks.check_layout(sensors, params, delay=delay)
    wheelbase_checks.check_speed(sensors, speed, params, delay=delay, name=speed_name)
    full = params if isinstance(params, FullCarParams) else None
    units = sensor_checks.check_unit_scale(sensors, speed, params=full, accelerometers=placed)
    if units.findings:
        raise ValueError(units.message())
    if signs:
        check = sensor_checks.check_signs(sensors, speed, params=full, accelerometers=placed)
        message = check.message(given=flip)
        if message and "body_acc" in sensors.names and "body_acc" not in placed:
            # an accelerometer far from the centre of gravity, undeclared, reads like a flip
            message += (
                "; or body_acc is not at the centre of gravity: declare where it sits "
                "(--accelerometer X,Y, or [sensors] in the vehicle file) or identify it "
                "(--identify payload,body_acc_x,body_acc_y)"
            )
        if message:
            raise ValueError(message)


def _misfit_message(check, estimator) -> str:
    """One line: the model does not explain the data, where, and what to try."""
    found = getattr(estimator, "identification_", None)
    car = "the identified car" if found is not None else "the car"
    described = getattr(estimator, "vehicle", None) is not None
    friction = ",".join(friction_keys(getattr(estimator, "model", "full")))
    causal = described and not getattr(estimator, "smoother", True) and not estimator.vehicle.linear
    if causal:  # the causal filter on a nonlinear car: the passes alone, filtered
        hint = (
            "the causal filter (method kalman) takes the car's nonlinear springs, dampers and "
            "friction by its residual-force passes alone; the smoother (rts, the default) "
            "smooths through them"
        )
    elif getattr(estimator, "model_form_", None) is not None and described:  # form freed too
        hint = "check the vehicle file and the sensors (units, timing, gains)"
    elif getattr(estimator, "model_form_", None) is not None:
        hint = (
            "describe the car (--vehicle: only then are the channels' delays and the speed's "
            "scale read) or check the speed (--speed) and the sensors (units, timing, gains)"
        )
    elif getattr(estimator, "identify", "none") == "all":  # nothing left to free
        hint = "check the vehicle file and the sensors (units, positions, timing, gains)"
    elif described:
        hint = (
            "check the vehicle file (springs, dampers, friction, [sensors], [gains]) or "
            "identify more of the car (--identify all; damper friction: --identify "
            f"payload,{friction})"
        )
    else:
        hint = "describe the car (--vehicle) or identify more of it (--identify all)"
    return (
        f"{car} does not explain the data: {'; '.join(check.findings)}; the road, its class and "
        f"IRI are uncertain: {hint}"
    )


def _model_form_message(estimator) -> str:
    """One line: what ``identify="all"`` freed beyond the car, why, and what it found."""
    form = estimator.model_form_
    if not form["findings"]:  # the check passed, but a damper friction explained the data better
        force, deviance = form["probe"]["friction"], form["probe"]["deviance"]
        why = (
            "the car identified alone explained the data less well than with "
            f"{force:.0f} N of damper friction (deviance {form['deviance']:.3f} against "
            f"{deviance:.3f})"
        )
    else:
        why = f"the car identified alone did not explain the data ({form['findings'][0]})"
    if form["kept"] is None:
        freed = " and ".join(", ".join(step["freed"]) for step in form["tried"])
        return f"{why}; {freed} identified too explained it no better: the car alone is kept"
    found = estimator.identification_
    # the kept names that are parameters are the position's [m]; friction has its own summary
    read = [f"{p.name} {p.value:+.2f} m" for p in found.parameters if p.name in form["kept"]]
    if found.friction is not None:
        read += [f"{k} {v:.0f} N" for k, v in found.friction["values"].items()]
    still = "" if estimator.model_check_.passed else " (the model check still fails)"
    return f"{why}; identified with its form too: {', '.join(read)}{still}"


def _identified(estimator):
    """The estimator's identification as JSON-ready data, or None."""
    found = getattr(estimator, "identification_", None)
    search = getattr(estimator, "friction_search_", None)
    form = getattr(estimator, "model_form_", None)
    wheelbase = getattr(estimator, "wheelbase_read_", None)
    if found is not None:  # a friction searched around it is in its summary
        return {
            **found.summary(),
            **({} if form is None else {"model_form": form}),
            **({} if wheelbase is None else {"wheelbase_read": wheelbase}),
        }
    # the friction alone searched (roadss.estimate.friction_search), or nothing identified
    return None if search is None else {"friction": search.summary()}


def _segment_classes(road, dx, segments, level=None):
    """The ISO class of each IRI segment of a road on a uniform grid (None where too short),
    its level taken by ``level(fit, segment=segment)`` (:func:`_road_level`; None: the fit's).

    Segments of equal length are classified together (:func:`~roadss.road.iso8608._classify_each`:
    one transform, one band fit, each segment's class and Gd(n0) as
    :func:`~roadss.road.iso8608.classify_road` gives them alone); a group in which one segment
    cannot be classified is done one by one, so that only that segment gets None.
    """
    parts = []
    for seg in segments:
        part = road[int(round(seg["start"] / dx)) : int(round(seg["end"] / dx)) + 1]
        parts.append(part - part.mean())
    values = [None] * len(parts)
    groups = {}
    for i, part in enumerate(parts):
        groups.setdefault(part.size, []).append(i)
    for group in groups.values():
        try:
            fits = _classify_each(np.stack([parts[i] for i in group]), dx, band=ESTIMATE_BAND)
        except ValueError:
            fits = []
            for i in group:
                try:
                    fits.append(classify_road(parts[i], dx, band=ESTIMATE_BAND))
                except ValueError:
                    fits.append(None)
        for i, fit in zip(group, fits):
            gd = None if fit is None or level is None else level(fit, segment=segments[i])
            if fit is None:
                values[i] = {"road_class": None, "gd_n0": None}
            elif gd is None or gd == fit.gd_n0:
                values[i] = {"road_class": fit.road_class, "gd_n0": fit.gd_n0}
            else:
                tiny = np.finfo(float).tiny
                values[i] = {"road_class": class_from_gd(max(gd, tiny)), "gd_n0": gd}
    return [
        {"start": seg["start"], "end": seg["end"], **value} for seg, value in zip(segments, values)
    ]
