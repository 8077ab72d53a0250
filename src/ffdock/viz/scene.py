"""3-D replay of a docking run with meshcat: an HTML file, a live viewer, a screenshot.

The robot is drawn by Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer` from the
visual geometry of its URDF (primitives only: boxes, cylinders, spheres). On top of it:

- the floating object, a green box on the object's pose (``object_height`` along its
  y-axis) whose width along its x-axis is the squeezed width
  ``obj_width - compression_right - compression_left``: each face moves in with its
  gripper's compression, so the squeeze is visible (the box stays centred on the pose
  when both grippers compress equally);
- the tip paths over the whole run: reference dashed (grey), actual solid (black);
- a sphere at each gripper in contact, whose radius grows with the normal force
  (``marker_radius * F / F_lim``, clipped to [0.15, 3] times ``marker_radius``) and
  whose colour turns from gold to magenta when the force reaches ``F_lim``.

The scene lies in the world plane ``z = 0``; the camera looks down at it from ``+z``,
tilted slightly towards ``-y`` so that world ``+x`` points right and ``+y`` up in the image.

Entry points: :func:`write_html` (a single self-contained animated HTML file, no network),
:func:`play` (a live meshcat server on ``127.0.0.1``), :func:`screenshot` (headless
Chromium renders an HTML replay to PNG), :func:`record_animation` and
:func:`make_readme_screenshot`.

``meshcat`` is the optional extra ``ffdock[viz]``; it is imported only inside the
functions, so the rest of ffdock works without it.

The ``result`` these functions take is a :class:`ffdock.simulate.Result` or anything with
the same attributes (time-major numpy arrays, world frame, SI units):
``t`` (N,) s; ``q`` (N, nq) Pinocchio configurations; ``tip`` (N, n_arms, 2) actual tip
positions x, y in m; ``tip_ref`` (N, n_arms, 2) reference tip positions in m; ``force``
(N, n_arms) normal contact force in N; ``compression`` (N, n_arms) gripper compression in
m; ``obj`` (N, 3) object pose x, y in m, phi in rad; ``obj_width`` uncompressed object
width along its x-axis in m; ``F_lim`` force limit in N; ``urdf`` path of the robot's URDF.
"""

from __future__ import annotations

import base64
import contextlib
import html.parser
import json
import math
import os
import queue
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .dynamics import Robot, load_robot
from .errors import InputError, RenderError
from .io import atomic_write_bytes

__all__ = [
    "RenderError",
    "find_chromium",
    "make_readme_screenshot",
    "play",
    "record_animation",
    "screenshot",
    "write_html",
]

#: Largest replay :func:`write_html` writes, bytes.
MAX_HTML_BYTES = 20 * 1024 * 1024

# Colours (0xRRGGBB) of what is drawn beside the robot.
_OBJECT_COLOR = 0x3DAA5C  # green
_ACTUAL_COLOR = 0x111111  # actual tip paths, solid
_REFERENCE_COLOR = 0x666666  # reference tip paths, dashed
_GRID_COLOR = 0xC5CAD3  # grid lines, every 0.25 m
_BELOW_LIMIT_COLOR = 0xF2C12E  # contact marker, F < F_lim (gold)
_AT_LIMIT_COLOR = 0xD81B8C  # contact marker, F >= F_lim (magenta)

_PATH_Z = 0.05  # m: paths drawn just above the links (half-thickness 0.02 m) and the object
_OBJECT_DEPTH = 0.06  # m: object thickness along z
_DASH = 0.015  # m: dash (and gap) length of the reference paths
_FOV = 30.0  # deg: vertical field of view of the camera (meshcat's default: 75)
_TILT = 12.0  # deg: camera tilt from the vertical, towards -y
_HIDDEN = 1e-4  # scale of a contact marker that is not shown


# --------------------------------------------------------------------------- imports


def _meshcat():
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


def _pinocchio_visualizer():
    _meshcat()
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


# --------------------------------------------------------------------------- the run, sampled


_FIELDS = ("t", "q", "tip", "tip_ref", "force", "compression", "obj", "obj_width", "F_lim")


@dataclass(frozen=True, slots=True)
class _Frames:
    """The run resampled at the display rate: frame ``k`` is at time ``t[k]``.

    Arrays as in the run (world frame, m, rad, N), first axis the frame.
    """

    t: np.ndarray
    q: np.ndarray
    tip: np.ndarray
    tip_ref: np.ndarray
    force: np.ndarray
    compression: np.ndarray
    obj: np.ndarray


