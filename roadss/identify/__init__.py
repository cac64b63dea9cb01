"""Identification of a car from its drive: free parameters, likelihoods, optimiser, results.

The names are bound at import: the package is small, and every user of it needs them.
"""

from roadss.identify.identification import identify_vehicle
from roadss.identify.likelihood import IDENTIFY_RATE, log_likelihood
from roadss.identify.parameters import BOUNDS, FIXED, free_parameters, scaled_vehicle
from roadss.identify.results import Identification, Parameter

__all__ = [
    "BOUNDS",
    "FIXED",
    "IDENTIFY_RATE",
    "Identification",
    "Parameter",
    "free_parameters",
    "identify_vehicle",
    "log_likelihood",
    "scaled_vehicle",
]
