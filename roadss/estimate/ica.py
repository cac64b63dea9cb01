"""Independent component analysis: centering, whitening, RobustICA, and FastICA as a backend.

Centering and EVD whitening are the paper's Eqs. 6-7; RobustICA (Zarzoso & Comon 2010) takes
the exact optimal step size; scikit-learn's FastICA is the other backend.

Data follow scikit-learn's layout here: ``X`` has shape (n_samples, n_features).
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.decomposition import FastICA
from sklearn.exceptions import ConvergenceWarning

__all__ = [
    "center",
    "whiten",
    "kurtosis",
    "optimal_step",
    "RobustICA",
    "make_ica",
    "amari_index",
    "ICA_METHODS",
]

ICA_METHODS = ("robustica", "fastica")


def _check_data(X) -> np.ndarray:
    try:
        X = np.array(X, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"X must be a numeric array: {exc}") from None
    if X.ndim != 2:
        raise ValueError(f"X must be 2-D (n_samples, n_features), got shape {X.shape}")
    if X.shape[0] < 10 * max(X.shape[1], 1):
        raise ValueError(f"X must hold at least 10 samples per feature, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X contains NaN or infinite values")
    return X


def center(X):
    """Subtract the mean of each feature.

    Parameters
    ----------
    X : array_like, shape (n_samples, n_features)
        Data.

    Returns
    -------
    Xc : ndarray, shape (n_samples, n_features)
        Centred data.
    mean : ndarray, shape (n_features,)
        The means removed.
    """
    X = np.asarray(X, dtype=float)
    mean = X.mean(axis=0)
    return X - mean, mean


def whiten(X, rtol: float = 1e-10):
    """EVD whitening of centred data: E{x x^T} = E D E^T, whitened = X E D^-1/2 E^T (Eq. 7).

    Parameters
    ----------
    X : array_like, shape (n_samples, n_features)
        Centred data.
    rtol : float
        Eigenvalues below ``rtol`` times the largest mean collinear (or constant) features and
        raise ``ValueError``.

    Returns
    -------
    Z : ndarray, shape (n_samples, n_features)
        Whitened data (identity covariance).
    W : ndarray, shape (n_features, n_features)
        Whitening matrix, ``Z = X @ W.T``.
    """
    X = np.asarray(X, dtype=float)
    cov = X.T @ X / X.shape[0]
    d, E = np.linalg.eigh(cov)
    if d.max() <= 0 or d.min() <= rtol * d.max():
        raise ValueError(
            f"X has constant or collinear features (covariance eigenvalues {d}); "
            "remove redundant channels"
        )
    W = E @ np.diag(d**-0.5) @ E.T
    return X @ W.T, W


def kurtosis(y) -> float:
    """Normalised fourth-order cumulant ``(E|y|^4 - 2 E^2|y|^2 - |E y^2|^2) / E^2|y|^2`` (Eq. 9).

    Parameters
    ----------
    y : array_like, shape (n,)
        Zero-mean signal (real or complex).

    Returns
    -------
    float
        The kurtosis (0 for a Gaussian signal).
    """
    y = np.asarray(y)
    p2 = np.mean(np.abs(y) ** 2)
    return float((np.mean(np.abs(y) ** 4) - 2 * p2**2 - np.abs(np.mean(y * y)) ** 2) / p2**2)


def _line_coefficients(a: np.ndarray, b: np.ndarray, a2: np.ndarray = None):
    """Polynomials in mu of E y^4 (degree 4) and E y^2 (degree 2) for y = a + mu b (real);
    ``a2`` is ``a * a`` when the caller has it."""
    a2 = a * a if a2 is None else a2
    b2, ab = b * b, a * b
    m4 = (
        np.array(
            [
                np.dot(b2, b2),
                4 * np.dot(ab, b2),
                6 * np.dot(a2, b2),
                4 * np.dot(a2, ab),
                np.dot(a2, a2),
            ]
        )
        / a.size
    )
    m2 = np.array([b2.sum(), 2 * ab.sum(), a2.sum()]) / a.size
    return m4, m2  # highest power first (numpy.polyval order)


def optimal_step(a, b):
    """The step mu maximising ``abs(kurtosis(a + mu b))`` over the whole line, found algebraically.

    For real signals K(mu) = P(mu) / Q(mu)^2 - 3 with P quartic and Q quadratic; dK/dmu = 0
    reduces to the quartic P' Q - 2 P Q' = 0 (the quintic terms cancel), whose real roots are
    the candidates; the one with the largest ``abs(K)`` wins.

    Parameters
    ----------
    a : array_like, shape (n,)
        Current output w^T z.
    b : array_like, shape (n,)
        Output along the search direction g^T z.

    Returns
    -------
    mu : float
        Best step.
    k : float
        Kurtosis at that step.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    return _best_step(*_line_coefficients(a, b))


