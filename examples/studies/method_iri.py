"""What each estimation method reads of the IRI: the smoother, the causal filter and ICA.

The paper's full car on class C (:func:`roadss.simulation.drives.simulate_drive`, 500 Hz,
60 s, SNR 20 dB) at 10, 20 and 30 m/s, seeds 1-3, estimated by
:func:`roadss.workflows.pipeline.estimate_road` with ``method`` ``rts`` (the default),
``kalman`` (the causal filter) and ``ica`` (the paper's estimator). Per row: the IRI error [%]
of each front track as the estimate reports it against the true road's, and (the Kalman
methods, which correct the IRI for their gain and noise: :mod:`roadss.filter.iri_correction`)
the error of the estimated profile's own IRI; and the class reported (the road's is C).
(Without lift-off the car and the estimators are linear and the noise is relative to the
signals: another class of the same seed is the same drive scaled, and reads the same errors.)

    python examples/studies/method_iri.py [out.csv]
"""

import sys
import warnings

from roadss.core.files import write_table
from roadss.core.threads import one_blas_thread
from roadss.core.validation import DataWarning
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.workflows.pipeline import estimate_road

FS = 500.0
METHODS = ("rts", "kalman", "ica")


def rows():
    """One row per drive and method."""
    out = []
    for speed in (10.0, 20.0, 30.0):
        for seed in (1, 2, 3):
            drive = simulate_drive(
                road_class="C", seed=seed, speed=speed, duration=60.0, fs=FS, snr_db=20.0
            )
            dx = speed / FS
            truth = [iri(r - r.mean(), dx).iri for r in drive.roads[:2]]
            for method in METHODS:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", DataWarning)
                    estimate = estimate_road(drive.sensors, speed, method=method)
                row = {"speed": speed, "seed": seed, "method": method}
                row["road_class"] = estimate.road_class
                own = estimate.profile_iri or {}
                for name, true in zip(("road_fl", "road_fr"), truth):
                    row[f"iri_error_{name[-2:]}_pct"] = round(
                        100 * (estimate.iri[name] / true - 1), 2
                    )
                for name, true in zip(("road_fl", "road_fr"), truth):
                    profile = own.get(name, estimate.iri[name])
                    row[f"profile_iri_error_{name[-2:]}_pct"] = round(100 * (profile / true - 1), 2)
                out.append(row)
                print(row, flush=True)
    return out


def main(path="docs/methods/method_iri.csv"):
    """Run every drive and write the table to ``path``."""
    with one_blas_thread():
        table = rows()
    write_table(table, path, markdown=False)


if __name__ == "__main__":
    main(*sys.argv[1:2])
