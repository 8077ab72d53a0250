"""A docking run as a meshcat scene: the run checked and resampled, drawn once, then keyframed.

What is drawn, by node path under the visualizer's root ``/meshcat``:

- ``robot/visuals/<geometry>``: the robot, by Pinocchio's
  :class:`~pinocchio.visualize.MeshcatVisualizer` from the visual geometry of its URDF;
- ``object``: a green box on the object's pose with one face per contact face of
  :func:`_object_faces`; each pressed face moves in by its arm's compression, so the squeeze
  shows;
- ``paths/actual/<tip>`` (solid, black) and ``paths/reference/<tip>`` (dashed, grey): the tip
  paths over the whole run;
- ``contacts/<tip>/below`` and ``contacts/<tip>/at_limit``: a sphere at each tip in contact,
  of radius ``marker_radius * F / F_lim`` clipped to [0.15, 3] marker radii, gold below
  ``F_lim`` and magenta from ``F_lim`` on;
- ``grid``: grid lines every 0.25 m under the scene (meshcat's own grid and axes are hidden).

The scene lies in the world plane ``z = 0``; a run in space (``result.spatial`` with an
``obj_pose``) draws the object on its pose in space and the tips' paths at their heights. The
camera looks at it from ``+z``, tilted by :data:`_TILT` (:data:`_TILT_SPACE` in space) towards
``-y``, so that world ``+x`` points right and ``+y`` up in the image;
the scene is shifted to put the centre of the run at the page's origin, where meshcat's
orbit controls look.

The ``result`` read here is a :class:`ffdock.simulate.Result` or anything with the same
attributes (time-major arrays, world frame, SI units, ``n`` arms): ``t`` (N,) s; ``q``
(N, nq) Pinocchio configurations; ``tips`` the n tip frame names; ``tip`` and ``tip_ref``
(N, n, 2) actual and reference tip positions x, y, m; ``force`` (N, n) normal contact force,
N; ``compression`` (N, n) gripper compression, m (negative: off the face); ``obj`` (N, 3)
object pose x, y in m, phi in rad; ``F_lim`` force limit, N; ``urdf`` path of the robot's
URDF; and ``faces``, the face each arm presses (:class:`ffdock.grasp.Face`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..dynamics import Robot, load_robot
from ..errors import POSITIVE, InputError, check_finite_array, check_number

# Colours (0xRRGGBB) of what is drawn beside the robot.
_OBJECT_COLOR = 0x3DAA5C  # green
_ACTUAL_COLOR = 0x111111  # actual tip paths, solid
_REFERENCE_COLOR = 0x666666  # reference tip paths, dashed
_GRID_COLOR = 0xC5CAD3  # grid lines, every 0.25 m
_BELOW_LIMIT_COLOR = 0xF2C12E  # contact marker, F < F_lim (gold)
_AT_LIMIT_COLOR = 0xD81B8C  # contact marker, F >= F_lim (magenta)
_BACKGROUND = ([1.0, 1.0, 1.0], [0.86, 0.88, 0.91])  # top, bottom (RGB in [0, 1])

_PATH_Z = 0.05  # m: paths and markers just above the links (half-thickness 0.02 m) and the object
_OBJECT_DEPTH = 0.06  # m: object thickness along z
_DASH = 0.015  # m: dash (and gap) length of the reference paths
_FOV = 30.0  # deg: vertical field of view of the camera (meshcat's default: 75)
_TILT = 12.0  # deg: camera tilt from the vertical, towards -y
_TILT_SPACE = 55.0  # deg: the same for a run in space, so that motion out of the plane shows
_HIDDEN = 1e-4  # scale of a contact marker that is not shown
_MIN_SIZE = 1e-3  # m: the object box is never drawn thinner than this
_CAMERA = "/Cameras/default/rotated/<object>"  # meshcat's default camera


def require_meshcat():
    """Import meshcat, or raise :class:`InputError` naming the extra to install."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
    except ImportError:
        raise InputError(
            "meshcat", "is not installed", "expected `pip install 'ffdock[viz]'`"
        ) from None
    return meshcat


# --------------------------------------------------------------------------- the run


