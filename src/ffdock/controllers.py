"""The arms' controller laws, chosen by name (``[controller] law = ...``).

- ``"paper"`` (:class:`~ffdock.impedance.ControllerParams`, the default): the
  impedance controller with its virtual foundation of Eqs 1-2 and 10-13
  (:mod:`ffdock.impedance`), solved with the robot as one closed loop;
- ``"jacobian_transpose"`` (:class:`JacobianTransposeParams`): the task-space law
  the paper cites (Papadopoulos), ``tau = J*^T (K_p (x_ref - x) + K_d (v_ref - v))``
  per arm, with ``J*`` the tip's Generalized Jacobian
  (:func:`ffdock.dynamics.generalized_jacobian`) and ``x``, ``v`` the tip's measured
  position and velocity; no virtual foundation (``[foundation]`` is ignored);
- ``"none"`` (:class:`NoControlParams`): no effort at all, the robot free under the
  contacts' forces (an impact's test).

Which force-limit laws a controller law pairs with is declared once, by capability: a
controller law's ``PROVIDES`` and a force-limit law's ``NEEDS``
(:data:`ffdock.force_limit.CAPABILITIES`, :func:`check_pairing`). A law that corrects the
reference (``force_tracking``) works with either; the paper's Eq 14 modulates the
foundation, so it pairs with the paper's controller only. :func:`control_loop` builds a
law's compiled loop (:class:`ffdock._impedance.ControlLoop`) for the docking system, which
each law declares (``loop``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

from . import dynamics as dy
from ._ext import load
from .books import Book
from .errors import NONNEGATIVE, POSITIVE, InputError, check_fields
from .force_limit import CAPABILITIES, FORCE_LIMIT_LAWS, ForceLimitParams
from .impedance import ControllerParams, ControlParams, FoundationParams
from .plugins import Registry
from .robot_pass import RobotPass

_transpose = load("_transpose")

__all__ = [
    "CONTROLLER_LAWS",
    "JacobianTransposeParams",
    "NoControlParams",
    "check_pairing",
    "control_loop",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class JacobianTransposeParams(ControlParams):
    """The transposed-Jacobian task-space controller of every arm, law ``"jacobian_transpose"``.

    ``tau_k = J*_k^T F_k``, ``F_k = K_p (x_ref - x) + K_d (v_ref - v)``: a spring and a
    damper between the tip and its reference, applied through the joints with the
    Generalized Jacobian ``J*_k`` of the free-floating robot. Its state per arm is
    ``z = x_ref - x`` (m), the integral of ``v_ref - v`` from a reference that starts at
    the tip, then its books. It has no virtual foundation and no gain ``gamma``.

    The default gains hold the ``paper`` manoeuvre with ``force_limit.law =
    "force_tracking"``: the joints' share of the tip's stiffness and damping, with the
    arm's effective mass of a few kg, gives a tip mode of about 3 Hz at damping ratio ~0.9.
    """

    law: ClassVar[str] = "jacobian_transpose"
    PROVIDES: ClassVar[frozenset[str]] = frozenset({"reference"})
    STORED: ClassVar[tuple[str, ...]] = ("V_controller",)
    BOOKS: ClassVar[tuple[Book, ...]] = (
        Book(name="V_controller", domain="controller", kind="stored", source="V_controller",
             label="controller K_p"),
        Book(name="W_actuator", domain="physical", kind="work", source="W_actuator",
             label="actuators into the robot", element="robot", port=True),
        Book(name="W_reference", domain="controller", kind="work", source="W_reference",
             label="reference port", port=True),
        Book(name="W_measurement", domain="controller", kind="work", source="W_measurement",
             sign=-1.0, label="measurement port", port=True),
        Book(name="D_controller", domain="controller", kind="dissipated", source="D_controller",
             label="controller K_d"),
    )  # fmt: skip

    K_p: float = 1000.0
    """Task-space stiffness K_p, N/m (> 0): the spring from the tip to its reference."""
    K_d: float = 150.0
    """Task-space damping K_d, N s/m (>= 0): the damper on ``v_ref - v``."""

    def __post_init__(self):
        check_fields(self, {"K_p": POSITIVE, "K_d": NONNEGATIVE})

    def arm_states(self, d: int) -> tuple[str, ...]:
        """One arm's states: ``z = x_ref - x``, then its books (work and dissipation, J)."""
        return (
            *(f"z_{a}" for a in ("x", "y", "z")[:d]),
            *(b.source for b in self.BOOKS if b.kind != "stored"),
        )

    def loop(self, robot, foundation, *, normals, offsets, size):
        """Each arm's task-space law (:class:`ffdock._transpose.TransposeLoop`)."""
        return _transpose_loop(robot, offsets, self.K_p, self.K_d)


