"""The road's IRI from the estimate's: what the smoother's noise adds and its gain takes away.

Frequency by frequency the smoother's road is s_hat = K s + G v: the road through the gain
K = Sigma M, below 1 where the noise dominates, and the sensors' noise v through
G = Sigma P^H T^H N^-1, with M = P^H T^H N^-1 T P and Sigma = (S^-1 + M)^-1 (the Wiener smoother of
:mod:`roadss.filter.preview`: T the car's transfer, P the wheelbase delay, N the noise
covariance, S the ISO prior's spectrum). On a stretch whose road has the spectrum S_loc the
estimate's spectrum is K S_loc K^H + Sigma M Sigma: the noise term is the same wherever the road
is, the gain's scales the road. The IRI is the mean of a rectified Gaussian, sqrt(2 / pi) times
the rms of the golden car's output (:func:`~roadss.road.roughness.golden_car_response`), so its
square adds like the spectra:

    IRI_est^2 = g IRI^2 + IRI_noise^2,   IRI = sqrt((IRI_est^2 - IRI_noise^2) / g),

with IRI_noise^2 the golden car's weighted integral of the noise term and g that of the gain's
term over that of the prior (the road's spectrum taken of the prior's shape, scaled). Without the
correction a smooth stretch of a drive whose prior is set by its rough stretches reads high (the
gain is about 1 there, the noise is the drive's), and a drive at a poor signal-to-noise ratio
reads low (the gain shrinks the road); measured in :doc:`/network`.

The formula holds for the car the smoother ran on and white noise of the covariance it used;
it takes the preview's form inside the preview's band and the exact smoother's (independent
wheels, P = I) outside it, as the smoother's blend does
(:func:`~roadss.filter.preview.blend_ends`); a nonlinear car is taken as its linearisation.

The causal filter (:func:`causal_iri_correction`) has the same two terms with its own gain: its
road is s_hat = L T s + L v, L the steady-state filter's transfer from the measurements to its
road states, x[k|k] = (I - K H) F x[k-1|k-1] + K z[k]. It runs at one speed and is time
invariant, so at another speed only the road's spectrum in time moves. Its road lags the true
one (the latest road reaches the sensors through the car's modes), a phase the IRI does not
see, and its gain is below 1 at every frequency, falling further above the wheel's mode: its
profile's IRI reads low, the more so at low speed (measured in :doc:`/own_data`, "Which
method?"). The rear roads are taken as the front ones a wheelbase later, as they are under a
car: the filter's rear road also holds part of the front wheels' response. The same gain and
noise, per spatial frequency, read the road's level from the class fit of the filter's road
(:meth:`IRICorrection.correct_level`); the smoother's gain is about 1 in the class band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from roadss.core.validation import check_positive
from roadss.filter.augment import AugmentedModel
from roadss.filter.preview import PREVIEW_TRACKS, road_spectrum, road_transfer
from roadss.road.iso8608 import N0, fit_band_edges
from roadss.road.roughness import IRI_SPEED, golden_car_response
from roadss.vehicle.models import VehicleModel

__all__ = ["BAND", "IRICorrection", "causal_iri_correction", "iri_correction"]

#: Spatial frequencies [cycles/m] over which the golden car's weight is integrated: it falls as
#: n^3 below the body's mode and vanishes at the moving average's 4 cycles/m.
BAND = (1e-3, 8.0)


@dataclass(frozen=True)
class IRICorrection:
    """The smoother's noise and gain on the IRI of its roads, at a grid of speeds.

    Attributes
    ----------
    road_names : tuple of str
        The estimated roads, in the model's input order.
    speeds : ndarray, shape (n_speed,)
        Speeds [m/s] of the grid, increasing.
    noise : ndarray, shape (n_speed, n_roads, n_roads)
        The IRI^2 [(m/km)^2] that the noise adds to a combination c of the roads, c^T noise c.
    signal : ndarray, shape (n_speed, n_roads, n_roads)
        The same of the road through the gain, under the prior [(m/km)^2].
    prior : ndarray, shape (n_speed, n_roads, n_roads)
        The same of the prior itself [(m/km)^2]: ``signal / prior`` is the gain g.
    level_n : ndarray, shape (n_freq,), or None
        The causal filter's: spatial frequencies [cycles/m] of ``level_gain`` and
        ``level_noise``, increasing; None where the estimate's class is the road's (the
        smoother passes the class band whole).
    level_gain : ndarray, shape (n_speed, n_roads, n_freq), or None
        Per road the share of the road's PSD that passes into the estimate's.
    level_noise : ndarray, shape (n_speed, n_roads, n_freq), or None
        Per road the one-sided PSD [m^3] that the noise adds to the estimate's.
    """

    road_names: tuple
    speeds: np.ndarray
    noise: np.ndarray
    signal: np.ndarray
    prior: np.ndarray
    level_n: np.ndarray = None
    level_gain: np.ndarray = None
    level_noise: np.ndarray = None

    def _weights(self, road) -> np.ndarray:
        """The combination of the roads: one name, or a mapping of names to weights."""
        items = {road: 1.0} if isinstance(road, str) else dict(road)
        unknown = [k for k in items if k not in self.road_names]
        if unknown:
            raise ValueError(
                f"road: expected names among {', '.join(self.road_names)}, got {unknown}"
            )
        c = np.zeros(len(self.road_names))
        for name, weight in items.items():
            c[self.road_names.index(name)] = weight
        return c

    def _at(self, forms, c, speed) -> np.ndarray:
        """c^T form c at ``speed`` (linear between the grid's speeds, held beyond)."""
        values = np.einsum("i,sij,j->s", c, forms, c)
        return np.interp(np.asarray(speed, dtype=float), self.speeds, values)

    def noise_iri(self, road, speed) -> np.ndarray:
        """The IRI [m/km] of the estimate's noise alone.

        Parameters
        ----------
        road : str or dict
            A road's name, or ``{name: weight}`` for a combination (the half-car's mean of
            two tracks: 0.5 each).
        speed : float or array_like
            Speed(s) [m/s].

        Returns
        -------
        ndarray
            IRI_noise, shape of ``speed``.
        """
        return np.sqrt(self._at(self.noise, self._weights(road), speed))

    def gain(self, road, speed) -> np.ndarray:
        """The squared IRI's gain g of the road through the smoother (1: none lost).

        Parameters
        ----------
        road : str or dict
            As for :meth:`noise_iri`.
        speed : float or array_like
            Speed(s) [m/s].

        Returns
        -------
        ndarray
            g, shape of ``speed``.
        """
        return self._gain(self._weights(road), speed)

    def _gain(self, c, speed) -> np.ndarray:
        return self._at(self.signal, c, speed) / self._at(self.prior, c, speed)

    def correct(self, iri, road, speed) -> np.ndarray:
        """The road's IRI from the IRI of its estimate, sqrt((IRI_est^2 - IRI_noise^2) / g).

        Parameters
        ----------
        iri : float or array_like
            IRI [m/km] of the estimated road (a whole drive's or a segment's).
        road : str or dict
            As for :meth:`noise_iri`.
        speed : float or array_like
            The speed [m/s] over each value (a segment's mean).

        Returns
        -------
        ndarray
            The road's IRI [m/km], broadcast; 0 where the noise explains the whole IRI, NaN
            where ``iri`` is.
        """
        c = self._weights(road)
        noise, gain = self._at(self.noise, c, speed), self._gain(c, speed)
        iri = np.asarray(iri, dtype=float)
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.maximum(iri**2 - noise, 0.0) / gain)

    def correct_level(self, gd_n0: float, road: str, speed: float, band) -> float:
        """The road's Gd(n0) [m^3] from the class fit of its estimate.

        The class fit is the mean over third-octave bands
        (:func:`~roadss.road.iso8608.fit_band_edges`) of log(P_b (c_b / n0)^2), P_b the PSD's
        mean over band b and c_b its centre; the estimate's PSD is g(n) Gd (n / n0)^-2 + N(n),
        so Gd solves mean_b log(Gd A_b + B_b) = log Gd_est with A_b, B_b the band means of
        g (n / n0)^-2 and N times (c_b / n0)^2: increasing in Gd, solved by bracketing. Without
        the level's terms (the smoother's) ``gd_n0`` itself.

        Parameters
        ----------
        gd_n0 : float
            Gd(n0) [m^3] of the estimate's class fit.
        road : str
            The road's name.
        speed : float
            The speed [m/s] over the fitted stretch (its mean over distance).
        band : (float, float)
            The band the fit used [cycles/m] (``ClassFit.band``).

        Returns
        -------
        float
            The road's Gd(n0) [m^3]; 0 where the noise explains the whole level.
        """
        check_positive("gd_n0", gd_n0)
        if self.level_n is None:
            return float(gd_n0)
        i = int(np.flatnonzero(self._weights(road))[0])
        edges = fit_band_edges(*band)
        centres = np.sqrt(edges[:-1] * edges[1:])
        # each band's bins, uniform in n as the PSD's; the terms linear in speed (held beyond
        # the grid), then in log n
        n = np.linspace(edges[:-1], edges[1:], 64, axis=1)  # (n_bands, 64)
        v = float(np.clip(speed, self.speeds[0], self.speeds[-1]))
        k = min(int(np.searchsorted(self.speeds, v)), self.speeds.size - 1)
        low = max(k - 1, 0)
        span = self.speeds[k] - self.speeds[low]
        w = 0.0 if span == 0 else (v - self.speeds[low]) / span

        def at(table):
            row = (1 - w) * table[low, i] + w * table[k, i]
            return np.interp(np.log(n), np.log(self.level_n), row)

        scale = (centres / N0) ** 2
        A = np.mean(at(self.level_gain) * (n / N0) ** -2, axis=1) * scale
        B = np.mean(at(self.level_noise), axis=1) * scale
        target = np.log(gd_n0)
        if np.mean(np.log(B)) >= target:
            return 0.0

        def excess(log_gd):
            return np.mean(np.log(A * np.exp(log_gd) + B)) - target

        top = target - np.log(np.min(A)) + 1e-9  # every band's level above the estimate's
        return float(np.exp(optimize.brentq(excess, target - 50.0, top, xtol=1e-12)))


