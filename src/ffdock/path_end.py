"""How far the object ends from the end of its docking path (``summary.json``'s ``path_end_error``).

The path's last pose is the object's pose its references imply at the run's end: every path
law carries the tips' references as one rigid body from the start of docking (``t0``) on
(:mod:`ffdock.paths`: the paper's half circle translates them, the waypoints' spline carries
them with the object's reference pose, the intercept's half circle is the paper's). The
rigid motion that takes the tips' references at ``t0`` to those at the run's last sample
(scipy's ``Rotation.align_vectors``, the least-squares rotation of the tips about their
centroid with the plane's normal held, and the centroid's displacement) applied to the
object's pose at ``t0`` (the waypoints' anchor) is that pose: for the waypoints law the last
waypoint, for the paper's the object's pose at ``t0`` moved by the half circle. After
``t_end`` (a run with ``trajectory.hold``) the references rest, so the pose is the path's end.
With one arm the rotation is not seen and taken as none (as the paper's and the intercept's
paths, which do not turn the object).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .result import Result

__all__ = ["path_end_error", "path_end_pose", "path_end_pose_in_space"]


def _docking_start(result: Result) -> int | None:
    """The first sample at or after ``trajectory.t0``; None for a run that failed or ended
    before the path did (``trajectory.t_end``)."""
    tr, t = result.scenario.trajectory, result.t
    if result.status != "ok" or not t.size or t[-1] < tr.t_end * (1 - 1e-12):
        return None
    return int(np.searchsorted(t, tr.t0))


def path_end_pose(result: Result) -> np.ndarray | None:
    """The object's pose ``(x, y, phi)`` (m, m, rad, world) the tips' references imply at
    ``result``'s last sample (module docstring); None for a run that failed or ended before
    the path did (``trajectory.t_end``).

    ``t0`` is read at the first sample at or after ``trajectory.t0`` (the sample grid holds it
    in the shipped scenarios).
    """
    from scipy.spatial.transform import Rotation

    i0 = _docking_start(result)
    if i0 is None:
        return None
    start, end = result.tip_ref[i0, :, :2], result.tip_ref[-1, :, :2]  # (n_arms, 2): the plane
    c0, c1 = start.mean(axis=0), end.mean(axis=0)
    rotation = Rotation.identity()
    if start.shape[0] > 1:  # the plane's normal pins the axis (two tips span one line)
        a = np.vstack([np.column_stack([start - c0, np.zeros(len(start))]), [0.0, 0.0, 1.0]])
        b = np.vstack([np.column_stack([end - c1, np.zeros(len(end))]), [0.0, 0.0, 1.0]])
        rotation, _ = Rotation.align_vectors(b, a)
    turn = float(rotation.as_rotvec()[2])
    obj0 = result.obj[i0]
    centre = c1 + rotation.apply([*(obj0[:2] - c0), 0.0])[:2]
    return np.array([centre[0], centre[1], obj0[2] + turn])


def path_end_pose_in_space(result: Result) -> tuple[np.ndarray, np.ndarray] | None:
    """The path's last pose in space, ``(position (3,), rotation matrix (3, 3))``, world, for
    a path posed in space (its ``posed_in_space``, :mod:`ffdock.paths`): the last waypoint, or for the half circle the
    object's pose at ``t0`` moved by the tips' references' mean displacement from ``t0`` (the
    half circle translates the object); None where :func:`path_end_pose` is."""
    import pinocchio as pin

    path, i0 = result.scenario.path, _docking_start(result)
    if i0 is None:
        return None
    if getattr(path, "poses", ()):
        last = np.asarray(path.poses[-1], dtype=float)
        return last[:3], pin.exp3(np.radians(last[3:]))
    shift = result.tip_ref[-1].mean(axis=0) - result.tip_ref[i0].mean(axis=0)
    return result.obj_pose[i0, :3] + shift, _matrix(result.obj_pose[i0])


def _matrix(pose: np.ndarray) -> np.ndarray:
    """The rotation matrix of a pose ``(p, quaternion x y z w)`` (7,)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(pose[3:]).as_matrix()


def path_end_error(result: Result) -> dict[str, float] | None:
    """``{"position_m", "angle_deg"}``: the object's distance (in the plane) from the path's
    last pose (:func:`path_end_pose`) at the run's end, and its angle less the pose's,
    wrapped to [-180, 180) degrees; None where :func:`path_end_pose` is. For a path posed in
    space (its ``posed_in_space``) the distance in space from :func:`path_end_pose_in_space` and the
    angle of the rotation between the two orientations, ``|log(R R_end^T)|`` (>= 0)."""
    if getattr(result.scenario.path, "posed_in_space", False) and result.obj_pose is not None:
        import pinocchio as pin

        end = path_end_pose_in_space(result)
        if end is None:
            return None
        final = result.obj_pose[-1]
        turn = pin.log3(_matrix(final) @ end[1].T)
        return {
            "position_m": float(np.linalg.norm(final[:3] - end[0])),
            "angle_deg": math.degrees(float(np.linalg.norm(turn))),
        }
    pose = path_end_pose(result)
    if pose is None:
        return None
    final = result.obj[-1]
    turn = math.degrees(float(final[2] - pose[2]))
    return {
        "position_m": float(np.hypot(*(final[:2] - pose[:2]))),
        "angle_deg": (turn + 180.0) % 360.0 - 180.0,
    }
