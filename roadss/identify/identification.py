"""Grey-box identification of a car from its own drive: maximum likelihood of the innovations.

The road-augmented model (:mod:`roadss.filter.augment`) says how a car of given masses,
springs, dampers and tyres responds to an ISO-shaped random road of level Gd(n0). Its exact
log-likelihood (:meth:`~roadss.filter.steady_state.SteadyStateFilter.stationary_innovations`)
is maximised over the log of chosen parameters and of Gd(n0), from the vehicle file's values
(or the paper's car), inside bounds. The maximisation is Fisher scoring with a
Levenberg-Marquardt safeguard: one run per parameter, at a small step, gives both the gradient
and the innovations' sensitivities, from which the Fisher information is

    I_ij = sum_k de_k/dθ_i' S^-1 de_k/dθ_j + N/2 tr(S^-1 dS/dθ_i S^-1 dS/dθ_j).

Its inverse at the optimum gives the standard errors and the correlations of the estimates.

Identifiability: scaling every mass, inertia, stiffness and damping rate by one factor leaves
the equations of motion, hence every response to the road, unchanged, so no drive can tell the
scale; one parameter is held at its prior value (the front unsprung mass by default: wheel, hub
and brake are design data that no payload or tyre pressure changes) and the others are
identified relative to it. The road estimate does not depend on that choice, since the responses
do not. The payload alone (``"payload"``: the sprung mass and its inertias by one factor) is
identifiable against the fixed rest of the car.

``"all"`` frees the payload with the wheel masses, springs, dampers and tyres, but not the
roll and pitch inertias on their own: the road model treats the four wheel roads as independent,
while the rear wheels follow the front ones a wheelbase later, so the pitch and roll
excitation the model expects is not the car's, and inertias freed separately absorb the
difference (measured: +14 % and -16 % at z-scores of 2.4 and 3.4 on a 60 s, 20 dB drive, band
MAC 0.959 against 0.997 with the car's own inertias; with the payload factor instead, the road
estimate equals the true car's to 1e-4). The Whittle likelihood (``likelihood="whittle"``)
has the rear wheels follow the front ones and identifies the inertias without that bias.

A profiled calibration section (``reference``) makes the road a measured input: the road states
are observed with a small noise, so the likelihood becomes the road's own (which depends on
Gd(n0) only) times the responses' given the road.
"""

from __future__ import annotations

import dataclasses
import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import signal

from roadss.core.validation import check_choice, check_positive
from roadss.filter.augment import AugmentedModel, augment
from roadss.filter.noise import measurement_covariance
from roadss.filter.road_level import tapered_spectrum, track_response
from roadss.filter.steady_state import SteadyStateFilter
from roadss.vehicle.characteristics import Bilinear, Linear

__all__ = [
    "FIXED",
    "IDENTIFY_RATE",
    "Identification",
    "Parameter",
    "free_parameters",
    "identify_vehicle",
    "log_likelihood",
    "scaled_vehicle",
]

#: Records are decimated to about this rate [Hz] before identification: a car's body and wheel
#: modes lie below 20 Hz, so the likelihood at a higher rate costs more and says no more.
IDENTIFY_RATE = 200.0

#: The parameter held at its prior value by default, per model (the scale no drive can tell).
FIXED = {"quarter": "mu", "pitch": "mu_front", "roll": "mu_left", "full": "mu_front"}

#: Fields scaled together by the ``payload`` parameter (those the model has).
PAYLOAD = ("ms", "ix", "iy")

#: Geometry: known from the drawing, never identified.
GEOMETRY = ("a1", "a2", "b1", "b2")

#: Tyre damping: the vehicle file's (none by default); identified only when named and the
#: prior has some (a factor on zero cannot move), never by ``"all"``.
TYRE_DAMPING = ("ct", "ct_front", "ct_rear", "ct_left", "ct_right")

#: Default bounds of every factor on the prior value.
BOUNDS = (1.0 / 3.0, 3.0)

