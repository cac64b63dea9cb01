"""Vehicle files (TOML): a user's car, its springs and dampers linear or not.

A vehicle file has a top-level ``model`` (``quarter``, ``pitch``, ``roll`` or ``full``) and a
``[vehicle]`` table whose keys are the model's parameter fields (:mod:`roadss.vehicle.params`).
Masses, inertias, tyre stiffnesses and lengths are numbers. A spring (``ks*``) is a number [N/m]
or ``{ deflection = [...], force = [...] }`` (m, N: progressive springs, bump and rebound stops);
a damper (``cs*``) is a number [N s/m], ``{ compression = C1, rebound = C2 }`` (bilinear) or
``{ velocity = [...], force = [...] }`` (m/s, N), force positive in rebound. Tyre damping
(``ct*``, optional) is a number [N s/m]. Damper friction (``friction*``, optional, one per
damper key: ``friction_front`` with ``cs_front``) is the Coulomb force [N] of each of those
dampers, smoothed over :data:`~roadss.vehicle.characteristics.FRICTION_VELOCITY`. A tyre's
contact length (``tyre_contact*``, optional, one per tyre key: ``tyre_contact_front`` with
``kt_front``) is the length [m] of its footprint, over which the tyre averages the road
(:mod:`roadss.road.footprint`). Keys left out take the paper's values (no tyre damping, no
friction, a point contact). The linear models are built from the
linearised characteristics (:meth:`Vehicle.params`); the characteristics themselves are kept
for nonlinear work.

An optional ``[sensors]`` table says where the body accelerometers sit: ``body_acc = [x, y]``
and any others, ``body_acc_2 = [x, y]``, ... [m from the centre of gravity, x forward, y left;
:mod:`roadss.vehicle.accelerometers`]. ``body_acc`` left out is at the centre of gravity; every
other body accelerometer a drive has must be there. Gyros and wheel accelerometers need no
position. An optional ``[gains]`` table holds known sensor gains, ``defl_fl = 1.03`` (the
channel reads 3 % high; :mod:`roadss.vehicle.channel_gains`): the estimate divides each channel
by its gain first.
"""

from __future__ import annotations

import dataclasses
import difflib
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadss.core.files import read_toml, write_text
from roadss.core.registry import MODEL_NAMES
from roadss.core.validation import check_choice
from roadss.vehicle.accelerometers import check_positions
from roadss.vehicle.channel_gains import check_gains
from roadss.vehicle.characteristics import (
    FRICTION_RMS,
    FRICTION_VELOCITY,
    Linear,
    Table,
    characteristic_from_toml,
    friction_damping,
)
from roadss.vehicle.models import VehicleModel, build_model
from roadss.vehicle.params import FullCarParams, PitchParams, QuarterCarParams, RollParams

if sys.version_info >= (3, 11):
    import tomllib  # standard library from Python 3.11
else:  # Python 3.10
    import tomli as tomllib  # Python 3.10: the backport

__all__ = [
    "PARAM_CLASSES",
    "Vehicle",
    "contact_key",
    "contact_keys",
    "friction_key",
    "friction_keys",
    "linear_vehicle",
    "read_vehicle",
    "vehicle_template",
    "vehicle_from_toml",
]

#: The parameter set of each model.
PARAM_CLASSES = {
    "quarter": QuarterCarParams,
    "pitch": PitchParams,
    "roll": RollParams,
    "full": FullCarParams,
}


def _kind(field: str) -> str:
    if field.startswith("friction"):
        return "friction"
    if field.startswith("tyre_contact"):
        return "contact"
    return "spring" if field.startswith("ks") else "damper" if field.startswith("cs") else "number"


def friction_key(damper: str) -> str:
    """The friction key of a damper key: ``friction_front`` for ``cs_front``.

    Parameters
    ----------
    damper : str
        A damper field, ``cs`` or ``cs_<side>``.

    Returns
    -------
    str
        ``friction`` or ``friction_<side>``.
    """
    if not damper.startswith("cs"):
        raise ValueError(f"damper must be a damper key (cs, cs_<side>), got {damper!r}")
    return "friction" + damper[2:]


