"""The one place that turns a method name of the registry into an unfitted estimator."""

from __future__ import annotations

from roadss.core.registry import METHODS, MODEL_NAMES
from roadss.core.validation import check_choice
from roadss.estimate.kalman import KalmanRoadEstimator
from roadss.estimate.road_ica import RoadICA

__all__ = ["make_estimator"]


def make_estimator(
    method: str,
    model: str = "full",
    identify="none",
    random_state=0,
    params=None,
    vehicle=None,
    correct_speed="auto",
    correct_delays="auto",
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
        (:func:`roadss.identify.parameters.free_parameters`).
    random_state : int, numpy.random.Generator or None
        ICA seed (the Kalman methods are deterministic).
    params : dataclass, optional
        Nominal parameters of the model (default: the paper's).
    vehicle : Vehicle, optional
        The car of a vehicle file, instead of ``params``: the Kalman methods estimate with its
        nonlinear springs and dampers, ICA with its linearised car.
    correct_speed : {"auto", True, False}
        Kalman methods: correct the speed by its scale from the wheelbase delay
        (:class:`~roadss.estimate.kalman.KalmanRoadEstimator`; ``"auto"``: when the car is
        described).
    correct_delays : {"auto", True, False}
        Kalman methods: shift channels that arrive late back in step first
        (:class:`~roadss.estimate.kalman.KalmanRoadEstimator`; ``"auto"``: when the car is
        described).

    Returns
    -------
    RoadICA or KalmanRoadEstimator
        Call ``fit(observations, speed=...)`` on it.

    Examples
    --------
    >>> make_estimator("rts", "quarter")
    KalmanRoadEstimator(model='quarter')
    """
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
        for name, value in (("correct_speed", correct_speed), ("correct_delays", correct_delays)):
            if value not in ("auto", False):
                raise ValueError(
                    f"{name}={value!r} applies to the Kalman methods (kalman, rts), not to ica"
                )
        return RoadICA(model, params=params, random_state=random_state)
    return KalmanRoadEstimator(
        model,
        smoother=method == "rts",
        params=params,
        vehicle=vehicle,
        identify=identify,
        correct_speed=correct_speed,
        correct_delays=correct_delays,
    )
