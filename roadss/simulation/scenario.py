"""Simulated drives and their evaluation, shared by the reproduction, the comparison and studies.

A scenario is one full-car drive (ISO class, seed, speed, record, sensor SNR, payload of the
"real" car) and the estimators run on its sensors. This module holds the drive settings, the one
seed rule, :func:`drive` and the one evaluation loop :func:`evaluate` (observation set -> fit ->
centred road -> raw and banded metrics).

Seed rule: realisation ``k`` of class ``c`` in a run whose base seed is ``base`` has the scenario
seed ``base + 1000 * index(c) + k`` (:func:`scenario_seed`). A scenario seed is a
``numpy.random.SeedSequence``: its children 0 and 1 are the right and left tracks
(:func:`roadss.road.excitation.paper_excitation`), child 2 the sensor noise (:func:`noise_stream`).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from roadss.core.metrics import DEFAULT_BAND_M, compare, ef_level, ef_pointwise
from roadss.core.registry import ROAD_AMPLITUDES, ROAD_CLASSES
from roadss.core.validation import check_choice, check_positive
from roadss.io.sensors import SensorData, observation_set
from roadss.road import paper_excitation, reduced_inputs
from roadss.simulation.linear import simulate
from roadss.vehicle import FullCarParams, full_car, scale_sprung_mass

__all__ = ["DriveSettings", "scenario_seed", "noise_stream", "drive", "Evaluation", "evaluate"]


@dataclass(frozen=True)
class DriveSettings:
    """How a simulated drive is recorded.

    Attributes
    ----------
    duration : float
        Record length [s], after the settling time.
    settle : float
        Time simulated first and discarded [s], so the record starts in steady state.
    fs : float
        Sample rate [Hz].
    speed : float
        Speed [m/s].
    band_m : (float, float)
        Wavelength band [m] of the banded metrics.
    road_amplitudes : {"fixed", "random"}
        Harmonic amplitudes of the tracks (:func:`roadss.road.iso8608.generate_spectral`): the
        reproduction and the comparison keep the paper's fixed ones; studies draw random ones.
    """

    duration: float = 60.0
    settle: float = 5.0
    fs: float = 200.0
    speed: float = 15.0
    band_m: tuple = DEFAULT_BAND_M
    road_amplitudes: str = "fixed"

    def __post_init__(self):
        for name in ("duration", "fs", "speed"):
            check_positive(name, getattr(self, name))
        if not self.settle >= 0:
            raise ValueError(f"settle must be >= 0 s, got {self.settle!r}")
        check_choice("road_amplitudes", self.road_amplitudes, ROAD_AMPLITUDES)


def scenario_seed(base_seed: int, road_class: str, k: int) -> int:
    """The seed of realisation ``k`` of ``road_class`` in a run with base seed ``base_seed``.

    A different realisation per class: with a linear car and estimator, one seed for two classes
    would only scale the signals and give identical metrics.

    Parameters
    ----------
    base_seed : int
        The run's base seed.
    road_class : str
        ISO class letter.
    k : int
        Realisation index, 0 <= k < 1000.

    Returns
    -------
    int
        ``base_seed + 1000 * ROAD_CLASSES.index(road_class) + k``.

    Examples
    --------
    >>> scenario_seed(2024, "E", 1)
    6025
    """
    check_choice("road_class", road_class, ROAD_CLASSES)
    if not 0 <= k < 1000:
        raise ValueError(f"k must be a realisation index in 0..999, got {k!r}")
    return int(base_seed) + 1000 * ROAD_CLASSES.index(road_class) + int(k)


def noise_stream(seed: int) -> np.random.Generator:
    """The sensor-noise generator of a scenario seed (child 2 of its ``SeedSequence``).

    Parameters
    ----------
    seed : int
        Scenario seed.

    Returns
    -------
    numpy.random.Generator
        Independent of the two road tracks drawn from the same seed.
    """
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])


@lru_cache(maxsize=64)
def _clean_drive(road_class, seed, settings, mass_factor):
    exc = paper_excitation(
        road_class,
        speed=settings.speed,
        duration=settings.duration + settings.settle,
        fs=settings.fs,
        random_state=seed,
        amplitudes=settings.road_amplitudes,
    )
    car = full_car(scale_sprung_mass(FullCarParams(), mass_factor))
    res = simulate(car, exc.time, exc.inputs, method="fast")
    keep = exc.time >= settings.settle - 1e-9
    time_kept = res.time[keep] - res.time[keep][0]
    sensors = SensorData.from_simulation(res)
    signals, inputs = sensors.signals[:, keep], exc.inputs[:, keep]
    for array in (time_kept, signals, inputs):
        array.setflags(write=False)  # shared by every caller of the cache
    return SensorData(time_kept, signals, sensors.names), inputs


def drive(
    road_class: str,
    seed: int,
    settings: DriveSettings = DriveSettings(),
    mass_factor: float = 1.0,
    snr_db: float = None,
):
    """One full-car drive of the paper's scheme: sensors and wheel inputs after settling.

    The clean drive is cached (the same scenario is met by several estimators and studies);
    its arrays are read-only, so no caller can change what another one gets.

    Parameters
    ----------
    road_class : str
        ISO class letter.
    seed : int
        Scenario seed (:func:`scenario_seed`): it draws the two tracks and the sensor noise.
    settings : DriveSettings
        Record length, settling time, sample rate, speed.
    mass_factor : float
        Sprung mass and inertias of the "real" car times this factor.
    snr_db : float, optional
        Sensor noise on every channel [dB] (:func:`noise_stream` of ``seed``); none when omitted.

    Returns
    -------
    sensors : SensorData
        Full-car sensors, ``time`` from 0 after settling.
    inputs : ndarray, shape (4, n_time)
        Wheel inputs fl, fr, rl, rr [m] (read-only).

    Examples
    --------
    >>> sensors, inputs = drive("C", 1, DriveSettings(duration=5.0, settle=1.0))
    >>> sensors.names[:2], inputs.shape
    (('body_acc', 'defl_fl'), (4, 1001))
    """
    check_choice("road_class", road_class, ROAD_CLASSES)
    if not isinstance(settings, DriveSettings):
        raise TypeError(f"settings must be a DriveSettings, got {type(settings).__name__}")
    sensors, inputs = _clean_drive(
        road_class, int(seed), settings, float(check_positive("mass_factor", mass_factor))
    )
    if snr_db is not None:
        sensors = sensors.with_noise(snr_db, random_state=noise_stream(seed))
    return sensors, inputs


@dataclass(frozen=True)
class Evaluation:
    """An estimator run on one drive, and how well it did.

    Attributes
    ----------
    estimator : RoadICA or KalmanRoadEstimator
        The fitted estimator.
    time : ndarray, shape (n_time,)
        Time [s].
    truth, road : ndarray, shape (n_roads, n_time)
        True and estimated roads [m], both centred (elevation is known up to a constant).
    fit_s : float
        Fit time [s].
    converged : bool
        False when the fit warned that it did not converge (ICA).
    rows : list of dict
        One per road (``road`` its name), then, with several roads, one for their mean
        (``road = "mean"``): ``mac``, ``er``, ``ef``, ``mac_band``, ``er_band``, ``ef_band``,
        ``ef_pointwise``, ``ef_level``.
    """

    estimator: object
    time: np.ndarray
    truth: np.ndarray
    road: np.ndarray
    fit_s: float
    converged: bool
    rows: list

    def per_road(self) -> list:
        """The rows of the individual roads (without the mean road).

        Returns
        -------
        list of dict
            One row per estimated road.
        """
        return [r for r in self.rows if r["road"] != "mean"]


def _centred(x):
    return x - x.mean(axis=-1, keepdims=True)


def evaluate(estimator, sensors, inputs, settings: DriveSettings) -> Evaluation:
    """Fit ``estimator`` to a drive's sensors and score its roads against the true ones.

    The estimator gets the observation set of its model, the drive's speed and the true roads
    (used only by ``RoadICA(resolution="reference")``, the paper's evaluation); the true roads
    are the model's wheel inputs (means of the full car's,
    :func:`roadss.road.excitation.reduced_inputs`).

    Parameters
    ----------
    estimator : RoadICA or KalmanRoadEstimator
        Unfitted estimator (e.g. :func:`roadss.estimate.factory.make_estimator`).
    sensors : SensorData
        Full-car sensors of the drive.
    inputs : array_like, shape (4, n_time)
        The drive's wheel inputs fl, fr, rl, rr [m].
    settings : DriveSettings
        The drive's speed, sample rate and metric band.

    Returns
    -------
    Evaluation
        The fitted estimator, the centred roads and one metrics row per road.

    Examples
    --------
    >>> from roadss.estimate.factory import make_estimator
    >>> settings = DriveSettings(duration=20.0)
    >>> sensors, inputs = drive("C", 1, settings)
    >>> result = evaluate(make_estimator("rts", "quarter"), sensors, inputs, settings)
    >>> [r["road"] for r in result.rows], result.rows[0]["mac_band"] > 0.9
    (['road'], True)
    """
    obs = observation_set(sensors, estimator.model)
    truth = _centred(reduced_inputs(inputs, estimator.model))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        t0 = time.perf_counter()
        estimator.fit(obs, speed=settings.speed, reference=truth)
        fit_s = time.perf_counter() - t0
    converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
    road = _centred(estimator.road_)
    names = list(estimator.road_names_)
    pairs = (truth, road)
    if len(names) > 1:
        names.append("mean")
        pairs = (np.vstack([truth, truth.mean(axis=0)]), np.vstack([road, road.mean(axis=0)]))
    raw = compare(*pairs)
    band = compare(*pairs, fs=settings.fs, speed=settings.speed, band_m=settings.band_m)
    pointwise, level = ef_pointwise(*pairs), ef_level(*pairs)
    rows = [
        {
            "road": name,
            "mac": float(raw["mac"][j]),
            "er": float(raw["er"][j]),
            "ef": float(raw["ef"][j]),
            "mac_band": float(band["mac"][j]),
            "er_band": float(band["er"][j]),
            "ef_band": float(band["ef"][j]),
            "ef_pointwise": float(pointwise[j]),
            "ef_level": float(level[j]),
        }
        for j, name in enumerate(names)
    ]
    return Evaluation(estimator, obs.time, truth, road, fit_s, converged, rows)
