"""Time simulation of vehicle models: lsim (python-control), an exact fast path, Newmark-beta."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg

from roadss.core.files import atomic_path, write_columns
from roadss.core.recurrence import discrete_recurrence
from roadss.core.validation import check_choice, check_signal
from roadss.road.iso8608 import shaping_filter
from roadss.vehicle.models import VehicleModel

__all__ = [
    "SimulationResult",
    "simulate",
    "simulate_outputs",
    "foh_matrices",
    "series_system",
    "METHODS",
]

METHODS = ("lsim", "fast", "newmark")


@dataclass(frozen=True)
class SimulationResult:
    """Named time responses.

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        Time [s], uniform.
    inputs : ndarray, shape (n_inputs, n_time)
        Road inputs [m].
    outputs : ndarray, shape (n_outputs, n_time)
        Outputs (SI units of each output).
    states : ndarray, shape (n_states, n_time)
        States [m, rad, m/s, rad/s].
    input_names, output_names, state_names : tuple of str
        Row names.
    """

    time: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    states: np.ndarray
    input_names: tuple
    output_names: tuple
    state_names: tuple

    def __getitem__(self, name: str) -> np.ndarray:
        for names, data in (
            (self.output_names, self.outputs),
            (self.input_names, self.inputs),
            (self.state_names, self.states),
        ):
            if name in names:
                return data[names.index(name)]
        raise KeyError(f"{name!r} is not an output, input or state of this result")

    def to_dataframe(self):
        """A pandas DataFrame: ``time``, then inputs, outputs and states as columns.

        Returns
        -------
        pandas.DataFrame
            One row per sample.
        """
        import pandas as pd  # heavy: pandas loads only when a table is made

        cols = {"time": self.time}
        for names, data in ((self.input_names, self.inputs), (self.output_names, self.outputs)):
            cols.update(zip(names, data))
        cols.update({n: v for n, v in zip(self.state_names, self.states) if n not in cols})
        return pd.DataFrame(cols)

    def to_csv(self, path) -> None:
        """Write :meth:`to_dataframe` to ``path`` atomically.

        Parameters
        ----------
        path : str or Path
            Output CSV.
        """
        frame = self.to_dataframe()
        with atomic_path(path) as tmp:
            write_columns(tmp, {c: frame[c].to_numpy() for c in frame.columns}, digits=10)


def _check_time(t) -> tuple:
    t = check_signal("t", t, ndim=1, min_length=2)
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("t must be strictly increasing")
    if not np.allclose(dt, dt[0], rtol=1e-9, atol=0):
        raise ValueError("t must be uniformly spaced")
    return t, float(dt[0])


def _check_inputs(sys: control.StateSpace, t, u) -> tuple:
    """(t, dt, u) checked: a uniform time grid and one input row per system input."""
    t, dt = _check_time(t)
    u = check_signal("u", u, ndim=2, min_length=t.size)
    if u.shape != (sys.ninputs, t.size):
        raise ValueError(
            f"u must have shape ({sys.ninputs}, {t.size}) = (n_inputs, len(t)), got {u.shape}"
        )
    return t, dt, u


def foh_matrices(A, B, dt: float):
    """Exact discretisation for inputs linear between samples (first-order hold).

    x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1] is exact for x_dot = A x + B u when u is linear
    between samples, as ``control.forced_response`` assumes.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n, m)
        Input matrix.
    dt : float
        Sample time [s].

    Returns
    -------
    Ad : ndarray, shape (n, n)
        Transition over one sample.
    B0, B1 : ndarray, shape (n, m)
        Input matrices of u[k] and u[k+1].
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    # exp([[A, B, 0], [0, 0, I], [0, 0, 0]] dt) = [[Ad, G1, G2], ...]: G1 = int_0^dt e^{As} ds B,
    # G2 = int_0^dt e^{As} (dt - s)/dt ds B, so B0 = G1 - G2 and B1 = G2.
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n], big[:n, n : n + m], big[n : n + m, n + m :] = A * dt, B * dt, np.eye(m)
    E = linalg.expm(big)
    Ad, G1, G2 = E[:n, :n], E[:n, n : n + m], E[:n, n + m :]
    return Ad, G1 - G2, G2


