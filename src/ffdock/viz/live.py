"""Live replay: meshcat's server on 127.0.0.1 only, and :func:`play` through it.

:class:`LoopbackServer` runs the server in a child process (the script
``ffdock/viz/_loopback.py``, which says why meshcat's own launcher is not used) and hands out ``meshcat.Visualizer`` objects
on it. :func:`play` draws the run there and hands it to meshcat's animation player
(``set_animation``): every browser that opens the URL plays the run from its start, paced by
the browser, until Ctrl-C stops the server.
"""

from __future__ import annotations

import contextlib
import io
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from ..dynamics import Robot
from ..errors import POSITIVE, RenderError, check_number
from .scene import Scene, require_meshcat

#: ``repetitions`` of a looping animation: meshcat's player takes a count, not "for ever".
FOREVER = 1_000_000


class LoopbackServer:
    """meshcat's server, ZMQ and HTTP both on 127.0.0.1 only, in a child process.

    Use as a context manager: leaving it stops the child (which also stops by itself if
    this process dies). A request that the server does not answer within ``timeout``
    raises :class:`RenderError` when it leaves the context.

    Parameters
    ----------
    timeout : float
        Longest wait for the child to start, and for any answer from it, s.

    Attributes
    ----------
    zmq_url : str
        ``tcp://127.0.0.1:<port>``, where the visualizers send their commands.
    web_url : str
        ``http://127.0.0.1:<port>/static/``, the page to open in a browser.
    proc : subprocess.Popen
        The child.
    """

    def __init__(self, timeout: float = 30.0) -> None:
        require_meshcat()
        self.timeout = float(timeout)
        self._lines: queue.Queue[str | None] = queue.Queue()
        self._tail: list[str] = []
        self._windows: list[Any] = []
        self.proc = subprocess.Popen(
            # The script alone (-P: without its folder on sys.path): it needs meshcat only.
            [sys.executable, "-u", "-P", str(Path(__file__).with_name("_loopback.py"))],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # Ctrl-C in a terminal reaches this process only
        )
        self._drainer = threading.Thread(target=self._drain, daemon=True)
        self._drainer.start()
        try:
            self.zmq_url = self._expect("zmq_url=")
            self.web_url = self._expect("web_url=")
        except BaseException:
            self.close()
            raise

    def _drain(self) -> None:
        """Read the child's output to its end (so it never blocks on a full pipe)."""
        assert self.proc.stdout is not None
        for raw in self.proc.stdout:
            line = raw.decode("utf-8", "replace").rstrip()
            self._tail = [*self._tail[-19:], line]
            self._lines.put(line)
        self._lines.put(None)

    def _exited(self) -> RenderError:
        return RenderError(
            f"meshcat server exited with code {self.proc.wait()}: " + " | ".join(self._tail[-5:])
        )

    def _expect(self, prefix: str) -> str:
        deadline = time.monotonic() + self.timeout
        while True:
            try:
                line = self._lines.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                raise RenderError(
                    f"meshcat server gave no {prefix!r} line within {self.timeout:g} s"
                ) from None
            if line is None:
                raise self._exited()
            if line.startswith(prefix):
                return line[len(prefix) :]

    def visualizer(self):
        """A ``meshcat.Visualizer`` on this server, whose requests time out."""
        import meshcat
        import zmq
        from meshcat.visualizer import ViewerWindow

        timeout_ms = int(self.timeout * 1000)

        class Window(ViewerWindow):
            """meshcat's client window; its socket gives up after ``timeout`` (zmq.Again)."""

            def connect_zmq(self):
                if getattr(self, "zmq_socket", None) is not None:
                    self.zmq_socket.close(linger=0)  # meshcat connects twice
                super().connect_zmq()
                for option in (zmq.RCVTIMEO, zmq.SNDTIMEO):
                    self.zmq_socket.setsockopt(option, timeout_ms)

            def close(self):
                self.zmq_socket.close(linger=0)

        with contextlib.redirect_stdout(io.StringIO()):  # it prints the URL; play prints its own
            window = Window(self.zmq_url, start_server=False, server_args=[])
        self._windows.append(window)
        return meshcat.Visualizer(window=window)

    def wait(self) -> None:
        """Block until the server exits (Ctrl-C raises KeyboardInterrupt here), then raise."""
        self.proc.wait()
        raise self._exited()

    def close(self) -> None:
        """Stop the child and close every visualizer's socket."""
        for window in self._windows:
            window.close()
        if self.proc.stdin is not None:
            with contextlib.suppress(OSError):
                self.proc.stdin.close()  # the child exits at end of file
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._drainer.join(timeout=5)  # it ends at the child's end of output
        if self.proc.stdout is not None and not self._drainer.is_alive():
            self.proc.stdout.close()

    def __enter__(self) -> LoopbackServer:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()
        import zmq

        if exc_type is not None and issubclass(exc_type, zmq.Again):
            raise RenderError(f"meshcat server did not answer within {self.timeout:g} s") from None


def show(vis, scene: Scene, *, speed: float = 1.0, loop: bool = True) -> None:
    """Draw ``scene`` on ``vis`` and start its animation, ``speed`` times real time."""
    scene.draw(vis)
    vis.set_animation(scene.animation(speed), play=True, repetitions=FOREVER if loop else 1)


def play(
    result: Any,
    *,
    robot: Robot | None = None,
    speed: float = 1.0,
    loop: bool = True,
    open_browser: bool = False,
    fps: float = 30,
    object_height: float = 0.3,
    marker_radius: float = 0.04,
) -> int:
    """Serve the run on 127.0.0.1 and play it in the browser until Ctrl-C.

    Starts meshcat's server on 127.0.0.1 only (ZMQ and HTTP), draws the run, hands it to
    meshcat's animation player, prints the page's URL (``http://127.0.0.1:<port>/static/``)
    and serves until interrupted. A browser that opens the page plays the run from its
    start at ``speed`` times real time; the page's "Animations" panel pauses, scrubs and
    replays it. The server stops when this returns.

    Parameters
    ----------
    result : ffdock.simulate.Result
        The run (see :mod:`ffdock.viz.scene` for the attributes read).
    robot : Robot, optional
        Default ``load_robot(result.urdf, tips=result.tips)``.
    speed : float
        Simulated seconds per second of replay: 1 real time, 0.5 half speed.
    loop : bool
        Repeat the run in the browser; ``False`` plays it once and holds the last frame.
    open_browser : bool
        Also open the URL in the default web browser.
    fps : float
        Frames per simulated second, s^-1.
    object_height, marker_radius : float
        As in :class:`ffdock.viz.scene.Scene`, m.

    Returns
    -------
    int
        0, after Ctrl-C, for use as a command's exit status.

    Raises
    ------
    InputError
        meshcat is not installed, a parameter is out of range, or ``result`` is malformed.
    RenderError
        The server failed to start, stopped answering, or exited.
    """
    speed = check_number("speed", speed, **POSITIVE)
    scene = Scene(
        result, robot=robot, fps=fps, object_height=object_height, marker_radius=marker_radius
    )
    try:
        with LoopbackServer() as server:
            show(server.visualizer(), scene, speed=speed, loop=loop)
            print(f"ffdock replay at {server.web_url} (Ctrl-C to stop)", flush=True)
            if open_browser:
                import webbrowser

                webbrowser.open(server.web_url, new=2)
            server.wait()
    except KeyboardInterrupt:
        print("replay stopped", flush=True)
    return 0
