"""Grey-box identification of a car from its own drive: maximum likelihood of the innovations.

The road-augmented model (:mod:`roadss.filter.augment`) says how a car of given masses,
springs, dampers and tyres responds to an ISO-shaped random road of level Gd(n0). Its
log-likelihood (:mod:`roadss.identify.likelihood`) is maximised over the log of chosen
parameters (:mod:`roadss.identify.parameters`) and of Gd(n0), from the vehicle file's values
(or the paper's car), inside bounds, by Fisher scoring (:mod:`roadss.identify.optimise`). The
inverse Fisher information at the optimum gives the standard errors and the correlations of the
estimates.

Identifiability: scaling every mass, inertia, stiffness and damping rate by one factor leaves
the responses unchanged, so one parameter is held at its prior value (the front unsprung mass
by default: wheel, hub and brake are design data that no payload or tyre pressure changes) and
the others are identified relative to it; the road estimate does not depend on that choice.

``"all"`` frees the payload with the wheel masses, springs, dampers and tyres, but not the roll
and pitch inertias on their own: the exact likelihood treats the four wheel roads as
independent, while the rear wheels follow the front ones a wheelbase later, so inertias freed
separately absorb the difference (measured in :doc:`/identify_vehicle`). The Whittle likelihood
(``likelihood="whittle"``) has the rear wheels follow the front ones and identifies the
inertias without that bias.

A car with nonlinear springs or dampers alternates with its road smoother
(:class:`~roadss.filter.road_smoother.RoadSmoother`): the likelihood is that of the
measurements less the response to the residual suspension forces at the smoothed states.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import signal

from roadss.core.validation import check_choice, check_positive
from roadss.filter.augment import augment
from roadss.filter.residual_response import ResidualResponse
from roadss.filter.road_smoother import RoadSmoother
from roadss.filter.steady_state import SteadyStateFilter
from roadss.identify.likelihood import (
    ExactLikelihood,
    WhittleLikelihood,
    prepare_record,
    stationary_pieces,
)
from roadss.identify.optimise import maximise
from roadss.identify.parameters import (
    BOUNDS,
    FIXED,
    GAIN,
    POSITION_BOUND,
    POSITIONS,
    SPEED_SCALE,
    SPEED_SCALE_BOUNDS,
    free_parameters,
    parameter_values,
    relative_gains,
    scaled_vehicle,
)
from roadss.identify.results import Identification, Parameter
from roadss.io.sensors import Observations
from roadss.road.iso8608 import class_gd_n0
from roadss.vehicle.characteristics import Bilinear, Linear
from roadss.vehicle.files import vehicle_template

__all__ = ["LEVEL_TOLERANCE", "STATIONARY_SHARE", "auto_likelihood", "identify_vehicle"]

#: Share of a record at varying speed that the Whittle likelihood's stationary pieces must
#: hold for ``likelihood="auto"`` to take it: on drives whose speed swings by +-20 % within a
#: minute the few steady pieces read the IRI 2-3 % off either way (measured; the exact
#: likelihood's bias there is -2.5 %), on steady ones within 0.5 % (exact: -1.3 ... -2.6 %).
STATIONARY_SHARE = 0.5
#: Relative change of the road level below which a nonlinear car's rounds may stop: the level is
#: known to a fraction of a percent, but the smoother's states hardly move with it (ISO classes
#: are a factor 4 apart).
LEVEL_TOLERANCE = 0.1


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
    round_tolerance: float = 1.0,
    likelihood: str = "auto",
    start: Identification = None,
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
        forces at the states the nonlinear smoother finds
        (:class:`~roadss.filter.road_smoother.RoadSmoother`), and smoothing and identification
        alternate ``nonlinear_rounds`` times.
    free : {"all", "payload"} or sequence of str
        What to identify (:func:`~roadss.identify.parameters.free_parameters`).
    fixed : str, optional
        The parameter held for the scale (default :data:`~roadss.identify.parameters.FIXED`).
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
        Most rounds of estimation and identification for a nonlinear car.
    round_tolerance : float
        The rounds stop once a round has moved no parameter by ``round_tolerance`` of its
        standard error or more, nor the road level by :data:`LEVEL_TOLERANCE`: the next round's
        states would come from a car the data cannot tell from this one (on fleet drives of
        bilinear cars: two rounds where three were run, the passes' IRI unchanged; measured in
        :doc:`/network`). A parameter without a standard error (a singular information) does
        not hold the rounds.
    likelihood : {"auto", "exact", "whittle"}
        The exact time-domain likelihood (independent wheel roads), or the Whittle
        frequency-domain one in which the rear wheels follow the front wheels' road (no
        reference; at a varying speed over pieces of the record each at its own speed:
        :class:`~roadss.identify.likelihood.WhittleLikelihood`; the one to free the roll and
        pitch inertias with). ``"auto"`` takes the Whittle likelihood where it applies and
        differs (no reference, a model with a wheelbase: full or pitch, half the record or more
        at a steady speed: :data:`STATIONARY_SHARE`, and ``vehicle`` given: the wheelbase that
        ties the rear roads to the front ones is the car's), the exact one elsewhere: the exact
        likelihood's independent wheel roads bias the springs, dampers and payload together
        against the fixed wheel mass, but a wrong wheelbase does not move them (the paper's
        car standing in for one whose lengths are 10 % off: the Whittle likelihood read the IRI
        up to 50 % off, the exact one within 3.6 %; measured in :doc:`/identify_vehicle`).
    start : Identification, optional
        An identification of the same free parameters on a car that differs from ``vehicle``
        in nothing free (a neighbouring candidate of a friction search:
        :mod:`roadss.estimate.friction_search`): the scoring and a nonlinear car's first round
        start at its values instead of the prior's. The maximum is the same (to the rounds'
        ``round_tolerance``); it takes fewer iterations and rounds when the start is near.

    Returns
    -------
    Identification
        The identified car, the estimates with standard errors and correlations.
    """
    if not isinstance(observations, Observations):
        raise TypeError(
            "observations must be an Observations object (see roadss.io.sensors.observation_set)"
        )
    model = observations.model
    described = vehicle is not None  # its lengths are the car's, not the paper's stand-in
    vehicle = vehicle_template(model) if vehicle is None else vehicle
    if vehicle.model != model:
        raise ValueError(
            f"vehicle describes a {vehicle.model} car; the observations are of {model}"
        )
    names = free_parameters(model, free, fixed, vehicle)
    unmeasured = [
        n for n in names if n.startswith(GAIN) and n[len(GAIN) :] not in observations.names
    ]
    if unmeasured:
        raise ValueError(
            f"free: {', '.join(unmeasured)} names no measured channel; the channels are "
            f"{', '.join(observations.names)}"
        )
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
    check_choice("likelihood", likelihood, ("auto", "exact", "whittle"))
    if likelihood == "auto":
        likelihood = auto_likelihood(observations, speed, described, reference)
    if SPEED_SCALE in names and likelihood != "whittle":
        raise ValueError(
            f"free: {SPEED_SCALE} is read by the Whittle likelihood only (the rear wheels meet "
            "the front wheels' road a wheelbase later); the exact one's wheel roads are "
            f"independent and it took {likelihood!r}: give the car's vehicle file, on a drive "
            "at a steady speed"
        )
    options = (reference, reference_noise, noise_floor_rel, n_low, likelihood)
    theta = np.zeros(len(rates) + fit_road_level)
    if start is not None:
        theta = _start_of(start, rates, gd0, fit_road_level)
    if vehicle.linear:
        args = (vehicle, speed, rates, fixed, gd0, fit_road_level, log_bounds)
        return _identify(observations, *args, theta, *options)
    check_positive("nonlinear_rounds", nonlinear_rounds)
    ratio_se, first, previous = {}, dict(ratio), dict(ratio)
    # the nonlinear car's road smoother at the round's car and road level; without the
    # wheelbase preview, which refines the final roads only: a round needs the car's states and
    # the measurements its linearised model explains (at a varying speed the preview is most of
    # a round's time)
    smoother = RoadSmoother(model, n_low=n_low, preview=False)
    record = smoother.record(observations, speed, noise_floor_rel)
    # friction linearised at the drive's own deflection rates, not a file's nominal rate
    vehicle = smoother.equivalent_car(vehicle, record.detrended, record.names, record.fs)
    # the first round's states from the start's car and road level (the prior's without one)
    car = scaled_vehicle(vehicle, parameter_values(rates, theta))
    gd = gd0 * float(np.exp(theta[-1])) if fit_road_level else gd0
    for _ in range(int(nonlinear_rounds)):
        # the measurements the current car's linearised model explains, then the car again
        smoothed = smoother.smooth(record, car, gd, auto=False, summaries=False)
        linear = smoothed.linear_measurements
        if ratios:
            linear, ratio, ratio_se = _damper_ratios(
                smoothed, n_low, car, ratios, observations, speed, gd
            )
        prior = scaled_vehicle(vehicle, ratio)
        args = (prior, speed, rates, fixed, gd0, fit_road_level, log_bounds)
        found = _identify(dataclasses.replace(observations, signals=linear), *args, theta, *options)
        car, gd = found.vehicle, found.gd_n0
        moved = np.array([_coordinate(p) for p in found.parameters][: theta.size]) - theta
        theta = theta + moved
        # settled: no parameter moved by round_tolerance of its standard error (one without
        # one holds nothing), nor the road level by LEVEL_TOLERANCE
        bound = round_tolerance * np.nan_to_num(np.sqrt(np.diag(found.covariance)), nan=np.inf)
        settled = bool(np.all(np.abs(moved[: len(rates)]) < bound[: len(rates)]))
        settled &= all(
            abs(ratio[n] - previous[n]) < round_tolerance * np.nan_to_num(ratio_se[n], nan=np.inf)
            for n in ratios
        )
        settled &= not fit_road_level or abs(moved[-1]) < np.log1p(LEVEL_TOLERANCE)
        if settled:  # the next round's states would come from the car of this one
            break
        previous = dict(ratio)
    if not ratios:
        return found
    # the ratios' errors are taken as uncorrelated with the rates' (a separate least squares)
    k = len(rates)
    added = tuple(Parameter(n, first[n], ratio[n], ratio_se[n]) for n in ratios)
    variances = [(ratio_se[n] / ratio[n]) ** 2 for n in ratios]
    m = found.covariance.shape[0]
    cov = np.zeros((m + len(ratios),) * 2)
    order = list(range(k)) + list(range(m, m + len(ratios))) + list(range(k, m))
    cov[:m, :m] = found.covariance
    cov[m:, m:] = np.diag(variances)
    cov = cov[np.ix_(order, order)]
    parameters = found.parameters[:k] + added + found.parameters[k:]
    return dataclasses.replace(found, parameters=parameters, covariance=cov)


