"""Vehicle models assembled from their geometry, as M, C, K matrices and python-control systems.

Coordinates: ``x`` forward and ``y`` to the left of the centre of gravity [m]; displacements up
from static equilibrium [m]; pitch positive nose-up and roll positive left side up [rad]. A body
corner at ``(x, y)`` moves by ``z + x*theta + y*phi``; suspension deflection is body corner minus
wheel displacement, tyre deflection is wheel displacement minus road elevation. A body
accelerometer at ``(x, y)`` therefore reads ``z'' + x*theta'' + y*phi''`` (the levers the model
has: ``x`` alone for the pitch model, none for the quarter car); a gyro reads the rates
``theta'``, ``phi'`` wherever it sits on the rigid body (:mod:`roadss.vehicle.accelerometers`).

A tyre may damp (``ct``): its force kt (r - z_w) + ct (r' - z_w') then depends on the road's
rate r'. The state space keeps the road elevation as its only input by the usual change of
state: a wheel-rate state is z_w' - (ct / m_w) r, so that no equation holds r'; every output is
the true quantity. The wheel accelerations would hold r' itself: a car with tyre damping does
not have them as outputs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import control
import numpy as np

from roadss.core.registry import MODEL_NAMES
from roadss.core.validation import check_choice
from roadss.vehicle.accelerometers import BODY_ACC, check_positions
from roadss.vehicle.params import FullCarParams, PitchParams, QuarterCarParams, RollParams

__all__ = [
    "Corner",
    "VehicleModel",
    "quarter_car",
    "pitch_model",
    "roll_model",
    "full_car",
    "build_model",
    "CORNER_GROUPS",
    "FULL_CORNERS",
    "group_matrix",
]


@dataclass(frozen=True)
class Corner:
    """One suspension corner: position, suspension, tyre and wheel.

    Attributes
    ----------
    name : str
        Suffix such as ``"fl"``, ``"front"``, or ``""`` for the quarter car.
    x, y : float
        Position forward and to the left of the centre of gravity [m].
    ks : float
        Suspension stiffness [N/m].
    cs : float
        Suspension damping [N s/m].
    kt : float
        Tyre stiffness [N/m].
    mu : float
        Wheel (unsprung) mass [kg].
    ct : float
        Tyre damping [N s/m] (0: none).
    """

    name: str
    x: float
    y: float
    ks: float
    cs: float
    kt: float
    mu: float
    ct: float = 0.0


def _suffix(name: str) -> str:
    return f"_{name}" if name else ""


@dataclass(frozen=True)
class VehicleModel:
    """A linear vehicle model: rigid body (some of heave, pitch, roll) on suspension corners.

    Attributes
    ----------
    name : str
        Model name (:data:`roadss.core.registry.MODEL_NAMES`).
    body_dofs : tuple of str
        Subset of ``("heave", "pitch", "roll")``, in that order.
    body_inertia : tuple of float
        Mass [kg] or inertia [kg m^2] per body DOF.
    corners : tuple of Corner
        The suspension corners, in input order.
    params : dataclass or None
        The parameter set the model was built from.
    accelerometers : tuple of (str, float, float)
        The declared body accelerometers ``(name, x, y)`` [m from the centre of gravity,
        forward and left] (:mod:`roadss.vehicle.accelerometers`); ``body_acc`` is at the
        centre of gravity unless declared.
    """

    name: str
    body_dofs: tuple
    body_inertia: tuple
    corners: tuple
    params: object = None
    accelerometers: tuple = ()

    # -- names -------------------------------------------------------------------------------
    @property
    def corner_names(self) -> tuple:
        """Corner suffixes in input order (``fl, fr, rl, rr`` for the full car)."""
        return tuple(c.name for c in self.corners)

    @property
    def dof_names(self) -> tuple:
        """Generalised coordinates: body DOFs then ``wheel_<corner>``."""
        return tuple(self.body_dofs) + tuple("wheel" + _suffix(c.name) for c in self.corners)

    @property
    def input_names(self) -> tuple:
        """Road inputs ``road_<corner>`` (``road`` for the quarter car)."""
        return tuple("road" + _suffix(c.name) for c in self.corners)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom."""
        return len(self.body_dofs) + len(self.corners)

    # -- matrices ----------------------------------------------------------------------------
    def _corner_vectors(self):
        """(n_corners, n_dof) rows: suspension deflection of each corner as a function of q."""
        nb = len(self.body_dofs)
        rows = np.zeros((len(self.corners), self.n_dof))
        for i, c in enumerate(self.corners):
            lever = {"heave": 1.0, "pitch": c.x, "roll": c.y}
            rows[i, :nb] = [lever[d] for d in self.body_dofs]
            rows[i, nb + i] = -1.0
        return rows

    def _wheel_selector(self):
        nb = len(self.body_dofs)
        sel = np.zeros((len(self.corners), self.n_dof))
        sel[np.arange(len(self.corners)), nb + np.arange(len(self.corners))] = 1.0
        return sel

    @property
    def mass_matrix(self) -> np.ndarray:
        """M, shape (n_dof, n_dof) [kg, kg m^2]."""
        return np.diag(list(self.body_inertia) + [c.mu for c in self.corners]).astype(float)

    @property
    def stiffness_matrix(self) -> np.ndarray:
        """K, shape (n_dof, n_dof) [N/m, N m/rad]: suspension and tyre springs."""
        D, W = self._corner_vectors(), self._wheel_selector()
        ks = np.array([c.ks for c in self.corners])
        kt = np.array([c.kt for c in self.corners])
        return D.T @ (ks[:, None] * D) + W.T @ (kt[:, None] * W)

    @property
    def damping_matrix(self) -> np.ndarray:
        """C, shape (n_dof, n_dof) [N s/m, N m s/rad]: suspension dampers and tyre damping."""
        D, W = self._corner_vectors(), self._wheel_selector()
        cs = np.array([c.cs for c in self.corners])
        ct = np.array([c.ct for c in self.corners])
        return D.T @ (cs[:, None] * D) + W.T @ (ct[:, None] * W)

    @property
    def tyre_damped(self) -> bool:
        """Whether a tyre damps (``ct > 0`` at some corner)."""
        return any(c.ct > 0 for c in self.corners)

    @property
    def road_rate_matrix(self) -> np.ndarray:
        """B_rate, shape (n_dof, n_corners) [N s/m]: generalised force per m/s of road rate."""
        ct = np.array([c.ct for c in self.corners])
        return self._wheel_selector().T * ct[None, :]

    def _rate_offset(self) -> np.ndarray:
        """E = M^-1 B_rate, shape (n_dof, n_corners): the coordinates' rates are the rate
        states plus E u (module docstring)."""
        return np.linalg.solve(self.mass_matrix, self.road_rate_matrix)

    @property
    def road_input_matrix(self) -> np.ndarray:
        """B_road, shape (n_dof, n_corners) [N/m]: generalised force per metre of road elevation."""
        kt = np.array([c.kt for c in self.corners])
        return self._wheel_selector().T * kt[None, :]

    # -- state space -------------------------------------------------------------------------
    @property
    def state_names(self) -> tuple:
        """States: the coordinates, then their rates (``<dof>_vel``).

        With tyre damping a wheel's rate state is its rate less ct / m_w times the road
        elevation (module docstring).
        """
        return self.dof_names + tuple(f"{d}_vel" for d in self.dof_names)

    def output_matrices(self):
        """Named outputs as ``(names, C, D)`` with x the states and u the road elevations.

        Outputs: ``body_disp``, ``body_vel`` (heave at the centre of gravity), ``body_acc``
        (the body's vertical acceleration where that accelerometer is declared, the centre of
        gravity by default), then ``pitch``, ``pitch_acc`` and/or ``roll``, ``roll_acc`` where
        present, then per corner ``defl_<c>``, ``defl_vel_<c>``, ``tyre_defl_<c>``,
        ``wheel_acc_<c>`` (the last not with tyre damping: it holds the road's rate), then the
        gyros' ``pitch_rate`` and/or ``roll_rate`` [rad/s] where present, then the other declared
        body accelerometers (``body_acc_<k>``) in their declared order.

        Returns
        -------
        names : tuple of str
            Output names.
        C : ndarray, shape (n_outputs, 2 n_dof)
            Output matrix.
        D : ndarray, shape (n_outputs, n_corners)
            Feedthrough matrix.
        """
        return self._outputs()[:3]

    def force_matrices(self):
        """How forces between body corners and wheels enter the state space: ``(B_f, D_f)``.

        A force f_i [N] at corner i acts like the suspension's own force: positive, it pulls
        the body corner down and the wheel up. Then x_dot = A x + B u + B_f f and the outputs of
        :meth:`output_matrices` gain D_f f (the accelerations).

        Returns
        -------
        B_f : ndarray, shape (2 n_dof, n_corners)
            State input matrix of the forces.
        D_f : ndarray, shape (n_outputs, n_corners)
            Feedthrough of the forces to the outputs.
        """
        n = self.n_dof
        acc_f = -np.linalg.inv(self.mass_matrix) @ self._corner_vectors().T
        D_f = self._outputs()[3] @ acc_f
        return np.vstack([np.zeros((n, len(self.corners))), acc_f]), D_f

    def _levers(self, x: float, y: float) -> np.ndarray:
        """Weights on the coordinates' accelerations, shape (n_dof,), of the body's vertical
        acceleration at (x, y): 1 on heave, x on pitch, y on roll (those the model has)."""
        lever = {"heave": 1.0, "pitch": x, "roll": y}
        weights = np.zeros(self.n_dof)
        weights[: len(self.body_dofs)] = [lever[d] for d in self.body_dofs]
        return weights

    def _outputs(self):
        """(names, C, D, W): row i of W, shape (n_outputs, n_dof), weighs the coordinates'
        accelerations that output i is made of (zero for an output that is no acceleration)."""
        n, nc = self.n_dof, len(self.corners)
        M, K, Cd, B = (
            self.mass_matrix,
            self.stiffness_matrix,
            self.damping_matrix,
            self.road_input_matrix,
        )
        Minv, E = np.linalg.inv(M), self._rate_offset()
        acc_x = np.hstack([-Minv @ K, -Minv @ Cd])  # q_ddot = acc_x @ x + acc_u @ u (+ E u')
        acc_u = Minv @ (B - Cd @ E)
        zero_x, zero_u, zero_q = np.zeros(2 * n), np.zeros(nc), np.zeros(n)
        names, rows_c, rows_d, weights = [], [], [], []

        def add(name, c, d=zero_u, w=zero_q):
            names.append(name)
            rows_c.append(c)
            rows_d.append(d)
            weights.append(w)

        def acc(w):  # the acceleration of sum_j w_j q_j
            return w @ acc_x, w @ acc_u, w

        def pos(i):
            e = zero_x.copy()
            e[i] = 1.0
            return e

        def vel(i):
            return pos(n + i)

        unit = np.eye(n)
        placed = {name: self._levers(x, y) for name, x, y in self.accelerometers}
        add("body_disp", pos(0))
        add("body_vel", vel(0), E[0])
        add(BODY_ACC, *acc(placed.pop(BODY_ACC, unit[0])))
        for j, dof in enumerate(self.body_dofs[1:], start=1):
            add(dof, pos(j))
            add(f"{dof}_acc", *acc(unit[j]))
        Dc = self._corner_vectors()
        nb = len(self.body_dofs)
        for i, c in enumerate(self.corners):
            s = _suffix(c.name)
            add(f"defl{s}", np.concatenate([Dc[i], np.zeros(n)]))
            add(f"defl_vel{s}", np.concatenate([np.zeros(n), Dc[i]]), Dc[i] @ E)
            d_tyre = zero_u.copy()
            d_tyre[i] = -1.0
            add(f"tyre_defl{s}", pos(nb + i), d_tyre)
            if not self.tyre_damped:
                add(f"wheel_acc{s}", *acc(unit[nb + i]))
        for j, dof in enumerate(self.body_dofs[1:], start=1):
            add(f"{dof}_rate", vel(j), E[j])
        for name, w in placed.items():
            add(name, *acc(w))
        return tuple(names), np.array(rows_c), np.array(rows_d), np.array(weights)

    def state_matrices(self):
        """``(A, B)`` of x_dot = A x + B u, shapes (2 n_dof, 2 n_dof) and (2 n_dof, n_corners).

        With tyre damping the rate states are offset (module docstring): B then acts on the
        coordinates too.

        Returns
        -------
        A : ndarray, shape (2 n_dof, 2 n_dof)
            State matrix.
        B : ndarray, shape (2 n_dof, n_corners)
            Input matrix.
        """
        n = self.n_dof
        M, K, Cd, Br = (
            self.mass_matrix,
            self.stiffness_matrix,
            self.damping_matrix,
            self.road_input_matrix,
        )
        Minv, E = np.linalg.inv(M), self._rate_offset()
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ Cd]])
        B = np.vstack([E, Minv @ (Br - Cd @ E)])
        return A, B

    def rate_matrices(self):
        """``(R_x, R_u)``: the coordinates' rates q_dot = R_x x + R_u u.

        Returns
        -------
        R_x : ndarray, shape (n_dof, 2 n_dof)
            On the states (the rate states).
        R_u : ndarray, shape (n_dof, n_corners)
            On the road elevations (zero without tyre damping).
        """
        n = self.n_dof
        return np.hstack([np.zeros((n, n)), np.eye(n)]), self._rate_offset()

    def statespace(self) -> control.StateSpace:
        """The model as a ``control.StateSpace`` with named inputs, states and outputs.

        Returns
        -------
        control.StateSpace
            Inputs ``input_names``, states ``state_names``, outputs of :meth:`output_matrices`.
        """
        A, B = self.state_matrices()
        names, C, D = self.output_matrices()
        return control.ss(
            A,
            B,
            C,
            D,
            inputs=list(self.input_names),
            outputs=list(names),
            states=list(self.state_names),
            name=f"{self.name}_vehicle",
        )


