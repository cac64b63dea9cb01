"""Road estimators: ICA (RobustICA, FastICA) with permutation and scale resolution."""

from .calibration import model_responses, resolve_model, resolve_reference
from .ica import ICA_METHODS, RobustICA, amari_index, center, kurtosis, make_ica, optimal_step, whiten
from .integrate import integrate_twice
from .kalman import KalmanRoadEstimator, SteadyStateFilter, augment, filterpy_filter, noise_floor
from .road_ica import RESOLUTIONS, VARIANTS, RoadICA

__all__ = ["RobustICA", "make_ica", "center", "whiten", "kurtosis", "optimal_step", "amari_index", "ICA_METHODS",
           "integrate_twice", "RoadICA", "VARIANTS", "RESOLUTIONS", "resolve_reference", "resolve_model",
           "model_responses", "KalmanRoadEstimator", "SteadyStateFilter", "augment", "filterpy_filter",
           "noise_floor"]
