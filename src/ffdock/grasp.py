"""The floating object and the tip-object contact laws (readings, section 2).

The object is a free planar rigid body (mass M_b, inertia I_b). Each arm
presses one flat face of it (:class:`Face`): compression
``delta = offset - (p_tip - p_obj) . n`` with ``n`` the face's outward normal,
tangential offset ``s`` of the tip from the pad's anchor along ``t = z x n``.
A contact law gives

- a **normal** force ``F`` pushing the tip out along ``n`` while in contact,
  never pulling: the paper's gripper spring-damper ``F = K_g delta + R_g delta_dot``
  (:class:`ContactParams`, law ``"paper"``) or Hunt and Crossley's
  ``F = K delta^n + lambda delta^n delta_dot`` (:class:`HuntCrossleyParams`,
  law ``"hunt_crossley"``);
- a **tangential** soft pad, the same for every law: ``F_t = -(K_p s + R_p s_dot)``,
  active while in contact.

The force ``F n + F_t t`` acts on the tip and its opposite on the object, both at
the tip point, so robot plus object conserve momentum exactly. The controller
never reads anything here. Which contacts are *in contact* is a mode that the
simulator holds between solver events; each law's ``switch`` (N) is positive
exactly where its contact is active.

The laws are compiled (:mod:`ffdock._grasp`); the functions here run that same
code. A scenario chooses a law by name: ``[contact] law = "hunt_crossley"``
(:data:`CONTACT_LAWS`), its parameters beside it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np

from ._ext import load
from .books import Book
from .errors import (
    NONNEGATIVE,
    POSITIVE,
    InputError,
    check_fields,
    check_finite_array,
    check_number,
)
from .hybrid import Switch, Watch
from .plugins import Registry

_grasp = load("_grasp")
Face = _grasp.Face

__all__ = [
    "CONTACT_LAWS",
    "CONTACT_OUTPUTS",
    "Contact",
    "ContactParams",
    "FRICTION_OUTPUTS",
    "Face",
    "HuntCrossleyParams",
    "ObjectParams",
    "PadParams",
    "SQUEEZE_BAND",
    "Squeeze",
    "TANGENTIAL_LAWS",
    "contact_force",
    "contact_switch",
    "object_acceleration",
    "object_kinetic_energy",
    "object_momentum",
    "squeeze_set_points",
]

#: The outputs of every contact law, in the order its kernel writes them (SI units, world):
#: the force on the tip (x, y), the normal force F, the pad force F_t, the compression
#: delta, its rate, the tangential offset s from the pad's anchor, the switch, its
#: energy: stored (J), dissipated (W) and put in by the bodies (W), and where the tip
#: touches: the pad's anchor that would put ``s = 0`` (m, a contact made is anchored there).
CONTACT_OUTPUTS = (
    "force_x",
    "force_y",
    "normal",
    "tangential",
    "compression",
    "compression_rate",
    "slip",
    "switch",
    "potential",
    "dissipation",
    "power",
    "touch",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class ObjectParams:
    """The floating body to be grasped (Table II). Only the simulator reads it."""

    mass: float = 10.0
    """Floating body mass M_b, kg (Table II, "Floating body mass")."""
    inertia: float | tuple[tuple[float, ...], ...] = 1.0
    """Floating body inertia I_b about its centre of mass, kg m^2 (Table II, "Floating body
    inertia"). In a run in space also a 3 x 3 tensor in the body's frame (its x-axis the grip
    axis, :mod:`ffdock.space_system`); one number there is I_zz of a thin plate
    (I_xx = I_yy = I_zz / 2, :mod:`ffdock.body3`)."""
    moments: tuple[float, ...] = ()
    """In a run in space, in place of ``inertia``: the principal moments I_1, I_2, I_3,
    kg m^2 (:class:`ffdock.body3.Object3Params`); empty: ``inertia``."""
    axes: tuple[tuple[float, ...], ...] = ()
    """With ``moments``: the principal axes as the columns of a 3 x 3 matrix in the body's
    frame, dimensionless; empty: the body's own axes."""
    twist0: tuple[float, ...] = (0.0, 0.0, 0.0)
    """The body's motion when the grasp begins, ``[vx, vy, omega]``: its centre's velocity, m/s
    (world), and its angular velocity, rad/s (the paper's object starts at rest); in a run in
    space also six entries ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s, world). Its faces
    still touch the tips at t = 0, unless ``[contact] gap0`` sets them apart."""

    def __post_init__(self):
        check_number("ObjectParams.mass", self.mass, **POSITIVE)
        if len(self.twist0) not in (3, 6):
            raise InputError(
                "ObjectParams.twist0",
                f"got {len(self.twist0)} entries",
                "expected [vx, vy, omega] (m/s, rad/s), or in space [vx, vy, vz, wx, wy, wz]",
            )
        check_finite_array("ObjectParams.twist0", self.twist0, (len(self.twist0),))
        if self.planar:
            check_number("ObjectParams.inertia", self.inertia, **POSITIVE)
        else:  # checked as a body in space: symmetric, positive definite, A + B >= C
            self.in_space()

    def in_space(self):
        """It as a rigid body in space (:class:`ffdock.body3.Object3Params`): its tensor, or
        its principal moments and axes, or one number, I_zz of a thin plate."""
        from .body3 import Object3Params

        if self.moments:
            return Object3Params(mass=self.mass, moments=self.moments, axes=self.axes or None)
        return Object3Params(mass=self.mass, inertia=self.inertia)

    @property
    def planar(self) -> bool:
        """Whether it is a body of the plane: one number of inertia, no principal moments."""
        return not self.moments and not self.axes and not isinstance(self.inertia, tuple)

    def kernel(self) -> _grasp.RigidBody:
        """The compiled body that the simulator's right-hand side runs."""
        if not self.planar:
            raise InputError(
                "object.inertia",
                "is a tensor (or principal moments) in a run in the plane",
                "expected one number, I_b about the plane's normal (kg m^2)",
            )
        if len(self.twist0) != 3:
            raise InputError(
                "object.twist0",
                "has 6 entries in a run in the plane",
                "expected [vx, vy, omega] (m/s, m/s, rad/s)",
            )
        return _grasp.RigidBody(mass=self.mass, inertia=self.inertia)