def quarter_car(params: QuarterCarParams | None = None) -> VehicleModel:
    """Quarter car (2 DOF: ``heave``, ``wheel``), input ``road``.

    Parameters
    ----------
    params : QuarterCarParams, optional
        Defaults to the paper's Table A2.

    Returns
    -------
    VehicleModel
        The model.
    """
    p = params or QuarterCarParams()
    _check_params(p, QuarterCarParams)
    return VehicleModel(
        "quarter", ("heave",), (p.ms,), (Corner("", 0.0, 0.0, p.ks, p.cs, p.kt, p.mu, p.ct),), p
    )


def pitch_model(params: PitchParams | None = None) -> VehicleModel:
    """Half car pitch-bounce model (4 DOF), inputs ``road_front``, ``road_rear``.

    Parameters
    ----------
    params : PitchParams, optional
        Defaults to the paper's Table A3.

    Returns
    -------
    VehicleModel
        The model.
    """
    p = params or PitchParams()
    _check_params(p, PitchParams)
    corners = (
        Corner("front", p.a1, 0.0, p.ks_front, p.cs_front, p.kt_front, p.mu_front, p.ct_front),
        Corner("rear", -p.a2, 0.0, p.ks_rear, p.cs_rear, p.kt_rear, p.mu_rear, p.ct_rear),
    )
    return VehicleModel("pitch", ("heave", "pitch"), (p.ms, p.iy), corners, p)


