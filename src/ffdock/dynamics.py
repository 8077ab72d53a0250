"""Exact free-floating kinematics and dynamics of a space robot, through Pinocchio.

A :class:`Robot` holds the ``pin.Model`` (``robot.model``) and what ffdock needs
to know about it (which frames are the arm tips, which velocity indices belong
to the free root and to each arm). It holds no ``pin.Data``: every function
takes one, so that each simulation owns its own and nothing is shared.

Coordinates
-----------
Three sets of coordinates appear, and every function says which it takes:

``q`` (``model.nq``)
    Pinocchio's configuration. For the planar root: ``(x, y, cos phi, sin phi)``
    followed by the joint angles in Pinocchio's joint order (``robot.joint_names``).
    For the free-flying root (``floating``): ``(x, y, z)`` and the unit quaternion
    ``(q_x, q_y, q_z, q_w)``, then the joint angles.
``qm`` (``model.nv``), the *paper's coordinates*
    Minimal coordinates: the base centre of mass ``(X_CM, Y_CM)`` and angle
    ``phi`` in the world frame, then the joint angles (same order). This is the
    configuration that the integrator carries. For the free-flying root: ``(x, y, z)``
    and the rotation vector ``theta`` of the base's orientation in the world,
    ``R = exp([theta]x)``; the plane's ``(x, y, phi)`` is ``(x, y, 0, 0, 0, phi)``.
``v`` (``model.nv``)
    Pinocchio's velocity. For the planar and the free-flying roots the first three (six)
    entries are the base's linear and angular velocity **in the base frame**.
``xi`` (``model.nv``), the *paper's generalised velocity*
    ``(X_CM dot, Y_CM dot, phi dot, theta dot...)`` with the base velocity in the
    world frame: ``xi = d(qm)/dt``. The two are related by ``v = T(phi) xi``,
    :func:`velocity_map`.

All positions are in metres, angles in radians, forces in newtons, in the
world (inertial) frame ``{A}`` of the paper unless stated.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ._data import data_path
from ._urdf_checks import check_inertia, check_urdf_text, out_of_plane
from .errors import InputError, ModelError, check_finite_array

__all__ = [
    "INERTIA_RTOL",
    "Robot",
    "center_of_mass",
    "configuration",
    "configuration_rate",
    "data_path",
    "forward_dynamics",
    "generalized_jacobian",
    "load_robot",
    "mass_matrix",
    "minimal_coordinates",
    "momentum",
    "momentum_from_data",
    "nonlinear_effects",
    "paper_from_q",
    "q_from_paper",
    "recentre",
    "recentre_rotation",
    "tip_jacobian",
    "tip_jacobian_time_derivative",
    "tip_position",
    "tip_velocity",
    "v_from_world",
    "velocity_map",
    "world_from_v",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_EYE3 = np.eye(3)

#: Root joint types ffdock understands: Pinocchio's short name and the task dimension. A
#: free-flying root's arms are controlled in the base's x-y plane if they move their tips in
#: that plane only, else in three translations (:func:`load_robot`).
_ROOTS = {
    "planar": ("JointModelPlanar", 2),
    "prismatic": ("JointModelPX", 1),
    "floating": ("JointModelFreeFlyer", 2),
}

#: Relative round-off allowed in a body's triangle inequality ``A + B >= C`` of its principal
#: moments, a fraction of ``A + B + C``: far above ``eigvalsh``'s error (about 1e-15) and far
#: below what a mistyped moment breaks it by (the old (19.97, 19.97, 39.95) broke it by 1e-4).
INERTIA_RTOL = 1e-9


@dataclass(frozen=True, eq=False, slots=True)
class Robot:
    """A free-floating robot: the Pinocchio model and its arm bookkeeping.

    Build one with :func:`load_robot`. Use ``robot.model`` for raw Pinocchio
    calls and ``robot.model.createData()`` (or :meth:`data`) for a workspace.

    Attributes
    ----------
    model : pinocchio.Model
        The kinematic tree; joint 1 is the free root.
    source : str
        The URDF it was read from.
    root : str
        ``"planar"`` (x, y, phi), ``"floating"`` (Pinocchio's free flyer: a pose in space) or
        ``"prismatic"`` (x only, the one-DOF model).
    tips : tuple of str
        Names of the tip frames, one per arm, e.g. ``("right_tip", "left_tip")``.
    tip_frames : tuple of int
        Pinocchio frame ids of the tips.
    arm_dofs : tuple of numpy.ndarray
        For each tip, the velocity indices of the joints that move it (root excluded).
    joint_names : tuple of str
        Actuated joints in velocity order (``v[nb:]``).
    nb : int
        Number of root (base) velocity coordinates: 3 planar, 6 floating, 1 prismatic.
    task_dim : int
        Dimension of a tip's task space: 2 planar (x, y), 1 prismatic (x); on a floating root
        2 if every arm moves its tip in the base's x-y plane, else 3 (x, y, z).
    """

    model: pin.Model
    source: str
    root: str
    tips: tuple[str, ...]
    tip_frames: tuple[int, ...]
    arm_dofs: tuple[np.ndarray, ...]
    joint_names: tuple[str, ...]
    nb: int
    task_dim: int

    @property
    def floating(self) -> bool:
        """Whether the root is a free flyer (a pose in space, ``nb = 6``)."""
        return self.root == "floating"

    @property
    def nq(self) -> int:
        """Size of Pinocchio's configuration ``q``."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of the velocity ``v`` (and of ``qm`` and ``xi``)."""
        return self.model.nv

    def data(self) -> pin.Data:
        """A fresh Pinocchio workspace for this model."""
        return self.model.createData()

    def tip_index(self, tip: str | int) -> int:
        """Index into ``tips`` of a tip given by name or index."""
        if isinstance(tip, int | np.integer) and 0 <= tip < len(self.tips):
            return int(tip)
        if tip in self.tips:
            return self.tips.index(tip)
        raise InputError("tip", f"got {tip!r}", f"expected one of {list(self.tips)}")

    def summary(self) -> str:
        """A few lines describing the model (masses, joints, tips)."""
        mass = sum(inertia.mass for inertia in self.model.inertias)
        lines = [
            f"robot {self.model.name!r} from {Path(self.source).name}",
            f"  root: {self.root} ({self.nb} dof), nq = {self.nq}, nv = {self.nv}",
            f"  total mass: {mass:.4g} kg",
            f"  joints: {', '.join(self.joint_names)}",
        ]
        for name, dofs in zip(self.tips, self.arm_dofs, strict=True):
            joints = [self.joint_names[i - self.nb] for i in dofs]
            lines.append(f"  arm {name}: {', '.join(joints)}")
        return "\n".join(lines)


def load_robot(
    path: str | Path | None = None,
    *,
    tips: Sequence[str] | None = None,
    root: str | None = None,
) -> Robot:
    """Load a free-floating robot from a URDF.

    Parameters
    ----------
    path : str or Path, optional
        URDF file. Default: the paper's robot, ``urdf/dual_arm_free_flyer.urdf``
        shipped with ffdock.
    tips : sequence of str, optional
        Names of the arm tip frames, one per arm, in arm order. Default: the
        tree's leaves (the links that are no joint's parent), in the order the
        file declares them.
    root : {"planar", "floating", "prismatic"}, optional
        Expected type of the root joint (from the ``world`` link): ``planar`` for
        the space robot in the plane, ``floating`` (URDF ``type="floating"``, Pinocchio's
        free flyer) for one in space, ``prismatic`` (along x) for the one-DOF model of
        Fig 1. Default: ``planar`` or ``floating``, whichever the file declares.

    Returns
    -------
    Robot

    Raises
    ------
    ModelError
        The file is missing or malformed, the root joint is not of type ``root``,
        a tip frame is missing, a body has no positive mass or inertia, a body's inertia
        is not a rigid body's (not symmetric positive definite, or its principal moments
        break the triangle inequality A + B >= C within :data:`INERTIA_RTOL`), a joint is
        not one-DOF revolute or prismatic, or an arm has fewer joints than its task
        dimension. The message names the file and the item.
    """
    if root is not None and root not in _ROOTS:
        raise InputError("root", f"got {root!r}", f"expected one of {sorted(_ROOTS)}")
    path = Path(path) if path is not None else data_path("urdf", "dual_arm_free_flyer.urdf")
    try:
        if not path.is_file():
            raise ModelError(str(path), "no such file", "expected the path of a URDF file")
        leaves = check_urdf_text(path)
    except OSError as exc:  # unreadable, a name too long, ...
        raise ModelError(
            str(path)[:200],
            f"cannot be read ({exc.strerror or exc})",
            "expected a readable URDF file",
        ) from None
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (ValueError, RuntimeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ModelError(
            str(path), f"Pinocchio cannot read it ({first})", "expected a valid URDF"
        ) from None
    if root is None:
        found = model.joints[1].shortname() if model.njoints > 1 else ""
        root = "floating" if found == _ROOTS["floating"][0] else "planar"
    model.gravity.setZero()  # in orbit: free fall; Pinocchio's default is -9.81 m/s^2 along z
    shortname, task_dim = _ROOTS[root]
    if model.njoints < 2 or model.joints[1].shortname() != shortname:
        found = model.joints[1].shortname() if model.njoints > 1 else "nothing"
        name = model.names[1] if model.njoints > 1 else "-"
        raise ModelError(
            str(path),
            f"root joint {name!r} is {found}",
            f"expected a {root} joint ({shortname}) from the world link",
        )
    for jid in range(2, model.njoints):
        if model.nqs[jid] != 1 or model.nvs[jid] != 1:
            raise ModelError(
                f"{path}: joint {model.names[jid]!r}",
                f"is {model.joints[jid].shortname()}",
                "expected revolute (with limits) or prismatic joints of one degree of freedom",
            )
    for jid in range(1, model.njoints):
        if model.inertias[jid].mass <= 0:
            raise ModelError(
                f"{path}: joint {model.names[jid]!r}",
                "moves a body of zero mass",
                "expected every moving body to have a mass > 0 kg",
            )
        check_inertia(path, model, jid, INERTIA_RTOL)
    nb = model.nvs[1]
    tips = tuple(leaves if tips is None else tips)
    if not tips or len(set(tips)) != len(tips):
        raise ModelError(
            str(path), f"tips {list(tips)}", "expected one or more distinct tip frame names"
        )
    for tip in tips:
        if not model.existFrame(tip):
            links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            raise ModelError(
                str(path),
                f"has no frame named {tip!r}",
                f"expected one of its links {links} (its leaves, the default tips: {list(leaves)})",
            )
    tip_frames = [model.getFrameId(tip) for tip in tips]
    if root == "floating" and out_of_plane(model, tip_frames):
        task_dim = 3  # arms in space: three translations each
    arm_dofs = []
    for tip, fid in zip(tips, tip_frames, strict=True):
        chain = [j for j in model.supports[model.frames[fid].parentJoint] if j >= 2]
        if len(chain) < task_dim:
            raise ModelError(
                f"{path}: arm {tip!r}",
                f"has {len(chain)} joint(s)",
                f"expected at least {task_dim} joints between the base and the tip"
                + (
                    " (an arm that leaves the base's plane moves in 3 translations)"
                    if task_dim == 3
                    else ""
                ),
            )
        arm_dofs.append(np.array([model.idx_vs[j] for j in chain], dtype=int))
    joint_names = tuple(model.names[j] for j in range(2, model.njoints))
    return Robot(
        model=model,
        source=str(path),
        root=root,
        tips=tips,
        tip_frames=tuple(tip_frames),
        arm_dofs=tuple(arm_dofs),
        joint_names=joint_names,
        nb=nb,
        task_dim=task_dim,
    )


# --------------------------------------------------------------------------- coordinates


def configuration(robot: Robot, qm: np.ndarray) -> np.ndarray:
    """Pinocchio's ``q`` (..., nq) from the paper's minimal coordinates ``qm`` (..., nv)."""
    qm = np.asarray(qm, dtype=float)
    if robot.root == "prismatic":
        return qm.copy()
    q = np.empty((*qm.shape[:-1], robot.nq))
    if robot.floating:  # scipy's quaternion is scalar-last, Pinocchio's order
        q[..., 0:3] = qm[..., 0:3]
        theta = np.array(qm[..., 3:6]).reshape(-1, 3)  # a copy: scipy's must be writable
        q[..., 3:7] = Rotation.from_rotvec(theta).as_quat().reshape((*qm.shape[:-1], 4))
        q[..., 7:] = qm[..., 6:]
        return q
    q[..., 0:2] = qm[..., 0:2]
    q[..., 2], q[..., 3] = np.cos(qm[..., 2]), np.sin(qm[..., 2])
    q[..., 4:] = qm[..., 3:]
    return q


def minimal_coordinates(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The paper's ``qm`` (nv,) from Pinocchio's ``q`` (nq,); phi in (-pi, pi], a free-flying
    root's rotation vector of length at most pi."""
    if robot.root == "prismatic":
        return np.array(q, dtype=float)
    qm = np.empty(robot.nv)
    if robot.floating:
        qm[0:3] = q[0:3]
        qm[3:6] = Rotation.from_quat(np.array(q[3:7])).as_rotvec()
        qm[6:] = q[7:]
        return qm
    qm[0:2] = q[0:2]
    qm[2] = np.arctan2(q[3], q[2])
    qm[3:] = q[4:]
    return qm


def recentre(robot: Robot, qm: np.ndarray) -> bool:
    """Re-centre a free-flying root's rotation vector in ``qm`` (nv,) in place; whether it did.

    ``theta`` and ``theta (1 - 2 pi k / |theta|)`` are the same rotation for any whole k; the
    nearest whole ``|theta| / (2 pi)`` leaves at most pi (k = 1 below 3 pi). The state's rate
    ``J_r(theta)^-1 omega`` is regular for ``|theta| < 2 pi``: a piece starts with
    ``|theta| <= pi`` (:func:`ffdock.simulate.simulate` calls this where each piece starts),
    so that the base may turn by up to pi within a piece.
    """
    if not robot.floating:
        return False
    return recentre_rotation(qm[3:6])


def recentre_rotation(theta: np.ndarray) -> bool:
    """Re-centre the rotation vector ``theta`` (3,) in place to length at most pi (the same
    rotation, the nearest whole number of turns taken off, as :func:`recentre` does a
    free-flying root's; a rigid object's in space too); whether it did."""
    a = float(np.linalg.norm(theta))
    if a <= np.pi:
        return False
    theta *= 1.0 - 2.0 * np.pi * round(a / (2.0 * np.pi)) / a
    return True


def q_from_paper(
    robot: Robot, base: Sequence[float], joints: Mapping[str, float] | Sequence[float]
) -> np.ndarray:
    """Pinocchio's ``q`` from the base pose and joint angles.

    Parameters
    ----------
    base : sequence of float
        ``(X_CM, Y_CM, phi)`` in m, m, rad for the planar root; ``(x,)`` for the
        prismatic one. For the free-flying root ``(x, y, z, theta_x, theta_y, theta_z)``
        (m, rotation vector in rad), or the plane's ``(x, y, phi)``: ``(x, y, 0, 0, 0, phi)``.
    joints : mapping or sequence
        Joint angles (rad) or displacements (m), by joint name, or a sequence in
        ``robot.joint_names`` order. A mapping must name every joint.
    """
    if robot.floating and np.shape(base) == (3,):
        base = [base[0], base[1], 0.0, 0.0, 0.0, base[2]]
    base = check_finite_array("base", base, (robot.nb,))
    if isinstance(joints, Mapping):
        unknown = set(joints) - set(robot.joint_names)
        missing = [n for n in robot.joint_names if n not in joints]
        if unknown or missing:
            raise InputError(
                "joints",
                f"unknown {sorted(unknown)}, missing {missing}",
                f"expected exactly the joints {list(robot.joint_names)}",
            )
        joints = [joints[n] for n in robot.joint_names]
    theta = check_finite_array("joints", joints, (robot.nv - robot.nb,))
    return configuration(robot, np.concatenate([base, theta]))


def paper_from_q(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """The base pose and joint angles by name from Pinocchio's ``q``; inverse of :func:`q_from_paper`.

    Returns
    -------
    base : numpy.ndarray
        ``(X_CM, Y_CM, phi)`` in m, m, rad (phi in (-pi, pi]), or ``(x,)`` for the prismatic
        root, or ``(x, y, z, theta)`` for the free-flying one.
    joints : dict
        Joint angle (rad) or displacement (m) by joint name.
    """
    qm = minimal_coordinates(robot, q)
    return qm[: robot.nb], dict(zip(robot.joint_names, qm[robot.nb :].tolist(), strict=True))


def _base_rotation(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The base's rotation from ``q``: R(phi) (2, 2) of a planar root, R (3, 3) of a free flyer."""
    if robot.floating:
        return pin.Quaternion(np.asarray(q[3:7], dtype=float)).toRotationMatrix()
    c, s = q[2], q[3]
    return np.array([[c, -s], [s, c]])


def velocity_map(robot: Robot, q: np.ndarray) -> np.ndarray:
    """T (nv, nv) with ``v = T @ xi``: world-frame base velocity to Pinocchio's base frame.

    ``T = blockdiag(R(phi)^T, 1, I)`` for the planar root; ``blockdiag(R^T, J_r(theta), I)``
    for the free-flying one (``J_r``: Pinocchio's ``Jexp3``, ``theta`` the rotation vector
    of :func:`minimal_coordinates`); the identity otherwise.
    """
    T = np.eye(robot.nv)
    if robot.root == "planar":
        T[0:2, 0:2] = _base_rotation(robot, q).T
    elif robot.floating:
        R = _base_rotation(robot, q)
        T[0:3, 0:3] = R.T
        T[3:6, 3:6] = pin.Jexp3(pin.log3(R))
    return T


def v_from_world(robot: Robot, q: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Pinocchio's ``v`` from the paper's ``xi = (X_CM dot, Y_CM dot, phi dot, theta dot)``
    (a free flyer's: ``d(qm)/dt``, :func:`velocity_map`)."""
    if robot.floating:
        return velocity_map(robot, q) @ np.asarray(xi, dtype=float)
    v = np.array(xi, dtype=float)
    if robot.root == "planar":
        v[0:2] = _base_rotation(robot, q).T @ xi[0:2]
    return v


def world_from_v(robot: Robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The paper's ``xi`` (base velocity in the world frame) from Pinocchio's ``v``."""
    if robot.floating:
        return configuration_rate(robot, minimal_coordinates(robot, q), v)
    xi = np.array(v, dtype=float)
    if robot.root == "planar":
        xi[0:2] = _base_rotation(robot, q) @ v[0:2]
    return xi


def configuration_rate(robot: Robot, qm: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``d(qm)/dt`` (nv,) from minimal coordinates and Pinocchio's ``v``; equals ``xi``.

    A free flyer's position moves at ``R v_linear`` and its rotation vector at
    ``J_r(theta)^-1 omega`` (Pinocchio's ``Jexp3``, solved: any ``|theta| < 2 pi``).
    """
    xi = np.array(v, dtype=float)
    if robot.root == "planar":
        c, s = np.cos(qm[2]), np.sin(qm[2])
        xi[0] = c * v[0] - s * v[1]
        xi[1] = s * v[0] + c * v[1]
    elif robot.floating:
        theta = np.asarray(qm[3:6], dtype=float)
        xi[0:3] = pin.exp3(theta) @ v[0:3]
        xi[3:6] = np.linalg.solve(pin.Jexp3(theta), v[3:6])
    return xi


# --------------------------------------------------------------------------- kinematics


def _rows(robot: Robot) -> slice:
    return slice(0, robot.task_dim)


def tip_position(robot: Robot, data: pin.Data, q: np.ndarray, tip: str | int) -> np.ndarray:
    """Tip position in the world frame, (task_dim,) in m: ``(X_tip, Y_tip)`` of Eqs 3-4."""
    fid = robot.tip_frames[robot.tip_index(tip)]
    pin.forwardKinematics(robot.model, data, q)
    return pin.updateFramePlacement(robot.model, data, fid).translation[_rows(robot)].copy()


def tip_jacobian(
    robot: Robot, data: pin.Data, q: np.ndarray, tip: str | int, *, world: bool = True
) -> np.ndarray:
    """Inertial-frame tip Jacobian (task_dim, nv) in m/(m or rad).

    Parameters
    ----------
    world : bool
        ``True`` (default): with respect to the paper's world-frame generalised
        velocity ``xi``, the form of Eqs 5-6. ``False``: with respect to
        Pinocchio's ``v``.
    """
    fid = robot.tip_frames[robot.tip_index(tip)]
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    J = pin.getFrameJacobian(robot.model, data, fid, _LWA)[_rows(robot)]
    return J @ velocity_map(robot, q) if world else J


def tip_velocity(
    robot: Robot, data: pin.Data, q: np.ndarray, v: np.ndarray, tip: str | int
) -> np.ndarray:
    """Tip velocity in the world frame, (task_dim,) in m/s, from Pinocchio's ``v``."""
    fid = robot.tip_frames[robot.tip_index(tip)]
    pin.forwardKinematics(robot.model, data, q, v)
    motion = pin.getFrameVelocity(robot.model, data, fid, _LWA)  # its views die with it
    return motion.linear[_rows(robot)].copy()


def tip_jacobian_time_derivative(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    tip: str | int,
    *,
    world: bool = True,
) -> np.ndarray:
    """Time derivative of :func:`tip_jacobian`, (task_dim, nv).

    The tip acceleration is ``J @ xi_dot + Jdot @ xi`` (``world=True``) or
    ``J @ v_dot + Jdot @ v`` (``world=False``, Pinocchio's velocity).
    """
    fid = robot.tip_frames[robot.tip_index(tip)]
    pin.computeJointJacobiansTimeVariation(robot.model, data, q, v)
    pin.updateFramePlacements(robot.model, data)
    rows = _rows(robot)
    dJ = pin.getFrameJacobianTimeVariation(robot.model, data, fid, _LWA)[rows]
    if not world or robot.root == "prismatic":
        return dJ
    if robot.floating:
        raise InputError(
            "world", "is True for a free-flying root", "expected world=False (Pinocchio's v)"
        )
    J = pin.getFrameJacobian(robot.model, data, fid, _LWA)[rows]
    T = velocity_map(robot, q)
    dT = np.zeros_like(T)
    c, s, omega = q[2], q[3], v[2]
    dT[0:2, 0:2] = omega * np.array([[-s, c], [-c, -s]])  # d/dt R(phi)^T
    return dJ @ T + J @ dT


# --------------------------------------------------------------------------- dynamics


def mass_matrix(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Joint-space mass matrix M(q) (nv, nv), symmetric, in Pinocchio's coordinates."""
    M = pin.crba(robot.model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def nonlinear_effects(robot: Robot, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Coriolis and centrifugal terms h(q, v) (nv,), so that ``M v_dot + h = tau`` (no gravity)."""
    return pin.nonLinearEffects(robot.model, data, q, v).copy()


def tip_forces_to_generalized(
    robot: Robot, data: pin.Data, q: np.ndarray, tip_forces: np.ndarray
) -> np.ndarray:
    """Generalised force (nv,) of forces (n_tips, task_dim) in N applied at the tip points.

    The forces are in the world frame; the result is ``sum_i J_i(q)^T f_i`` with
    ``J_i`` Pinocchio's local-world-aligned linear tip Jacobian.
    """
    tip_forces = np.asarray(tip_forces, dtype=float).reshape(len(robot.tips), robot.task_dim)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    tau = np.zeros(robot.nv)
    for fid, f in zip(robot.tip_frames, tip_forces, strict=True):
        tau += pin.getFrameJacobian(robot.model, data, fid, _LWA)[_rows(robot)].T @ f
    return tau


def forward_dynamics(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    tau_joints: np.ndarray,
    tip_forces: np.ndarray | None = None,
) -> np.ndarray:
    """Acceleration ``v_dot`` (nv,) of the free-floating robot (Pinocchio's ABA).

    Parameters
    ----------
    tau_joints : numpy.ndarray
        Joint torques (N m) or forces (N), (nv - nb,), in ``robot.joint_names``
        order. The base is unactuated.
    tip_forces : numpy.ndarray, optional
        External forces at the tips, (n_tips, task_dim) in N, world frame.
    """
    tau = np.zeros(robot.nv)
    tau[robot.nb :] = tau_joints
    if tip_forces is not None:
        tau += tip_forces_to_generalized(robot, data, q, tip_forces)
    return pin.aba(robot.model, data, q, v, tau).copy()


def center_of_mass(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Position of the system's centre of mass in the world frame, (3,) in m."""
    return pin.centerOfMass(robot.model, data, q).copy()


def momentum(
    robot: Robot, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Total linear momentum (3,) in kg m/s and angular momentum about the world origin (3,).

    Both in the world frame; for the planar robot the planar parts are
    ``p[:2]`` and ``L[2]`` (kg m^2/s). Computed from Pinocchio's centroidal
    momentum, moved from the centre of mass to the origin.
    """
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    return momentum_from_data(data)


def momentum_from_data(data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
    """``(p, L)`` about the world origin from the centroidal momentum a pass left in ``data``.

    ``computeCentroidalMomentum`` or ``computeAllTerms`` leave it: Pinocchio's ``hg`` is
    expressed at the centre of mass with world axes; the frame at the centre of mass
    acts on it as a force: ``L = L_G + c x p``.
    """
    h = pin.SE3(_EYE3, data.com[0]).act(data.hg)
    return h.linear.copy(), h.angular.copy()


def _root_momentum(robot: Robot, data: pin.Data, p: np.ndarray, L: np.ndarray) -> np.ndarray:
    """World momentum (p, L about origin) as the root joint's generalised momentum (nb,).

    This is ``S^T`` applied to the system's spatial momentum expressed in the
    base frame, i.e. the right-hand side of ``M_bb v_b + M_bm theta_dot``.
    """
    f_world = pin.Force(np.asarray(p, dtype=float), np.asarray(L, dtype=float))
    f_base = data.oMi[1].actInv(f_world)
    return data.joints[1].S.T @ f_base.vector


def generalized_jacobian(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    tip: str | int,
    momentum_world: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalized Jacobian Matrix of the free-floating robot (Umetani and Yoshida).

    Y. Umetani and K. Yoshida, IEEE Transactions on Robotics and Automation 5(3), 1989.

    With total momentum conserved, the base velocity is not free: it follows
    from ``M_bb v_b + M_bm theta_dot = h_b(q, momentum)``. Eliminating it gives

        tip velocity = J_star @ theta_dot + drift,

    with ``J_star = J_m - J_b M_bb^-1 M_bm`` and ``drift = J_b M_bb^-1 h_b``: the tip
    velocity of the base twist ``M_bb^-1 h_b`` the momentum gives with the joints locked.
    It is zero when the momentum is zero, and also when that twist turns the system about
    the tip (SpaceDyn's ``calc_gj`` keeps only ``J_star``).

    Parameters
    ----------
    momentum_world : (p, L), optional
        Total linear momentum (3,) and angular momentum about the world origin
        (3,), as returned by :func:`momentum`. Default: zero (from rest).

    Returns
    -------
    J_star : numpy.ndarray
        (task_dim, nv - nb), with respect to the joint rates in
        ``robot.joint_names`` order.
    drift : numpy.ndarray
        (task_dim,) tip velocity in m/s due to the system's momentum.
    """
    nb = robot.nb
    M = mass_matrix(robot, data, q)
    J = tip_jacobian(robot, data, q, tip, world=False)  # leaves data.oMi at q
    Mbb, Mbm = M[:nb, :nb], M[:nb, nb:]
    Jb, Jm = J[:, :nb], J[:, nb:]
    J_star = Jm - Jb @ np.linalg.solve(Mbb, Mbm)
    if momentum_world is None:
        return J_star, np.zeros(robot.task_dim)
    h_b = _root_momentum(robot, data, *momentum_world)
    return J_star, Jb @ np.linalg.solve(Mbb, h_b)
