import numpy as np
import pytest

from roadss.road import (
    ROAD_CLASSES,
    RoadProfile,
    class_bounds,
    class_from_gd,
    class_gd_n0,
    classify_road,
    generate_road,
    generate_shaping,
    iso_psd,
    paper_excitation,
    reduced_inputs,
    road_psd,
    shaping_filter,
    wheel_inputs,
)


def test_class_table_and_bounds():
    # Source: ISO 8608 geometric means Gd(n0) in 1e-6 m^3, bounds at the neighbours' geometric
    # means.
    assert [class_gd_n0(c) * 1e6 for c in ROAD_CLASSES] == pytest.approx(
        [16, 64, 256, 1024, 4096, 16384, 65536, 262144]
    )
    assert class_bounds("A") == (0.0, pytest.approx(32e-6))
    assert class_bounds("B") == (pytest.approx(32e-6), pytest.approx(128e-6))
    assert class_bounds("H")[1] == np.inf
    assert [class_gd_n0(c, "paper") * 1e6 for c in "ABCDE"] == pytest.approx(
        [4, 16, 64, 256, 1024]
    )  # paper Table 1
    assert (
        class_from_gd(31e-6) == "A" and class_from_gd(33e-6) == "B" and class_from_gd(1e-3) == "D"
    )
    with pytest.raises(ValueError, match="road_class must be one of"):
        class_gd_n0("F", "paper")
    with pytest.raises(ValueError, match="convention"):
        class_gd_n0("A", "astm")


@pytest.mark.parametrize("method", ["spectral", "shaping"])
@pytest.mark.parametrize("road_class", ROAD_CLASSES)
def test_generated_psd_matches_iso_and_class_fit_recovers_class(method, road_class):
    # Welch PSD against Gd(n) = Gd(n0) (n/n0)^-2 over 0.05-2.83 cycles/m (above the shaping
    # filter's 0.011 cut-off by 4.5x, so its 1/(1 + (n_low/n)^2) roll-off costs < 5 %). 20 %
    # is the tolerance; Welch over 2 km with 100 m segments has ~5 % scatter per bin, the
    # band mean much less.
    profile = generate_road(road_class, 2000.0, 0.05, random_state=7, method=method)
    n, g = road_psd(profile.elevation, profile.dx)
    sel = (n >= 0.05) & (n <= 2.83)
    ratio = g[sel] / iso_psd(n[sel], class_gd_n0(road_class))
    assert abs(np.mean(ratio) - 1) < 0.2
    fit = classify_road(profile.elevation, profile.dx)
    assert fit.road_class == road_class
    assert abs(fit.gd_n0 / class_gd_n0(road_class) - 1) < 0.2
    assert abs(fit.waviness - 2) < 0.15


def test_psd_estimate_is_leakage_free_up_to_nyquist():
    # Spectral synthesis is exact up to the Nyquist frequency, and road_psd (slope-based Welch)
    # must show it within 5 %: a direct Welch estimate leaks ~10x too much power at 8-10
    # cycles/m for an n^-2 spectrum with a Hann window. The exactly sampled shaping filter
    # aliases there (its samples' PSD is ~2x the continuous one near Nyquist, by design).
    p = generate_road("C", 2000.0, 0.05, random_state=7, method="spectral")
    n, g = road_psd(p.elevation, p.dx)
    for lo, hi in ((1.0, 4.0), (4.0, 8.0), (8.0, 9.9)):
        sel = (n >= lo) & (n < hi)
        assert abs(np.mean(g[sel] / iso_psd(n[sel], class_gd_n0("C"))) - 1) < 0.05


def test_paper_literal_filter_level():
    # The paper's Eq. 10 taken literally has PSD Sg / (4 pi^2 (n^2 + 0.1^2)): at n >> 0.1 that is
    # 1 / (2 pi n0)^2 = 2.533 times ISO for the same Sg. Check at 0.5-2.83 cycles/m where the
    # (1 + (0.1/n)^2) factor is below 4 %.
    p = generate_road("C", 4000.0, 0.05, random_state=3, method="shaping-paper")
    n, g = road_psd(p.elevation, p.dx)
    sel = (n >= 0.5) & (n <= 2.83)
    expected = class_gd_n0("C") / (4 * np.pi**2 * (n[sel] ** 2 + 0.01))
    assert abs(np.mean(g[sel] / expected) - 1) < 0.1


