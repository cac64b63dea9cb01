"""Identification of a car from its drive: likelihoods, optimiser, free parameters, results."""
