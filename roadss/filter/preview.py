"""The wheelbase-preview smoother: the rear wheels roll over the road the front wheels measured.

At constant speed v the rear wheels meet each front wheel's road a wheelbase L later,
tau = L / v. The time-domain smoother cannot say so (a delay has no finite state) and treats
the front and rear roads as independent. In the frequency domain the delay is a factor: with
s(w) the road of each track (left and right, each of the ISO prior's spectrum S(w)), the wheel
roads are r = P s, P = [I; exp(-i w tau) I], the measurements z = T P s + v (T the car's
transfer from its road inputs to the sensors, v white noise of spectrum N), and the Wiener
smoother is, frequency by frequency,

    s_hat = (S^-1 + P^H T^H N^-1 T P)^-1 P^H T^H N^-1 z,   r_hat = P s_hat.

Without the delay (P = I) it gives the RTS smoother's band MAC away from the record's ends
(measured in :doc:`/theory`); with it, every wheel's road is estimated from both axles'
responses. The record is zero-padded to at least twice its length; near its ends, where the
transform's periodic record is wrong, :func:`blend_ends` keeps the exact time-domain smoother's
estimate. At varying speed the delay is no factor: :func:`preview_roads_varying` solves the
same least squares in the time domain by conjugate gradients.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import fft, signal, sparse

from roadss.core.resampling import decimate, interpolate
from roadss.core.threads import background, by_rows
from roadss.filter.augment import sensor_rows
from roadss.road.distance import distance_from_speed
from roadss.road.iso8608 import N0
from roadss.vehicle.models import VehicleModel

__all__ = [
    "PREVIEW_TRACKS",
    "band_difference",
    "blend_ends",
    "end_weight",
    "memory_time",
    "moving_pieces",
    "preview_roads",
    "preview_roads_varying",
    "preview_transfer",
    "road_spectrum",
    "road_transfer",
    "track_transfer",
]

#: The (front road, rear road) of each track, for the models whose rear wheels follow their
#: front wheels (the roll and quarter models average front and rear: nothing to preview).
PREVIEW_TRACKS = {
    "full": (("road_fl", "road_rl"), ("road_fr", "road_rr")),
    "pitch": (("road_front", "road_rear"),),
}


def road_transfer(model: VehicleModel, sensors, omega) -> np.ndarray:
    """The car's transfer T(i w) from its road inputs to ``sensors``.

    Parameters
    ----------
    model : VehicleModel
        The (linear) car.
    sensors : sequence of str
        Output names.
    omega : ndarray, shape (n_freq,)
        Angular frequencies [rad/s].

    Returns
    -------
    ndarray, shape (n_freq, n_sensors, n_roads)
        T (outputs per unit road elevation, in the model's input order).
    """
    A, B = model.state_matrices()
    _, C, D = model.output_matrices()
    rows = sensor_rows(model, sensors)
    lam, V = np.linalg.eig(A)
    CV, VinvB = C[rows] @ V, np.linalg.solve(V, B)
    resolvent = 1.0 / (1j * omega[:, None] - lam[None, :])  # (n_freq, n_states)
    # T[f, s, r] = sum_k CV[s, k] resolvent[f, k] VinvB[k, r]: one matrix product over k
    weights = (CV.T[:, :, None] * VinvB[:, None, :]).reshape(lam.size, -1)
    T = (resolvent @ weights).reshape(omega.size, len(rows), B.shape[1])
    return T + D[rows][None]


def road_spectrum(omega, speed: float, gd_n0: float, n_low: float, fs: float) -> np.ndarray:
    """Per-sample spectrum of the ISO shaping filter's road at speed, fs times its two-sided PSD.

    Parameters
    ----------
    omega : ndarray
        Angular frequencies [rad/s].
    speed : float
        Speed [m/s].
    gd_n0 : float
        Road level [m^3].
    n_low : float
        Shaping-filter cut-off [cycles/m].
    fs : float
        Sample rate [Hz].

    Returns
    -------
    ndarray
        The spectrum [m^2 per unit of normalised frequency], shape of ``omega``.
    """
    alpha = 2 * np.pi * n_low * speed
    beta2 = (2 * np.pi * N0) ** 2 * gd_n0 * speed
    return fs * 0.5 * beta2 / (alpha**2 + omega**2)


def track_transfer(T, model: VehicleModel, omega, speed: float, wheelbase: float) -> np.ndarray:
    """The transfer from each track's road to the sensors, T P.

    The rear wheels read the front wheels' road a wheelbase later (the models of
    :data:`PREVIEW_TRACKS`; the others' transfer is returned unchanged).

    Parameters
    ----------
    T : ndarray, shape (n_freq, n_sensors, n_roads)
        The car's transfer from its road inputs.
    model : VehicleModel
        The car.
    omega : ndarray, shape (n_freq,)
        Angular frequencies [rad/s].
    speed : float
        Speed [m/s].
    wheelbase : float
        Front-to-rear axle distance [m].

    Returns
    -------
    ndarray, shape (n_freq, n_sensors, n_tracks)
        T P (T itself for a model without preview).
    """
    if model.name not in PREVIEW_TRACKS:
        return T
    front, rear = _track_rows(model)
    delay = np.exp(-1j * omega * wheelbase / speed)
    return T[:, :, front] + delay[:, None, None] * T[:, :, rear]


def _track_rows(model: VehicleModel):
    """Indices of each track's front and rear road among the model's inputs."""
    roads = model.input_names
    tracks = PREVIEW_TRACKS[model.name]
    return [roads.index(f) for f, _ in tracks], [roads.index(r) for _, r in tracks]


def _solve_per_bin(A, b):
    """x with A[f] x[f] = b[f] for every bin f; A (n_freq, k, k), b (n_freq, k). One or two
    tracks by Cramer's rule (a batched LAPACK solve costs six times more there)."""
    k = A.shape[1]
    if k == 1:
        return b / A[:, 0]
    if k == 2:
        a, c, d, e = A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1]
        det = a * e - c * d
        return (
            np.stack([e * b[:, 0] - c * b[:, 1], a * b[:, 1] - d * b[:, 0]], axis=1) / det[:, None]
        )
    return np.linalg.solve(A, b[:, :, None])[:, :, 0]


