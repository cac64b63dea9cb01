"""Road estimators: ICA with permutation and scale resolution, Kalman filter and RTS smoother.

ICA is RobustICA or scikit-learn's FastICA; the Kalman methods run on the road-augmented model.
"""

from .augment import AugmentedModel, augment
from .ica import (
    ICA_METHODS,
    RobustICA,
    amari_index,
    center,
    kurtosis,
    make_ica,
    optimal_step,
    whiten,
)
from .integrate import integrate_twice
from .kalman import KalmanRoadEstimator
from .noise import noise_floor
from .nonlinear import ResidualResponse
from .resolution import model_responses, resolve_model, resolve_reference
from .road_ica import RESOLUTIONS, VARIANTS, RoadICA
from .steady_state import SteadyStateFilter, filterpy_filter, steady_state_covariance

__all__ = [
    "RobustICA",
    "make_ica",
    "center",
    "whiten",
    "kurtosis",
    "optimal_step",
    "amari_index",
    "ICA_METHODS",
    "integrate_twice",
    "RoadICA",
    "VARIANTS",
    "RESOLUTIONS",
    "resolve_reference",
    "resolve_model",
    "model_responses",
    "KalmanRoadEstimator",
    "AugmentedModel",
    "augment",
    "SteadyStateFilter",
    "steady_state_covariance",
    "filterpy_filter",
    "noise_floor",
    "ResidualResponse",
]