def roll_model(params: RollParams | None = None) -> VehicleModel:
    """Half car roll model (4 DOF), inputs ``road_left``, ``road_right``.

    Parameters
    ----------
    params : RollParams, optional
        Defaults to the paper's Table A4.

    Returns
    -------
    VehicleModel
        The model.
    """
    p = params or RollParams()
    _check_params(p, RollParams)
    corners = (
        Corner("left", 0.0, p.b2, p.ks_left, p.cs_left, p.kt_left, p.mu_left, p.ct_left),
        Corner("right", 0.0, -p.b1, p.ks_right, p.cs_right, p.kt_right, p.mu_right, p.ct_right),
    )
    return VehicleModel("roll", ("heave", "roll"), (p.ms, p.ix), corners, p)


def full_car(params: FullCarParams | None = None) -> VehicleModel:
    """Full car (7 DOF), inputs ``road_fl``, ``road_fr``, ``road_rl``, ``road_rr``.

    Parameters
    ----------
    params : FullCarParams, optional
        Defaults to the paper's Table A1.

    Returns
    -------
    VehicleModel
        The model.

    Examples
    --------
    >>> car = full_car()
    >>> car.input_names
    ('road_fl', 'road_fr', 'road_rl', 'road_rr')
    >>> car.statespace().nstates
    14
    """
    p = params or FullCarParams()
    _check_params(p, FullCarParams)
    front = dict(ks=p.ks_front, cs=p.cs_front, kt=p.kt_front, mu=p.mu_front, ct=p.ct_front)
    rear = dict(ks=p.ks_rear, cs=p.cs_rear, kt=p.kt_rear, mu=p.mu_rear, ct=p.ct_rear)
    corners = (
        Corner("fl", p.a1, p.b2, **front),
        Corner("fr", p.a1, -p.b1, **front),
        Corner("rl", -p.a2, p.b2, **rear),
        Corner("rr", -p.a2, -p.b1, **rear),
    )
    return VehicleModel("full", ("heave", "pitch", "roll"), (p.ms, p.iy, p.ix), corners, p)


