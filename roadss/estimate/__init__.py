"""Road estimators: ICA with permutation and scale resolution, Kalman filter and RTS smoother.

ICA is RobustICA or scikit-learn's FastICA; the Kalman methods run on the road-augmented model
of the filter core (:mod:`roadss.filter`). Names are loaded on first use.
"""

from roadss._lazy import attach

_EXPORTS = {
    "ica": [
        "ICA_METHODS",
        "RobustICA",
        "amari_index",
        "center",
        "kurtosis",
        "make_ica",
        "optimal_step",
        "whiten",
    ],
    "integrate": ["integrate_twice"],
    "kalman": ["KalmanRoadEstimator"],
    "resolution": ["model_responses", "resolve_model", "resolve_reference"],
    "road_ica": ["RESOLUTIONS", "VARIANTS", "RoadICA"],
    "factory": ["make_estimator"],
}
__getattr__, __dir__, __all__ = attach(__name__, _EXPORTS)