def test_shaping_filter_is_python_control_system_with_iso_gain():
    sys = shaping_filter(256e-6, 20.0)
    assert sys.input_labels == ["noise"] and sys.output_labels == ["road"]
    # |H(j 2 pi f)|^2 (one-sided unit noise) equals the temporal ISO PSD Gd(f/v)/v times the
    # cut-off factor 1 / (1 + (n_low/n)^2), n = f/v.
    f = 5.0
    h = sys(2j * np.pi * f)
    expected = iso_psd(f / 20.0, 256e-6) / 20.0 / (1 + (0.011 / 0.25) ** 2)
    assert abs(h) ** 2 == pytest.approx(expected, rel=1e-3)


def test_same_seed_same_bytes_and_different_seed_differs():
    for method in ("spectral", "shaping"):
        a = generate_road("B", 200.0, 0.1, random_state=42, method=method)
        b = generate_road("B", 200.0, 0.1, random_state=42, method=method)
        c = generate_road("B", 200.0, 0.1, random_state=43, method=method)
        assert a.elevation.tobytes() == b.elevation.tobytes()
        assert not np.allclose(a.elevation, c.elevation)


def test_generator_input_errors():
    with pytest.raises(ValueError, match="dx"):
        generate_road("A", 100.0, 0.0)
    with pytest.raises(ValueError, match="length"):
        generate_road("A", -5.0, 0.1)
    with pytest.raises(ValueError, match="method"):
        generate_road("A", 100.0, 0.1, method="fractal")
    with pytest.raises(ValueError, match="NaN"):
        classify_road(np.full(1000, np.nan), 0.1)


def test_rear_input_is_front_input_delayed_by_wheelbase_over_speed():
    # Exact fractional delay. On a sinusoidal track (wavelength 5 m, dx = 1 cm), the rear input
    # must be the front input wheelbase/v later; linear interpolation in distance errs by at most
    # (2 pi dx / lambda)^2 / 8 = 1.97e-5 of the amplitude (2e-5 allowed: 1.96e-5 measured).
    x = np.arange(0, 200.0, 0.01)
    track = RoadProfile(x, np.sin(2 * np.pi * x / 5.0))
    exc = wheel_inputs(track, track, speed=15.0, wheelbase=2.87, fs=400.0)
    delay = 2.87 / 15.0  # 76.53 samples: not an integer number of samples
    assert abs(delay * 400 - round(delay * 400)) > 0.1
    t = exc.time
    np.testing.assert_allclose(
        exc.inputs[0], np.sin(2 * np.pi * (2.87 + 15.0 * t) / 5.0), atol=2e-5
    )
    np.testing.assert_allclose(
        exc.inputs[2], np.sin(2 * np.pi * (2.87 + 15.0 * (t - delay)) / 5.0), atol=2e-5
    )


def test_paper_excitation_reads_both_tracks():
    exc = paper_excitation("C", speed=15.0, duration=10.0, fs=400.0, random_state=1)
    # the rear reads the profile exactly at the front's position minus the wheelbase
    # ((x + L) - L differs from x by rounding, ~1e-14 m)
    np.testing.assert_allclose(
        exc.inputs[3],
        np.interp(exc.distance - exc.wheelbase, exc.right.distance, exc.right.elevation),
        rtol=0,
        atol=1e-12,
    )
    np.testing.assert_array_equal(
        exc.inputs[0], np.interp(exc.distance, exc.left.distance, exc.left.elevation)
    )
    # right and left tracks are two realisations from independent child streams of the seed
    right_seed, left_seed = np.random.default_rng(1).spawn(2)
    length = exc.right.distance[-1]
    np.testing.assert_array_equal(
        exc.right.elevation, generate_road("C", length, 0.02, right_seed).elevation
    )
    np.testing.assert_array_equal(
        exc.left.elevation, generate_road("C", length, 0.02, left_seed).elevation
    )
    assert not np.allclose(exc.left.elevation, exc.right.elevation)


def test_wheel_inputs_errors_and_reduced_inputs():
    p = RoadProfile(np.arange(100) * 0.1, np.zeros(100))
    with pytest.raises(ValueError, match="duration"):
        wheel_inputs(p, p, 100.0, 10.0, 2.0, duration=5.0)
    with pytest.raises(ValueError, match="speed"):
        wheel_inputs(p, p, 100.0, 0.0, 2.0)
    u = np.arange(8.0).reshape(4, 2)
    np.testing.assert_allclose(reduced_inputs(u, "quarter"), [[3.0, 4.0]])
    np.testing.assert_allclose(reduced_inputs(u, "pitch"), [[1.0, 2.0], [5.0, 6.0]])
    np.testing.assert_allclose(reduced_inputs(u, "roll"), [[2.0, 3.0], [4.0, 5.0]])  # left = fl, rl