_STEP = 1e-5  # finite-difference step in the log of a parameter


def _fields(model: str) -> tuple:
    from roadss.vehicle.files import PARAM_CLASSES

    return tuple(f.name for f in dataclasses.fields(PARAM_CLASSES[model]))


def _dynamic_fields(model: str) -> tuple:
    """The masses, springs, dampers and tyre rates: what ``"all"`` frees (but one)."""
    return tuple(n for n in _fields(model) if n not in GEOMETRY + TYRE_DAMPING)


def free_parameters(model: str, identify="payload", fixed: str = None, vehicle=None) -> tuple:
    """The parameters a choice of ``identify`` frees, checked.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.
    identify : {"none", "payload", "all"} or sequence of str
        ``"payload"``: the sprung mass and its inertias by one factor; ``"all"``: the payload
        and every wheel mass, spring, damper and tyre rate but ``fixed``; or field names of the
        model's parameters (:mod:`roadss.vehicle.params`), ``"payload"`` among them if wanted
        (the inertias ``ix``, ``iy`` on their own are biased: module docstring), and
        ``<damper>_ratio`` (e.g. ``cs_front_ratio``) for a damper's rebound-to-compression
        ratio; tyre damping (``ct_front``, ...) when the prior car has some.
    fixed : str, optional
        The parameter held for the scale (default :data:`FIXED` of the model).
    vehicle : Vehicle, optional
        The prior car: with ``"all"``, each of its bilinear dampers' ratios is free too.

    Returns
    -------
    tuple of str
        The free parameters.
    """
    dynamic = _dynamic_fields(model)
    fixed = FIXED[model] if fixed is None else fixed
    if fixed not in dynamic:
        raise ValueError(f"fixed must be one of {', '.join(dynamic)}; got {fixed!r}")
    if isinstance(identify, str):
        if identify == "none":
            return ()
        if identify == "payload":
            return ("payload",)
        if identify == "all":
            ratios = tuple(
                f"{n}_ratio"
                for n in dynamic
                if vehicle is not None and isinstance(vehicle.values[n], Bilinear)
            )
            if fixed in PAYLOAD:
                return tuple(n for n in dynamic if n != fixed) + ratios
            rest = tuple(n for n in dynamic if n not in PAYLOAD and n != fixed)
            return ("payload",) + rest + ratios
        identify = [s.strip() for s in identify.split(",") if s.strip()]
    names = tuple(identify)
    dampers = [f"{n}_ratio" for n in dynamic if n.startswith("cs")]
    tyres = [n for n in _fields(model) if n in TYRE_DAMPING]
    for name in names:
        if name in tyres:
            if vehicle is None or not vehicle.values[name] > 0:
                raise ValueError(
                    f"{name} is 0 in the prior car: a factor cannot move it; give the vehicle "
                    f"file a prior value (N s/m) to identify it"
                )
        elif name not in dynamic and name != "payload" and name not in dampers:
            raise ValueError(
                f"cannot identify {name!r} of a {model} car: choose among payload, "
                f"{', '.join(dynamic)}, {', '.join(dampers)}, {', '.join(tyres)} (geometry is "
                "not identified)"
            )
    if len(set(names)) != len(names):
        raise ValueError(f"a parameter is named twice in {', '.join(names)}")
    covered = set(names) - {"payload"} - set(dampers)
    if "payload" in names:
        both = covered & set(PAYLOAD)
        if both:
            raise ValueError(
                f"payload already scales {', '.join(sorted(both))}: name one or the other"
            )
        covered |= set(PAYLOAD) & set(dynamic)
    if covered == set(dynamic):
        raise ValueError(
            "these free parameters leave the scale undetermined: the responses do not change when "
            "every mass, stiffness and damping rate is scaled together, so one must stay fixed "
            f"(e.g. leave out {fixed})"
        )
    return names


