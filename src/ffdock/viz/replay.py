"""Offline replay: one self-contained HTML file, and the run's meshcat animation on its own.

The page is meshcat's own static page (``Visualizer.static_html()``: meshcat's JavaScript
inlined, the scene as embedded commands) with the animation set to play on load. meshcat
builds that page in its server from the scene it holds; :func:`write_html` runs that
server's own command handler in this process (``InProcessWindow``), so no server starts,
no socket opens and the file is the only output.
"""

from __future__ import annotations

import functools
import html.parser
import os
import warnings
from pathlib import Path
from typing import Any

from ..dynamics import Robot
from ..errors import RenderError
from ..io import atomic_write_bytes
from .live import show
from .scene import Scene

#: Largest replay :func:`write_html` writes, bytes.
MAX_HTML_BYTES = 20 * 1024 * 1024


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
    result, robot, fps, object_height, marker_radius
        As in :class:`~ffdock.viz.scene.Scene`.

    Returns
    -------
    meshcat.animation.Animation
        Keyframes for the nodes under ``/meshcat`` (the robot's visuals, ``object``,
        ``contacts/...``) of a scene drawn as :func:`write_html` draws it; on its own it
        holds no geometry.
    """
    import meshcat

    scene = Scene(
        result, robot=robot, fps=fps, object_height=object_height, marker_radius=marker_radius
    )
    scene.draw(meshcat.Visualizer(window=_Discard()))  # names the nodes, as Pinocchio does
    return scene.animation()


class _Discard:
    """A meshcat window that drops every command (for a scene drawn only to be animated)."""

    def send(self, command) -> None:
        pass


class InProcessWindow:
    """A meshcat window whose server runs in this process, without sockets.

    Each command goes, encoded as meshcat's ``ViewerWindow.send`` encodes it, to meshcat's
    own server handler (``ZMQWebSocketBridge.handle_zmq``), which keeps the scene tree here
    as the server keeps it and answers through :attr:`zmq_socket`; :meth:`get_scene` asks
    it for the static page, as ``Visualizer.static_html()`` asks a server. No browser
    connects, so nothing is forwarded to one.
    """

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        with warnings.catch_warnings():  # meshcat imports pyzmq's deprecated ioloop module
            warnings.simplefilter("ignore", DeprecationWarning)
            from meshcat.servers.zmqserver import ZMQWebSocketBridge

        self.tree = SceneTree()
        self.zmq_socket = _Replies()
        self._handle = functools.partial(ZMQWebSocketBridge.handle_zmq, self)

    def forward_to_websockets(self, frames) -> None:
        pass  # the server's copy to connected browsers: none here

    def send(self, command) -> None:
        import umsgpack  # meshcat's encoding

        data = command.lower()
        self._handle([data["type"].encode(), data["path"].encode(), umsgpack.packb(data)])
        if self.zmq_socket.pop() != b"ok":
            raise RenderError(f"meshcat refused the command {data['type']} {data['path']}")

    def get_scene(self) -> str:
        """The static page of the scene sent so far (``Visualizer.static_html()``)."""
        self._handle([b"get_scene"])
        return self.zmq_socket.pop().decode("utf-8")


class _Replies(list):
    """The answers of meshcat's handler, in place of its ZMQ socket."""

    def send(self, data: bytes) -> None:
        self.append(data)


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

    The animation plays on load; the page's "Animations" panel (top right) pauses, scrubs
    and replays it.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run (see :mod:`ffdock.viz.scene` for the attributes read).
    path : str or path-like
        Output file; a missing directory is created. Written atomically (temporary file in
        the same directory, then ``os.replace``).
    robot : Robot, optional
        Default ``load_robot(result.urdf, tips=result.tips)``.
    fps : float
        Animation frames per simulated second, s^-1.
    loop : bool
        Repeat the animation (practically for ever) instead of playing it once and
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
        meshcat is not installed, a parameter is out of range, or ``result`` is malformed.
    RenderError
        meshcat refused a command, or the page would reference a network resource or exceed
        :data:`MAX_HTML_BYTES` (20 MB).
    """
    path = Path(path)
    scene = Scene(
        result, robot=robot, fps=fps, object_height=object_height, marker_radius=marker_radius
    )
    import meshcat  # Scene has checked that it is installed

    vis = meshcat.Visualizer(window=InProcessWindow())
    show(vis, scene, loop=loop)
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


__all__ = ["MAX_HTML_BYTES", "InProcessWindow", "record_animation", "write_html"]