def friction_keys(model: str) -> tuple:
    """The friction keys of a model, one per damper key.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.

    Returns
    -------
    tuple of str
        E.g. ``("friction_front", "friction_rear")`` for the full car.
    """
    return _keys_of(model, "cs", friction_key)


def contact_key(tyre: str) -> str:
    """The contact-length key of a tyre key: ``tyre_contact_front`` for ``kt_front``.

    Parameters
    ----------
    tyre : str
        A tyre-stiffness field, ``kt`` or ``kt_<side>``.

    Returns
    -------
    str
        ``tyre_contact`` or ``tyre_contact_<side>``.
    """
    if not tyre.startswith("kt"):
        raise ValueError(f"tyre must be a tyre-stiffness key (kt, kt_<side>), got {tyre!r}")
    return "tyre_contact" + tyre[2:]


def contact_keys(model: str) -> tuple:
    """The contact-length keys of a model, one per tyre-stiffness key.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.

    Returns
    -------
    tuple of str
        E.g. ``("tyre_contact_front", "tyre_contact_rear")`` for the full car.
    """
    return _keys_of(model, "kt", contact_key)


def _keys_of(model: str, prefix: str, key_of) -> tuple:
    """``key_of(field)`` for each of the model's parameter fields that start with ``prefix``."""
    cls = PARAM_CLASSES[check_choice("model", model, MODEL_NAMES)]
    return tuple(key_of(f.name) for f in dataclasses.fields(cls) if f.name.startswith(prefix))


