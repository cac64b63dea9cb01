"""Spring and damper characteristics: linear, bilinear (dampers), tabulated; their linearisation.

Sign convention: deflection = body corner - wheel, positive in rebound (extension); a spring's
or damper's force is positive when it pulls the body down towards the wheel, i.e. it has the
sign of the deflection (springs) or of the deflection rate (dampers).

A damper's Coulomb friction F_c [N] adds F_c clip(v / v_e, -1, 1) to its force at deflection
rate v, with v_e = :data:`FRICTION_VELOCITY`: the sign function made continuous by a steep
linear ramp, piecewise linear like every other characteristic, so that the residual forces
(:mod:`roadss.vehicle.residual`), the simulation's Newton steps and the Gaussian expectations
stay exact. A linear model cannot take the ramp's slope at zero (F_c / v_e, tens of kN s/m: it
would make every suspension mode overdamped); it takes the statistical linearisation at the
drive's rms deflection rate instead (:func:`friction_damping`). So does a damper's table
(``equivalent_rate``): its slope at zero is not what the car meets either (a friction written
as a table, F_c tanh(v / v_e) + c v, is as steep there as the ramp).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

__all__ = [
    "FRICTION_RMS",
    "FRICTION_VELOCITY",
    "Linear",
    "Bilinear",
    "Table",
    "characteristic_from_toml",
    "check_rms",
    "friction_damping",
    "friction_force",
]

#: Deflection rate v_e [m/s] over which a damper's Coulomb friction ramps from -F_c to F_c.
FRICTION_VELOCITY = 0.005

#: Rms deflection rate [m/s] at which the linearised car takes friction when no drive tells
#: (the modal check, the linear models of a vehicle file): a smooth road's (class B at 20 m/s).
FRICTION_RMS = 0.1


def friction_force(friction: float, rate):
    """A damper's Coulomb friction force, F_c clip(v / v_e, -1, 1).

    Parameters
    ----------
    friction : float
        Coulomb force F_c [N], >= 0.
    rate : array_like
        Deflection rate v [m/s], any shape.

    Returns
    -------
    ndarray
        Force [N], positive in rebound, shape of ``rate``.
    """
    return friction * np.clip(np.asarray(rate, dtype=float) / FRICTION_VELOCITY, -1.0, 1.0)


def friction_damping(friction: float, rms: float) -> float:
    """The equivalent damping of Coulomb friction for a Gaussian deflection rate.

    The statistical linearisation E[v f(v)] / E[v^2] of :func:`friction_force` for
    v ~ N(0, rms^2), which by Stein's lemma is E f'(v) = (F_c / v_e) (2 Phi(v_e / rms) - 1); it
    tends to F_c sqrt(2 / pi) / rms (the sign function's) as v_e / rms -> 0.

    Parameters
    ----------
    friction : float
        Coulomb force F_c [N], >= 0.
    rms : float
        Rms deflection rate [m/s], > 0.

    Returns
    -------
    float
        Damping coefficient [N s/m] to add to the damper's linear rate.
    """
    if not (np.isfinite(rms) and rms > 0):
        raise ValueError(f"rms must be a finite deflection rate > 0 m/s, got {rms!r}")
    ratio = FRICTION_VELOCITY / rms
    return float(friction / FRICTION_VELOCITY * (2.0 * ndtr(ratio) - 1.0))


def check_rms(rms: float) -> None:
    """Raise unless ``rms`` is an rms amplitude > 0 (infinite allowed: the far slopes alone).

    Parameters
    ----------
    rms : float
        Rms deflection rate [m/s] or deflection [m].
    """
    if isinstance(rms, bool) or not (np.asarray(rms).ndim == 0 and float(rms) > 0):
        raise ValueError(f"rms must be an rms amplitude > 0 (m/s or m), got {rms!r}")


@dataclass(frozen=True)
class Linear:
    """A linear spring [N/m] or damper [N s/m].

    Attributes
    ----------
    rate : float
        Stiffness or damping coefficient.
    """

    rate: float

    def force_at(self, x):
        """Force [N] at deflection [m] or deflection rate [m/s] ``x``.

        Parameters
        ----------
        x : array_like
            Deflection or its rate.

        Returns
        -------
        ndarray
            Force [N].
        """
        return self.rate * np.asarray(x, dtype=float)

    def scaled(self, factor: float):
        """The characteristic with every force multiplied by ``factor`` (identification's rate).

        Parameters
        ----------
        factor : float
            Positive factor.

        Returns
        -------
        Linear
            The scaled characteristic.
        """
        return Linear(self.rate * factor)

    def linear_rate(self) -> float:
        """The rate of the linearised car.

        Returns
        -------
        float
            ``rate``.
        """
        return float(self.rate)

    def equivalent_rate(self, rms: float) -> float:
        """The statistical linearisation at a Gaussian argument of rms ``rms``: ``rate``.

        Parameters
        ----------
        rms : float
            Rms deflection rate [m/s] (or deflection [m]), > 0; infinite allowed.

        Returns
        -------
        float
            ``rate``, whatever the amplitude.
        """
        check_rms(rms)
        return float(self.rate)

    def piecewise(self):
        """The characteristic as knots, forces there and the slopes beyond the end knots.

        Returns
        -------
        knots, forces : tuple of float
            ``(0.0,)`` and ``(0.0,)``.
        slope_below, slope_above : float
            Both ``rate``.
        """
        return (0.0,), (0.0,), float(self.rate), float(self.rate)

    def to_toml(self) -> str:
        """The TOML value.

        Returns
        -------
        str
            The number.
        """
        return repr(float(self.rate))


@dataclass(frozen=True)
class Bilinear:
    """A damper with one coefficient in compression and another in rebound [N s/m].

    Attributes
    ----------
    compression : float
        Coefficient for negative deflection rates (the wheel moving towards the body).
    rebound : float
        Coefficient for positive rates (the body corner moving away from the wheel).
    """

    compression: float
    rebound: float

    def force_at(self, v):
        """Force [N] at deflection rate ``v`` [m/s].

        Parameters
        ----------
        v : array_like
            Deflection rate [m/s].

        Returns
        -------
        ndarray
            Force [N].
        """
        v = np.asarray(v, dtype=float)
        return np.where(v > 0, self.rebound, self.compression) * v

    def scaled(self, factor: float):
        """The characteristic with every force multiplied by ``factor`` (identification's rate).

        Parameters
        ----------
        factor : float
            Positive factor.

        Returns
        -------
        Bilinear
            The scaled characteristic.
        """
        return Bilinear(self.compression * factor, self.rebound * factor)

    def linear_rate(self) -> float:
        """The mean of the two coefficients: the linearised car's damping.

        For a rate symmetric about zero it is the least-squares linear fit of the force.

        Returns
        -------
        float
            ``(compression + rebound) / 2`` [N s/m].
        """
        return 0.5 * (self.compression + self.rebound)

    def equivalent_rate(self, rms: float) -> float:
        """The statistical linearisation at a zero-mean Gaussian rate of rms ``rms``.

        E f'(v) = (compression + rebound) / 2 for every rms: the mean of the coefficients.

        Parameters
        ----------
        rms : float
            Rms deflection rate [m/s], > 0; infinite allowed.

        Returns
        -------
        float
            ``(compression + rebound) / 2`` [N s/m].
        """
        check_rms(rms)
        return self.linear_rate()

    def piecewise(self):
        """The characteristic as knots, forces there and the slopes beyond the end knots.

        Returns
        -------
        knots, forces : tuple of float
            ``(0.0,)`` and ``(0.0,)``.
        slope_below, slope_above : float
            ``compression`` and ``rebound``.
        """
        return (0.0,), (0.0,), float(self.compression), float(self.rebound)

    def to_toml(self) -> str:
        """The TOML value.

        Returns
        -------
        str
            An inline table.
        """
        return f"{{ compression = {float(self.compression)!r}, rebound = {float(self.rebound)!r} }}"


@dataclass(frozen=True)
class Table:
    """A piecewise-linear characteristic through the origin, extrapolated by its end slopes.

    Attributes
    ----------
    x : tuple of float
        Deflections [m] or deflection rates [m/s], strictly increasing, 0 among them.
    force : tuple of float
        Forces [N] at ``x``, 0 at 0, positive in rebound.
    kind : {"spring", "damper"}
        What it describes (the TOML keys are ``deflection`` or ``velocity``).
    """

    x: tuple
    force: tuple
    kind: str = "damper"

    def force_at(self, x):
        """Force [N] at ``x``, linear between the points and beyond the ends.

        Parameters
        ----------
        x : array_like
            Deflection [m] or rate [m/s].

        Returns
        -------
        ndarray
            Force [N].
        """
        xs, fs = np.asarray(self.x), np.asarray(self.force)
        x = np.asarray(x, dtype=float)
        out = np.interp(x, xs, fs)
        lo = (fs[1] - fs[0]) / (xs[1] - xs[0])
        hi = (fs[-1] - fs[-2]) / (xs[-1] - xs[-2])
        out = np.where(x < xs[0], fs[0] + lo * (x - xs[0]), out)
        return np.where(x > xs[-1], fs[-1] + hi * (x - xs[-1]), out)

    def scaled(self, factor: float):
        """The characteristic with every force multiplied by ``factor`` (identification's rate).

        Parameters
        ----------
        factor : float
            Positive factor.

        Returns
        -------
        Table
            The scaled characteristic.
        """
        return Table(self.x, tuple(f * factor for f in self.force), self.kind)

    def linear_rate(self) -> float:
        """The mean of the slopes either side of the origin: the linearised car's rate.

        Returns
        -------
        float
            Rate [N/m or N s/m].
        """
        xs, fs = np.asarray(self.x), np.asarray(self.force)
        i = int(np.flatnonzero(xs == 0.0)[0])
        slopes = []
        if i > 0:
            slopes.append((fs[i] - fs[i - 1]) / (xs[i] - xs[i - 1]))
        if i < xs.size - 1:
            slopes.append((fs[i + 1] - fs[i]) / (xs[i + 1] - xs[i]))
        return float(np.mean(slopes))

    def equivalent_rate(self, rms: float) -> float:
        """The statistical linearisation at a zero-mean Gaussian argument of rms ``rms``.

        E[x f(x)] / E[x^2] = E f'(x) (Stein's lemma) for x ~ N(0, rms^2): each segment's slope
        weighed by the probability that x falls in it, the end slopes by the tails'. It
        follows the amplitudes the car meets: a table steep at zero (a friction written as
        F_c tanh(v / v_e) + c v) takes its steep part only as often as the rate is that small.
        An infinite rms gives the mean of the end slopes (the knots all at the centre).

        Parameters
        ----------
        rms : float
            Rms deflection rate [m/s] (or deflection [m] for a spring), > 0; infinite allowed.

        Returns
        -------
        float
            Rate [N s/m or N/m].
        """
        check_rms(rms)
        xs, fs = np.asarray(self.x), np.asarray(self.force)
        slopes = np.concatenate(
            [[(fs[1] - fs[0]) / (xs[1] - xs[0])], np.diff(fs) / np.diff(xs)]
            + [[(fs[-1] - fs[-2]) / (xs[-1] - xs[-2])]]
        )
        if not np.isfinite(rms):
            return float(0.5 * (slopes[0] + slopes[-1]))
        weights = np.diff(np.concatenate([[0.0], ndtr(xs / rms), [1.0]]))
        return float(weights @ slopes)

    def piecewise(self):
        """The characteristic as knots, forces there and the slopes beyond the end knots.

        Returns
        -------
        knots, forces : tuple of float
            ``x`` and ``force``.
        slope_below, slope_above : float
            The first and the last segment's slope.
        """
        xs, fs = self.x, self.force
        below = (fs[1] - fs[0]) / (xs[1] - xs[0])
        above = (fs[-1] - fs[-2]) / (xs[-1] - xs[-2])
        return tuple(xs), tuple(fs), float(below), float(above)

    def to_toml(self) -> str:
        """The TOML value.

        Returns
        -------
        str
            An inline table.
        """
        key = "deflection" if self.kind == "spring" else "velocity"
        xs = ", ".join(repr(float(v)) for v in self.x)
        fs = ", ".join(repr(float(v)) for v in self.force)
        return f"{{ {key} = [{xs}], force = [{fs}] }}"


def _number(key, value, unit, positive=True):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{key} must be a number in {unit}, got {value!r}")
    if not np.isfinite(value) or (positive and not value > 0) or value < 0:
        raise ValueError(
            f"{key} must be a finite number {'> 0' if positive else '>= 0'} {unit}, got {value!r}"
        )
    return float(value)


def characteristic_from_toml(key: str, value, kind: str):
    """A spring's or damper's characteristic from its TOML value, validated.

    Parameters
    ----------
    key : str
        The key (named in errors), e.g. ``cs_front``.
    value : float or dict
        A number (linear), ``{compression, rebound}`` (dampers) or a table
        (``{deflection, force}`` for springs, ``{velocity, force}`` for dampers).
    kind : {"spring", "damper"}
        What the key describes.

    Returns
    -------
    Linear, Bilinear or Table
        The characteristic.
    """
    unit = "N/m" if kind == "spring" else "N s/m"
    if not isinstance(value, dict):
        return Linear(_number(key, value, unit, positive=kind == "spring"))
    table_key = "deflection" if kind == "spring" else "velocity"
    allowed = {table_key, "force"} | ({"compression", "rebound"} if kind == "damper" else set())
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ValueError(
            f"{key} has unknown key(s) {', '.join(unknown)}; a {kind} is a number, "
            + ("{ compression, rebound } or " if kind == "damper" else "")
            + f"{{ {table_key}, force }}"
        )
    if set(value) == {"compression", "rebound"}:
        return Bilinear(
            _number(f"{key}.compression", value["compression"], unit),
            _number(f"{key}.rebound", value["rebound"], unit),
        )
    if set(value) != {table_key, "force"}:
        raise ValueError(f"{key} must give both {table_key} and force, got {', '.join(value)}")
    x_unit = "m" if kind == "spring" else "m/s"
    xs, fs = value[table_key], value["force"]
    for name, seq in ((table_key, xs), ("force", fs)):
        if not isinstance(seq, list) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in seq
        ):
            raise ValueError(f"{key}.{name} must be a list of numbers, got {seq!r}")
    if len(xs) != len(fs) or len(xs) < 2:
        raise ValueError(
            f"{key}: {table_key} and force must hold as many values, at least 2; got "
            f"{len(xs)} and {len(fs)}"
        )
    x, f = np.asarray(xs, dtype=float), np.asarray(fs, dtype=float)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
        raise ValueError(f"{key} holds NaN or infinite values")
    if np.any(np.diff(x) <= 0):
        raise ValueError(f"{key}.{table_key} must be strictly increasing ({x_unit}), got {xs}")
    zero = np.flatnonzero(x == 0.0)
    if zero.size != 1 or f[zero[0]] != 0.0:
        found = f"no {table_key} 0 {x_unit}" if zero.size != 1 else f"force {f[zero[0]]:g} N there"
        raise ValueError(
            f"{key} must pass through the origin: {table_key} 0 {x_unit} with force 0 N, "
            f"got {found}"
        )
    against = np.flatnonzero(f * x < 0)
    if against.size:
        i = int(against[0])
        raise ValueError(
            f"{key}: the force must have the sign of the {table_key} (a {kind} resists it; "
            f"positive in rebound, the body corner moving away from the wheel), got {f[i]:g} N "
            f"at {x[i]:g} {x_unit}; data positive in compression: negate the {table_key}s and "
            "forces"
        )
    return Table(tuple(float(v) for v in x), tuple(float(v) for v in f), kind)
