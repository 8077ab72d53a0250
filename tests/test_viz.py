"""The 3-D replay: a self-contained HTML file, rendered in headless Chromium, and live play.

The runs here are stand-ins built from the real robot's kinematics (the joints sweep so
that the tips squeeze a box held between them), with the attributes of
``ffdock.simulate.Result``; nothing here depends on the simulator except the command-line
test of ``ffdock dock --viz``.
"""

from __future__ import annotations

import html.parser
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
import types
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import replay_browser  # tests/replay_browser.py: Playwright on Debian's chromium

import ffdock
import ffdock.errors
from ffdock import viz  # meshcat is in the test extra: no skip that could hide the browser test
from ffdock.dynamics import q_from_paper, tip_position
from ffdock.errors import InputError
from ffdock.grasp import Face
from ffdock.viz import live
from ffdock.viz.scene import Scene, _object_box, _object_faces

ROOT = Path(__file__).resolve().parents[1]
K_G = 100.0  # N/m, gripper stiffness of Table II: force = K_G * compression
F_LIM = 40.0  # N: the stand-in's force passes it at t = 1.85 s (16 N at 0.75 s, 43.7 N at 2.5 s)
OBJECT_HEIGHT = 0.3  # m, write_html's default

#: Link colours of urdf/dual_arm_free_flyer.urdf (RGB in [0, 1]); its base is grey.
LINK_COLOURS = {
    "right_upper_arm": (0.12, 0.35, 0.85),
    "right_forearm": (0.10, 0.75, 0.85),
    "left_upper_arm": (0.85, 0.15, 0.15),
    "left_forearm": (0.95, 0.55, 0.10),
}
OBJECT_COLOUR = (0x3D / 255, 0xAA / 255, 0x5C / 255)  # green, as the README says
BELOW_LIMIT_COLOUR = (0xF2 / 255, 0xC1 / 255, 0x2E / 255)  # gold
AT_LIMIT_COLOUR = (0xD8 / 255, 0x1B / 255, 0x8C / 255)  # magenta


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
    faces = (Face((1.0, 0.0), width / 2), Face((-1.0, 0.0), width / 2))
    return types.SimpleNamespace(
        t=t, q=q, tips=robot.tips, tip=tip, tip_ref=tip_ref, force=K_G * compression,
        compression=compression, obj=obj, faces=faces, F_lim=F_LIM, urdf=robot.source,
    )  # fmt: skip


def width(run) -> float:
    """The stand-in object's uncompressed width along its x-axis, m."""
    return run.faces[0].offset + run.faces[1].offset


def test_standin_starts_where_the_paper_does(robot):
    run = standin_run(robot, samples=5)
    np.testing.assert_allclose(run.tip[0], [[0.5932, 0.4718], [-0.5932, 0.4718]], atol=2e-4)
    assert width(run) == pytest.approx(1.1864, abs=2e-4)


# --------------------------------------------------------------------------- the scene


def test_a_result_without_faces_is_refused_by_name(robot):
    run = vars(standin_run(robot, samples=5))
    run.pop("faces")
    with pytest.raises(InputError, match="result: has no faces"):
        _object_faces(types.SimpleNamespace(**run))


