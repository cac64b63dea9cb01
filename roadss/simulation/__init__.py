"""Simulation: linear (lsim, fast path, Newmark), nonlinear cars, whole drives, scenarios."""
