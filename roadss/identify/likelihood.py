"""The likelihoods that identification maximises: exact (innovations) and Whittle (spectrum).

The exact log-likelihood is that of the steady-state filter's innovations
(:meth:`~roadss.filter.steady_state.SteadyStateFilter.stationary_innovations`) on the record
decimated to :data:`IDENTIFY_RATE` and detrended; its Fisher information

    I_ij = sum_k de_k/dθ_i' S^-1 de_k/dθ_j + N/2 tr(S^-1 dS/dθ_i S^-1 dS/dθ_j)

comes from one run per parameter at a small step. The Whittle likelihood has the rear wheels
follow the front wheels' road a wheelbase later (the exact one treats the wheel roads as
independent). A profiled reference road makes the road a measured input: the road states are
observed with a small noise. A channel's gain (``gain_<channel>``) scales its row of the
model's outputs: the measured channel is that factor times what the car's model says.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import signal

from roadss.core.validation import check_choice, check_positive
from roadss.filter.augment import AugmentedModel, augment
from roadss.filter.noise import measurement_covariance
from roadss.filter.preview import road_spectrum
from roadss.filter.road_level import SEGMENT, tapered_spectrum, track_response
from roadss.filter.steady_state import SteadyStateFilter
from roadss.identify.parameters import SPEED_SCALE, gains, parameter_values, scaled_vehicle
from roadss.road.distance import distance_from_speed, speed_profile
from roadss.road.iso8608 import class_gd_n0
from roadss.vehicle.files import vehicle_template
from roadss.vehicle.models import group_matrix
from roadss.vehicle.params import FullCarParams

__all__ = [
    "CONSTANT",
    "IDENTIFY_RATE",
    "PIECE_SPREAD",
    "ExactLikelihood",
    "WhittleLikelihood",
    "innovation_information",
    "log_likelihood",
    "prepare_record",
    "reference_roads",
    "stationary_pieces",
]

#: Records are decimated to about this rate [Hz] before identification: a car's body and wheel
#: modes lie below 20 Hz, so the likelihood at a higher rate costs more and says no more.
IDENTIFY_RATE = 200.0
#: Relative speed range [ptp / mean] within which a record is one stationary piece.
CONSTANT = 0.01
#: Relative speed range [ptp / mean] beyond which a piece of a record at varying speed is not
#: taken as stationary by the Whittle likelihood: the wheelbase's delay moves by as much.
PIECE_SPREAD = 0.1


class ExactLikelihood:
    """The exact log-likelihood of the record, a function of log factors and log road level.

    Calling it with ``theta`` (log factors of the free parameters, or a position's offset [m]:
    :func:`~roadss.identify.parameters.parameter_values`, then the log of Gd(n0) / gd0 when the
    level is fitted) returns the log-likelihood [nats], the innovations, shape
    (n_z, n_time), and their covariance, shape (n_z, n_z).

    Parameters
    ----------
    vehicle : Vehicle
        The prior car.
    free : tuple of str
        The free parameters (:func:`~roadss.identify.parameters.free_parameters`), in the order
        of ``theta``'s first entries.
    gd0 : float
        Reference road level [m^3]; with ``fit_level`` the last entry of ``theta`` is the log of
        Gd(n0) / gd0.
    fit_level : bool
        Whether ``theta`` ends with the road level.
    data : tuple
        The record from :func:`prepare_record`.
    names : tuple of str
        The measured outputs' names.
    n_low : float
        Shaping-filter cut-off [cycles/m].
    """

    def __init__(self, vehicle, free, gd0, fit_level, data, names, n_low):
        self.vehicle, self.free, self.gd0, self.fit_level = vehicle, free, gd0, fit_level
        # reference: (road samples, their noise variance) or None; the speed a number, or the
        # profile at the record's samples when it varies
        self.z, self.R, self.fs, speed, self.reference = data
        self.profile = speed
        self.speed = float(np.mean(speed))  # the road filter's time scale
        self.names, self.n_low = names, n_low

    def model(self, theta) -> AugmentedModel:
        """The road-augmented model at ``theta`` (road states observed too with a reference).

        Parameters
        ----------
        theta : ndarray, shape (n_free,) or (n_free + 1,)
            Log factors, then the log of Gd(n0) / gd0 when the level is fitted.

        Returns
        -------
        AugmentedModel
            The model the filter runs on.
        """
        factors = parameter_values(self.free, theta)
        level = float(np.exp(theta[-1])) if self.fit_level else 1.0
        car = scaled_vehicle(self.vehicle, factors)
        aug = augment(
            car.linear_model(),
            self.names,
            self.fs,
            self.speed,
            self.gd0 * level,
            self.n_low,
        )
        aug = dataclasses.replace(aug, H=self.gains(factors)[:, None] * aug.H)
        if self.reference is None:
            return aug
        rows = np.zeros((len(aug.road_index), aug.F.shape[0]))
        rows[np.arange(len(aug.road_index)), aug.road_index] = 1.0
        return dataclasses.replace(aug, H=np.vstack([aug.H, rows]))

    def gains(self, factors) -> np.ndarray:
        """Each measured channel's gain: 1 unless ``gain_<channel>`` is free.

        Parameters
        ----------
        factors : dict
            The free parameters' values (:func:`~roadss.identify.parameters.parameter_values`).

        Returns
        -------
        ndarray, shape (n_z,)
            The factor by which each channel of ``names`` reads the model's output.
        """
        found = gains(factors)
        return np.array([found.get(name, 1.0) for name in self.names])

    @staticmethod
    def information(base, runs, h):
        """Gradient and Fisher information from the base run and one run per coordinate."""
        return innovation_information(base, runs, h)

    def __call__(self, theta) -> tuple:
        """Log-likelihood, innovations and their covariance at ``theta``."""
        aug = self.model(theta)
        R = self.R
        if self.reference is not None:
            roads, var = self.reference
            n_r = roads.shape[0]
            R = np.block(
                [[R, np.zeros((R.shape[0], n_r))], [np.zeros((n_r, R.shape[0])), var * np.eye(n_r)]]
            )
        ss = SteadyStateFilter(aug, R)
        e, ll = ss.stationary_innovations(self.z)
        return ll, e, ss.S


class WhittleLikelihood(ExactLikelihood):
    """The Whittle (frequency-domain) log-likelihood, the rear wheels following the front ones.

    The rear wheels' roads are the front wheels' a wheelbase later (full and pitch models;
    independent roads for the others).

    Per frequency of the record's Hann-tapered transform Z (normalised so that E[Z Z^H] is the
    per-sample spectrum), Z is complex Gaussian of covariance
    Sigma = T P S P^H T^H + R (:mod:`roadss.filter.preview`'s model): the log-likelihood is
    -sum_f (log det Sigma + Z^H Sigma^-1 Z) over 0.2 Hz to 0.8 of the Nyquist frequency, and
    the Fisher information sum_f tr(Sigma^-1 dSigma_i Sigma^-1 dSigma_j).

    At a varying speed (more than :data:`CONSTANT` of its mean) the record is cut into pieces
    of about :data:`~roadss.filter.road_level.SEGMENT` seconds, each stationary at its own mean
    speed (the wheelbase's delay and the road's time scale are that speed's), whose
    frequencies' terms add: a locally stationary Whittle likelihood. A piece whose speed spans
    more than :data:`PIECE_SPREAD` of its mean (a start or a stop) is left out.

    Calling it with ``theta`` returns the log-likelihood [nats] and the covariance per
    frequency, shape (n_f, n_z, n_z).

    Parameters
    ----------
    vehicle : Vehicle
        The prior car.
    free : tuple of str
        The free parameters (:func:`~roadss.identify.parameters.free_parameters`), in the order
        of ``theta``'s first entries.
    gd0 : float
        Reference road level [m^3]; with ``fit_level`` the last entry of ``theta`` is the log of
        Gd(n0) / gd0.
    fit_level : bool
        Whether ``theta`` ends with the road level.
    data : tuple
        The record from :func:`prepare_record`.
    names : tuple of str
        The measured outputs' names.
    n_low : float
        Shaping-filter cut-off [cycles/m].
    """

    def __init__(self, vehicle, free, gd0, fit_level, data, names, n_low):
        super().__init__(vehicle, free, gd0, fit_level, data, names, n_low)
        if self.reference is not None:
            raise ValueError("likelihood='whittle' does not take a reference road; use 'exact'")
        band = (0.2, 0.4 * self.fs)
        # (transform, angular frequencies, speed) of each stationary piece
        self.pieces = [
            tapered_spectrum(self.z[:, piece], self.fs, band)[:2] + (v,)
            for piece, v in stationary_pieces(self.profile, self.z.shape[1], self.fs)
        ]
        self.Z = np.concatenate([Z for Z, _, _ in self.pieces])

    def __call__(self, theta) -> tuple:
        """Log-likelihood and the covariance per frequency at ``theta``."""
        factors = parameter_values(self.free, theta)
        level = float(np.exp(theta[-1])) if self.fit_level else 1.0
        car = scaled_vehicle(self.vehicle, factors)
        model = car.linear_model()
        gains = self.gains(factors)[None, :, None]
        # each piece at its speed as read, times the speed channel's scale where it is free
        speeds = [v * factors.get(SPEED_SCALE, 1.0) for _, _, v in self.pieces]
        T = np.concatenate(
            [
                gains * track_response(model, self.names, w, v)
                for (_, w, _), v in zip(self.pieces, speeds)
            ]
        )
        road = np.concatenate(
            [
                road_spectrum(w, v, self.gd0 * level, self.n_low, self.fs)
                for (_, w, _), v in zip(self.pieces, speeds)
            ]
        )
        sigma = np.einsum("fsi,f,fti->fst", T, road, np.conj(T)) + self.R[None]
        L = np.linalg.cholesky(sigma)
        logdet = 2 * np.sum(np.log(np.abs(np.diagonal(L, axis1=1, axis2=2))))
        white = np.linalg.solve(L, self.Z[:, :, None])[:, :, 0]
        return -float(logdet + np.sum(np.abs(white) ** 2)), sigma, None

    @staticmethod
    def information(base, runs, h):
        """Gradient and Fisher information from the base run and one run per coordinate."""
        ll0, sigma0, _ = base
        inv = np.linalg.inv(sigma0)
        grad = np.array([(r[0] - ll0) / h for r in runs])
        d = [inv @ ((r[1] - sigma0) / h) for r in runs]
        p = len(runs)
        info = np.empty((p, p))
        for i in range(p):
            for j in range(i, p):
                info[i, j] = info[j, i] = np.real(np.einsum("fab,fba->", d[i], d[j]))
        return grad, info


def stationary_pieces(speed, n: int, fs: float) -> list:
    """The record's pieces that the Whittle likelihood takes as stationary, each at its speed.

    Parameters
    ----------
    speed : float or ndarray, shape (n,)
        Speed [m/s], or its profile at the record's samples.
    n : int
        The record's samples.
    fs : float
        Its rate [Hz].

    Returns
    -------
    list of (slice, float)
        The whole record at its mean speed when the speed is constant within :data:`CONSTANT`;
        otherwise pieces of about :data:`~roadss.filter.road_level.SEGMENT` seconds at their
        mean speeds, those spanning more than :data:`PIECE_SPREAD` of it left out.

    Raises
    ------
    ValueError
        When every piece spans more than that (no piece is stationary).
    """
    v = np.asarray(speed, dtype=float)
    if v.ndim == 0 or np.ptp(v) <= CONSTANT * np.mean(v):
        return [(slice(0, n), float(np.mean(v)))]
    edges = np.linspace(0, n, max(1, int(n // (SEGMENT * fs))) + 1).astype(int)
    pieces = [
        (slice(a, b), float(np.mean(v[a:b])))
        for a, b in zip(edges[:-1], edges[1:])
        if np.ptp(v[a:b]) <= PIECE_SPREAD * np.mean(v[a:b])
    ]
    if not pieces:
        raise ValueError(
            f"speed varies by more than {PIECE_SPREAD:.0%} within every {SEGMENT:g} s of the "
            "record: no piece is stationary for likelihood='whittle'; use 'exact'"
        )
    return pieces


def innovation_information(base, runs, h):
    """Gradient and Fisher information from the base run and one run per coordinate.

    Parameters
    ----------
    base : tuple
        ``(log-likelihood, innovations, their covariance)`` at ``theta``.
    runs : list of tuple
        The same at ``theta`` plus ``h`` in each coordinate.
    h : float
        The step in each coordinate.

    Returns
    -------
    grad : ndarray, shape (n,)
        Gradient of the log-likelihood by finite differences.
    info : ndarray, shape (n, n)
        Fisher information (module docstring).
    """
    ll0, e0, S0 = base
    N = e0.shape[1]
    Sinv = np.linalg.inv(S0)
    grad = np.array([(r[0] - ll0) / h for r in runs])
    de = [(r[1] - e0) / h for r in runs]
    dS = [Sinv @ (r[2] - S0) / h for r in runs]
    p = len(runs)
    info = np.empty((p, p))
    Sde = [Sinv @ d for d in de]
    for i in range(p):
        for j in range(i, p):
            info[i, j] = info[j, i] = np.einsum("ik,ik->", de[i], Sde[j]) + 0.5 * N * np.trace(
                dS[i] @ dS[j]
            )
    return grad, info


def reference_roads(reference, model, wheelbase, distance):
    """The reference road under each of the model's roads at each sample, and the samples.

    Parameters
    ----------
    reference : ProfileData
        The profiled road (columns ``left`` and ``right``, or one for both tracks).
    model : {"quarter", "pitch", "roll", "full"}
        The model whose roads are wanted.
    wheelbase : float
        Distance [m] from the front to the rear axle.
    distance : ndarray, shape (n_time,)
        The front axle's distance [m] on the reference at each sample.

    Returns
    -------
    roads : ndarray, shape (n_roads, n_kept)
        The reference under each of the model's roads [m], at the kept samples.
    keep : ndarray of bool, shape (n_time,)
        The samples with both axles on the reference.
    """
    tracks = reference.tracks
    if "left" in tracks and "right" in tracks:
        left, right = tracks["left"], tracks["right"]
    elif len(tracks) == 1:
        left = right = next(iter(tracks.values()))
    else:
        raise ValueError(
            f"reference {reference.path!r} needs columns left and right (or one elevation "
            f"column for both tracks); it has {', '.join(tracks)}"
        )
    x = reference.distance
    front, rear = distance, distance - wheelbase
    keep = (rear >= x[0]) & (front <= x[-1])
    if keep.sum() < 64:
        raise ValueError(
            f"reference {reference.path!r} covers {x[0]:g}-{x[-1]:g} m, and under both axles "
            f"only {int(keep.sum())} samples of the drive (front axle at 0 m at the first sample, "
            f"rear axle {wheelbase:g} m behind): at least 64 are needed"
        )
    wheels = np.vstack(
        [
            np.interp(pos[keep], x, track)
            for pos, track in ((front, left), (front, right), (rear, left), (rear, right))
        ]
    )
    return group_matrix(model) @ wheels, keep


def prepare_record(observations, speed, vehicle, reference, reference_noise, noise_floor_rel):
    """The record as the likelihood sees it, decimated to about :data:`IDENTIFY_RATE`.

    The measurements (and the reference roads) are cut to the reference's span, decimated and
    detrended.

    Parameters
    ----------
    observations : Observations
        Measured outputs of the model.
    speed : float or array_like, shape (n_time,)
        Speed [m/s].
    vehicle : Vehicle
        The car (its wheelbase places the reference under the rear axle).
    reference : ProfileData or None
        The profiled road, if any.
    reference_noise : float
        Standard deviation [m] of the reference's error.
    noise_floor_rel : float
        Lower bound of each channel's noise variance relative to its variance.

    Returns
    -------
    tuple
        ``(z, R, fs, speed, ref)``: the record, shape (n_z [+ n_roads], n_dec), the
        measurement-noise covariance, the rate [Hz], the speed [m/s] (its mean when constant
        within :data:`CONSTANT`, else its profile, shape (n_dec,)), and (reference roads, their
        noise variance [m^2]) or None.
    """
    z = np.asarray(observations.signals, dtype=float)
    fs = 1.0 / float(observations.time[1] - observations.time[0])
    v = speed_profile(check_positive("speed", speed) if np.ndim(speed) == 0 else speed, z.shape[1])
    n_meas = z.shape[0]
    if reference is not None:
        wheelbase = getattr(vehicle.params(), "wheelbase", None)
        if wheelbase is None:  # quarter and roll models: the paper's car's
            wheelbase = FullCarParams().wheelbase
        roads, keep = reference_roads(
            reference, observations.model, wheelbase, distance_from_speed(v, fs)
        )
        z, v = np.vstack([z[:, keep], roads]), v[keep]
    q = int(fs // IDENTIFY_RATE)
    if q >= 2:
        z = signal.decimate(z, q, n=8, axis=1, zero_phase=True)
        fs, v = fs / q, v[::q][: z.shape[1]]
    z = signal.detrend(z, axis=1, type="linear")
    R = measurement_covariance(z[:n_meas], fs, noise_floor_rel)
    ref = None
    if reference is not None:
        ref = (z[n_meas:], check_positive("reference_noise", reference_noise) ** 2)
    constant = np.ptp(v) <= CONSTANT * np.mean(v)
    return z, R, fs, (float(v.mean()) if constant else v), ref


def log_likelihood(
    observations,
    speed,
    vehicle=None,
    gd_n0: float = None,
    reference=None,
    reference_noise: float = 1e-4,
    noise_floor_rel: float = 1e-3,
    n_low: float = 0.011,
    likelihood: str = "exact",
) -> float:
    """The log-likelihood that identification maximises, for one car and road level.

    The function :func:`~roadss.identify.identification.identify_vehicle` maximises.

    Parameters
    ----------
    observations : Observations
        Measured outputs of the model.
    speed : float or array_like, shape (n_time,)
        Speed [m/s].
    vehicle : Vehicle, optional
        The car (default the paper's car of the observations' model).
    gd_n0 : float, optional
        Road level [m^3] (default class C's).
    reference, reference_noise, noise_floor_rel, n_low, likelihood
        As for :func:`~roadss.identify.identification.identify_vehicle`.

    Returns
    -------
    float
        The exact log-likelihood of the decimated, detrended record [nats].
    """
    vehicle = vehicle_template(observations.model) if vehicle is None else vehicle
    gd0 = class_gd_n0("C") if gd_n0 is None else check_positive("gd_n0", gd_n0)
    data = prepare_record(observations, speed, vehicle, reference, reference_noise, noise_floor_rel)
    kind = (
        WhittleLikelihood
        if check_choice("likelihood", likelihood, ("exact", "whittle")) == "whittle"
        else ExactLikelihood
    )
    return kind(vehicle, (), gd0, False, data, observations.names, n_low)(np.zeros(0))[0]
