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
from scipy.linalg import lapack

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
_dgesv = lapack.dgesv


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
    (:meth:`kinematics`), then one LAPACK solve (:meth:`derivative`). At this
    size an evaluation costs the number of Python-level calls, not arithmetic:
    the per-arm algebra is done on Python floats, the rest in buffers allocated
    once here and in live views of Pinocchio's data. The docking simulator's
    right-hand side does the same algebra compiled (:mod:`ffdock._rhs`), and is
    tested against :meth:`derivative`.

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
        # State layout of this block.
        nv, nb, nf, d, na = self.nv, self.nb, self.nf, self.d, self.n_arms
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
        mu, beta = controller.mu, controller.beta
        self.ny = nv + na * (nf + d)
        yu = self._yu = nv + na * nf  # where the efforts start
        self._y_slices = [
            (slice(nv + k * nf, nv + (k + 1) * nf), slice(yu + k * d, yu + (k + 1) * d))
            for k in range(na)
        ]
        # The system A y = b. The entries that never change are written here, once;
        # the blocks that change are views, filled in place.
        A = self._A = np.zeros((self.ny, self.ny))
        self._b = np.zeros(self.ny)
        for yq, yu_k in self._y_slices:
            A[yq, yq] = np.diag(self.MF)  # M_F q_f_ddot
            A[yq.start : yq.start + d, yu_k] = (beta / mu) * np.eye(d)  # -beta J_f^T u
            A[yu_k, yu_k] = (-1.0 / mu) * np.eye(d)  # u
        self._A_M = A[:nv, :nv]  # M
        self._A_robot_u = A[nb:nv, yu:]  # J_theta^T (times nu = -mu u)
        self._A_effort_v = A[yu:, :nv]  # M_c A_m
        self._b_robot = self._b[:nv]
        # A_m = J diag(scale): alpha weighs the base columns (Eq 1).
        self._scale = np.ones(nv)
        self._scale[:nb] = controller.alpha
        self._Mc_scale = controller.M_c * self._scale
        self._alpha_one = controller.alpha == 1.0
        self._Am_is_J = self._alpha_one and controller.M_c == 1.0
        # Buffers that _update() fills. _JdJ stacks the tip Jacobians J (rows k d .. k d + d
        # are arm k's) over their time variations; the tips _pos, their velocities
        # _vel = J v, _vel_base = J_base v_base (the base's part of _vel) and
        # _Am_v = [A_m v, A_m_dot v] are flat lists of floats.
        self._planar = robot.root == "planar"
        n = self._n_tip = na * d
        self._JdJ = np.zeros((2 * n, nv))
        self._J = self._JdJ[:n]
        self._J_base, self._J_theta_T = self._J[:, :nb], self._J[:, nb:].T
        self._pos: list = []
        self._vel: list = []
        self._vel_base: list = []
        self._Am_v: list = []
        # Per arm: the state offset of q_f and the normal; and the flat indices in A of
        # the entries that _arm_rows() writes, in its order.
        self._arm_constants = [
            (s[0].start, n) for s, n in zip(self.arm_slices, self._normals, strict=True)
        ]
        self._A_flat = A.reshape(-1)
        entries = []
        for yq, yu_k in self._y_slices:
            rq, ru = yq.start, yu_k.start
            if nf == 3:
                entries += [(rq + 2, ru), (rq + 2, ru + 1)]
                entries += [(ru + i, rq + j) for i in range(2) for j in range(3)]
            else:
                entries.append((ru, rq))
        self._A_entries = np.array([r * self.ny + c for r, c in entries])
        c = controller
        self._gains = (c.M_c, c.R_c, c.K_c, c.beta / c.mu, self.KF, self.RF)
        self._arm_rows = self._arm_rows_planar if self.nf == 3 else self._arm_rows_1dof
        # Where each arm's q_f_dot, q_f_ddot and e come from: the state, y and the errors.
        self._dx_arm_sources = [
            (s[1], yq, slice(k * d, (k + 1) * d))
            for k, (s, (yq, _)) in enumerate(zip(self.arm_slices, self._y_slices, strict=True))
        ]
        # Live views into self.data, refreshed by the Pinocchio calls of _update().
        self._M, self._nle = self.data.M, self.data.nle
        self._tip_translation = [self.data.oMf[f].translation[:d] for f in robot.tip_frames]
        self._tip_jacobians = [  # J of every tip, then J_dot of every tip (LOCAL_WORLD_ALIGNED)
            partial(get, self.model, self.data, f, _LWA)
            for get in (pin.getFrameJacobian, pin.getFrameJacobianTimeVariation)
            for f in robot.tip_frames
        ]
        self._base_translation = self.data.oMi[1].translation[:2]
        self._full_M = _fills_full_mass_matrix(self.model)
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
        simulator calls this once, computes its contact forces from the tips,
        then calls :meth:`derivative`.
        """
        self._update(x)
        shape = (self.n_arms, self.d)
        return np.reshape(self._pos, shape), np.reshape(self._vel, shape)

    def _update(self, x: np.ndarray, xs: list | None = None) -> None:
        """:meth:`kinematics` into the buffers (``xs`` is ``x.tolist()`` if the caller has it)."""
        model, data, nv, JdJ = self.model, self.data, self.nv, self._JdJ
        q, v = self._q_from_list(x.tolist() if xs is None else xs), x[nv : 2 * nv]
        # One pass for M, h, the joint Jacobians and their time variation (and more).
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        np.concatenate([tip_jacobian()[: self.d] for tip_jacobian in self._tip_jacobians], out=JdJ)
        products = JdJ.dot(v).tolist()  # [J v, J_dot v]
        self._vel = products[: self._n_tip]
        self._vel_base = self._J_base.dot(v[: self.nb]).tolist()  # the base's part of _vel
        self._Am_v = products if self._alpha_one else JdJ.dot(v * self._scale).tolist()
        self._pos = self._tips_from_views()
        self._x = x

    def _update_tips(self, x: np.ndarray, xs: list) -> None:
        """Only the tips ``_pos`` and ``_vel``: the cheap kinematics that contacts need."""
        model, data, d = self.model, self.data, self.d
        pin.forwardKinematics(model, data, self._q_from_list(xs), x[self.nv : 2 * self.nv])
        pin.updateFramePlacements(model, data)
        self._pos = self._tips_from_views()
        self._vel = [
            c
            for f in self.robot.tip_frames
            for c in pin.getFrameVelocity(model, data, f, _LWA).linear[:d].tolist()
        ]
        self._x = None  # the buffers of _update() are not at x

    def _tips_from_views(self) -> list:
        """The tip positions as a flat list, from the live views of ``data.oMf``."""
        pos = []
        for t in self._tip_translation:
            pos += t.tolist()
        return pos

    def _q_from_list(self, xs: list) -> np.ndarray:
        """Pinocchio's q from the state as a list."""
        if self._planar:
            phi = xs[2]
            return np.array([xs[0], xs[1], math.cos(phi), math.sin(phi), *xs[3 : self.nv]])
        return np.array(xs[: self.nv])

    def _arm_rows_planar(self, xs: list, gammas: list, v_ref: list, a_ref: list):
        """The foundations' and the efforts' rows in the plane (d = 2, nf = 3), on floats.

        Writes the entries of ``_A`` that depend on the state and on gamma (at
        ``_A_entries``, eight per arm) and returns the right-hand sides
        ``b[nv:]`` and the velocity errors ``e`` (flat lists). ``xs`` is the
        state as a list of floats.
        """
        Am_v, vel, vb, pos, nt = self._Am_v, self._vel, self._vel_base, self._pos, self._n_tip
        M_c, R_c, K_c, c_beta, KF, RF = self._gains
        bx, by = self._base_translation.tolist()
        phi = xs[2]
        entries, b_q, b_u, e = [], [], [], []
        for k, (o, (n0, n1)) in enumerate(self._arm_constants):
            i, g1 = 2 * k, 1.0 - gammas[k]
            xf, yf, phi_f, xf_d, yf_d, phi_f_d, z0, z1 = xs[o : o + 8]
            # The lever rho of Eq 12 (tip from the base CoM) and the joint-driven tip
            # velocity w, both turned from the world into the foundation's frame.
            cd, sd = math.cos(phi_f - phi), math.sin(phi_f - phi)
            rx, ry = pos[i] - bx, pos[i + 1] - by
            rho_x, rho_y = cd * rx - sd * ry, sd * rx + cd * ry
            wx, wy = vel[i] - vb[i], vel[i + 1] - vb[i + 1]  # joint-driven tip velocity
            wfx, wfy = cd * wx - sd * wy, sd * wx + cd * wy
            # J_f = [[1, 0, -rho_y], [0, 1, rho_x]] (Eqs 12-13); its drift J_f_dot q_f_dot
            # is -phi_f_dot^2 rho + phi_f_dot (-wfy, wfx).
            n_r = n1 * rho_x - n0 * rho_y  # n . (J_f's rotation column)
            n_vtf = n0 * xf_d + n1 * yf_d + n_r * phi_f_d  # n . J_f q_f_dot
            n_drift = phi_f_d * (n1 * wfx - n0 * wfy - phi_f_d * (n0 * rho_x + n1 * rho_y))
            # Foundation rotation row, effort columns: -beta J_f^T u = (beta / mu) J_f^T nu;
            # effort rows, foundation columns: M_c (1 - g) P J_f = M_c (1 - g) n [n0, n1, n_r].
            m0, m1 = M_c * g1 * n0, M_c * g1 * n1
            entries += (-c_beta * rho_y, c_beta * rho_x)
            entries += (m0 * n0, m0 * n1, m0 * n_r, m1 * n0, m1 * n1, m1 * n_r)
            # e = v_ref - A_m v - (1 - g) P J_f q_f_dot; Am_v[nt:] is A_m_dot v.
            e0 = v_ref[i] - Am_v[i] - g1 * n0 * n_vtf
            e1 = v_ref[i + 1] - Am_v[i + 1] - g1 * n1 * n_vtf
            e += (e0, e1)
            b_u += (
                M_c * (a_ref[i] - Am_v[nt + i] - g1 * n0 * n_drift) + R_c * e0 + K_c * z0,
                M_c * (a_ref[i + 1] - Am_v[nt + i + 1] - g1 * n1 * n_drift) + R_c * e1 + K_c * z1,
            )
            b_q += (-KF * xf - RF * xf_d, -KF * yf - RF * yf_d, -KF * phi_f - RF * phi_f_d)
        self._A_flat[self._A_entries] = entries
        return b_q + b_u, e

    def _arm_rows_1dof(self, xs: list, gammas: list, v_ref: list, a_ref: list):
        """:meth:`_arm_rows_planar` in one DOF (d = nf = 1): ``J_f = 1``, no drift."""
        M_c, R_c, K_c, _, KF, RF = self._gains
        entries, b_q, b_u, e = [], [], [], []
        for k, (o, (n0,)) in enumerate(self._arm_constants):
            xf, xf_d, z0 = xs[o : o + 3]
            g1 = 1.0 - gammas[k]
            entries.append(M_c * g1 * n0 * n0)  # effort row, foundation column
            e0 = v_ref[k] - self._Am_v[k] - g1 * n0 * (n0 * xf_d)
            e.append(e0)
            b_u.append(M_c * (a_ref[k] - self._Am_v[self._n_tip + k]) + R_c * e0 + K_c * z0)
            b_q.append(-KF * xf - RF * xf_d)
        self._A_flat[self._A_entries] = entries
        return b_q + b_u, e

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
        xs = x.tolist()
        if x is not self._x:
            self._update(x, xs)
        n = self.n_arms * self.d
        forces = None
        if tip_forces is not None:
            forces = np.asarray(tip_forces, dtype=float).reshape(n)
        dx, y, e = self._evaluate(
            xs,
            np.asarray(v_ref, dtype=float).reshape(n).tolist(),
            np.asarray(a_ref, dtype=float).reshape(n).tolist(),
            [float(g) for g in gammas],
            forces,
        )
        dx = np.array(dx)
        if not diagnostics:
            return dx
        mu, nb = self.controller.mu, self.nb
        task_force = -y[self._yu :].reshape(self.n_arms, self.d)  # mu u = -nu
        tau = np.zeros(self.nv)
        tau[nb:] = self._J_theta_T @ task_force.reshape(-1)
        errors = np.reshape(e, (self.n_arms, self.d))
        return dx, {"u": task_force / mu, "e": errors, "tau": tau, "task_force": task_force}

    def _evaluate(self, xs: list, v_ref: list, a_ref: list, gammas: list, forces):
        """:meth:`derivative` on the state whose :meth:`_update` ran last.

        ``xs`` is that state as a list; ``v_ref``, ``a_ref`` (flat, n_arms d)
        and ``gammas`` are lists of floats; ``forces`` is a flat list or array
        (n_arms d) or None.
        Returns the derivative of the closed-loop block as a list, the solution
        ``y`` of the linear system and the velocity errors ``e`` (flat list).

        The unknowns ``y = [v_dot, q_f_ddot (each arm), nu = -mu u (each arm)]`` solve

        - robot: ``M v_dot - sum_k J_theta,k^T mu u_k = -h + sum_k J_k^T f_k``;
        - foundations: ``M_F q_f_ddot - beta J_f^T u = -K_F q_f - R_F q_f_dot``;
        - efforts: ``u + M_c (A_m v_dot + (1-g) P J_f q_f_ddot)
          = M_c (a_ref - A_m_dot v - (1-g) P J_f_dot q_f_dot) + R_c e + K_c z``.
        """
        nv, A = self.nv, self._A
        # Robot rows and the efforts' robot columns (views into A and b).
        if self._full_M:
            self._A_M[:] = self._M
        else:
            self._A_M[:] = np.triu(self._M) + np.triu(self._M, 1).T
        self._A_robot_u[:] = self._J_theta_T
        if self._Am_is_J:
            self._A_effort_v[:] = self._J
        else:
            np.multiply(self._J, self._Mc_scale, out=self._A_effort_v)
        if forces is None:
            np.negative(self._nle, out=self._b_robot)
        else:
            np.subtract(np.dot(forces, self._J), self._nle, out=self._b_robot)
        # Per arm, on floats: the foundations' and the efforts' rows.
        self._b[nv:], e = self._arm_rows(xs, gammas, v_ref, a_ref)
        _lu, _piv, y, info = _dgesv(A, self._b)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular closed-loop system (LAPACK dgesv info {info})")
        # The derivative: configuration rate, v_dot, then per arm q_f_dot, q_f_ddot, e.
        ys = y.tolist()
        if self._planar:
            c, s, v0, v1 = math.cos(xs[2]), math.sin(xs[2]), xs[nv], xs[nv + 1]
            dx = [c * v0 - s * v1, s * v0 + c * v1, *xs[nv + 2 : 2 * nv]]
        else:
            dx = xs[nv : 2 * nv]
        dx += ys[:nv]
        for sqd, sq_ddot, se in self._dx_arm_sources:
            dx += xs[sqd]
            dx += ys[sq_ddot]
            dx += e[se]
        return dx, y, e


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
