"""Wheels that left the road, found from the estimate: where the tyre force would have pulled.

The smoother's car has linear tyres, which hold on to the road: a wheel in the air, whose tyre
force was zero, is explained by a road that drops away under it, so that its linear tyre pulls
with the static load. From the smoothed states, the tyre force a wheel needed is
W + kt (road - wheel) [N] (W the static load, :func:`~roadss.vehicle.tyre_contact.static_loads`),
low-passed at :data:`LIFT_OFF_BAND` (above it the estimate's tyre force is mostly error).

A wheel is flagged off the road where that force falls below a margin, :data:`LIFT_OFF_MARGIN`
times the standard deviation of its dynamic part over the drive, rather than below zero: a lift
of a few milliseconds is a dip to zero that the low-pass fills in, and the force's error in the
band grows with the wheel's dynamic load, so that the margin is about two standard deviations of
that error on the drives that lift and a small fraction of W on a smooth road, whose wheels are
then not flagged. The flags so include the seconds beside a lift where the force came near zero;
recall and false alarms, against a margin of zero and other bands, are measured in
:doc:`/real_cars`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from roadss.core.validation import check_positive
from roadss.vehicle.tyre_contact import static_loads

__all__ = ["LIFT_OFF_BAND", "LIFT_OFF_MARGIN", "LiftOff", "detect_lift_off"]

#: Low-pass cut-off [Hz] of the estimated tyre forces read for lift-off: above the wheel hop
#: (about 10 Hz), below the band where the estimate's tyre force is mostly error (20 and 40 Hz
#: trade recall for false alarms about as 30 Hz does with another margin: :doc:`/real_cars`).
LIFT_OFF_BAND = 30.0
#: The margin above zero [standard deviations of a wheel's dynamic tyre force over the drive]
#: below which the low-passed force flags the wheel off the road (0 flags only where it pulls).
LIFT_OFF_MARGIN = 0.3


@dataclass(frozen=True)
class LiftOff:
    """Where the wheels of an estimate were off the road.

    Attributes
    ----------
    road_names : tuple of str
        The roads (one per corner of the model), e.g. ``road_fl`` ... ``road_rr``.
    lifted : ndarray of bool, shape (n_roads, n_time)
        True where the wheel of that road was off the road.
    tyre_forces : ndarray, shape (n_roads, n_time)
        The tyre force each wheel needed [N], static load included, low-passed at the band.
    static_loads : ndarray, shape (n_roads,)
        W [N].
    thresholds : ndarray, shape (n_roads,)
        The force [N] below which each wheel was flagged (the margin).
    """

    road_names: tuple
    lifted: np.ndarray
    tyre_forces: np.ndarray
    static_loads: np.ndarray
    thresholds: np.ndarray

    def fractions(self) -> dict:
        """The fraction of the samples each wheel was off the road.

        Returns
        -------
        dict
            ``{road: fraction}``, each in [0, 1].
        """
        return {name: float(f) for name, f in zip(self.road_names, self.lifted.mean(axis=1))}

    def segment_fractions(self, distance, segments) -> list:
        """The fraction of each segment's samples in which any wheel of a road was off the road.

        Parameters
        ----------
        distance : ndarray, shape (n_time,)
            Where each sample was [m] (the rear axle's distance plus the road's offset, or the
            distance the segments are counted in).
        segments : list of dict
            Segments with ``start`` and ``end`` [m] in that distance.

        Returns
        -------
        ndarray, shape (n_roads, n_segments)
            Fractions in [0, 1] (0 for a segment without samples).
        """
        d = np.asarray(distance, dtype=float)
        out = np.zeros((len(self.road_names), len(segments)))
        for j, seg in enumerate(segments):
            inside = (d >= seg["start"]) & (d <= seg["end"])
            if inside.any():
                out[:, j] = self.lifted[:, inside].mean(axis=1)
        return out


def detect_lift_off(
    model, states, fs: float, band: float = LIFT_OFF_BAND, margin: float = LIFT_OFF_MARGIN
) -> LiftOff:
    """The wheels' lift-off from a Kalman estimate's augmented states.

    Parameters
    ----------
    model : VehicleModel
        The linear model the estimate's final pass used (its tyre rates and static loads).
    states : ndarray, shape (n_states, n_time)
        The augmented states (a :class:`~roadss.estimate.kalman.KalmanRoadEstimator`'s
        ``states_``):
        the model's states, then one road state per corner.
    fs : float
        Sample rate [Hz].
    band : float
        Low-pass cut-off [Hz] of the tyre forces.
    margin : float
        Flag below this many standard deviations of each wheel's dynamic tyre force above zero
        (0: only where the force pulls).

    Returns
    -------
    LiftOff
        Per road, where its wheel was off the road.
    """
    check_positive("fs", fs)
    check_positive("band", band)
    if not np.isfinite(margin) or margin < 0:
        raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
    x = np.asarray(states, dtype=float)
    n = 2 * model.n_dof
    nc = len(model.corners)
    if x.ndim != 2 or x.shape[0] != n + nc:
        raise ValueError(
            f"states must have the model's {n} states and {nc} road states in rows, got shape "
            f"{x.shape}"
        )
    wheels = [model.state_names.index(d) for d in model.dof_names[len(model.body_dofs) :]]
    kt = np.array([c.kt for c in model.corners])[:, None]
    loads = static_loads(model)
    forces = loads[:, None] + kt * (x[n:] - x[wheels])
    if x.shape[1] > 12:  # sosfiltfilt's shortest record for a second-order section
        sos = signal.butter(2, min(band, 0.4 * fs), fs=fs, output="sos")
        forces = signal.sosfiltfilt(sos, forces, axis=1)
    thresholds = margin * np.std(forces, axis=1)
    return LiftOff(model.input_names, forces < thresholds[:, None], forces, loads, thresholds)
