"""Workflows: a drive to files, studies, the estimator comparison, the paper's reproduction."""