def test_object_box_has_a_face_per_arm_moved_in_by_its_compression():
    # Three arms: on the +x, -x and +y faces (the last normal 5 deg off the axis).
    a = np.deg2rad(5.0)
    run = types.SimpleNamespace(
        normals=np.array([[1.0, 0.0], [-1.0, 0.0], [np.sin(a), np.cos(a)]]),
        offsets=np.array([0.3, 0.2, 0.1]),
    )
    compression = np.array([[0.0, 0.0, 0.0], [0.05, 0.01, 0.02]])
    box = _object_box(run, compression, default_half=0.7)
    # [frame, lo/hi, axis]: -y mirrors +y's offset, uncompressed; no default needed.
    np.testing.assert_allclose(box[0], [[-0.2, -0.1], [0.3, 0.1]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(box[1], [[-0.19, -0.1], [0.25, 0.08]], rtol=0, atol=1e-15)
    # Two arms on one face: it lies at the deepest press. No face on y: the default.
    run = types.SimpleNamespace(
        normals=np.array([[1.0, 0.0], [1.0, 0.0]]), offsets=np.array([0.3, 0.3])
    )
    box = _object_box(run, np.array([[0.01, 0.04]]), default_half=0.15)
    np.testing.assert_allclose(box[0], [[-0.3, -0.15], [0.26, 0.15]], rtol=0, atol=1e-15)


def test_resampling_interpolates_configurations_on_their_manifold(robot):
    # Five samples, 0.25 s apart, with the base turning 0.6 rad between two of them.
    t = np.linspace(0.0, 1.0, 5)
    base_phi = np.array([0.0, 0.6, 1.2, 1.3, 1.3])
    joints = np.deg2rad(
        [[30, 35, 30, 35], [40, 45, 30, 35], [50, 60, 40, 45], [55, 75, 55, 75], [55, 75, 55, 75]]
    )
    names = ("right_shoulder", "right_elbow", "left_shoulder", "left_elbow")
    q = np.array([q_from_paper(robot, [0.1 * k, 0.0, phi], dict(zip(names, j, strict=True)))
                  for k, (phi, j) in enumerate(zip(base_phi, joints, strict=True))])  # fmt: skip
    run = standin_run(robot, duration=1.0, samples=5)
    run.q = q
    frames = Scene(run, robot=robot, fps=10).frames
    np.testing.assert_allclose(frames.t, np.arange(11) / 10, rtol=0, atol=1e-15)
    # The planar root's (cos, sin) stay on the unit circle and the angle moves linearly;
    # the joints are interpolated linearly (round-off only: 1e-12).
    np.testing.assert_allclose(np.linalg.norm(frames.q[:, 2:4], axis=1), 1.0, rtol=0, atol=1e-12)
    phi = np.arctan2(frames.q[:, 3], frames.q[:, 2])
    np.testing.assert_allclose(phi, np.interp(frames.t, t, base_phi), rtol=0, atol=1e-12)
    for j in range(4, robot.nq):
        np.testing.assert_allclose(frames.q[:, j], np.interp(frames.t, t, q[:, j]), atol=1e-12)
    np.testing.assert_allclose(
        frames.force[:, 1], np.interp(frames.t, t, run.force[:, 1]), atol=1e-12
    )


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


def test_replay_html_is_one_self_contained_file(robot, tmp_path):
    # The full run length at a simulator-like 1 kHz output rate.
    run = standin_run(robot, duration=2.75, samples=2751)
    out = viz.write_html(run, tmp_path / "replay.html", robot=robot, fps=30)
    assert out == tmp_path / "replay.html"
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]  # no temp file left
    size = out.stat().st_size
    assert size < viz.MAX_HTML_BYTES == 20 * 1024 * 1024, f"replay is {size / 1e6:.1f} MB"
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
    assert parser.script_bytes > 500_000  # meshcat's main.min.js, inlined
    assert "new MeshCat.Viewer" in page

    commands = replay_browser.page_commands(page)
    # The robot is drawn from its URDF's visuals, one node per visual geometry.
    visuals = pin.buildGeomFromUrdf(robot.model, robot.source, pin.GeometryType.VISUAL)
    drawn = {c["path"] for c in commands if c["type"] == "set_object"}
    robot_nodes = {p for p in drawn if p.startswith("/meshcat/robot/visuals/")}
    assert robot_nodes == {f"/meshcat/robot/visuals/{g.name}" for g in visuals.geometryObjects}
    # The tip paths are drawn: actual (Line) and reference (dashed LineSegments).
    kinds = {
        c["path"]: c["object"]["object"]["type"] for c in commands if c["type"] == "set_object"
    }
    assert kinds["/meshcat/paths/actual/right_tip"] == "Line"
    assert kinds["/meshcat/paths/reference/left_tip"] == "LineSegments"

    # It holds the animation: one keyframe per 1/30 s of the run, for robot and object.
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert anim["options"] == {"play": True, "repetitions": 1}
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    frames = int(np.floor(2.75 * 30 + 1e-9)) + 2  # every 1/30 s, and the end (2.75 s)
    for path in ("/meshcat/robot/visuals/right_forearm_0", "/meshcat/object"):
        assert clips[path]["fps"] == 30
        tracks = {t["name"]: t for t in clips[path]["tracks"]}
        assert len(tracks[".position"]["keys"]) == frames
    # The object's width follows the grasp: width - c_right - c_left at the end, and
    # the box stays centred on the object's pose (both grippers compress equally).
    tracks = {t["name"]: t["keys"] for t in clips["/meshcat/object"]["tracks"]}
    squeezed = (width(run) - run.compression[-1].sum()) / width(run)
    assert tracks[".scale"][0]["value"] == pytest.approx([1.0, 1.0, 1.0])
    assert tracks[".scale"][-1]["value"] == pytest.approx([squeezed, 1.0, 1.0], rel=1e-12)
    assert tracks[".position"][-1]["value"] == pytest.approx([*run.obj[-1, :2], 0.0], abs=1e-12)


def test_record_animation_samples_the_run_at_fps(robot):
    import meshcat.animation

    run = standin_run(robot, duration=1.0, samples=101)
    anim = viz.record_animation(run, robot=robot, fps=20)
    assert isinstance(anim, meshcat.animation.Animation)
    clips = {path.lower(): clip for path, clip in anim.clips.items()}
    assert clips["/meshcat/object"].tracks["position"].frames == list(range(21))  # 1 s on the grid
    # No contact at t = 0: the marker is shrunk out of sight; later it shows below F_lim.
    below = clips["/meshcat/contacts/right_tip/below"].tracks["scale"].values
    assert below[0] == [1e-4] * 3
    ratio = run.force[50, 0] / F_LIM  # t = 0.5 s, frame 10: 0.26 of F_lim, above the 0.15 floor
    assert below[10] == pytest.approx([ratio] * 3, rel=1e-12)


def test_bad_inputs_are_named(robot, tmp_path, monkeypatch):
    run = standin_run(robot, samples=5)
    broken = types.SimpleNamespace(**{k: v for k, v in vars(run).items() if k != "force"})
    with pytest.raises(InputError, match="force"):
        viz.write_html(broken, tmp_path / "x.html", robot=robot)
    wrong_tips = types.SimpleNamespace(**{**vars(run), "tips": ("left_tip", "right_tip")})
    with pytest.raises(InputError, match=r"result.tips: got \('left_tip', 'right_tip'\)"):
        viz.write_html(wrong_tips, tmp_path / "x.html", robot=robot)
    one_face = types.SimpleNamespace(**{**vars(run), "faces": _object_faces(run)[:1]})
    with pytest.raises(InputError, match="result.faces: has 1 entries; expected 2"):
        viz.write_html(one_face, tmp_path / "x.html", robot=robot)
    with pytest.raises(InputError, match=r"fps: got 0; expected a finite number > 0"):
        viz.write_html(run, tmp_path / "x.html", robot=robot, fps=0)
    with pytest.raises(InputError, match=r"speed: got -1\.0; expected a finite number > 0"):
        viz.play(run, robot=robot, speed=-1.0)  # refused before any server starts
    # A missing directory is created, as for the other outputs.
    assert viz.write_html(run, tmp_path / "new" / "x.html", robot=robot).is_file()
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(InputError, match=r"meshcat: is not installed; .*ffdock\[viz\]"):
        viz.write_html(run, tmp_path / "x.html", robot=robot)


def test_render_error_is_the_errors_module_one():
    assert viz.RenderError is ffdock.errors.RenderError


def test_the_package_drives_no_browser():
    # Issue 15: a browser is driven by the tests (Playwright), never by ffdock itself: no
    # Chrome DevTools protocol (its flag, its methods) and no browser driver under src/.
    markers = ("remote-debugging", "devtools", "page.navigate", "runtime.evaluate")
    for path in (ROOT / "src" / "ffdock").rglob("*.py"):
        text = path.read_text(encoding="utf-8").lower()
        for word in (*markers, "playwright", "selenium", "pyppeteer"):
            assert word not in text, f"{path.relative_to(ROOT)} mentions {word}"


# --------------------------------------------------------------------------- headless Chromium


def _project(points: np.ndarray, commands: list[dict], size: tuple[int, int]) -> np.ndarray:
    """Pixels (n, 2), x right and y down, of world points (n, 3) m, through the page's camera.

    Written from meshcat's viewer (its ``index.js``), not from ffdock: the page's scene is
    three.js's, turned by -90 deg about x (three.js is y-up: meshcat (x, y, z) is three.js
    (x, z, -y)); the camera hangs under ``/Cameras/default/rotated``, which turns it back,
    so its ``position`` property is in three.js's world axes; the orbit controls aim it at
    the origin with three.js's up (0, 1, 0); it is a perspective camera of vertical field
    of view ``fov`` on a viewport of the page's size. ffdock's ``/meshcat`` transform
    (it shifts the run to the origin) applies to every point drawn under it.
    """
    camera = {c["property"]: c["value"] for c in commands
              if c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"}  # fmt: skip
    (shift,) = [np.reshape(c["matrix"], (4, 4)).T for c in commands
                if c["type"] == "set_transform" and c["path"] == "/meshcat"]  # fmt: skip
    p = points @ shift[0:3, 0:3].T + shift[0:3, 3]
    p = np.column_stack([p[:, 0], p[:, 2], -p[:, 1]])
    eye = np.asarray(camera["position"], dtype=float)
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = p - eye
    depth = rel @ forward
    tan = np.tan(np.radians(camera["fov"]) / 2)
    width, height = size
    x = (rel @ right) / (depth * tan * width / height)
    y = (rel @ up) / (depth * tan)
    return np.column_stack([(x + 1) / 2 * width, (1 - y) / 2 * height])


def _hue(rgb: np.ndarray) -> np.ndarray:
    """Hue in degrees [0, 360) of RGB values (..., 3)."""
    r, g, b = np.moveaxis(np.asarray(rgb, dtype=float), -1, 0)
    return np.degrees(np.arctan2(np.sqrt(3) * (g - b), 2 * r - g - b)) % 360


def _patch(rgb: np.ndarray, xy: np.ndarray, r: int = 2) -> np.ndarray:
    """The (2r+1)^2 pixels (n, 3) around pixel ``xy``."""
    x, y = (int(v) for v in np.floor(xy))
    height, width = rgb.shape[:2]
    assert r <= x < width - r and r <= y < height - r, f"pixel {xy} is off the picture"
    return rgb[y - r : y + r + 1, x - r : x + r + 1].reshape(-1, 3)


# Hue, not RGB: meshcat's Phong lighting scales a colour and its highlights and the
# translucent object's blending add grey-white, neither of which moves the hue much. The
# closest two colours drawn are the left forearm's orange (32 deg) and the gold of a marker
# below F_lim (45 deg): half their distance.
HUE_TOLERANCE = 6.0  # deg
SATURATED = 0.2  # max - min of RGB: coloured, not the grey-white background (< 0.05)
DRAWN = 0.1  # largest |RGB change| from the empty scene, where something is drawn
MAJORITY = 0.6  # of a patch: a 1-pixel path line may cross it


def _shows(rgb, empty, xy, colour) -> bool:
    """Whether most of the patch at ``xy`` is drawn (not the empty scene) in ``colour``'s hue."""
    here, there = _patch(rgb, xy), _patch(empty, xy)
    drawn = np.abs(here - there).max(axis=1) > DRAWN
    off = np.abs((_hue(here) - _hue(colour) + 180) % 360 - 180)
    coloured = (here.max(axis=1) - here.min(axis=1) > SATURATED) & (off < HUE_TOLERANCE)
    return float(np.mean(drawn & coloured)) >= MAJORITY


def _shows_nothing(rgb, empty, xy) -> bool:
    """Whether the patch at ``xy`` is the empty scene's (to 8-bit rounding and anti-aliasing)."""
    return float(np.abs(_patch(rgb, xy) - _patch(empty, xy)).max()) < 0.05


def _expected(robot, run, k: int) -> dict[str, list[np.ndarray]]:
    """Where sample ``k`` of the run puts what is drawn: world points (n, 3) m, by what."""
    model, data = robot.model, robot.model.createData()
    visuals = pin.buildGeomFromUrdf(model, robot.source, pin.GeometryType.VISUAL)
    visual_data = visuals.createData()
    pin.forwardKinematics(model, data, run.q[k])
    pin.updateGeometryPlacements(model, data, visuals, visual_data)
    x, y, _ = run.obj[k]  # the stand-in's object does not turn (phi = 0)
    half = width(run) / 2 - run.compression[k]  # (n,): the faces, each moved in by its arm
    faces = [x + half[0], x - half[1]]
    out = {"object": [np.array([x, y, 0.0])], "inside": [], "outside": []}
    for face, outward in zip(faces, (1.0, -1.0), strict=True):
        # 4 cm either side of a squeezed face, off the tip's marker and paths (0.08 m up).
        out["inside"].append(np.array([face - 0.04 * outward, y + 0.08, 0.0]))
        out["outside"].append(np.array([face + 0.04 * outward, y + 0.08, 0.0]))
    for go, oMg in zip(visuals.geometryObjects, visual_data.oMg, strict=True):
        link = model.frames[go.parentFrame].name
        if link in LINK_COLOURS or link == "base":
            out[f"centre of {link}"] = [oMg.translation.copy()]
            length = 2 * go.geometry.halfSide[0] if link != "base" else 0.0
            along = np.linspace(-0.35, 0.35, 5 if length else 1) * length  # off the joints
            pts = [oMg.act(np.array([s, 0.0, 0.0])) for s in along]
            # Points under the translucent object are left out (its tint changes the hue).
            out[link] = [p for p in pts if not (abs(p[0] - x) < max(half) + 0.03 and abs(p[1] - y) < OBJECT_HEIGHT / 2 + 0.03)]  # fmt: skip
    out["markers"] = [np.array([*run.tip[k, arm], 0.05]) for arm in range(len(run.tips))]
    return out


def test_replay_renders_the_run_in_chromium(robot, tmp_path, capsys):
    """The robot, the object and the markers are drawn where the run says, at two times.

    Each probe is a world point projected through the page's camera (``_project``); it
    passes where the picture shows the expected colour there and the same page with
    everything hidden (the empty scene) does not.
    """
    chromium = replay_browser.chromium_for_test()
    run = standin_run(robot)
    html = viz.write_html(run, tmp_path / "replay.html", robot=robot)
    size = (1280, 720)
    times = (0.75, 2.5)  # s: on the 30 fps frame grid and on the stand-in's samples
    with replay_browser.ReplayPage(html, size=size, chromium=chromium) as page:
        pictures = [page.rgb(t) for t in times]
        page.hide("/meshcat/robot", "/meshcat/object", "/meshcat/contacts", "/meshcat/paths")
        empty = page.rgb(times[0])
        commands = page.commands
    assert pictures[0].shape == (size[1], size[0], 3)

    seen = {}
    for t, rgb in zip(times, pictures, strict=True):
        k = int(round(t / (run.t[1] - run.t[0])))
        assert run.t[k] == pytest.approx(t, abs=1e-12)
        where = {name: _project(np.array(pts), commands, size) if pts else np.empty((0, 2))
                 for name, pts in _expected(robot, run, k).items()}  # fmt: skip
        seen[t] = where
        for name, colour in LINK_COLOURS.items():
            assert len(where[name]) >= 2, f"{name} at {t} s: too few points off the object"
            for xy in where[name]:
                assert _shows(rgb, empty, xy, colour), f"{name} not drawn at {xy} at {t} s"
        for xy in where["base"]:  # grey: drawn, darker than the background, unsaturated
            here = _patch(rgb, xy)
            assert np.mean(np.abs(here - _patch(empty, xy)).max(axis=1) > DRAWN) >= MAJORITY
            assert np.all(here.max(axis=1) - here.min(axis=1) < SATURATED / 2), f"base at {t} s"
        for xy in [*where["object"], *where["inside"]]:
            assert _shows(rgb, empty, xy, OBJECT_COLOUR), f"object not drawn at {xy} at {t} s"
        for xy in where["outside"]:  # inside the uncompressed width: the squeeze is drawn
            assert _shows_nothing(rgb, empty, xy), f"something drawn at {xy} at {t} s"
        marker = BELOW_LIMIT_COLOUR if run.force[k, 0] < F_LIM else AT_LIMIT_COLOUR
        for xy in where["markers"]:
            assert _shows(rgb, empty, xy, marker), f"marker not drawn at {xy} at {t} s"
    # The two times differ where it matters: the links moved (so a still picture fails one
    # of them), and the markers changed colour.
    for name in LINK_COLOURS:
        key = f"centre of {name}"
        moved = float(np.linalg.norm(seen[times[0]][key] - seen[times[1]][key]))
        assert moved > 30, f"{name} moved only {moved:.0f} pixels"
    assert run.force[75, 0] < F_LIM <= run.force[250, 0]
    with capsys.disabled():  # shown in a plain `pytest` run, so a CI log proves it ran
        probes = sum(len(v) for w in seen.values() for n, v in w.items() if "centre" not in n)
        print(f"\nchromium replay test ran: {probes} probes at t = {times} s")


# --------------------------------------------------------------------------- live play


def _listening_sockets(port: int) -> list[tuple[str, str]]:
    """(local address in hex, socket inode) of each socket listening on ``port`` (Linux)."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            address, hexport = fields[1].rsplit(":", 1)
            if int(hexport, 16) == port and fields[3] == "0A":  # 0A: LISTEN
                found.append((address, fields[9]))
    return found


def _listeners(port: int) -> list[str]:
    """Local addresses (hex, as in /proc/net/tcp*) listening on ``port`` (Linux)."""
    return [address for address, _ in _listening_sockets(port)]


def _get(url: str) -> bytes:
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(url, timeout=10) as response:
        assert response.status == 200
        return response.read()


def test_meshcat_server_listens_on_loopback_only():
    with live.LoopbackServer() as server:
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        assert server.web_url.startswith("http://127.0.0.1:")
        assert b"MeshCat" in _get(server.web_url)
        if Path("/proc/net/tcp").exists():
            for url in (server.web_url, server.zmq_url):
                port = urllib.parse.urlsplit(url).port
                assert _listeners(port) == ["0100007F"], url  # 127.0.0.1, IPv4 only
    assert server.proc.poll() is not None, "the server outlived its context"


def test_live_scene_plays_through_meshcats_animation(robot):
    run = standin_run(robot, duration=0.5, samples=51)
    scene = Scene(run, robot=robot, fps=30)
    with live.LoopbackServer() as server:
        live.show(server.visualizer(), scene, speed=0.5, loop=True)
        page = server.visualizer().static_html()  # what a browser joining now receives
    (anim,) = [c for c in replay_browser.page_commands(page) if c["type"] == "set_animation"]
    assert anim["options"] == {"play": True, "repetitions": live.FOREVER}
    clip = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/object"]
    assert clip["fps"] == 15  # 30 frames per simulated second, at half speed
    keys = {t["name"]: t["keys"] for t in clip["tracks"]}[".position"]
    assert [k["time"] for k in keys] == list(range(16))  # 0.5 s: frames 0..15


def test_dock_viz_serves_on_loopback_until_ctrl_c(tmp_path):
    # `ffdock dock --viz` as a user runs it: the URL, then serving until SIGINT (Ctrl-C).
    env = {**os.environ, "PYTHONPATH": str(Path(ffdock.__file__).parents[1])}
    argv = ["dock", "--viz", "--speed", "0.5", "--no-plots", "--no-html", "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "ffdock", *argv, "--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    lines: queue.Queue[str | None] = queue.Queue()

    def read() -> None:
        for line in proc.stdout:
            lines.put(line)
        lines.put(None)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 300  # a bound for a hang, not a timing check
        url = None
        while url is None:
            line = lines.get(timeout=max(deadline - time.monotonic(), 0.01))
            assert line is not None, f"ffdock exited: {proc.wait()} {proc.stderr.read()}"
            found = re.search(r"ffdock replay at (\S+) \(Ctrl-C to stop\)", line)
            url = found and found.group(1)
        assert url.startswith("http://127.0.0.1:")
        assert b"MeshCat" in _get(url)
        port = urllib.parse.urlsplit(url).port
        if Path("/proc/net/tcp").exists():
            assert _listeners(port) == ["0100007F"]
            served = {inode for _, inode in _listening_sockets(port)}
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(timeout=10)
    rest = []
    while (line := lines.get_nowait()) is not None:
        rest.append(line)
    assert "replay stopped" in "".join(rest)
    if Path("/proc/net/tcp").exists():
        # That socket is closed (another process may have taken the port since: compare the
        # socket, not the port).
        still = served & {inode for _, inode in _listening_sockets(port)}
        assert not still, "the server outlived ffdock"


class _Tee:
    """A meshcat window that sends every command to each of ``windows``."""

    def __init__(self, *windows):
        self.windows = windows

    def send(self, command):
        for window in self.windows:
            window.send(command)


def test_in_process_page_is_the_one_meshcats_server_writes(robot):
    """write_html's page comes from meshcat's own server code run in this process: the same
    commands sent to it and to meshcat's server (a LoopbackServer) give the same page, byte
    for byte."""
    import meshcat

    from ffdock.viz.replay import InProcessWindow

    run = standin_run(robot, duration=0.5, samples=51)
    here = InProcessWindow()
    with live.LoopbackServer() as server:
        served = server.visualizer()
        live.show(meshcat.Visualizer(window=_Tee(here, served.window)), Scene(run, robot=robot))
        page = served.static_html()
    assert here.get_scene() == page
    assert len([c for c in replay_browser.page_commands(page) if c["type"] == "set_animation"]) == 1


def test_scene_keyframes_place_the_visuals_by_forward_kinematics(robot):
    """Each frame's robot poses (kept once per frame) are Pinocchio's geometry placements
    at that frame's configuration, computed afresh here."""
    import meshcat

    from ffdock.viz.replay import InProcessWindow

    run = standin_run(robot, duration=1.0, samples=101)
    scene = Scene(run, robot=robot, fps=10)
    scene.draw(meshcat.Visualizer(window=InProcessWindow()))  # names the nodes
    model, visuals = robot.model, scene.viz.visual_model
    data, vdata = model.createData(), pin.GeometryData(visuals)
    for k in (len(scene.frames.t) - 1, 0, 4):  # out of order: nothing depends on the last call
        pin.updateGeometryPlacements(model, data, visuals, vdata, scene.frames.q[k])
        poses = scene.poses(k)[: len(visuals.geometryObjects)]
        for (_, T, _), oMg in zip(poses, vdata.oMg, strict=True):
            np.testing.assert_array_equal(T, oMg.homogeneous)
