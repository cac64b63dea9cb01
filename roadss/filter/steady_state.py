"""Steady-state Kalman filter and RTS smoother, and filterpy's as the reference.

The Riccati solution, the fast LTI recurrences, and filterpy's step-by-step filter and smoother
that they are tested against.

A record does not start at rest: its first state is a draw of the stationary process, of
covariance Pi (the discrete Lyapunov solution), not of the steady-state prior P that the
constant gains assume. Started at zero, the constant-gain smoother keeps the start's error in
the weakly observable states (the car's and the road's slow common heave) for the whole record.
The exact smoother needs no time-varying gains: split x[0] ~ N(0, Pi) as m + d with
d ~ N(0, P) and m ~ N(0, Pi - P). Given m the steady-state filter started at m is the exact
filter, its innovations e(m) = e(0) - H M^k m (M = F (I - K H)) are white of covariance S, so
the posterior mean of m is a least-squares fit, m = C0 (I + G C0)^-1 g with C0 = Pi - P,
G = sum_k (M^k)' H' S^-1 H M^k (a Lyapunov sum) and g = sum_k (M^k)' H' S^-1 e_k(0) (a backward
recurrence). The filter and smoother started at m give the exact posterior means
(:meth:`SteadyStateFilter.smooth_stationary`), as filterpy's time-varying filter and RTS
smoother started from Pi do. Sensor offsets and drifts (polynomials in time of unknown
coefficients) enter the innovations linearly too, and are fitted in the same least squares:
removing them first (a detrend) would remove the true mean and slope of the accelerations with
them, and their double integral would be read as a road drift.
"""

from __future__ import annotations

from functools import lru_cache

import control
import numpy as np
from scipy import linalg
from scipy.linalg import solve_discrete_lyapunov

from roadss.core.recurrence import discrete_recurrence, free_response, quadratic_sum
from roadss.filter.augment import AugmentedModel

__all__ = ["steady_state_covariance", "SteadyStateFilter", "filterpy_filter"]


def _riccati_doubling(F, H, Q, R, tol=1e-13, max_iter=200):
    """Prior covariance of the discrete Riccati equation by the structured doubling algorithm."""
    A = F.T.copy()
    G = H.T @ np.linalg.solve(R, H)
    P = Q.copy()
    for _ in range(max_iter):
        IGP = np.eye(len(F)) + G @ P
        A_new = A @ np.linalg.solve(IGP, A)
        G_new = G + A @ np.linalg.solve(IGP, G) @ A.T
        P_new = P + A.T @ P @ np.linalg.solve(IGP, A)
        if np.linalg.norm(P_new - P) <= tol * np.linalg.norm(P_new):
            return 0.5 * (P_new + P_new.T)
        A, G, P = A_new, G_new, P_new
    raise ValueError(
        "the Riccati iteration did not converge: is the model detectable from these sensors?"
    )


def steady_state_covariance(aug: AugmentedModel, R) -> np.ndarray:
    """Steady-state prior covariance P of the Kalman filter (discrete algebraic Riccati equation).

    The equation is solved on a diagonally scaled system (states by their stationary standard
    deviation, measurements by their noise), which keeps ``scipy.linalg.solve_discrete_are``
    well conditioned; if its residual is still poor, the structured doubling iteration is used.

    Parameters
    ----------
    aug : AugmentedModel
        The model.
    R : array_like, shape (n_z, n_z)
        Measurement-noise covariance.

    Returns
    -------
    ndarray, shape (n, n)
        The prior covariance, symmetric.
    """
    F, Q, H = aug.F, aug.Q, aug.H
    R = np.atleast_2d(np.asarray(R, dtype=float))
    stationary = linalg.solve_discrete_lyapunov(F, Q)
    s = np.sqrt(np.clip(np.diag(stationary), 1e-300, None))
    r = np.sqrt(np.diag(R))
    Fs = F * (1 / s)[:, None] * s[None, :]
    Qs = Q / np.outer(s, s)
    Hs = H * s[None, :] / r[:, None]
    Rs = R / np.outer(r, r)
    try:
        Ps = linalg.solve_discrete_are(Fs.T, Hs.T, Qs, Rs)
        K = Ps @ Hs.T @ np.linalg.inv(Hs @ Ps @ Hs.T + Rs)
        resid = Fs @ (Ps - K @ Hs @ Ps) @ Fs.T + Qs - Ps
        ok = np.all(np.isfinite(Ps)) and np.linalg.norm(resid) <= 1e-9 * np.linalg.norm(Ps)
    except (np.linalg.LinAlgError, ValueError):
        ok = False
    if not ok:
        Ps = _riccati_doubling(Fs, Hs, Qs, Rs)
    P = Ps * np.outer(s, s)
    return 0.5 * (P + P.T)