def _check_result(result: Any, robot: Robot) -> dict[str, Any]:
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
    n = t.size
    n_arms = len(robot.tips)
    shapes = {
        "q": (n, robot.nq),
        "tip": (n, n_arms, 2),
        "tip_ref": (n, n_arms, 2),
        "force": (n, n_arms),
        "compression": (n, n_arms),
        "obj": (n, 3),
    }
    out: dict[str, Any] = {"t": t}
    for name, shape in shapes.items():
        arr = np.asarray(getattr(result, name), dtype=float)
        if arr.shape != shape:
            raise InputError(f"result.{name}", f"got shape {arr.shape}", f"expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"result.{name}", "has a non-finite entry", "expected finite numbers")
        out[name] = arr
    for name in ("obj_width", "F_lim"):
        try:
            value = float(getattr(result, name))
        except (TypeError, ValueError):
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"result.{name}", f"got {value!r}", "expected a finite number > 0")
        out[name] = value
    return out


def _resample(run: dict[str, Any], robot: Robot, fps: float) -> _Frames:
    """Sample the run at ``fps`` frames per second (linear interpolation between samples).

    Frames fall at ``t[0] + k / fps``, plus one at the run's last instant ``t[-1]`` when
    that is off the grid, so the replay ends where the run does.
    """
    t = run["t"]
    duration = float(t[-1] - t[0])
    times = t[0] + np.arange(int(math.floor(duration * fps + 1e-9)) + 1) / fps
    if t[-1] - times[-1] > 1e-9:
        times = np.append(times, t[-1])
    count = len(times)

    def interp(arr: np.ndarray) -> np.ndarray:
        flat = arr.reshape(len(t), -1)
        if len(t) == 1:
            cols = np.repeat(flat, count, axis=0)
        else:
            cols = np.column_stack([np.interp(times, t, flat[:, j]) for j in range(flat.shape[1])])
        return cols.reshape((count, *arr.shape[1:]))

    q = interp(run["q"])
    if robot.root == "planar":  # (cos phi, sin phi) back onto the unit circle
        q[:, 2:4] /= np.linalg.norm(q[:, 2:4], axis=1, keepdims=True)
    return _Frames(
        t=times,
        q=q,
        tip=interp(run["tip"]),
        tip_ref=interp(run["tip_ref"]),
        force=interp(run["force"]),
        compression=np.maximum(interp(run["compression"]), 0.0),
        obj=interp(run["obj"]),
    )


# --------------------------------------------------------------------------- meshcat windows


class _Reply:
    """Stands in for the bridge's ZMQ reply socket: keeps the last reply."""

    def __init__(self) -> None:
        self.data: bytes | None = None

    def send(self, data: bytes) -> None:
        self.data = data


class _OfflineWindow:
    """A meshcat window that keeps the scene in this process: no server, no socket.

    Each command goes through meshcat's own server logic (``ZMQWebSocketBridge.handle_zmq``)
    on an in-memory scene tree, so ``Visualizer.static_html()`` returns exactly the page
    ``meshcat-server`` would return for the same commands, without a subprocess or a port.
    """

    web_url = None
    server_proc = None

    def __init__(self) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        self._pack = umsgpack.packb
        bridge = ZMQWebSocketBridge.__new__(ZMQWebSocketBridge)  # skip sockets and ioloop
        bridge.tree = SceneTree()
        bridge.websocket_pool = set()
        bridge.zmq_socket = self._reply = _Reply()
        self._bridge = bridge

    def _call(self, frames: list[bytes]) -> bytes:
        self._reply.data = None
        self._bridge.handle_zmq(frames)
        if self._reply.data is None:
            raise RenderError("meshcat gave no reply to an in-process command")
        return self._reply.data

    def send(self, command) -> None:
        data = command.lower()
        frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), self._pack(data)]
        reply = self._call(frames)
        if reply != b"ok":
            raise RenderError(f"meshcat refused {data['type']} at {data['path']}: {reply!r}")

    def get_scene(self) -> str:
        return self._call([b"get_scene"]).decode("utf-8")


def _offline_visualizer():
    meshcat = _meshcat()
    return meshcat.Visualizer(window=_OfflineWindow())


