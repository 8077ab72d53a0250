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

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin

from . import dynamics as dy
from .errors import InputError, check_number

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


def _check_fields(obj, rules: dict[str, dict]) -> None:
    """Validate each dataclass field of ``obj`` with :func:`check_number` and its rule."""
    prefix = type(obj).__name__
    for f in fields(obj):
        check_number(f"{prefix}.{f.name}", getattr(obj, f.name), **rules.get(f.name, {}))


_POSITIVE = {"low": 0.0, "low_open": True}
_NONNEGATIVE = {"low": 0.0}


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
        _check_fields(
            self,
            {
                "K_c": _POSITIVE,
                "R_c": _NONNEGATIVE,
                "M_c": _NONNEGATIVE,
                "mu": _POSITIVE,
                "beta": _NONNEGATIVE,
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
        _check_fields(
            self, {"M_f": _POSITIVE, "I_f": _POSITIVE, "K_f": _POSITIVE, "R_f": _NONNEGATIVE}
        )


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
        _check_fields(
            self,
            {
                "F_lim": _POSITIVE,
                "K_ini": _NONNEGATIVE,
                "K_GP": _NONNEGATIVE,
                "K_GI": _NONNEGATIVE,
                "K_tau": _NONNEGATIVE,
                "R_tau": _POSITIVE,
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
        for k, n in enumerate(normals):
            n = np.asarray(n, dtype=float).reshape(-1)
            if n.shape != (self.d,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
                raise InputError(
                    f"normals[{k}]", f"got {n}", f"expected a non-zero {self.d}-vector"
                )
            n = n / np.linalg.norm(n)
            self.P.append(np.outer(n, n))
        fp = foundation
        self.MF = np.array([fp.M_f, fp.M_f, fp.I_f] if self.nf == 3 else [fp.M_f])
        self.KF, self.RF = fp.K_f, fp.R_f
        # State layout of this block.
        nv, nf, d = self.nv, self.nf, self.d
        self.size = 2 * nv + self.n_arms * (2 * nf + d)
        self.arm_slices = []
        off = 2 * nv
        for _ in range(self.n_arms):
            self.arm_slices.append(
                (
                    slice(off, off + nf),
                    slice(off + nf, off + 2 * nf),
                    slice(off + 2 * nf, off + 2 * nf + d),
                )
            )
            off += 2 * nf + d
        # Unknowns y = [v_dot (nv), per arm: q_f_ddot (nf), u (d)].
        self.ny = nv + self.n_arms * (nf + d)
        self._A = np.zeros((self.ny, self.ny))
        self._b = np.zeros(self.ny)
        self._y_slices = []
        off = nv
        for _ in range(self.n_arms):
            self._y_slices.append((slice(off, off + nf), slice(off + nf, off + nf + d)))
            off += nf + d
        self._q = np.zeros(robot.nq)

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
        model, data, robot, nv, d = self.model, self.data, self.robot, self.nv, self.d
        qm, v = x[:nv], x[nv : 2 * nv]
        q = self._q
        if robot.root == "planar":
            q[0:2] = qm[0:2]
            q[2], q[3] = np.cos(qm[2]), np.sin(qm[2])
            q[4:] = qm[3:]
        else:
            q[:] = qm
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.updateFramePlacements(model, data)
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)
        self._J = [pin.getFrameJacobian(model, data, f, _LWA)[:d] for f in robot.tip_frames]
        self._dJ = [
            pin.getFrameJacobianTimeVariation(model, data, f, _LWA)[:d] for f in robot.tip_frames
        ]
        pos = np.array([data.oMf[f].translation[:d] for f in robot.tip_frames])
        vel = np.array([J @ v for J in self._J])
        self._x, self._pos = x, pos
        return pos, vel

    def _foundation_map(self, k: int, x: np.ndarray):
        """J_f (d, nf) of Eqs 12-13 for arm ``k`` and its drift ``J_f_dot q_f_dot`` (d,)."""
        if self.nf == 1:
            return np.ones((1, 1)), np.zeros(1)
        nv, nb = self.nv, self.nb
        sq, sqd, _ = self.arm_slices[k]
        phi_f, phi_f_dot = x[sq][2], x[sqd][2]
        phi = x[2]
        base = self.data.oMi[1].translation[:2]
        c, s = np.cos(phi), np.sin(phi)
        rel = self._pos[k] - base  # tip relative to base CoM, world frame
        p_v = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])  # in base frame
        cf, sf = np.cos(phi_f), np.sin(phi_f)
        rho = np.array([cf * p_v[0] - sf * p_v[1], sf * p_v[0] + cf * p_v[1]])  # lever of Eq 12
        Jf = np.array([[1.0, 0.0, -rho[1]], [0.0, 1.0, rho[0]]])
        # Joint-driven tip velocity (world), turned from the base frame into the foundation's.
        w = self._J[k][:, nb:] @ x[nv + nb : 2 * nv]
        cd, sd = np.cos(phi_f - phi), np.sin(phi_f - phi)
        w_f = np.array([cd * w[0] - sd * w[1], sd * w[0] + cd * w[1]])
        drift = -(phi_f_dot**2) * rho + phi_f_dot * np.array([-w_f[1], w_f[0]])
        return Jf, drift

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
            self.kinematics(x)
        ctrl, data = self.controller, self.data
        nv, nb, d = self.nv, self.nb, self.d
        v = x[nv : 2 * nv]
        A, b = self._A, self._b
        A[:] = 0.0
        M = data.M
        A[:nv, :nv] = np.triu(M) + np.triu(M, 1).T
        b[:nv] = -data.nle
        dx = np.empty(self.size)
        dx[:nv] = dy.configuration_rate(self.robot, x[:nv], v)
        errors = []
        for k in range(self.n_arms):
            J, dJ, P, g = self._J[k], self._dJ[k], self.P[k], float(gammas[k])
            sq, sqd, sz = self.arm_slices[k]
            yq, yu = self._y_slices[k]
            Jf, drift_f = self._foundation_map(k, x)
            Am = J.copy()
            Am[:, :nb] *= ctrl.alpha
            drift_m = dJ[:, nb:] @ v[nb:] + ctrl.alpha * (dJ[:, :nb] @ v[:nb])
            qf, qfd, z = x[sq], x[sqd], x[sz]
            e = v_ref[k] - Am @ v - (1.0 - g) * (P @ (Jf @ qfd))
            errors.append(e)
            # Robot rows: M v_dot - J_theta^T mu u = -h + J^T f_ext.
            A[nb:nv, yu] = -ctrl.mu * J[:, nb:].T
            if tip_forces is not None:
                b[:nv] += J.T @ tip_forces[k]
            # Foundation rows: M_F q_f_ddot - beta J_f^T u = -K_F q_f - R_F q_f_dot.
            A[yq, yq] = np.diag(self.MF)
            A[yq, yu] = -ctrl.beta * Jf.T
            b[yq] = -self.KF * qf - self.RF * qfd
            # Effort rows: u + M_c (A_m v_dot + (1-g) P J_f q_f_ddot) = M_c(a_ref - drifts) + R_c e + K_c z.
            A[yu, :nv] = ctrl.M_c * Am
            A[yu, yq] = ctrl.M_c * (1.0 - g) * (P @ Jf)
            A[yu, yu] = np.eye(d)
            b[yu] = (
                ctrl.M_c * (a_ref[k] - drift_m - (1.0 - g) * (P @ drift_f))
                + ctrl.R_c * e
                + ctrl.K_c * z
            )
            dx[sq] = qfd
            dx[sz] = e
        y = np.linalg.solve(A, b)
        dx[nv : 2 * nv] = y[:nv]
        for k in range(self.n_arms):
            dx[self.arm_slices[k][1]] = y[self._y_slices[k][0]]
        if not diagnostics:
            return dx
        u = np.array([y[self._y_slices[k][1]] for k in range(self.n_arms)])
        tau = np.zeros(nv)
        for k in range(self.n_arms):
            tau[nb:] += self._J[k][:, nb:].T @ (ctrl.mu * u[k])
        return dx, {"u": u, "e": np.array(errors), "tau": tau, "task_force": ctrl.mu * u}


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
