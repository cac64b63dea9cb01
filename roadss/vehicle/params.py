"""Vehicle parameter sets (frozen dataclasses) with the paper's Appendix A values as defaults.

Every field is in SI units. Build a variant with :func:`dataclasses.replace`, e.g.
``replace(FullCarParams(), ms=1.4 * FullCarParams().ms)`` for a +40 % payload.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass, field

__all__ = ["QuarterCarParams", "PitchParams", "RollParams", "FullCarParams", "scale_sprung_mass"]


def _positive(unit: str, doc: str, default: float):
    return field(default=default, metadata={"kind": "positive", "unit": unit, "doc": doc})


def _nonnegative(unit: str, doc: str, default: float):
    return field(default=default, metadata={"kind": "nonnegative", "unit": unit, "doc": doc})


def _attributes_from_fields(cls):
    """Append an Attributes section, built from each field's unit, meaning and default."""
    lines = ["", "", "Attributes", "----------"]
    for f in dataclasses.fields(cls):
        lines += [
            f"{f.name} : float",
            f"    {f.metadata['doc'].capitalize()} [{f.metadata['unit']}], default {f.default:g}.",
        ]
    cls.__doc__ = inspect.cleandoc(cls.__doc__).rstrip() + "\n".join(lines)
    return cls


class _Validated:
    """Mixin: checks every field against its ``kind`` metadata on construction."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            kind = f.metadata.get("kind")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(
                    f"{type(self).__name__}.{f.name} must be a real number in "
                    f"{f.metadata.get('unit')}, "
                    f"got {value!r}"
                )
            if not math.isfinite(value):
                raise ValueError(f"{type(self).__name__}.{f.name} must be finite, got {value!r}")
            if kind == "positive" and value <= 0:
                raise ValueError(
                    f"{type(self).__name__}.{f.name} must be > 0 {f.metadata['unit']}, got "
                    f"{value!r}"
                )
            if kind == "nonnegative" and value < 0:
                raise ValueError(
                    f"{type(self).__name__}.{f.name} must be >= 0 {f.metadata['unit']}, got "
                    f"{value!r}"
                )


@_attributes_from_fields
@dataclass(frozen=True)
class QuarterCarParams(_Validated):
    """Quarter car (2 DOF), the paper's Table A2."""

    ms: float = _positive("kg", "sprung mass", 250.0)
    mu: float = _positive("kg", "unsprung mass", 53.0)
    ks: float = _positive("N/m", "suspension stiffness", 1.0e4)
    cs: float = _nonnegative("N s/m", "suspension damping", 1000.0)
    kt: float = _positive("N/m", "tyre stiffness", 2.0e5)
    ct: float = _nonnegative("N s/m", "tyre damping (optional)", 0.0)


@_attributes_from_fields
@dataclass(frozen=True)
class PitchParams(_Validated):
    """Half car, pitch-bounce model (4 DOF), the paper's Table A3."""

    ms: float = _positive("kg", "body mass", 500.0)
    iy: float = _positive("kg m^2", "pitch moment of inertia", 550.0)
    mu_front: float = _positive("kg", "front wheel mass", 53.0)
    mu_rear: float = _positive("kg", "rear wheel mass", 76.0)
    ks_front: float = _positive("N/m", "front suspension stiffness", 13.0e3)
    ks_rear: float = _positive("N/m", "rear suspension stiffness", 1.0e4)
    cs_front: float = _nonnegative("N s/m", "front suspension damping", 1000.0)
    cs_rear: float = _nonnegative("N s/m", "rear suspension damping", 1000.0)
    kt_front: float = _positive("N/m", "front tyre stiffness", 2.0e5)
    ct_front: float = _nonnegative("N s/m", "front tyre damping (optional)", 0.0)
    kt_rear: float = _positive("N/m", "rear tyre stiffness", 2.0e5)
    ct_rear: float = _nonnegative("N s/m", "rear tyre damping (optional)", 0.0)
    a1: float = _positive("m", "centre of gravity to front axle", 1.5)
    a2: float = _positive("m", "centre of gravity to rear axle", 1.57)

    @property
    def wheelbase(self) -> float:
        """Front-to-rear axle distance ``a1 + a2`` [m]."""
        return self.a1 + self.a2


