"""Layout and speed checks by the wheelbase delay: the columns' corners, the speed's scale.

The rear wheels meet the front wheels' road a wheelbase later, so each rear
deflection repeats its front one wheelbase / speed later. The whitened cross-correlation of the
deflection columns (:func:`wheelbase_delay`) finds which columns ride one track, which of the
two leads, and the delay: columns that do not sit where their names say (front and rear, or
one axle's left and right, swapped) are an error (:func:`check_layout`), and so is a speed that
the delay contradicts (:func:`check_speed`). The delay cannot tell left from right (the mirror
layout has the same delays), and neither can the model with the body accelerometer at the
centre of gravity (the car is nearly symmetric); a measured roll acceleration can, and a
mirrored drive then fits the model as if ``roll_acc`` were negated.

The measured margins, detection rates and costs are in :doc:`/own_data`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import fft, signal
from scipy.ndimage import uniform_filter1d

from roadss.core.validation import DataWarning
from roadss.estimate.sensor_checks import MAX_SPEED
from roadss.io.sensors import DEFL_COLUMNS
from roadss.vehicle import FullCarParams, full_car

__all__ = [
    "LAYOUT_RATIO",
    "DELAY_RELIABLE",
    "DELAY_STRONG",
    "SPEED_TOLERANCE",
    "SPEED_TOLERANCE_NOMINAL",
    "WheelbaseDelay",
    "check_layout",
    "check_speed",
    "wheelbase_delay",
]

#: How many times stronger than the layout the names say another layout's wheelbase delay must
#: be to be reported: between the strongest other layout on drives as named and the named
#: layout on swapped drives (:doc:`/own_data`).
LAYOUT_RATIO = 1.15

#: Height of the delay's correlation peak [robust standard deviations of the correlation] from
#: which the delay is read: above what unrelated front and rear channels reach
#: (:doc:`/own_data`).
DELAY_RELIABLE = 15.0

#: Peak height from which a speed that contradicts the delay is an error, not a warning: well
#: above what unrelated channels reach (:doc:`/own_data`).
DELAY_STRONG = 20.0

#: Largest ratio between a given speed and the one the wheelbase delay measures that passes,
#: with the car described (its wheelbase and each corner's response): above the measurement's
#: error on drives of randomised cars (:doc:`/own_data`).
SPEED_TOLERANCE = 1.5

#: The same with the paper's car standing in for an undescribed one: the corners' responses
#: differ (the delay's error grows) and so may the wheelbase.
SPEED_TOLERANCE_NOMINAL = 2.0


#: Speed units a number in m/s may have been given in, by their factor to m/s.
_SPEED_UNITS = ((3.6, "km/h"), (1 / 0.44704, "mph"), (1 / 0.3048, "ft/s"))

# The delay measurement: the first 30 s of the record, decimated to about 250 Hz, whitened over
# 1-40 Hz (the body's modes, common to front and rear at zero delay, lie mostly below; sensor
# noise takes over above) with auto-spectra smoothed over 1 Hz; delays from wheelbase / 90 m/s
# (faster is implausible, and shorter delays meet the body's common motion at zero delay) to
# wheelbase / 1.5 m/s.
_DELAY_WINDOW = 30.0
_DELAY_RATE = 250.0
_DELAY_BAND = (1.0, 40.0)
_DELAY_SMOOTH = 1.0
_DELAY_SPEEDS = (1.5, MAX_SPEED)
_SPEED_STEADY = 1.1  # a speed column that varies more than this ratio in the window: no check

#: The three ways of pairing four columns into two tracks (indices into fl, fr, rl, rr).
_PAIRINGS = (((0, 2), (1, 3)), ((0, 3), (1, 2)), ((0, 1), (2, 3)))
_NAMED = ((0, 2), (1, 3))  # the layout the names say: fl leads rl, fr leads rr


@dataclass(frozen=True)
class WheelbaseDelay:
    """Result of :func:`wheelbase_delay`: the columns' layout and the speed by the delay.

    What the delay between the front and rear deflections says. A layout is two (leading
    column, following column) pairs of column indices into ``defl_fl, defl_fr, defl_rl,
    defl_rr``: the columns that ride one track, the front one first. The names say
    ``((0, 2), (1, 3))``.

    Attributes
    ----------
    strengths : dict
        Peak height of each of the twelve layouts' correlation [robust standard deviations].
    layout : tuple
        The strongest layout.
    delay : float
        The strongest layout's delay [s] (the following column repeats the leading one's road
        this much later), corrected for the phase of the car's response at each corner.
    wheelbase : float
        Wheelbase [m] that turns the delay into a speed.
    window : float
        Length of the record measured [s].

    See Also
    --------
    check_layout, check_speed
    """

    strengths: dict
    layout: tuple
    delay: float
    wheelbase: float
    window: float

    @property
    def strength(self) -> float:
        """Peak height of the strongest layout [robust standard deviations]."""
        return self.strengths[self.layout]

    @property
    def named_strength(self) -> float:
        """Peak height of the layout the column names say."""
        return self.strengths[_NAMED]

    @property
    def reliable(self) -> bool:
        """Whether the peak stands out of the correlation's noise (:data:`DELAY_RELIABLE`)."""
        return self.strength >= DELAY_RELIABLE

    @property
    def speed(self) -> float:
        """The speed the delay gives [m/s]: wheelbase / delay."""
        return self.wheelbase / self.delay

    def assignment(self) -> dict:
        """Which corner each column holds by the strongest layout, ``{column: corner column}``.

        Of the two mirror images (left and right cannot be told apart by the delay), the one
        that moves fewer columns.

        Returns
        -------
        dict
            E.g. ``{"defl_fl": "defl_rl", ...}``: the column named ``defl_fl`` holds the rear
            left corner.
        """
        return _assignments(self.layout)[0]


