import dataclasses

import pytest

from roadss import FullCarParams, PitchParams, QuarterCarParams, RollParams, scale_sprung_mass


def test_defaults_are_the_papers_appendix_tables():
    # Source: the paper's Tables A1-A4.
    full = FullCarParams()
    assert (full.ms, full.ix, full.iy, full.mu_front, full.mu_rear) == (840, 820, 1100, 53, 76)
    assert (full.a1, full.a2, full.b1, full.b2) == (1.4, 1.47, 0.7, 0.75)
    assert (full.ks_front, full.ks_rear, full.kt_front, full.cs_rear) == (1e4, 13e3, 2e5, 1000)
    quarter = QuarterCarParams()
    assert (quarter.ms, quarter.mu, quarter.ks, quarter.kt, quarter.cs) == (250, 53, 1e4, 2e5, 1000)
    pitch = PitchParams()
    assert (pitch.ms, pitch.iy, pitch.ks_front, pitch.ks_rear, pitch.a1, pitch.a2) == (
        500,
        550,
        13e3,
        1e4,
        1.5,
        1.57,
    )
    roll = RollParams()
    assert (roll.ms, roll.ix, roll.ks_left, roll.b1, roll.b2) == (500, 410, 11.5e3, 0.7, 0.75)
    assert full.wheelbase == pytest.approx(2.87)
    assert roll.track == pytest.approx(1.45)


@pytest.mark.parametrize("cls", [QuarterCarParams, PitchParams, RollParams, FullCarParams])
def test_non_positive_mass_names_the_field(cls):
    with pytest.raises(ValueError, match=r"ms must be > 0 kg"):
        cls(ms=0.0)


def test_negative_damping_rejected_zero_accepted():
    assert QuarterCarParams(cs=0.0).cs == 0.0
    with pytest.raises(ValueError, match="cs must be >= 0"):
        QuarterCarParams(cs=-1.0)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_rejected(bad):
    with pytest.raises(ValueError, match="kt must be finite"):
        QuarterCarParams(kt=bad)


def test_non_number_rejected():
    with pytest.raises(TypeError, match="a1 must be a real number"):
        FullCarParams(a1="1.4")


def test_frozen_and_replace_validates():
    p = FullCarParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.ms = 1.0
    assert dataclasses.replace(p, ms=1.4 * p.ms).ms == pytest.approx(1176.0)
    with pytest.raises(ValueError, match="b2"):
        dataclasses.replace(p, b2=-0.1)


def test_scale_sprung_mass_scales_mass_and_inertias_only():
    p = scale_sprung_mass(FullCarParams(), 1.2)
    assert (p.ms, p.ix, p.iy) == pytest.approx((1008.0, 984.0, 1320.0))
    assert p.mu_front == 53
    assert scale_sprung_mass(QuarterCarParams(), 1.4).ms == pytest.approx(350.0)
    with pytest.raises(ValueError, match="factor"):
        scale_sprung_mass(QuarterCarParams(), 0)