@dataclass(frozen=True)
class Vehicle:
    """A vehicle described by a file: a model and its characteristics.

    Attributes
    ----------
    model : str
        Model name.
    values : dict
        ``{field: number or characteristic}`` for every parameter field of the model, the
        springs and dampers as :class:`~roadss.vehicle.characteristics.Linear`,
        :class:`~roadss.vehicle.characteristics.Bilinear` or
        :class:`~roadss.vehicle.characteristics.Table`; and the dampers' Coulomb friction [N]
        under the friction keys (:func:`friction_keys`; a key left out is 0); the tyres'
        contact lengths [m] under the contact keys (:func:`contact_keys`; a key left out is 0,
        a point contact).
    rate_rms : dict, optional
        ``{friction key: rms deflection rate [m/s]}`` at which :meth:`params` linearises the
        friction and the damper tables of that key's dampers (:meth:`linearised_at`; infinite:
        their far slopes alone, :meth:`dampers_as_residual`); a key left out takes
        :data:`~roadss.vehicle.characteristics.FRICTION_RMS`. Not part of the file.
    sensors : dict, optional
        ``{body accelerometer: (x, y)}`` [m from the centre of gravity, forward and left]: the
        file's ``[sensors]`` table (``body_acc`` at the centre of gravity when left out).
    gains : dict, optional
        ``{channel: gain}``: the factor each channel reads by (the file's ``[gains]`` table,
        :mod:`roadss.vehicle.channel_gains`); a channel left out reads right.
    """

    model: str
    values: dict
    rate_rms: dict = dataclasses.field(default_factory=dict)
    sensors: dict = dataclasses.field(default_factory=dict)
    gains: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "sensors", check_positions(self.sensors, "sensors"))
        object.__setattr__(self, "gains", check_gains(self.gains, "gains"))

    def with_sensors(self, positions: dict):
        """The same car with body accelerometers placed (added to, or moving, its own).

        Parameters
        ----------
        positions : dict
            ``{body accelerometer: (x, y)}`` [m from the centre of gravity, forward and left].

        Returns
        -------
        Vehicle
            The car with ``sensors`` updated.
        """
        placed = check_positions(positions, "positions")
        return dataclasses.replace(self, sensors={**self.sensors, **placed})

    @property
    def linear(self) -> bool:
        """Whether every spring and damper is linear and none has friction."""
        return all(
            isinstance(v, Linear) if _kind(k) != "friction" else v == 0.0
            for k, v in self.values.items()
            if _kind(k) not in ("number", "contact")
        )

    @property
    def rate_dependent_dampers(self) -> tuple:
        """The damper fields whose linearisation depends on the rate's amplitude.

        A damper with friction or given as a table: :meth:`params` takes it at an rms
        deflection rate (``rate_rms``). A linear or bilinear damper's is the same at
        every amplitude.

        Returns
        -------
        tuple of str
            E.g. ``("cs_front", "cs_rear")``.
        """
        return tuple(
            k
            for k, v in self.values.items()
            if _kind(k) == "damper" and (self.friction(k) > 0 or isinstance(v, Table))
        )

    def friction(self, damper: str) -> float:
        """The Coulomb friction [N] of a damper key's dampers (0 when the file gives none).

        Parameters
        ----------
        damper : str
            A damper field, e.g. ``cs_front``.

        Returns
        -------
        float
            F_c [N].
        """
        return float(self.values.get(friction_key(damper), 0.0))

    def contact_length(self, tyre: str) -> float:
        """The contact length [m] of a tyre key's tyres (0, a point contact, when not given).

        Parameters
        ----------
        tyre : str
            A tyre-stiffness field, e.g. ``kt_front``.

        Returns
        -------
        float
            The footprint's length L [m].
        """
        return float(self.values.get(contact_key(tyre), 0.0))

    def linearised_at(self, rates: dict):
        """The car whose :meth:`params` take friction and damper tables at given rms rates.

        Parameters
        ----------
        rates : dict
            ``{friction key: rms deflection rate [m/s]}``, each > 0.

        Returns
        -------
        Vehicle
            The same characteristics; only their linearisation differs.
        """
        keys = friction_keys(self.model)
        for key, rate in rates.items():
            if key not in keys:
                raise ValueError(f"rates: {key!r} is not a friction key ({', '.join(keys)})")
            if not (np.isfinite(rate) and rate > 0):
                raise ValueError(f"rates[{key!r}] must be an rms rate > 0 m/s, got {rate!r}")
        return dataclasses.replace(self, rate_rms={**self.rate_rms, **rates})

    def dampers_as_residual(self):
        """The car whose :meth:`params` take its rate-dependent dampers by their far slopes.

        A damper with friction keeps its linear rate alone, its friction wholly a residual
        force (:mod:`roadss.vehicle.residual`); a damper table the mean of its end slopes
        (:meth:`~roadss.vehicle.characteristics.Table.equivalent_rate` at an infinite rms), the
        rest of it residual: as a smoother that linearises the residuals at every sample takes
        them (:mod:`roadss.filter.linearised_smoother`), so that no equivalent damping of the
        drive's amplitude is left in the car where the rate is small.

        Returns
        -------
        Vehicle
            The same characteristics; only their linearisation differs.
        """
        infinite = {friction_key(k): np.inf for k in self.rate_dependent_dampers}
        return dataclasses.replace(self, rate_rms={**self.rate_rms, **infinite})

    def params(self):
        """The parameter set of the linearised car.

        A spring is taken at its ``linear_rate`` (its slopes at the static position); a damper at
        its statistical linearisation at the rms deflection rate of ``rate_rms``
        (:meth:`~roadss.vehicle.characteristics.Table.equivalent_rate`: a table follows the
        amplitudes it meets, not its slope at zero), plus its friction's
        (:func:`~roadss.vehicle.characteristics.friction_damping`).

        Returns
        -------
        QuarterCarParams, PitchParams, RollParams or FullCarParams
            The parameters.
        """
        numbers = {}
        for k, v in self.values.items():
            kind = _kind(k)
            if kind in ("friction", "contact"):
                continue
            if kind != "damper":
                numbers[k] = v if kind == "number" else v.linear_rate()
                continue
            rms = self.rate_rms.get(friction_key(k), FRICTION_RMS)
            numbers[k] = v.equivalent_rate(rms)
            if self.friction(k) > 0 and np.isfinite(rms):  # infinite: friction a residual
                numbers[k] += friction_damping(self.friction(k), rms)
        return PARAM_CLASSES[self.model](**numbers)

    def linear_model(self, model: str = None) -> VehicleModel:
        """The linear model of the car: its :meth:`params` and where its accelerometers sit.

        Parameters
        ----------
        model : {"quarter", "pitch", "roll", "full"}, optional
            The model (default the file's).

        Returns
        -------
        VehicleModel
            :func:`~roadss.vehicle.models.build_model` of the linearised car, with the body
            accelerometers of ``sensors``.
        """
        return build_model(self.model if model is None else model, self.params(), self.sensors)

    def to_toml(self) -> str:
        """The vehicle as a commented TOML file (units in comments); reads back identically.

        Returns
        -------
        str
            The file's text.
        """
        cls = PARAM_CLASSES[self.model]
        lines = [
            "# roadss vehicle file. Units: SI. Springs: a number [N/m] or",
            "# { deflection = [m...], force = [N...] }; dampers: a number [N s/m],",
            "# { compression = ..., rebound = ... } [N s/m] or",
            "# { velocity = [m/s...], force = [N...] };",
            "# deflection = body corner - wheel, force positive in rebound. Tyre damping",
            "# (ct_*, optional): a number [N s/m], 0 for none. Damper friction (friction_*,",
            f"# optional): Coulomb force [N], F clip(v / {FRICTION_VELOCITY!r} m/s, -1, 1).",
            "# Tyre contact length (tyre_contact_*, optional): the footprint [m], 0 for a point.",
            f'model = "{self.model}"',
            "",
            "[vehicle]",
        ]
        for f in dataclasses.fields(cls):
            value = self.values[f.name]
            text = value.to_toml() if _kind(f.name) != "number" else repr(float(value))
            lines.append(f"{f.name} = {text}  # {f.metadata['doc']} [{f.metadata['unit']}]")
        for key in friction_keys(self.model):
            value = float(self.values.get(key, 0.0))
            if value > 0:
                lines.append(f"{key} = {value!r}  # Coulomb friction of each such damper [N]")
        for key in contact_keys(self.model):
            value = float(self.values.get(key, 0.0))
            if value > 0:
                lines.append(f"{key} = {value!r}  # contact length of each such tyre [m]")
        if self.sensors:
            lines += ["", "[sensors]  # body accelerometers: [x forward, y left] m from the CG"]
            lines += [f"{name} = [{x!r}, {y!r}]" for name, (x, y) in self.sensors.items()]
        if self.gains:
            lines += ["", "[gains]  # the factor each channel reads by (1.03: 3 % high)"]
            lines += [f"{name} = {gain!r}" for name, gain in self.gains.items()]
        return "\n".join(lines) + "\n"

    def write(self, path) -> Path:
        """Write :meth:`to_toml` to ``path`` atomically.

        Parameters
        ----------
        path : str or Path
            Output file.

        Returns
        -------
        Path
            ``path``.
        """
        return write_text(path, self.to_toml())


