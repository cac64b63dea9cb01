"""The wheelbase-preview smoother: the rear wheels roll over the road the front wheels measured.

At constant speed v the rear wheels meet each front wheel's road a wheelbase L later,
tau = L / v. The time-domain smoother cannot say so (a delay has no finite state) and treats
the front and rear roads as independent. In the frequency domain the delay is a factor: with
s(w) the road of each track (left and right, each of the ISO prior's spectrum S(w)), the wheel
roads are r = P s, P = [I; exp(-i w tau) I], the measurements z = T P s + v (T the car's
transfer from its road inputs to the sensors, v white noise of spectrum N), and the Wiener
smoother is, frequency by frequency,

    s_hat = (S^-1 + P^H T^H N^-1 T P)^-1 P^H T^H N^-1 z,   r_hat = P s_hat.

Without the delay (P = I) it gives the RTS smoother's band MAC away from the record's ends (to
1e-4, measured); with it, every wheel's road is estimated from both axles' responses. The
record is zero-padded to at least twice its length; near its ends, where the transform's periodic
record is wrong, :func:`blend_ends` keeps the exact time-domain smoother's estimate.
"""

from __future__ import annotations

import numpy as np

from ..road.iso8608 import N0
from ..vehicle.models import VehicleModel

__all__ = ["PREVIEW_TRACKS", "blend_ends", "preview_roads"]

#: The (front road, rear road) of each track, for the models whose rear wheels follow their
#: front wheels (the roll and quarter models average front and rear: nothing to preview).
PREVIEW_TRACKS = {
    "full": (("road_fl", "road_rl"), ("road_fr", "road_rr")),
    "pitch": (("road_front", "road_rear"),),
}


def _transfer(model: VehicleModel, sensors, omega) -> np.ndarray:
    """T(i w) from the road inputs to ``sensors``, shape (n_freq, n_sensors, n_roads)."""
    A, B = model.state_matrices()
    names, C, D = model.output_matrices()
    rows = [names.index(s) for s in sensors]
    lam, V = np.linalg.eig(A)
    CV, VinvB = C[rows] @ V, np.linalg.solve(V, B)
    resolvent = 1.0 / (1j * omega[:, None] - lam[None, :])  # (n_freq, n_states)
    # T[f, s, r] = sum_k CV[s, k] resolvent[f, k] VinvB[k, r]: one matrix product over k
    weights = (CV.T[:, :, None] * VinvB[:, None, :]).reshape(lam.size, -1)
    T = (resolvent @ weights).reshape(omega.size, len(rows), B.shape[1])
    return T + D[rows][None]


