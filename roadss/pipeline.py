"""The measured-data workflow: from sensor data to an estimated road and its files.

The road under each wheel, its ISO class and its IRI per segment, written as CSV and JSON.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .files import atomic_path
from .registry import make_estimator
from .road.iso8608 import classify_roads
from .road.roughness import iri
from .sensors import SensorData, observation_set
from .validation import check_positive

__all__ = ["RoadEstimate", "estimate_road"]


@dataclass(frozen=True)
class RoadEstimate:
    """An estimated road.

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        Time [s].
    distance : ndarray, shape (n_time,)
        Distance travelled [m]: speed x time, or the integral of a measured speed.
    roads : ndarray, shape (n_roads, n_time)
        Estimated elevation(s) [m], zero mean.
    road_names : tuple of str
        ``road`` (quarter), ``road_front``/``road_rear`` (pitch), ``road_left``/``road_right``
        (roll) or ``road_fl`` ... ``road_rr`` (full).
    method, model : str
        How it was estimated.
    speed : float
        Speed [m/s], the mean when it varies.
    road_class : str
        ISO 8608 class fitted to the estimate (wavelengths 1-50 m).
    gd_n0 : float
        Fitted Gd(n0) [m^3].
    elapsed_s : float
        Estimation time [s].
    iri : dict
        IRI [m/km] of each estimated road (ASTM E1926 on a uniform grid in distance).
    iri_segments : dict
        Per road, the IRI of consecutive segments: a list of ``{"start", "end", "iri"}``
        (m from the start of the record, m, m/km).
    mass_factor : float or None
        Identified sprung-mass factor (Kalman methods with a payload search).
    speed_range : (float, float) or None
        Lowest and highest measured speed [m/s]; None at constant speed.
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
    mass_factor: float = None
    speed_range: tuple = None

    def summary(self) -> dict:
        """JSON-ready summary of the estimate.

        Returns
        -------
        dict
            ``method``, ``model``, ``speed`` (mean), ``speed_min``, ``speed_max``,
            ``road_class``, ``gd_n0``, ``iri`` (mean over the estimated roads, m/km),
            ``iri_per_road``, ``iri_segments``, ``elapsed_s``, ``mass_factor``, ``n_samples``,
            ``duration_s``, ``distance_m``.
        """
        lo, hi = self.speed_range or (self.speed, self.speed)
        return {
            "method": self.method,
            "model": self.model,
            "speed": self.speed,
            "speed_min": lo,
            "speed_max": hi,
            "road_class": self.road_class,
            "gd_n0": self.gd_n0,
            "iri": float(np.mean(list(self.iri.values()))),
            "iri_per_road": self.iri,
            "iri_segments": self.iri_segments,
            "elapsed_s": self.elapsed_s,
            "mass_factor": self.mass_factor,
            "n_samples": int(self.time.size),
            "duration_s": float(self.time[-1] - self.time[0]),
            "distance_m": float(self.distance[-1] - self.distance[0]),
        }

    def on_distance_grid(self):
        """The roads on a uniform distance grid, as the class and IRI see them.

        The step is the mean speed / the sample rate.

        Returns
        -------
        distance : ndarray, shape (n_grid,)
            Distance from the start of the record [m].
        roads : ndarray, shape (n_roads, n_grid)
            Elevations [m].
        """
        from .road.distance import to_uniform_distance

        return to_uniform_distance(self.distance - self.distance[0], self.roads)

    def write(self, out) -> tuple:
        """Write the estimate's three files into folder ``out``.

        ``profile.csv`` (time, distance, roads), ``profile_distance.csv`` (distance, roads on a
        uniform distance grid, see :meth:`on_distance_grid`) and ``summary.json``.

        All are written to temporary names first and renamed only when all are complete.

        Parameters
        ----------
        out : str or Path
            Output folder (created if missing).

        Returns
        -------
        (Path, Path, Path)
            ``profile.csv``, ``profile_distance.csv``, ``summary.json``.
        """
        import pandas as pd

        out = Path(out)
        frame = pd.DataFrame(
            {"time": self.time, "distance": self.distance, **dict(zip(self.road_names, self.roads))}
        )
        grid, on_grid = self.on_distance_grid()
        spatial = pd.DataFrame({"distance": grid, **dict(zip(self.road_names, on_grid))})
        paths = out / "profile.csv", out / "profile_distance.csv", out / "summary.json"
        with (
            atomic_path(paths[0]) as tmp_profile,
            atomic_path(paths[1]) as tmp_spatial,
            atomic_path(paths[2]) as tmp_summary,
        ):
            frame.to_csv(tmp_profile, index=False, float_format="%.9g")
            spatial.to_csv(tmp_spatial, index=False, float_format="%.9g")
            tmp_summary.write_text(json.dumps(self.summary(), indent=2) + "\n", encoding="utf-8")
        return paths


