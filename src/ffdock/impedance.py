"""Impedance control with a virtual foundation in the controller domain (Eqs 1-2, 10-15).

The controller of each arm (readings, section 3), in the inertial frame and task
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
that term (its rate is neglected there, readings, section 3).

What sets ``gamma`` is a *force-limit law*, chosen by name in a scenario
(``[force_limit] law = ...``): :mod:`ffdock.force_limit`, whose names this module also
gives for the code that imports them from here.

The laws and the closed loop are compiled (:mod:`ffdock._impedance`): the
functions and :class:`ClosedLoop` here run that same code, which is also what
the docking simulator runs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from . import dynamics as dy
from . import force_limit as _force_limit
from ._ext import load
from .books import Book
from .errors import NONNEGATIVE, POSITIVE, InputError, check_fields
from .force_limit import (  # noqa: F401  (the force-limit laws, importable from here as before)
    CAPABILITIES,
    FORCE_LIMIT_LAWS,
    AdaptiveGainParams,
    ForceLimitParams,
    ForceTrackingParams,
    SensorParams,
    sensed_force,
    switching_function,
    y_rate,
)
from .robot_pass import RobotPass

_impedance = load("_impedance")
_arm = load("_arm")
gamma = _force_limit.gamma  # Eq 14, also from here (not linearize's argument of that name)

#: A virtual foundation's coordinates by task dimension: in one DOF its x, in the plane its
#: pose ``(x, y, phi)``, in space its position and rotation vector (its rate the angular
#: velocity, world: :mod:`ffdock._impedance`).
FOUNDATION_AXES = {
    1: ("x",),
    2: ("x", "y", "phi"),
    3: ("x", "y", "z", "theta_x", "theta_y", "theta_z"),
}

#: Each arm's energy books, integrated in its controller's state (J), in the order its kernel
#: writes their rates: the work of its actuators on the robot (physical domain); the work in
#: through the reference port, out through the measurement port, into the foundation by
#: its drive, out of the error's junction by the foundation's feedback, injected by the
#: force-limit law; dissipated by R_c and by R_F.
ARM_BOOKS = (
    "W_actuator",
    "W_reference",
    "W_measurement",
    "W_drive",
    "W_feedback",
    "W_law",
    "D_controller",
    "D_foundation",
)
#: Each arm's stored energies in the controller domain (J), as its kernel writes them:
#: ``M_c |e|^2 / 2 + K_c |z|^2 / 2``, and the foundation's kinetic and potential energy.
ARM_STORED = ("V_controller", "T_foundation", "V_foundation")

__all__ = [
    "ARM_BOOKS",
    "ARM_STORED",
    "ClosedLoop",
    "ControlParams",
    "ControllerParams",
    "FOUNDATION_AXES",
    "FoundationParams",
    "admittance",
    "linearize",
    "load_one_dof_robot",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class ControlParams:
    """What every controller law declares (``[controller] law = ...``,
    :data:`ffdock.controllers.CONTROLLER_LAWS`): its name, whether it has the virtual
    foundation of ``[foundation]``, what it offers a force-limit law (:attr:`PROVIDES`),
    its per-arm states and stored energies, its energy books (:class:`ffdock.books.Book`)
    and its compiled loop (:meth:`loop`)."""

    law: ClassVar[str] = ""
    """The law's name in a scenario (``[controller] law = ...``); set by each law."""
    FOUNDATION: ClassVar[bool] = False
    """Whether it has the virtual foundation of ``[foundation]`` (else that table is ignored)."""
    PROVIDES: ClassVar[frozenset[str]] = frozenset()
    """What it offers a force-limit law (:data:`ffdock.force_limit.CAPABILITIES`): it pairs with every law
    whose :attr:`ffdock.force_limit.ForceLimitParams.NEEDS` it holds."""
    STORED: ClassVar[tuple[str, ...]] = ()
    """Its outputs per arm: the stored energies it writes (J)."""
    BOOKS: ClassVar[tuple[Book, ...]] = ()
    JUMPS: ClassVar[dict[str, tuple[tuple[str, str, float], ...]]] = {}

    def arm_states(self, d: int) -> tuple[str, ...]:
        """The names of one arm's states in a task of dimension ``d``."""
        raise NotImplementedError(f"{type(self).__name__}: a controller law names its states")

    def loop(
        self,
        robot: dy.Robot,
        foundation: FoundationParams,
        *,
        normals: Sequence[Sequence[float]],
        offsets: Sequence[int],
        size: int,
    ):
        """The law's compiled loop for ``robot``'s arms, whose state blocks start at
        ``offsets`` in a state of ``size`` entries: ``(kernel, robot_pass)``, a
        :class:`ffdock._impedance.ControlLoop` and the Pinocchio pass whose live views
        it reads (:func:`ffdock.controllers.control_loop`)."""
        raise NotImplementedError(f"{type(self).__name__}: a controller law builds its loop")

    def at_capture(self, system) -> ControlParams:
        """The law's parameters as the docking ``system`` runs them (its robot, initial
        configuration and grasp normals known): itself, unless a law sets a parameter from
        them (:meth:`ControllerParams.at_capture`)."""
        return self


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerParams(ControlParams):
    """Impedance controller ``C(s) = (M_c s^2 + R_c s + K_c) / s`` and its gains (Table II),
    with its virtual foundation (``[foundation]``): the paper's, law ``"paper"``.

    Table II lists the controller in rotational units (N m/rad); the readings (section 3) read
    them as the task-space values below, the same numbers in N/m, N s/m and kg.
    """

    law: ClassVar[str] = "paper"
    FOUNDATION: ClassVar[bool] = True
    PROVIDES: ClassVar[frozenset[str]] = frozenset({"foundation", "reference"})
    STORED: ClassVar[tuple[str, ...]] = ARM_STORED
    #: Its books, in the order its kernel writes them (:data:`ARM_STORED`, :data:`ARM_BOOKS`).
    BOOKS: ClassVar[tuple[Book, ...]] = (
        Book(name="V_controller", domain="controller", kind="stored", source="V_controller",
             label="controller M_c, K_c"),
        Book(name="T_foundation", domain="controller", kind="stored", source="T_foundation",
             label="foundation kinetic", element="foundation mass"),
        Book(name="V_foundation", domain="controller", kind="stored", source="V_foundation",
             label="foundation spring", element="foundation spring"),
        Book(name="W_actuator", domain="physical", kind="work", source="W_actuator",
             label="actuators into the robot", element="robot", port=True),
        Book(name="W_reference", domain="controller", kind="work", source="W_reference",
             label="reference port"),
        Book(name="W_measurement", domain="controller", kind="work", source="W_measurement",
             sign=-1.0, label="measurement port"),
        Book(name="W_drive", domain="controller", kind="work", source="W_drive",
             label="drive into the foundation", port=True),
        Book(name="W_feedback", domain="controller", kind="work", source="W_feedback",
             sign=-1.0, label="foundation's feedback", port=True),
        Book(name="W_law", domain="controller", kind="work", source="W_law",
             label="force-limit law"),
        Book(name="D_controller", domain="controller", kind="dissipated", source="D_controller",
             label="controller R_c"),
        Book(name="D_foundation", domain="controller", kind="dissipated", source="D_foundation",
             label="foundation R_f", element="foundation spring"),
    )  # fmt: skip

    def arm_states(self, d: int) -> tuple[str, ...]:
        """One arm's states: the foundation's pose and rate, the error integral ``z`` and
        the books (:data:`ARM_BOOKS`)."""
        axes = FOUNDATION_AXES[d]
        return (
            *(f"q_f_{a}" for a in axes),
            *(f"q_f_dot_{a}" for a in axes),
            *(f"z_{a}" for a in ("x", "y", "z")[:d]),
            *ARM_BOOKS,
        )

    #: Where a jump of its stored energy ``M_c |e|^2 / 2`` goes (output, state, sign), by what
    #: made it: e jumps with gamma where a force-limit law switches (where the paper's force
    #: control stops, Y reset), which the law injected; and with the reference velocity at
    #: t0 (Eqs 16-19), which the reference port injected.
    JUMPS: ClassVar[dict[str, tuple[tuple[str, str, float], ...]]] = {
        "switch": (("V_controller", "W_law", 1.0),),
        "phase": (("V_controller", "W_reference", 1.0),),
    }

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
    match_mass: float = 0.0
    """The target's estimated mass m_t for impedance matching, kg (>= 0; 0: no matching, M_c
    as given): where positive, the run replaces M_c by the inertia whose apparent mass at the
    tips along their grasp normals, at the initial configuration, is m_t
    (:func:`ffdock.matching.matched_inertia`, docs/theory/capture.rst)."""

    def at_capture(self, system) -> ControllerParams:
        """Itself, or with ``match_mass`` set the same parameters with the matched ``M_c``
        for ``system``'s robot, initial configuration and grasp normals."""
        if not self.match_mass:
            return self
        from dataclasses import replace

        from .matching import matched_inertia

        M_c = matched_inertia(system.robot, self, system.scenario.foundation, system.q0,
                              system.squeeze, self.match_mass)  # fmt: skip
        return replace(self, M_c=M_c, match_mass=0.0)

    def loop(self, robot, foundation, *, normals, offsets, size):
        """The closed loop of robot, controllers and foundations (:class:`ClosedLoop`)."""
        closed = self.closed_loop(robot, foundation, normals=normals, offsets=offsets, size=size)
        return closed.kernel, closed.pinocchio

    def closed_loop(self, robot, foundation, *, normals, offsets=None, size=None) -> ClosedLoop:
        """This controller's :class:`ClosedLoop` on ``robot``'s arms, squeezing along
        ``normals`` (what :mod:`ffdock.matching` probes, without importing this module)."""
        return ClosedLoop(robot, self, foundation, normals=normals, offsets=offsets, size=size)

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
                "match_mass": NONNEGATIVE,
            },
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class FoundationParams:
    """The virtual foundation in the controller domain (Table II), one per arm.

    In the plane it is a body (x_f, y_f, phi_f); the translational and the
    rotational spring and damper use the same numbers (readings, section 3).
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


# --------------------------------------------------------------------------- closed loop


class ClosedLoop:
    """Robot + one impedance controller with virtual foundation per arm, as an ODE.

    The state it integrates (its own block, documented here; the docking
    system lays out its own state from its parts, :mod:`ffdock.system`):

    ==========================  ============  ========================================
    slice                       size          meaning
    ==========================  ============  ========================================
    ``qm``                      nv            base pose (x, y, phi) world, joint angles
    ``v``                       nv            Pinocchio velocity (base part in base frame)
    per arm ``k``: ``q_f``      nf            foundation pose (x_f, y_f, phi_f), rest 0
    per arm ``k``: ``q_f_d``    nf            foundation velocity
    per arm ``k``: ``z``        d             integral of the velocity error e (m)
    per arm ``k``: the books    8             :data:`ARM_BOOKS`, J, 0 at the start
    ==========================  ============  ========================================

    with ``d = robot.task_dim`` and ``nf = 3`` in the plane (x, y, rotation),
    ``nf = 1`` in one DOF. The controller reads the robot's state only; it never
    reads anything about a grasped object.

    One evaluation is one Pinocchio pass (:class:`ffdock.robot_pass.RobotPass`:
    ``computeAllTerms``, the tips' frames, Jacobians and their time variation,
    :meth:`kinematics`), then the compiled closed loop
    (:class:`ffdock._impedance.LoopKernel`, :meth:`derivative`): one linear system
    for the accelerations, the foundations' accelerations and the efforts
    together, solved by block elimination. The docking simulator runs the same
    kernel.

    Parameters
    ----------
    robot : Robot
    controller : ControllerParams
    foundation : FoundationParams
    normals : sequence of array_like, optional
        Grasp normal ``n`` of each arm in the world frame (unit, (d,)); ``P = n n^T``
        selects the direction along which the foundation makes the arm compliant.
        Default: the world x-axis for every arm.
    offsets : sequence of int, optional
        Where each arm's block starts in a longer state of ``size`` entries (the
        docking system's, whose other blocks this loop leaves alone); default:
        the layout of the table above.
    size : int, optional
        The length of that longer state (required with ``offsets``).

    Attributes
    ----------
    arms : tuple of ffdock._arm.ImpedanceArm
        Each arm's compiled controller.
    kernel : ffdock._impedance.LoopKernel
        The compiled closed loop.
    pinocchio : ffdock.robot_pass.RobotPass
        The Pinocchio pass, with its own ``pin.Data``.
    """

    def __init__(
        self,
        robot: dy.Robot,
        controller: ControllerParams,
        foundation: FoundationParams,
        *,
        normals: Sequence[Sequence[float]] | None = None,
        offsets: Sequence[int] | None = None,
        size: int | None = None,
    ):
        self.robot, self.controller, self.foundation = robot, controller, foundation
        self.model = robot.model
        self.n_arms, self.d, self.nv, self.nb = len(robot.tips), robot.task_dim, robot.nv, robot.nb
        self.nf = len(FOUNDATION_AXES[self.d])
        nv, nf, d, na = self.nv, self.nf, self.d, self.n_arms
        if normals is None:
            normals = [np.eye(d)[0]] * na
        if len(normals) != na:
            raise InputError("normals", f"got {len(normals)}", f"expected one per arm ({na})")
        unit = []
        for k, n in enumerate(normals):
            n = np.asarray(n, dtype=float).reshape(-1)
            if n.shape != (d,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
                raise InputError(f"normals[{k}]", f"got {n}", f"expected a non-zero {d}-vector")
            unit.append(n / np.linalg.norm(n))
        block = 2 * nf + d + len(ARM_BOOKS)
        if (offsets is None) != (size is None):
            raise InputError("offsets", "given without size", "expected both or neither")
        if offsets is None:
            offsets, size = [2 * nv + k * block for k in range(na)], 2 * nv + na * block
        self.size = int(size)
        self.arm_slices = [
            (slice(o, o + nf), slice(o + nf, o + 2 * nf), slice(o + 2 * nf, o + 2 * nf + d))
            for o in offsets
        ]
        self.book_slices = [slice(o + 2 * nf + d, o + block) for o in offsets]
        c, fp = controller, foundation
        self.arms = tuple(
            _arm.ImpedanceArm(
                d=d, offset=int(o), normal=n.tolist(), alpha=c.alpha, M_c=c.M_c, R_c=c.R_c,
                K_c=c.K_c, mu=c.mu, beta=c.beta, M_f=fp.M_f, I_f=fp.I_f, K_f=fp.K_f,
                R_f=fp.R_f,
            )
            for o, n in zip(offsets, unit, strict=True)
        )  # fmt: skip
        self.pinocchio = p = RobotPass(robot)
        self.kernel = _impedance.LoopKernel(
            nv=nv, nb=self.nb, planar=robot.root == "planar", M=p.M, nle=p.nle, base=p.base,
            tips=p.tips, arms=self.arms,
        )  # fmt: skip
        self._x = self._jacobians = None

    @property
    def normals(self) -> list[np.ndarray]:
        """The grasp normals ``n`` of the arms, world frame."""
        return [np.array(arm.normal) for arm in self.arms]

    # ------------------------------------------------------------------ helpers
    def initial_state(self, q: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
        """Closed-loop state at configuration ``q`` (nq,), velocity ``v`` (default rest), all else 0."""
        x = np.zeros(self.size)
        x[: self.nv] = dy.minimal_coordinates(self.robot, q)
        if v is not None:
            x[self.nv : 2 * self.nv] = v
        return x

    def configuration(self, x: np.ndarray) -> np.ndarray:
        """Pinocchio ``q`` (..., nq) from closed-loop states (..., size)."""
        return dy.configuration(self.robot, np.asarray(x)[..., : self.nv])

    def kinematics(self, x: np.ndarray):
        """Run Pinocchio at the state ``x``; return tip positions and velocities, (n_arms, d) each.

        Leaves what :meth:`derivative` needs at ``x`` (mass matrix, nonlinear
        effects, tip Jacobians and their time variation).
        """
        v = x[self.nv : 2 * self.nv]
        self._jacobians = self.pinocchio.dynamics(self.configuration(x), v)
        self._x = x
        return self.kernel.tip_state(x[: self.size], self._jacobians)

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
        """Time derivative of the closed-loop state.

        Parameters
        ----------
        x : numpy.ndarray
            State whose first ``self.size`` entries are the closed loop's (a
            simulator may pass a longer one).
        v_ref, a_ref : numpy.ndarray
            Reference tip velocity (m/s) and its time derivative (m/s^2), (n_arms, d), world frame.
        gammas : sequence of float
            Foundation compensation gain gamma of each arm (1: rigid tracking).
        tip_forces : numpy.ndarray, optional
            External forces acting on the tips, (n_arms, d) in N, world frame.
        diagnostics : bool
            Also return a dict with ``u`` (n_arms, d), ``e`` (n_arms, d), ``tau``
            (nv,) generalised actuator force, ``task_force`` ``mu u`` (n_arms, d) and
            ``stored`` (n_arms, 3), each arm's :data:`ARM_STORED` energies (J); the rates
            of its :data:`ARM_BOOKS` are in the derivative (W), with gamma and the
            references held.

        Returns
        -------
        numpy.ndarray or (numpy.ndarray, dict)
            Derivative of the closed loop's state, (``self.size``,); the entries of
            other blocks (with ``offsets``) are 0.
        """
        if x is not self._x:
            self.kinematics(x)
        shape = (self.n_arms, self.d)
        forces = np.zeros(shape) if tip_forces is None else tip_forces
        dx, u, e, tau, stored = self.kernel.derivative(
            x[: self.size], self._jacobians, v_ref, a_ref, gammas, forces, self.size
        )
        if not diagnostics:
            return dx
        return dx, {
            "u": u, "e": e, "tau": tau, "task_force": self.controller.mu * u, "stored": stored,
        }  # fmt: skip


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