def _best_step(P, Q):
    """``optimal_step`` from the line's polynomials (``_line_coefficients``)."""
    num = np.polysub(np.polymul(np.polyder(P), Q), 2 * np.polymul(P, np.polyder(Q)))
    num = np.trim_zeros(num[1:] if abs(num[0]) < 1e-12 * np.abs(num).max() else num, "f")
    roots = np.roots(num) if num.size > 1 else np.array([])
    cands = np.concatenate(
        [roots[np.abs(roots.imag) < 1e-9 * (1 + np.abs(roots.real))].real, [0.0]]
    )
    ks = np.polyval(P, cands) / np.polyval(Q, cands) ** 2 - 3.0
    best = int(np.argmax(np.abs(ks)))
    return float(cands[best]), float(ks[best])


class RobustICA(TransformerMixin, BaseEstimator):
    """RobustICA: deflationary kurtosis maximisation with the globally optimal step on each line.

    Parameters
    ----------
    n_components : int, optional
        Number of components (default: all features).
    deflation : {"orthogonal", "regression"}
        ``"orthogonal"``: each new extracting vector is projected orthogonally to the previous
        ones (needs ``prewhiten=True``). ``"regression"``: the extracted source's least-squares
        contribution is subtracted from the observations (works without prewhitening).
    prewhiten : bool
        Centre and whiten (EVD, Eqs. 6-7) before extraction.
    max_iter : int
        Iterations per component.
    tol : float
        Convergence when ``1 - abs(w_new . w_old) < tol``.
    random_state : int, numpy.random.Generator or None
        Seed of the initial extracting vectors.

    Attributes
    ----------
    components_ : ndarray, shape (n_components, n_features)
        Unmixing matrix in the original space: ``sources = (X - mean_) @ components_.T``.
    mixing_ : ndarray, shape (n_features, n_components)
        Least-squares mixing matrix: ``X - mean_ ~ sources @ mixing_.T``.
    mean_ : ndarray, shape (n_features,)
        Feature means.
    whitening_ : ndarray, shape (n_features, n_features) or None
        Whitening matrix when ``prewhiten``.
    kurtosis_ : ndarray, shape (n_components,)
        Kurtosis of each extracted source.
    n_iter_ : ndarray of int, shape (n_components,)
        Iterations used per component.
    """

    def __init__(
        self,
        n_components=None,
        deflation="orthogonal",
        prewhiten=True,
        max_iter=200,
        tol=1e-8,
        random_state=None,
    ):
        self.n_components = n_components
        self.deflation = deflation
        self.prewhiten = prewhiten
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state

    def _check_params(self, n_features):
        if self.deflation not in ("orthogonal", "regression"):
            raise ValueError(
                f"deflation must be 'orthogonal' or 'regression', got {self.deflation!r}"
            )
        if self.deflation == "orthogonal" and not self.prewhiten:
            raise ValueError(
                "deflation='orthogonal' needs prewhiten=True; use deflation='regression'"
            )
        k = n_features if self.n_components is None else self.n_components
        if not isinstance(k, (int, np.integer)) or not 1 <= k <= n_features:
            raise ValueError(
                f"n_components must be an int in 1..{n_features}, got {self.n_components!r}"
            )
        if not (isinstance(self.max_iter, (int, np.integer)) and self.max_iter >= 1):
            raise ValueError(f"max_iter must be a positive int, got {self.max_iter!r}")
        return int(k)

    def fit(self, X, y=None):
        """Estimate the unmixing matrix.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features)
            Observations.
        y : None
            Ignored (scikit-learn convention).

        Returns
        -------
        RobustICA
            ``self``, fitted.
        """
        X = _check_data(X)
        k = self._check_params(X.shape[1])
        rng = np.random.default_rng(self.random_state)
        Xc, self.mean_ = center(X)
        if self.prewhiten:
            Z, self.whitening_ = whiten(Xc)
        else:
            if np.linalg.matrix_rank(Xc[: min(len(Xc), 5000)]) < X.shape[1]:
                raise ValueError("X has constant or collinear features; remove redundant channels")
            Z, self.whitening_ = Xc, None
        n, p = Z.shape
        residual = Z  # regression deflation replaces it, never changes it in place
        W = np.zeros((k, p))  # extracting vectors in Z space
        sources = np.zeros((n, k))
        kurt = np.zeros(k)
        n_iter = np.zeros(k, dtype=int)
        for i in range(k):
            w = rng.standard_normal(p)
            w = self._project(w, W[:i])
            w /= np.linalg.norm(w)
            converged = False
            for it in range(1, self.max_iter + 1):  # noqa: B007 (it counts the iterations, read below)
                y_ = residual @ w
                y2 = y_ * y_
                p2 = y2.sum() / n
                p4 = np.dot(y2, y2) / n
                g = (
                    4 * (residual.T @ (y2 * y_) / n) / p2**2
                    - 4 * p4 * (residual.T @ y_ / n) / p2**3
                )
                g = self._project(g, W[:i])  # search inside the orthogonal complement
                # Only g's part tangent to the sphere at w moves w: the line w + mu g, normalised,
                # reaches the same directions, without the singular step that sends w + mu g to 0
                # (where rounding fakes an unbounded kurtosis).
                g = g - np.dot(g, w) * w
                if np.linalg.norm(g) <= 1e-12 * np.linalg.norm(w):  # stationary: w cannot improve
                    kurt[i], change, converged = kurtosis(y_), 0.0, True
                    break
                mu, kurt[i] = _best_step(*_line_coefficients(y_, residual @ g, y2))
                w_new = self._project(w + mu * g, W[:i])
                w_new /= np.linalg.norm(w_new)
                change = 1.0 - abs(np.dot(w_new, w))
                w = w_new
                if change < self.tol:
                    converged = True
                    break
            n_iter[i] = it
            if not converged:
                warnings.warn(
                    f"RobustICA component {i} did not converge in {self.max_iter} iterations "
                    f"(last change {change:.2e} > tol {self.tol:g})",
                    ConvergenceWarning,
                    stacklevel=2,
                )
            s = residual @ w
            W[i], sources[:, i] = w, s
            if self.deflation == "regression":
                h = residual.T @ s / np.dot(s, s)
                residual = residual - np.outer(s, h)
        # Unmixing in the original space: sources = Xc @ components_.T
        if self.deflation == "orthogonal":
            unmix = W @ self.whitening_
        else:
            unmix = np.linalg.lstsq(Xc, sources, rcond=None)[0].T
        self.components_ = unmix
        # least squares by its normal equations: the sources are uncorrelated, so S^T S is
        # well conditioned (a QR of the n x k sources costs several times more:
        # docs/performance.rst)
        self.mixing_ = np.linalg.solve(sources.T @ sources, sources.T @ Xc).T
        self.kurtosis_ = kurt
        self.n_iter_ = n_iter
        return self

    def _project(self, w, previous):
        if self.deflation == "orthogonal" and len(previous):
            w = w - previous.T @ (previous @ w)
        return w

    def transform(self, X):
        """Sources of new observations.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features)
            Observations.

        Returns
        -------
        ndarray, shape (n_samples, n_components)
            The sources.
        """
        X = np.asarray(X, dtype=float)
        return (X - self.mean_) @ self.components_.T