#: What the Coulomb tangential law (``[contact] tangential = "coulomb"``) adds to the
#: outputs: the slip velocity (the pad's anchor sliding along ``t``, m/s, 0 while sticking),
#: the slip distance (the length it has slid, m) and the power the sliding dissipates
#: ``mu_k F |v|`` (W).
FRICTION_OUTPUTS = ("slip_velocity", "slip_distance", "friction")

#: The tangential laws a contact can have (``[contact] tangential = ...``).
TANGENTIAL_LAWS = ("pad", "coulomb")

_PAD_RULES = {"K_p": POSITIVE, "R_p": NONNEGATIVE, "crush_limit": POSITIVE, "mu_s": POSITIVE,
              "mu_k": POSITIVE, "gap0": NONNEGATIVE}  # fmt: skip


def _check_tangential(params) -> None:
    """The tangential law's name and its coefficients (the numbers are checked with the rest)."""
    name = type(params).__name__
    if params.tangential not in TANGENTIAL_LAWS:
        raise InputError(
            f"{name}.tangential",
            f"got {params.tangential!r}",
            f"expected one of {list(TANGENTIAL_LAWS)}",
        )
    if not params.mu_k <= params.mu_s:
        raise InputError(
            f"{name}.mu_k",
            f"got {params.mu_k!r} above mu_s = {params.mu_s!r}",
            "expected 0 < mu_k <= mu_s",
        )
    if params.tangential == "coulomb" and not params.R_p > 0:
        raise InputError(
            f"{name}.R_p",
            f"got {params.R_p!r} with tangential = 'coulomb'",
            "expected R_p > 0 (the pad's damper sets the slip velocity)",
        )


