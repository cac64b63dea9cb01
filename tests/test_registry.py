"""The registry: one list of models, methods and classes, one estimator dispatcher."""

import pytest

from roadss.core import registry
from roadss.estimate import KalmanRoadEstimator, RoadICA
from roadss.estimate.factory import make_estimator


def test_make_estimator_builds_each_method():
    ica = make_estimator("ica", "pitch", random_state=3)
    assert isinstance(ica, RoadICA) and ica.model == "pitch" and ica.random_state == 3
    kalman = make_estimator("kalman", "full")
    assert isinstance(kalman, KalmanRoadEstimator) and not kalman.smoother
    rts = make_estimator("rts", "roll", identify="payload")
    assert rts.smoother and rts.identify == "payload"
    assert make_estimator("rts", "quarter").identify == "none"


def test_every_compared_estimator_is_a_method():
    assert {method for method, _ in registry.ESTIMATORS.values()} == set(registry.METHODS)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"method": "neural"}, "method must be one of ica, kalman, rts"),
        ({"method": "rts", "model": "bus"}, "model must be one of quarter, pitch, roll, full"),
        ({"method": "ica", "identify": "payload"}, "applies to the Kalman methods"),
    ],
)
def test_bad_choices_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_estimator(**kwargs)