def vehicle_template(model: str = "full") -> Vehicle:
    """The paper's car for ``model``, as a vehicle (write it with :meth:`Vehicle.write`).

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        The model.

    Returns
    -------
    Vehicle
        Every spring and damper linear, at the paper's values.

    Examples
    --------
    >>> car = vehicle_template("quarter")
    >>> car.params().ks, car.linear
    (10000.0, True)
    """
    return linear_vehicle(PARAM_CLASSES[check_choice("model", model, MODEL_NAMES)]())


def linear_vehicle(params) -> Vehicle:
    """A parameter set as a vehicle with linear springs and dampers.

    Parameters
    ----------
    params : QuarterCarParams, PitchParams, RollParams or FullCarParams
        The parameters.

    Returns
    -------
    Vehicle
        Its ``params()`` equal ``params``.
    """
    model = next((m for m, cls in PARAM_CLASSES.items() if type(params) is cls), None)
    if model is None:
        raise TypeError(f"params must be one of the models' parameter sets, got {params!r}")
    values = {
        f.name: Linear(getattr(params, f.name))
        if _kind(f.name) != "number"
        else float(getattr(params, f.name))
        for f in dataclasses.fields(params)
    }
    return Vehicle(model, values)


def read_vehicle(path) -> Vehicle:
    """Read and validate a vehicle file (see the module docstring for the format).

    Raises ``ValueError`` naming the key for an unknown key (with the closest valid one), a
    wrong type, a non-positive mass, stiffness or length, a table that is not strictly
    increasing or does not pass through zero; nothing is read half.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    Vehicle
        The vehicle.
    """
    path = Path(path)
    return _vehicle_from(read_toml(path, "vehicle file"), f"vehicle file {str(path)!r}")