_SERVER_CODE = """
import functools
import os
import sys
import threading

import meshcat.servers.zmqserver as z


def watch_parent():
    sys.stdin.buffer.read()  # returns at end of file: the parent closed it, or died
    os._exit(0)


threading.Thread(target=watch_parent, daemon=True).start()

class Bridge(z.ZMQWebSocketBridge):
    # meshcat's bridge binds ZMQ to host, but its web server to every interface:
    # pin both to the loopback interface.
    def make_app(self):
        app = super().make_app()
        app.listen = functools.partial(app.listen, address="127.0.0.1")
        return app

bridge = Bridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""


class _LocalServer:
    """A ``meshcat-server`` bound to 127.0.0.1 only (ZMQ and HTTP), in a child process.

    meshcat's own launcher (``Visualizer(zmq_url=None)``) lets its HTTP server listen on
    every interface; this one subclasses meshcat's bridge to listen on the loopback
    interface only. Use as a context manager; leaving it stops the child. The child also
    stops by itself when its stdin (a pipe from this process) closes, so it does not
    outlive a parent that is killed.

    Attributes
    ----------
    zmq_url : str
        ``tcp://127.0.0.1:<port>``, for ``meshcat.Visualizer(zmq_url=...)``.
    web_url : str
        ``http://127.0.0.1:<port>/static/``, the page to open in a browser.
    """

    def __init__(self, timeout: float = 30.0) -> None:
        self._lines: queue.Queue[str | None] = queue.Queue()
        self._tail: list[str] = []
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_CODE],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        self._drainer = threading.Thread(target=self._drain, daemon=True)
        self._drainer.start()
        try:
            self.zmq_url = self._expect("zmq_url=", timeout)
            self.web_url = self._expect("web_url=", timeout)
        except BaseException:
            self.close()
            raise

    def _drain(self) -> None:
        assert self.proc.stdout is not None
        for raw in self.proc.stdout:
            line = raw.decode("utf-8", "replace").rstrip()
            self._tail = [*self._tail[-19:], line]
            self._lines.put(line)
        self._lines.put(None)

    def _expect(self, prefix: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            try:
                line = self._lines.get(timeout=max(remaining, 0.0))
            except queue.Empty:
                raise RenderError(
                    f"meshcat server gave no {prefix!r} line within {timeout:g} s"
                ) from None
            if line is None:
                raise RenderError(
                    f"meshcat server exited with code {self.proc.wait()}: "
                    + " | ".join(self._tail[-5:])
                )
            if line.startswith(prefix):
                return line[len(prefix) :]

    def close(self) -> None:
        if self.proc.stdin is not None:
            with contextlib.suppress(OSError):
                self.proc.stdin.close()  # the child's watcher exits on end of file
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._drainer.join(timeout=2)  # it ends at the child's end of output
        if self.proc.stdout is not None and not self._drainer.is_alive():
            self.proc.stdout.close()

    def __enter__(self) -> _LocalServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------- the scene


def _homogeneous(x: float, y: float, phi: float, z: float = 0.0) -> np.ndarray:
    """4x4 pose in the world frame: translation (x, y, z) m, rotation phi rad about z."""
    c, s = math.cos(phi), math.sin(phi)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    T[0:3, 3] = (x, y, z)
    return T


def _dashes(xy: np.ndarray, dash: float) -> np.ndarray | None:
    """Vertices (3, 2m) of dashes along a path ``xy`` (M, 2) m, for meshcat LineSegments."""
    steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    if arc[-1] < 2 * dash:
        return None
    keep = np.concatenate([[True], steps > 0])  # np.interp wants increasing abscissae
    arc, xy = arc[keep], xy[keep]
    s = np.linspace(0.0, arc[-1], int(arc[-1] / dash) + 1)
    s = s[: 2 * (len(s) // 2)]  # whole dashes only
    pts = np.column_stack([np.interp(s, arc, xy[:, 0]), np.interp(s, arc, xy[:, 1])])
    return np.vstack([pts.T, np.full(len(s), _PATH_Z)]).astype(np.float32)


def _polyline(xy: np.ndarray, max_points: int = 2000) -> np.ndarray:
    """Vertices (3, M) of a path ``xy`` (N, 2) m, at most ``max_points``, for meshcat Line."""
    if len(xy) > max_points:
        idx = np.unique(np.linspace(0, len(xy) - 1, max_points).round().astype(int))
        xy = xy[idx]
    return np.vstack([xy.T, np.full(len(xy), _PATH_Z)]).astype(np.float32)


def _face_sides(run: dict[str, Any]) -> np.ndarray:
    """For each arm, which face of the object it presses: +1 (+x face) or -1 (-x face).

    Read from the first sample, in the object's frame; arm 0 on +x if undecidable.
    """
    x, y, phi = run["obj"][0]
    ex = np.array([math.cos(phi), math.sin(phi)])
    along = (run["tip"][0] - [x, y]) @ ex
    default = np.where(np.arange(len(along)) % 2 == 0, 1.0, -1.0)
    return np.where(np.abs(along) > 1e-9, np.sign(along), default)


class _Scene:
    """One run in a meshcat scene: draws it once, then poses it frame by frame.

    Node paths (under the visualizer's root ``/meshcat``): ``grid``, ``robot/visuals/<geometry>``
    (Pinocchio), ``object``, ``paths/{actual,reference}/<tip>``,
    ``contacts/<tip>/{below,at_limit}``.
    """

    def __init__(
        self,
        result: Any,
        robot: Robot | None,
        fps: float,
        object_height: float,
        marker_radius: float,
    ) -> None:
        if not (isinstance(fps, int | float) and math.isfinite(fps) and fps > 0):
            raise InputError("fps", f"got {fps!r}", "expected a finite number > 0")
        if robot is None and not hasattr(result, "urdf"):
            raise InputError("result", "has no attribute 'urdf'", "expected it, or robot=")
        self.robot = robot if robot is not None else load_robot(result.urdf)
        self.run = _check_result(result, self.robot)
        self.fps = float(fps)
        self.frames = _resample(self.run, self.robot, self.fps)
        self.height = float(object_height)
        self.marker_radius = float(marker_radius)
        self.sides = _face_sides(self.run)
        model = self.robot.model
        self.visual_model = pin.buildGeomFromUrdf(model, self.robot.source, pin.GeometryType.VISUAL)
        self.data = model.createData()
        self.visual_data = self.visual_model.createData()
        self.viz = None

    # ---- drawing (static objects)

    def draw(self, vis) -> None:
        """Draw every object on ``vis`` (a ``meshcat.Visualizer``) at the first frame."""
        import meshcat.geometry as mg

        MeshcatVisualizer = _pinocchio_visualizer()
        viz = MeshcatVisualizer(self.robot.model, None, self.visual_model)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "no get_image" on offline windows
            viz.initViewer(viewer=vis)
        viz.loadViewerModel(rootNodeName="robot")
        self.viz = viz

        width = self.run["obj_width"]
        vis["object"].set_object(
            mg.Box([width, self.height, _OBJECT_DEPTH]),
            mg.MeshPhongMaterial(color=_OBJECT_COLOR, opacity=0.8),
        )
        for arm, tip in enumerate(self.robot.tips):
            vis[f"paths/actual/{tip}"].set_object(
                mg.Line(
                    mg.PointsGeometry(_polyline(self.run["tip"][:, arm])),
                    mg.LineBasicMaterial(color=_ACTUAL_COLOR),
                )
            )
            dashes = _dashes(self.run["tip_ref"][:, arm], _DASH)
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
        vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        vis["/Background"].set_property("bottom_color", [0.86, 0.88, 0.91])
        self._camera(vis)
        self.pose(vis, 0)

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Corners ``(lo, hi)`` (2,) m of a world-frame box holding everything drawn."""
        f, run, model = self.frames, self.run, self.robot.model
        pts = [run["tip"].reshape(-1, 2), run["tip_ref"].reshape(-1, 2)]
        corners = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) * 0.5
        corners = corners * [run["obj_width"], self.height]
        for x, y, phi in f.obj:
            c, s = math.cos(phi), math.sin(phi)
            pts.append(corners @ np.array([[c, s], [-s, c]]) + [x, y])
        for q in f.q:
            pin.forwardKinematics(model, self.data, q)
            pin.updateGeometryPlacements(model, self.data, self.visual_model, self.visual_data)
            pts.append(np.array([m.translation[0:2] for m in self.visual_data.oMg]))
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
        """Aim meshcat's default camera at the run: from +z, tilted towards -y.

        meshcat's orbit controls look at the page's world origin, so the scene
        (``/meshcat``) is shifted to put the centre of the run there. The camera's position
        is a property of ``/Cameras/default/rotated/<object>``, in three.js's y-up axes
        ``(x, z, -y)``.
        """
        lo, hi = self._bounds()
        self._grid(vis, lo, hi)
        cx, cy = (lo + hi) / 2
        hx, hy = (hi - lo) / 2
        vis.set_transform(_homogeneous(-cx, -cy, 0.0))
        vis["/Cameras/default/rotated/<object>"].set_property("fov", _FOV)
        tan = math.tan(math.radians(_FOV / 2))
        distance = max(hy / tan, hx / (tan * 16 / 9))  # fits a 16:9 window
        tilt = math.radians(_TILT)
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [0.0, distance * math.cos(tilt), distance * math.sin(tilt)]
        )

    # ---- posing (what moves)

    def poses(self, k: int) -> list[tuple[str, np.ndarray, list[float] | None]]:
        """What frame ``k`` shows: ``(node path, world pose 4x4, scale (3,) or None)``.

        A contact marker that should not show (no contact, or the other colour) is
        shrunk to :data:`_HIDDEN` rather than hidden: meshcat's animations replay
        scales faithfully, but not reliably the ``visible`` flag.
        """
        f, model = self.frames, self.robot.model
        pin.forwardKinematics(model, self.data, f.q[k])
        pin.updateGeometryPlacements(model, self.data, self.visual_model, self.visual_data)
        out = [
            (self.viz.getViewerNodeName(go, pin.GeometryType.VISUAL), oMg.homogeneous, None)
            for go, oMg in zip(self.visual_model.geometryObjects, self.visual_data.oMg, strict=True)
        ]
        # Object: each face moved in by its gripper's compression.
        width = self.run["obj_width"]
        plus = float(np.sum(f.compression[k][self.sides > 0]))
        minus = float(np.sum(f.compression[k][self.sides < 0]))
        now = max(width - plus - minus, 1e-3)
        x, y, phi = f.obj[k]
        shift = 0.5 * (minus - plus)  # along the object's x-axis
        T = _homogeneous(x + shift * math.cos(phi), y + shift * math.sin(phi), phi)
        out.append(("object", T, [now / width, 1.0, 1.0]))
        for arm, tip in enumerate(self.robot.tips):
            force = float(f.force[k, arm])
            ratio = force / self.run["F_lim"]
            size = float(np.clip(ratio, 0.15, 3.0)) if force > 0.0 else _HIDDEN
            T = _homogeneous(*f.tip[k, arm], 0.0, z=_PATH_Z)
            below, at_limit = (size, _HIDDEN) if ratio < 1.0 else (_HIDDEN, size)
            out.append((f"contacts/{tip}/below", T, [below] * 3))
            out.append((f"contacts/{tip}/at_limit", T, [at_limit] * 3))
        return out

    def pose(self, vis, k: int) -> None:
        """Show frame ``k`` on a live visualizer (scale folded into the transform)."""
        for path, T, scale in self.poses(k):
            if scale is not None:
                T = T.copy()
                T[0:3, 0:3] = T[0:3, 0:3] * np.asarray(scale)
            vis[path].set_transform(T)

    def animation(self, vis):
        """A meshcat Animation with one keyframe per frame, at ``fps``.

        Keyframe ``k`` is at ``k`` frames (``k / fps`` s) from the start; the run's last
        instant may add one a fraction of a frame after the previous one.
        """
        import meshcat.animation

        anim = meshcat.animation.Animation(default_framerate=self.fps)
        t = self.frames.t
        for k in range(len(t)):
            # Keyframe times count frames: k, or a fraction past the last one at the end.
            with anim.at_frame(vis, round(float((t[k] - t[0]) * self.fps), 9)) as frame:
                for path, T, scale in self.poses(k):
                    frame[path].set_transform(T)
                    if scale is not None:
                        frame[path].set_property("scale", "vector3", [float(v) for v in scale])
        return anim


