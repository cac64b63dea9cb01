"""The road-augmented vehicle model: vehicle states and one ISO 8608 road state per road input.

Each road input of the model gets an ISO 8608 shaping-filter state (the paper's Eq. 10 in its
ISO-consistent form), so the augmented state is [vehicle states; road elevations]. The
continuous model is discretised exactly for a zero-order hold, the process noise by Van Loan's
method.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from roadss.core.validation import check_positive
from roadss.road.iso8608 import N0
from roadss.vehicle.accelerometers import is_body_accelerometer
from roadss.vehicle.models import VehicleModel

__all__ = ["AugmentedModel", "augment", "sensor_rows"]


@dataclass(frozen=True)
class AugmentedModel:
    """Discrete road-augmented model x[k+1] = F x[k] + w[k], z[k] = H x[k] + v[k].

    Attributes
    ----------
    F : ndarray, shape (n, n)
        Transition over one sample.
    Q : ndarray, shape (n, n)
        Process-noise covariance (Van Loan, exact for white noise).
    H : ndarray, shape (n_z, n)
        Measurement matrix of the ``sensors``.
    sensors : tuple of str
        Measured outputs of the vehicle model, in the order of z.
    road_index : ndarray of int
        Rows of the augmented state holding the road elevations (the model's input order).
    state_names : tuple of str
        Names of the augmented states.
    dt : float
        Sample time [s].
    A : ndarray, shape (n, n)
        The continuous model, x_dot = A x + (white noise): what ``F`` discretises.
    """

    F: np.ndarray
    Q: np.ndarray
    H: np.ndarray
    sensors: tuple
    road_index: np.ndarray
    state_names: tuple
    dt: float
    A: np.ndarray


def augment(
    vehicle: VehicleModel, sensors, fs: float, speed: float, gd_n0: float, n_low: float = 0.011
) -> AugmentedModel:
    """Augment ``vehicle`` with one ISO shaping filter per road input and discretise it.

    Road state: r' = -2 pi n_low v r + 2 pi n0 sqrt(gd_n0 v) w with w of one-sided unit PSD
    (intensity 1/2), as :func:`roadss.road.iso8608.shaping_filter`.

    Parameters
    ----------
    vehicle : VehicleModel
        The vehicle model (its road inputs become states).
    sensors : sequence of str
        Measured outputs (e.g. ``("defl_fl", ..., "body_acc")``).
    fs : float
        Sample rate [Hz].
    speed : float
        Speed [m/s].
    gd_n0 : float
        Road level Gd(n0) [m^3].
    n_low : float
        Shaping-filter cut-off [cycles/m].

    Returns
    -------
    AugmentedModel
        The discrete road-augmented model.
    """
    for name, value in (("fs", fs), ("speed", speed), ("gd_n0", gd_n0), ("n_low", n_low)):
        check_positive(name, value)
    A, B = vehicle.state_matrices()
    names, C, D = vehicle.output_matrices()
    rows = sensor_rows(vehicle, sensors)
    n, m = A.shape[0], B.shape[1]
    alpha = 2 * np.pi * n_low * speed
    beta = 2 * np.pi * N0 * np.sqrt(gd_n0 * speed)
    Aa = np.block([[A, B], [np.zeros((m, n)), -alpha * np.eye(m)]])
    G = np.vstack([np.zeros((n, m)), beta * np.eye(m)])
    dt = 1.0 / fs
    # Van Loan: expm([[-A, G Qc G^T], [0, A^T]] dt) = [[., F^-1 Qd], [0, F^T]] with Qc = I/2
    N = n + m
    vl = np.zeros((2 * N, 2 * N))
    vl[:N, :N], vl[:N, N:], vl[N:, N:] = -Aa * dt, 0.5 * G @ G.T * dt, Aa.T * dt
    E = linalg.expm(vl)
    F = E[N:, N:].T
    Q = F @ E[:N, N:]
    Q = 0.5 * (Q + Q.T)
    H = np.hstack([C[rows], D[rows]])
    return AugmentedModel(
        F,
        Q,
        H,
        tuple(sensors),
        np.arange(n, N),
        vehicle.state_names + vehicle.input_names,
        dt,
        Aa,
    )


def sensor_rows(vehicle: VehicleModel, sensors) -> list:
    """Rows of ``sensors`` among the car's outputs, or an error that names the wrong ones.

    A name that is not an output, or one the road models cannot measure, is refused.

    Parameters
    ----------
    vehicle : VehicleModel
        The car.
    sensors : sequence of str
        Measured output names.

    Returns
    -------
    list of int
        Their rows in :meth:`~roadss.vehicle.models.VehicleModel.output_matrices`.
    """
    names = vehicle.output_matrices()[0]
    missing = [s for s in sensors if s not in names]
    if vehicle.tyre_damped and any(s.startswith("wheel_acc") for s in missing):
        raise ValueError(
            "wheel_acc_* cannot be measurements of a car with tyre damping (ct > 0): its wheel "
            "accelerations hold the road's rate, which the road model has no state for; use the "
            "deflections"
        )
    unplaced = [s for s in missing if is_body_accelerometer(s)]
    if unplaced:
        raise ValueError(
            f"{unplaced[0]} has no position: declare where it sits in the vehicle file's "
            f"[sensors] table ({unplaced[0]} = [x, y], m from the centre of gravity, forward "
            f"and left) or with --accelerometer {unplaced[0]}=X,Y"
        )
    if missing:
        raise ValueError(
            f"sensors {missing} are not outputs of the {vehicle.name} model; outputs: "
            f"{', '.join(names)}"
        )
    return [names.index(s) for s in sensors]