_BUILDERS = {"quarter": quarter_car, "pitch": pitch_model, "roll": roll_model, "full": full_car}


def build_model(name: str, params=None, accelerometers=None) -> VehicleModel:
    """Build a model by name.

    Parameters
    ----------
    name : {"quarter", "pitch", "roll", "full"}
        Which model.
    params : dataclass, optional
        Its parameter set; the paper's defaults when omitted.
    accelerometers : dict, optional
        ``{name: (x, y)}``: where the body accelerometers sit [m from the centre of gravity,
        forward and left] (:func:`roadss.vehicle.accelerometers.check_positions`); each is an
        output (``body_acc`` at the centre of gravity when it is not among them).

    Returns
    -------
    VehicleModel
        The model.
    """
    model = _BUILDERS[check_choice("model", name, MODEL_NAMES)](params)
    placed = check_positions(accelerometers)
    if not placed:
        return model
    return replace(model, accelerometers=tuple((n, x, y) for n, (x, y) in placed.items()))


def _check_params(p, expected):
    if not isinstance(p, expected):
        raise TypeError(f"params must be a {expected.__name__}, got {type(p).__name__}")


#: Which full-car corners (fl, fr, rl, rr) each reduced model's corner stands for; the paper's
#: Section 5 averages full-car signals over these groups.
CORNER_GROUPS = {
    "quarter": {"": ("fl", "fr", "rl", "rr")},
    "pitch": {"front": ("fl", "fr"), "rear": ("rl", "rr")},
    "roll": {"left": ("fl", "rl"), "right": ("fr", "rr")},
    "full": {"fl": ("fl",), "fr": ("fr",), "rl": ("rl",), "rr": ("rr",)},
}
FULL_CORNERS = ("fl", "fr", "rl", "rr")


def group_matrix(model: str) -> np.ndarray:
    """Averaging matrix G, shape (n_corners of the model, 4): reduced signal = G @ full-car signals.

    Parameters
    ----------
    model : {"quarter", "pitch", "roll", "full"}
        Target model.

    Returns
    -------
    ndarray, shape (n_corners, 4)
        Row i averages the full-car corners (fl, fr, rl, rr) that corner i stands for.
    """
    groups = CORNER_GROUPS[check_choice("model", model, MODEL_NAMES)]
    G = np.zeros((len(groups), 4))
    for i, members in enumerate(groups.values()):
        for c in members:
            G[i, FULL_CORNERS.index(c)] = 1.0 / len(members)
    return G