# --------------------------------------------------------------------------- public API


def record_animation(
    result: Any,
    *,
    robot: Robot | None = None,
    fps: float = 30,
    object_height: float = 0.3,
    marker_radius: float = 0.04,
):
    """The run as a meshcat animation, sampled at ``fps``.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run (see the module docstring for the attributes read).
    robot : Robot, optional
        The robot that ran; default ``load_robot(result.urdf)``.
    fps : float
        Frames per second of the animation (frame ``k`` shows time ``t[0] + k / fps``, s).
    object_height : float
        Drawn size of the object along its y-axis, m.
    marker_radius : float
        Radius of a contact marker at ``F = F_lim``, m (it scales with ``F / F_lim``).

    Returns
    -------
    meshcat.animation.Animation
        Keyframes for the nodes under ``/meshcat`` (robot links, ``object``,
        ``contacts/...``). It animates a scene drawn by the same code, as in
        :func:`write_html`; on its own it holds no geometry.
    """
    _meshcat()
    scene = _Scene(result, robot, fps, object_height, marker_radius)
    vis = _offline_visualizer()
    scene.draw(vis)
    return scene.animation(vis)


def _external_refs(text: str) -> list[str]:
    """``src``/``href`` of ``<script>`` and ``<link>`` tags that load another resource.

    Anything but a ``data:`` URL counts: a page that loads nothing is self-contained.
    """

    class Refs(html.parser.HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.found: list[str] = []

        def handle_starttag(self, tag, attrs):
            key = {"script": "src", "link": "href"}.get(tag)
            for name, value in attrs:
                if name == key and not (value or "").strip().lower().startswith("data:"):
                    self.found.append(value or "")

    parser = Refs()
    parser.feed(text)
    parser.close()
    return parser.found


def write_html(
    result: Any,
    path: str | os.PathLike,
    *,
    robot: Robot | None = None,
    fps: float = 30,
    loop: bool = False,
    object_height: float = 0.3,
    marker_radius: float = 0.04,
) -> Path:
    """Write a self-contained animated replay of the run: one HTML file, nothing fetched.

    The page is meshcat's static HTML (``Visualizer.static_html()``, which inlines
    meshcat's JavaScript) with the animation set to play on load. Use the
    "Animations" panel at the top right to pause, scrub or replay.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run (see the module docstring).
    path : str or path-like
        Output file; its directory must exist. Written atomically (temporary file in
        the same directory, then ``os.replace``).
    robot : Robot, optional
        Default ``load_robot(result.urdf)``.
    fps : float
        Animation frames per second (s^-1).
    loop : bool
        Repeat the animation (practically forever) instead of playing it once and
        holding the last frame.
    object_height, marker_radius : float
        As in :func:`record_animation`, m.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputError
        meshcat is not installed, or ``result`` is malformed.
    RenderError
        The page would reference a network resource or exceed 20 MB.
    """
    path = Path(path)
    _meshcat()
    scene = _Scene(result, robot, fps, object_height, marker_radius)
    vis = _offline_visualizer()
    scene.draw(vis)
    vis.set_animation(scene.animation(vis), play=True, repetitions=1_000_000 if loop else 1)
    page = vis.static_html()
    refs = _external_refs(page)
    if refs:
        raise RenderError(f"replay would load from the network: {refs[:3]}")
    data = page.encode("utf-8")
    if len(data) > MAX_HTML_BYTES:
        raise RenderError(
            f"replay is {len(data) / 1e6:.1f} MB; lower fps (now {fps:g}) to stay under "
            f"{MAX_HTML_BYTES / 1e6:.0f} MB"
        )
    atomic_write_bytes(path, data)
    return path


def play(
    result: Any,
    *,
    robot: Robot | None = None,
    speed: float = 1.0,
    open_browser: bool = False,
    loop: bool = True,
    fps: float = 30,
    object_height: float = 0.3,
    marker_radius: float = 0.04,
    wait_for_browser: float = 0.0,
) -> int:
    """Play the run in a live meshcat viewer, in real time scaled by ``speed``.

    Starts a meshcat server bound to 127.0.0.1 only (ZMQ and HTTP), prints its URL
    (``http://127.0.0.1:<port>/static/``), then shows the run frame by frame, paced with
    ``time.sleep``. Ctrl-C stops it cleanly. The server stops when this returns.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run (see the module docstring).
    robot : Robot, optional
        Default ``load_robot(result.urdf)``.
    speed : float
        Playback rate: 1 real time, 2 twice as fast (simulated s per wall-clock s).
    open_browser : bool
        Also open the URL in the default web browser.
    loop : bool
        Replay from the start until interrupted; ``False`` plays once and returns.
    fps : float
        Frames shown per simulated second (s^-1).
    object_height, marker_radius : float
        As in :func:`record_animation`, m.
    wait_for_browser : float
        Seconds to wait before the first frame, e.g. for a browser to connect (the
        scene is kept by the server, so a browser joining later sees it too).

    Returns
    -------
    int
        0 (also after Ctrl-C), for use as a command's exit status.
    """
    if not (isinstance(speed, int | float) and math.isfinite(speed) and speed > 0):
        raise InputError("speed", f"got {speed!r}", "expected a finite number > 0")
    meshcat = _meshcat()
    scene = _Scene(result, robot, fps, object_height, marker_radius)
    try:
        with _LocalServer() as server:
            vis = _connect(meshcat, server)
            try:
                print(f"ffdock replay at {server.web_url} (Ctrl-C to stop)", flush=True)
                if open_browser:
                    import webbrowser

                    webbrowser.open(server.web_url, new=2)
                scene.draw(vis)
                time.sleep(max(float(wait_for_browser), 0.0))
                times = scene.frames.t
                while True:
                    start = time.monotonic()
                    for k in range(len(times)):
                        due = start + (times[k] - times[0]) / speed
                        delay = due - time.monotonic()
                        if delay > 0:
                            time.sleep(delay)
                        scene.pose(vis, k)
                    if not loop:
                        break
                    time.sleep(0.5 / speed)  # a short pause on the last frame
            finally:
                vis.window.zmq_socket.close(linger=0)
    except KeyboardInterrupt:
        print("replay stopped", flush=True)
    return 0


def _connect(meshcat, server: _LocalServer, timeout_ms: int = 10_000):
    """A ``meshcat.Visualizer`` on ``server`` whose requests time out instead of hanging."""
    import zmq

    vis = meshcat.Visualizer(zmq_url=server.zmq_url)
    window = vis.window
    window.zmq_socket.close(linger=0)
    window.connect_zmq()
    window.zmq_socket.setsockopt(zmq.RCVTIMEO, timeout_ms)
    window.zmq_socket.setsockopt(zmq.SNDTIMEO, timeout_ms)
    window.web_url = server.web_url
    return vis


def find_chromium(chromium: str | os.PathLike | None = None) -> str:
    """Path of a Chromium binary: ``chromium`` if given, else ``chromium`` or ``chromium-browser``.

    Raises
    ------
    InputError
        None found.
    """
    if chromium is not None:
        found = shutil.which(str(chromium))
        if found is None:
            raise InputError("chromium", f"{chromium!s} is not an executable", "expected a path")
        return found
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found is not None:
            return found
    raise InputError(
        "chromium",
        "neither `chromium` nor `chromium-browser` is on PATH",
        "expected Chromium installed (Debian: `apt-get install chromium`)",
    )


#: Flags for headless Chromium: WebGL without a GPU through SwiftShader (software), no
#: network side traffic (updates, sync, QUIC), no first-run UI. The profile directory,
#: window size and ``--remote-debugging-pipe`` are added per run.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--disable-extensions",
    "--hide-scrollbars",
    "--mute-audio",
)