def auto_likelihood(observations, speed, described: bool, reference=None) -> str:
    """The likelihood that :func:`identify_vehicle`'s ``likelihood="auto"`` maximises.

    Parameters
    ----------
    observations : Observations
        The measured outputs.
    speed : float or array_like, shape (n_time,)
        Speed [m/s].
    described : bool
        Whether the car is described (``vehicle`` given): its wheelbase, not the paper's.
    reference : ProfileData, optional
        The road driven, if given.

    Returns
    -------
    {"whittle", "exact"}
        The Whittle likelihood for a described full or pitch car without a reference, half of
        whose record or more is at a steady speed (:data:`STATIONARY_SHARE`); else the exact one.
    """
    whittle = described and reference is None and observations.model in ("full", "pitch")
    return "whittle" if whittle and _stationary(speed, observations) else "exact"


def _stationary(speed, observations) -> bool:
    """Whether the Whittle likelihood's stationary pieces hold :data:`STATIONARY_SHARE` of
    ``observations`` at ``speed`` or more."""
    n = observations.signals.shape[1]
    fs = 1.0 / float(observations.time[1] - observations.time[0])
    try:
        pieces = stationary_pieces(speed, n, fs)
    except ValueError:
        return False
    return sum(p.stop - p.start for p, _ in pieces) >= STATIONARY_SHARE * n


