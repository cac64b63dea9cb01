"""The maximisation: Fisher scoring with a Levenberg-Marquardt safeguard, inside bounds."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

__all__ = ["STEP", "maximise"]

#: Finite-difference step in the log of a parameter.
STEP = 1e-5


def maximise(loglik, theta, lo, hi, max_iter=40, tol=1e-3):
    """Fisher scoring with a Levenberg-Marquardt safeguard inside bounds.

    Parameters
    ----------
    loglik : ExactLikelihood or WhittleLikelihood
        The likelihood: called at a point, and its ``information`` from the runs at the point
        and one step :data:`STEP` along each coordinate (both threads).
    theta : ndarray, shape (n,)
        The start.
    lo, hi : ndarray, shape (n,)
        The bounds.
    max_iter : int
        Scoring iterations at most.
    tol : float
        Convergence: the expected gain [nats] of a step below which the search stops.

    Returns
    -------
    theta : ndarray, shape (n,)
        The maximum found.
    log_likelihood : float
        Its value [nats].
    info : ndarray, shape (n, n)
        The Fisher information there.
    iterations : int
        Iterations run.
    converged : bool
        Whether the expected gain fell below ``tol``.
    """
    # one pool for the search: a thread started per iteration waits for the GIL to start
    with ThreadPoolExecutor(2, thread_name_prefix="roadss-score") as pool:
        p = theta.size
        base = loglik(theta)
        lam, converged, iterations = 1e-3, False, 0

        def runs_at(theta):
            return list(pool.map(loglik, [theta + STEP * np.eye(p)[i] for i in range(p)]))

        while iterations < max_iter:
            iterations += 1
            grad, info = loglik.information(base, runs_at(theta), STEP)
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
        _, info = loglik.information(base, runs_at(theta), STEP)
        return theta, base[0], info, iterations, converged
