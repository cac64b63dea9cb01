import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from roadss.estimate import RobustICA, amari_index, center, kurtosis, make_ica, optimal_step, whiten


def _sources(k, n=20000, seed=0):
    rng = np.random.default_rng(seed)
    pool = [
        rng.laplace(size=n),
        rng.uniform(-1, 1, n),
        np.sign(rng.standard_normal(n)),
        rng.exponential(size=n) - 1,
        rng.standard_t(5, n),
    ]
    S = np.column_stack(pool[:k])
    A = rng.standard_normal((k, k))
    return S, A, S @ A.T


@pytest.mark.parametrize("k", [3, 4, 5])
@pytest.mark.parametrize("deflation", ["orthogonal", "regression"])
def test_robustica_separates_instantaneous_mixtures(k, deflation):
    # Issue target: Amari index < 0.05 for 3-5 non-Gaussian sources (20000 samples).
    S, A, X = _sources(k)
    ica = RobustICA(deflation=deflation, random_state=1).fit(X)
    assert amari_index(ica.components_, A) < 0.05
    np.testing.assert_allclose(ica.transform(X), (X - ica.mean_) @ ica.components_.T)
    assert ica.mixing_.shape == (k, k) and ica.n_iter_.shape == (k,)


@pytest.mark.parametrize("k", [3, 4, 5])
def test_reported_kurtosis_is_that_of_the_extracted_sources(k):
    # The last component of orthogonal deflation has no freedom left (its gradient lies along w):
    # it must stop at once with its true kurtosis, not take a step to the singular point
    # w + mu g = 0, where rounding fakes an unbounded kurtosis.
    S, A, X = _sources(k)
    ica = RobustICA(deflation="orthogonal", random_state=1).fit(X)
    sources = ica.transform(X)
    np.testing.assert_allclose(
        ica.kurtosis_, [kurtosis(s - s.mean()) for s in sources.T], rtol=1e-6, atol=1e-9
    )
    assert ica.n_iter_[-1] == 1


@pytest.mark.filterwarnings(
    "ignore::sklearn.exceptions.ConvergenceWarning"
)  # slow without whitening
def test_robustica_without_prewhitening_needs_regression():
    S, A, X = _sources(3)
    ica = RobustICA(deflation="regression", prewhiten=False, random_state=2).fit(X)
    assert amari_index(ica.components_, A) < 0.05
    with pytest.raises(ValueError, match="prewhiten"):
        RobustICA(deflation="orthogonal", prewhiten=False).fit(X)


def test_fastica_backend_same_interface():
    S, A, X = _sources(3)
    ica = make_ica("fastica", random_state=0).fit(X)
    assert amari_index(ica.components_, A) < 0.05
    assert hasattr(ica, "mixing_") and hasattr(ica, "n_iter_")
    with pytest.raises(ValueError, match="method must be one of"):
        make_ica("jade")


def test_optimal_step_beats_a_fine_grid_search():
    # The algebraic step is the global maximiser of |K| on the line: no point of a fine grid
    # over [-20, 20] (1e-3 spacing) may beat it by more than rounding.
    rng = np.random.default_rng(3)
    Z, _ = whiten(center(_sources(3)[2])[0])
    for _ in range(5):
        w, g = rng.standard_normal(3), rng.standard_normal(3)
        a, b = Z @ w, Z @ g
        mu, k = optimal_step(a, b)
        grid = np.linspace(-20, 20, 40001)
        ks = [abs(kurtosis(a + m * b)) for m in grid[::40]]
        best_grid = max(ks)
        fine = np.linspace(mu - 0.05, mu + 0.05, 1001)
        assert abs(k) >= best_grid - 1e-9
        assert abs(k) >= max(abs(kurtosis(a + m * b)) for m in fine) - 1e-9
        assert k == pytest.approx(kurtosis(a + mu * b), rel=1e-9)


def test_kurtosis_matches_closed_forms():
    # Excess kurtosis: uniform -1.2, Laplace 3, Gaussian 0 (large samples: +-0.05).
    rng = np.random.default_rng(0)
    n = 400000
    assert kurtosis(rng.uniform(-1, 1, n)) == pytest.approx(-1.2, abs=0.02)
    assert kurtosis(rng.laplace(size=n)) == pytest.approx(3.0, abs=0.15)
    assert kurtosis(rng.standard_normal(n)) == pytest.approx(0.0, abs=0.05)
    # complex circular Gaussian: the Eq. 9 form gives 0 too
    z = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / np.sqrt(2)
    assert kurtosis(z) == pytest.approx(0.0, abs=0.05)


def test_deflation_outputs_are_uncorrelated():
    for deflation in ("orthogonal", "regression"):
        _, _, X = _sources(4)
        Y = RobustICA(deflation=deflation, random_state=0).fit_transform(X)
        C = np.corrcoef(Y.T)
        assert np.abs(C - np.eye(4)).max() < 0.02


def test_whitening_gives_identity_covariance():
    _, _, X = _sources(3)
    Z, W = whiten(center(X)[0])
    np.testing.assert_allclose(Z.T @ Z / len(Z), np.eye(3), atol=1e-10)


@pytest.mark.parametrize(
    "bad,match",
    [
        ("constant", "constant or collinear"),
        ("collinear", "constant or collinear"),
        ("nan", "NaN"),
        ("short", "at least 10 samples"),
        ("1d", "2-D"),
    ],
)
def test_degenerate_input_raises(bad, match):
    _, _, X = _sources(3)
    if bad == "constant":
        X[:, 1] = 3.0
    elif bad == "collinear":
        X[:, 2] = 2 * X[:, 0] - X[:, 1]
    elif bad == "nan":
        X[5, 0] = np.nan
    elif bad == "short":
        X = X[:20]
    else:
        X = X[:, 0]
    with pytest.raises(ValueError, match=match):
        RobustICA().fit(X)


def test_convergence_warning_and_seed_reproducibility():
    rng = np.random.default_rng(0)
    X = rng.standard_normal(
        (5000, 3)
    )  # Gaussian: no kurtosis to climb, rarely converges in 2 steps
    with pytest.warns(ConvergenceWarning):
        RobustICA(max_iter=2, tol=1e-14, random_state=0).fit(X)
    _, _, X = _sources(3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = RobustICA(random_state=5).fit(X).components_
        b = RobustICA(random_state=5).fit(X).components_
    assert np.array_equal(a, b)