def _assignments(layout):
    """The two mirror-image readings of a layout, the one that moves fewer columns first."""
    (a, b), (c, d) = layout
    options = [{a: 0, b: 2, c: 1, d: 3}, {a: 1, b: 3, c: 0, d: 2}]
    options.sort(key=lambda m: sum(m[i] != i for i in m))
    return [{DEFL_COLUMNS[i]: DEFL_COLUMNS[m[i]] for i in range(4)} for m in options]


def _direct_phase(params, f):
    """Phase [rad] of each corner's deflection response to its own wheel's road, shape (4, n_f)."""
    car = full_car(params)
    A, B = car.state_matrices()
    names, C, D = car.output_matrices()
    rows = [names.index(c) for c in DEFL_COLUMNS]
    lam, V = np.linalg.eig(A)
    CV, VinvB = C[rows] @ V, np.linalg.solve(V, B)
    direct = np.einsum("ik,ki->ik", CV, VinvB)  # (corner, mode): corner i from road i
    T = direct @ (1.0 / (2j * np.pi * f[None, :] - lam[:, None])) + np.diag(D[rows])[:, None]
    return np.angle(T)


def _peak(lags, c):
    """Height of the highest interior local maximum of c over its robust spread, and where."""
    inner = (c[1:-1] >= c[:-2]) & (c[1:-1] >= c[2:])
    if not np.any(inner):
        return 0.0, np.nan
    i = 1 + int(np.argmax(np.where(inner, c[1:-1], -np.inf)))
    centre = np.median(c)
    spread = 1.4826 * np.median(np.abs(c - centre))
    a, b, e = c[i - 1], c[i], c[i + 1]
    curve = a - 2.0 * b + e
    shift = 0.5 * (a - e) / curve if curve < 0 else 0.0
    return float((b - centre) / max(spread, 1e-300)), float(lags[i] + shift * (lags[1] - lags[0]))