def preview_roads(
    model: VehicleModel,
    sensors,
    z,
    fs: float,
    speed: float,
    gd_n0: float,
    R,
    wheelbase: float,
    n_low: float = 0.011,
    f_max: float = None,
) -> np.ndarray:
    """The wheel roads by the frequency-domain smoother with the wheelbase delay.

    Parameters
    ----------
    model : VehicleModel
        The (linear) car, a ``full`` or ``pitch`` model.
    sensors : sequence of str
        Names of the rows of ``z``, outputs of ``model``.
    z : array_like, shape (n_sensors, n_time)
        Measurements without their offsets and drifts (and without a nonlinear car's
        residual-force response).
    fs : float
        Sample rate [Hz].
    speed : float
        Constant speed [m/s].
    gd_n0 : float
        Road level of the ISO prior [m^3].
    R : array_like, shape (n_sensors, n_sensors)
        Diagonal measurement-noise covariance (per sample).
    wheelbase : float
        Front-to-rear axle distance [m].
    n_low : float
        Shaping-filter cut-off [cycles/m].
    f_max : float, optional
        Highest frequency [Hz] estimated (the roads carry none above it); default the
        Nyquist frequency.

    Returns
    -------
    ndarray, shape (n_roads, n_time)
        The roads in the model's input order.
    """
    from scipy import fft

    tracks = PREVIEW_TRACKS[model.name]
    z = np.asarray(z, dtype=float)
    n_time = z.shape[1]
    n_fft = fft.next_fast_len(2 * n_time, real=True)
    Z = fft.rfft(z, n=n_fft, axis=1, workers=2).T  # (n_freq, n_sensors)
    omega = 2 * np.pi * fft.rfftfreq(n_fft, 1.0 / fs)
    n_freq = omega.size
    if f_max is not None:
        used = int(np.searchsorted(omega, 2 * np.pi * f_max, side="right"))
        omega, Z = omega[:used], Z[:used]
    T = _transfer(model, sensors, omega)
    roads = model.input_names
    delay = np.exp(-1j * omega * wheelbase / speed)
    front = [roads.index(f) for f, _ in tracks]
    rear = [roads.index(r) for _, r in tracks]
    TP = T[:, :, front] + delay[:, None, None] * T[:, :, rear]  # T P, (n_freq, n_sensors, n_tracks)
    alpha, beta = 2 * np.pi * n_low * speed, 2 * np.pi * N0 * np.sqrt(gd_n0 * speed)
    prior = 0.5 * beta**2 / (alpha**2 + omega**2)  # two-sided, as the noise R / fs
    weight = fs / np.diag(np.asarray(R, dtype=float))  # N^-1
    TPh_Ninv = np.conj(TP) * weight[None, :, None]
    normal = np.einsum("fsi,fsj->fij", TPh_Ninv, TP)
    normal += np.eye(len(tracks))[None] / prior[:, None, None]
    s_hat = np.linalg.solve(normal, np.einsum("fsi,fs->fi", TPh_Ninv, Z)[:, :, None])[:, :, 0]
    R_hat = np.zeros((n_freq, len(roads)), dtype=complex)
    R_hat[: omega.size, front] = s_hat
    R_hat[: omega.size, rear] = delay[:, None] * s_hat
    return fft.irfft(R_hat.T, n=n_fft, axis=1, workers=2)[:, :n_time]


def blend_ends(interior, ends, fs: float, band, keep: float = 1.0, fade: float = 1.0) -> np.ndarray:
    """``interior`` in the middle of the record, ``ends`` near its ends, crossfaded.

    Outside ``band`` both take ``ends``' content (the exact smoother's longest wavelengths, and
    the short ones the preview was not computed for), so that the crossfade joins two estimates
    that differ only by their errors.

    Parameters
    ----------
    interior, ends : array_like, shape (n_roads, n_time)
        The preview smoother's roads and the time-domain smoother's.
    fs : float
        Sample rate [Hz].
    band : (float, float)
        Frequencies [Hz] below and above which ``ends`` is kept everywhere (zero-phase
        Butterworth filters of order 2 and 4); the upper one may be None.
    keep : float
        Time [s] at each end where ``ends`` is kept.
    fade : float
        Time [s] over which the weight goes from ``ends`` to ``interior`` (raised cosine).

    Returns
    -------
    ndarray, shape (n_roads, n_time)
        The blend.
    """
    from scipy import signal

    interior, ends = np.asarray(interior, dtype=float), np.asarray(ends, dtype=float)
    low, high = band
    difference = ends - interior
    sos = signal.butter(2, low, fs=fs, output="sos")
    interior = interior + signal.sosfiltfilt(sos, difference, axis=1)
    if high is not None and high < 0.5 * fs:
        sos = signal.butter(4, high, btype="highpass", fs=fs, output="sos")
        interior = interior + signal.sosfiltfilt(sos, difference, axis=1)
    n = interior.shape[1]
    t = np.arange(n) / fs
    edge = np.minimum(t, t[-1] - t)  # distance to the nearer end [s]
    w = np.clip((edge - keep) / fade, 0.0, 1.0)
    w = 0.5 - 0.5 * np.cos(np.pi * w)
    return w * interior + (1.0 - w) * ends
