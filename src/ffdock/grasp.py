"""The floating object and the tip-object contact (MODEL.md section 2).

The object is a free planar rigid body (mass M_b, inertia I_b) with two parallel
faces a distance ``width`` apart along its x-axis; arm 0 presses on the ``+x``
face, arm 1 on the ``-x`` face. Each contact has

- a **normal** gripper part: compression ``delta = width/2 - (p_tip - p_obj) . n``
  with ``n`` the face's outward normal, force ``F = K_g delta + R_g delta_dot``
  pushing the tip out along ``n`` while in contact, never pulling;
- a **tangential** soft pad: ``F_t = -(K_p s + R_p s_dot)`` along the face
  tangent ``t = z x n``, with ``s`` the tip's offset from the face centre (the
  initial contact point), active while in contact.

The force ``F n + F_t t`` acts on the tip and its opposite on the object, both at
the tip point, so robot plus object conserve momentum exactly. The controller
never reads anything here. These are pure functions of positions and
velocities; which contacts are *in contact* is a mode that the simulator holds
between solver events (see :func:`contact_switch`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .errors import NONNEGATIVE, POSITIVE, check_fields

__all__ = [
    "Contact",
    "ContactParams",
    "ObjectParams",
    "contact_force",
    "contact_switch",
    "object_acceleration",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class ObjectParams:
    """The floating body to be grasped (Table II). Only the simulator reads it."""

    mass: float = 10.0
    """Floating body mass M_b, kg (Table II, "Floating body mass")."""
    inertia: float = 1.0
    """Floating body inertia I_b about its centre of mass, kg m^2 (Table II, "Floating body inertia")."""

    def __post_init__(self):
        check_fields(self, {"mass": POSITIVE, "inertia": POSITIVE})


@dataclass(frozen=True, slots=True, kw_only=True)
class ContactParams:
    """Gripper and pad compliance of each tip-object contact (Table II)."""

    K_g: float = 100.0
    """Gripper stiffness K_g, N/m (Table II, "Gripper stiffness")."""
    R_g: float = 10.0
    """Gripper damping R_g, N s/m (Table II, "Gripper damping")."""
    K_p: float = 1000.0
    """Pad stiffness K_p, N/m (Table II, "Pad stiffness")."""
    R_p: float = 100.0
    """Pad damping R_p, N s/m (Table II, "Pad damping")."""
    crush_limit: float = 60.0
    """Normal force above which the object is flagged as crushed, N (not in the paper; diagnostic only)."""

    def __post_init__(self):
        check_fields(
            self,
            {
                "K_g": POSITIVE,
                "R_g": NONNEGATIVE,
                "K_p": POSITIVE,
                "R_p": NONNEGATIVE,
                "crush_limit": POSITIVE,
            },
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
    """Gripper compression delta (negative: the tip is off the face)."""
    compression_rate: float
    """d(delta)/dt, m/s."""
    slip: float
    """Tangential offset s of the tip from the face centre."""
    switch: float
    """:func:`contact_switch` value, N: in contact where > 0."""

    @property
    def friction_ratio(self) -> float:
        """|F_t| / F: the friction coefficient a friction grasp would need (nan without force)."""
        return abs(self.tangential) / self.normal if self.normal > 0 else math.nan


def contact_switch(params: ContactParams, delta: float, delta_dot: float) -> float:
    """Where a contact is active: ``min(K_g delta, K_g delta + R_g delta_dot)`` > 0 (N).

    Both the compression and the spring-damper force must be positive; this
    continuous function crosses zero at every change, so a solver event can
    stop on it.
    """
    spring = params.K_g * delta
    return min(spring, spring + params.R_g * delta_dot)


def contact_force(
    params: ContactParams,
    tip: tuple[np.ndarray, np.ndarray],
    body: tuple[np.ndarray, np.ndarray],
    half_width: float,
    side: int,
    active: bool | None = None,
) -> Contact:
    """Contact force between a tip and a face of the object.

    Parameters
    ----------
    params : ContactParams
    tip : (position, velocity)
        Tip position (2,) m and velocity (2,) m/s, world frame.
    body : (pose, twist)
        Object pose ``(x, y, phi)`` and its rate ``(x_dot, y_dot, phi_dot)``, world frame.
    half_width : float
        Half the uncompressed width of the object, m.
    side : {+1, -1}
        Which face: ``+1`` the face at ``+half_width`` on the object's x-axis.
    active : bool, optional
        Contact mode held by a simulator between events. ``None``: decide from
        the state (active where :func:`contact_switch` > 0).

    Returns
    -------
    Contact
    """
    (px, py), (vx, vy) = tip[0], tip[1]
    (ox, oy, phi), (ovx, ovy, omega) = body[0], body[1]
    nx, ny = side * math.cos(phi), side * math.sin(phi)
    fx, fy, *rest = _contact_terms(
        params, px, py, vx, vy, ox, oy, nx, ny, ovx, ovy, omega, half_width, active
    )
    return Contact(np.array([fx, fy]), *rest)


def _contact_terms(
    params, px, py, vx, vy, ox, oy, nx, ny, ovx, ovy, omega, half_width, active,
    minimum=min, maximum=max,
):  # fmt: skip
    """The arithmetic of :func:`contact_force`, unpacked; ``(nx, ny)`` is the face's normal.

    On floats it is what the simulator's right-hand side calls; with array
    arguments and NumPy's ``minimum`` and ``maximum`` it evaluates many samples
    at once (``active`` must then be given, one bool for all of them).

    Returns
    -------
    tuple of float or numpy.ndarray
        ``(force_x, force_y)`` on the tip, then the other fields of
        :class:`Contact` in order: normal, tangential, compression,
        compression_rate, slip, switch.
    """
    tx, ty = -ny, nx
    rx, ry = px - ox, py - oy
    wx, wy = vx - ovx, vy - ovy  # tip velocity relative to the object's centre
    r_n, r_t = rx * nx + ry * ny, rx * tx + ry * ty
    delta = half_width - r_n
    delta_dot = -(wx * nx + wy * ny) - omega * r_t  # d/dt n = omega t
    s_dot = (wx * tx + wy * ty) - omega * r_n  # d/dt t = -omega n
    spring, damped = params.K_g * delta, params.K_g * delta + params.R_g * delta_dot
    switch = minimum(spring, damped)  # contact_switch
    if active is None:
        active = switch > 0
    if active:
        normal = maximum(0.0, damped)
        tangential = -(params.K_p * r_t + params.R_p * s_dot)
    else:
        normal = tangential = 0.0
    fx, fy = normal * nx + tangential * tx, normal * ny + tangential * ty
    return fx, fy, normal, tangential, delta, delta_dot, r_t, switch


def object_acceleration(
    params: ObjectParams, pose: np.ndarray, tips: np.ndarray, tip_forces: np.ndarray
) -> np.ndarray:
    """Acceleration ``(x_ddot, y_ddot, phi_ddot)`` of the object under the reactions of the tip forces.

    Parameters
    ----------
    pose : numpy.ndarray
        Object pose ``(x, y, phi)``.
    tips : numpy.ndarray
        Tip positions (n, 2), where the forces act.
    tip_forces : numpy.ndarray
        Forces on the tips (n, 2); the object receives their opposites.
    """
    tips, tip_forces = np.asarray(tips, dtype=float), np.asarray(tip_forces, dtype=float)
    return np.array(
        _object_acceleration_terms(
            params, pose[0], pose[1], tips.reshape(-1).tolist(), tip_forces.reshape(-1).tolist()
        )
    )


def _object_acceleration_terms(params, ox, oy, tips, tip_forces):
    """:func:`object_acceleration` on floats: ``tips`` and ``tip_forces`` are flat lists ``[x0, y0, x1, ...]``."""
    fx = fy = torque = 0.0
    for i in range(0, len(tips), 2):
        f_x, f_y = tip_forces[i], tip_forces[i + 1]
        fx, fy = fx - f_x, fy - f_y
        torque -= (tips[i] - ox) * f_y - (tips[i + 1] - oy) * f_x
    return fx / params.mass, fy / params.mass, torque / params.inertia