def _object_faces(result: Any) -> tuple:
    """The object's contact faces, ``result.faces``: one per arm in ``result.tips`` order.

    Each has ``normal`` (outward unit normal in the object's frame, 2-tuple) and
    ``offset`` (m, from the object's centre to the face's plane), as
    :class:`ffdock.grasp.Face` has.
    """
    faces = getattr(result, "faces", None)
    if faces is None:
        raise InputError("result", "has no faces", "expected a Result with one Face per arm")
    return tuple(faces)


@dataclass(frozen=True, slots=True)
class _Run:
    """A run's arrays, checked (time-major, world frame, SI; ``n`` arms)."""

    t: np.ndarray  # (N,) s
    q: np.ndarray  # (N, nq)
    tip: np.ndarray  # (N, n, 2) m
    tip_ref: np.ndarray  # (N, n, 2) m
    force: np.ndarray  # (N, n) N
    compression: np.ndarray  # (N, n) m
    obj: np.ndarray  # (N, 3) m, m, rad
    normals: np.ndarray  # (n, 2) outward unit normals of the faces pressed, object frame
    offsets: np.ndarray  # (n,) m
    F_lim: float  # N
    height: np.ndarray  # (N, n, 2) the tips' and their references' z, m (0: a planar run)
    pose: np.ndarray | None = None  # (N, 7) the object's pose in space (p, quaternion x y z w)


_FIELDS = ("t", "q", "tips", "tip", "tip_ref", "force", "compression", "obj", "F_lim")


def _check_result(result: Any, robot: Robot) -> _Run:
    """The run's arrays, checked for presence, shape and finiteness."""
    missing = [name for name in _FIELDS if not hasattr(result, name)]
    if missing:
        raise InputError(
            "result",
            f"has no attribute(s) {missing}",
            f"expected a ffdock.simulate.Result with {list(_FIELDS)}",
        )
    t = np.asarray(result.t, dtype=float)
    if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise InputError("result.t", f"got shape {t.shape}", "expected (N,) finite times, sorted")
    n, arms = t.size, len(robot.tips)
    width = 3 if getattr(result, "spatial", False) else 2  # a run in space: its tips in 3-D
    if tuple(result.tips) != robot.tips:
        raise InputError("result.tips", f"got {tuple(result.tips)}", f"expected {robot.tips}")
    arrays = {
        name: check_finite_array(f"result.{name}", getattr(result, name), shape)
        for name, shape in (
            ("q", (n, robot.nq)),
            ("tip", (n, arms, width)),
            ("tip_ref", (n, arms, width)),
            ("force", (n, arms)),
            ("compression", (n, arms)),
            ("obj", (n, 3)),
        )
    }
    faces = _object_faces(result)
    if len(faces) != arms:
        raise InputError(
            "result.faces", f"has {len(faces)} entries", f"expected {arms}, one per tip"
        )
    normals = np.array(
        [
            check_finite_array(
                f"result.faces[{i}].normal", f.normal, (len(np.atleast_1d(f.normal)),)
            )[:2]  # a face in space: its normal in the object's x-y plane, which is drawn
            for i, f in enumerate(faces)
        ]
    )
    if np.any(np.all(normals == 0.0, axis=1)):  # only a normal's nearest axis and sign are used
        raise InputError("result.faces", f"got normals {normals.tolist()}", "expected nonzero ones")
    offsets = np.array(
        [
            check_number(f"result.faces[{i}].offset", f.offset, **POSITIVE)
            for i, f in enumerate(faces)
        ]
    )
    F_lim = check_number("result.F_lim", result.F_lim, **POSITIVE)
    height = np.zeros((n, arms, 2))
    if width == 3:
        height = np.stack([arrays["tip"][..., 2], arrays["tip_ref"][..., 2]], axis=-1)
    for name in ("tip", "tip_ref"):  # x and y; z in height
        arrays[name] = arrays[name][..., :2]
    pose = None
    if width == 3 and getattr(result, "obj_pose", None) is not None:  # the object in space
        pose = check_finite_array("result.obj_pose", result.obj_pose, (n, 7))
    return _Run(t=t, **arrays, normals=normals, offsets=offsets, F_lim=F_lim, height=height,
                pose=pose)  # fmt: skip