class _Coulomb:
    """The layout of a contact whose tangential law is Coulomb's (PadParams's properties).

    States: the pad's states (:attr:`PadParams.PAD_STATES`; the anchor is where the slider
    sits along the face), then the slip distance (m) and the friction's dissipation (J);
    modes: slipping along ``+t``, along ``-t``, after ``in_contact``; guards: the two slip
    guards, after the switch and the crush margin
    (:meth:`ffdock._grasp.ContactLaw.evaluate_coulomb`). Losing contact ends a slip; making
    it anchors the pad unstretched under the tip, as the pad law's. The slip modes start off
    (sticking) there and at t = 0, and a slip guard already past its zero, the pad's damper
    alone ``|R_p s_dot|`` exceeding ``mu_s F`` by more than SWITCH_HYSTERESIS, slips at that
    instant: the simulator's rule for any switch past its zero where a piece starts.
    """

    STATES = ("D", "anchor", "free", "slip_distance", "D_friction")
    MODES = ("in_contact", "slip_forward", "slip_back")
    GUARDS = ("switch", "crush", "slip_forward", "slip_back")
    SWITCHES = (
        Switch(guard=0, mode=0, on="contact_on", off="contact_lost", off_engaged="grasp_lost",
               clears=(1, 2), sets=((1, "touch"),), releases=((2, "compression"),)),
        Switch(guard=2, mode=1, on="slip_on", off="slip_off", initial=0),
        Switch(guard=3, mode=2, on="slip_on", off="slip_off", initial=0),
    )  # fmt: skip
    BOOKS = (
        Book(name="D_friction", domain="physical", kind="dissipated", source="D_friction",
             rate="friction", label="friction", element="friction"),
    )  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class PadParams:
    """What every contact law has: the tangential soft pad and the crush diagnostic (Table II).

    Each law subclasses it with its normal law's parameters, its name :attr:`law`
    and a method ``kernel()`` that builds its compiled law (:mod:`ffdock._grasp`).
    """

    law: ClassVar[str] = ""
    """The law's name in a scenario (``[contact] law = ...``); set by each law."""
    #: The contact's states: the energy it has dissipated since t = 0 (J), its book; the pad's
    #: anchor (m along the face's tangent from ``Face.anchor``), set where the tip touches
    #: when the contact is made, so that the pad starts unstretched; and the gripper's free
    #: compression ``x`` (m), set to the compression when the contact opens, which its
    #: spring and damper then relax with zero force (``K_g x + R_g x_dot = 0``), until the
    #: face catches it again (``delta = x``). Coulomb's tangential law adds its own
    #: (:class:`_Coulomb`; so for the modes, guards, switches and books below, which the
    #: properties of the same names give).
    PAD_STATES: ClassVar[tuple[str, ...]] = ("D", "anchor", "free")
    #: Where a jump of its stored energy goes (output, state, sign), by what made it (a mode
    #: switch, the manoeuvre's phase). The gripper's energy is continuous at every switch
    #: (it is made where the face catches the free end, ``delta = x``, and opens leaving
    #: ``x = delta``), and a contact is made with its pad unstretched; a contact that opens
    #: with its pad stretched loses the pad's energy ``K_p s^2 / 2`` as the pad relaxes free
    #: of the face (massless: at once), counted as dissipated. So a jump only ever lowers
    #: the stored energy, into ``D``.
    JUMPS: ClassVar[dict[str, tuple[tuple[str, str, float], ...]]] = {
        "switch": (("potential", "D", -1.0),),
        "phase": (("potential", "D", -1.0),),
    }
    #: The law's modes, guards (values its kernel writes: the switch, then the crush
    #: margin ``F - crush_limit``) and what each guard does.
    PAD_MODES: ClassVar[tuple[str, ...]] = ("in_contact",)
    PAD_GUARDS: ClassVar[tuple[str, ...]] = ("switch", "crush")
    PAD_SWITCHES: ClassVar[tuple[Switch, ...]] = (
        Switch(guard=0, mode=0, on="contact_on", off="contact_lost", off_engaged="grasp_lost",
               sets=((1, "touch"),), releases=((2, "compression"),)),
    )  # fmt: skip
    WATCHES: ClassVar[tuple[Watch, ...]] = (Watch(guard=1, event="crush"),)
    #: Its energy books: the gripper's and the pad's stored energy, what they dissipate, and
    #: the power the bodies put into the contact.
    PAD_BOOKS: ClassVar[tuple[Book, ...]] = (
        Book(name="V_contact", domain="physical", kind="stored", source="potential",
             label="contact"),
        Book(name="D_contact", domain="physical", kind="dissipated", source="D",
             rate="dissipation", label="contact"),
        Book(name="P_contact", domain="physical", kind="power", source="power",
             label="into the contact", element="contact", port=True),
    )  # fmt: skip

    @property
    def STATES(self) -> tuple[str, ...]:
        """The contact's states."""
        return _Coulomb.STATES if self.tangential == "coulomb" else self.PAD_STATES

    @property
    def MODES(self) -> tuple[str, ...]:
        """The contact's modes."""
        return _Coulomb.MODES if self.tangential == "coulomb" else self.PAD_MODES

    @property
    def GUARDS(self) -> tuple[str, ...]:
        """The contact's guards."""
        return _Coulomb.GUARDS if self.tangential == "coulomb" else self.PAD_GUARDS

    @property
    def SWITCHES(self) -> tuple[Switch, ...]:
        """What the contact's guards switch."""
        return _Coulomb.SWITCHES if self.tangential == "coulomb" else self.PAD_SWITCHES

    @property
    def BOOKS(self) -> tuple[Book, ...]:
        """The contact's energy books."""
        extra = _Coulomb.BOOKS if self.tangential == "coulomb" else ()
        return self.PAD_BOOKS + extra

    K_p: float = 1000.0
    """Pad stiffness K_p, N/m (Table II, "Pad stiffness")."""
    R_p: float = 100.0
    """Pad damping R_p, N s/m (Table II, "Pad damping")."""
    crush_limit: float = 60.0
    """Normal force above which the object is flagged as crushed, N (not in the paper; diagnostic only)."""
    tangential: str = "pad"
    """The tangential law: ``"pad"``, the pad's spring-damper that never lets go (the
    paper's), or ``"coulomb"``, the pad in series with a Coulomb slider: it sticks while
    ``|F_t| < mu_s F``, slips with ``|F_t| = mu_k F`` against the slip velocity, and sticks
    again where the slip velocity passes through zero."""
    mu_s: float = 0.5
    """Static friction coefficient mu_s (``tangential = "coulomb"``), > 0."""
    mu_k: float = 0.45
    """Kinetic friction coefficient mu_k (``tangential = "coulomb"``), 0 < mu_k <= mu_s."""
    gap0: float | tuple[float, ...] = field(default=0.0, metadata={"per_arm": True})
    """The gap between each tip and its face at t = 0, m (>= 0): one number for every arm or
    one per arm, in arm order. 0 (the paper's): the tips touch their faces with zero force;
    a gap puts each face that much further in along its normal, so that the contact starts
    open and is made where the tip reaches it (``contact_on``)."""

    def gaps(self, n_arms: int) -> tuple[float, ...]:
        """Each of ``n_arms`` arms' gap at t = 0 (m), or a one-line error where ``gap0``
        gives a number of gaps other than one or ``n_arms``."""
        if not isinstance(self.gap0, tuple):
            return (float(self.gap0),) * n_arms
        if len(self.gap0) != n_arms:
            raise InputError(
                "contact.gap0",
                f"got {len(self.gap0)} gaps for {n_arms} arms",
                f"expected one number, or one per arm ({n_arms})",
            )
        return tuple(float(g) for g in self.gap0)

    @property
    def OUTPUTS(self) -> tuple[str, ...]:
        """The contact's outputs: :data:`CONTACT_OUTPUTS`, then with Coulomb's law
        :data:`FRICTION_OUTPUTS`."""
        return CONTACT_OUTPUTS + (FRICTION_OUTPUTS if self.tangential == "coulomb" else ())

    def _friction(self, law):
        """``law`` (a compiled contact law) with this tangential law."""
        return law.use_coulomb(self.mu_s, self.mu_k) if self.tangential == "coulomb" else law