def _fast(sys: control.StateSpace, dt: float, u: np.ndarray, states: bool = True):
    """Exact solution for inputs linear between samples (:func:`foh_matrices`) run by
    :func:`discrete_recurrence`. Returns (x, y), or y alone with ``states=False``."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n, m = B.shape
    Ad, B0, B1 = foh_matrices(A, B, dt)
    if not states:
        return discrete_recurrence(Ad, B0, B1, u, C=C, D=D)
    # states and outputs in one product: [x; y] = [I; C] x + [0; D] u
    xy = discrete_recurrence(
        Ad, B0, B1, u, C=np.vstack([np.eye(n), C]), D=np.vstack([np.zeros((n, m)), D])
    )
    return xy[:n], xy[n:]


def simulate_outputs(system: control.StateSpace, t, u) -> np.ndarray:
    """Outputs alone of ``simulate(system, t, u, method="fast")``, without the states.

    Parameters
    ----------
    system : control.StateSpace
        The system.
    t : array_like, shape (n_time,)
        Uniform time grid [s].
    u : array_like, shape (n_inputs, n_time)
        Inputs, linear between samples.

    Returns
    -------
    ndarray, shape (n_outputs, n_time)
        The system's outputs.
    """
    if not isinstance(system, control.StateSpace):
        raise TypeError(f"system must be a control.StateSpace, got {type(system).__name__}")
    t, dt, u = _check_inputs(system, t, u)
    return _fast(system, dt, u, states=False)


def _newmark(
    vehicle: VehicleModel, dt: float, u: np.ndarray, beta: float = 0.25, gamma: float = 0.5
):
    """Newmark-beta (average acceleration by default) on M q'' + C q' + K q = B_road r + B_rate r'
    (r' by central differences), returned as the model's states."""
    M, Cd, K, Br = (
        vehicle.mass_matrix,
        vehicle.damping_matrix,
        vehicle.stiffness_matrix,
        vehicle.road_input_matrix,
    )
    n = vehicle.n_dof
    force = Br @ u
    if vehicle.tyre_damped:
        force = force + vehicle.road_rate_matrix @ np.gradient(u, dt, axis=1)
    q = np.zeros((n, u.shape[1]))
    v = np.zeros_like(q)
    a = np.zeros_like(q)
    a[:, 0] = np.linalg.solve(M, force[:, 0])
    a0, a1 = 1.0 / (beta * dt * dt), gamma / (beta * dt)
    a2, a3 = 1.0 / (beta * dt), 1.0 / (2 * beta) - 1.0
    a4, a5 = gamma / beta - 1.0, dt * (gamma / (2 * beta) - 1.0)
    lu = linalg.lu_factor(K + a0 * M + a1 * Cd)
    for k in range(u.shape[1] - 1):
        rhs = (
            force[:, k + 1]
            + M @ (a0 * q[:, k] + a2 * v[:, k] + a3 * a[:, k])
            + Cd @ (a1 * q[:, k] + a4 * v[:, k] + a5 * a[:, k])
        )
        q[:, k + 1] = linalg.lu_solve(lu, rhs)
        a[:, k + 1] = a0 * (q[:, k + 1] - q[:, k]) - a2 * v[:, k] - a3 * a[:, k]
        v[:, k + 1] = v[:, k] + dt * ((1 - gamma) * a[:, k] + gamma * a[:, k + 1])
    return np.vstack([q, v - vehicle.rate_matrices()[1] @ u])


def simulate(system, t, u, method: str = "fast") -> SimulationResult:
    """Response of a vehicle model (or any python-control system) to road inputs, from rest.

    Parameters
    ----------
    system : VehicleModel or control.StateSpace
        The system; ``method="newmark"`` needs a VehicleModel (it works on M, C, K).
    t : array_like, shape (n_time,)
        Uniform time grid [s].
    u : array_like, shape (n_inputs, n_time)
        Inputs (road elevations [m] in the system's input order), linear between samples.
    method : {"fast", "lsim", "newmark"}
        ``"lsim"``: control.forced_response. ``"fast"``: the same exact solution by a modal
        recurrence (its agreement with lsim is measured in :doc:`/performance`). ``"newmark"``:
        Newmark average-acceleration integration of the second-order equations (the paper's
        scheme; second-order accurate).

    Returns
    -------
    SimulationResult
        Time, inputs, outputs and states, named.

    Examples
    --------
    >>> import roadss
    >>> car = roadss.full_car()
    >>> drive = roadss.paper_excitation("C", speed=15.0, duration=2.0, fs=200.0, random_state=1)
    >>> result = roadss.simulate(car, drive.time, drive.inputs)
    >>> result["body_acc"].shape, result.output_names[:3]
    ((401,), ('body_disp', 'body_vel', 'body_acc'))
    """
    check_choice("method", method, METHODS)
    vehicle = system if isinstance(system, VehicleModel) else None
    if vehicle is None and not isinstance(system, control.StateSpace):
        raise TypeError(
            f"system must be a VehicleModel or control.StateSpace, got {type(system).__name__}"
        )
    if method == "newmark" and vehicle is None:
        raise ValueError("method='newmark' needs a VehicleModel (it integrates M, C, K)")
    sys = vehicle.statespace() if vehicle is not None else system
    t, dt, u = _check_inputs(sys, t, u)
    if method == "lsim":
        res = control.forced_response(sys, t, u, return_states=True)
        x, y = np.asarray(res.states), np.asarray(res.outputs)
    elif method == "fast":
        x, y = _fast(sys, dt, u)
    else:
        x = _newmark(vehicle, dt, u)
        y = np.asarray(sys.C) @ x + np.asarray(sys.D) @ u
    y = np.atleast_2d(y)
    return SimulationResult(
        t,
        u,
        y,
        np.atleast_2d(x),
        tuple(sys.input_labels),
        tuple(sys.output_labels),
        tuple(sys.state_labels),
    )


def series_system(
    vehicle: VehicleModel, gd_n0: float, speed: float, n_low: float = 0.011, delay_order: int = 24
) -> control.StateSpace:
    """Road shaping filters in series with the vehicle: one system driven by white noise.

    One ISO shaping filter per independent track (quarter: one; pitch: one, the rear input being
    the front delayed by the wheelbase; roll: left and right; full: left and right, rears delayed).
    Delays are cascades of ``delay_order // 2`` second-order Pade sections. Inputs ``noise`` or
    ``noise_left`` / ``noise_right`` (one-sided unit PSD, see
    :func:`roadss.road.iso8608.shaping_filter`); outputs: the vehicle's outputs then its road
    inputs.

    Parameters
    ----------
    vehicle : VehicleModel
        The vehicle.
    gd_n0 : float
        Road level [m^3].
    speed : float
        Speed [m/s].
    n_low : float
        Filter cut-off [cycles/m].
    delay_order : int
        Total Pade order of the wheelbase delay (pitch and full models).

    Returns
    -------
    control.StateSpace
        The interconnected system.
    """
    if not isinstance(vehicle, VehicleModel):
        raise TypeError(f"vehicle must be a VehicleModel, got {type(vehicle).__name__}")
    base = shaping_filter(gd_n0, speed, n_low=n_low)
    plant = vehicle.statespace()
    parts, noise = [plant], []

    def track(name, out):
        noise.append(f"noise{name}")
        parts.append(
            control.ss(
                base.A,
                base.B,
                base.C,
                base.D,
                inputs=[f"noise{name}"],
                outputs=[out],
                states=[f"track{name}"],
                name=f"track{name}",
            )
        )

    def delay(src, dst):
        wheelbase = vehicle.corners[0].x - vehicle.corners[-1].x
        sections = max(1, delay_order // 2)  # a cascade of 2nd-order Pade stays well conditioned
        num, den = control.pade(wheelbase / speed / sections, 2)
        section = control.ss(control.tf(num, den))
        chain = section
        for _ in range(sections - 1):
            chain = control.series(chain, section)
        parts.append(
            control.ss(
                chain.A, chain.B, chain.C, chain.D, inputs=[src], outputs=[dst], name=f"delay_{dst}"
            )
        )

    if vehicle.name == "quarter":
        track("", "road")
    elif vehicle.name == "roll":
        track("_left", "road_left")
        track("_right", "road_right")
    elif vehicle.name == "pitch":
        track("", "road_front")
        delay("road_front", "road_rear")
    else:
        track("_left", "road_fl")
        track("_right", "road_fr")
        delay("road_fl", "road_rl")
        delay("road_fr", "road_rr")
    outputs = list(plant.output_labels) + list(plant.input_labels)
    return control.interconnect(
        parts,
        inplist=noise,
        outlist=outputs,
        inputs=noise,
        outputs=outputs,
        name=f"{vehicle.name}_on_iso_road",
    )