def scaled_vehicle(vehicle, factors: dict):
    """The vehicle with parameters multiplied by factors (a spring or damper: all its forces).

    Parameters
    ----------
    vehicle : Vehicle
        The car.
    factors : dict
        ``{name: factor}``; ``"payload"`` scales the sprung mass and its inertias;
        ``"<damper>_ratio"`` is not a factor but the damper's rebound-to-compression ratio (a
        bilinear damper of the same mean rate).

    Returns
    -------
    Vehicle
        The scaled car.
    """
    from roadss.vehicle.files import Vehicle

    values = dict(vehicle.values)
    for name, factor in factors.items():
        if name.endswith("_ratio"):  # a damper's rebound/compression ratio, its mean kept
            field = name[: -len("_ratio")]
            mean = values[field].linear_rate()
            values[field] = Bilinear(2 * mean / (1 + factor), 2 * mean * factor / (1 + factor))
            continue
        targets = [n for n in PAYLOAD if n in values] if name == "payload" else [name]
        for target in targets:
            value = values[target]
            values[target] = value * factor if isinstance(value, float) else value.scaled(factor)
    return Vehicle(vehicle.model, values)


@dataclass(frozen=True)
class Parameter:
    """One identified parameter.

    Attributes
    ----------
    name : str
        Field name, or ``"payload"`` (a factor on the sprung mass and inertias).
    prior : float
        Its value in the prior vehicle (a bilinear or tabulated characteristic: its linearised
        rate; the payload: 1).
    value : float
        The identified value, same unit.
    standard_error : float
        From the Fisher information, same unit (``nan`` where it is singular).
    """

    name: str
    prior: float
    value: float
    standard_error: float