#: True once the page's meshcat animation has played to its end (meshcat pauses it there
#: and keeps the last frame on screen).
_ANIMATION_DONE_JS = (
    "(() => { const a = window.viewer && window.viewer.animator;"
    " return !!a && a.actions.length > 0 && !a.playing; })()"
)
_TWO_FRAMES_JS = "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))"


class _DevTools:
    """Headless Chromium driven over ``--remote-debugging-pipe`` (Chrome DevTools Protocol).

    Chromium reads commands on its file descriptor 3 and answers on 4, one JSON message
    per NUL-terminated frame. Every wait has a wall-clock deadline; :meth:`close` ends
    the browser and, failing that, kills its process group.
    """

    def __init__(self, binary: str, flags: list[str], home: str, deadline: float) -> None:
        self.deadline = deadline
        self._buf = b""
        self._id = 0
        self._events: list[dict] = []
        self._log = Path(home) / "chromium.log"
        cmd_r, self._cmd_w = os.pipe()
        self._res_r, res_w = os.pipe()
        try:
            # The shell moves our pipes to fds 3 and 4, where Chromium expects them.
            with open(self._log, "wb") as log:
                self.proc = subprocess.Popen(
                    ["/bin/sh", "-c", 'exec "$@" 3<&0 4>&1 0</dev/null 1>&2', "sh", binary, *flags],
                    stdin=cmd_r,
                    stdout=res_w,
                    stderr=log,
                    env={**os.environ, "HOME": home},
                    start_new_session=True,
                )
        finally:
            os.close(cmd_r)
            os.close(res_w)

    def log_tail(self, lines: int = 5) -> str:
        """The last lines of Chromium's stderr, D-Bus chatter left out."""
        try:
            text = self._log.read_text("utf-8", "replace").splitlines()
        except OSError:
            return ""
        return " | ".join([line for line in text if "dbus" not in line][-lines:])

    def _recv(self) -> dict:
        while b"\0" not in self._buf:
            remaining = self.deadline - time.monotonic()
            ready, _, _ = select.select([self._res_r], [], [], max(remaining, 0.0))
            if not ready:
                raise TimeoutError
            chunk = os.read(self._res_r, 1 << 20)
            if not chunk:
                code = self.proc.wait(timeout=5)
                raise RenderError(f"chromium exited with code {code}: {self.log_tail()}")
            self._buf += chunk
        message, self._buf = self._buf.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, params: dict | None = None, session: str | None = None):
        """Send one command and return its result (events that arrive meanwhile are kept)."""
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._cmd_w, json.dumps(message).encode("utf-8") + b"\0")
        while True:
            reply = self._recv()
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RenderError(f"chromium: {method} failed: {reply['error']}")
                return reply.get("result", {})
            self._events.append(reply)

    def wait_event(self, method: str) -> dict:
        for i, event in enumerate(self._events):
            if event.get("method") == method:
                return self._events.pop(i)
        while True:
            event = self._recv()
            if event.get("method") == method:
                return event
            self._events.append(event)

    def evaluate(self, session: str, expression: str, await_promise: bool = False):
        result = self.call(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": await_promise},
            session,
        )
        return result.get("result", {}).get("value")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.deadline = time.monotonic() + 5
            with contextlib.suppress(Exception):
                self.call("Browser.close")
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.proc.pid, signal.SIGKILL)  # the group we started
                self.proc.wait()
        # Helpers (GPU, renderer) still in the group we started would outlive it briefly.
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGTERM)
        for fd in (self._cmd_w, self._res_r):
            with contextlib.suppress(OSError):
                os.close(fd)


