"""Permutation, sign and scale of independent components: against a reference or from the model.

ICA returns sources in arbitrary order, sign and scale (the paper's "multiplying factor").
``resolve_reference`` fixes them against known roads (evaluation only, as the paper does);
``resolve_model`` fixes them blindly: the reduced vehicle model, driven by candidate roads,
must reproduce the measured observations in the least-squares sense.
"""

from __future__ import annotations

import itertools

import control
import numpy as np

from roadss.simulation.linear import simulate_outputs

__all__ = ["resolve_reference", "resolve_model", "model_responses"]


def _centred(x):
    x = np.asarray(x, dtype=float)
    return x - x.mean(axis=-1, keepdims=True)


def resolve_reference(sources, reference):
    """For each reference road, the source of largest MAC, scaled by least squares.

    Parameters
    ----------
    sources : array_like, shape (k, n_time)
        Independent components.
    reference : array_like, shape (m, n_time)
        True roads, m <= k.

    Returns
    -------
    roads : ndarray, shape (m, n_time)
        Scaled components (zero mean).
    selection : list of int
        Source index used for each road.
    """
    S, R = _centred(np.atleast_2d(sources)), _centred(np.atleast_2d(reference))
    if R.shape[0] > S.shape[0]:
        raise ValueError(
            f"reference has {R.shape[0]} roads but only {S.shape[0]} sources were extracted"
        )
    corr = (R @ S.T) ** 2 / np.outer((R * R).sum(1), (S * S).sum(1))
    selection, taken = [None] * R.shape[0], set()
    for flat in np.argsort(corr, axis=None)[::-1]:  # greedy, best match first
        j, i = np.unravel_index(flat, corr.shape)
        if selection[j] is None and i not in taken:
            selection[j], _ = int(i), taken.add(int(i))
    roads = np.vstack([S[i] * (R[j] @ S[i]) / (S[i] @ S[i]) for j, i in enumerate(selection)])
    return roads, selection


def model_responses(vehicle, time, candidates, observation_names, preprocess):
    """Observations the model predicts for each (road input, candidate) pair.

    Parameters
    ----------
    vehicle : VehicleModel
        Reduced model whose outputs include ``observation_names``.
    time : ndarray, shape (n_time,)
        Time [s].
    candidates : ndarray, shape (k, n_time)
        Candidate road signals [m].
    observation_names : sequence of str
        Model outputs to predict (e.g. ``("defl", "body_acc")``).
    preprocess : callable
        Applied to the predicted observations (n_obs, n_time) as to the measured ones.

    Returns
    -------
    ndarray, shape (n_inputs, k, n_channels, n_time)
        ``n_channels`` is what ``preprocess`` returns.
    """
    m = len(vehicle.input_names)
    full = vehicle.statespace()
    rows = [list(full.output_labels).index(n) for n in observation_names]
    sys = control.ss(full.A, full.B, full.C[rows], full.D[rows])  # only the observed outputs
    out = None
    for j in range(m):
        for i, c in enumerate(candidates):
            u = np.zeros((m, len(time)))
            u[j] = c
            y = preprocess(simulate_outputs(sys, time, u))
            if out is None:
                out = np.empty((m, len(candidates)) + y.shape)
            out[j, i] = y
    return out


def resolve_model(sources, observations, responses, span: bool = False):
    """Blind permutation and scale: the roads whose predicted responses best fit the observations.

    Parameters
    ----------
    sources : array_like, shape (k, n_time)
        Independent components.
    observations : array_like, shape (n_obs, n_time)
        Measured (preprocessed) observations.
    responses : array_like, shape (m, k, n_obs, n_time)
        :func:`model_responses` of the sources.
    span : bool
        False: each road is one scaled source (distinct sources, best of all assignments).
        True: each road is the least-squares combination of all sources.

    Returns
    -------
    roads : ndarray, shape (m, n_time)
        Estimated roads.
    weights : ndarray, shape (m, k)
        roads = weights @ sources.
    residual : float
        Relative residual ||obs - prediction|| / ||obs|| over the std-normalised channels.
    """
    S = _centred(np.atleast_2d(sources))
    Y = np.asarray(observations, dtype=float)
    G = np.asarray(responses, dtype=float)
    m, k, n_obs = G.shape[:3]
    if not span and k < m:
        raise ValueError(f"{m} roads need at least {m} sources, got {k}")
    scale = Y.std(axis=1)
    scale[scale == 0] = 1.0
    # Normal equations of the std-weighted fit, accumulated channel by channel on views of G
    # (no scaled copy of the m*k responses, nor of a design matrix).
    D = G.reshape(m * k, n_obs, -1)  # row j*k + i: input j driven by source i
    gram, rhs, tt = np.zeros((m * k, m * k)), np.zeros(m * k), 0.0
    for c in range(n_obs):
        w = 1.0 / scale[c] ** 2
        gram += w * (D[:, c] @ D[:, c].T)
        rhs += w * (D[:, c] @ Y[c])
        tt += w * (Y[c] @ Y[c])

    def fit(cols):  # least-squares coefficients on the columns and the relative residual
        coef = np.linalg.lstsq(gram[np.ix_(cols, cols)], rhs[cols], rcond=None)[0]
        return coef, np.sqrt(max(tt - coef @ rhs[cols], 0.0) / tt)

    if span:
        coef, residual = fit(np.arange(m * k))
        weights = coef.reshape(m, k)
    else:
        best = (np.inf, None, None)
        for perm in itertools.permutations(range(k), m):
            coef, res = fit([j * k + i for j, i in enumerate(perm)])
            if res < best[0]:
                best = (res, perm, coef)
        residual, perm, coef = best
        weights = np.zeros((m, k))
        for j, i in enumerate(perm):
            weights[j, i] = coef[j]
    return weights @ S, weights, float(residual)