def _transpose_loop(robot, offsets, K_p: float, K_d: float):
    """The transposed-Jacobian kernel with gains ``K_p``, ``K_d`` on every arm, and its
    Pinocchio pass."""
    d = robot.task_dim
    arms = tuple(_transpose.TransposeArm(d=d, offset=int(o), K_p=K_p, K_d=K_d) for o in offsets)
    p = RobotPass(robot)
    kernel = _transpose.TransposeLoop(
        nv=robot.nv, nb=robot.nb, planar=robot.root == "planar", M=p.M, nle=p.nle,
        base=p.base, tips=p.tips, arms=arms,
    )  # fmt: skip
    return kernel, p


@dataclass(frozen=True, slots=True, kw_only=True)
class NoControlParams(ControlParams):
    """No controller, law ``"none"``: every joint's actuator applies zero effort, so the robot
    moves freely under the contacts' forces alone (an impact between free bodies, whose
    closed forms the tests hold the contact laws to). No parameters, no virtual foundation;
    its books are its actuators' work, zero. Neither force-limit law has anything to act on:
    the force-limit law's part still runs, and nothing reads it."""

    law: ClassVar[str] = "none"
    #: Every capability, so that any force-limit law pairs: its part still runs, and nothing
    #: reads its correction.
    PROVIDES: ClassVar[frozenset[str]] = frozenset(CAPABILITIES)
    STORED: ClassVar[tuple[str, ...]] = ("V_controller",)
    BOOKS: ClassVar[tuple[Book, ...]] = (JacobianTransposeParams.BOOKS[1],)

    def arm_states(self, d: int) -> tuple[str, ...]:
        """One arm's states: the transposed-Jacobian law's, whose kernel with zero gains it
        runs (its task-space force, and so every torque and book, is zero)."""
        return JacobianTransposeParams().arm_states(d)

    def loop(self, robot, foundation, *, normals, offsets, size):
        """The transposed-Jacobian kernel with both gains zero: no effort on any joint."""
        return _transpose_loop(robot, offsets, 0.0, 0.0)


#: The controller laws a scenario can choose (``[controller] law = ...``), by name.
CONTROLLER_LAWS: Mapping[str, type[ControlParams]] = Registry(
    "controller",
    {cls.law: cls for cls in (ControllerParams, JacobianTransposeParams, NoControlParams)},
    ControlParams,
)


def check_pairing(controller: ControlParams, force_limit: ForceLimitParams) -> None:
    """A one-line :class:`~ffdock.errors.InputError` unless the controller law provides
    what the force-limit law needs (:data:`ffdock.force_limit.CAPABILITIES`), naming the
    pairings that exist."""
    missing = sorted(force_limit.NEEDS - controller.PROVIDES)
    if not missing:
        return
    pairings = "; ".join(
        f"controller.law = {name!r} with force_limit.law in "
        f"{[law for law, f in FORCE_LIMIT_LAWS.items() if f.NEEDS <= cls.PROVIDES]}"
        for name, cls in CONTROLLER_LAWS.items()
    )
    needs = ", ".join(CAPABILITIES.get(c, f"it needs {c!r}") for c in missing)
    raise InputError(
        "force_limit.law",
        f"{force_limit.law!r} has no meaning with controller.law = {controller.law!r} "
        f"({needs}, which that law does not have)",
        f"expected a pairing that exists: {pairings}",
    )


def control_loop(
    controller: ControlParams,
    robot: dy.Robot,
    foundation: FoundationParams,
    *,
    normals: Sequence[Sequence[float]],
    offsets: Sequence[int],
    size: int,
):
    """The compiled loop of ``controller``'s law for ``robot``'s arms, whose state blocks
    start at ``offsets`` in a state of ``size`` entries: ``(kernel, robot_pass)``, the
    :class:`ffdock._impedance.ControlLoop` and the Pinocchio pass whose live views it reads.
    Each law builds its own (:meth:`ffdock.impedance.ControlParams.loop`)."""
    return controller.loop(robot, foundation, normals=normals, offsets=offsets, size=size)
