"""The 3-D replay: a self-contained HTML file, a real headless-Chromium render, live play.

The runs here are stand-ins built from the real robot's kinematics (the joints sweep so
that the tips squeeze a box held between them), with the attributes of
``ffdock.simulate.Result``; nothing here depends on the simulator.
"""

from __future__ import annotations

import _thread
import base64
import html.parser
import os
import re
import sys
import threading
import time
import types
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import ffdock
from ffdock import viz  # meshcat is in the test extra: no skip that could hide the browser test
from ffdock.dynamics import q_from_paper, tip_position
from ffdock.errors import InputError

K_G = 100.0  # N/m, gripper stiffness of Table II: force = K_G * compression
F_LIM = 40.0  # N

#: Link colours of urdf/dual_arm_free_flyer.urdf (RGB in [0, 1]).
LINK_COLOURS = {
    "right_upper_arm": (0.12, 0.35, 0.85),
    "right_forearm": (0.10, 0.75, 0.85),
    "left_upper_arm": (0.85, 0.15, 0.15),
    "left_forearm": (0.95, 0.55, 0.10),
}
OBJECT_COLOUR = (0.24, 0.67, 0.36)  # viz._OBJECT_COLOR


@pytest.fixture(scope="module")
def robot():
    return ffdock.load_robot()


def standin_run(robot, duration: float = 2.75, samples: int = 276):
    """A run-like namespace: joints sweep from Table I's angles, the tips squeeze the box.

    Starts at base (0, 0, 0), right/left shoulder 30 deg, elbow 35 deg (tips at
    (+-0.5932, 0.4718) m); the object sits midway, its width the tip distance, and each
    gripper's compression is how far its tip has moved in past the object's face.
    """
    data = robot.data()
    t = np.linspace(0.0, duration, samples)
    q, tip = [], []
    for tk in t:
        s = min(tk / 2.0, 1.0)
        joints = {
            "right_shoulder": np.deg2rad(30 + 25 * s),
            "right_elbow": np.deg2rad(35 + 40 * s),
            "left_shoulder": np.deg2rad(30 + 25 * s),
            "left_elbow": np.deg2rad(35 + 40 * s),
        }
        qk = q_from_paper(robot, [0.01 * tk, -0.005 * tk, 0.02 * tk], joints)
        q.append(qk)
        tip.append([tip_position(robot, data, qk, arm) for arm in range(2)])
    q, tip = np.array(q), np.array(tip)
    width = float(tip[0, 0, 0] - tip[0, 1, 0])
    obj = np.zeros((samples, 3))
    obj[:, 0:2] = tip.mean(axis=1)
    half = np.abs(tip[:, 0, 0] - tip[:, 1, 0]) / 2
    compression = np.repeat(np.maximum(width / 2 - half, 0.0)[:, None], 2, axis=1)
    tip_ref = tip + 0.02 * np.sin(3 * t)[:, None, None]
    return types.SimpleNamespace(
        t=t, q=q, tip=tip, tip_ref=tip_ref, force=K_G * compression,
        compression=compression, obj=obj, obj_width=width, F_lim=F_LIM, urdf=robot.source,
    )  # fmt: skip


def test_standin_starts_where_the_paper_does(robot):
    run = standin_run(robot, samples=5)
    np.testing.assert_allclose(run.tip[0], [[0.5932, 0.4718], [-0.5932, 0.4718]], atol=2e-4)
    assert run.obj_width == pytest.approx(1.1864, abs=2e-4)


# --------------------------------------------------------------------------- the HTML file