@lru_cache(maxsize=8)
def _trend_basis(n_time: int, degree) -> np.ndarray:
    """:meth:`SteadyStateFilter.trend_basis`, computed once per record length and degree."""
    if degree is None:
        basis = np.zeros((0, n_time))
    else:
        tau = np.linspace(-1.0, 1.0, n_time)
        basis = np.vstack([tau**k for k in range(int(degree) + 1)])
    basis.flags.writeable = False
    return basis


class SteadyStateFilter:
    """Steady-state Kalman filter and RTS smoother run as LTI recurrences (fast path).

    Parameters
    ----------
    aug : AugmentedModel
        The model.
    R : array_like, shape (n_z, n_z)
        Measurement-noise covariance.
    """

    def __init__(self, aug: AugmentedModel, R):
        self.aug = aug
        self.R = np.atleast_2d(np.asarray(R, dtype=float))
        F, H = aug.F, aug.H
        self.P_prior = steady_state_covariance(aug, self.R)
        self.S = H @ self.P_prior @ H.T + self.R
        self.K = self.P_prior @ H.T @ np.linalg.inv(self.S)
        self.P_post = self.P_prior - self.K @ H @ self.P_prior
        self.P_post = 0.5 * (self.P_post + self.P_post.T)
        self.J = self.P_post @ F.T @ np.linalg.inv(self.P_prior)
        self._start_cache = {}
        self._Sinv = np.linalg.inv(self.S)  # 5 x 5: a product beats a solve with 1e5 columns
        self._HtSinv = H.T @ self._Sinv

    def filter(self, z, prior_mean=None) -> np.ndarray:
        """Filtered states x[k|k] for measurements z, shape (n, n_time), from x[-1] = 0.

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.
        prior_mean : array_like, shape (n,), optional
            Prior mean of x[0] (default zero, the causal filter from rest).

        Returns
        -------
        ndarray, shape (n, n_time)
            Filtered states.
        """
        z = np.asarray(z, dtype=float)
        F, H, K = self.aug.F, self.aug.H, self.K
        n = F.shape[0]
        Af = (np.eye(n) - K @ H) @ F
        x0 = K @ z[:, 0]
        if prior_mean is not None:
            x0 = x0 + (np.eye(n) - K @ H) @ np.asarray(prior_mean, dtype=float)
        return discrete_recurrence(Af, np.zeros_like(K), K, z, x0=x0)

    def stationary_covariance(self) -> np.ndarray:
        """Covariance Pi of the model's stationary state, Pi = F Pi F' + Q.

        Returns
        -------
        ndarray, shape (n, n)
            Symmetric.
        """
        P = linalg.solve_discrete_lyapunov(self.aug.F, self.aug.Q)
        return 0.5 * (P + P.T)

    def _start_system(self, n_time: int, trend):
        """What the start's least squares needs besides the data, cached per record length and
        trend: M, the normal matrix A (unknowns y with m = C0 y, then the trend coefficients),
        C0 and the trend basis.

        A's blocks are sums over the record of products of two kinds of innovation responses:
        H M^k (to the start) and Psi (to each channel's trend terms, column c = (channel i,
        term j)). Both are outputs of one autonomous system, the filter's prior state p driven
        by the trend input u, with u[k+1] = u[k] + w (w constant: the drift's slope): state
        (p, u, w), p[k+1] = M p[k] + F K u[k], innovation u - H p. So A's blocks are
        X0' Q X0 for the initial states X0 of the columns and Q the sum of the squared
        output map over the record (:func:`roadss.core.recurrence.quadratic_sum`)."""
        key = (n_time, trend)
        if key in self._start_cache:
            return self._start_cache[key]
        F, H = self.aug.F, self.aug.H
        n, nz, N = F.shape[0], H.shape[0], n_time
        M = F @ (np.eye(n) - self.K @ H)
        basis = self.trend_basis(N, trend)  # (n_terms, N)
        terms = basis.shape[0]
        p = nz * terms
        d = n + nz * terms  # the state (p, u), and w for a drift
        Ad, Cd = np.zeros((d, d)), np.zeros((nz, d))
        Ad[:n, :n], Cd[:, :n] = M, -H
        if terms:
            Ad[:n, n : n + nz] = F @ self.K
            Ad[n : n + nz, n : n + nz] = Cd[:, n : n + nz] = np.eye(nz)
        if terms == 2:
            Ad[n : n + nz, n + nz :] = Ad[n + nz :, n + nz :] = np.eye(nz)
        X0 = np.zeros((d, n + p))
        X0[:n, :n] = -np.eye(n)  # output H M^k
        for i in range(nz):  # the trend terms 1 and tau = -1 + k 2 / (N - 1)
            for j in range(terms):
                c = n + i * terms + j
                X0[n + i, c] = 1.0 if j == 0 else -1.0
                if j == 1:
                    X0[n + nz + i, c] = 2.0 / (N - 1)
        blocks = X0.T @ quadratic_sum(Ad, Cd.T @ self._Sinv @ Cd, N) @ X0
        G = blocks[:n, :n]
        C0 = self.stationary_covariance() - self.P_prior
        A = np.empty((n + p, n + p))
        A[:n, :n] = np.eye(n) + G @ C0
        A[:n, n:] = blocks[:n, n:]
        A[n:, :n] = blocks[n:, :n] @ C0
        A[n:, n:] = blocks[n:, n:]
        self._start_cache = {key: (M, A, C0, basis)}  # one record length at a time
        return self._start_cache[key]

    def _innovations_of(self, M, z):
        """Innovations of the filter from rest in one recurrence on the prior mean p:
        p[k+1] = M p[k] + F K z[k], e[k] = z[k] - H p[k]."""
        F, H, K = self.aug.F, self.aug.H, self.K
        nz = H.shape[0]
        return discrete_recurrence(M, F @ K, np.zeros_like(K), z, C=-H, D=np.eye(nz))

    def _back(self, M, e, basis):
        """sum_k (M^k)' H' S^-1 e_k, by a backward recurrence; sum_k Psi_c[k]' S^-1 e_k for
        each column c of the trend ``basis`` (n_terms, n_time; :meth:`_start_system`),
        flattened (channel, term); and sum_k e_k' S^-1 e_k.

        The second by the adjoint: with w = S^-1 e and lam[j] = sum_{k > j} (M')^(k-1-j) H'
        w_k (the recurrence's state at j + 1), sum_k Psi_c[k]' w_k = sum_j u_c[j]' (w_j - K'
        F' lam[j]) for the trend input u_c of column c."""
        B = self._HtSinv
        x0 = B @ e[:, -1]
        q = self._Sinv @ e
        quadratic = float(np.einsum("ik,ik->", e, q))
        if basis.shape[0] == 0:
            start = discrete_recurrence(M.T, np.zeros_like(B), B, e, x0=x0, reverse=True, last=True)
            return start, np.zeros(0), quadratic
        FK = self.aug.F @ self.K
        y, start = discrete_recurrence(
            M.T, np.zeros_like(B), B, e, x0=x0, reverse=True, C=FK.T, final_state=True
        )
        q[:, :-1] -= y[:, 1:]
        return start, (q @ basis.T).ravel(), quadratic

    def start(self, z, trend=None, detrended=None) -> tuple:
        """The start of :meth:`smooth_stationary`: x[0]'s posterior part and the sensor trends.

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.
        trend : {None, 0, 1}
            Degree of each sensor's polynomial trend (:meth:`smooth_stationary`).
        detrended : array_like, shape (n_z, n_time), optional
            ``detrend(z, trend)``, when computed already.

        Returns
        -------
        prior_mean : ndarray, shape (n,)
            Posterior mean m of x[0]'s part that the steady-state prior leaves out (module
            docstring): the filter's prior mean.
        sensor_trend : ndarray, shape (n_z, n_time)
            The estimated trends (zeros without ``trend``).
        log_likelihood : float
            The exact marginal log-likelihood of z (restricted, with a trend), from the least
            squares' minimum: the innovations e(m) of the filter from m on z less the trends
            have sum e' S^-1 e = sum e0' S^-1 e0 - theta' g - m' C0^-1 m for the unknowns
            theta = (m, trend coefficients), g the normal equations' right-hand side and e0
            the innovations from rest (no pass over the filtered states is needed).
        """
        z = np.asarray(z, dtype=float)
        n, (nz, N) = self.aug.F.shape[0], z.shape
        M, A, C0, basis = self._start_system(N, trend)
        # the least-squares trend first, so that the fit below only corrects it: a large
        # offset (gravity in an accelerometer) would otherwise meet A's conditioning (up to
        # 1e12) through the rounding of A and of the right-hand side, two different sums
        if detrended is None:
            detrended = z - self.fit_trend(z, trend) @ basis
        e0 = self._innovations_of(M, detrended)
        rhs = np.zeros(A.shape[0])
        rhs[:n], rhs[n:], quadratic = self._back(M, e0, basis)
        sol = np.linalg.solve(A, rhs)
        y, c = sol[:n], sol[n:]
        m = C0 @ y
        _, logdet_A = np.linalg.slogdet(A)
        _, logdet_S = np.linalg.slogdet(self.S)
        # sum e(m)' S^-1 e(m) + m' y = quadratic - (m, c) . rhs
        minimum = quadratic - m @ rhs[:n] - c @ rhs[n:]
        ll = -0.5 * (minimum + N * (logdet_S + nz * np.log(2 * np.pi)) + logdet_A)
        trends = c.reshape(nz, -1) @ basis
        trends += z
        trends -= detrended
        return m, trends, float(ll)

    @classmethod
    def fit_trend(cls, z, degree) -> np.ndarray:
        """Least-squares coefficients of each channel's polynomial trend on :meth:`trend_basis`.

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Signals.
        degree : {None, 0, 1}
            Polynomial degree (None: no trend).

        Returns
        -------
        ndarray, shape (n_z, degree + 1)
            The coefficients; ``z - coefficients @ trend_basis(n_time, degree)`` is ``z``
            detrended.
        """
        z = np.atleast_2d(np.asarray(z, dtype=float))
        basis = cls.trend_basis(z.shape[1], degree)
        return np.linalg.solve(basis @ basis.T, basis @ z.T).T

    @classmethod
    def detrend(cls, z, degree=1) -> np.ndarray:
        """``z`` less each channel's least-squares polynomial trend.

        Degree 1 is ``scipy.signal.detrend(z, axis=1)``, by projections on
        :meth:`trend_basis` instead of a least-squares solve on the whole record.

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Signals.
        degree : {0, 1}
            Polynomial degree.

        Returns
        -------
        ndarray, shape (n_z, n_time)
            The detrended signals.
        """
        z = np.atleast_2d(np.asarray(z, dtype=float))
        return z - cls.fit_trend(z, degree) @ cls.trend_basis(z.shape[1], degree)

    @staticmethod
    def trend_basis(n_time: int, degree) -> np.ndarray:
        """Powers 0 .. degree of the time normalised to [-1, 1], the sensor trends' basis.

        Parameters
        ----------
        n_time : int
            Number of samples.
        degree : {None, 0, 1}
            Polynomial degree (None: no trend; 0: an offset; 1: an offset and a drift).

        Returns
        -------
        ndarray, shape (degree + 1, n_time)
            The basis (no rows for None), read-only (the same one is returned again).
        """
        if degree is not None and degree not in (0, 1):
            raise ValueError(f"trend must be None, 0 or 1, got {degree!r}")
        return _trend_basis(int(n_time), degree)

    def smooth_stationary(self, z, trend=None, smooth: bool = True, start=None) -> tuple:
        """Exact smoother for a record whose first state is a stationary draw (module docstring).

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.
        trend : {None, 0, 1}
            Each sensor also carries an unknown polynomial of this degree in time (0: an
            offset, 1: an offset and a linear drift), estimated with the states (flat prior).
        smooth : bool
            Also return the smoothed states.
        start : tuple, optional
            ``start(z, trend)``, when computed already (e.g. to use the trends meanwhile).

        Returns
        -------
        filtered : ndarray, shape (n, n_time)
            x[k|k] given x[0]'s posterior part from the whole record (not causal).
        smoothed : ndarray, shape (n, n_time) or None
            x[k|N], the exact posterior means.
        log_likelihood : float
            Exact marginal log-likelihood of z (restricted, with a trend).
        sensor_trend : ndarray, shape (n_z, n_time)
            The estimated trends (zeros without ``trend``).
        """
        z = np.asarray(z, dtype=float)
        m, trends, ll = self.start(z, trend) if start is None else start
        xf = self.filter(z - trends, m)
        xs = self.smooth(xf) if smooth else None
        return xf, xs, ll, trends

    def stationary_innovations(self, z) -> tuple:
        """Innovations and exact log-likelihood of z, a record that starts as a stationary draw.

        The innovations are e(m)[k] = e(0)[k] - H M^k m at the start's posterior mean m (module
        docstring); the log-likelihood is ``smooth_stationary(z, smooth=False)[2]``'s, from
        three recurrences instead of four (the likelihood that identification maximises).

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements (no sensor trend is fitted: detrend them first).

        Returns
        -------
        innovations : ndarray, shape (n_z, n_time)
            Their covariance is ``S`` at every sample.
        log_likelihood : float
            The exact marginal log-likelihood.
        """
        z = np.asarray(z, dtype=float)
        nz, N = z.shape
        M, A, C0, basis = self._start_system(N, None)
        e0 = self._innovations_of(M, z)
        y = np.linalg.solve(A, self._back(M, e0, basis)[0])
        m = C0 @ y
        e = e0 - free_response(M, m, N, C=self.aug.H)
        _, logdet_A = np.linalg.slogdet(A)
        _, logdet_S = np.linalg.slogdet(self.S)
        quadratic = np.einsum("ik,ik->", e, self._Sinv @ e)
        ll = -0.5 * (quadratic + N * (logdet_S + nz * np.log(2 * np.pi)) + m @ y + logdet_A)
        return e, float(ll)

    def observer(self, outputs=None):
        """The steady-state Kalman filter as a discrete python-control system, for real time.

        Input: the measurements z[k] (``aug.sensors``); state: x[k-1|k-1]; output: the chosen
        rows of x[k|k] = (I - KH) F x[k-1|k-1] + K z[k]. ``control.forced_response`` of it from
        rest equals :meth:`filter`.

        Parameters
        ----------
        outputs : sequence of int, optional
            Rows of the augmented state to output (default: the road elevations,
            ``aug.road_index``).

        Returns
        -------
        control.StateSpace
            Discrete, ``dt`` = the model's sample time, with named inputs, states and outputs.
        """
        rows = self.aug.road_index if outputs is None else np.asarray(outputs, dtype=int)
        n = self.aug.F.shape[0]
        Af = (np.eye(n) - self.K @ self.aug.H) @ self.aug.F
        names = self.aug.state_names
        return control.ss(
            Af,
            self.K,
            Af[rows],
            self.K[rows],
            dt=self.aug.dt,
            inputs=list(self.aug.sensors),
            states=[f"{s}_prev" for s in names],
            outputs=[names[i] for i in rows],
            name="kalman_road_observer",
        )

    def smooth(self, x_filtered) -> np.ndarray:
        """RTS-smoothed states x[k|N] from filtered states, shape (n, n_time).

        Parameters
        ----------
        x_filtered : array_like, shape (n, n_time)
            Output of :meth:`filter`.

        Returns
        -------
        ndarray, shape (n, n_time)
            Smoothed states.
        """
        xf = np.asarray(x_filtered, dtype=float)
        n = xf.shape[0]
        B1 = np.eye(n) - self.J @ self.aug.F
        # x_s[k] = J x_s[k+1] + (I - J F) x_f[k], x_s[N-1] = x_f[N-1]: a backward recurrence
        return discrete_recurrence(self.J, np.zeros_like(B1), B1, xf, x0=xf[:, -1], reverse=True)

    def smoothed_covariance(self) -> np.ndarray:
        """Steady-state error covariance of the smoothed states, far from the record's ends.

        P_s = P_post + J (P_s - P_prior) J^T, a discrete Lyapunov equation.

        Returns
        -------
        ndarray, shape (n, n)
            The covariance.
        """
        J = self.J
        P = solve_discrete_lyapunov(J, self.P_post - J @ self.P_prior @ J.T)
        return 0.5 * (P + P.T)

    def innovations(self, z, x_filtered, prior_mean=None) -> np.ndarray:
        """Innovations z[k] - H F x[k-1|k-1] of the filtered states (the first from the prior).

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            The measurements the filter ran on.
        x_filtered : array_like, shape (n, n_time)
            Output of :meth:`filter` (or any filtered states of the same model).
        prior_mean : array_like, shape (n,), optional
            The prior mean of x[0] (default zero).

        Returns
        -------
        ndarray, shape (n_z, n_time)
            The innovations; of covariance ``S`` once the filter has settled.
        """
        e = np.array(z, dtype=float)
        if prior_mean is not None:
            e[:, 0] -= self.aug.H @ np.asarray(prior_mean, dtype=float)
        e[:, 1:] -= (self.aug.H @ self.aug.F) @ x_filtered[:, :-1]
        return e

    def log_likelihood(self, z, x_filtered, prior_mean=None) -> float:
        """Innovation log-likelihood of the measurements under the model (steady state).

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.
        x_filtered : array_like, shape (n, n_time)
            Output of :meth:`filter`.
        prior_mean : array_like, shape (n,), optional
            The prior mean of x[0] that :meth:`filter` was given.

        Returns
        -------
        float
            Gaussian log-likelihood of the innovations.
        """
        z = np.asarray(z, dtype=float)
        n = x_filtered.shape[0]
        m = np.zeros(n) if prior_mean is None else np.asarray(prior_mean, dtype=float)
        e = self.innovations(z, x_filtered, m)
        Sinv_e = self._Sinv @ e
        _, logdet = np.linalg.slogdet(self.S)
        return float(
            -0.5
            * (
                np.einsum("ij,ij->", e, Sinv_e)
                + e.shape[1] * (logdet + e.shape[0] * np.log(2 * np.pi))
            )
        )


