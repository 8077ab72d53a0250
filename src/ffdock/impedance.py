"""Impedance control with a virtual foundation in the controller domain (Eqs 1-2, 10-15).

The controller of each arm (MODEL.md section 3), in the inertial frame and task
dimension ``d`` (2 in the plane, 1 for the one-DOF model of Fig 1):

- measured tip velocity ``v_m = J_theta theta_dot + alpha J_base v_base``;
- velocity error ``e = v_ref - v_m - (1 - gamma) P v_tf``, with ``v_tf = J_f q_f_dot``
  the tip velocity that the virtual foundation's motion produces with the arm
  locked (Eqs 12-13) and ``P = n n^T`` the projector on the grasp normal ``n``;
- effort ``u = C(s) e = M_c e_dot + R_c e + K_c integral(e)``;
- joint torques ``tau = J_theta^T (mu u)``; the base is unactuated;
- foundation ``M_F q_f_ddot + R_F q_f_dot + K_F q_f = beta J_f^T u``.

The ``M_c e_dot`` term contains accelerations. :class:`ClosedLoop` realises it
exactly by solving the robot's, the foundations' and the efforts' equations
together, one linear system per evaluation; ``gamma`` is held constant inside
that term (its rate is neglected there, MODEL.md section 3).

The adaptive modulation of the foundation gain (Eqs 14-15) is
:class:`AdaptiveGainParams` with the pure functions :func:`gamma` and
:func:`y_rate`, and :func:`switching_function` where the solver must stop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np
import pinocchio as pin

from . import dynamics as dy
from .errors import NONNEGATIVE, POSITIVE, InputError, check_fields

__all__ = [
    "AdaptiveGainParams",
    "ClosedLoop",
    "ControllerParams",
    "FoundationParams",
    "admittance",
    "gamma",
    "linearize",
    "load_one_dof_robot",
    "switching_function",
    "y_rate",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerParams:
    """Impedance controller ``C(s) = (M_c s^2 + R_c s + K_c) / s`` and its gains (Table II).

    Table II lists the controller in rotational units (N m/rad); MODEL.md reads
    them as the task-space values below, the same numbers in N/m, N s/m and kg.
    """

    K_c: float = 1000.0
    """Controller stiffness K_c, N/m (Table II, "Controller stiffness")."""
    R_c: float = 100.0
    """Controller damping R_c, N s/m (Table II, "Controller damping")."""
    M_c: float = 1.0
    """Controller inertia M_c = I_c, kg (Table II, "Controller inertia")."""
    mu: float = 2.0
    """High feed-forward gain mu, dimensionless (Table II, "High feed forward gain")."""
    beta: float = 2.0
    """High gain beta driving the virtual foundation, dimensionless (Table II, "High gain parameter")."""
    alpha: float = 1.0
    """Base-velocity feedback compensation alpha in [0, 1], dimensionless (Eq 1; 1 gives Eq 2)."""

    def __post_init__(self):
        check_fields(
            self,
            {
                "K_c": POSITIVE,
                "R_c": NONNEGATIVE,
                "M_c": NONNEGATIVE,
                "mu": POSITIVE,
                "beta": NONNEGATIVE,
                "alpha": {"low": 0.0, "high": 1.0},
            },
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class FoundationParams:
    """The virtual foundation in the controller domain (Table II), one per arm.

    In the plane it is a body (x_f, y_f, phi_f); the translational and the
    rotational spring and damper use the same numbers (MODEL.md section 3).
    """

    M_f: float = 10.0
    """Foundation mass M_f, kg (Table II, "Virtual foundation mass")."""
    I_f: float = 40.0
    """Foundation inertia I_f, kg m^2 (Table II, "Virtual foundation inertia")."""
    K_f: float = 1000.0
    """Foundation stiffness K_f, N/m and N m/rad (Table II, "Virtual foundation stiffness")."""
    R_f: float = 100.0
    """Foundation damping R_f, N s/m and N m s/rad (Table II, "Virtual foundation damping")."""

    def __post_init__(self):
        check_fields(self, {"M_f": POSITIVE, "I_f": POSITIVE, "K_f": POSITIVE, "R_f": NONNEGATIVE})


@dataclass(frozen=True, slots=True, kw_only=True)
class AdaptiveGainParams:
    """Adaptive modulation of the foundation compensation gain gamma (Eqs 14-15, Table II).

    ``gamma = 1 - swi(F, F_lim) [K_ini + K_GP (F - F_lim) + K_GI Y]`` and
    ``Y_dot = -tau_r Y + swi(F, F_lim) (F - F_lim)``, ``tau_r = K_tau / R_tau``.
    """

    F_lim: float = 40.0
    """Limiting gripper force F_lim, N, a magnitude (Table II; the left arm's -40 N is the same limit pointing left)."""
    K_ini: float = 0.0
    """Constant K_ini, dimensionless (Table II, "Constant")."""
    K_GP: float = 0.1
    """Proportional gain K_GP, 1/N (Table II, "Proportional gain")."""
    K_GI: float = 0.1
    """Integral gain K_GI, 1/(N s) (Table II, "Integral gain")."""
    K_tau: float = 100.0
    """Force error integrator K_tau, N/m (Table II, "For force error integrator")."""
    R_tau: float = 80.0
    """Force error integrator R_tau, N s/m (Table II, "For force error integrator")."""

    def __post_init__(self):
        check_fields(
            self,
            {
                "F_lim": POSITIVE,
                "K_ini": NONNEGATIVE,
                "K_GP": NONNEGATIVE,
                "K_GI": NONNEGATIVE,
                "K_tau": NONNEGATIVE,
                "R_tau": POSITIVE,
            },
        )

    @property
    def tau_r(self) -> float:
        """Gain relaxation rate tau_r = K_tau / R_tau, 1/s (Eq 15)."""
        return self.K_tau / self.R_tau


def switching_function(params: AdaptiveGainParams, force: float) -> float:
    """``F - F_lim`` (N): force control is on (swi = 1) where it is >= 0 (Eq 14)."""
    return force - params.F_lim


def gamma(params: AdaptiveGainParams, force: float, y: float, swi: int) -> float:
    """Foundation compensation gain of Eq 14 for a given switch state ``swi`` (0 or 1)."""
    if not swi:
        return 1.0
    return 1.0 - (params.K_ini + params.K_GP * (force - params.F_lim) + params.K_GI * y)


def y_rate(params: AdaptiveGainParams, force: float, y: float, swi: int) -> float:
    """``dY/dt`` of Eq 15 (N): ``-tau_r Y + (F - F_lim)`` while on, 0 while off (Y is held at 0)."""
    if not swi:
        return 0.0
    return -params.tau_r * y + (force - params.F_lim)


# --------------------------------------------------------------------------- closed loop


def _fills_full_mass_matrix(model: pin.Model) -> bool:
    """Whether ``pin.computeAllTerms`` leaves the whole symmetric mass matrix in ``data.M``.

    Pinocchio's C++ algorithms write the upper triangle of M only, but the
    Python bindings of ``crba`` and ``computeAllTerms`` (``crba_proxy`` and
    ``computeAllTerms_proxy`` in ``bindings/python/algorithm/``, Pinocchio 2.x
    to 3.x) zero ``data.M``, run them and mirror the upper triangle into the
    lower one. This checks that promise on the installed Pinocchio: ``data.M``
    is filled with NaN first, so a triangle left unwritten shows up.
    """
    data = model.createData()
    data.M[:] = np.nan
    pin.computeAllTerms(model, data, pin.neutral(model), np.zeros(model.nv))
    return bool(np.all(np.isfinite(data.M)) and np.array_equal(data.M, data.M.T))


class ClosedLoop:
    """Robot + one impedance controller with virtual foundation per arm, as an ODE.

    The state it integrates (its own block, documented here; simulators append
    their own states after it, see :mod:`ffdock.simulate`):

    ========================  ============  ==========================================
    slice                     size          meaning
    ========================  ============  ==========================================
    ``qm``                    nv            base pose (x, y, phi) world, joint angles
    ``v``                     nv            Pinocchio velocity (base part in base frame)
    per arm ``k``: ``q_f``    nf            foundation pose (x_f, y_f, phi_f), rest 0
    per arm ``k``: ``q_f_d``  nf            foundation velocity
    per arm ``k``: ``z``      d             integral of the velocity error e (m)
    ========================  ============  ==========================================

    with ``d = robot.task_dim`` and ``nf = 3`` in the plane (x, y, rotation),
    ``nf = 1`` in one DOF. The controller reads the robot's state only; it never
    reads anything about a grasped object.

    One evaluation is one Pinocchio pass (``computeAllTerms``: M, h, the joint
    Jacobians and their time variation), the tips' frames and Jacobians
    (:meth:`kinematics`), then one linear system for the accelerations, the
    foundations' accelerations and the efforts together (:meth:`derivative`),
    written here block by block as the equations read. This is the definition;
    the docking simulator's right-hand side does the same algebra compiled
    (:mod:`ffdock._rhs`) and is tested against it.

    Parameters
    ----------
    robot : Robot
    controller : ControllerParams
    foundation : FoundationParams
    normals : sequence of array_like, optional
        Grasp normal ``n`` of each arm in the world frame (unit, (d,)); ``P = n n^T``
        selects the direction along which the foundation makes the arm compliant.
        Default: the world x-axis (the line joining the tips of the paper's grasp).
    """

    def __init__(
        self,
        robot: dy.Robot,
        controller: ControllerParams,
        foundation: FoundationParams,
        *,
        normals: Sequence[Sequence[float]] | None = None,
    ):
        self.robot, self.controller, self.foundation = robot, controller, foundation
        self.model, self.data = robot.model, robot.data()
        self.n_arms, self.d, self.nv, self.nb = len(robot.tips), robot.task_dim, robot.nv, robot.nb
        self.nf = 3 if self.d == 2 else 1
        if normals is None:
            normals = [np.eye(self.d)[0]] * self.n_arms
        if len(normals) != self.n_arms:
            raise InputError(
                "normals", f"got {len(normals)}", f"expected one per arm ({self.n_arms})"
            )
        self.P = []
        self._normals = []
        for k, n in enumerate(normals):
            n = np.asarray(n, dtype=float).reshape(-1)
            if n.shape != (self.d,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
                raise InputError(
                    f"normals[{k}]", f"got {n}", f"expected a non-zero {self.d}-vector"
                )
            n = n / np.linalg.norm(n)
            self.P.append(np.outer(n, n))
            self._normals.append(tuple(n.tolist()))
        fp = foundation
        self.MF = np.array([fp.M_f, fp.M_f, fp.I_f] if self.nf == 3 else [fp.M_f])
        self.KF, self.RF = fp.K_f, fp.R_f
        # State layout of this block: qm, v, then per arm (q_f, q_f_dot, z).
        nv, nf, d, na = self.nv, self.nf, self.d, self.n_arms
        self.size = 2 * nv + na * (2 * nf + d)
        self.arm_slices = []
        off = 2 * nv
        for _ in range(na):
            self.arm_slices.append(
                (
                    slice(off, off + nf),
                    slice(off + nf, off + 2 * nf),
                    slice(off + 2 * nf, off + 2 * nf + d),
                )
            )
            off += 2 * nf + d
        # Unknowns y = [v_dot (nv), q_f_ddot of every arm (nf each), nu of every arm (d each)]
        # with nu = -mu u, the task force's opposite, so that the robot's rows take J_theta^T
        # as it is; the equations are in the same order: robot, foundations, efforts.
        self.ny = nv + na * (nf + d)
        self._yu = nv + na * nf  # where the efforts start
        self._y_slices = [
            (slice(nv + k * nf, nv + (k + 1) * nf), slice(self._yu + k * d, self._yu + (k + 1) * d))
            for k in range(na)
        ]
        # A_m = J diag(scale): alpha weighs the base columns of the measured velocity (Eq 1).
        self._scale = np.ones(nv)
        self._scale[: self.nb] = controller.alpha
        self._planar = robot.root == "planar"
        self._tip_jacobians = [  # J of every tip, then J_dot of every tip (LOCAL_WORLD_ALIGNED)
            partial(get, self.model, self.data, f, _LWA)
            for get in (pin.getFrameJacobian, pin.getFrameJacobianTimeVariation)
            for f in robot.tip_frames
        ]
        self._full_M = _fills_full_mass_matrix(self.model)
        # What _update() leaves: J and J_dot of the tips (n_arms d, nv), the tips _pos and their
        # velocities _vel (flat lists, as the simulator's contacts read them), and the system
        # A y = b that _evaluate() solved last.
        self._J = self._J_dot = np.zeros((na * d, nv))
        self._pos: list = []
        self._vel: list = []
        self._A = np.zeros((self.ny, self.ny))
        self._x = None

    # ------------------------------------------------------------------ helpers
    def initial_state(self, q: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
        """Closed-loop state at configuration ``q`` (nq,), velocity ``v`` (default rest), all else 0."""
        x = np.zeros(self.size)
        x[: self.nv] = dy.minimal_coordinates(self.robot, q)
        if v is not None:
            x[self.nv : 2 * self.nv] = v
        return x

    def configuration(self, x: np.ndarray) -> np.ndarray:
        """Pinocchio ``q`` from a closed-loop state."""
        return dy.configuration(self.robot, x[: self.nv])

    def kinematics(self, x: np.ndarray):
        """Run Pinocchio at the state ``x`` (closed-loop block first); return tip positions and velocities, (n_arms, d) each.

        Leaves in ``self.data`` what :meth:`derivative` needs (mass matrix,
        nonlinear effects, tip Jacobians and their time variation), so a
        caller computes its contact forces from the tips, then calls
        :meth:`derivative`.
        """
        self._update(x)
        shape = (self.n_arms, self.d)
        return np.reshape(self._pos, shape), np.reshape(self._vel, shape)

    def _update(self, x: np.ndarray) -> None:
        """:meth:`kinematics` into ``_J``, ``_J_dot``, ``_pos`` and ``_vel``."""
        model, data, nv, d = self.model, self.data, self.nv, self.d
        v = x[nv : 2 * nv]
        # One pass for M, h, the joint Jacobians and their time variation (and more).
        pin.computeAllTerms(model, data, self.configuration(x), v)
        pin.updateFramePlacements(model, data)
        jacobians = [tip_jacobian()[:d] for tip_jacobian in self._tip_jacobians]
        n = self.n_arms
        self._J, self._J_dot = np.vstack(jacobians[:n]), np.vstack(jacobians[n:])
        self._pos = self._tips_from_data()
        self._vel = (self._J @ v).tolist()
        self._x = x

    def _update_tips(self, x: np.ndarray) -> None:
        """Only the tips ``_pos`` and ``_vel``: the cheap kinematics that contacts need."""
        model, data, d = self.model, self.data, self.d
        pin.forwardKinematics(model, data, self.configuration(x), x[self.nv : 2 * self.nv])
        pin.updateFramePlacements(model, data)
        self._pos = self._tips_from_data()
        self._vel = [
            c
            for f in self.robot.tip_frames
            for c in pin.getFrameVelocity(model, data, f, _LWA).linear[:d].tolist()
        ]
        self._x = None  # _J and _J_dot are not at x

    def _tips_from_data(self) -> list:
        """The tip positions as a flat list, from ``data.oMf``."""
        oMf, d = self.data.oMf, self.d
        return [c for f in self.robot.tip_frames for c in oMf[f].translation[:d].tolist()]

    def _mass_matrix(self) -> np.ndarray:
        """M from ``data``, whole (Pinocchio's algorithms write its upper triangle only)."""
        M = self.data.M
        return M.copy() if self._full_M else np.triu(M) + np.triu(M, 1).T

    def _foundation_jacobian(self, k: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arm ``k``'s foundation Jacobian ``J_f`` (d, nf) and its drift ``J_f_dot q_f_dot`` (d,).

        ``v_tf = J_f q_f_dot`` is the tip velocity the foundation's motion makes
        with the arm locked (Eqs 12-13). In the plane ``J_f = [[1, 0, -rho_y],
        [0, 1, rho_x]]`` with the lever ``rho`` from the base's centre of mass
        to the tip, in the foundation's frame (turned by ``phi_f - phi``); the
        lever turns with ``phi_f`` and with the joints' share ``w`` of the tip's
        velocity, so ``J_f_dot q_f_dot = -phi_f_dot^2 rho + phi_f_dot (-w_y, w_x)``.
        In one DOF ``J_f = 1`` and there is no drift.
        """
        if self.nf == 1:
            return np.ones((1, 1)), np.zeros(1)
        s_qf, s_qfd, _ = self.arm_slices[k]
        rows = slice(self.d * k, self.d * (k + 1))
        phi_f, phi_f_dot = x[s_qf][2], x[s_qfd][2]
        turn = _rotation(phi_f - x[2])
        base = self.data.oMi[1].translation[:2]
        rho = turn @ (np.asarray(self._pos[rows]) - base)
        v = x[self.nv : 2 * self.nv]
        w = turn @ (
            self._J[rows, self.nb :] @ v[self.nb :]
        )  # the joints' share of the tip velocity
        J_f = np.array([[1.0, 0.0, -rho[1]], [0.0, 1.0, rho[0]]])
        drift = -(phi_f_dot**2) * rho + phi_f_dot * np.array([-w[1], w[0]])
        return J_f, drift

    # ------------------------------------------------------------------ the ODE
    def derivative(
        self,
        x: np.ndarray,
        v_ref: np.ndarray,
        a_ref: np.ndarray,
        gammas: Sequence[float],
        tip_forces: np.ndarray | None = None,
        *,
        diagnostics: bool = False,
    ):
        """Time derivative of the closed-loop state; call :meth:`kinematics` at ``x`` first.

        Parameters
        ----------
        x : numpy.ndarray
            State whose first ``self.size`` entries are the closed-loop block
            (a simulator passes its whole state vector).
        v_ref, a_ref : numpy.ndarray
            Reference tip velocity (m/s) and its time derivative (m/s^2), (n_arms, d), world frame.
        gammas : sequence of float
            Foundation compensation gain gamma of each arm (1: rigid tracking).
        tip_forces : numpy.ndarray, optional
            External forces acting on the tips, (n_arms, d) in N, world frame.
        diagnostics : bool
            Also return a dict with ``u`` (n_arms, d), ``e`` (n_arms, d), ``tau``
            (nv,) generalised actuator force and ``task_force`` ``mu u`` (n_arms, d).

        Returns
        -------
        numpy.ndarray or (numpy.ndarray, dict)
            Derivative of the closed-loop block, (``self.size``,).
        """
        if x is not self._x:
            self._update(x)
        shape = (self.n_arms, self.d)
        forces = np.zeros(shape) if tip_forces is None else np.asarray(tip_forces, dtype=float)
        dx, y, e = self._evaluate(
            x,
            np.asarray(v_ref, dtype=float).reshape(shape),
            np.asarray(a_ref, dtype=float).reshape(shape),
            [float(g) for g in gammas],
            forces.reshape(shape),
        )
        if not diagnostics:
            return dx
        task_force = -y[self._yu :].reshape(shape)  # mu u = -nu
        tau = np.zeros(self.nv)
        tau[self.nb :] = self._J[:, self.nb :].T @ task_force.reshape(-1)
        return dx, {
            "u": task_force / self.controller.mu,
            "e": e,
            "tau": tau,
            "task_force": task_force,
        }

    def _evaluate(self, x, v_ref, a_ref, gammas, forces):
        """:meth:`derivative` on the state whose :meth:`_update` ran last (arrays (n_arms, d)).

        Returns the derivative of the closed-loop block, the solution ``y`` of
        the linear system and the velocity errors ``e`` (n_arms, d).

        The unknowns ``y = [v_dot, q_f_ddot (each arm), nu = -mu u (each arm)]`` solve

        - robot: ``M v_dot - sum_k J_theta,k^T mu u_k = -h + sum_k J_k^T f_k``;
        - foundations: ``M_F q_f_ddot - beta J_f^T u = -K_F q_f - R_F q_f_dot``;
        - efforts: ``u + M_c (A_m v_dot + (1-g) P J_f q_f_ddot)
          = M_c (a_ref - A_m_dot v - (1-g) P J_f_dot q_f_dot) + R_c e + K_c z``,

        with ``e = v_ref - A_m v - (1-g) P J_f q_f_dot`` and ``A_m = J diag(scale)``.
        """
        c, nv, nb, d = self.controller, self.nv, self.nb, self.d
        v = x[nv : 2 * nv]
        J = self._J
        A_m, A_m_dot = J * self._scale, self._J_dot * self._scale
        A = np.zeros((self.ny, self.ny))
        b = np.zeros(self.ny)
        # Robot rows: only the joints are actuated, by J_theta^T mu u = -J_theta^T nu.
        A[:nv, :nv] = self._mass_matrix()
        A[nb:nv, self._yu :] = J[:, nb:].T
        b[:nv] = J.T @ forces.reshape(-1) - self.data.nle
        e = np.empty((self.n_arms, d))
        for k, ((s_qf, s_qfd, s_z), (yq, yu)) in enumerate(
            zip(self.arm_slices, self._y_slices, strict=True)
        ):
            rows = slice(d * k, d * (k + 1))
            J_f, drift = self._foundation_jacobian(k, x)
            q_f, q_f_dot, z = x[s_qf], x[s_qfd], x[s_z]
            gP = (1.0 - gammas[k]) * self.P[k]
            e[k] = v_ref[k] - A_m[rows] @ v - gP @ (J_f @ q_f_dot)
            # Foundation rows: M_F q_f_ddot + (beta / mu) J_f^T nu = -K_F q_f - R_F q_f_dot.
            A[yq, yq] = np.diag(self.MF)
            A[yq, yu] = (c.beta / c.mu) * J_f.T
            b[yq] = -self.KF * q_f - self.RF * q_f_dot
            # Effort rows: M_c A_m v_dot + M_c (1-g) P J_f q_f_ddot - nu / mu = ...
            A[yu, :nv] = c.M_c * A_m[rows]
            A[yu, yq] = c.M_c * gP @ J_f
            A[yu, yu] = (-1.0 / c.mu) * np.eye(d)
            b[yu] = c.M_c * (a_ref[k] - A_m_dot[rows] @ v - gP @ drift) + c.R_c * e[k] + c.K_c * z
        self._A = A
        try:
            y = np.linalg.solve(A, b)
        except np.linalg.LinAlgError as exc:
            raise np.linalg.LinAlgError(f"singular closed-loop system ({exc})") from None
        # The derivative: configuration rate, v_dot, then per arm q_f_dot, q_f_ddot, e.
        if self._planar:
            c_phi, s_phi = math.cos(x[2]), math.sin(x[2])
            rate = [[c_phi * v[0] - s_phi * v[1], s_phi * v[0] + c_phi * v[1]], v[2:]]
        else:
            rate = [v]
        parts = [*rate, y[:nv]]
        for k, ((_, s_qfd, _), (yq, _)) in enumerate(
            zip(self.arm_slices, self._y_slices, strict=True)
        ):
            parts += [x[s_qfd], y[yq], e[k]]
        return np.concatenate(parts), y, e


def _rotation(angle: float) -> np.ndarray:
    """The planar rotation matrix (2, 2) by ``angle`` rad."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def load_one_dof_robot() -> dy.Robot:
    """The one-DOF space robot of Fig 1 (``urdf/one_dof_space_robot.urdf``)."""
    return dy.load_robot(
        dy.data_path("urdf", "one_dof_space_robot.urdf"), tips=("tip",), root="prismatic"
    )


# --------------------------------------------------------------------------- linearisation


def linearize(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0: np.ndarray,
    u0: np.ndarray,
    *,
    step: float = 1e-4,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians ``(df/dx, df/du)`` of ``f(x, u)`` at ``(x0, u0)`` by central differences.

    Exact up to round-off for a right-hand side that is linear in ``(x, u)``
    (the one-DOF closed loop is), second-order accurate otherwise.
    """
    x0, u0 = np.asarray(x0, float), np.asarray(u0, float)
    fx = np.empty((len(f(x0, u0)), len(x0)))
    fu = np.empty((fx.shape[0], len(u0)))
    for k in range(len(x0)):
        dxk = np.zeros_like(x0)
        dxk[k] = step
        fx[:, k] = (f(x0 + dxk, u0) - f(x0 - dxk, u0)) / (2 * step)
    for k in range(len(u0)):
        duk = np.zeros_like(u0)
        duk[k] = step
        fu[:, k] = (f(x0, u0 + duk) - f(x0, u0 - duk)) / (2 * step)
    return fx, fu


def admittance(
    loop: ClosedLoop,
    omega: np.ndarray,
    *,
    gamma: float = 1.0,
    arm: int = 0,
    x0: np.ndarray | None = None,
) -> np.ndarray:
    """Frequency response of the closed loop from tip force to tip velocity.

    Linearises the loop's own right-hand side (:meth:`ClosedLoop.derivative`)
    about rest at ``x0`` with ``gamma`` held, then evaluates
    ``Y(j omega) = C (j omega I - A)^-1 B``. For the one-DOF model this is the
    paper's ``Y_rob = f / e_2`` of Eq 1.

    Parameters
    ----------
    loop : ClosedLoop
    omega : numpy.ndarray
        Angular frequencies, rad/s, (n,).
    gamma : float
        Foundation compensation gain, held for every arm.
    arm : int
        Which arm's tip receives the force and is measured.
    x0 : numpy.ndarray, optional
        Rest state to linearise about; default: the robot's neutral configuration.

    Returns
    -------
    numpy.ndarray
        Complex admittance, (n, d, d) in (m/s)/N; ``[:, 0, 0]`` for one DOF.
    """
    d, n_arms = loop.d, loop.n_arms
    if x0 is None:
        x0 = loop.initial_state(pin.neutral(loop.model))
    zeros = np.zeros((n_arms, d))
    gammas = [gamma] * n_arms

    def f(x, force):
        forces = zeros.copy()
        forces[arm] = force
        loop.kinematics(x)
        return loop.derivative(x, zeros, zeros, gammas, forces)

    def tip_velocity(x):
        return loop.kinematics(x)[1][arm]

    A, B = linearize(f, x0, np.zeros(d))
    C, _ = linearize(lambda x, _u: tip_velocity(x), x0, np.zeros(1))
    eye = np.eye(len(x0))
    omega = np.asarray(omega, dtype=float)
    return np.array([C @ np.linalg.solve(1j * w * eye - A, B) for w in omega])