@dataclass(frozen=True, slots=True, kw_only=True)
class ContactParams(PadParams):
    """The paper's gripper and pad compliance of each tip-object contact (Table II), law ``"paper"``.

    Normal force ``F = max(0, K_g delta + R_g delta_dot)`` in contact, which holds
    while ``min(K_g delta, K_g delta + R_g delta_dot) > 0``.
    """

    law: ClassVar[str] = "paper"

    K_g: float = 100.0
    """Gripper stiffness K_g, N/m (Table II, "Gripper stiffness")."""
    R_g: float = 10.0
    """Gripper damping R_g, N s/m (Table II, "Gripper damping")."""

    def __post_init__(self):
        check_fields(self, {**_PAD_RULES, "K_g": POSITIVE, "R_g": NONNEGATIVE})
        _check_tangential(self)

    def kernel(self) -> _grasp.PaperContact:
        """The compiled law that the simulator's right-hand side runs."""
        return self._friction(
            _grasp.PaperContact(
                K_g=self.K_g, R_g=self.R_g, K_p=self.K_p, R_p=self.R_p,
                crush_limit=self.crush_limit,
            )
        )  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class HuntCrossleyParams(PadParams):
    """Hunt and Crossley's nonlinear contact, law ``"hunt_crossley"`` (Hunt and Crossley 1975).

    Normal force ``F = max(0, K delta^n + lambda delta^n delta_dot)``: it vanishes
    with the compression, so it does not jump at impact, and its damping gives a
    coefficient of restitution ``e`` with ``lambda = 3 (1 - e) K / (2 v_in)`` for an
    impact at speed ``v_in``, to first order in ``1 - e`` (``e`` near 1). The standard
    contact of space-robot capture studies. The defaults hold 40 N at 0.34 m of compression, like the
    paper's gripper (K_g = 100 N/m holds it at 0.4 m), and damp about as much there.
    """

    law: ClassVar[str] = "hunt_crossley"

    K: float = 200.0
    """Contact stiffness K, N/m^n."""
    n: float = 1.5
    """Force exponent n, dimensionless (3/2: Hertz's law for spheres)."""
    lam: float = 50.0
    """Hysteretic damping lambda, N s/m^(n+1)."""

    def __post_init__(self):
        check_fields(
            self, {**_PAD_RULES, "K": POSITIVE, "n": {"low": 1.0, "high": 3.0}, "lam": NONNEGATIVE}
        )
        _check_tangential(self)

    def kernel(self) -> _grasp.HuntCrossleyContact:
        """The compiled law that the simulator's right-hand side runs."""
        return self._friction(
            _grasp.HuntCrossleyContact(
                K=self.K, n=self.n, lam=self.lam, K_p=self.K_p, R_p=self.R_p,
                crush_limit=self.crush_limit,
            )
        )  # fmt: skip


