"""Measurements of a nonlinear car made linear: subtract the response to the residual forces.

The nonlinear car is its linearised model driven by the road and by the residual suspension
forces (:mod:`roadss.vehicle.residual`), which are known once the deflections and their rates
are. By superposition the measurements are the linear model's response to the road plus its
response to the residuals. Given an estimate of the car's states, :class:`ResidualResponse`
computes the residuals and their response (exactly, for residuals linear between samples);
subtracted from the measurements, it leaves data the linear road estimator explains.
"""

from __future__ import annotations

import numpy as np

from roadss.core.recurrence import discrete_recurrence
from roadss.simulation.linear import foh_matrices
from roadss.vehicle.models import VehicleModel
from roadss.vehicle.residual import residual_forces

__all__ = ["ResidualResponse"]


class ResidualResponse:
    """The response of a linear model, at its sensors, to a car's residual suspension forces.

    Parameters
    ----------
    vehicle : Vehicle
        The car with its characteristics (:func:`roadss.vehicle.files.read_vehicle`).
    model : VehicleModel
        The linear model the estimator uses (its rates are the linearised car's).
    sensors : sequence of str
        The measured outputs of ``model``, in the order of the measurements.
    fs : float
        Sample rate [Hz].

    Attributes
    ----------
    residuals : ResidualForces
        The car's residual forces on ``model``.
    n_states : int
        The model's number of states, 2 n_dof.
    force_input, force_outputs : ndarray, shapes (2 n_dof, n_corners), (n_sensors, n_corners)
        How a corner force enters the states' rates and the measurements
        (:meth:`~roadss.vehicle.models.VehicleModel.force_matrices`).
    P, P_u : ndarray, shapes (2 n_corners, 2 n_dof), (2 n_corners, n_corners)
        The deflections and their rates from the states and the roads
        (:meth:`~roadss.vehicle.residual.ResidualForces.deflection_matrices`).
    """

    def __init__(self, vehicle, model: VehicleModel, sensors, fs: float):
        self.residuals = residual_forces(vehicle, model)
        A, _ = model.state_matrices()
        Bf, Df = model.force_matrices()
        names, C, _ = model.output_matrices()
        rows = [names.index(s) for s in sensors]
        n = A.shape[0]
        self.n_states = n
        self.Ad, self.B0, self.B1 = foh_matrices(A, Bf, 1.0 / fs)
        self.C = np.vstack([np.eye(n), C[rows]])
        self.D = np.vstack([np.zeros((n, Bf.shape[1])), Df[rows]])
        self.force_input, self.force_outputs = Bf, Df[rows]
        self.P, self.P_u = self.residuals.deflection_matrices()

    def __call__(self, states, covariance=None, roads=None, std=None) -> tuple:
        """Residual forces at ``states`` and the model's response to them, from rest.

        Parameters
        ----------
        states : ndarray, shape (2 n_dof, n_time)
            The car's states (e.g. smoothed), where the residuals are evaluated.
        covariance : ndarray, shape (2 n_dof, 2 n_dof), optional
            Their error covariance, with ``roads`` that of the states and the roads
            (2 n_dof + n_corners square): the residuals are then the expected ones over it.
        roads : ndarray, shape (n_corners, n_time), optional
            The road elevations [m] at the same samples; needed with tyre damping (the
            deflection rates depend on them).
        std : ndarray, shape (2 n_corners, n_time), optional
            Instead of ``covariance``: the standard deviations of the deflections and their
            rates at each sample (a time-varying smoother's,
            :mod:`roadss.filter.linearised_smoother`).

        Returns
        -------
        states : ndarray, shape (2 n_dof, n_time)
            The part of the car's states due to the residual forces.
        outputs : ndarray, shape (n_sensors, n_time)
            The part of the measurements due to them.
        """
        nc = self.P.shape[0] // 2
        P, p = self.P, self.P @ states
        if roads is not None:
            P = np.hstack([self.P, self.P_u])
            p = p + self.P_u @ roads
        elif np.any(self.P_u):
            raise ValueError("roads are needed with tyre damping: the deflection rates hold them")
        if covariance is not None:
            std = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", P, covariance, P), 0.0))
        forces = self.residuals.at(p[:nc], p[nc:], std)
        xy = discrete_recurrence(self.Ad, self.B0, self.B1, forces, C=self.C, D=self.D)
        return xy[: self.n_states], xy[self.n_states :]