class _Tags(html.parser.HTMLParser):
    """Every start tag with its attributes (script bodies are not parsed as markup)."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.script_bytes = 0
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, {k: v or "" for k, v in attrs}))
        self._in_script = tag == "script"

    def handle_endtag(self, tag):
        self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.script_bytes += len(data)


def _commands(page: str) -> list[dict]:
    """The meshcat commands embedded in a static page (base64 msgpack in fetch() calls)."""
    import umsgpack

    ext = {code: (lambda e: e.data) for code in range(-128, 128)}
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", page)
    return [umsgpack.unpackb(base64.b64decode(b), ext_handlers=ext) for b in blobs]


def test_replay_html_is_one_self_contained_file(robot, tmp_path):
    # The full run length at a simulator-like 1 kHz output rate.
    run = standin_run(robot, duration=2.75, samples=2751)
    out = viz.write_html(run, tmp_path / "replay.html", robot=robot, fps=30)
    assert out == tmp_path / "replay.html"
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]  # no temp file left
    size = out.stat().st_size
    assert size < 20 * 1024 * 1024, f"replay is {size / 1e6:.1f} MB"
    page = out.read_text(encoding="utf-8")

    # Nothing is loaded from anywhere: no script src, no stylesheet link, at all.
    parser = _Tags()
    parser.feed(page)
    for tag, attrs in parser.tags:
        if tag == "script":
            assert "src" not in attrs, f"script loads {attrs['src']}"
        if tag == "link":
            assert "href" not in attrs, f"link loads {attrs['href']}"
        for value in attrs.values():
            assert not re.match(r"\s*(https?:)?//", value), f"<{tag}> points at {value}"
    tag_re = r"<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*[\"']?\s*https?://"
    assert re.search(tag_re, page, re.IGNORECASE) is None
    assert parser.script_bytes > 500_000  # meshcat's main.min.js, inlined
    assert "new MeshCat.Viewer" in page

    # It holds the animation: one keyframe per 1/30 s of the run, for robot and object.
    (anim,) = [c for c in _commands(page) if c["type"] == "set_animation"]
    assert anim["options"]["play"] is True
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    frames = int(np.floor(2.75 * 30 + 1e-9)) + 2  # every 1/30 s, and the end (2.75 s)
    for path in ("/meshcat/robot/visuals/right_forearm_0", "/meshcat/object"):
        assert clips[path]["fps"] == 30
        tracks = {t["name"]: t for t in clips[path]["tracks"]}
        assert len(tracks[".position"]["keys"]) == frames
    # The object's width follows the grasp: obj_width - c_right - c_left at the end.
    scale = {t["name"]: t for t in clips["/meshcat/object"]["tracks"]}[".scale"]["keys"]
    squeezed = (run.obj_width - run.compression[-1].sum()) / run.obj_width
    assert scale[0]["value"][0] == pytest.approx(1.0)
    assert scale[-1]["value"][0] == pytest.approx(squeezed, rel=1e-6)
    # The tip paths are drawn: actual (Line) and reference (dashed LineSegments).
    kinds = {c["path"]: c["object"]["object"]["type"] for c in _commands(page)
             if c["type"] == "set_object" and "/paths/" in c["path"]}  # fmt: skip
    assert kinds["/meshcat/paths/actual/right_tip"] == "Line"
    assert kinds["/meshcat/paths/reference/left_tip"] == "LineSegments"


def test_record_animation_samples_the_run_at_fps(robot):
    import meshcat.animation

    run = standin_run(robot, duration=1.0, samples=101)
    anim = viz.record_animation(run, robot=robot, fps=20)
    assert isinstance(anim, meshcat.animation.Animation)
    clip = anim.clips[next(p for p in anim.clips if p.lower() == "/meshcat/object")]
    assert clip.tracks["position"].frames == list(range(21))  # 1 s on the grid: no extra
    # The marker turns from gold (below F_lim) to magenta (at the limit) with the force.
    low = [p for p in anim.clips if p.lower() == "/meshcat/contacts/right_tip/below"][0]
    assert anim.clips[low].tracks["scale"].values[0][0] == pytest.approx(1e-4)  # no contact


def test_bad_inputs_are_named(robot, tmp_path, monkeypatch):
    run = standin_run(robot, samples=5)
    broken = types.SimpleNamespace(**{k: v for k, v in vars(run).items() if k != "force"})
    with pytest.raises(InputError, match="force"):
        viz.write_html(broken, tmp_path / "x.html", robot=robot)
    # A missing directory is created, as for the other outputs.
    assert viz.write_html(run, tmp_path / "new" / "x.html", robot=robot).is_file()
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(InputError, match=r"meshcat: is not installed; .*ffdock\[viz\]"):
        viz.write_html(run, tmp_path / "x.html", robot=robot)


def test_missing_chromium_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(viz.shutil, "which", lambda name: None)
    with pytest.raises(InputError, match="chromium"):
        viz.find_chromium()


# --------------------------------------------------------------------------- headless Chromium


def _in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def _chromium() -> str:
    try:
        return viz.find_chromium()
    except InputError as exc:
        if _in_ci():
            pytest.fail(f"chromium not installed, and CI is set so this must run: {exc}")
        pytest.skip(f"chromium not installed: {exc}")


def _colour_mask(rgb: np.ndarray, colour, tol: float = 0.05) -> np.ndarray:
    """Pixels of ``colour`` under any shading: same chromaticity, and saturated."""
    chroma = rgb / np.maximum(rgb.sum(axis=-1, keepdims=True), 1e-6)
    target = np.asarray(colour) / np.sum(colour)
    saturated = rgb.max(axis=-1) - rgb.min(axis=-1) > 0.25
    return (np.linalg.norm(chroma - target, axis=-1) < tol) & saturated


def test_replay_screenshot_in_chromium(robot, tmp_path, capsys):
    _chromium()
    import matplotlib.image

    run = standin_run(robot)
    png = viz.make_readme_screenshot(
        run, tmp_path / "replay.png", robot=robot, html_path=tmp_path / "replay.html"
    )
    rgb = matplotlib.image.imread(png)[..., :3].astype(float)
    height, width = rgb.shape[:2]
    assert (width, height) == (1280, 720)
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 100, "the frame is blank"

    centroids, counts = {}, {}
    for name, colour in LINK_COLOURS.items():
        mask = _colour_mask(rgb, colour)
        counts[name] = int(mask.sum())
        assert counts[name] > 500, f"{name}: only {counts[name]} pixels of its colour"
        ys, xs = np.nonzero(mask)
        # Drawn in the centre part of the frame...
        assert 0.1 * width < xs.min() and xs.max() < 0.9 * width, name
        assert 0.05 * height < ys.min() and ys.max() < 0.95 * height, name
        centroids[name] = (xs.mean(), ys.mean())
    ys, xs = np.nonzero(_colour_mask(rgb, OBJECT_COLOUR))
    assert len(xs) > 5000, "the object is not drawn"
    # ...and seen from +z: world +x to the right (right arm right of the left arm), world
    # +y up (the object, ahead of the base, above the upper arms).
    assert centroids["right_upper_arm"][0] > centroids["left_upper_arm"][0] + 100
    assert centroids["right_forearm"][0] > centroids["left_forearm"][0] + 100
    assert ys.mean() < min(centroids["right_upper_arm"][1], centroids["left_upper_arm"][1])
    total = sum(counts.values())
    with capsys.disabled():  # shown in a plain `pytest` run, so a CI log proves it ran
        print(f"\nchromium screenshot test ran: {total} link-colour pixels {counts}")


# --------------------------------------------------------------------------- live play


def _listeners(port: int) -> list[str]:
    """Local addresses (hex, as in /proc/net/tcp*) listening on ``port`` (Linux)."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            address, hexport = fields[1].rsplit(":", 1)
            if int(hexport, 16) == port and fields[3] == "0A":  # 0A: LISTEN
                found.append(address)
    return found