#: The contact laws a scenario can choose (``[contact] law = ...``), by name.
CONTACT_LAWS: Mapping[str, type[PadParams]] = Registry(
    "contact", {cls.law: cls for cls in (ContactParams, HuntCrossleyParams)}, PadParams
)


class Contact(NamedTuple):
    """One tip-object contact at one instant. Forces in N, lengths in m, world frame."""

    force: np.ndarray
    """Force on the tip, (2,); the object receives ``-force`` at the tip point."""
    normal: float
    """Normal (gripping) force magnitude F >= 0."""
    tangential: float
    """Pad force F_t along the face tangent ``t`` (signed)."""
    compression: float
    """Compression delta (negative: the tip is off the face)."""
    compression_rate: float
    """d(delta)/dt, m/s."""
    slip: float
    """Tangential offset s of the tip from the pad's anchor."""
    switch: float
    """The law's switch, N: in contact where > 0."""
    potential: float = 0.0
    """Energy stored in the gripper and the pad, J (0 out of contact)."""
    dissipation: float = 0.0
    """Power dissipated, W (>= 0)."""
    power: float = 0.0
    """Power the tip and the object put into the contact, ``F delta_dot - F_t s_dot``, W."""
    touch: float = 0.0
    """Where the tip touches along the face: the pad's anchor that puts ``s = 0``, m."""

    @property
    def friction_ratio(self) -> float:
        """``|F_t| / F``: the friction coefficient a friction grasp would need (nan without force)."""
        return abs(self.tangential) / self.normal if self.normal > 0 else math.nan