def _herm(X) -> np.ndarray:
    """The conjugate transpose of each bin's matrix."""
    return np.conj(X).transpose(0, 2, 1)


def _posterior(T, S, n_inv):
    """Per bin the noise term Sigma M Sigma, the gain K = Sigma M, for roads of prior S."""
    M = np.einsum("fsi,s,fsj->fij", np.conj(T), n_inv, T)
    k = M.shape[1]
    sigma = np.linalg.inv(M + np.eye(k)[None] / S[:, None, None])
    return sigma @ M @ sigma, sigma @ M


def _wheel_roads(front, rear, n_roads, delay) -> np.ndarray:
    """Per bin the map W of the track roads s to the wheel roads r = W s, the rear ones a
    delayed copy of the front ones: shape (n_bins, n_roads, n_tracks) for ``delay`` per bin."""
    W = np.zeros((delay.size, n_roads, len(front)), dtype=complex)
    W[:, front, range(len(front))] = 1.0
    W[:, rear, range(len(front))] = delay[:, None]
    return W


def _forms(weight, terms, n) -> list:
    """The golden car's weighted integral over ``n`` of each term's real part."""
    return [np.trapezoid(weight[:, None, None] * term.real, n, axis=0) for term in terms]


def _weight(n, speed, fs) -> np.ndarray:
    """Per-sample spectrum -> one-sided spatial PSD 2 v / fs; IRI^2 = 2 / pi sigma^2 / v_IRI^2."""
    weight = np.abs(golden_car_response(n)) ** 2 * 2 * speed / fs
    return weight * 2 / np.pi * (1000 / IRI_SPEED) ** 2


