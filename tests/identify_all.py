"""``identify="all"`` run on a drive and scored, shared by the test modules of the model's form
(imported as ``from identify_all import estimate_all, scores``)."""

import warnings

import numpy as np

from roadss.core.metrics import band_limit, mac
from roadss.core.validation import DataWarning
from roadss.road.roughness import iri
from roadss.workflows.pipeline import estimate_road

FS, V = 500.0, 20.0


def scores(drive, estimate):
    """The worst wheel's band MAC (1-50 m) and the front tracks' IRI errors [%] of a drive at
    ``V`` sampled at ``FS``."""
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    road = estimate.roads - np.nanmean(estimate.roads, axis=1, keepdims=True)
    road = np.where(np.isfinite(road), road, 0.0)  # under a lifted wheel: no road given
    worst = float(np.min(mac(band_limit(truth, FS, V), band_limit(road, FS, V))))
    dx = V / FS
    own = [estimate.iri[n] for n in ("road_fl", "road_fr")]
    return worst, [100 * (own[i] / iri(truth[i], dx).iri - 1) for i in (0, 1)]


def estimate_all(drive, vehicle=None):
    """``estimate_road`` with ``identify="all"`` at ``V``, and the data warnings it gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        estimate = estimate_road(drive.sensors, V, vehicle=vehicle, identify="all")
    return estimate, [str(w.message) for w in caught if w.category is DataWarning]
