"""Modal analysis (natural frequencies, damping, labelled mode shapes) and frequency responses."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from roadss.vehicle.models import VehicleModel

__all__ = ["ModalResult", "modal_analysis", "frequency_response"]


@dataclass(frozen=True)
class ModalResult:
    """Modes of a model, ascending by undamped natural frequency.

    Attributes
    ----------
    model : str
        Model name.
    damped_hz, undamped_hz, damping_ratio : ndarray, shape (n_dof,)
        Damped frequency ``Im(s)/2pi`` [Hz], natural frequency ``abs(s)/2pi`` [Hz], ratio
        ``-Re(s)/abs(s)`` [-].
    mode_shapes : ndarray, shape (n_dof, n_dof)
        Column k is mode k's displacement shape (real, largest component +1), rows ``dof_names``.
    mode_labels : tuple of str
        ``bounce``, ``pitch``, ``roll`` or ``wheel hop ...`` from the mode's kinetic energy.
    dof_names : tuple of str
        Row names of ``mode_shapes``.
    """

    model: str
    damped_hz: np.ndarray
    undamped_hz: np.ndarray
    damping_ratio: np.ndarray
    mode_shapes: np.ndarray
    mode_labels: tuple
    dof_names: tuple

    def to_dict(self) -> dict:
        """The result as a JSON-ready dict.

        Returns
        -------
        dict
            Keys ``model``, ``damped_hz``, ``undamped_hz``, ``damping_ratio``, ``mode_labels``.
        """
        return {
            "model": self.model,
            "damped_hz": [float(v) for v in self.damped_hz],
            "undamped_hz": [float(v) for v in self.undamped_hz],
            "damping_ratio": [float(v) for v in self.damping_ratio],
            "mode_labels": list(self.mode_labels),
        }


def _label(vehicle: VehicleModel, shape: np.ndarray) -> str:
    """Name a mode from the share of kinetic energy m_j |phi_j|^2 carried by each coordinate."""
    energy = vehicle.mass_matrix.diagonal() * np.abs(shape) ** 2
    energy = energy / energy.sum()
    nb = len(vehicle.body_dofs)
    if energy[:nb].sum() >= 0.5:
        return {"heave": "bounce", "pitch": "pitch", "roll": "roll"}[
            vehicle.body_dofs[int(np.argmax(energy[:nb]))]
        ]
    wheel = energy[nb:] / energy[nb:].sum()
    active = [i for i in range(len(wheel)) if wheel[i] > 0.1]
    names = [vehicle.corners[i].name for i in active]
    if len(active) == 1:
        return f"wheel hop {names[0]}".strip()
    signs = np.sign(shape[nb:][active])
    phase = "in phase" if np.all(signs == signs[0]) else "anti-phase"
    return f"wheel hop {'+'.join(names)} ({phase})"


def modal_analysis(vehicle: VehicleModel) -> ModalResult:
    """Natural frequencies, damping ratios and labelled mode shapes of ``vehicle``.

    Parameters
    ----------
    vehicle : VehicleModel
        The model to analyse.

    Returns
    -------
    ModalResult
        Frequencies, damping ratios, shapes and labels, ascending in frequency.
    """
    A, _ = vehicle.state_matrices()
    eigvals, eigvecs = np.linalg.eig(A)
    upper = eigvals.imag > 0
    if upper.sum() != vehicle.n_dof:
        raise ValueError(f"model {vehicle.name!r} has overdamped modes; every mode must oscillate")
    eigvals, eigvecs = eigvals[upper], eigvecs[: vehicle.n_dof, upper]
    order = np.argsort(np.abs(eigvals))
    eigvals, eigvecs = eigvals[order], eigvecs[:, order]
    shapes = np.empty((vehicle.n_dof, vehicle.n_dof))
    for k in range(vehicle.n_dof):
        v = eigvecs[:, k]
        v = v / v[np.argmax(np.abs(v))]  # rotate so the dominant coordinate is real, +1
        shapes[:, k] = v.real
    wn = np.abs(eigvals)
    return ModalResult(
        model=vehicle.name,
        damped_hz=eigvals.imag / (2 * np.pi),
        undamped_hz=wn / (2 * np.pi),
        damping_ratio=-eigvals.real / wn,
        mode_shapes=shapes,
        mode_labels=tuple(_label(vehicle, shapes[:, k]) for k in range(vehicle.n_dof)),
        dof_names=vehicle.dof_names,
    )


def frequency_response(vehicle: VehicleModel, output: str, freqs_hz, inputs=None) -> np.ndarray:
    """Complex frequency response from road elevation to a named output.

    Parameters
    ----------
    vehicle : VehicleModel
        The vehicle.
    output : str
        Output name, e.g. ``"body_acc"`` or ``"defl_fl"`` (see ``VehicleModel.output_matrices``).
    freqs_hz : array_like, shape (n_freq,)
        Frequencies [Hz], > 0.
    inputs : sequence of str, optional
        Road inputs driven together with the same elevation (default: all inputs, i.e. the same
        profile under every wheel).

    Returns
    -------
    ndarray, shape (n_freq,), complex
        Output per metre of road elevation (units of the output per m).
    """
    sys = vehicle.statespace()
    if output not in sys.output_labels:
        raise ValueError(f"output must be one of {', '.join(sys.output_labels)}; got {output!r}")
    inputs = list(vehicle.input_names if inputs is None else inputs)
    for name in inputs:
        if name not in sys.input_labels:
            raise ValueError(f"inputs must be among {', '.join(sys.input_labels)}; got {name!r}")
    f = np.asarray(freqs_hz, dtype=float)
    if f.ndim != 1 or f.size == 0 or np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("freqs_hz must be a non-empty 1-D array of positive frequencies in Hz")
    response = control.frequency_response(sys[output, inputs], 2 * np.pi * f, squeeze=False)
    return response.complex[0].sum(axis=0)
