"""The one list of what roadss offers: vehicle models, road classes, estimators.

The command line, the measured-data workflow, the comparison and the studies all read these
names from here; :func:`roadss.estimate.factory.make_estimator` is the one place that turns a
method name into an estimator. This module holds names only and imports nothing, so the command
line can build its choices without loading NumPy or SciPy.
"""

from __future__ import annotations

__all__ = [
    "MODEL_NAMES",
    "ROAD_CLASSES",
    "CLASS_CONVENTIONS",
    "GENERATORS",
    "ROAD_AMPLITUDES",
    "METHODS",
    "ESTIMATORS",
    "IDENTIFY",
    "LENGTH_UNITS",
    "SCHEDULERS",
    "PERIODS",
    "WEIGHT_BANDS",
]

#: Vehicle models, from the simplest: quarter car (2 DOF), half car pitch and roll (4 DOF
#: each), full car (7 DOF).
MODEL_NAMES = ("quarter", "pitch", "roll", "full")

#: ISO 8608 road classes, smoothest first.
ROAD_CLASSES = tuple("ABCDEFGH")

#: Tables of class values: ISO 8608's Gd(n0), or the paper's Table 1 (a quarter of them).
CLASS_CONVENTIONS = ("iso", "paper")

#: Random-profile generators: spectral synthesis, the ISO shaping filter, the paper's Eq. 10.
GENERATORS = ("spectral", "shaping", "shaping-paper")

#: Harmonic amplitudes of spectral synthesis: exactly the ISO level, or Rayleigh-distributed
#: (a Gaussian process realisation).
ROAD_AMPLITUDES = ("fixed", "random")

#: Estimation methods: name -> description.
METHODS = {
    "ica": "ICA, the paper's method made to work (RoadICA: displacement observations, "
    "model-span resolution)",
    "kalman": "Kalman filter on the road-augmented model, causal",
    "rts": "RTS smoother on the road-augmented model, offline",
}

#: Estimator configurations compared by ``roadss compare`` and run by studies:
#: label -> (method, identify).
ESTIMATORS = {
    "ica": ("ica", "none"),
    "kalman": ("kalman", "none"),
    "rts": ("rts", "none"),
    "rts-payload": ("rts", "payload"),
}

#: What the Kalman methods can identify from the drive before estimating
#: (:func:`roadss.identify.identification.identify_vehicle`): nothing, the payload (sprung mass and
#: inertias, one factor), or the whole car but the scale.
IDENTIFY = ("none", "payload", "all")

#: Length units a profile, a distance or a segment may come in, and their size in metres
#: (the mile is the international mile; 0.1 mi is the US HPMS reporting section).
LENGTH_UNITS = {
    "m": 1.0,
    "mm": 1e-3,
    "cm": 1e-2,
    "km": 1e3,
    "in": 0.0254,
    "ft": 0.3048,
    "mi": 1609.344,
}

#: Where a study's scenarios run (:func:`roadss.workflows.study.run_study`): local processes or
#: a Dask cluster.
SCHEDULERS = ("processes", "dask")

#: Period lengths a network's passes are grouped by (:func:`roadss.network.aggregation.period_of`).
PERIODS = ("month", "quarter", "year")

#: Wavelengths [m] at which profile fusion cuts its passes into bands, each band weighing the
#: passes by their own noise there (:func:`roadss.network.fusion.fuse_passes`).
WEIGHT_BANDS = (1.0, 2.0, 4.0, 8.0, 16.0)
