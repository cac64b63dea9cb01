"""Steady-state fast path vs filterpy: full car, 1e5 samples, Kalman filter + RTS smoother.

Prints one JSON line: filterpy_s, fast_s, ratio (filterpy_s / fast_s), max_rel_diff (max |fast -
filterpy| / max |filterpy| over the smoothed states). Both are the exact smoother of a record
whose first state is a stationary draw, on the same measurements (offsets and drifts left in, no
trend terms on either side): the fast side is ``SteadyStateFilter.smooth_stationary`` (the
Riccati solution, the start's posterior mean, the constant-gain filter and smoother); filterpy's
KalmanFilter and rts_smoother start from x = 0 with the stationary covariance Pi (the discrete
Lyapunov solution, computed inside its timing, as the fast side's start computes it inside its
own), so that x[0] is a stationary draw; its gains vary along the record, converging to the
steady-state ones. Each side is timed as the best of REPEAT runs. Both run with one BLAS thread,
as the roadss command and its studies do (on small models a second thread slows both sides down:
filterpy by ~20 %, the fast path by ~40 %). The first fast run also loads (or, on a fresh
install, compiles) the numba loop: 0.4 s (0.7 s), once per process; the best of several runs
leaves it out.
"""

import json

import numpy as np
from timing import best_of

from roadss import full_car
from roadss.core.threads import one_blas_thread
from roadss.filter import SteadyStateFilter, augment, filterpy_filter, noise_floor
from roadss.io.sensors import SensorData, observation_set
from roadss.road import class_gd_n0, paper_excitation
from roadss.simulation.linear import simulate

REPEAT = 3  #: runs of each side, the best of them timed (filterpy: 10-25 s a run)


def main():
    one_blas_thread()
    n, fs = 100_000, 500.0
    exc = paper_excitation("C", speed=20.0, duration=(n - 1) / fs, fs=fs, random_state=0)
    sensors = SensorData.from_simulation(simulate(full_car(), exc.time, exc.inputs)).with_noise(
        20.0, random_state=1
    )
    obs = observation_set(sensors, "full")
    z = obs.signals
    aug = augment(full_car(), obs.names, fs, 20.0, class_gd_n0("C"))
    R = np.diag(np.maximum(noise_floor(z, fs), 1e-3 * z.var(axis=1)))

    def fast_path():
        ss = SteadyStateFilter(aug, R)
        return ss, ss.smooth_stationary(z)[1]

    fast_s, (ss, fast) = best_of(fast_path, repeat=REPEAT)
    filterpy_s, (_, ref, _) = best_of(
        lambda: filterpy_filter(aug, R, z, ss.stationary_covariance(), smooth=True), repeat=REPEAT
    )
    diff = float(np.abs(fast - ref).max() / np.abs(ref).max())
    print(
        json.dumps(
            {
                "n_samples": n,
                "n_states": aug.F.shape[0],
                "filterpy_s": round(filterpy_s, 3),
                "fast_s": round(fast_s, 4),
                "ratio": round(filterpy_s / fast_s, 1),
                "max_rel_diff": diff,
            }
        )
    )


if __name__ == "__main__":
    main()