def screenshot(
    html_path: str | os.PathLike,
    png_path: str | os.PathLike,
    *,
    size: tuple[int, int] = (1280, 720),
    timeout: float = 60,
    max_wait: float = 20.0,
    chromium: str | os.PathLike | None = None,
) -> Path:
    """Render an HTML replay in headless Chromium and save a PNG screenshot.

    Chromium runs headless with software WebGL (SwiftShader, see :data:`CHROMIUM_FLAGS`)
    and a fresh profile, driven over the DevTools protocol on a pipe (no port is
    opened). The shot is taken once the page's meshcat animation has played to its end
    (a replay from :func:`write_html` then shows its last frame), or ``max_wait`` seconds
    after the page loaded, whichever comes first.

    Parameters
    ----------
    html_path : str or path-like
        Page to render (e.g. from :func:`write_html`), opened as a ``file://`` URL.
    png_path : str or path-like
        Output PNG, ``size`` pixels; written atomically.
    size : (int, int)
        Viewport width and height, pixels.
    timeout : float
        Wall-clock limit for the whole render, s.
    max_wait : float
        Longest wait after the page's load event for its animation to end, s.
    chromium : str or path-like, optional
        Browser binary; default :func:`find_chromium`.

    Returns
    -------
    pathlib.Path
        ``png_path``.

    Raises
    ------
    InputError
        No Chromium, or ``html_path`` does not exist.
    RenderError
        Chromium failed, or did not finish within ``timeout``.
    """
    html_path, png_path = Path(html_path).resolve(), Path(png_path)
    if not html_path.is_file():
        raise InputError(str(html_path), "no such file", "expected an HTML replay")
    width, height = (int(v) for v in size)
    if width < 16 or height < 16:
        raise InputError("size", f"got {size!r}", "expected (width, height) >= 16 pixels")
    binary = find_chromium(chromium)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ffdock-chromium-", ignore_cleanup_errors=True) as tmp:
        flags = [
            *CHROMIUM_FLAGS,
            f"--user-data-dir={Path(tmp) / 'profile'}",
            f"--window-size={width},{height}",
            "--remote-debugging-pipe",
            "about:blank",
        ]
        browser = _DevTools(binary, flags, tmp, start + timeout)
        try:
            targets = browser.call("Target.getTargets")["targetInfos"]
            pages = [t["targetId"] for t in targets if t.get("type") == "page"]
            if pages:
                target = pages[0]
            else:
                target = browser.call("Target.createTarget", {"url": "about:blank"})["targetId"]
            session = browser.call("Target.attachToTarget", {"targetId": target, "flatten": True})[
                "sessionId"
            ]
            browser.call("Page.enable", session=session)
            browser.call(
                "Emulation.setDeviceMetricsOverride",
                {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                session,
            )
            browser.call("Page.navigate", {"url": html_path.as_uri()}, session)
            browser.wait_event("Page.loadEventFired")
            loaded = time.monotonic()
            while not browser.evaluate(session, _ANIMATION_DONE_JS):
                if time.monotonic() - loaded > max_wait:
                    break
                time.sleep(0.1)
            browser.evaluate(session, _TWO_FRAMES_JS, await_promise=True)  # draw it
            data = browser.call("Page.captureScreenshot", {"format": "png"}, session)["data"]
        except TimeoutError:
            raise RenderError(f"chromium did not finish within {timeout:g} s") from None
        finally:
            browser.close()
        atomic_write_bytes(png_path, base64.b64decode(data))
    return png_path


def make_readme_screenshot(
    result: Any,
    png_path: str | os.PathLike = "docs/replay.png",
    *,
    robot: Robot | None = None,
    html_path: str | os.PathLike | None = None,
    size: tuple[int, int] = (1280, 720),
) -> Path:
    """Make the README's picture: :func:`write_html` then :func:`screenshot`.

    The same code path as the test of the replay; the shot shows the last frame (the
    object docked) over the full tip paths.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run, e.g. ``simulate(load_scenario("paper"))``.
    png_path : str or path-like
        Output PNG (default ``docs/replay.png``).
    html_path : str or path-like, optional
        Where to keep the HTML replay too; default a temporary file.
    size : (int, int)
        Image width and height, pixels.
    """
    if html_path is not None:
        write_html(result, html_path, robot=robot)
        return screenshot(html_path, png_path, size=size)
    with tempfile.TemporaryDirectory(prefix="ffdock-replay-") as tmp:
        page = write_html(result, Path(tmp) / "replay.html", robot=robot)
        return screenshot(page, png_path, size=size)