def test_profile_csv_round_trip(tmp_path):
    p = generate_road("D", 100.0, 0.05, random_state=1)
    p.to_csv(tmp_path / "r.csv")
    q = RoadProfile.from_csv(tmp_path / "r.csv")
    np.testing.assert_allclose(q.elevation, p.elevation, rtol=1e-8)
    (tmp_path / "other.csv").write_text(
        "distance,height\n" + "\n".join(f"{i},0" for i in range(100))
    )
    assert RoadProfile.from_csv(tmp_path / "other.csv").elevation.size == 100  # the first column
    with pytest.raises(ValueError, match="lacks column 'elevation'; its elevation columns: height"):
        RoadProfile.from_csv(tmp_path / "other.csv", column="elevation")


def test_profile_csv_named_column_and_resampling(tmp_path):
    d = np.cumsum(np.r_[0.0, np.linspace(0.04, 0.08, 199)])  # an estimate at varying speed
    rows = "\n".join(f"{i * 0.01},{x:.10g},{np.sin(x):.10g}" for i, x in enumerate(d))
    (tmp_path / "est.csv").write_text("time,distance,road_fl\n" + rows + "\n")
    with pytest.raises(ValueError, match="uniform step.*--resample"):
        RoadProfile.from_csv(tmp_path / "est.csv", column="road_fl")
    p = RoadProfile.from_csv(tmp_path / "est.csv", column="road_fl", resample=True)
    assert p.dx == pytest.approx(d[-1] / 199) and p.distance[-1] <= d[-1]
    np.testing.assert_allclose(
        p.elevation, np.sin(p.distance), atol=(0.08**2) / 8
    )  # linear interpolation
    with pytest.raises(ValueError, match="lacks column 'road_rr'"):
        RoadProfile.from_csv(tmp_path / "est.csv", column="road_rr")


def test_exact_sampling_of_shaping_filter_variance():
    # Stationary variance of y' = a y + b w with one-sided unit-PSD w is b^2 / (4 |a|).
    gd = 256e-6
    p = generate_shaping(gd, 200000.0, 0.5, random_state=0, n_low=0.05)
    a, b = -2 * np.pi * 0.05, 2 * np.pi * 0.1 * np.sqrt(gd)
    # 200 km / correlation length 1/|a| = 3.2 m: ~60000 independent samples -> var within ~2 %
    assert np.var(p.elevation) == pytest.approx(b**2 / (4 * abs(a)), rel=0.05)


def test_random_amplitudes_give_a_gaussian_process():
    """With Rayleigh amplitudes the mean square of a realisation is a sum of exponentials, one per
    harmonic, of means A_k^2 / 2 (A_k^2 = 2 Gd(n_k) dn): its mean is sum(A_k^2) / 2 and its
    coefficient of variation sqrt(sum(A_k^4)) / sum(A_k^2) (closed form). Fixed amplitudes give
    every realisation the same mean square."""
    gd, length, dx, n_seeds = class_gd_n0("C"), 200.0, 0.1, 400
    ms = np.array(
        [
            np.mean(generate_road("C", length, dx, s, amplitudes="random").elevation ** 2)
            for s in range(n_seeds)
        ]
    )
    size = int(round(length / dx)) + 1
    n = np.fft.rfftfreq(size, dx)
    inside = (n >= 0.011) & (n < 0.5 / dx)
    a2 = 2.0 * iso_psd(n[inside], gd) / (size * dx)
    cv = np.sqrt(np.sum(a2**2)) / np.sum(a2)  # 0.357 here
    # standard errors over 400 realisations: 1.8 % on the mean, 0.013 on the CV; 4 of each
    assert ms.mean() == pytest.approx(a2.sum() / 2, rel=4 * cv / np.sqrt(n_seeds))
    assert ms.std() / ms.mean() == pytest.approx(cv, abs=0.05)
    fixed = [np.mean(generate_road("C", length, dx, s).elevation ** 2) for s in range(5)]
    np.testing.assert_allclose(fixed, a2.sum() / 2, rtol=1e-9)
    # the PSD still matches ISO 8608 on average (Welch of 20 realisations, 1-10 m wavelengths)
    psds = [
        road_psd(generate_road("C", 1000.0, 0.05, s, amplitudes="random").elevation, 0.05)
        for s in range(20)
    ]
    f = psds[0][0]
    sel = (f >= 0.1) & (f <= 1.0)
    ratio = np.mean([g[sel] for _, g in psds], axis=0) / iso_psd(f[sel], gd)
    assert abs(ratio.mean() - 1) < 0.05
    with pytest.raises(ValueError, match="amplitudes must be one of fixed, random"):
        generate_road("C", 100.0, 0.1, 1, amplitudes="gaussian")
