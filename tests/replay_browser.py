"""A replay page in headless Chromium (Playwright): seek it, hide nodes, take pictures.

The browser test (``tests/test_viz.py``) and the README's picture both go through
:class:`ReplayPage`. Run as a script, this file makes that picture::

    python tests/replay_browser.py [docs/replay.png]

simulates the ``paper`` scenario, writes its replay with :func:`ffdock.viz.write_html`
and saves the last frame (the object docked), 1280 x 720 pixels.

Playwright drives Debian's ``chromium`` (no browser of its own is downloaded), headless,
with software WebGL (SwiftShader) and no network side traffic.
"""

from __future__ import annotations

import base64
import io
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

#: Flags for Chromium: no sandbox (root in a container), no GPU but WebGL through SwiftShader
#: (software), and no background traffic (without a network, Chromium stalls on it).
CHROMIUM_ARGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
)

#: Longest wait for the browser to start, the page to load and its commands to run, ms.
TIMEOUT_MS = 60_000

# Counts the meshcat commands the page has run: wraps its viewer's handle_command as soon as
# the page's script assigns `var viewer = new MeshCat.Viewer(...)` (a global, so a setter on
# window sees it). The page's commands arrive as fetch() promises, in no set order.
_COUNT_COMMANDS_JS = """
(() => {
  let viewer;
  window.__commands_run = 0;
  Object.defineProperty(window, "viewer", {
    configurable: true,
    get: () => viewer,
    set: (v) => {
      viewer = v;
      const handle = v.handle_command.bind(v);
      v.handle_command = (cmd) => { handle(cmd); window.__commands_run += 1; };
    },
  });
})();
"""
_TWO_FRAMES_JS = "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"


def find_chromium() -> str | None:
    """Path of Debian's ``chromium`` (or ``chromium-browser``), or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def chromium_for_test() -> str:
    """:func:`find_chromium` for a test: skip it without chromium, but fail it where ``CI`` is
    set (to anything but empty, 0, false or no), since CI installs chromium to run it."""
    import pytest

    found = find_chromium()
    if found is None:
        if os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no"):
            pytest.fail("chromium is not installed, and CI is set so this test must run")
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    return found


def page_commands(page: str) -> list[dict]:
    """The meshcat commands a static page embeds (base64 msgpack in fetch() calls), in order."""
    import umsgpack

    ext = {code: (lambda e: e.data) for code in range(-128, 128)}
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", page)
    return [umsgpack.unpackb(base64.b64decode(b), ext_handlers=ext) for b in blobs]


class ReplayPage:
    """A replay from :func:`ffdock.viz.write_html` open in headless Chromium, animation paused.

    Use as a context manager. On entry the page has run every command it embeds; its
    animation is then paused, at its start.

    Parameters
    ----------
    html : str or Path
        The replay file.
    size : (int, int)
        Viewport width and height, pixels (device scale 1).
    chromium : str, optional
        Browser binary; default :func:`find_chromium`.
    """

    def __init__(self, html, size=(1280, 720), chromium=None) -> None:
        self.html = Path(html).resolve()
        self.size = (int(size[0]), int(size[1]))
        self.chromium = chromium or find_chromium()
        if self.chromium is None:
            raise FileNotFoundError("no chromium on PATH (Debian: apt-get install chromium)")
        self.commands = page_commands(self.html.read_text(encoding="utf-8"))

    def __enter__(self) -> ReplayPage:
        from playwright.sync_api import sync_playwright

        self._pw = sync_playwright().start()
        try:
            self._browser = self._pw.chromium.launch(
                executable_path=self.chromium,
                headless=True,
                args=list(CHROMIUM_ARGS),
                timeout=TIMEOUT_MS,
            )
            width, height = self.size
            self.page = self._browser.new_page(
                viewport={"width": width, "height": height}, device_scale_factor=1
            )
            self.page.set_default_timeout(TIMEOUT_MS)
            self.page.add_init_script(_COUNT_COMMANDS_JS)
            self.page.goto(self.html.as_uri())
            self.page.wait_for_function(
                "n => window.__commands_run === n", arg=len(self.commands), timeout=TIMEOUT_MS
            )
            self.page.evaluate("viewer.animator.pause()")
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> None:
        browser = getattr(self, "_browser", None)
        if browser is not None:
            browser.close()
        self._pw.stop()

    @property
    def duration(self) -> float:
        """Length of the page's animation, s (of replay)."""
        return float(self.page.evaluate("viewer.animator.duration"))

    def hide(self, *paths: str) -> None:
        """Hide the nodes at ``paths`` (e.g. ``/meshcat/robot``), as meshcat's own command does."""
        for path in paths:
            self.page.evaluate(
                "p => viewer.handle_command("
                "{type: 'set_property', path: p, property: 'visible', value: false})",
                path,
            )

    def png(self, time: float) -> bytes:
        """The page at ``time`` s of its animation, drawn, as PNG bytes."""
        self.page.evaluate("t => viewer.animator.seek(t)", float(time))
        self.page.evaluate(_TWO_FRAMES_JS)  # seek marks the scene dirty; let it be drawn
        return self.page.screenshot(type="png")

    def rgb(self, time: float) -> np.ndarray:
        """:meth:`png` as an array (height, width, 3) of RGB in [0, 1]."""
        import matplotlib.image

        return matplotlib.image.imread(io.BytesIO(self.png(time)), format="png")[..., :3]


def main(argv: list[str] | None = None) -> int:
    """Make the README's picture: the ``paper`` run's last frame."""
    from ffdock.io import atomic_write_bytes
    from ffdock.scenario import load_scenario
    from ffdock.simulate import simulate
    from ffdock.viz import write_html

    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0] if args else Path(__file__).resolve().parents[1] / "docs" / "replay.png")
    result = simulate(load_scenario("paper"))
    with tempfile.TemporaryDirectory(prefix="ffdock-replay-") as tmp:
        html = write_html(result, Path(tmp) / "replay.html")
        with ReplayPage(html) as page:
            atomic_write_bytes(out, page.png(page.duration))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
