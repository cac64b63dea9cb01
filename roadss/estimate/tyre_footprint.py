"""The road itself from the roads a car's tyres felt: each footprint undone where it can be.

A Kalman estimate is the road its tyres felt, each the road averaged over its contact length
(:mod:`roadss.road.footprint`). With a vehicle file's contact lengths (``tyre_contact_front``,
...), each estimated road is put on a uniform grid of distance, the footprint is undone there
(:func:`~roadss.road.footprint.undo_footprint`: at wavelengths of twice the contact length and
longer), and the result is read back at the samples' own distances.
"""

from __future__ import annotations

import numpy as np

from roadss.road.distance import distance_from_speed, to_uniform_distance
from roadss.road.footprint import undo_footprint
from roadss.vehicle.models import build_model
from roadss.vehicle.residual import corner_keys

__all__ = ["contact_lengths", "roads_without_footprint"]


def contact_lengths(vehicle) -> np.ndarray:
    """The contact length [m] of the tyre under each road of a car's model.

    Parameters
    ----------
    vehicle : Vehicle
        The car (:func:`roadss.vehicle.files.read_vehicle`).

    Returns
    -------
    ndarray, shape (n_roads,)
        L [m] per road in the model's input order (0: a point contact).
    """
    model = build_model(vehicle.model, vehicle.params())
    return np.array([vehicle.contact_length("kt" + spring[2:]) for spring, _ in corner_keys(model)])


def roads_without_footprint(roads, fs: float, speed, vehicle) -> np.ndarray:
    """The estimated roads with each tyre's footprint undone.

    Parameters
    ----------
    roads : ndarray, shape (n_roads, n_time)
        Estimated roads [m] (the model's inputs, in order), sampled at ``fs``.
    fs : float
        Sample rate [Hz].
    speed : float or ndarray, shape (n_time,)
        Speed [m/s], constant or per sample.
    vehicle : Vehicle
        The car: its contact lengths (:func:`contact_lengths`).

    Returns
    -------
    ndarray, shape (n_roads, n_time)
        The roads [m]; a road under a point contact is returned as it is.
    """
    roads = np.array(roads, dtype=float, copy=True)
    lengths = contact_lengths(vehicle)
    if not np.any(lengths > 0):
        return roads
    if np.ndim(speed) == 0:
        distance = float(speed) / fs * np.arange(roads.shape[1])
    else:
        distance = distance_from_speed(speed, fs)
    grid, on_grid = to_uniform_distance(distance, roads)
    dx = float(grid[1] - grid[0])
    for i, length in enumerate(lengths):
        if length > 0:
            road = undo_footprint(on_grid[i], dx, length)
            roads[i] = np.interp(distance, grid, road)
    return roads