def _start_of(start, rates, gd0, fit_level) -> np.ndarray:
    """The optimiser's coordinates of ``start``'s values of ``rates`` (and its road level on
    ``gd0``), for :func:`identify_vehicle`'s ``start``."""
    if not isinstance(start, Identification):
        raise TypeError(f"start must be an Identification or None; got {type(start).__name__}")
    found = {p.name: p for p in start.parameters}
    missing = [n for n in rates if n not in found]
    if missing:
        raise ValueError(
            f"start: identifies no {', '.join(missing)}; expected an identification of "
            f"{', '.join(rates)}"
        )
    theta = [_coordinate(found[n]) for n in rates]
    return np.array(theta + [float(np.log(start.gd_n0 / gd0))] * fit_level)


def _coordinate(parameter) -> float:
    """The optimiser's coordinate of an identified parameter: a position's offset [m] from its
    prior, the log of another's factor."""
    if parameter.name in POSITIONS:
        return parameter.value - parameter.prior
    return float(np.log(parameter.value / parameter.prior))


def _ratio_of(damper) -> float:
    """Rebound-to-compression ratio of a damper (1 unless bilinear)."""
    return damper.rebound / damper.compression if isinstance(damper, Bilinear) else 1.0


def _damper_ratios(smoothed, n_low, car, ratios, observations, speed, gd):
    """Each bilinear damper's asymmetry by least squares at the smoother's states.

    A bilinear damper of mean rate c and rebound - compression = 2 b adds the residual force
    b |v| to its linearised car: the measurements are the linear car's response plus
    sum_j b_j Y_j, with Y_j the response to |v| at damper j's corners. Given the states, the
    b_j are a generalised least squares on the innovations of the stationary filter (linear in
    its data). Returns the measurements less every residual, the ratios and their standard
    errors."""
    model = car.linear_model()
    names, z = observations.names, np.asarray(observations.signals, dtype=float)
    fs = 1.0 / float(observations.time[1] - observations.time[0])
    fields = [n[: -len("_ratio")] for n in ratios]
    rate = {f: car.values[f].linear_rate() for f in fields}
    plain = dataclasses.replace(car, values={**car.values, **{f: Linear(rate[f]) for f in fields}})
    x = smoothed.states[: ResidualResponse(plain, model, names, fs).n_states]
    roads = smoothed.road
    other = 0.0 if plain.linear else ResidualResponse(plain, model, names, fs)(x, None, roads)[1]
    z_other = z - other
    Y = [
        ResidualResponse(
            dataclasses.replace(
                plain, values={**plain.values, f: Bilinear(rate[f] - 1.0, rate[f] + 1.0)}
            ),
            model,
            names,
            fs,
        )(x, None, roads)[1]
        - other
        for f in fields
    ]
    aug = augment(model, names, fs, float(np.mean(speed)), gd, n_low)
    detrend = lambda v: signal.detrend(v, axis=1, type="linear")  # noqa: E731
    ss = SteadyStateFilter(aug, smoothed.R)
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
    reference, reference_noise, noise_floor_rel, n_low, likelihood = options
    data = prepare_record(observations, speed, prior, reference, reference_noise, noise_floor_rel)
    kind = WhittleLikelihood if likelihood == "whittle" else ExactLikelihood
    loglik = kind(prior, names, gd0, fit_level, data, observations.names, n_low)
    position = [n in POSITIONS for n in names]
    lo = np.where(position, -POSITION_BOUND, log_bounds[0])
    hi = np.where(position, POSITION_BOUND, log_bounds[1])
    speed_scale = [n == SPEED_SCALE for n in names]
    lo = np.where(speed_scale, np.log(SPEED_SCALE_BOUNDS[0]), lo)
    hi = np.where(speed_scale, np.log(SPEED_SCALE_BOUNDS[1]), hi)
    if fit_level:
        lo = np.append(lo, np.log(class_gd_n0("A") / 4 / gd0))
        hi = np.append(hi, np.log(class_gd_n0("H") * 4 / gd0))
    if lo.size == 0:
        raise ValueError("nothing to identify: free no parameter and fit_road_level=False")
    theta, ll, info, iterations, converged = maximise(loglik, np.clip(theta0, lo, hi), lo, hi)
    if relative_gains(names):  # the coordinates stand for the gains less their mean
        gain = np.array([n.startswith(GAIN) for n in names] + [False] * fit_level)
        # the likelihood is flat along the gains' sum: the covariance of the contrasts, that
        # direction projected out (its finite-difference information is not exactly zero)
        flat = gain / np.sqrt(gain.sum())
        project = np.eye(theta.size) - np.outer(flat, flat)
        cov = project @ np.linalg.pinv(project @ info @ project, hermitian=True) @ project
    else:
        try:
            cov = np.linalg.inv(info)
        except np.linalg.LinAlgError:
            cov = np.full((theta.size, theta.size), np.nan)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    values = parameter_values(names, theta)  # relative gains: their product 1
    identified = scaled_vehicle(prior, values)
    params, placed = prior.params(), prior.sensors.get("body_acc", (0.0, 0.0))
    axis = {n: i for i, n in enumerate(POSITIONS)}
    priors = [
        1.0
        if n in ("payload", SPEED_SCALE) or n.startswith(GAIN)
        else placed[axis[n]]
        if n in axis
        else float(getattr(params, n))
        for n in names
    ]
    parameters = tuple(
        Parameter(n, p, p + values[n], float(s))
        if n in POSITIONS
        else Parameter(n, p, p * values[n], p * values[n] * s)
        for n, p, s in zip(names, priors, se)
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
        likelihood=likelihood,
    )
