"""What identification found: the parameters with their standard errors, and the car."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadss.core.files import write_text
from roadss.identify.parameters import POSITIONS, gains

__all__ = ["Identification", "Parameter"]


@dataclass(frozen=True)
class Parameter:
    """One identified parameter.

    Attributes
    ----------
    name : str
        Field name, ``"payload"`` (a factor on the sprung mass and inertias), or the body
        accelerometer's position ``body_acc_x``, ``body_acc_y`` [m].
    prior : float
        Its value in the prior vehicle (a bilinear or tabulated characteristic: its linearised
        rate; the payload: 1; a position: the vehicle's, 0 at the centre of gravity).
    value : float
        The identified value, same unit.
    standard_error : float
        From the Fisher information, same unit (``nan`` where it is singular).
    """

    name: str
    prior: float
    value: float
    standard_error: float


@dataclass(frozen=True)
class Identification:
    """What :func:`~roadss.identify.identification.identify_vehicle` found.

    Attributes
    ----------
    vehicle : Vehicle
        The identified car (the prior with the free parameters set).
    parameters : tuple of Parameter
        The free parameters, then ``gd_n0`` (the road level [m^3]).
    covariance : ndarray, shape (n, n)
        Covariance of the estimates' logarithms (of a position: of the position itself [m^2];
        the inverse Fisher information), in the order of ``parameters`` (the road level last,
        when it was fitted).
    log_likelihood : float
        At the optimum, of the decimated record.
    iterations : int
        Scoring iterations.
    converged : bool
        Whether the expected gain of a further step fell below 1e-3 nats.
    fixed : str
        The parameter held for the scale.
    fs : float
        Rate of the record identified [Hz].
    reference : bool
        Whether a profiled reference road was used.
    at_bounds : tuple of str
        Parameters that ended at a bound (their standard errors do not hold: widen ``bounds``
        or question the prior).
    friction : dict or None
        Where the estimator searched the dampers' friction around this identification
        (:mod:`roadss.estimate.friction_search`): the search's summary (``values`` [N],
        ``deviance``, ``evaluations``); ``vehicle`` holds the values.
    likelihood : {"exact", "whittle"}
        The likelihood maximised (``likelihood="auto"`` chooses one).
    """

    vehicle: object
    parameters: tuple
    covariance: np.ndarray
    log_likelihood: float
    iterations: int
    converged: bool
    fixed: str
    fs: float
    reference: bool
    at_bounds: tuple = ()
    friction: dict | None = None
    likelihood: str = "exact"

    @property
    def gd_n0(self) -> float:
        """The identified road level Gd(n0) [m^3]."""
        return self.parameters[-1].value

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the estimates, shape of ``covariance``."""
        se = np.sqrt(np.diag(self.covariance))
        return self.covariance / np.outer(se, se)

    @property
    def factors(self) -> dict:
        """``{name: value / prior}`` of the free parameters but a position (no factor)."""
        return {p.name: p.value / p.prior for p in self.parameters[:-1] if p.name not in POSITIONS}

    @property
    def gains(self) -> dict:
        """``{channel: gain}`` of the identified channels' gains (the factor each reads by)."""
        return gains(self.factors)

    @property
    def positions(self) -> dict:
        """``{name: value [m]}`` of the identified body accelerometer position's coordinates."""
        return {p.name: p.value for p in self.parameters if p.name in POSITIONS}

    def summary(self) -> dict:
        """The identification as JSON-ready data.

        Returns
        -------
        dict
            Parameters (prior, value, standard error), correlation, log-likelihood, iterations,
            convergence, the fixed parameter, rate, whether a reference was used, the
            parameters at a bound, the likelihood and, where it was searched, the friction.
        """
        return {
            "parameters": {
                p.name: {"prior": p.prior, "value": p.value, "standard_error": p.standard_error}
                for p in self.parameters
            },
            "correlation": np.round(self.correlation, 4).tolist(),
            "log_likelihood": self.log_likelihood,
            "iterations": self.iterations,
            "converged": self.converged,
            "fixed": self.fixed,
            "fs": self.fs,
            "reference": self.reference,
            "at_bounds": list(self.at_bounds),
            "likelihood": self.likelihood,
            **({} if self.friction is None else {"friction": self.friction}),
        }

    def write(self, path, extra=None) -> tuple:
        """Write the identified vehicle file and, beside it, ``<stem>.json`` (:meth:`summary`).

        Identified channel gains go to the file's ``[gains]``, composed with the prior file's
        (the data were read by those first), so that the file reads the next drives right.

        Parameters
        ----------
        path : str or Path
            The vehicle file to write (``.toml``).
        extra : dict, optional
            More to report in the JSON beside the summary: what the identification around it
            found (an estimator's ``model_form`` and ``wheelbase_read``).

        Returns
        -------
        (Path, Path)
            The vehicle file and the JSON file.
        """
        path = Path(path)
        report = path.with_suffix(".json")
        text = json.dumps({**self.summary(), **(extra or {})}, indent=2, allow_nan=True) + "\n"
        vehicle, known = self.vehicle, self.vehicle.gains
        if self.gains:  # in [gains]: each the prior file's gain times the one found on top of it
            found = {c: known.get(c, 1.0) * g for c, g in self.gains.items()}
            vehicle = dataclasses.replace(vehicle, gains={**known, **found})
        return vehicle.write(path), write_text(report, text)
