"""RobustICA vs scikit-learn FastICA: 3 non-Gaussian sources x 1e5 samples, instantaneous mixture.

Prints one JSON line: robustica_s, fastica_s, ratio (robustica_s / fastica_s; <= 1 means
RobustICA is no slower), amari_robustica, amari_fastica. Each side is the best of 3 fits, both
with one BLAS thread, as the roadss command and its studies run.
"""

import json
import warnings

import numpy as np
from timing import best_of

from roadss.core.threads import one_blas_thread
from roadss.estimate import amari_index, make_ica


def main():
    one_blas_thread()
    rng = np.random.default_rng(0)
    n = 100_000
    S = np.column_stack([rng.laplace(size=n), rng.uniform(-1, 1, n), rng.exponential(size=n) - 1])
    A = rng.standard_normal((3, 3))
    X = S @ A.T
    warnings.simplefilter("ignore")
    rob_s, rob = best_of(lambda: make_ica("robustica", random_state=1, tol=1e-6).fit(X))
    fast_s, fast = best_of(lambda: make_ica("fastica", random_state=1).fit(X))
    print(
        json.dumps(
            {
                "n_samples": n,
                "robustica_s": round(rob_s, 4),
                "fastica_s": round(fast_s, 4),
                "ratio": round(rob_s / fast_s, 3),
                "amari_robustica": amari_index(rob.components_, A),
                "amari_fastica": amari_index(fast.components_, A),
            }
        )
    )


if __name__ == "__main__":
    main()