def test_meshcat_server_listens_on_loopback_only():
    with viz._LocalServer() as server:
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        assert server.web_url.startswith("http://127.0.0.1:")
        opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with opener.open(server.web_url, timeout=10) as response:
            assert response.status == 200
            assert b"MeshCat" in response.read()
        if Path("/proc/net/tcp").exists():
            for url in (server.web_url, server.zmq_url):
                port = urllib.parse.urlsplit(url).port
                assert _listeners(port) == ["0100007F"], url  # 127.0.0.1, IPv4 only
    assert server.proc.poll() is not None, "the server outlived its context"


class _Watchdog:
    """Interrupt the test (as Ctrl-C would) after ``seconds``, so a hang cannot last."""

    def __init__(self, seconds: float) -> None:
        self.fired = False
        self._timer = threading.Timer(seconds, self._fire)

    def _fire(self) -> None:
        self.fired = True
        _thread.interrupt_main()

    def __enter__(self) -> _Watchdog:
        self._timer.start()
        return self

    def __exit__(self, *exc) -> None:
        self._timer.cancel()


def test_play_once_on_localhost(robot, capsys):
    run = standin_run(robot, duration=0.5, samples=51)
    start = time.monotonic()
    with _Watchdog(45) as watchdog:
        status = viz.play(run, robot=robot, speed=20.0, loop=False)
    assert not watchdog.fired, "play() hung"
    assert status == 0
    out = capsys.readouterr().out
    urls = re.findall(r"https?://\S+", out)
    assert urls, out
    assert all(u.startswith("http://127.0.0.1:") for u in urls), urls
    assert time.monotonic() - start < 30


def test_play_loops_until_ctrl_c(robot, capsys):
    run = standin_run(robot, duration=0.3, samples=31)
    interrupt = threading.Timer(2.0, _thread.interrupt_main)  # Ctrl-C after 2 s
    interrupt.start()
    try:
        with _Watchdog(45) as watchdog:
            status = viz.play(run, robot=robot, speed=1.0, loop=True)
    finally:
        interrupt.cancel()
    assert not watchdog.fired
    assert status == 0
    assert "replay stopped" in capsys.readouterr().out