@dataclass(frozen=True)
class Identification:
    """What :func:`identify_vehicle` found.

    Attributes
    ----------
    vehicle : Vehicle
        The identified car (the prior with the free parameters set).
    parameters : tuple of Parameter
        The free parameters, then ``gd_n0`` (the road level [m^3]).
    covariance : ndarray, shape (n, n)
        Covariance of the estimates' logarithms (the inverse Fisher information), in the order
        of ``parameters`` (the road level last, when it was fitted).
    log_likelihood : float
        At the optimum, of the decimated record.
    iterations : int
        Scoring iterations.
    converged : bool
        Whether the expected gain of a further step fell below 1e-3 nats.
    fixed : str
        The parameter held for the scale.
    fs : float
        Rate of the record identified [Hz].
    reference : bool
        Whether a profiled reference road was used.
    at_bounds : tuple of str
        Parameters that ended at a bound (their standard errors do not hold: widen ``bounds``
        or question the prior).
    """

    vehicle: object
    parameters: tuple
    covariance: np.ndarray
    log_likelihood: float
    iterations: int
    converged: bool
    fixed: str
    fs: float
    reference: bool
    at_bounds: tuple = ()

    @property
    def gd_n0(self) -> float:
        """The identified road level Gd(n0) [m^3]."""
        return self.parameters[-1].value

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the estimates, shape of ``covariance``."""
        se = np.sqrt(np.diag(self.covariance))
        return self.covariance / np.outer(se, se)

    @property
    def factors(self) -> dict:
        """``{name: value / prior}`` of the free parameters."""
        return {p.name: p.value / p.prior for p in self.parameters[:-1]}

    def summary(self) -> dict:
        """The identification as JSON-ready data.

        Returns
        -------
        dict
            Parameters (prior, value, standard error), correlation, log-likelihood, iterations,
            convergence, the fixed parameter, rate, whether a reference was used and the
            parameters at a bound.
        """
        return {
            "parameters": {
                p.name: {"prior": p.prior, "value": p.value, "standard_error": p.standard_error}
                for p in self.parameters
            },
            "correlation": np.round(self.correlation, 4).tolist(),
            "log_likelihood": self.log_likelihood,
            "iterations": self.iterations,
            "converged": self.converged,
            "fixed": self.fixed,
            "fs": self.fs,
            "reference": self.reference,
            "at_bounds": list(self.at_bounds),
        }

    def write(self, path) -> tuple:
        """Write the identified vehicle file and, beside it, ``<stem>.json`` (:meth:`summary`).

        Parameters
        ----------
        path : str or Path
            The vehicle file to write (``.toml``).

        Returns
        -------
        (Path, Path)
            The vehicle file and the JSON file.
        """
        from roadss.core.files import write_text

        path = Path(path)
        report = path.with_suffix(".json")
        text = json.dumps(self.summary(), indent=2, allow_nan=True) + "\n"
        return self.vehicle.write(path), write_text(report, text)


class _Likelihood:
    """The log-likelihood of the record as a function of the log factors and of the log of
    Gd(n0) / gd0."""

    def __init__(self, vehicle, free, gd0, fit_level, data, names, n_low):
        self.vehicle, self.free, self.gd0, self.fit_level = vehicle, free, gd0, fit_level
        # reference: (road samples, their noise variance) or None
        self.z, self.R, self.fs, self.speed, self.reference = data
        self.names, self.n_low = names, n_low

    def model(self, theta) -> AugmentedModel:
        from roadss.vehicle.models import build_model

        factors = dict(zip(self.free, np.exp(theta[: len(self.free)])))
        level = float(np.exp(theta[-1])) if self.fit_level else 1.0
        car = scaled_vehicle(self.vehicle, factors)
        aug = augment(
            build_model(car.model, car.params()),
            self.names,
            self.fs,
            self.speed,
            self.gd0 * level,
            self.n_low,
        )
        if self.reference is None:
            return aug
        rows = np.zeros((len(aug.road_index), aug.F.shape[0]))
        rows[np.arange(len(aug.road_index)), aug.road_index] = 1.0
        return dataclasses.replace(aug, H=np.vstack([aug.H, rows]))

    @staticmethod
    def information(base, runs, h):
        """Gradient and Fisher information from the base run and one run per coordinate."""
        return _information(base, runs, h)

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


class _Whittle(_Likelihood):
    """The Whittle (frequency-domain) log-likelihood, with the rear wheels' roads the front
    wheels' a wheelbase later (full and pitch models; independent roads for the others).

    Per frequency of the record's Hann-tapered transform Z (normalised so that E[Z Z^H] is the
    per-sample spectrum), Z is complex Gaussian of covariance
    Sigma = T P S P^H T^H + R (:mod:`roadss.filter.preview`'s model): the log-likelihood is
    -sum_f (log det Sigma + Z^H Sigma^-1 Z) over 0.2 Hz to 0.8 of the Nyquist frequency, and
    the Fisher information sum_f tr(Sigma^-1 dSigma_i Sigma^-1 dSigma_j)."""

    def __init__(self, vehicle, free, gd0, fit_level, data, names, n_low):
        super().__init__(vehicle, free, gd0, fit_level, data, names, n_low)
        if self.reference is not None:
            raise ValueError("likelihood='whittle' does not take a reference road; use 'exact'")
        self.Z, self.omega, _ = tapered_spectrum(self.z, self.fs, (0.2, 0.4 * self.fs))

    def __call__(self, theta) -> tuple:
        """Log-likelihood and the covariance per frequency at ``theta``."""
        from roadss.filter.preview import road_spectrum
        from roadss.vehicle.models import build_model

        factors = dict(zip(self.free, np.exp(theta[: len(self.free)])))
        level = float(np.exp(theta[-1])) if self.fit_level else 1.0
        car = scaled_vehicle(self.vehicle, factors)
        model = build_model(car.model, car.params())
        T = track_response(model, self.names, self.omega, self.speed)
        road = road_spectrum(self.omega, self.speed, self.gd0 * level, self.n_low, self.fs)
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


def _information(base, runs, h):
    """Gradient and Fisher information from the base run and one run per coordinate."""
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


def _maximise(loglik, theta, lo, hi, max_iter=40, tol=1e-3):
    """Fisher scoring with a Levenberg-Marquardt safeguard inside bounds."""
    p = theta.size
    base = loglik(theta)
    lam, converged, iterations = 1e-3, False, 0

    def runs_at(theta):
        points = [theta + _STEP * np.eye(p)[i] for i in range(p)]
        with ThreadPoolExecutor(2) as pool:
            return list(pool.map(loglik, points))

    while iterations < max_iter:
        iterations += 1
        grad, info = loglik.information(base, runs_at(theta), _STEP)
        blocked = ((theta <= lo) & (grad < 0)) | ((theta >= hi) & (grad > 0))
        free = ~blocked
        if not np.any(free):
            converged = True
            break
        accepted = False
        for _ in range(12):
            step = np.zeros(p)
            A = info[np.ix_(free, free)]
            A = A + lam * np.diag(np.diag(A))
            step[free] = np.linalg.solve(A, grad[free])
            new = np.clip(theta + step, lo, hi)
            gain = grad @ (new - theta)
            if gain < tol:
                converged = True
                break
            trial = loglik(new)
            if np.isfinite(trial[0]) and trial[0] > base[0]:
                theta, base, accepted = new, trial, True
                lam = max(lam / 10, 1e-6)
                break
            lam *= 10
        if converged or not accepted:  # no step improves the likelihood: not converged
            break
    _, info = loglik.information(base, runs_at(theta), _STEP)
    return theta, base[0], info, iterations, converged


def _reference_roads(reference, model, wheelbase, distance):
    """The reference road under each of the model's roads at each sample, and the samples."""
    from roadss.vehicle.models import group_matrix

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


def identify_vehicle(
    observations,
    speed,
    vehicle=None,
    free="all",
    fixed: str = None,
    reference=None,
    reference_noise: float = 1e-4,
    bounds=BOUNDS,
    noise_floor_rel: float = 1e-3,
    n_low: float = 0.011,
    gd_n0: float = None,
    fit_road_level: bool = True,
    nonlinear_rounds: int = 3,
    likelihood: str = "exact",
) -> Identification:
    """Identify a car's parameters (and the road level) from its drive by maximum likelihood.

    Parameters
    ----------
    observations : Observations
        Measured outputs of the model (:func:`roadss.io.sensors.observation_set`); each channel is
        detrended first (offsets and drifts do not carry the dynamics).
    speed : float or array_like, shape (n_time,)
        Speed [m/s]; the road filter uses its mean.
    vehicle : Vehicle, optional
        The prior car (default the paper's car of the observations' model). Identifying a
        nonlinear spring or damper scales its whole characteristic. For a nonlinear car the
        likelihood is that of the measurements less the response to the residual suspension
        forces at the states the nonlinear estimator finds
        (``linear_measurements_`` of :class:`~roadss.estimate.kalman.KalmanRoadEstimator`), and
        estimation and identification alternate ``nonlinear_rounds`` times.
    free : {"all", "payload"} or sequence of str
        What to identify (:func:`free_parameters`).
    fixed : str, optional
        The parameter held for the scale (default :data:`FIXED`).
    reference : ProfileData, optional
        The road driven (:func:`roadss.road.files.read_profile`: columns ``left`` and ``right``,
        or one for both tracks) with the front axle at distance 0 at the first sample and the
        rear axle a wheelbase behind; samples before the rear axle is on it or after the front
        axle leaves it are dropped.
    reference_noise : float
        Standard deviation [m] of the reference profile's error.
    bounds : (float, float)
        Bounds of each factor on the prior value (the road level is bounded by classes A-H).
    noise_floor_rel : float
        Lower bound of each channel's noise variance relative to its variance
        (:func:`roadss.filter.noise.measurement_covariance`).
    n_low : float
        Shaping-filter cut-off [cycles/m].
    gd_n0 : float, optional
        Starting road level [m^3] (default class C's).
    fit_road_level : bool
        Identify the road level too (False: hold it at ``gd_n0``).
    nonlinear_rounds : int
        Rounds of estimation and identification for a nonlinear car.
    likelihood : {"exact", "whittle"}
        The exact time-domain likelihood (independent wheel roads), or the Whittle
        frequency-domain one in which the rear wheels follow the front wheels' road (constant
        speed, no reference): the one to free the roll and pitch inertias with (module
        docstring).

    Returns
    -------
    Identification
        The identified car, the estimates with standard errors and correlations.
    """
    from roadss.io.sensors import Observations
    from roadss.road.iso8608 import class_gd_n0
    from roadss.vehicle.files import vehicle_template

    if not isinstance(observations, Observations):
        raise TypeError(
            "observations must be an Observations object (see roadss.io.sensors.observation_set)"
        )
    model = observations.model
    vehicle = vehicle_template(model) if vehicle is None else vehicle
    if vehicle.model != model:
        raise ValueError(
            f"vehicle describes a {vehicle.model} car; the observations are of {model}"
        )
    names = free_parameters(model, free, fixed, vehicle)
    fixed = FIXED[model] if fixed is None else fixed
    lo_f, hi_f = (float(b) for b in bounds)
    if not 0 < lo_f < 1 < hi_f:
        raise ValueError(f"bounds must be (low < 1 < high) factors, got {bounds!r}")
    gd0 = class_gd_n0("C") if gd_n0 is None else check_positive("gd_n0", gd_n0)
    ratios = tuple(n for n in names if n.endswith("_ratio"))
    rates = tuple(n for n in names if n not in ratios)
    ratio = {n: _ratio_of(vehicle.values[n[: -len("_ratio")]]) for n in ratios}
    vehicle = scaled_vehicle(vehicle, ratio)  # a linear damper whose ratio is free: bilinear
    log_bounds = np.log([lo_f, hi_f])
    check_choice("likelihood", likelihood, ("exact", "whittle"))
    if likelihood == "whittle" and np.ndim(speed) and np.ptp(speed) > 0.01 * np.mean(speed):
        raise ValueError("likelihood='whittle' needs a constant speed (within 1 %); use 'exact'")
    options = (reference, reference_noise, noise_floor_rel, n_low, likelihood)
    theta = np.zeros(len(rates) + fit_road_level)
    if vehicle.linear:
        args = (vehicle, speed, rates, fixed, gd0, fit_road_level, log_bounds)
        return _identify(observations, *args, theta, *options)
    from roadss.estimate.kalman import KalmanRoadEstimator

    check_positive("nonlinear_rounds", nonlinear_rounds)
    car, gd, ratio_se, start = vehicle, gd0, {}, dict(ratio)
    for _ in range(int(nonlinear_rounds)):
        # the measurements the current car's linearised model explains, then the car again
        estimator = KalmanRoadEstimator(
            model, vehicle=car, gd_n0=gd, noise_floor_rel=noise_floor_rel, n_low=n_low
        ).fit(observations, speed)
        linear = estimator.linear_measurements_
        if ratios:
            linear, ratio, ratio_se = _damper_ratios(
                estimator, car, ratios, observations, speed, gd
            )
        prior = scaled_vehicle(vehicle, ratio)
        args = (prior, speed, rates, fixed, gd0, fit_road_level, log_bounds)
        found = _identify(dataclasses.replace(observations, signals=linear), *args, theta, *options)
        car, gd = found.vehicle, found.gd_n0
        theta = np.log([p.value / p.prior for p in found.parameters][: theta.size])
    if not ratios:
        return found
    # the ratios' errors are taken as uncorrelated with the rates' (a separate least squares)
    k = len(rates)
    added = tuple(Parameter(n, start[n], ratio[n], ratio_se[n]) for n in ratios)
    variances = [(ratio_se[n] / ratio[n]) ** 2 for n in ratios]
    m = found.covariance.shape[0]
    cov = np.zeros((m + len(ratios),) * 2)
    order = list(range(k)) + list(range(m, m + len(ratios))) + list(range(k, m))
    cov[:m, :m] = found.covariance
    cov[m:, m:] = np.diag(variances)
    cov = cov[np.ix_(order, order)]
    parameters = found.parameters[:k] + added + found.parameters[k:]
    return dataclasses.replace(found, parameters=parameters, covariance=cov)


def _ratio_of(damper) -> float:
    """Rebound-to-compression ratio of a damper (1 unless bilinear)."""
    return damper.rebound / damper.compression if isinstance(damper, Bilinear) else 1.0


def _damper_ratios(estimator, car, ratios, observations, speed, gd):
    """Each bilinear damper's asymmetry by least squares at the estimator's states.

    A bilinear damper of mean rate c and rebound - compression = 2 b adds the residual force
    b |v| to its linearised car: the measurements are the linear car's response plus
    sum_j b_j Y_j, with Y_j the response to |v| at damper j's corners. Given the states, the
    b_j are a generalised least squares on the innovations of the stationary filter (linear in
    its data). Returns the measurements less every residual, the ratios and their standard
    errors."""
    from roadss.filter.residual_response import ResidualResponse
    from roadss.vehicle.files import Vehicle
    from roadss.vehicle.models import build_model

    model = build_model(car.model, car.params())
    names, z = observations.names, np.asarray(observations.signals, dtype=float)
    fs = 1.0 / float(observations.time[1] - observations.time[0])
    fields = [n[: -len("_ratio")] for n in ratios]
    rate = {f: car.values[f].linear_rate() for f in fields}
    plain = Vehicle(car.model, {**car.values, **{f: Linear(rate[f]) for f in fields}})
    x = estimator.states_[: ResidualResponse(plain, model, names, fs).n_states]
    roads = estimator.road_
    other = 0.0 if plain.linear else ResidualResponse(plain, model, names, fs)(x, None, roads)[1]
    z_other = z - other
    Y = [
        ResidualResponse(
            Vehicle(car.model, {**plain.values, f: Bilinear(rate[f] - 1.0, rate[f] + 1.0)}),
            model,
            names,
            fs,
        )(x, None, roads)[1]
        - other
        for f in fields
    ]
    aug = augment(model, names, fs, float(np.mean(speed)), gd, estimator.n_low)
    detrend = lambda v: signal.detrend(v, axis=1, type="linear")  # noqa: E731
    ss = SteadyStateFilter(aug, estimator.R_)
    e = ss.stationary_innovations(detrend(z_other))[0]
    psi = [ss.stationary_innovations(detrend(y))[0] for y in Y]
    Sinv = np.linalg.inv(ss.S)
    normal = np.array([[np.sum(a * (Sinv @ b)) for b in psi] for a in psi])
    b = np.linalg.solve(normal, [np.sum(a * (Sinv @ e)) for a in psi])
    se_b = np.sqrt(np.diag(np.linalg.inv(normal)))
    b = np.clip(b, [-0.9 * rate[f] for f in fields], [0.9 * rate[f] for f in fields])
    linear = z_other - sum(bj * y for bj, y in zip(b, Y))
    ratio = {r: (rate[f] + bj) / (rate[f] - bj) for r, f, bj in zip(ratios, fields, b)}
    se = {r: 2 * rate[f] / (rate[f] - bj) ** 2 * s for r, f, bj, s in zip(ratios, fields, b, se_b)}
    return linear, ratio, se


def _identify(
    observations, prior, speed, names, fixed, gd0, fit_level, log_bounds, theta0, *options
) -> Identification:
    """Maximise the likelihood of the linearised car over log factors on ``prior`` (and the log
    of Gd(n0) / gd0), from ``theta0``."""
    from roadss.road.iso8608 import class_gd_n0

    reference, reference_noise, noise_floor_rel, n_low, likelihood = options
    data = _prepare(observations, speed, prior, reference, reference_noise, noise_floor_rel)
    kind = _Whittle if likelihood == "whittle" else _Likelihood
    loglik = kind(prior, names, gd0, fit_level, data, observations.names, n_low)
    lo, hi = np.full(len(names), log_bounds[0]), np.full(len(names), log_bounds[1])
    if fit_level:
        lo = np.append(lo, np.log(class_gd_n0("A") / 4 / gd0))
        hi = np.append(hi, np.log(class_gd_n0("H") * 4 / gd0))
    if lo.size == 0:
        raise ValueError("nothing to identify: free no parameter and fit_road_level=False")
    theta, ll, info, iterations, converged = _maximise(loglik, np.clip(theta0, lo, hi), lo, hi)
    try:
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        cov = np.full((theta.size, theta.size), np.nan)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    identified = scaled_vehicle(prior, dict(zip(names, np.exp(theta[: len(names)]))))
    params = prior.params()
    priors = [1.0 if n == "payload" else float(getattr(params, n)) for n in names]
    parameters = tuple(
        Parameter(n, p, p * float(np.exp(t)), p * float(np.exp(t)) * s)
        for n, p, t, s in zip(names, priors, theta, se)
    )
    level = float(np.exp(theta[-1])) if fit_level else 1.0
    se_level = float(se[-1]) if fit_level else 0.0
    parameters += (Parameter("gd_n0", gd0, gd0 * level, gd0 * level * se_level),)
    edge = (theta <= lo + 1e-9) | (theta >= hi - 1e-9)
    at_bounds = tuple(p.name for p, e in zip(parameters, edge) if e)
    return Identification(
        identified,
        parameters,
        cov,
        ll,
        iterations,
        converged,
        fixed,
        data[2],
        reference is not None,
        at_bounds,
    )


def _prepare(observations, speed, vehicle, reference, reference_noise, noise_floor_rel):
    """The record as the likelihood sees it: measurements (and reference roads) cut to the
    reference's span, decimated to about :data:`IDENTIFY_RATE`, detrended; the noise
    covariance, rate, mean speed, and (reference roads, their noise variance) or None."""
    from roadss.road.distance import distance_from_speed, speed_profile

    z = np.asarray(observations.signals, dtype=float)
    fs = 1.0 / float(observations.time[1] - observations.time[0])
    v = speed_profile(check_positive("speed", speed) if np.ndim(speed) == 0 else speed, z.shape[1])
    n_meas = z.shape[0]
    if reference is not None:
        wheelbase = getattr(vehicle.params(), "wheelbase", None)
        if wheelbase is None:  # quarter and roll models: the paper's car's
            from roadss.vehicle.params import FullCarParams

            wheelbase = FullCarParams().wheelbase
        roads, keep = _reference_roads(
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
    return z, R, fs, float(v.mean()), ref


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
    """The log-likelihood that :func:`identify_vehicle` maximises, for one car and road level.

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
        As for :func:`identify_vehicle`.

    Returns
    -------
    float
        The exact log-likelihood of the decimated, detrended record [nats].
    """
    from roadss.road.iso8608 import class_gd_n0
    from roadss.vehicle.files import vehicle_template

    vehicle = vehicle_template(observations.model) if vehicle is None else vehicle
    gd0 = class_gd_n0("C") if gd_n0 is None else check_positive("gd_n0", gd_n0)
    data = _prepare(observations, speed, vehicle, reference, reference_noise, noise_floor_rel)
    kind = (
        _Whittle
        if check_choice("likelihood", likelihood, ("exact", "whittle")) == "whittle"
        else _Likelihood
    )
    return kind(vehicle, (), gd0, False, data, observations.names, n_low)(np.zeros(0))[0]
