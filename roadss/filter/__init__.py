"""The filter core that identification and the estimators build on.

Road augmentation, steady-state filter and smoother, noise, road level, wheelbase preview,
residual response of a nonlinear car, the road smoother of a known car, the model check. Both
identification (:mod:`roadss.identify`) and the estimators (:mod:`roadss.estimate`) build on
it. The names are bound here at import (not on first use): ``augment`` is both a module and its
function, and a lazy name would be shadowed by the module once that is imported.
"""

from roadss.filter.augment import AugmentedModel, augment
from roadss.filter.noise import measurement_covariance, noise_floor
from roadss.filter.residual_response import ResidualResponse
from roadss.filter.steady_state import SteadyStateFilter, filterpy_filter, steady_state_covariance

__all__ = [
    "AugmentedModel",
    "augment",
    "SteadyStateFilter",
    "filterpy_filter",
    "steady_state_covariance",
    "noise_floor",
    "measurement_covariance",
    "ResidualResponse",
]
