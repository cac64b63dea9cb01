"""Kalman filter and RTS smoother on the road-augmented vehicle model.

Each road input of the model gets an ISO 8608 shaping-filter state (the paper's Eq. 10 in its
ISO-consistent form), so the augmented state is [vehicle states; road elevations]. The
continuous model is discretised exactly for a zero-order hold, the process noise by Van Loan's
method. Two back-ends give the same estimates: filterpy's ``KalmanFilter`` and
``rts_smoother`` step by step (the reference), and a fast path that runs the steady-state filter
and smoother as linear time-invariant recurrences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, signal
from sklearn.base import BaseEstimator

from ..models import VehicleModel
from ..road.iso8608 import N0
from ..recurrence import discrete_recurrence
from ..validation import check_positive

__all__ = ["AugmentedModel", "augment", "steady_state_covariance", "SteadyStateFilter", "filterpy_filter",
           "noise_floor", "KalmanRoadEstimator"]


@dataclass(frozen=True)
class AugmentedModel:
    """Discrete road-augmented model x[k+1] = F x[k] + w[k], z[k] = H x[k] + v[k].

    Attributes
    ----------
    F : ndarray, shape (n, n)
        Transition over one sample.
    Q : ndarray, shape (n, n)
        Process-noise covariance (Van Loan, exact for white noise).
    H : ndarray, shape (n_z, n)
        Measurement matrix of the ``sensors``.
    sensors : tuple of str
        Measured outputs of the vehicle model, in the order of z.
    road_index : ndarray of int
        Rows of the augmented state holding the road elevations (the model's input order).
    state_names : tuple of str
        Names of the augmented states.
    dt : float
        Sample time [s].
    """

    F: np.ndarray
    Q: np.ndarray
    H: np.ndarray
    sensors: tuple
    road_index: np.ndarray
    state_names: tuple
    dt: float


def augment(model: VehicleModel, sensors, fs: float, speed: float, gd_n0: float, n_low: float = 0.011) -> AugmentedModel:
    """Augment ``model`` with one ISO shaping filter per road input and discretise it.

    Road state: r' = -2 pi n_low v r + 2 pi n0 sqrt(gd_n0 v) w with w of one-sided unit PSD
    (intensity 1/2), as :func:`roadss.road.shaping_filter`.

    Parameters
    ----------
    model : VehicleModel
        The vehicle model (its road inputs become states).
    sensors : sequence of str
        Measured outputs (e.g. ``("defl_fl", ..., "body_acc")``).
    fs : float
        Sample rate [Hz].
    speed : float
        Speed [m/s].
    gd_n0 : float
        Road level Gd(n0) [m^3].
    n_low : float
        Shaping-filter cut-off [cycles/m].
    """
    for name, value in (("fs", fs), ("speed", speed), ("gd_n0", gd_n0), ("n_low", n_low)):
        check_positive(name, value)
    A, B = model.state_matrices()
    names, C, D = model.output_matrices()
    missing = [s for s in sensors if s not in names]
    if missing:
        raise ValueError(f"sensors {missing} are not outputs of the {model.name} model; outputs: {', '.join(names)}")
    rows = [names.index(s) for s in sensors]
    n, m = A.shape[0], B.shape[1]
    alpha = 2 * np.pi * n_low * speed
    beta = 2 * np.pi * N0 * np.sqrt(gd_n0 * speed)
    Aa = np.block([[A, B], [np.zeros((m, n)), -alpha * np.eye(m)]])
    G = np.vstack([np.zeros((n, m)), beta * np.eye(m)])
    dt = 1.0 / fs
    # Van Loan: expm([[-A, G Qc G^T], [0, A^T]] dt) = [[., F^-1 Qd], [0, F^T]] with Qc = I/2
    N = n + m
    vl = np.zeros((2 * N, 2 * N))
    vl[:N, :N], vl[:N, N:], vl[N:, N:] = -Aa * dt, 0.5 * G @ G.T * dt, Aa.T * dt
    E = linalg.expm(vl)
    F = E[N:, N:].T
    Q = F @ E[:N, N:]
    Q = 0.5 * (Q + Q.T)
    H = np.hstack([C[rows], D[rows]])
    return AugmentedModel(F, Q, H, tuple(sensors), np.arange(n, N), model.state_names + model.input_names, dt)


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
    raise ValueError("the Riccati iteration did not converge: is the model detectable from these sensors?")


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
        return control.ss(Af, self.K, Af[rows], self.K[rows], dt=self.aug.dt, inputs=list(self.aug.sensors),
                          states=[f"{s}_prev" for s in names], outputs=[names[i] for i in rows],
                          name="kalman_road_observer")

    def smooth(self, x_filtered) -> np.ndarray:
        """RTS-smoothed states x[k|N] from filtered states, shape (n, n_time).

        Parameters
        ----------
        x_filtered : array_like, shape (n, n_time)
            Output of :meth:`filter`.
        """
        xf = np.asarray(x_filtered, dtype=float)
        n = xf.shape[0]
        B1 = np.eye(n) - self.J @ self.aug.F
        # x_s[k] = J x_s[k+1] + (I - J F) x_f[k], x_s[N-1] = x_f[N-1]: a backward recurrence
        return discrete_recurrence(self.J, np.zeros_like(B1), B1, xf, x0=xf[:, -1], reverse=True)

    def log_likelihood(self, z, x_filtered) -> float:
        """Innovation log-likelihood of the measurements under the model (steady state).

        Parameters
        ----------
        z : array_like, shape (n_z, n_time)
            Measurements.
        x_filtered : array_like, shape (n, n_time)
            Output of :meth:`filter`.
        """
        z = np.asarray(z, dtype=float)
        prior = np.hstack([np.zeros((x_filtered.shape[0], 1)), self.aug.F @ x_filtered[:, :-1]])
        e = z - self.aug.H @ prior
        Sinv_e = np.linalg.solve(self.S, e)
        _, logdet = np.linalg.slogdet(self.S)
        return float(-0.5 * (np.einsum("ij,ij->", e, Sinv_e) + e.shape[1] * (logdet + e.shape[0] * np.log(2 * np.pi))))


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
    smoothed : ndarray, shape (n, n_time) or None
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


def noise_floor(signals, fs: float, band=(0.6, 0.95)) -> np.ndarray:
    """Per-channel white-noise variance from the high-frequency floor of the Welch PSD.

    The vehicle's responses fall off steeply above the wheel-hop mode, so the median PSD in
    ``band`` (fractions of the Nyquist frequency) is taken as the noise level N0 and the noise
    variance as N0 fs / 2. For clean data it returns the response's own floor.

    Parameters
    ----------
    signals : array_like, shape (n_z, n_time)
        Measurements.
    fs : float
        Sample rate [Hz].
    band : (float, float)
        Fractions of the Nyquist frequency.
    """
    x = np.atleast_2d(np.asarray(signals, dtype=float))
    f, p = signal.welch(x, fs=fs, nperseg=min(x.shape[1], 1024), axis=-1)
    sel = (f >= band[0] * fs / 2) & (f <= band[1] * fs / 2)
    return np.median(p[:, sel], axis=1) * fs / 2


class KalmanRoadEstimator(BaseEstimator):
    """Road profile(s) by Kalman filtering or RTS smoothing on the road-augmented model.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        Vehicle model; its road inputs are estimated.
    smoother : bool
        True: RTS smoother (offline, uses the whole record); False: causal Kalman filter.
    road_class : str
        ``"auto"`` (default): a first pass with class C, then the class fitted to that estimate
        (:func:`roadss.road.classify_road`) sets the road filter for the final pass; or an ISO
        class letter, or ignored when ``gd_n0`` is given.
    gd_n0 : float, optional
        Road level [m^3] of the shaping filter (overrides ``road_class``).
    noise_floor_rel : float
        Lower bound of each channel's noise variance, relative to the channel's variance (the
        noise itself comes from :func:`noise_floor`). 1e-3 (30 dB) keeps the filter from
        trusting a channel beyond what the model's accuracy supports.
    mass_factors : sequence of float, optional
        Sprung-mass hypotheses (factors on the nominal mass and inertias). The factor with the
        largest innovation likelihood is kept, refined by a bounded scalar search between its
        neighbours. None: the nominal mass.
    n_low : float
        Shaping-filter cut-off [cycles/m].
    class_band : (float, float)
        Spatial-frequency band [cycles/m] of the class fit on the estimate: wavelengths 1-50 m,
        where a car's responses carry the road (the ISO band 0.011-2.83 would read the
        estimator's prior at its ends).
    backend : {"fast", "filterpy"}
        Steady-state LTI recurrences, or filterpy's KalmanFilter and rts_smoother.
    params : dataclass, optional
        Nominal parameters of the model (default: the paper's).

    Attributes
    ----------
    road_ : ndarray, shape (n_roads, n_time)
        Estimated road elevation(s) [m].
    road_names_ : tuple of str
        Names of the rows of ``road_``.
    states_ : ndarray, shape (n_states, n_time)
        Estimated augmented states.
    gd_n0_ : float
        Road level used by the final pass [m^3].
    road_class_ : str
        ISO class fitted to the estimated roads (geometric mean of their Gd(n0)). For reduced
        models each road is a mean of wheel tracks, whose level is lower than one track's
        (about 1/5 for the quarter car's mean of four independent-left/right wheels).
    mass_factor_ : float
        Sprung-mass factor used by the final pass.
    R_ : ndarray, shape (n_z, n_z)
        Measurement-noise covariance used.
    log_likelihood_ : float
        Innovation log-likelihood of the final pass.
    observer_ : control.StateSpace
        The final pass's causal filter as a discrete system, measurements in, road elevations
        out (:meth:`SteadyStateFilter.observer`): a fixed-gain estimator to run in real time.
        Feed it measurements without their static offsets (``fit`` removes each channel's
        linear trend first).
    """

    def __init__(self, model="full", smoother=True, road_class="auto", gd_n0=None, noise_floor_rel=1e-3,
                 mass_factors=None, n_low=0.011, class_band=(0.02, 1.0), backend="fast", params=None):
        self.model = model
        self.smoother = smoother
        self.road_class = road_class
        self.gd_n0 = gd_n0
        self.noise_floor_rel = noise_floor_rel
        self.mass_factors = mass_factors
        self.n_low = n_low
        self.class_band = class_band
        self.backend = backend
        self.params = params

    def _vehicle(self, factor):
        from ..models import build_model
        from ..params import scale_sprung_mass

        nominal = build_model(self.model, self.params).params
        return build_model(self.model, scale_sprung_mass(nominal, factor))

    def _run(self, z, fs, speed, gd, factor, smooth):
        aug = augment(self._vehicle(factor), self._sensors, fs, speed, gd, self.n_low)
        ss = SteadyStateFilter(aug, self.R_)
        if self.backend == "filterpy":
            xf, xs = filterpy_filter(aug, self.R_, z, ss.P_post, smooth=smooth)
        else:
            xf = ss.filter(z)
            xs = ss.smooth(xf) if smooth else None
        return aug, ss, xf, xs

    def fit(self, observations, speed: float):
        """Estimate the road(s) from an observation set.

        Parameters
        ----------
        observations : Observations
            Measured outputs of the model (:func:`roadss.sensors.observation_set`; any names
            that are outputs of the model). Each channel's linear trend is removed first, so
            sensor offsets and linear drifts do not matter.
        speed : float or array_like, shape (n_time,)
            Vehicle speed [m/s], constant or per sample. The road filter is built for the mean
            speed (the vehicle dynamics do not depend on speed; the road prior's time scale
            does); class fits use the estimate resampled on a uniform distance grid.
        """
        from ..road.distance import speed_profile
        from ..road.iso8608 import class_from_gd, class_gd_n0
        from ..sensors import Observations

        if not isinstance(observations, Observations):
            raise TypeError("observations must be an Observations object (see roadss.sensors.observation_set)")
        if self.backend not in ("fast", "filterpy"):
            raise ValueError(f"backend must be 'fast' or 'filterpy', got {self.backend!r}")
        # The model describes deviations from static equilibrium: a sensor's offset (gravity in
        # an accelerometer, a deflection sensor's zero) and linear drift are removed first.
        z = signal.detrend(observations.signals, axis=1, type="linear")
        fs = 1.0 / float(observations.time[1] - observations.time[0])
        if np.ndim(speed) == 0:
            speed = profile = check_positive("speed", speed)
        else:  # the road filter at the mean speed; class fits on the distance grid
            profile = speed_profile(speed, z.shape[1])
            speed = float(profile.mean())
        self._sensors = observations.names
        floor = noise_floor(z, fs)
        self.R_ = np.diag(np.maximum(floor, self.noise_floor_rel * z.var(axis=1)))
        if self.gd_n0 is not None:
            gd = check_positive("gd_n0", self.gd_n0)
        elif self.road_class == "auto":
            gd = class_gd_n0("C")
        else:
            gd = class_gd_n0(self.road_class)
        factor = 1.0
        if self.mass_factors is not None:
            factor = self._search_mass(z, fs, speed, gd)
        if self.gd_n0 is None and self.road_class == "auto":
            aug, _, xf, xs = self._run(z, fs, speed, gd, factor, smooth=True)
            gd = self._road_level(xs[aug.road_index], profile, fs)
            if self.mass_factors is not None:
                factor = self._search_mass(z, fs, speed, gd)
        aug, ss, xf, xs = self._run(z, fs, speed, gd, factor, smooth=self.smoother)
        self.states_ = xs if self.smoother else xf
        self.road_ = self.states_[aug.road_index]
        self.road_names_ = self._vehicle(1.0).input_names
        self.gd_n0_, self.mass_factor_ = gd, factor
        self.road_class_ = class_from_gd(self._road_level(self.road_, profile, fs))
        self.log_likelihood_ = ss.log_likelihood(z, xf)
        self.observer_ = ss.observer()
        return self

    def _road_level(self, roads, speed, fs):
        from ..road.distance import along_distance
        from ..road.iso8608 import classify_roads

        dx, on_grid = along_distance(roads, speed, fs)
        return classify_roads(on_grid, dx, band=self.class_band).gd_n0

    def _search_mass(self, z, fs, speed, gd):
        from scipy.optimize import minimize_scalar

        def nll(f):
            aug = augment(self._vehicle(f), self._sensors, fs, speed, gd, self.n_low)
            ss = SteadyStateFilter(aug, self.R_)
            return -ss.log_likelihood(z, ss.filter(z))

        grid = np.sort(np.asarray(self.mass_factors, dtype=float))
        if grid.size == 0 or np.any(grid <= 0):
            raise ValueError(f"mass_factors must be positive numbers, got {self.mass_factors!r}")
        costs = [nll(f) for f in grid]
        i = int(np.argmin(costs))
        if grid.size < 2:
            return float(grid[0])
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3})
        return float(res.x) if res.fun <= costs[i] else float(grid[i])