def estimate_road(
    sensors: SensorData,
    speed=None,
    model: str = "full",
    method: str = "rts",
    payload_search: bool = False,
    random_state: int = 0,
    segment_length: float = 100.0,
) -> RoadEstimate:
    """Estimate the road under a vehicle from its sensor data.

    Parameters
    ----------
    sensors : SensorData
        Full-car sensor channels (e.g. from :func:`roadss.sensors.read_sensor_csv`).
    speed : float, optional
        Constant speed [m/s]; default the measured ``sensors.speed`` (per sample), which a given
        value overrides.
    model : {"quarter", "pitch", "roll", "full"}
        Model whose road inputs are estimated (the paper's observation set for it).
    method : {"ica", "kalman", "rts"}
        :class:`~roadss.estimate.RoadICA` (defaults), Kalman filter, or RTS smoother.
    payload_search : bool
        Kalman methods: identify the sprung mass among
        :data:`~roadss.registry.PAYLOAD_FACTORS` by likelihood.
    random_state : int
        ICA seed.
    segment_length : float
        Segment length [m] of the per-segment IRI.

    Returns
    -------
    RoadEstimate
        The roads, their class and IRI; :meth:`RoadEstimate.write` writes the files.

    Examples
    --------
    >>> from roadss.scenario import DriveSettings, drive
    >>> sensors, _ = drive("C", 1, DriveSettings(duration=30.0), snr_db=20.0)
    >>> estimate = estimate_road(sensors, speed=15.0)
    >>> estimate.road_names, estimate.road_class
    (('road_fl', 'road_fr', 'road_rl', 'road_rr'), 'C')
    """
    from .road.distance import along_distance, distance_from_speed

    estimator = make_estimator(
        method, model, payload_search=payload_search, random_state=random_state
    )
    check_positive("segment_length", segment_length)
    if speed is None:
        if sensors.speed is None:
            raise ValueError(
                "speed is needed: give a constant speed or sensors with a measured speed"
            )
        speed = sensors.speed
    else:
        speed = check_positive("speed", speed)
    obs = observation_set(sensors, model)
    t0 = time.perf_counter()
    estimator.fit(obs, speed=speed)
    elapsed = time.perf_counter() - t0
    roads = estimator.road_ - estimator.road_.mean(axis=1, keepdims=True)
    dx, on_grid = along_distance(roads, sensors.fs, speed)
    fit = classify_roads(on_grid, dx)
    roughness = {
        name: iri(r, dx, segment_length) for name, r in zip(estimator.road_names_, on_grid)
    }
    if np.ndim(speed) == 0:
        distance, speed_range = speed * obs.time, None
    else:
        distance, speed_range = (
            distance_from_speed(speed, sensors.fs),
            (float(speed.min()), float(speed.max())),
        )
    return RoadEstimate(
        obs.time,
        distance,
        roads,
        tuple(estimator.road_names_),
        method,
        model,
        float(np.mean(speed)),
        fit.road_class,
        fit.gd_n0,
        elapsed,
        {k: r.iri for k, r in roughness.items()},
        {k: r.segments for k, r in roughness.items()},
        getattr(estimator, "mass_factor_", None),
        speed_range,
    )