def vehicle_from_toml(text: str) -> Vehicle:
    """A vehicle from the text of a vehicle file (:meth:`Vehicle.to_toml`), validated.

    Parameters
    ----------
    text : str
        The TOML text.

    Returns
    -------
    Vehicle
        The vehicle.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"the vehicle text is not valid TOML: {exc}") from None
    return _vehicle_from(data, "the vehicle text")


def _vehicle_from(data: dict, where: str) -> Vehicle:
    """Validate a parsed vehicle file; ``where`` names it in the messages."""
    unknown = sorted(set(data) - {"model", "vehicle", "sensors", "gains"})
    if unknown:
        raise ValueError(
            f"{where}: unknown top-level key(s) {', '.join(unknown)}; expected model, [vehicle] "
            "and optionally [sensors] and [gains]"
        )
    sensors, gains = data.get("sensors", {}), data.get("gains", {})
    for name, table in (("sensors", sensors), ("gains", gains)):
        if not isinstance(table, dict):
            raise ValueError(f"{where}: [{name}] must be a table")
    sensors = check_positions(sensors, f"{where}: [sensors]")
    gains = check_gains(gains, f"{where}: [gains]")
    model = data.get("model")
    if model is None:
        raise ValueError(f"{where} needs model = one of {', '.join(MODEL_NAMES)}")
    check_choice("model", model, MODEL_NAMES)
    table = data.get("vehicle", {})
    if not isinstance(table, dict):
        raise ValueError(f"{where}: [vehicle] must be a table")
    cls = PARAM_CLASSES[model]
    fields = {f.name: f for f in dataclasses.fields(cls)}
    known = list(fields) + list(friction_keys(model)) + list(contact_keys(model))
    for key in table:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"unknown key {key!r} in [vehicle] of a {model} car{hint} "
                f"(keys: {', '.join(known)})"
            )
    defaults = vehicle_template(model).values
    values = {}
    for name, f in fields.items():
        if name not in table:
            values[name] = defaults[name]
        elif _kind(name) == "number":
            value = table[name]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} must be a number in {f.metadata['unit']}, got {value!r}")
            values[name] = float(value)
        else:
            values[name] = characteristic_from_toml(name, table[name], _kind(name))
    for key in friction_keys(model):
        if key in table:
            value = table[key]
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not np.isfinite(value)
                or value < 0
            ):
                raise ValueError(f"{key} must be a Coulomb force >= 0 N, got {value!r}")
            values[key] = float(value)
    for key in contact_keys(model):
        if key in table:
            value = table[key]
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not np.isfinite(value)
                or not 0 <= value < 1
            ):
                raise ValueError(
                    f"{key} must be a tyre's contact length in m, >= 0 and < 1, got {value!r}"
                )
            values[key] = float(value)
    vehicle = Vehicle(model, values, sensors=sensors, gains=gains)
    vehicle.params()  # the parameter set checks signs and finiteness, naming the field
    return vehicle