def _object_box(run: _Run, compression: np.ndarray, default_half: float) -> np.ndarray:
    """Corners of the drawn object box in the object's frame: (F, 2, 2) ``[frame, lo/hi, axis]``, m.

    Each face counts on the object axis nearest its normal. Along an axis, a side with
    faces lies at their largest offset, moved in by the deepest compression ``(F, n)`` (m,
    >= 0) on it; a side without one mirrors the other side's offset, and an axis without
    any face extends ``default_half`` either way.
    """
    axis = np.argmax(np.abs(run.normals), axis=1)
    sign = np.sign(run.normals[np.arange(len(axis)), axis])
    box = np.empty((len(compression), 2, 2))
    for j in range(2):
        sides = {}
        for s in (1.0, -1.0):
            on = (axis == j) & (sign == s)
            if on.any():
                sides[s] = (run.offsets[on].max(), compression[:, on].max(axis=1))
        if not sides:
            sides = {1.0: (default_half, 0.0), -1.0: (default_half, 0.0)}
        for s in (1.0, -1.0):
            if s not in sides:  # no face on this side: the other side's offset, unpressed
                sides[s] = (sides[-s][0], 0.0)
        (plus, plus_press), (minus, minus_press) = sides[1.0], sides[-1.0]
        box[:, 1, j] = plus - plus_press
        box[:, 0, j] = minus_press - minus
        thin = box[:, 1, j] - box[:, 0, j] < _MIN_SIZE
        middle = (box[thin, 1, j] + box[thin, 0, j]) / 2
        box[thin, 0, j], box[thin, 1, j] = middle - _MIN_SIZE / 2, middle + _MIN_SIZE / 2
    return box


@dataclass(frozen=True, slots=True)
class _Frames:
    """The run sampled at the display rate: frame ``k`` shows time ``t[k]`` (s)."""

    t: np.ndarray  # (F,) s
    q: np.ndarray  # (F, nq)
    tip: np.ndarray  # (F, n, 2) m
    force: np.ndarray  # (F, n) N
    obj: np.ndarray  # (F, 3) m, m, rad
    box: np.ndarray  # (F, 2, 2) object box corners, see _object_box
    rest: np.ndarray  # (2, 2) the same without compression
    height: np.ndarray  # (F, n, 2) the tips' and references' z, m
    pose: np.ndarray | None  # (F, 7) the object's pose in space, or None


def _frame_times(t: np.ndarray, fps: float) -> np.ndarray:
    """``t[0] + k / fps`` over the run, plus ``t[-1]`` when that is off the grid (s)."""
    duration = float(t[-1] - t[0])
    times = t[0] + np.arange(int(math.floor(duration * fps + 1e-9)) + 1) / fps
    if t[-1] - times[-1] > 1e-9:
        times = np.append(times, t[-1])
    return times


def _resample(run: _Run, model: pin.Model, fps: float, object_height: float) -> _Frames:
    """Sample the run at ``fps`` frames per second (s^-1), linearly between its samples.

    Configurations are interpolated on their manifold (``pin.interpolate``), the rest
    component-wise.
    """
    t, times = run.t, _frame_times(run.t, fps)
    lo = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 1)
    hi = np.minimum(lo + 1, t.size - 1)
    dt = t[hi] - t[lo]
    u = np.where(dt > 0, (times - t[lo]) / np.where(dt > 0, dt, 1.0), 0.0).clip(0.0, 1.0)

    def lerp(arr: np.ndarray) -> np.ndarray:
        w = u.reshape(-1, *[1] * (arr.ndim - 1))
        return arr[lo] + w * (arr[hi] - arr[lo])

    q = np.array(
        [
            pin.interpolate(model, run.q[a], run.q[b], float(w))
            for a, b, w in zip(lo, hi, u, strict=True)
        ]
    )
    compression = np.maximum(lerp(run.compression), 0.0)
    return _Frames(
        t=times,
        q=q,
        tip=lerp(run.tip),
        force=lerp(run.force),
        obj=lerp(run.obj),
        box=_object_box(run, compression, object_height / 2),
        rest=_object_box(run, np.zeros_like(compression[:1]), object_height / 2)[0],
        height=lerp(run.height),
        pose=None if run.pose is None else lerp(run.pose),
    )


# --------------------------------------------------------------------------- geometry helpers