def contact_force(
    params: PadParams,
    tip: tuple[Sequence[float], Sequence[float]],
    body: tuple[Sequence[float], Sequence[float]],
    face: Face,
    active: bool | None = None,
) -> Contact:
    """Contact force between a tip and a face of the object, by the law of ``params``.

    Parameters
    ----------
    params : ContactParams or HuntCrossleyParams
        The law and its parameters.
    tip : (position, velocity)
        Tip position (2,) m and velocity (2,) m/s, world frame.
    body : (pose, twist)
        Object pose ``(x, y, phi)`` and its rate ``(x_dot, y_dot, phi_dot)``, world frame.
    face : Face
        The face the tip presses, in the object's frame.
    active : bool, optional
        Contact mode held by a simulator between events. ``None``: decide from
        the state (active where the law's switch is > 0).

    Returns
    -------
    Contact
    """
    fx, fy, *rest = params.kernel().contact(face, tip, body, active)
    return Contact(np.array([fx, fy]), *rest)


def contact_switch(params: PadParams, delta: float, delta_dot: float) -> float:
    """The law's switch (N) at compression ``delta`` (m) and rate ``delta_dot`` (m/s).

    Positive exactly where the contact is active (the compression and the force
    both positive); it crosses zero at every change, so a solver event can stop
    on it. For the paper's law ``min(K_g delta, K_g delta + R_g delta_dot)``.
    """
    return params.kernel().switch(delta, delta_dot)


def object_acceleration(
    params: ObjectParams, pose: np.ndarray, tips: np.ndarray, tip_forces: np.ndarray
) -> np.ndarray:
    """Acceleration ``(x_ddot, y_ddot, phi_ddot)`` of the object under the reactions of the tip forces.

    Parameters
    ----------
    params : ObjectParams
    pose : numpy.ndarray
        Object pose ``(x, y, phi)``.
    tips : numpy.ndarray
        Tip positions (n, 2), where the forces act.
    tip_forces : numpy.ndarray
        Forces on the tips (n, 2); the object receives their opposites.
    """
    return params.kernel().accelerate(pose, tips, tip_forces)


