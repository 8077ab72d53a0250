"""The docking system's parts in space: the grasp geometry, the object and the path of a run
whose arms move their tips in three dimensions (``robot.task_dim == 3``).

:class:`ffdock.system.DockingSystem` builds a run in space from the same list of parts as in
the plane, each in three dimensions: the contacts on plane faces
(:class:`ffdock._contact3.ContactBlock3`), the object a rigid body in space
(:class:`ffdock._system.ObjectBlock` of a :class:`ffdock._object3.RigidBody3`, :mod:`ffdock.body3`), the path in space
(:mod:`ffdock._paths3`); the sensors, the force-limit laws and the controllers are the
plane's, on signals of three entries per arm.

The grasp geometry at ``t = 0`` is the plane's (:mod:`ffdock.system`) in three dimensions:
the object is centred at the centroid of the tips, its x-axis along the outward normal of the
first arm's face (the **grip axis** of a two-arm grasp), its z-axis the world's z made
perpendicular to it (the world's y where the grip axis is within 25 deg of z); each arm
presses a plane face through its tip whose outward normal points from the centre to that
tip. Two point contacts exert no torque about the line that joins them: a two-arm grasp
holds a body whose grip axis is a principal axis of inertia without a torque about it, and
:meth:`ffdock._paths3.WaypointPath3.grip_axis_warning` warns when a path turns the object
about that axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._ext import load
from .errors import InputError
from .grasp import Squeeze

_contact3 = load("_contact3")

__all__ = [
    "OBJECT3_STATES",
    "PathInSpace",
    "from_the_centre",
    "grasp_geometry",
    "path_in_space",
    "squeeze_set_points",
    "twist_in_space",
]

#: The object's block of the state in space: its centre (m), its rotation vector, the
#: centre's velocity (m/s) and its angular velocity (rad/s), world (:mod:`ffdock._object3`).
OBJECT3_STATES = (
    "x", "y", "z", "theta_x", "theta_y", "theta_z",
    "v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z",
)  # fmt: skip


def grasp_geometry(tips: np.ndarray, names, gaps=None):
    """The object's pose ``(p, theta)`` (6,) at ``t = 0``, each arm's face
    (:class:`ffdock._contact3.Face3`, in the object's frame; ``gaps`` (n_arms,) m further
    in along its normal) and each arm's squeeze direction (n_arms, 3), world (module
    docstring)."""
    centre, normals, _ = from_the_centre(tips, names)
    arms = np.asarray(tips, dtype=float) - centre
    x_b = normals[0]
    up = np.array([0.0, 1.0, 0.0]) if abs(x_b[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
    z_b = up - (up @ x_b) * x_b
    z_b /= np.linalg.norm(z_b)
    R = np.column_stack([x_b, np.cross(z_b, x_b), z_b])
    gaps = np.zeros(len(tips)) if gaps is None else np.asarray(gaps, dtype=float)
    faces = tuple(
        _contact3.Face3(R.T @ n, R.T @ (arm - g * n))
        for n, arm, g in zip(normals, arms, gaps, strict=True)
    )
    return np.r_[centre, pin.log3(R)], faces, -normals


def from_the_centre(tips, names):
    """The tips' centroid, each tip's unit direction from it and its distance (m), in the
    plane or in space: the grasp geometry's (``(d,), (n_arms, d), (n_arms,)``); one line
    naming ``initial.joints_deg`` for a tip at the centroid (it would have no face)."""
    tips = np.asarray(tips, dtype=float)
    centre = tips.mean(axis=0)
    arms = tips - centre
    reach = np.linalg.norm(arms, axis=1)
    for name, r in zip(names, reach, strict=True):
        if r < 1e-6:
            raise InputError(
                "initial.joints_deg",
                f"puts tip {name!r} at the centre of the tips",
                "expected the tips apart, each touching its own face of the object",
            )
    return centre, arms / reach[:, None], reach


def squeeze_set_points(normals, points, centre, F_lim: float) -> Squeeze:
    """The grasp in space: equal set-points ``F_lim`` when the normal forces balance (the
    wrench ``G F`` on the object, ``G_k = (-n_k, (p_k - c) x (-n_k))``, is zero), as two
    opposite faces do; refused otherwise (the plane's :func:`ffdock.grasp.squeeze_set_points`
    rescales an unbalanced squeeze, not yet in space)."""
    normals, points = np.asarray(normals, dtype=float), np.asarray(points, dtype=float)
    r = points - np.asarray(centre, dtype=float)[:3]
    G = np.vstack([-normals.T, np.cross(r, -normals).T])
    equal = np.full(normals.shape[0], float(F_lim))
    residual = float(np.abs(G @ equal).max())
    if residual > 1e-9 * F_lim:
        raise InputError(
            "initial.joints_deg",
            f"puts the tips where equal squeezes leave a wrench of {residual:.3g} N (or N m) "
            "on the object",
            "expected tips on opposite faces in space (two tips facing each other along one line)",
        )
    from scipy.linalg import null_space

    return Squeeze(equal, True, (), null_space(G, rcond=1e-9), 0.0, G)


def twist_in_space(obj) -> np.ndarray:
    """``[object] twist0`` as the twist in space ``(v, omega)`` (6,), world: three entries
    are the plane's ``(v_x, v_y, omega_z)``."""
    t = np.asarray(obj.twist0, dtype=float)
    return t if t.size == 6 else np.array([t[0], t[1], 0.0, 0.0, 0.0, t[2]])


@dataclass(frozen=True, slots=True)
class PathInSpace:
    """The scenario's path law posed in space: its parameters, and its part's state and what
    the part copies into it when docking begins (the waypoints' anchor: the object's pose in
    space, its centre and rotation vector)."""

    params: object
    """The scenario's ``[path]`` (:mod:`ffdock.paths`)."""
    STATES: tuple[str, ...] = ()
    COPIES: tuple[tuple[str, str, str], ...] = ()

    @property
    def law(self) -> str:
        return self.params.law


def path_in_space(path) -> PathInSpace:
    """The layout of the path part of a run in space (:class:`PathInSpace`)."""
    if not path.STATES:
        return PathInSpace(path)
    names = OBJECT3_STATES[:6]
    return PathInSpace(
        path,
        tuple(f"anchor_{n}" for n in names),
        tuple((f"anchor_{n}", "object", n) for n in names),
    )
