"""The base's attitude control, chosen by name (``[attitude] law = ...``).

- ``"none"`` (:class:`NoAttitudeParams`, the default, the paper's): no attitude control.
  On a robot with a momentum wheel (a joint named :attr:`AttitudeParams.joint`) the rotor
  is free: no torque acts on it, so its absolute rate ``phi_dot + theta_r_dot`` keeps its
  initial value, zero.
- ``"reaction_wheel"`` (:class:`ReactionWheelParams`): a motor on the wheel's joint holds
  the base's angle at its initial value.

The wheel is a joint of the robot (``urdf/dual_arm_free_flyer_wheel.urdf``): Pinocchio
computes its dynamics with every other joint's, so the total momentum is still conserved
and the arms' controllers see its inertia. With ``phi`` the base's angle, ``theta_r`` the
rotor's angle relative to the base, ``omega_r = phi_dot + theta_r_dot`` its absolute rate
and ``h = J_r omega_r`` its momentum, the motor's torque ``tau`` (on the rotor; the base
takes ``-tau``) gives ``h_dot = tau`` (the rotor's row of the robot's equations; the rotor
sits at the base's centre of mass, about its spin axis).

The law (:class:`ffdock._attitude.AttitudeBlock`) is a proximate time-optimal
servomechanism (PTOS: M. L. Workman, R. L. Kosut and G. F. Franklin, "Adaptive proximate
time-optimal servomechanisms: continuous time case", Proc. 1987 American Control
Conference, 589-594; G. F. Franklin, J. D. Powell and M. L. Workman, "Digital Control of
Dynamic Systems", 3rd ed.: the theory page gives what of these was checked), designed for
the motor's torque limit ``tau_max``. With ``e = phi - phi_0`` it commands::

    tau_c = K_d phi_dot + P(e),   K_p = I_0 omega_n^2,   K_d = 2 zeta omega_n I_0,
    P(e) = K_p e                                     where K_p |e| <= tau_max,
    P(e) = sign(e) (2 sqrt(K_p tau_max |e|) - tau_max)   beyond (the braking curve),

``I_0`` the base's inertia about the robot's centre of mass with the arms locked and the
rotor's spin left out, at ``t = 0`` (Pinocchio's centroidal map). Near its set-point the
law is the PD of bandwidth ``omega_n`` and damping ``zeta`` against the torque the arms put
on the base. In the plane the angular momentum of the robot about its centre of mass is
``L_G = I phi_dot + L_arms + h`` (``L_arms`` what the arms' joint rates carry), so the
damping term is ``K_d (L_G - L_arms - h) / I``: the rotor takes up the momentum that the
arms and the object put into the base. Beyond ``|e| = tau_max / K_p`` the proportional term
grows as ``sqrt(|e|)``, with its value and slope continuous there, so that a saturated
motor reverses where the base's rate reaches the braking curve ``|phi_dot| = sqrt(2 alpha
(tau_max / I_0) |e|) - tau_max / K_d``, ``alpha = 1 / (2 zeta^2)``: the rate that the share
``alpha`` of the torque limit stops at the set-point. Returning to it, the base's momentum
is so kept below ``sqrt(2 alpha tau_max I_0 |e|)`` while the torque suffices: the rotor
does not store more momentum than it can give back before the base passes its set-point,
with the share ``1 - alpha`` of the torque left for what the arms do meanwhile. ``zeta >=
1 / sqrt(2)`` keeps ``alpha <= 1``.

The device's envelope makes the modes: where ``tau_c`` passes ``+tau_max`` or ``-tau_max``
the motor gives that limit (modes ``torque_above``, ``torque_below``); where ``|h|``
reaches ``momentum_max`` the motor gives no torque and the wheel holds its speed (mode
``momentum_limited``) until the command turns to unload it; where ``K_p e`` passes
``+-tau_max`` the law is on the braking curve (``braking_above``, ``braking_below``). Each
switch is an event of the run (``summary.json``); each guard is signed, crossing zero once
where its limit is passed, so that the solver locates it however fast the command swings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from . import dynamics as dy
from ._ext import load
from .books import Book
from .errors import NONNEGATIVE, POSITIVE, InputError, check_number
from .hybrid import Switch
from .plugins import Registry

__all__ = [
    "ATTITUDE_LAWS",
    "ROTOR_OUTPUTS",
    "AttitudeParams",
    "NoAttitudeParams",
    "ReactionWheelParams",
    "base_inertia",
    "rotor_index",
    "rotor_joint",
]

#: The attitude part's outputs (:class:`ffdock._attitude.AttitudeBlock`): the rotor's absolute
#: rate (rad/s), momentum (N m s), the motor's torque and its command (N m), the rotor's
#: kinetic energy (J; a share of the robot's ``T_robot``, shown, not booked again), the
#: motor's power (W) and the base's angle from its initial one (rad).
ROTOR_OUTPUTS = (
    "rotor_rate",
    "rotor_momentum",
    "rotor_torque",
    "torque_command",
    "T_rotor",
    "P_motor",
    "base_error",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class AttitudeParams:
    """What every attitude law has: the wheel's joint and its rotor's inertia."""

    law: ClassVar[str] = ""
    """The law's name in a scenario (``[attitude] law = ...``); set by each law."""
    STATES: ClassVar[tuple[str, ...]] = ()
    MODES: ClassVar[tuple[str, ...]] = ()
    GUARDS: ClassVar[tuple[str, ...]] = ()
    OUTPUTS: ClassVar[tuple[str, ...]] = ROTOR_OUTPUTS
    SWITCHES: ClassVar[tuple[Switch, ...]] = ()
    BOOKS: ClassVar[tuple[Book, ...]] = ()

    joint: str = "wheel"
    """The momentum wheel's joint in the robot's URDF (a robot without it has no wheel)."""
    rotor_inertia: float = 0.0
    """The rotor's inertia about its spin axis J_r, kg m^2; 0: the URDF's. Another value
    replaces the URDF's and takes the difference from the base's, so that the base with its
    rotor locked keeps its inertia."""

    def __post_init__(self):
        if not isinstance(self.joint, str) or not self.joint:
            raise InputError(
                f"{type(self).__name__}.joint", f"got {self.joint!r}", "expected a joint's name"
            )
        _check(self, {"rotor_inertia": NONNEGATIVE})

    def kernel(self, robot: dy.Robot, q0: np.ndarray, phi0: float):
        """The compiled part (:class:`ffdock._attitude.AttitudeBlock`) for ``robot`` (whose
        wheel is :attr:`joint`) starting at Pinocchio's ``q0`` with the base at ``phi0``."""
        return load("_attitude").AttitudeBlock(
            nv=robot.nv, joint=rotor_joint(robot, self.joint), law=0, J_r=_spin(robot, self.joint)
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class NoAttitudeParams(AttitudeParams):
    """No attitude control (law ``"none"``, the paper's): a wheel, if the robot has one, is free."""

    law: ClassVar[str] = "none"


@dataclass(frozen=True, slots=True, kw_only=True)
class ReactionWheelParams(AttitudeParams):
    """A momentum wheel's motor holding the base's angle (law ``"reaction_wheel"``, module
    docstring).

    The defaults are the envelope assumed for a control-moment gyro, Airbus Defence and
    Space's CMG 15-45S as public listings quote its sheet (15 N m s, 45 N m; an assumption
    of the scenario, theory page). A single-gimbal gyro turns a constant-speed rotor's
    momentum ``h`` by its gimbal (``tau = h x omega_g``); the rotor here is a stand-in for
    the part of that exchange about the base's z axis, the one a planar model represents.
    Holding the base through the paper's manoeuvre with these gains takes a peak of about
    15 N m and 1.8 N m s (the peak torque falls with ``omega_n``: about 11 N m at 5 rad/s).
    ``omega_n = 60 rad/s`` is 14 times the docking path's rate ``pi / (t_end - t0)``
    (4.2 rad/s). ``zeta = 2`` sets the braking curve for an eighth of the torque limit
    (``alpha = 1 / (2 zeta^2)``): the arms' torque on the base takes the rest at 45 N m and
    more than the whole at 5 N m (the theory page's runs at 0.1 to 45 N m).
    """

    law: ClassVar[str] = "reaction_wheel"
    STATES: ClassVar[tuple[str, ...]] = ("W_motor",)
    MODES: ClassVar[tuple[str, ...]] = (
        "torque_above",
        "torque_below",
        "momentum_limited",
        "braking_above",
        "braking_below",
    )
    GUARDS: ClassVar[tuple[str, ...]] = (
        "torque_margin_above",
        "torque_margin_below",
        "momentum_margin",
        "error_margin_above",
        "error_margin_below",
    )
    SWITCHES: ClassVar[tuple[Switch, ...]] = (
        Switch(guard=0, mode=0, on="wheel_torque_limit", off="wheel_torque_free"),
        Switch(guard=1, mode=1, on="wheel_torque_limit", off="wheel_torque_free"),
        Switch(guard=2, mode=2, on="wheel_momentum_limit", off="wheel_momentum_free"),
        Switch(guard=3, mode=3, on="wheel_braking_curve", off="wheel_linear"),
        Switch(guard=4, mode=4, on="wheel_braking_curve", off="wheel_linear"),
    )  # fmt: skip
    BOOKS: ClassVar[tuple[Book, ...]] = (
        Book(
            name="W_motor", domain="physical", kind="work", source="W_motor", rate="P_motor",
            label="wheel motor", element="wheel motor", port=True,
        ),
    )  # fmt: skip

    torque_max: float = 45.0
    """The motor's largest torque tau_max, N m (the CMG 15-45S's 45 N m, assumed)."""
    momentum_max: float = 15.0
    """The rotor's largest momentum h_max = J_r omega_max, N m s (the CMG 15-45S's 15 N m s,
    assumed)."""
    bandwidth: float = 60.0
    """The base angle loop's natural frequency omega_n, rad/s."""
    damping: float = 2.0
    """Its damping ratio zeta, dimensionless, at least 1/sqrt(2): the braking curve then asks
    the share alpha = 1 / (2 zeta^2) <= 1 of the torque limit (module docstring)."""

    def __post_init__(self):
        AttitudeParams.__post_init__(self)
        _check(
            self,
            {
                "torque_max": POSITIVE,
                "momentum_max": POSITIVE,
                "bandwidth": POSITIVE,
                "damping": {"low": math.sqrt(0.5)},
            },
        )

    def gains(self, robot: dy.Robot, q0: np.ndarray) -> tuple[float, float, float]:
        """``(I_0, K_p, K_d)``: kg m^2, N m/rad, N m s/rad (module docstring)."""
        inertia = base_inertia(robot, q0, self.joint)
        w = self.bandwidth
        return inertia, inertia * w * w, 2.0 * self.damping * w * inertia

    def kernel(self, robot: dy.Robot, q0: np.ndarray, phi0: float):
        _, K_p, K_d = self.gains(robot, q0)
        return load("_attitude").AttitudeBlock(
            nv=robot.nv, joint=rotor_joint(robot, self.joint), law=1,
            J_r=_spin(robot, self.joint), phi0=phi0, K_p=K_p, K_d=K_d,
            tau_max=self.torque_max, h_max=self.momentum_max,
        )  # fmt: skip


#: The attitude laws a scenario can choose (``[attitude] law = ...``), by name.
ATTITUDE_LAWS: Mapping[str, type[AttitudeParams]] = Registry(
    "attitude",
    {cls.law: cls for cls in (NoAttitudeParams, ReactionWheelParams)},
    AttitudeParams,
)


def _check(params, rules: dict[str, dict]) -> None:
    """Each numeric field of ``rules`` (:func:`ffdock.errors.check_number`'s keywords)."""
    for name, rule in rules.items():
        check_number(f"{type(params).__name__}.{name}", getattr(params, name), **rule)


def rotor_joint(robot: dy.Robot, joint: str) -> int:
    """The velocity index of ``robot``'s joint ``joint``, the wheel's; raises
    :class:`~ffdock.errors.InputError` if it has none or it moves a tip."""
    model = robot.model
    if not model.existJointName(joint):
        raise InputError(
            "attitude.joint",
            f"names {joint!r}, which the robot has not",
            f"expected one of its joints {list(robot.joint_names)}",
        )
    jid = model.getJointId(joint)
    index = int(model.idx_vs[jid])
    rotor = model.inertias[jid]
    if (
        any(index in dofs for dofs in robot.arm_dofs)
        or model.parents[jid] != 1
        or model.joints[jid].shortname() != "JointModelRZ"
        or float(np.abs(rotor.lever[:2]).max()) > 1e-12
    ):
        raise InputError(
            "attitude.joint",
            f"names {joint!r}, which is not a rotor on the base",
            "expected a revolute joint about z on the base, moving no tip, its body's centre "
            "of mass on its axis",
        )
    return index


def has_rotor(robot: dy.Robot, params: AttitudeParams) -> bool:
    """Whether ``robot`` has the wheel ``params`` names (a joint of that name)."""
    return robot.model.existJointName(params.joint)


def _spin(robot: dy.Robot, joint: str) -> float:
    """The rotor's inertia about its joint's axis, kg m^2, from the model."""
    model = robot.model
    return float(model.inertias[model.getJointId(joint)].inertia[2, 2])


def set_rotor_inertia(robot: dy.Robot, joint: str, inertia: float) -> None:
    """Give ``robot``'s rotor the inertia ``inertia`` (kg m^2) about its spin axis (z), and
    its parent body the difference, so that the base with its rotor locked keeps its
    inertia (``rotor_inertia`` of :class:`AttitudeParams`)."""
    model = robot.model
    jid = model.getJointId(joint)
    rotor, base = model.inertias[jid], model.inertias[model.parents[jid]]
    delta = inertia - float(rotor.inertia[2, 2])
    if float(base.inertia[2, 2]) - delta <= 0.0:
        raise InputError(
            "attitude.rotor_inertia",
            f"got {inertia} kg m^2, more than the base's and its rotor's together",
            "expected a rotor inertia below the base's",
        )
    I_r, I_b = rotor.inertia.copy(), base.inertia.copy()
    I_r[2, 2] += delta
    I_b[2, 2] -= delta
    model.inertias[jid] = pin.Inertia(rotor.mass, rotor.lever, I_r)
    model.inertias[model.parents[jid]] = pin.Inertia(base.mass, base.lever, I_b)


def base_inertia(robot: dy.Robot, q: np.ndarray, joint: str) -> float:
    """The base's inertia about the robot's centre of mass with the arms locked, the rotor's
    spin left out, at Pinocchio's ``q``, kg m^2: the centroidal map's angular row in the base's
    rotation column (``A_G[5, 2]``) less ``J_r``."""
    data = robot.data()
    v = np.zeros(robot.nv)
    pin.ccrba(robot.model, data, np.asarray(q, dtype=float), v)
    return float(data.Ag[5, 2]) - _spin(robot, joint)


def rotor_index(robot, params) -> int | None:
    """The velocity index of the robot's momentum wheel (``[attitude] joint``), None if it has
    none; a law other than ``"none"`` needs one. Sets the rotor's inertia to
    ``[attitude] rotor_inertia`` if that is given (``set_rotor_inertia``). A free-flying
    robot takes no wheel law: one wheel turns a base in space about one of its three axes."""
    if getattr(robot, "floating", False) and params.law != "none":
        raise InputError(
            "attitude.law",
            f"is {params.law!r} on a free-flying robot",
            'expected "none": a robot in space needs three wheels, and ffdock has one (not yet)',
        )
    if not has_rotor(robot, params):
        if params.law != "none":
            raise InputError(
                "attitude.law",
                f"is {params.law!r} on a robot without the joint {params.joint!r}",
                "expected a robot with a momentum wheel (urdf/dual_arm_free_flyer_wheel.urdf) "
                'or law "none"',
            )
        return None
    index = rotor_joint(robot, params.joint)
    if params.rotor_inertia > 0.0:
        set_rotor_inertia(robot, params.joint, params.rotor_inertia)
    return index
