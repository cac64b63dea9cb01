"""What roadss estimate prints beside the class: the identified road level's class, and a
warning when the two disagree (ISO 8608 classes: C is 128-512e-6 m^3, D 512-2048e-6)."""

import warnings

import pytest

from roadss.cli.estimate import _check_level
from roadss.cli.options import print_identified
from roadss.core.validation import DataWarning


def _summary(level, road_class):
    parameter = {"prior": 256e-6, "value": level, "standard_error": 1e-6}
    return {"identified": {"parameters": {"gd_n0": parameter}}, "road_class": road_class}


def test_identified_level_prints_its_class(capsys):
    print_identified(_summary(808.13e-6, "C")["identified"])
    assert "(x3.157, the road's level: class D)" in capsys.readouterr().out


@pytest.mark.parametrize("level, road_class, warns", [(808e-6, "C", True), (300e-6, "C", False)])
def test_a_level_of_another_class_than_the_profile_is_named(level, road_class, warns):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _check_level(_summary(level, road_class))
    messages = [str(w.message) for w in caught if issubclass(w.category, DataWarning)]
    assert bool(messages) == warns
    if warns:
        assert "is class D, the estimated profile class C" in messages[0]