def filterpy_filter(aug: AugmentedModel, R, z, P0, smooth: bool = True):
    """The reference implementation: filterpy's KalmanFilter (batch_filter) and rts_smoother.

    Parameters
    ----------
    aug : AugmentedModel
        The model.
    R : array_like, shape (n_z, n_z)
        Measurement-noise covariance.
    z : array_like, shape (n_z, n_time)
        Measurements.
    P0 : array_like, shape (n, n)
        Covariance of x[-1] = 0; filterpy predicts first, so the steady-state *posterior*
        ``SteadyStateFilter.P_post`` makes its gain the steady-state gain from the first sample,
        and the stationary covariance makes x[0] a stationary draw.
    smooth : bool
        Also run the RTS smoother.

    Returns
    -------
    filtered : ndarray, shape (n, n_time)
        Filtered states x[k|k].
    smoothed : ndarray, shape (n, n_time) or None
        RTS-smoothed states x[k|N] (None unless ``smooth``).
    log_likelihood : float
        Gaussian log-likelihood of the innovations.
    """
    from filterpy.kalman import KalmanFilter  # heavy: filterpy loads only for its reference backend

    n, nz = aug.F.shape[0], aug.H.shape[0]
    z = np.asarray(z, dtype=float)
    kf = KalmanFilter(dim_x=n, dim_z=nz)
    kf.F, kf.H, kf.Q, kf.R = aug.F, aug.H, aug.Q, np.atleast_2d(R)
    kf.x = np.zeros(n)
    kf.P = np.array(P0, dtype=float)
    means, covs, means_p, covs_p = kf.batch_filter(z.T)
    e = z.T - means_p @ aug.H.T
    S = aug.H @ covs_p @ aug.H.T + kf.R
    _, logdet = np.linalg.slogdet(S)
    quadratic = np.einsum("ki,ki->", e, np.linalg.solve(S, e[..., None])[..., 0])
    log_likelihood = -0.5 * float(quadratic + logdet.sum() + e.size * np.log(2 * np.pi))
    filtered = means.T
    if not smooth:
        return filtered, None, log_likelihood
    xs, _, _, _ = kf.rts_smoother(means, covs)
    return filtered, xs.T, log_likelihood
