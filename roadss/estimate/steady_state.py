"""Steady-state Kalman filter and RTS smoother, and filterpy's as the reference.

The Riccati solution, the fast LTI recurrences, and filterpy's step-by-step filter and smoother
that they are tested against.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from ..recurrence import discrete_recurrence
from .augment import AugmentedModel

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

    def filter(self, z) -> np.ndarray:
        """Filtered states x[k|k] for measurements z, shape (n, n_time), from x[-1] = 0.

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.

        Returns
        -------
        ndarray, shape (n, n_time)
            Filtered states.
        """
        z = np.asarray(z, dtype=float)
        F, H, K = self.aug.F, self.aug.H, self.K
        n = F.shape[0]
        Af = (np.eye(n) - K @ H) @ F
        return discrete_recurrence(Af, np.zeros_like(K), K, z, x0=K @ z[:, 0])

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
        import control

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
        from scipy.linalg import solve_discrete_lyapunov

        J = self.J
        P = solve_discrete_lyapunov(J, self.P_post - J @ self.P_prior @ J.T)
        return 0.5 * (P + P.T)

    def log_likelihood(self, z, x_filtered) -> float:
        """Innovation log-likelihood of the measurements under the model (steady state).

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.
        x_filtered : array_like, shape (n, n_time)
            Output of :meth:`filter`.

        Returns
        -------
        float
            Gaussian log-likelihood of the innovations.
        """
        z = np.asarray(z, dtype=float)
        prior = np.hstack([np.zeros((x_filtered.shape[0], 1)), self.aug.F @ x_filtered[:, :-1]])
        e = z - self.aug.H @ prior
        Sinv_e = np.linalg.solve(self.S, e)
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
        ``SteadyStateFilter.P_post`` makes its gain the steady-state gain from the first sample.
    smooth : bool
        Also run the RTS smoother.

    Returns
    -------
    filtered : ndarray, shape (n, n_time)
        Filtered states x[k|k].
    smoothed : ndarray, shape (n, n_time) or None
        RTS-smoothed states x[k|N] (None unless ``smooth``).
    """
    from filterpy.kalman import KalmanFilter

    n, nz = aug.F.shape[0], aug.H.shape[0]
    kf = KalmanFilter(dim_x=n, dim_z=nz)
    kf.F, kf.H, kf.Q, kf.R = aug.F, aug.H, aug.Q, np.atleast_2d(R)
    kf.x = np.zeros(n)
    kf.P = np.array(P0, dtype=float)
    means, covs, _, _ = kf.batch_filter(np.asarray(z, dtype=float).T)
    filtered = means.T
    if not smooth:
        return filtered, None
    xs, _, _, _ = kf.rts_smoother(means, covs)
    return filtered, xs.T