@_attributes_from_fields
@dataclass(frozen=True)
class RollParams(_Validated):
    """Half car, roll model (4 DOF), the paper's Table A4 (one value for both sides)."""

    ms: float = _positive("kg", "body mass", 500.0)
    ix: float = _positive("kg m^2", "roll moment of inertia", 410.0)
    mu_left: float = _positive("kg", "left wheel mass", 53.0)
    mu_right: float = _positive("kg", "right wheel mass", 53.0)
    ks_left: float = _positive("N/m", "left suspension stiffness", 11.5e3)
    ks_right: float = _positive("N/m", "right suspension stiffness", 11.5e3)
    cs_left: float = _nonnegative("N s/m", "left suspension damping", 1000.0)
    cs_right: float = _nonnegative("N s/m", "right suspension damping", 1000.0)
    kt_left: float = _positive("N/m", "left tyre stiffness", 2.0e5)
    ct_left: float = _nonnegative("N s/m", "left tyre damping (optional)", 0.0)
    kt_right: float = _positive("N/m", "right tyre stiffness", 2.0e5)
    ct_right: float = _nonnegative("N s/m", "right tyre damping (optional)", 0.0)
    b1: float = _positive("m", "centre of gravity to right wheels", 0.7)
    b2: float = _positive("m", "centre of gravity to left wheels", 0.75)

    @property
    def track(self) -> float:
        """Left-to-right wheel distance ``b1 + b2`` [m]."""
        return self.b1 + self.b2


@_attributes_from_fields
@dataclass(frozen=True)
class FullCarParams(_Validated):
    """Full car (7 DOF), the paper's Table A1."""

    ms: float = _positive("kg", "body mass", 840.0)
    ix: float = _positive("kg m^2", "roll moment of inertia", 820.0)
    iy: float = _positive("kg m^2", "pitch moment of inertia", 1100.0)
    mu_front: float = _positive("kg", "front wheel mass", 53.0)
    mu_rear: float = _positive("kg", "rear wheel mass", 76.0)
    ks_front: float = _positive("N/m", "front suspension stiffness", 1.0e4)
    ks_rear: float = _positive("N/m", "rear suspension stiffness", 13.0e3)
    cs_front: float = _nonnegative("N s/m", "front suspension damping", 1000.0)
    cs_rear: float = _nonnegative("N s/m", "rear suspension damping", 1000.0)
    kt_front: float = _positive("N/m", "front tyre stiffness", 2.0e5)
    ct_front: float = _nonnegative("N s/m", "front tyre damping (optional)", 0.0)
    kt_rear: float = _positive("N/m", "rear tyre stiffness", 2.0e5)
    ct_rear: float = _nonnegative("N s/m", "rear tyre damping (optional)", 0.0)
    a1: float = _positive("m", "centre of gravity to front axle", 1.4)
    a2: float = _positive("m", "centre of gravity to rear axle", 1.47)
    b1: float = _positive("m", "centre of gravity to right wheels", 0.7)
    b2: float = _positive("m", "centre of gravity to left wheels", 0.75)

    @property
    def wheelbase(self) -> float:
        """Front-to-rear axle distance ``a1 + a2`` [m]."""
        return self.a1 + self.a2

    @property
    def track(self) -> float:
        """Left-to-right wheel distance ``b1 + b2`` [m]."""
        return self.b1 + self.b2


def scale_sprung_mass(params, factor: float):
    """Return a copy of ``params`` with the sprung mass and body inertias multiplied by ``factor``.

    Parameters
    ----------
    params : QuarterCarParams | PitchParams | RollParams | FullCarParams
        The nominal parameter set.
    factor : float
        Mass factor, > 0 (1.4 for a +40 % payload spread like the body's own mass).

    Returns
    -------
    dataclass
        A copy of ``params`` of the same type.
    """
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not factor > 0:
        raise ValueError(f"factor must be a positive number, got {factor!r}")
    changes = {
        name: factor * getattr(params, name) for name in ("ms", "ix", "iy") if hasattr(params, name)
    }
    return dataclasses.replace(params, **changes)
