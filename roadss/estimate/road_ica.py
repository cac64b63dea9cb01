"""The paper's estimator: ICA on a reduced model's observation set, then permutation and scale."""

from __future__ import annotations

import numpy as np
from scipy import signal
from sklearn.base import BaseEstimator

from roadss.core.validation import check_choice
from roadss.estimate.ica import make_ica
from roadss.estimate.integrate import integrate_twice
from roadss.estimate.resolution import model_responses, resolve_model, resolve_reference
from roadss.io.sensors import Observations
from roadss.vehicle.models import build_model

__all__ = ["RoadICA", "VARIANTS", "RESOLUTIONS"]

VARIANTS = ("paper", "displacement")
RESOLUTIONS = ("reference", "model", "model-span")


class RoadICA(BaseEstimator):
    """Road profile(s) from a reduced model's observation set by ICA.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        Reduced model: its road inputs are the roads estimated (quarter: ``road``; pitch:
        ``road_front``, ``road_rear``; roll: ``road_left``, ``road_right``).
    variant : {"displacement", "paper"}
        ``"paper"``: ICA on the observations as measured (deflections and chassis acceleration),
        the paper literally. ``"displacement"``: the chassis acceleration is replaced by the body
        displacement (:func:`roadss.estimate.integrate.integrate_twice`), which makes the road
        an (almost) instantaneous mixture: road = body displacement - deflection + tyre
        deflection.
    method : {"robustica", "fastica"}
        ICA algorithm.
    resolution : {"model-span", "model", "reference"}
        How permutation and scale are fixed: ``"model"`` blindly picks and scales the sources
        whose model-predicted responses best fit the observations; ``"model-span"`` (default)
        takes the best least-squares combination of all sources instead, which depends on the
        sources only through their span (the observations' span), so the ICA rotation does not
        matter; ``"reference"`` matches the true roads given to :meth:`fit` (the paper's
        evaluation, not available on measured data).
    highpass_hz : float
        Drift-control corner of the double integration [Hz] (``variant="displacement"``).
    params : dataclass, optional
        Parameters of the reduced model (default: the paper's).
    random_state : int or None
        ICA seed.

    Attributes
    ----------
    road_ : ndarray, shape (n_roads, n_time)
        Estimated road elevation(s) [m], zero mean.
    road_names_ : tuple of str
        Names of the rows of ``road_``.
    sources_ : ndarray, shape (n_components, n_time)
        Independent components.
    weights_ : ndarray, shape (n_roads, n_components)
        ``road_ = weights_ @ sources_`` (centred).
    residual_ : float or None
        Relative model-fit residual (model resolutions).
    ica_ : estimator
        The fitted ICA.

    Examples
    --------
    >>> from roadss.simulation.scenario import DriveSettings, drive
    >>> from roadss.io.sensors import observation_set
    >>> sensors, inputs = drive("C", 1, DriveSettings(duration=20.0))
    >>> ica = RoadICA("pitch", random_state=0).fit(observation_set(sensors, "pitch"))
    >>> ica.road_names_, ica.road_.shape
    (('road_front', 'road_rear'), (2, 4001))
    """

    def __init__(
        self,
        model="quarter",
        variant="displacement",
        method="robustica",
        resolution="model-span",
        highpass_hz=0.2,
        params=None,
        random_state=None,
    ):
        self.model = model
        self.variant = variant
        self.method = method
        self.resolution = resolution
        self.highpass_hz = highpass_hz
        self.params = params
        self.random_state = random_state

    def _preprocess(self, signals, names, fs):
        if self.variant == "paper":
            return signals
        out = np.array(signals, dtype=float)
        i = list(names).index("body_acc")
        out[i] = integrate_twice(out[i], fs, self.highpass_hz)
        return out

    def fit(self, observations: Observations, speed=None, reference=None):
        """Estimate the road(s).

        Parameters
        ----------
        observations : Observations
            The model's observation set (:func:`roadss.io.sensors.observation_set`); each
            channel's linear trend is removed first, so sensor offsets and linear drifts do not
            matter.
        speed : float or array_like, optional
            Ignored: ICA works on the time signals alone (the argument keeps one ``fit``
            signature for every estimator).
        reference : array_like, shape (n_roads, n_time), optional
            True roads, required by ``resolution="reference"``.

        Returns
        -------
        RoadICA
            ``self``, fitted.
        """
        check_choice("variant", self.variant, VARIANTS)
        check_choice("resolution", self.resolution, RESOLUTIONS)
        if not isinstance(observations, Observations):
            raise TypeError(
                "observations must be an Observations object "
                "(see roadss.io.sensors.observation_set)"
            )
        if observations.model != self.model:
            raise ValueError(
                f"observations are for model {observations.model!r}, estimator is for "
                f"{self.model!r}"
            )
        if not any(name.startswith("defl") for name in observations.names):
            raise ValueError(
                "RoadICA needs suspension deflections in the observation set (the paper's "
                f"observation sets); got {', '.join(observations.names)}: without deflections "
                "use a Kalman method on the full model"
            )
        vehicle = build_model(self.model, self.params)
        t = observations.time
        fs = 1.0 / (t[1] - t[0])
        names = observations.names
        # detrended first: a sensor offset (gravity in the accelerometer) or drift would otherwise
        # be integrated twice by the displacement variant
        X = self._preprocess(signal.detrend(observations.signals, axis=1, type="linear"), names, fs)
        self.ica_ = make_ica(self.method, random_state=self.random_state)
        self.sources_ = self.ica_.fit_transform(X.T).T
        self.road_names_ = vehicle.input_names
        self.residual_ = None
        if self.resolution == "reference":
            if reference is None:
                raise ValueError("resolution='reference' needs the true roads as reference")
            ref = np.atleast_2d(np.asarray(reference, dtype=float))
            if ref.shape != (len(self.road_names_), t.size):
                raise ValueError(
                    f"reference must have shape ({len(self.road_names_)}, {t.size}), got "
                    f"{ref.shape}"
                )
            self.road_, selection = resolve_reference(self.sources_, ref)
            S = self.sources_ - self.sources_.mean(axis=1, keepdims=True)
            self.weights_ = np.zeros((len(selection), len(S)))
            for j, i in enumerate(selection):
                self.weights_[j, i] = (self.road_[j] @ S[i]) / (S[i] @ S[i])
        else:
            responses = model_responses(
                vehicle, t, self.sources_, names, lambda y: self._preprocess(y, names, fs)
            )
            self.road_, self.weights_, self.residual_ = resolve_model(
                self.sources_, X, responses, span=self.resolution == "model-span"
            )
        return self