def _check_speeds(speeds) -> np.ndarray:
    speeds = np.sort(np.atleast_1d(np.asarray(speeds, dtype=float)))
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError(f"speeds: expected positive speeds [m/s], got {speeds}")
    return speeds


def iri_correction(
    model: VehicleModel,
    sensors,
    R,
    gd_n0: float,
    speeds,
    fs: float,
    n_low: float = 0.011,
    preview_band=None,
    n_grid: int = 400,
) -> IRICorrection:
    """The smoother's noise and gain on the IRI of its roads, at each of ``speeds``.

    Parameters
    ----------
    model : VehicleModel
        The (linear) car the smoother ran on.
    sensors : sequence of str
        The measured outputs.
    R : array_like, shape (n_sensors, n_sensors)
        The measurement-noise covariance per sample at ``fs`` (its diagonal is used).
    gd_n0 : float
        The road level of the smoother's ISO prior [m^3].
    speeds : float or array_like
        Speed(s) [m/s] at which to evaluate.
    fs : float
        Sample rate [Hz] of ``R``.
    n_low : float
        The prior's shaping-filter cut-off [cycles/m].
    preview_band : (float, float), optional
        Spatial frequencies [cycles/m] where the roads come from the wheelbase preview (the
        models of :data:`~roadss.filter.preview.PREVIEW_TRACKS`); None: the exact smoother's
        everywhere.
    n_grid : int
        Spatial frequencies of the integral, log-spaced over :data:`BAND` (400 give the
        IRI_noise of 20 000 within 1e-4).

    Returns
    -------
    IRICorrection
        Its quadratic forms at the speeds, sorted.
    """
    check_positive("gd_n0", gd_n0)
    check_positive("fs", fs)
    speeds = _check_speeds(speeds)
    n_inv = 1.0 / np.diag(np.asarray(R, dtype=float))
    roads = model.input_names
    preview = preview_band is not None and model.name in PREVIEW_TRACKS
    if preview:
        tracks = PREVIEW_TRACKS[model.name]
        front = [roads.index(f) for f, _ in tracks]
        rear = [roads.index(r) for _, r in tracks]
    forms = np.zeros((3, speeds.size, len(roads), len(roads)))
    for k, v in enumerate(speeds):
        n = np.geomspace(BAND[0], min(BAND[1], 0.999 * fs / (2 * v)), n_grid)
        omega = 2 * np.pi * n * v
        T = road_transfer(model, sensors, omega)
        S = road_spectrum(omega, v, gd_n0, n_low, fs)
        noise, gain = _posterior(T, S, n_inv)
        signal = gain @ _herm(gain) * S[:, None, None]
        prior = np.eye(len(roads))[None] * S[:, None, None] + 0j
        if preview:  # inside the band each track's road from both axles' responses
            inside = (n >= preview_band[0]) & (n <= preview_band[1])
            delay = np.exp(-1j * omega[inside] * model.params.wheelbase / v)
            TP = T[inside][:, :, front] + delay[:, None, None] * T[inside][:, :, rear]
            track_noise, track_gain = _posterior(TP, S[inside], n_inv)
            W = _wheel_roads(front, rear, len(roads), delay)
            s_in = S[inside, None, None]
            noise[inside] = W @ track_noise @ _herm(W)
            signal[inside] = W @ track_gain @ _herm(track_gain) @ _herm(W) * s_in
            prior[inside] = W @ _herm(W) * s_in
        forms[:, k] = _forms(_weight(n, v, fs), (noise, signal, prior), n)
    return IRICorrection(tuple(roads), speeds, *forms)


