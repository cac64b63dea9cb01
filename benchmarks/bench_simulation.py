"""Fast path vs control.forced_response: full car, 4 road inputs, 1e5 time steps.

Prints one JSON line: lsim_s, fast_s, ratio (lsim_s / fast_s), max_rel_err (max over outputs of
max |y_fast - y_lsim| / max |y_lsim|). Each side is timed as the best of 3 runs, both with one BLAS
thread, as the roadss command and its studies run.
"""

import json

import numpy as np
from timing import best_of

from roadss import full_car
from roadss.core.threads import one_blas_thread
from roadss.road import paper_excitation
from roadss.simulation.linear import simulate


def main():
    one_blas_thread()
    n_steps = 100_000
    exc = paper_excitation(
        "C", speed=15.0, duration=(n_steps - 1) / 500.0, fs=500.0, random_state=0
    )
    assert exc.time.size == n_steps
    model = full_car()
    lsim_s, ref = best_of(lambda: simulate(model, exc.time, exc.inputs, method="lsim"))
    fast_s, fast = best_of(lambda: simulate(model, exc.time, exc.inputs, method="fast"))
    err = np.abs(fast.outputs - ref.outputs).max(axis=1) / np.abs(ref.outputs).max(axis=1)
    print(
        json.dumps(
            {
                "n_steps": n_steps,
                "lsim_s": round(lsim_s, 4),
                "fast_s": round(fast_s, 4),
                "ratio": round(lsim_s / fast_s, 1),
                "max_rel_err": float(err.max()),
            }
        )
    )


if __name__ == "__main__":
    main()