def make_ica(method: str = "robustica", n_components=None, random_state=None, **kwargs):
    """An ICA estimator by name, with the scikit-learn interface.

    Both have ``fit``, ``transform``, ``components_``, ``mixing_`` and ``n_iter_``.

    Parameters
    ----------
    method : {"robustica", "fastica"}
        :class:`RobustICA` or ``sklearn.decomposition.FastICA`` (unit-variance whitening, logcosh).
    n_components : int, optional
        Number of components.
    random_state : int or None
        Seed.
    **kwargs
        Passed to the estimator.

    Returns
    -------
    RobustICA or sklearn.decomposition.FastICA
        The unfitted estimator.
    """
    if method == "robustica":
        return RobustICA(n_components=n_components, random_state=random_state, **kwargs)
    if method == "fastica":
        kwargs.setdefault("whiten", "unit-variance")
        kwargs.setdefault("max_iter", 1000)
        kwargs.setdefault("tol", 1e-6)
        return FastICA(n_components=n_components, random_state=random_state, **kwargs)
    raise ValueError(f"method must be one of {', '.join(ICA_METHODS)}; got {method!r}")


def amari_index(W, A) -> float:
    """Amari performance index of P = W A, normalised to [0, 1] (0: perfect separation).

    Parameters
    ----------
    W : array_like, shape (k, p)
        Estimated unmixing matrix.
    A : array_like, shape (p, k)
        True mixing matrix.

    Returns
    -------
    float
        The index, in [0, 1].
    """
    P = np.abs(np.asarray(W) @ np.asarray(A))
    k = P.shape[0]
    rows = (P / P.max(axis=1, keepdims=True)).sum(axis=1) - 1
    cols = (P / P.max(axis=0, keepdims=True)).sum(axis=0) - 1
    return float((rows.sum() + cols.sum()) / (2 * k * (k - 1)))
