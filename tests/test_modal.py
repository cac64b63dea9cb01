import numpy as np
import pytest

from roadss import PAPER_TABLE2_HZ, build_model, frequency_response, modal_analysis
from roadss.workflows.reproduction import table2


def _printed_tolerance(value: float) -> float:
    """2 % of the printed value, or half a unit of its last printed digit if that is larger
    (the paper prints 1.4 Hz, which stands for anything in 1.35-1.45 Hz)."""
    text = repr(value)
    decimals = len(text.split(".")[1]) if "." in text else 0
    return max(0.02 * value, 0.5 * 10.0**-decimals)


@pytest.mark.parametrize("name", ["quarter", "pitch", "roll"])
def test_reduced_models_reproduce_table2(name):
    # Source: the paper's Table 2 (damped natural frequencies, Hz).
    ours = modal_analysis(build_model(name)).damped_hz
    for got, paper in zip(ours, PAPER_TABLE2_HZ[name]):
        assert abs(got - paper) <= _printed_tolerance(paper), (name, got, paper)


def test_full_model_wheel_modes_match_body_modes_do_not():
    # Source: Table 2. The wheel-hop modes follow from Table A1 (within 1.1 %); the printed
    # body modes 0.7/0.95/1.2 Hz do not (we get 0.82/1.07/1.38 Hz): documented in docs/modal.rst.
    ours = modal_analysis(build_model("full")).damped_hz
    paper = np.array(PAPER_TABLE2_HZ["full"])
    assert np.all(np.abs(ours[3:] - paper[3:]) / paper[3:] < 0.011)
    assert np.all(np.abs(ours[:3] - paper[:3]) / paper[:3] > 0.1)


def test_full_model_body_modes_match_a_body_36_percent_heavier():
    # The evidence behind docs/modal.rst: Table A1 with mass and inertias x1.36 gives the
    # printed body modes within 2 % (printed with 1-2 significant digits).
    from roadss import FullCarParams, full_car, scale_sprung_mass

    ours = modal_analysis(full_car(scale_sprung_mass(FullCarParams(), 1.36))).damped_hz
    paper = np.array(PAPER_TABLE2_HZ["full"])
    assert np.all(np.abs(ours[:3] - paper[:3]) / paper[:3] < 0.021)


def test_labels():
    assert modal_analysis(build_model("pitch")).mode_labels[:2] == ("bounce", "pitch")
    labels = modal_analysis(build_model("full")).mode_labels
    assert labels[:3] == ("roll", "bounce", "pitch")
    assert all(label.startswith("wheel hop") for label in labels[3:])


def test_mode_shapes_are_eigenvectors_of_undamped_problem_when_damping_is_zero():
    import dataclasses

    from roadss import FullCarParams, full_car

    m = full_car(dataclasses.replace(FullCarParams(), cs_front=0.0, cs_rear=0.0))
    res = modal_analysis(m)
    K, M = m.stiffness_matrix, m.mass_matrix
    for k in range(m.n_dof):
        w = 2 * np.pi * res.undamped_hz[k]
        phi = res.mode_shapes[:, k]
        residual = (K - w**2 * M) @ phi
        assert np.linalg.norm(residual) < 1e-8 * np.linalg.norm(K @ phi)


def test_frequency_response_low_frequency_limit_and_resonance():
    f = np.array([1e-3, 0.947])
    h = frequency_response(build_model("quarter"), "body_disp", f)
    assert abs(h[0]) == pytest.approx(1.0, rel=1e-4)  # follows the road at DC
    assert abs(h[1]) > 1.5  # body resonance amplifies
    with pytest.raises(ValueError, match="output must be one of"):
        frequency_response(build_model("quarter"), "nope", f)
    with pytest.raises(ValueError, match="freqs_hz"):
        frequency_response(build_model("quarter"), "body_disp", [0.0, 1.0])


def test_table2_rows():
    rows = table2()
    assert len(rows) == 2 + 4 + 4 + 7
    assert {"model", "mode", "damped_hz", "paper_hz", "rel_diff"} <= set(rows[0])
