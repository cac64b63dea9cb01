"""The one list of what roadss offers: vehicle models, road classes, estimators.

The command line, the measured-data workflow, the comparison and the studies all read these
names from here, and :func:`make_estimator` is the one place that turns a method name into an
estimator. This module imports nothing heavy, so the command line can build its choices
without loading NumPy or SciPy.
"""

from __future__ import annotations

__all__ = [
    "MODEL_NAMES",
    "ROAD_CLASSES",
    "CLASS_CONVENTIONS",
    "GENERATORS",
    "ROAD_AMPLITUDES",
    "METHODS",
    "ESTIMATORS",
    "IDENTIFY",
    "make_estimator",
]

#: Vehicle models, from the simplest: quarter car (2 DOF), half car pitch and roll (4 DOF
#: each), full car (7 DOF).
MODEL_NAMES = ("quarter", "pitch", "roll", "full")

#: ISO 8608 road classes, smoothest first.
ROAD_CLASSES = tuple("ABCDEFGH")

#: Tables of class values: ISO 8608's Gd(n0), or the paper's Table 1 (a quarter of them).
CLASS_CONVENTIONS = ("iso", "paper")

#: Random-profile generators: spectral synthesis, the ISO shaping filter, the paper's Eq. 10.
GENERATORS = ("spectral", "shaping", "shaping-paper")

#: Harmonic amplitudes of spectral synthesis: exactly the ISO level, or Rayleigh-distributed
#: (a Gaussian process realisation).
ROAD_AMPLITUDES = ("fixed", "random")

#: Estimation methods: name -> description.
METHODS = {
    "ica": "ICA, the paper's method made to work (RoadICA: displacement observations, "
    "model-span resolution)",
    "kalman": "Kalman filter on the road-augmented model, causal",
    "rts": "RTS smoother on the road-augmented model, offline",
}

#: Estimator configurations compared by ``roadss compare`` and run by studies:
#: label -> (method, identify).
ESTIMATORS = {
    "ica": ("ica", "none"),
    "kalman": ("kalman", "none"),
    "rts": ("rts", "none"),
    "rts-payload": ("rts", "payload"),
}

#: What the Kalman methods can identify from the drive before estimating
#: (:func:`roadss.identification.identify_vehicle`): nothing, the payload (sprung mass and
#: inertias, one factor), or the whole car but the scale.
IDENTIFY = ("none", "payload", "all")


def make_estimator(
    method: str,
    model: str = "full",
    identify="none",
    random_state=0,
    params=None,
    vehicle=None,
):
    """An unfitted road estimator by method name.

    Parameters
    ----------
    method : {"ica", "kalman", "rts"}
        :class:`~roadss.estimate.road_ica.RoadICA` with its defaults, the causal Kalman filter,
        or the RTS smoother (:class:`~roadss.estimate.kalman.KalmanRoadEstimator`).
    model : {"quarter", "pitch", "roll", "full"}
        Vehicle model whose road inputs are estimated.
    identify : {"none", "payload", "all"} or sequence of str
        Kalman methods: the parameters identified from the drive by maximum likelihood
        (:func:`roadss.identification.free_parameters`).
    random_state : int, numpy.random.Generator or None
        ICA seed (the Kalman methods are deterministic).
    params : dataclass, optional
        Nominal parameters of the model (default: the paper's).
    vehicle : Vehicle, optional
        The car of a vehicle file, instead of ``params``: the Kalman methods estimate with its
        nonlinear springs and dampers, ICA with its linearised car.

    Returns
    -------
    RoadICA or KalmanRoadEstimator
        Call ``fit(observations, speed=...)`` on it.

    Examples
    --------
    >>> make_estimator("rts", "quarter")
    KalmanRoadEstimator(model='quarter')
    """
    from .validation import check_choice

    check_choice("method", method, METHODS)
    check_choice("model", model, MODEL_NAMES)
    if vehicle is not None and params is not None:
        raise ValueError("give params or vehicle, not both")
    if method == "ica":
        params = vehicle.params() if vehicle is not None else params
        if identify != "none":
            raise ValueError(
                f"identify={identify!r} applies to the Kalman methods (kalman, rts), not to ica"
            )
        from .estimate import RoadICA

        return RoadICA(model, params=params, random_state=random_state)
    from .estimate import KalmanRoadEstimator

    return KalmanRoadEstimator(
        model,
        smoother=method == "rts",
        params=params,
        vehicle=vehicle,
        identify=identify,
    )