def _placement(pose: np.ndarray) -> np.ndarray:
    """4x4 pose in the world frame of a position (m) and a quaternion ``x, y, z, w`` (7,),
    normalised here (a quaternion interpolated between samples)."""
    T = np.eye(4)
    T[0:3, 0:3] = pin.Quaternion(*np.roll(pose[3:] / np.linalg.norm(pose[3:]), 1)).matrix()
    T[0:3, 3] = pose[:3]
    return T


def _homogeneous(x: float, y: float, phi: float, z: float = 0.0) -> np.ndarray:
    """4x4 pose in the world frame: translation (x, y, z) m, rotation phi rad about z."""
    c, s = math.cos(phi), math.sin(phi)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    T[0:3, 3] = (x, y, z)
    return T


def _dashes(xy: np.ndarray, dash: float, z: np.ndarray | None = None) -> np.ndarray | None:
    """Vertices (3, 2m) of dashes along a path ``xy`` (M, 2) m at heights ``z`` (M,) m
    (0 by default), for meshcat LineSegments."""
    z = np.zeros(len(xy)) if z is None else z
    steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    if arc[-1] < 2 * dash:
        return None
    keep = np.concatenate([[True], steps > 0])  # np.interp wants increasing abscissae
    arc, xy, z = arc[keep], xy[keep], z[keep]
    s = np.linspace(0.0, arc[-1], int(arc[-1] / dash) + 1)
    s = s[: 2 * (len(s) // 2)]  # whole dashes only
    pts = np.column_stack([np.interp(s, arc, xy[:, 0]), np.interp(s, arc, xy[:, 1])])
    return np.vstack([pts.T, np.interp(s, arc, z) + _PATH_Z]).astype(np.float32)


def _polyline(xy: np.ndarray, max_points: int = 2000, z: np.ndarray | None = None) -> np.ndarray:
    """Vertices (3, M) of a path ``xy`` (N, 2) m at heights ``z`` (N,) m (0 by default), at
    most ``max_points``, for meshcat Line."""
    z = np.zeros(len(xy)) if z is None else z
    if len(xy) > max_points:
        idx = np.unique(np.linspace(0, len(xy) - 1, max_points).round().astype(int))
        xy, z = xy[idx], z[idx]
    return np.vstack([xy.T, z + _PATH_Z]).astype(np.float32)


# --------------------------------------------------------------------------- the scene


class Scene:
    """One run as a meshcat scene: :meth:`draw` it on a visualizer, then :meth:`animation`.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run (see the module docstring for the attributes read).
    robot : Robot, optional
        The robot that ran; default ``load_robot(result.urdf, tips=result.tips)``.
    fps : float
        Frames per second of the animation (frame ``k`` shows time ``t[0] + k / fps``), s^-1.
    object_height : float
        Drawn size of the object along an object axis that no contact face lies on, m.
    marker_radius : float
        Radius of a contact marker at ``F = F_lim``, m (it scales with ``F / F_lim``).

    Raises
    ------
    InputError
        meshcat is not installed, a parameter is out of range, or ``result`` is malformed.
    """

    def __init__(
        self,
        result: Any,
        *,
        robot: Robot | None = None,
        fps: float = 30,
        object_height: float = 0.3,
        marker_radius: float = 0.04,
    ) -> None:
        require_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.fps = check_number("fps", fps, **POSITIVE)
        self.object_height = check_number("object_height", object_height, **POSITIVE)
        self.marker_radius = check_number("marker_radius", marker_radius, **POSITIVE)
        if robot is None:
            missing = [name for name in ("urdf", "tips") if not hasattr(result, name)]
            if missing:
                raise InputError(
                    "result", f"has no attribute(s) {missing}", "expected them, or robot="
                )
            robot = load_robot(result.urdf, tips=tuple(result.tips))
        self.robot = robot
        self.run = _check_result(result, robot)
        self.frames = _resample(self.run, robot.model, self.fps, self.object_height)
        visual_model = pin.buildGeomFromUrdf(robot.model, robot.source, pin.GeometryType.VISUAL)
        #: Pinocchio's visualizer of the robot; its viewer is set by :meth:`draw`.
        self.viz = MeshcatVisualizer(robot.model, None, visual_model)
        self._placed: list[list[np.ndarray]] | None = None  # by _placements

    # ---- drawing (once)

    def draw(self, vis) -> None:
        """Draw everything on ``vis`` at the first frame.

        ``vis`` is a ``meshcat.Visualizer`` at meshcat's root path ``/meshcat``, on any
        window (it is handed to Pinocchio's visualizer as its viewer).
        """
        import meshcat.geometry as mg

        viz = self.viz
        viz.initViewer(viewer=vis)
        viz.loadViewerModel(rootNodeName="robot")
        viz.setBackgroundColor(col_top=_BACKGROUND[0], col_bot=_BACKGROUND[1])
        lo, hi = self.frames.rest
        vis["object"].set_object(
            mg.Box([*(hi - lo), _OBJECT_DEPTH]),
            mg.MeshPhongMaterial(color=_OBJECT_COLOR, opacity=0.8),
        )
        for arm, tip in enumerate(self.robot.tips):
            vis[f"paths/actual/{tip}"].set_object(
                mg.Line(
                    mg.PointsGeometry(
                        _polyline(self.run.tip[:, arm], z=self.run.height[:, arm, 0])
                    ),
                    mg.LineBasicMaterial(color=_ACTUAL_COLOR),
                )
            )
            dashes = _dashes(self.run.tip_ref[:, arm], _DASH, self.run.height[:, arm, 1])
            if dashes is not None:
                vis[f"paths/reference/{tip}"].set_object(
                    mg.LineSegments(
                        mg.PointsGeometry(dashes), mg.LineBasicMaterial(color=_REFERENCE_COLOR)
                    )
                )
            for name, color in (("below", _BELOW_LIMIT_COLOR), ("at_limit", _AT_LIMIT_COLOR)):
                vis[f"contacts/{tip}/{name}"].set_object(
                    mg.Sphere(self.marker_radius), mg.MeshPhongMaterial(color=color)
                )
        self._camera(vis)
        viz.display(self.frames.q[0])
        for path, T, scale in self.poses(0)[len(viz.visual_model.geometryObjects) :]:
            vis[path].set_transform(T if scale is None else T @ np.diag([*scale, 1.0]))

    def _placements(self, k: int) -> list[np.ndarray]:
        """World poses (4x4) of the robot's visual geometries in frame ``k``.

        One forward kinematics per frame, kept for the bounds and the keyframes.
        """
        if self._placed is None:
            viz = self.viz
            self._placed = []
            for q in self.frames.q:
                pin.forwardKinematics(viz.model, viz.data, q)
                pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
                self._placed.append([oMg.homogeneous for oMg in viz.visual_data.oMg])
        return self._placed[k]

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Corners ``(lo, hi)`` (2,) m of a world-frame box holding everything drawn."""
        f, run = self.frames, self.run
        pts = [run.tip.reshape(-1, 2), run.tip_ref.reshape(-1, 2)]
        for (x, y, phi), ((x0, y0), (x1, y1)) in zip(f.obj, f.box, strict=True):
            corners = np.array([[x0, y0], [x0, y1], [x1, y0], [x1, y1]])
            pts.append(corners @ _homogeneous(x, y, phi)[0:2, 0:2].T + [x, y])
        for k in range(len(f.q)):
            pts.append(np.array([T[0:2, 3] for T in self._placements(k)]))
        pts = np.concatenate(pts)
        margin = 0.2  # m: half a link's length, plus the base's radius
        return pts.min(axis=0) - margin, pts.max(axis=0) + margin

    def _grid(self, vis, lo: np.ndarray, hi: np.ndarray, step: float = 0.25) -> None:
        """World-frame grid lines every ``step`` m under the scene (meshcat's own is hidden)."""
        import meshcat.geometry as mg

        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        lo = np.floor(lo / step - 2) * step
        hi = np.ceil(hi / step + 2) * step
        segs = []
        for x in np.arange(lo[0], hi[0] + step / 2, step):
            segs += [(x, lo[1]), (x, hi[1])]
        for y in np.arange(lo[1], hi[1] + step / 2, step):
            segs += [(lo[0], y), (hi[0], y)]
        xyz = np.column_stack([np.array(segs), np.full(len(segs), -_OBJECT_DEPTH)])
        vis["grid"].set_object(
            mg.LineSegments(
                mg.PointsGeometry(xyz.T.astype(np.float32)),
                mg.LineBasicMaterial(color=_GRID_COLOR),
            )
        )

    def _camera(self, vis) -> None:
        """Aim meshcat's default camera at the run: from +z, tilted towards -y (more for a
        run in space, :data:`_TILT_SPACE`).

        meshcat's orbit controls look at the page's world origin, so the scene
        (``/meshcat``) is shifted to put the centre of the run there. The camera's position
        is a property of ``/Cameras/default/rotated/<object>``, in three.js's y-up axes
        ``(x, z, -y)``. The distance fits the run in a 16:9 window.
        """
        lo, hi = self._bounds()
        self._grid(vis, lo, hi)
        cx, cy = (lo + hi) / 2
        hx, hy = (hi - lo) / 2
        vis.set_transform(_homogeneous(-cx, -cy, 0.0))
        vis[_CAMERA].set_property("fov", _FOV)
        tan = math.tan(math.radians(_FOV / 2))
        distance = max(hy / tan, hx / (tan * 16 / 9))
        tilt = math.radians(_TILT if self.run.pose is None else _TILT_SPACE)
        vis[_CAMERA].set_property(
            "position", [0.0, distance * math.cos(tilt), distance * math.sin(tilt)]
        )

    # ---- what moves

    def poses(self, k: int) -> list[tuple[str, np.ndarray, list[float] | None]]:
        """What frame ``k`` shows: ``(node path, world pose 4x4, scale (3,) or None)``.

        The robot's visuals come first, in the order of its visual model. A contact marker
        that should not show (no contact, or the other colour) is shrunk to
        :data:`_HIDDEN` rather than hidden: meshcat's animations replay scales faithfully,
        but not reliably the ``visible`` flag.
        """
        f, viz = self.frames, self.viz
        out = []
        for go, T in zip(viz.visual_model.geometryObjects, self._placements(k), strict=True):
            scale = None if np.all(go.meshScale == 1.0) else [float(s) for s in go.meshScale]
            out.append((viz.getViewerNodeName(go, pin.GeometryType.VISUAL), T, scale))
        # The box is drawn at rest, centred on its node: move the node to the box's centre
        # now and scale it to its size now.
        lo, hi = f.box[k]
        T = _homogeneous(*f.obj[k]) if f.pose is None else _placement(f.pose[k])
        T = T @ _homogeneous(*(lo + hi) / 2, 0.0)
        out.append(("object", T, [*((hi - lo) / (f.rest[1] - f.rest[0])), 1.0]))
        for arm, tip in enumerate(self.robot.tips):
            force = float(f.force[k, arm])
            ratio = force / self.run.F_lim
            size = float(np.clip(ratio, 0.15, 3.0)) if force > 0.0 else _HIDDEN
            T = _homogeneous(*f.tip[k, arm], 0.0, z=_PATH_Z + f.height[k, arm, 0])
            below, at_limit = (size, _HIDDEN) if ratio < 1.0 else (_HIDDEN, size)
            out.append((f"contacts/{tip}/below", T, [below] * 3))
            out.append((f"contacts/{tip}/at_limit", T, [at_limit] * 3))
        return out

    def animation(self, speed: float = 1.0):
        """The run as a ``meshcat.animation.Animation``: one keyframe per frame.

        Keyframe ``k`` is at ``k`` frames from the start, a fraction of a frame past the
        previous one for the run's last instant; the clips play ``fps * speed`` frames a
        second, so ``speed`` simulated seconds pass per second of replay. Paths are those
        :meth:`draw` draws under ``/meshcat``; call it first (it names the robot's nodes).
        """
        import meshcat.animation
        import meshcat.path

        anim = meshcat.animation.Animation(default_framerate=self.fps * speed)
        root = meshcat.path.Path(("meshcat",))  # meshcat.Visualizer's root
        t = self.frames.t
        for k in range(len(t)):
            at = round(float((t[k] - t[0]) * self.fps), 9)
            frame = meshcat.animation.AnimationFrameVisualizer(anim, root, at)
            for path, T, scale in self.poses(k):
                frame[path].set_transform(T)
                if scale is not None:
                    frame[path].set_property("scale", "vector3", scale)
        return anim