def causal_iri_correction(
    model: VehicleModel,
    sensors,
    gain,
    aug: AugmentedModel,
    R,
    gd_n0: float,
    speeds,
    fs: float,
    n_low: float = 0.011,
    n_grid: int = 400,
) -> IRICorrection:
    """The causal filter's noise and gain on the IRI of its roads, at each of ``speeds``.

    Parameters
    ----------
    model : VehicleModel
        The (linear) car the filter ran on.
    sensors : sequence of str
        The measured outputs, in the order of the filter's measurements.
    gain : ndarray, shape (n_states, n_sensors)
        The filter's steady-state Kalman gain K
        (:class:`~roadss.filter.steady_state.SteadyStateFilter`).
    aug : AugmentedModel
        The road-augmented model the filter ran on (its ``F``, ``H`` and ``road_index``).
    R : array_like, shape (n_sensors, n_sensors)
        The measurement-noise covariance per sample at ``fs``.
    gd_n0 : float
        The road level of the ISO prior [m^3] that the roads' spectrum takes the shape of.
    speeds : float or array_like
        Speed(s) [m/s] at which to evaluate (the filter's gain is the one it ran with).
    fs : float
        Sample rate [Hz] of the filter.
    n_low : float
        The prior's shaping-filter cut-off [cycles/m].
    n_grid : int
        Spatial frequencies of the integral, log-spaced over :data:`BAND`.

    Returns
    -------
    IRICorrection
        Its quadratic forms at the speeds, sorted.
    """
    check_positive("gd_n0", gd_n0)
    check_positive("fs", fs)
    speeds = _check_speeds(speeds)
    R = np.atleast_2d(np.asarray(R, dtype=float))
    K, F, H = np.asarray(gain, dtype=float), aug.F, aug.H
    if K.shape != (F.shape[0], H.shape[0]) or R.shape != (H.shape[0],) * 2:
        raise ValueError(
            f"gain, R: expected shapes {(F.shape[0], H.shape[0])} and {(H.shape[0],) * 2} "
            f"for the model's {F.shape[0]} states and {H.shape[0]} sensors, got {K.shape} "
            f"and {R.shape}"
        )
    # L(w) = E_r (I - Af e^{-i w dt})^-1 K, through the eigenvectors of Af = (I - K H) F
    lam, V = np.linalg.eig((np.eye(F.shape[0]) - K @ H) @ F)
    EV, VinvK = V[np.asarray(aug.road_index)], np.linalg.solve(V, K)
    roads = model.input_names
    forms = np.zeros((3, speeds.size, len(roads), len(roads)))
    level_n = np.geomspace(*BAND, n_grid)
    level = np.zeros((2, speeds.size, len(roads), n_grid))
    for k, v in enumerate(speeds):
        n = np.geomspace(BAND[0], min(BAND[1], 0.999 * fs / (2 * v)), n_grid)
        omega = 2 * np.pi * n * v
        resolvent = 1.0 / (1.0 - lam[None, :] * np.exp(-1j * omega[:, None] / fs))
        L = np.einsum("rk,fk,ks->frs", EV, resolvent, VinvK)
        through = L @ road_transfer(model, sensors, omega)
        S = road_spectrum(omega, v, gd_n0, n_low, fs)[:, None, None]
        noise = L @ R @ _herm(L)
        signal = through @ _herm(through) * S
        prior = np.eye(len(roads))[None] * S + 0j
        if model.name in PREVIEW_TRACKS:  # the rear wheels on the front tracks
            tracks = PREVIEW_TRACKS[model.name]
            front = [roads.index(f) for f, _ in tracks]
            rear = [roads.index(r) for _, r in tracks]
            W = _wheel_roads(
                front, rear, len(roads), np.exp(-1j * omega * model.params.wheelbase / v)
            )
            tw = through @ W
            signal = tw @ _herm(tw) * S
            prior = W @ _herm(W) * S
        forms[:, k] = _forms(_weight(n, v, fs), (noise, signal, prior), n)
        # per road the PSD's terms, the noise's as a one-sided spatial PSD (2 v / fs per sample)
        diagonal = np.einsum("fii->if", signal.real) / np.einsum("fii->if", prior.real)
        spatial = np.einsum("fii->if", noise.real) * 2 * v / fs
        for j, term in enumerate((diagonal, spatial)):  # held beyond what the speed resolves
            level[j, k] = [np.interp(np.log(level_n), np.log(n), row) for row in term]
    return IRICorrection(tuple(roads), speeds, *forms, level_n, *level)
