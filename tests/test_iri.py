import control
import numpy as np
import pytest

from roadss.road import generate_road, iri
from roadss.road.roughness import IRI_SPEED, golden_car_matrices, interval_iri


def _golden_rel_response(freq_hz):
    """Closed form: (z_s - z_u) per metre of road elevation at ``freq_hz``."""
    A, B = golden_car_matrices()
    sys = control.ss(A, B, [[1.0, 0.0, -1.0, 0.0]], [[0.0]])
    return sys(2j * np.pi * freq_hz)


@pytest.mark.parametrize("wavelength", [1.0, 2.5, 8.0, 20.0])
def test_sinusoid_matches_closed_form_steady_state(wavelength):
    # Steady state: |z_s' - z_u'| = |H_rel(j w)| (2 pi a / lambda) |sinc| |sin|, mean |sin| = 2/pi;
    # the 250 mm moving average multiplies by sin(pi b / lambda) / (pi b / lambda).
    dx, a = 0.01, 0.002
    x = np.arange(0, 600.0, dx)
    y = a * np.sin(2 * np.pi * x / wavelength)
    res = iri(y, dx, segment_length=40.0)
    late = [s["iri"] for s in res.segments[5:]]  # the golden car's transient dies within 200 m
    sinc = np.sin(np.pi * 0.25 / wavelength) / (np.pi * 0.25 / wavelength)
    h = abs(_golden_rel_response(IRI_SPEED / wavelength))
    expected = 1000 * (2 / np.pi) * h * (2 * np.pi * a / wavelength) * abs(sinc)
    # each 40 m segment holds whole periods of these wavelengths; 0.5 % covers the
    # 1 cm sampling of |sin| and any residual transient
    np.testing.assert_allclose(late, expected, rtol=5e-3)


def test_independent_continuous_time_formulation():
    # Elevation-driven golden car (python-control, input linear between samples) on the
    # 250 mm box-averaged profile, started on the initial grade: IRI = mean |z_s_dot - z_u_dot| / v.
    dx = 0.05
    p = generate_road("C", 400.0, dx, random_state=3)
    k = int(round(0.25 / dx))
    smooth = np.convolve(p.elevation, np.ones(k) / k, mode="valid")
    A, B = golden_car_matrices()
    sys = control.ss(A, B, np.eye(4), np.zeros((4, 1)))
    t = np.arange(smooth.size) * dx / IRI_SPEED
    n_init = int(round(11.0 / dx))
    s0 = (p.elevation[n_init] - p.elevation[0]) / (n_init * dx)
    x0 = [smooth[0], s0 * IRI_SPEED, smooth[0], s0 * IRI_SPEED]
    states = control.forced_response(sys, t, smooth, initial_state=x0).states
    rel = np.abs(states[1] - states[3]) / IRI_SPEED
    ours = iri(p.elevation, dx).iri
    assert ours == pytest.approx(1000 * rel[:-1].mean(), rel=1e-6)


def test_offset_grade_and_scaling():
    dx = 0.1
    p = generate_road("D", 500.0, dx, random_state=9)
    base = iri(p.elevation, dx).iri
    assert iri(p.elevation + 3.0, dx).iri == pytest.approx(base, rel=1e-12)
    assert iri(p.elevation + 0.02 * p.distance, dx).iri == pytest.approx(base, rel=1e-9)
    assert iri(2.5 * p.elevation, dx).iri == pytest.approx(2.5 * base, rel=1e-12)
    assert iri(0.02 * p.distance, dx).iri == pytest.approx(0.0, abs=1e-9)  # a pure grade is smooth


def test_segments_and_levels():
    p = generate_road("B", 1000.0, 0.05, random_state=2)
    res = iri(p.elevation, 0.05, segment_length=100.0)
    assert len(res.segments) == 10
    # 20001 samples give 19996 slopes over the 250 mm base (5 samples): 999.8 m of IRI track
    assert res.segments[0]["start"] == 0.0 and res.segments[-1]["end"] == pytest.approx(999.8)
    assert np.mean([s["iri"] for s in res.segments]) == pytest.approx(res.iri, rel=0.01)
    # IRI grows as sqrt(Gd(n0)): one ISO class up doubles it
    q = generate_road("C", 1000.0, 0.05, random_state=2)
    assert iri(q.elevation, 0.05).iri == pytest.approx(2 * res.iri, rel=1e-9)
    with pytest.raises(ValueError, match="dx"):
        iri(p.elevation, 0.0)
    # ASTM E1926 starts the golden car on the first 11 m: a 10 m profile has no IRI
    with pytest.raises(ValueError, match="covers 10 m; the IRI needs more than the 11 m"):
        iri(p.elevation[:201], 0.05)
    assert iri(p.elevation[:241], 0.05).iri > 0  # 12 m


@pytest.mark.parametrize("seed", [1, 2])
def test_interval_iri_is_the_continuous_run_cut_at_the_edges(seed):
    # Two formulations of the same run: iri()'s own 100 m segments, and the run over the
    # profile up to an edge (a causal run: a prefix's run is the whole run's start), differenced.
    rng = np.random.default_rng(seed)
    dx = 0.05
    z = np.cumsum(rng.normal(0.0, 1e-3, 12000))
    edges = np.array([0.0, 100.0, 200.0, 300.0, 450.0])
    got = interval_iri(z, dx, edges)
    whole = iri(z, dx=dx, segment_length=100.0).segments
    np.testing.assert_allclose(got[:3], [s["iri"] for s in whole[:3]], rtol=1e-12)
    n = np.round(edges / dx).astype(int)
    prefix = [0.0] + [iri(z[: m + 5], dx=dx).iri * (m * dx) for m in n[1:]]  # k = 5 samples
    np.testing.assert_allclose(got, np.diff(prefix) / np.diff(edges), rtol=1e-9)
    with pytest.raises(ValueError, match="edges"):
        interval_iri(z, dx, [0.0, 700.0])