def wheelbase_delay(sensors, params=None, window: float = _DELAY_WINDOW):
    """Measure the delay between the front and rear deflections, and which columns it pairs.

    The first ``window`` seconds of the four deflections, decimated to about 250 Hz, are
    whitened (each cross-spectrum divided by the smoothed auto-spectra, 1-40 Hz: the phase
    transform) and cross-correlated over delays from wheelbase / 90 m/s to wheelbase / 1.5 m/s.
    Each layout's correlation is the sum of its two pairs' magnitudes (a flipped channel changes
    a pair's sign, not its delay); the height of its peak over the correlation's robust spread
    measures how well the layout fits. The delay of the strongest layout is read again with the
    phase of each corner's response to its own road removed: the front and rear wheels respond
    with different lags, which would bias the delay (its measured errors, with the car described
    and with the paper's car standing in, are in :doc:`/own_data`).

    Parameters
    ----------
    sensors : SensorData
        Sensor data with the four deflections.
    params : FullCarParams or PitchParams, optional
        The car: its wheelbase and each corner's response (default: the paper's).
    window : float
        Length [s] of the record used (from its start).

    Returns
    -------
    WheelbaseDelay or None
        None when a deflection is missing or the record is too short to hold the delays.
    """
    if not all(c in sensors.names for c in DEFL_COLUMNS):
        return None
    full = params if isinstance(params, FullCarParams) else None
    wheelbase = float(getattr(params, "wheelbase", FullCarParams().wheelbase))
    fs = sensors.fs
    n = min(sensors.time.size, int(round(window * fs)))
    x = np.vstack([sensors[c][:n] for c in DEFL_COLUMNS])
    step = max(1, int(fs // _DELAY_RATE))
    if step > 1:
        x = signal.resample_poly(x, 1, step, axis=1)
        fs /= step
    x = signal.detrend(x, axis=1)
    n = x.shape[1]
    lo = max(wheelbase / _DELAY_SPEEDS[1], 2.0 / fs)
    hi = min(wheelbase / _DELAY_SPEEDS[0], n / fs / 3.0)
    k_lo, k_hi = int(np.floor(lo * fs)), int(np.ceil(hi * fs))
    if k_hi - k_lo < 8:
        return None
    n_fft = fft.next_fast_len(n + k_hi + 1, real=True)
    X = fft.rfft(x, n_fft, axis=1)
    f = fft.rfftfreq(n_fft, 1.0 / fs)
    width = max(1, int(round(_DELAY_SMOOTH / f[1])))
    power = uniform_filter1d(np.abs(X) ** 2, width, axis=1, mode="nearest")
    band = (f >= _DELAY_BAND[0]) & (f <= min(_DELAY_BAND[1], 0.4 * fs))
    lags = np.arange(k_lo, k_hi + 1) / fs

    def correlate(i, j, phase=None):
        """PHAT correlation of column j after column i, at lags +lags and -lags."""
        G = np.conj(X[i]) * X[j] / np.sqrt(np.maximum(power[i] * power[j], 1e-300))
        if phase is not None:
            G = G * np.exp(-1j * phase)
        G[~band] = 0.0
        r = fft.irfft(G, n_fft)
        return r[k_lo : k_hi + 1], r[n_fft - k_hi : n_fft - k_lo + 1][::-1]

    pairs = {}
    for i in range(4):
        for j in range(i + 1, 4):
            after, before = correlate(i, j)
            pairs[(i, j)], pairs[(j, i)] = np.abs(after), np.abs(before)
    strengths = {}
    for first, second in _PAIRINGS:
        for p in (first, first[::-1]):
            for q in (second, second[::-1]):
                layout = tuple(sorted((p, q), key=lambda pq: pq[0]))
                strengths[layout] = _peak(lags, pairs[p] + pairs[q])[0]
    layout = max(strengths, key=strengths.get)
    corner = {
        DEFL_COLUMNS.index(k): DEFL_COLUMNS.index(v) for k, v in _assignments(layout)[0].items()
    }
    phase = _direct_phase(full, f)
    total = sum(np.abs(correlate(a, b, phase[corner[b]] - phase[corner[a]])[0]) for a, b in layout)
    delay = _peak(lags, total)[1]
    return WheelbaseDelay(strengths, layout, delay, wheelbase, n / fs)


def check_layout(sensors, params=None, delay=None) -> None:
    """Refuse deflection columns that the wheelbase delay places at other corners.

    Raises ``ValueError`` naming the columns and the swap that fixes them when another layout's
    delay is :data:`LAYOUT_RATIO` times stronger than the named one's and stands out of the
    correlation's noise (:data:`DELAY_RELIABLE`). Front and rear, and one axle's left and right,
    are told apart; the mirror (left and right swapped on both axles) is not.

    Parameters
    ----------
    sensors : SensorData
        Sensor data with the four deflections.
    params : FullCarParams, optional
        The car (default: the paper's).
    delay : WheelbaseDelay, optional
        The delay measured already (default: :func:`wheelbase_delay` of the data).
    """
    delay = wheelbase_delay(sensors, params) if delay is None else delay
    if delay is None or delay.layout == _NAMED or not delay.reliable:
        return
    if delay.strength < LAYOUT_RATIO * delay.named_strength:
        return
    first, mirror = _assignments(delay.layout)
    raise ValueError(
        f"the deflection columns do not sit at the corners their names say: each rear wheel "
        f"repeats its front wheel's road {delay.delay:.3g} s later, and that delay pairs "
        f"{_pairs_text(delay.layout)} (peak {delay.strength:.0f} against "
        f"{delay.named_strength:.0f} for the named layout): swap {_moves(first)} in the sensor "
        f"file's header (the delay cannot tell left from right: {_moves(mirror)} would fit as "
        f"well)"
    )


def _pairs_text(layout) -> str:
    return " and ".join(f"{DEFL_COLUMNS[a]} -> {DEFL_COLUMNS[b]}" for a, b in layout)


def _moves(assignment) -> str:
    """``{column: corner}`` as the swaps (or cycles) that put every column at its corner."""
    moved = {k: v for k, v in assignment.items() if k != v}
    if not moved:
        return "nothing"
    texts, seen = [], set()
    for start in moved:
        if start in seen:
            continue
        cycle, c = [], start
        while c not in seen:
            seen.add(c)
            cycle.append(c)
            c = assignment[c]
        if len(cycle) == 2:
            texts.append(f"{cycle[0]} <-> {cycle[1]}")
        else:  # a cycle: say where each column's data belong
            texts.append(
                "the columns so that "
                + ", ".join(f"{k}'s data go to {assignment[k]}" for k in cycle)
            )
    return " and ".join(texts)


def check_speed(sensors, speed, params=None, delay=None, name: str = "speed") -> None:
    """Check a speed against the one the wheelbase delay measures.

    A speed that differs from wheelbase / delay by more than a factor
    :data:`SPEED_TOLERANCE` (:data:`SPEED_TOLERANCE_NOMINAL` with the paper's car standing in
    for an undescribed one) raises ``ValueError`` naming ``name``, the speed given and the one
    measured (with the unit it was likely given in: km/h, mph, ft/s) when the delay's peak is
    strong (:data:`DELAY_STRONG`), and warns when it is only reliable. Nothing is said when the
    delay is not measured reliably, or when a speed column varies by more than 10 % over the
    part of the record measured.

    Parameters
    ----------
    sensors : SensorData
        Sensor data with the four deflections.
    speed : float or array_like, shape (n_time,)
        The speed to check [m/s], constant or per sample.
    params : FullCarParams, optional
        The car (default: the paper's): its wheelbase.
    delay : WheelbaseDelay, optional
        The delay measured already (default: :func:`wheelbase_delay` of the data).
    name : str
        What the speed is called in the message (``"speed"``, ``"the speed column"``).
    """
    delay = wheelbase_delay(sensors, params) if delay is None else delay
    if delay is None or not delay.reliable or not np.isfinite(delay.delay):
        return
    if np.ndim(speed) == 0:
        given = float(speed)
        subject = f"{name} {given:.4g} m/s"
    else:
        part = np.asarray(speed, dtype=float)[: int(round(delay.window * sensors.fs))]
        if part.max() > _SPEED_STEADY * part.min():
            return
        given = float(part.mean())
        subject = f"{name} ({given:.4g} m/s over the first {delay.window:.3g} s)"
    measured = delay.speed
    ratio = given / measured
    described = isinstance(params, FullCarParams)
    tolerance = SPEED_TOLERANCE if described else SPEED_TOLERANCE_NOMINAL
    if max(ratio, 1.0 / ratio) <= tolerance:
        return
    hint = next(
        (f"; did you give {unit}?" for k, unit in _SPEED_UNITS if abs(np.log(ratio / k)) < 0.15),
        "",
    )
    text = (
        f"{subject} disagrees with the wheelbase delay: each rear wheel repeats its "
        f"front wheel's road {delay.delay:.3g} s later, which with the wheelbase of "
        f"{delay.wheelbase:.3g} m gives {measured:.3g} m/s{hint} (if the speed is right, the "
        f"car's wheelbase, a1 + a2, is not)"
    )
    if delay.strength >= DELAY_STRONG:
        raise ValueError(text)
    warnings.warn(
        text + f"; the delay's peak is weak ({delay.strength:.0f}), so this is not refused",
        DataWarning,
        stacklevel=2,
    )