def _frequencies(n_time: int, fs: float, f_max):
    """The preview's transform length (at least twice the record), the angular frequencies
    [rad/s] of its bins, and how many of them are estimated (up to ``f_max`` [Hz])."""
    n_fft = fft.next_fast_len(2 * int(n_time), real=True)
    omega = 2 * np.pi * fft.rfftfreq(n_fft, 1.0 / fs)
    used = omega.size if f_max is None else int(np.searchsorted(omega, 2 * np.pi * f_max, "right"))
    return n_fft, omega, used


def preview_transfer(
    model: VehicleModel,
    sensors,
    n_time: int,
    fs: float,
    speed: float,
    wheelbase: float,
    f_max: float = None,
) -> np.ndarray:
    """The track transfer T P at the frequencies :func:`preview_roads` estimates.

    It depends on the car, the sensors, the record's length and rate and the speed, not on the
    measurements: computed beforehand (e.g. in another thread) and given to
    :func:`preview_roads` as ``transfer``.

    Parameters
    ----------
    model, sensors, fs, speed, wheelbase, f_max
        As for :func:`preview_roads`.
    n_time : int
        Samples in the record.

    Returns
    -------
    ndarray, shape (n_used, n_sensors, n_tracks)
        T P at the estimated bins.
    """
    _, omega, used = _frequencies(n_time, fs, f_max)
    omega = omega[:used]
    return track_transfer(road_transfer(model, sensors, omega), model, omega, speed, wheelbase)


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
    transfer=None,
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
    transfer : ndarray, optional
        ``preview_transfer(model, sensors, n_time, fs, speed, wheelbase, f_max)``, when
        computed already.

    Returns
    -------
    ndarray, shape (n_roads, n_time)
        The roads in the model's input order.
    """
    front, rear = _track_rows(model)
    z = np.asarray(z, dtype=float)
    n_time = z.shape[1]
    n_fft, omega, used = _frequencies(n_time, fs, f_max)
    n_freq = omega.size
    Z = fft.rfft(z, n=n_fft, axis=1, workers=2).T[:used]  # (n_used, n_sensors)
    omega = omega[:used]
    if transfer is None:
        transfer = preview_transfer(model, sensors, n_time, fs, speed, wheelbase, f_max)
    TP = transfer
    delay = np.exp(-1j * omega * wheelbase / speed)
    TPh_Ninv = np.conj(TP) / np.diag(np.asarray(R, dtype=float))[None, :, None]  # per sample
    normal = np.einsum("fsi,fsj->fij", TPh_Ninv, TP)
    normal += (
        np.eye(len(front))[None] / road_spectrum(omega, speed, gd_n0, n_low, fs)[:, None, None]
    )
    s_hat = _solve_per_bin(normal, np.einsum("fsi,fs->fi", TPh_Ninv, Z))
    R_hat = np.zeros((n_freq, len(model.input_names)), dtype=complex)
    R_hat[: omega.size, front] = s_hat
    R_hat[: omega.size, rear] = delay[:, None] * s_hat
    return fft.irfft(R_hat.T, n=n_fft, axis=1, workers=2)[:, :n_time]


def preview_roads_varying(
    model: VehicleModel,
    sensors,
    z,
    fs: float,
    speed,
    gd_n0: float,
    R,
    wheelbase: float,
    n_low: float = 0.011,
    f_max: float = None,
    tol: float = 1e-3,
    max_iter: int = 100,
    memory: float = None,
) -> np.ndarray:
    """The wheel roads with the wheelbase delay at varying speed (preconditioned CG).

    The unknowns are each track's road under the front wheels at every sample, extended back by
    the car's ``memory`` and a wheelbase; the rear wheels read it by linear interpolation at
    their own distance (the front axle's less the wheelbase). The car enters the record in
    motion: the road before it, unmeasured, is there to give the car its state at the first
    sample. Without it the response starts from rest on a road at zero, and the solution bends
    its long waves to make the record's road start there (the stretches of a stop-and-go drive,
    :func:`moving_pieces`, start in motion, at every junction of a fleet's drives alike).

    The prior is the ISO shaping filter's process in distance (an AR(1) sequence on the
    samples' uneven spacing); the car's response is its transfer applied by FFT (zero-padded,
    so a linear convolution). The least-squares normal equations are solved by conjugate
    gradients, preconditioned by the constant-speed smoother at the mean speed
    (:func:`preview_roads`'s equations) with the delay's factor averaged over the drive
    (``_delay_factor``), which makes a few iterations enough while the speed stays within about
    half of its mean either way (stop-and-go drives are solved between their stops:
    :func:`moving_pieces`).

    Parameters
    ----------
    model, sensors, z, fs, gd_n0, R, wheelbase, n_low, f_max
        As for :func:`preview_roads`.
    speed : array_like, shape (n_time,)
        Speed [m/s] per sample.
    tol : float
        Relative residual of the normal equations at which the iteration stops (1e-3: a
        tighter one takes more iterations for the same band MAC; measured in :doc:`/theory`).
    max_iter : int
        Most iterations.
    memory : float, optional
        Time [s] before the record whose road is solved for, unmeasured, at the first sample's
        speed; default :func:`memory_time`.

    Returns
    -------
    ndarray, shape (n_roads, n_time)
        The roads in the model's input order.
    """
    roads = model.input_names
    front, rear = _track_rows(model)
    z = np.asarray(z, dtype=float)
    n_record, k = z.shape[1], len(front)
    v = np.asarray(speed, dtype=float)
    ahead = int(np.ceil((memory_time(model) if memory is None else memory) * fs))
    x = distance_from_speed(v, fs)
    x = np.concatenate([x[0] - v[0] / fs * np.arange(ahead, 0, -1), x])  # the memory's samples
    n_time = ahead + n_record  # the response is computed from the memory's start
    lead = int(np.ceil(wheelbase / v[0] * fs)) + 1  # the rear wheels' samples before that
    X = np.concatenate([x[0] - v[0] / fs * np.arange(lead, 0, -1), x])
    n_s = X.size
    rear_at = x - wheelbase
    j = np.clip(np.searchsorted(X, rear_at, side="right") - 1, 0, n_s - 2)
    w = (rear_at - X[j]) / (X[j + 1] - X[j])
    rows = np.arange(n_time)
    D = sparse.csr_matrix(
        (np.r_[1 - w, w], (np.r_[rows, rows], np.r_[j, j + 1])), shape=(n_time, n_s)
    )
    n_fft, omega, used = _frequencies(n_s, fs, f_max)
    T = road_transfer(model, sensors, omega[:used])  # (used, n_sensors, n_roads)
    Rinv = 1.0 / np.diag(np.asarray(R, dtype=float))
    # the prior: an AR(1) sequence in distance, stationary from the first sample
    a = 2 * np.pi * n_low
    var = (2 * np.pi * N0) ** 2 * gd_n0 / (4 * a)
    phi = np.exp(-a * np.diff(X))
    var_e = var * (1 - phi**2)

    def prior(u):
        out = np.zeros_like(u)
        out[:, 0] = u[:, 0] / var
        resid = (u[:, 1:] - phi * u[:, :-1]) / var_e
        out[:, 1:] += resid
        out[:, :-1] -= phi * resid
        return out

    def spectrum(signals):
        return fft.rfft(signals, n=n_fft, axis=1, workers=2)[:, :used]

    def signal_of(spec, n):
        full = np.zeros((spec.shape[0], omega.size), dtype=complex)
        full[:, :used] = spec
        return fft.irfft(full, n=n_fft, axis=1, workers=2)[:, :n]

    # frequency last, contiguous: the products below run along it (~2-3x faster than on T)
    T_by_freq = np.ascontiguousarray(T.transpose(1, 2, 0))  # (n_sensors, n_roads, used)
    T_by_freq_conj = np.conj(T_by_freq)

    def forward(u):  # track roads -> the sensors' response
        r = np.empty((len(roads), n_time))
        r[front] = u[:, lead:]
        r[rear] = (D @ u.T).T
        return signal_of(np.einsum("srf,rf->sf", T_by_freq, spectrum(r)), n_time)[:, ahead:]

    def adjoint(y):
        y = np.concatenate([np.zeros((y.shape[0], ahead)), y], axis=1)  # no data in the memory
        r = signal_of(np.einsum("srf,sf->rf", T_by_freq_conj, spectrum(y)), n_time)
        u = (D.T @ r[rear].T).T
        u[:, lead:] += r[front]
        return u

    def normal(u):
        return adjoint(Rinv[:, None] * forward(u)) + prior(u)

    # preconditioner: the constant-speed smoother's normal matrix at the mean speed, per bin,
    # with the delay's factor averaged over the drive's delays (_delay_factor)
    v_mean = float(v.mean())
    K = np.zeros((omega.size, k, k), dtype=complex)
    front_t, rear_t = T[:, :, front], T[:, :, rear]
    cross = np.einsum("fsi,s,fsj->fij", np.conj(front_t), Rinv, rear_t)
    c = _delay_factor(lead + rows - (j + w), omega[:used] / fs)[:, None, None]
    K[:used] = (
        np.einsum("fsi,s,fsj->fij", np.conj(front_t), Rinv, front_t)
        + np.einsum("fsi,s,fsj->fij", np.conj(rear_t), Rinv, rear_t)
        + c * cross
        + np.conj(c) * np.conj(cross.transpose(0, 2, 1))
    )
    K += np.eye(k)[None] / road_spectrum(omega, v_mean, gd_n0, n_low, fs)[:, None, None]
    K_inv = np.ascontiguousarray(np.linalg.inv(K).transpose(1, 2, 0))  # (k, k, n_freq)

    def precondition(u):
        U = fft.rfft(u, n=n_fft, axis=1, workers=2)  # (k, n_freq)
        return fft.irfft(np.einsum("ijf,jf->if", K_inv, U), n=n_fft, axis=1, workers=2)[:, :n_s]

    b = adjoint(Rinv[:, None] * z)
    u = precondition(b)
    r = b - normal(u)
    p = precondition(r)
    rz = np.sum(r * p)
    b_norm = np.linalg.norm(b)
    for _ in range(int(max_iter)):
        if np.linalg.norm(r) <= tol * b_norm:
            break
        Ap = normal(p)
        step = rz / np.sum(p * Ap)
        u += step * p
        r -= step * Ap
        q = precondition(r)
        rz, rz_old = np.sum(r * q), rz
        p = q + (rz / rz_old) * p
    out = np.empty((len(roads), n_time))
    out[front] = u[:, lead:]
    out[rear] = (D @ u.T).T
    return out[:, ahead:]


def memory_time(model: VehicleModel, decay: float = 0.01) -> float:
    """How long the car remembers the road it met: its slowest mode's decay to ``decay``.

    It is ln(1 / decay) / sigma, with sigma the smallest decay rate of the linear car's poles:
    4.0 s for the paper's car, whose body bounce and pitch decay at 1.16 per second.

    Parameters
    ----------
    model : VehicleModel
        The (linear) car.
    decay : float
        Amplitude left of the slowest mode, in (0, 1).

    Returns
    -------
    float
        The time [s].
    """
    if not 0 < decay < 1:
        raise ValueError(f"decay: expected a fraction in (0, 1), got {decay!r}")
    poles = np.linalg.eigvals(np.asarray(model.statespace().A, dtype=float))
    sigma = float(np.min(-poles.real))
    if not sigma > 0:
        raise ValueError(f"model: a mode that does not decay (decay rate {sigma:g} 1/s)")
    return float(np.log(1.0 / decay) / sigma)


def moving_pieces(speed, fs: float, min_duration: float = 10.0) -> list:
    """The stretches of a drive that the varying-speed preview solves, one by one.

    They are the stretches at half the median speed or faster (and at 1 m/s or faster), for
    ``min_duration`` seconds or more. In stop-and-go driving the speed spans tens of times its
    lowest, and the conjugate gradients, preconditioned at one speed, reach their most
    iterations unconverged (a fleet's drive of 0.5-24 m/s: 100 iterations, three quarters of
    the drive's estimate); a preview stopped early is worse than none (measured: band MAC
    0.94-0.98 after 10-30 iterations, 0.995 without the preview). Between stops each stretch
    is solved on its own, at its own mean speed, and blended with the exact smoother at its
    ends (:func:`blend_ends`); the slow stretches keep the exact smoother's roads.

    Parameters
    ----------
    speed : array_like, shape (n_time,)
        Speed [m/s] per sample.
    fs : float
        Sample rate [Hz].
    min_duration : float
        Shortest stretch [s] (the preview's shortest record).

    Returns
    -------
    list of slice
        The stretches in order, as sample slices (one slice of the whole record when the car is
        never slower than half its median speed).
    """
    v = np.asarray(speed, dtype=float)
    fast = np.r_[False, v >= max(0.5 * float(np.median(v)), 1.0), False]
    edges = np.flatnonzero(np.diff(fast.astype(int)))
    runs = zip(edges[::2], edges[1::2])
    return [slice(int(a), int(b)) for a, b in runs if (b - a) / fs >= min_duration]


def _delay_factor(delay, theta, bin_width: float = 0.25, n_grid: int = 2048) -> np.ndarray:
    """The mean of exp(-i theta d) over the samples' delays d [samples] from the front wheels'
    road to the rear wheels' reading of it, at the angular frequencies ``theta`` [rad per
    sample], shape ``theta.shape``.

    At constant speed d is the wheelbase's delay and the factor that delay's: the constant-speed
    normal matrix is then the exact one. At varying speed the delay drifts, and at a few hertz
    its phase turns by radians in seconds: the mean speed's factor couples the front and rear
    roads where the data do not. Measured on drives of 6-22 m/s: 29-39 iterations of
    :func:`preview_roads_varying`'s conjugate gradients with the mean speed's factor, 16-31
    with this one; 13-16 either way at +-4 %. The delays are binned ``bin_width`` samples wide
    and the factor computed on ``n_grid`` frequencies and interpolated (it is smooth on the
    scale of one over the delays' range)."""
    counts, edges = np.histogram(delay, bins=max(1, int(np.ptp(delay) / bin_width) + 1))
    share, width, first = counts / counts.sum(), edges[1] - edges[0], 0.5 * (edges[0] + edges[1])
    grid = np.linspace(0.0, float(theta[-1]) if theta.size else 0.0, n_grid)
    # sum_k share_k exp(-i grid_m (first + k width)): the bins' centres are evenly spaced, so
    # on the even grid it is a chirp z-transform (n log n where the direct sum took seconds on
    # drives of stops and starts, whose delays span hundreds of samples)
    turn = np.exp(-1j * (grid[1] - grid[0]) * width)
    on_grid = np.exp(-1j * grid * first) * signal.czt(share, m=n_grid, w=turn, a=1.0)
    return np.interp(theta, grid, on_grid.real) + 1j * np.interp(theta, grid, on_grid.imag)


def end_weight(n_time: int, fs: float, keep: float = 1.0, fade: float = 1.0) -> np.ndarray:
    """Weight of the interior estimate in :func:`blend_ends`: 0 near the ends, 1 in the middle.

    Parameters
    ----------
    n_time : int
        Samples in the record.
    fs : float
        Sample rate [Hz].
    keep : float
        Time [s] at each end where the weight is 0.
    fade : float
        Time [s] over which it then rises to 1 (raised cosine).

    Returns
    -------
    ndarray, shape (n_time,)
        The weight.
    """
    w = np.ones(n_time)
    reach = min(int(np.ceil((keep + fade) * fs)) + 1, n_time)  # samples from an end below 1
    t = np.arange(reach) / fs  # from the nearer end [s]
    duration = (n_time - 1) / fs
    for rows, edge in ((slice(0, reach), t), (slice(n_time - reach, n_time), duration - t[::-1])):
        edge = np.minimum(edge, duration - edge)
        ramp = np.clip((edge - keep) / fade, 0.0, 1.0)
        w[rows] = 0.5 - 0.5 * np.cos(np.pi * ramp)
    return w


def _butter(order: int, cutoff: float, btype: str, fs: float) -> np.ndarray:
    """A Butterworth filter's second-order sections (designed once per record's rate)."""
    return _butter_design(order, cutoff, btype, fs).copy()


@lru_cache(maxsize=32)
def _butter_design(order, cutoff, btype, fs):
    return signal.butter(order, cutoff, btype=btype, fs=fs, output="sos")


def band_difference(interior, ends, fs: float, band) -> np.ndarray:
    """``interior - ends`` inside ``band``: what :func:`blend_ends` adds to ``ends``.

    The low-pass part runs on the worker thread (:func:`roadss.core.threads.background`): call it
    on another thread.

    Parameters
    ----------
    interior, ends : array_like, shape (n_roads, n_time)
        Two estimates at ``fs``.
    fs : float
        Sample rate [Hz].
    band : (float, float)
        Frequencies [Hz] below and above which the difference is removed (zero-phase
        Butterworth filters of order 2 and 4); the upper one may be None.

    Returns
    -------
    ndarray, shape (n_roads, n_time)
        The difference less its content outside the band.
    """
    difference = np.asarray(interior, dtype=float) - np.asarray(ends, dtype=float)
    low, high = band
    below = background().submit(
        signal.sosfiltfilt, _butter(2, float(low), "lowpass", float(fs)), difference, axis=1
    )
    above = 0.0
    if high is not None and high < 0.5 * fs:  # scipy's filter loops release the GIL
        high_sos = _butter(4, float(high), "highpass", float(fs))
        above = signal.sosfiltfilt(high_sos, difference, axis=1)
    outside = below.result()
    outside += above
    difference -= outside
    return difference


def blend_ends(
    interior,
    ends,
    fs: float,
    band,
    keep: float = 1.0,
    fade: float = 1.0,
    factor: int = 1,
    f_pass: float = None,
    on_coarse=None,
) -> tuple:
    """``interior`` in the middle of the record, ``ends`` near its ends, crossfaded.

    Outside ``band`` both take ``ends``' content (the exact smoother's longest wavelengths, and
    the short ones the preview was not computed for), so that the crossfade joins two estimates
    that differ only by their errors: the blend is ``ends + w band_difference(interior, ends)``
    with ``w = end_weight(...)``. An ``interior`` solved on the record decimated by ``factor``
    (it carries nothing above ``f_pass``) meets ``ends`` decimated the same way
    (:func:`roadss.core.resampling.decimate`), and the band difference is interpolated back, half
    of the rows on the worker thread (:func:`roadss.core.threads.by_rows`; all of them here when
    ``on_coarse`` runs there meanwhile): call it from another thread.

    Parameters
    ----------
    interior : array_like, shape (n_roads, n_coarse)
        The preview smoother's roads, at ``fs / factor``.
    ends : array_like, shape (n_roads, n_time)
        The time-domain smoother's, at ``fs``.
    fs : float
        Sample rate of ``ends`` [Hz].
    band : (float, float)
        As for :func:`band_difference`.
    keep, fade : float
        As for :func:`end_weight`.
    factor : int
        Rate factor between ``ends`` and ``interior``.
    f_pass : float, optional
        Highest frequency [Hz] of ``interior`` (required with ``factor`` > 1).
    on_coarse : callable, optional
        A function of the blend at ``fs / factor``, run on the worker thread while the blend
        is interpolated back (e.g. its class fit).

    Returns
    -------
    blend : ndarray, shape (n_roads, n_time)
        The blend at ``fs``.
    coarse : ndarray, shape (n_roads, n_coarse)
        The blend at ``fs / factor`` (``blend`` itself for ``factor`` 1).
    result
        ``on_coarse(coarse)`` (None without it).
    """
    ends = np.asarray(ends, dtype=float)
    n_time = ends.shape[1]
    w = end_weight(n_time, fs, keep, fade)
    if factor == 1:
        blend = ends + w * band_difference(interior, ends, fs, band)
        return blend, blend, None if on_coarse is None else on_coarse(blend)
    if f_pass is None:
        raise ValueError("f_pass is required when factor > 1")
    coarse_ends = by_rows(decimate, ends, factor, fs, f_pass)
    difference = band_difference(interior, coarse_ends, fs / factor, band)
    coarse = difference * w[::factor]
    coarse += coarse_ends
    side = None if on_coarse is None else background().submit(on_coarse, coarse)
    if side is None:
        blend = by_rows(interpolate, difference, factor, fs, f_pass, n_time)
    else:
        blend = interpolate(difference, factor, fs, f_pass, n_time)
    inner = np.flatnonzero(w == 1.0)  # w weighs only the ends
    if inner.size:
        blend[:, : inner[0]] *= w[: inner[0]]
        blend[:, inner[-1] + 1 :] *= w[inner[-1] + 1 :]
    else:
        blend *= w
    blend += ends
    return blend, coarse, None if side is None else side.result()