def object_momentum(params: ObjectParams, pose: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """The object's momentum ``(p_x, p_y, L_z)`` (kg m/s, kg m^2/s), L_z about the world origin.

    ``p = M_b v`` and ``L_z = I_b omega + M_b (x v_y - y v_x)``, for a pose ``(x, y, phi)``
    and its rate ``(v_x, v_y, omega)`` of shape (..., 3) each; the result is (..., 3).
    """
    pose, twist = np.asarray(pose, dtype=float), np.asarray(twist, dtype=float)
    m, (x, y), (vx, vy, w) = (
        params.mass,
        np.moveaxis(pose[..., :2], -1, 0),
        np.moveaxis(twist, -1, 0),
    )
    return np.stack([m * vx, m * vy, params.inertia * w + m * (x * vy - y * vx)], axis=-1)


def object_kinetic_energy(params: ObjectParams, twist: np.ndarray) -> np.ndarray:
    """The object's kinetic energy ``M_b |v|^2 / 2 + I_b omega^2 / 2`` (J) for rates (..., 3)."""
    twist = np.asarray(twist, dtype=float)
    v2 = twist[..., 0] ** 2 + twist[..., 1] ** 2
    return 0.5 * params.mass * v2 + 0.5 * params.inertia * twist[..., 2] ** 2


#: The band every arm's normal force should hold while docking, as fractions of F_lim
#: (the issue's [36, 45] N for F_lim = 40 N).
SQUEEZE_BAND = (0.9, 1.125)


class Squeeze(NamedTuple):
    """The grasp as a whole at set-up (:func:`squeeze_set_points`)."""

    set_points: np.ndarray
    """Each arm's force set-point, N (n_arms,): the squeeze nearest to equal set-points."""
    holds: bool
    """Whether a squeeze of normal forces alone puts every set-point within the band."""
    outside: tuple[int, ...]
    """The arms whose set-point falls outside the band (none where it holds)."""
    null_space: np.ndarray
    """The grasp matrix's null space, (n_arms, k): the squeezes of normal forces alone."""
    mu_equal: float
    """The friction coefficient equal set-points would need: the least largest ratio
    ``|F_t| / F`` of tangential forces that, with every normal force at F_lim, balance the
    object's force and torque (a linear programme); 0 where the normals balance."""
    grasp_matrix: np.ndarray
    """The wrench on the object (force, torque) per unit normal force of each arm, (3, n)."""

    def note(self, labels: Sequence[str], F_lim: float) -> str:
        """One line saying which arms no squeeze holds, and the friction equal set-points need."""
        lo, hi = (F_lim * b for b in SQUEEZE_BAND)
        arms = ", ".join(f"{labels[k]} ({self.set_points[k]:.1f} N)" for k in self.outside)
        return (
            f"no squeeze of normal forces alone holds every arm in [{lo:g}, {hi:g}] N: "
            f"{arms} outside; equal set-points of {F_lim:g} N need friction "
            f"mu >= {self.mu_equal:.2f}"
        )


def squeeze_set_points(
    normals: np.ndarray, points: np.ndarray, centre: np.ndarray, F_lim: float
) -> Squeeze:
    """The grasp matrix of normal forces and the set-points of its nearest squeeze.

    Arm ``k`` presses with ``F_k >= 0`` along ``-n_k`` (``n_k`` its face's outward normal,
    world) at ``points[k]``; the object receives the wrench ``G F`` with column
    ``G_k = (-n_k, (p_k - c) x (-n_k))``. A squeeze is an internal force, ``G F = 0``: the
    set-points are the projection of equal set-points ``F_lim`` onto ``G``'s null space;
    with a one-dimensional null space ``u > 0`` they are rescaled, if that can, to the
    nearest ``c u`` with every arm in ``SQUEEZE_BAND F_lim``.
    """
    from scipy.linalg import null_space
    from scipy.optimize import linprog

    normals, points = np.asarray(normals, dtype=float), np.asarray(points, dtype=float)
    n = normals.shape[0]
    r = points - np.asarray(centre, dtype=float)[:2]
    tangents = np.column_stack([-normals[:, 1], normals[:, 0]])
    G = np.vstack([-normals.T, -(r[:, 0] * normals[:, 1] - r[:, 1] * normals[:, 0])])
    T = np.vstack([-tangents.T, -(r[:, 0] * tangents[:, 1] - r[:, 1] * tangents[:, 0])])
    N = null_space(G, rcond=1e-9)
    equal = np.full(n, float(F_lim))
    f = N @ (N.T @ equal)
    lo, hi = (F_lim * b for b in SQUEEZE_BAND)
    if N.shape[1] == 1:
        u = N[:, 0] * np.sign(N[:, 0].sum())
        if np.all(u > 0):
            c = float(u @ equal) / float(u @ u)
            c_lo, c_hi = lo / u.min(), hi / u.max()
            if c_lo <= c_hi:
                c = min(max(c, c_lo), c_hi)
            f = c * u
    if np.all(np.abs(f - equal) <= 1e-9 * F_lim):
        f = equal
    outside = tuple(int(k) for k in np.flatnonzero((f < lo * (1 - 1e-12)) | (f > hi)))
    # min m s.t. T t = -G F_lim, |t_k| <= m F_lim
    b = -(G @ equal)
    mu = 0.0
    if np.abs(b).max() > 1e-9 * F_lim:
        eye = np.eye(n)
        res = linprog(
            np.r_[np.zeros(n), 1.0],
            A_ub=np.block([[eye, -equal[:, None]], [-eye, -equal[:, None]]]),
            b_ub=np.zeros(2 * n),
            A_eq=np.c_[T, np.zeros(3)],
            b_eq=b,
            bounds=[(None, None)] * n + [(0.0, None)],
        )
        mu = float(res.x[-1]) if res.status == 0 else math.inf
    return Squeeze(f, not outside, outside, N, mu, G)
