"""The documentation site: built with warnings as errors, its pages show what they promise.

The site is built once per session by the README's command (``sphinx-build -W -b html docs
<dir>``; a broken cross-reference, a docstring numpydoc cannot parse or an example that
raises fails it), unless ``FFDOCK_DOCS_HTML`` names a build that ``.ci/run`` has just made
with that command, which is then read instead of building the site twice.

The pages are read as HTML (every image a PNG file that decodes to a picture, every public
name an anchor of its API page, the replay a self-contained page) and, in Chromium, as a
browser shows them (every image loaded). The lists they are checked against are typed here
or in ``tests/expected.py``, not read from the docs' sources. The mass-sweep example is run
and its table checked against runs simulated here.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import html
import html.parser
import importlib
import importlib.util
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import replay_browser  # tests/replay_browser.py: Debian's chromium, through Playwright
from expected import PAPER_FIGURES
from scipy.optimize import linprog

from ffdock import dynamics as dy
from ffdock.checks import SINGULAR_MARGIN_DEG
from ffdock.errors import InputError, SimulationError
from ffdock.grasp import SQUEEZE_BAND, HuntCrossleyParams
from ffdock.hybrid import SWITCH_HYSTERESIS
from ffdock.scenario import RobotSpec, load_scenario
from ffdock.simulate import RATE_STEP, simulate
from ffdock.system import DockingSystem

ROOT = Path(__file__).resolve().parents[1]
BUILD = "sphinx-build -W -b html docs docs/_build/html"

#: The public modules whose ``__all__`` the API reference documents, and their pages.
PUBLIC = {
    "ffdock": "api/ffdock.html",
    **{
        f"ffdock.{name}": f"api/{name}.html"
        for name in (
            "dynamics", "robot_pass", "impedance", "controllers", "grasp", "paths", "parts",
            "composition", "external", "scenario", "hybrid", "books", "system", "simulate",
            "checks", "pycontact", "plugins", "force_limit",
            "result", "sweep", "montecarlo", "noise", "plots", "viz", "cli", "errors", "io",
        )
    },
    "ffdock.body3": "api/grasp.html",
    "ffdock.space_system": "api/system.html",
    "ffdock.path_laws": "api/paths.html",
    "ffdock.path_end": "api/paths.html",
    "ffdock.capture": "api/capture.html",
    "ffdock.plots_capture": "api/capture.html",
    "ffdock.plots_space": "api/plots.html",
    "ffdock.matching": "api/capture.html",
}  # fmt: skip


class _Page(html.parser.HTMLParser):
    """The images, frames, links and element ids of an HTML page."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path = path
        self.images: list[dict] = []
        self.iframes: list[dict] = []
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.feed(path.read_text(encoding="utf-8"))
        self.close()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "img":
            self.images.append(attrs)
        elif tag == "iframe":
            self.iframes.append(attrs)
        elif tag == "a" and attrs.get("href"):
            self.links.append(attrs["href"])

    def local(self, url: str) -> Path:
        """The file a relative URL of this page points to."""
        assert not re.match(r"[a-z]+:|//", url), f"{self.path.name} loads {url} from elsewhere"
        return (self.path.parent / url.split("#")[0]).resolve()


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Path:
    built = os.environ.get("FFDOCK_DOCS_HTML")
    if built:
        out = Path(built)
        assert (out / "index.html").is_file(), f"FFDOCK_DOCS_HTML={built} holds no built site"
        return out
    out = tmp_path_factory.mktemp("docs") / "html"
    command = [sys.executable, "-m", "sphinx", *BUILD.split()[1:-1], str(out)]
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-5000:]
    return out


def _is_picture(path: Path) -> bool:
    """A PNG file that decodes to an image with more than one colour."""
    if path.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
        return False
    pixels = matplotlib.image.imread(path)
    return pixels.ndim == 3 and min(pixels.shape[:2]) >= 100 and float(np.ptp(pixels)) > 0


def test_docking_example_page_shows_figs_8_to_15_and_the_diagnostics_as_images(site):
    page = _Page(site / "auto_examples" / "docking.html")
    by_alt = {img.get("alt"): img for img in page.images}
    for name in PAPER_FIGURES:  # the file names, typed in tests/expected.py
        stem = name.removesuffix(".png")
        assert stem in by_alt, f"{stem} is not an image of the docking example's page"
        assert _is_picture(page.local(by_alt[stem]["src"])), stem
    # What the run printed is on the page too.
    text = page.path.read_text(encoding="utf-8")
    assert re.search(r"right_tip: docking force \d+\.\d .. \d+\.\d N", text)


def test_docking_example_page_embeds_its_offline_replay(site):
    page = _Page(site / "auto_examples" / "docking.html")
    assert len(page.iframes) == 1
    replay = page.local(page.iframes[0]["src"])
    assert replay.is_file() and 0 < replay.stat().st_size < 20 * 2**20
    text = replay.read_text(encoding="utf-8")
    sources = re.findall(r"<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*['\"]([^'\"]*)", text, re.I)
    assert not [s for s in sources if not s.lower().startswith("data:")]  # nothing fetched
    commands = replay_browser.page_commands(text)
    assert any(c.get("type") == "set_animation" for c in commands)  # the run, animated


def test_each_example_downloads_as_a_notebook_and_a_script(site):
    for name in ("docking", "admittance_bode", "mass_sweep"):
        page = _Page(site / "auto_examples" / f"{name}.html")
        for suffix in (".ipynb", ".py"):
            (link,) = {href for href in page.links if href.endswith(f"{name}{suffix}")}
            assert page.local(link).is_file(), link
        (notebook,) = {page.local(h) for h in page.links if h.endswith(".ipynb")}
        cells = json.loads(notebook.read_text())["cells"]
        code = "".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
        assert "def main(argv=None)" in code
        # Before the example's code, the notebook gives the example's options their defaults.
        assert -1 < code.find("sys.argv = sys.argv[:1]") < code.index("def main(argv=None)")


def test_admittance_and_mass_sweep_pages_show_their_figures(site):
    for name, figure in (("admittance_bode", "admittance_bode"),
                         ("mass_sweep", "force_band_object.mass")):  # fmt: skip
        page = _Page(site / "auto_examples" / f"{name}.html")
        (img,) = [img for img in page.images if img.get("alt") == figure]
        assert _is_picture(page.local(img["src"])), name


def test_getting_started_shows_the_paper_figures_the_gallery_drew(site):
    page = _Page(site / "getting_started.html")
    shown = {Path(img["src"]).name: page.local(img["src"]) for img in page.images}
    for name in ("fig08_left_tip_path.png", "fig11_right_tip_x.png", "fig14_base_rotation.png",
                 "fig15_gripper_force.png"):  # fmt: skip
        assert name in shown, name
        assert _is_picture(shown[name]), name


@pytest.mark.parametrize("module", sorted(PUBLIC))
def test_api_page_documents_every_public_name(site, module):
    page = _Page(site / PUBLIC[module])
    names = importlib.import_module(module).__all__
    missing = [n for n in names if f"{module}.{n}" not in page.ids]
    assert not missing, f"{PUBLIC[module]} lacks {missing}"


def test_simulate_api_page_documents_simulate_with_its_sections(site):
    page = _Page(site / "api" / "simulate.html")
    assert {"ffdock.simulate.simulate", "ffdock.simulate.V_RUNAWAY"} <= page.ids
    text = page.path.read_text(encoding="utf-8")
    for heading in ("Parameters", "Returns", "Raises"):  # numpydoc parsed the docstring
        assert f'<p class="rubric">{heading}</p>' in text or f">{heading}<" in text, heading
    # Its cross-references resolve to other pages of the site.
    assert 'href="result.html#ffdock.result.Result"' in text


def test_landing_page_shows_the_two_commands_a_figure_and_the_replay(site):
    page = _Page(site / "index.html")
    text = page.path.read_text(encoding="utf-8")
    readme = (ROOT / "README.md").read_text()
    commands = re.findall(r"^    (python3 -m venv .*)$", readme, flags=re.M)[:2]
    assert len(commands) == 2
    # The page's code blocks as a reader sees them (highlighting's markup taken out).
    blocks = [
        html.unescape(re.sub(r"<[^>]+>", "", b)).strip()
        for b in re.findall(r"<pre>(.*?)</pre>", text, flags=re.S)
    ]
    assert blocks[:2] == commands  # the README's two commands, first on the page
    (figure,) = [img for img in page.images if "fig15" in img["src"]]
    assert _is_picture(page.local(figure["src"]))
    (frame,) = page.iframes
    replay = page.local(frame["src"])
    assert replay.is_file()
    commands = replay_browser.page_commands(replay.read_text(encoding="utf-8"))
    assert any(c.get("type") == "set_animation" for c in commands)  # the run, animated
    for target in ("getting_started.html", "theory/index.html", "auto_examples/index.html",
                   "api/index.html", "benchmarks.html", "development.html"):  # fmt: skip
        assert target in page.links, target


def test_the_docking_page_in_chromium_loads_every_image(site):
    from playwright.sync_api import sync_playwright

    chromium = replay_browser.chromium_for_test()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=replay_browser.CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.goto((site / "auto_examples" / "docking.html").as_uri(), wait_until="load")
            images = page.evaluate(
                "Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])"
            )
            frame = page.evaluate("document.querySelector('iframe.ffdock-replay') !== null")
        finally:
            browser.close()
    loaded = {alt for alt, complete, width in images if complete and width > 0}
    assert {name.removesuffix(".png") for name in PAPER_FIGURES} <= loaded
    assert frame


#: The theory pages, each with equations (typed here, not read from the docs' sources).
THEORY_PAGES = ("dynamics", "impedance", "force_limit", "stiff_grippers", "contact", "docking",
                "energy", "limits", "readings", "capture", "space")  # fmt: skip
#: TeX a page shows when its equations are not typeset.
_TEX = re.compile(r"\\(?:begin|end|frac|tfrac|dot|mathrm|left|right|tag|theta|gamma)\b|\\[\[(]")


@pytest.mark.parametrize("name", THEORY_PAGES)
def test_theory_page_renders_its_equations_in_chromium_with_no_network(site, name):
    from playwright.sync_api import sync_playwright

    chromium = replay_browser.chromium_for_test()
    path = site / "theory" / f"{name}.html"
    # Every formula of the page's HTML, as Sphinx wrote it: each becomes one typeset equation.
    formulas = path.read_text(encoding="utf-8").count('class="math notranslate nohighlight"')
    assert formulas > 0, f"{name}.html has no equations"
    refused, failed, loaded = [], [], []

    def local_only(route):
        if route.request.url.startswith("file:"):
            route.continue_()
        else:
            refused.append(route.request.url)
            route.abort()

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=replay_browser.CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.route("**/*", local_only)
            page.on("requestfailed", lambda r: failed.append(f"{r.url}: {r.failure}"))
            page.on("requestfinished", lambda r: loaded.append(r.url))
            page.goto(path.as_uri(), wait_until="load")
            # MathJax's startup promise settles once the page is typeset (it rejects, failing
            # the test, if a file it needs cannot be loaded).
            page.wait_for_function(
                "window.MathJax?.startup?.promise !== undefined", timeout=replay_browser.TIMEOUT_MS
            )
            page.evaluate("MathJax.startup.promise")
            typeset = page.evaluate("document.querySelectorAll('mjx-container').length")
            errors = page.evaluate("document.querySelectorAll('mjx-merror').length")
            fonts = page.evaluate(
                "Array.from(document.fonts).filter(f => f.status === 'loaded').map(f => f.family)"
            )
            text = page.evaluate("document.body.innerText")
        finally:
            browser.close()
    assert not refused, f"{name}.html asked the network for {refused}"
    assert not failed, f"{name}.html could not load {failed}"
    assert typeset == formulas and errors == 0
    assert not _TEX.findall(text), f"TeX left in {name}.html: {_TEX.findall(text)[:5]}"
    # MathJax and its fonts came from the site itself.
    files = [u.split("?")[0] for u in loaded]  # without Sphinx's ?v= cache-busting query
    assert any(f.endswith("/_static/mathjax/tex-chtml.js") for f in files)
    assert any(f.endswith(".woff") and "/_static/mathjax/" in f for f in files)
    assert "MJXTEX" in fonts


def test_mass_sweep_example_matches_runs_simulated_here(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("mass_sweep", ROOT / "examples" / "mass_sweep.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    masses = (2.0, 50.0)
    argv = ["--out", str(tmp_path), "--masses", ",".join(map(str, masses)), "--jobs", "1"]
    assert example.main(argv) == 0
    printed = capsys.readouterr().out
    assert (tmp_path / "force_band_object.mass.png").is_file()
    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["object.mass"]) for r in rows] == list(masses)
    for row, mass in zip(rows, masses, strict=True):
        # The same run simulated here; its docking band read from the raw series.
        result = simulate(load_scenario("paper", {"object.mass": mass}))
        docking = result.force[result.phase == "dock"]
        reached = [np.nonzero(result.force[:, k] >= 40.0)[0] for k in range(2)]
        early = all(r.size and result.t[r[0]] < 2.0 for r in reached)  # F_lim before t0
        assert row["status"] == "ok"
        for k, arm in enumerate(("R", "L")):
            assert float(row[f"dock_F_min_{arm}"]) == pytest.approx(docking[:, k].min(), abs=1e-9)
            assert float(row[f"dock_F_max_{arm}"]) == pytest.approx(docking[:, k].max(), abs=1e-9)
        in_band = bool(36.0 <= docking.min() and docking.max() <= 45.0 and early)
        assert row["in_band"] == str(in_band)
        verdict = r"(?<!not) in band$" if in_band else r" not in band: .+$"
        assert re.search(rf"^\s*{mass:g}\s+ok\s.*{verdict}", printed, flags=re.M), printed


def test_readme_and_ci_build_the_site_with_the_same_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert f"    .venv/bin/{BUILD}" in readme.splitlines()
    assert f".venv/bin/{BUILD}" in ci.splitlines()


# --------------------------------------------------------------------------- quoted numbers
#
# Every number a theory page quotes from a computation is listed here with that computation:
# ``(page, what the page writes with {} where the numbers go, how to compute the numbers)``.
# The numbers live on the page only; the test formats what the code computes into the
# template and looks for the text on the page (its source, whitespace collapsed), so a
# number that drifts on either side fails. The runs are shared (one per scenario and
# overrides). The references typed here (r from Table I's geometry, the squeeze-speed rule,
# Eq 15's integral, the reach) are written out independently of the code they check.

THEORY = ROOT / "docs" / "theory"
L1, L2 = 0.4, 0.3  # m, Table II's link lengths
F_LIM, MU_K_C, T_F = 40.0, 2.0 * 1000.0, 1.95  # N, N/m (mu K_c with Table II), s
STIFF = (1e2, 3e2, 1e3, 3e3, 1e4, 3e4, 1e5)  # N/m, the stiff-grippers page's grippers
OMEGA = math.pi / (2.75 - 2.0)  # rad/s, the docking path's rate (t0 = 2 s, t_end = 2.75 s)


def _page(name: str) -> str:
    return " ".join((THEORY / f"{name}.rst").read_text(encoding="utf-8").split())


@functools.cache
def _run(name: str, **overrides):
    return simulate(load_scenario(name, overrides))


def _k_eff(K_g: float) -> float:
    """The gripper in series with the controller along the normal, N/m."""
    return 1.0 / (1.0 / K_g + 1.0 / MU_K_C)


def _rule(K_g: float, t_F: float = T_F) -> float:
    """The stiff-grippers page's squeeze speed, m/s: F_lim / (K_eff t_F)."""
    return F_LIM / (_k_eff(K_g) * t_F)


def _table_row(*cells: str) -> str:
    """A row of an RST list-table as the page writes it (whitespace collapsed)."""
    return "* - " + " - ".join(cells)


def _span(result, phase="dock") -> str:
    F = result.force[result.phase == phase]
    return f"{F.min():.2f} .. {F.max():.2f}"


def _first(result) -> float:
    first = result.first_time_at_F_lim().values()
    return None if None in first else max(first)


def _stiff_row(K_g: float) -> tuple[str, ...]:
    """The stiff-grippers page's row for K_g at 10 kg: the paper's law with A by the rule, with
    stiff_gripper's A = 0.031 m/s, and the force-tracking law."""
    tuned = _run("stiff_gripper", **{"contact.K_g": K_g, "object.mass": 10.0,
                                     "trajectory.A": _rule(K_g)})  # fmt: skip
    fixed = _run("stiff_gripper", **{"contact.K_g": K_g, "object.mass": 10.0})
    tracking = _run("stiff_grasp", **{"contact.K_g": K_g, "object.mass": 10.0})
    assert fixed.scenario.trajectory.A == 0.031 and tracking.scenario.trajectory.A == 0.0

    def gamma(r):
        return f"{r.series['force_limit.gamma'].min():.2f}"

    crush = [e.t for e in fixed.events if e.kind == "crush"]
    first = "never" if _first(fixed) is None else f"{_first(fixed):.3f}"
    return (f"{K_g:.0e}".replace("e+0", "e"), f"{_rule(K_g):.4f}", f"{_first(tuned):.3f}",
            _span(tuned), gamma(tuned), first, _span(fixed), gamma(fixed),
            f"{crush[0]:.2f} s" if crush else "no", _span(tracking))  # fmt: skip


def _dynamics_quotes():
    robot = dy.load_robot()
    data = robot.data()
    ini = load_scenario("paper").initial
    q = dy.q_from_paper(robot, [ini.base_x, ini.base_y, math.radians(ini.base_phi_deg)],
                        {k: math.radians(v) for k, v in ini.joints_deg.items()})  # fmt: skip
    left = dy.tip_position(robot, data, q, "left_tip")
    # The base turning at 1 rad/s about the right tip, the joints locked (typed here).
    tip = dy.tip_position(robot, data, q, "right_tip")[:2]
    xi = np.zeros(robot.nv)
    xi[:2], xi[2] = (-(ini.base_y - tip[1]), ini.base_x - tip[0]), 1.0
    p, L = dy.momentum(robot, data, q, dy.v_from_world(robot, q, xi))
    drift_R = dy.generalized_jacobian(robot, data, q, "right_tip", (p, L))[1]
    drift_L = dy.generalized_jacobian(robot, data, q, "left_tip", (p, L))[1]
    assert np.abs(drift_R).max() < 1e-15  # round-off: the drift is zero there
    r = 0.5932 - L1 * math.cos(math.radians(30)) - L2 * math.cos(math.radians(65))
    body = {n: robot.model.inertias[i] for i, n in enumerate(robot.model.names)}
    base, upper, fore = body["base_joint"], body["right_shoulder"], body["right_elbow"]
    # Each link's centre of mass at its middle (readings, section 1), Table II's lengths.
    assert list(upper.lever[:2]) == [L1 / 2, 0.0] and list(fore.lever[:2]) == [L2 / 2, 0.0]
    return [
        (
            "mass :math:`M_v = {}` kg and inertia :math:`I_v = {}` kg m² about its centre of mass",
            (f"{base.mass:g}", f"{base.inertia[2, 2]:g}"),
        ),
        (
            "link masses {} and {} kg and inertias {} and {} kg m² about each link's middle",
            (f"{upper.mass:g}", f"{fore.mass:g}", f"{upper.inertia[2, 2]:g}",
             f"{fore.inertia[2, 2]:g}"),
        ),  # fmt: skip
        ("gives :math:`r = {}` m", (f"{r:.2f}",)),
        ("the left tip at :math:`({}, {})` m, {} mm in :math:`x` (and {} mm in :math:`y`) from "
         "the stated :math:`(-0.5939, +0.4715)` m",
         (f"{left[0]:.4f}", f"{left[1]:.4f}", f"{1e3 * abs(left[0] + 0.5939):.1f}",
          f"{1e3 * abs(left[1] - 0.4715):.1f}")),
        (":math:`p = ({}, {})` kg m/s and :math:`L = {}` kg m²/s",
         (f"{p[0]:.1f}", f"{p[1]:.1f}", f"{L[2]:.1f}")),
        ("a left-tip drift of {} m/s", (f"{np.linalg.norm(drift_L):.2f}",)),
    ]  # fmt: skip


def _docking_quotes():
    sc = load_scenario("waypoints")
    start = _run("waypoints").obj[0, :2]  # the object's centre at t = 0
    end = np.array(sc.path.poses[-1][:2])
    return [
        ("moving its centre by {} m, from :math:`({}, {})` m to :math:`({}, {})` m: {} m nearer "
         "the base's centre ({} to {} m from it)",
         (f"{np.linalg.norm(end - start):.2f}", f"{abs(start[0]):.0f}", f"{start[1]:.3f}",
          f"{end[0]:.2f}", f"{end[1]:.2f}",
          f"{np.linalg.norm(start) - np.linalg.norm(end):.2f}", f"{np.linalg.norm(start):.3f}",
          f"{np.linalg.norm(end):.3f}")),
        ("({} rad/s with :math:`t_0 = 2` s, :math:`t_{{end}} = 2.75` s)",
         (f"{math.pi / (2.75 - 2.0):.2f}",)),
        ("which gives {} m/s at :math:`K_g = 100` N/m", (f"{_rule(100.0):.3f}",)),
    ]  # fmt: skip


def _force_limit_quotes():
    tuned = _run("stiff_gripper", **{"contact.K_g": 1e4, "object.mass": 10.0,
                                     "trajectory.A": _rule(1e4)})  # fmt: skip
    on = [e.t for e in tuned.events if e.kind == "force_control_on" and e.arm == "right_tip"]
    off = [e.t for e in tuned.events if e.kind == "force_control_off" and e.arm == "right_tip"]
    # Eq 15's integral typed in (trapezoids on the 1 ms samples), from each start.
    t, F, rate = tuned.t, tuned.force[:, 0], 1.25
    k = int(np.searchsorted(t, 2.3))

    def integral(t_i):
        m = (t >= t_i) & (t <= t[k])
        g = np.exp(-rate * (t[k] - t[m])) * (F[m] - F_LIM)
        return float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(t[m])))

    (law, *_) = [p for p in DockingSystem(tuned.scenario).parts if "Y" in p.state_names]
    Y = tuned.state[k, law.states.start + law.state_names.index("Y")]  # the right arm's
    return [
        ("force control of the right arm starts at {} s, stops at {} s and starts again at {} s; "
         "at {} s its :math:`Y` is {} N s, the integral from {} s ({}), not from {} s ({})",
         (f"{on[0]:.4f}", f"{off[0]:.4f}", f"{on[1]:.4f}", f"{t[k]:.1f}", f"{Y:.4f}",
          f"{on[1]:.4f}", f"{integral(on[1]):.4f}", f"{on[0]:.4f}", f"{integral(on[0]):.4f}")),
        (r":math:`\tau_r = K_\tau / R_\tau = 100 / 80 = {}` 1/s",
         (f"{load_scenario('paper').force_limit.tau_r:g}",)),
    ]  # fmt: skip


def _stiff_quotes():
    scan = []
    for t_F in (1.5, 1.8, 1.9, 1.95, 1.99):
        r = _run("stiff_gripper", **{"contact.K_g": 1e4, "object.mass": 10.0,
                                     "trajectory.A": _rule(1e4, t_F)})  # fmt: skip
        F = r.force[r.phase == "dock"]
        scan.append(F.max() - F.min())
    light = _run("stiff_grasp", **{"contact.K_g": 1e4, "object.mass": 1.0})
    i = int(np.argmax(light.force.max(axis=1)))
    j = i + int(np.argmin(light.force[i:].min(axis=1)[light.t[i:] < 1.0]))  # the dip after it

    def rate(K):  # the loop's slow rate
        return K / (15.0 + 200.0 * K / MU_K_C)

    quotes = [(" ".join(f"- {c}" if j else f"* - {c}" for j, c in enumerate(_stiff_row(K))), ())
              for K in STIFF]  # fmt: skip
    quotes = [(q.replace("{", "{{").replace("}", "}}"), ()) for q, _ in quotes]
    tuned = [_run("stiff_gripper", **{"contact.K_g": K, "object.mass": 10.0,
                                      "trajectory.A": _rule(K)}) for K in STIFF]  # fmt: skip
    assert not [e for r in tuned for e in r.events if e.kind == "crush"]  # "never crushes"
    firsts = [_first(r) for r in tuned]
    fixed = [_run("stiff_gripper", **{"contact.K_g": K, "object.mass": 10.0}) for K in STIFF[3:]]
    lo = [r.force[r.phase == "dock"].min() for r in fixed]
    hi = [r.force[r.phase == "dock"].max() for r in fixed]
    gammas = [r.series["force_limit.gamma"].min() for r in tuned]
    # Routh on the one-DOF loop: (mu R_c + R_g) mu R_c >= (m + mu M_c) mu K_c, solved for m.
    sc = load_scenario("stiff_grasp")
    c, R_g = sc.controller, sc.contact.R_g
    routh = (c.mu * c.R_c + R_g) * c.mu * c.R_c / (c.mu * c.K_c) - c.mu * c.M_c
    return quotes + [
        ("reaches :math:`F_{{lim}}` between {} and {} s for every gripper, never crushes, and "
         "its lowest :math:`\\gamma` is {} to {}",
         (f"{min(firsts):.2f}", f"{max(firsts):.2f}", f"{min(gammas):.2f}", f"{max(gammas):.2f}")),
        (  # the path's grip-axis acceleration R omega against the band's 9 N
            ":math:`R\\omega = {}` m/s² at :math:`R = 0.05` m/s: {} N for 100 kg. Carried along "
            "that component, a 100 kg object needs :math:`R \\le {}` m/s",
            (f"{0.05 * OMEGA:.2f}", f"{100 * 0.05 * OMEGA:.0f}", f"{9.0 / (100 * OMEGA):.3f}"),
        ),
        (":math:`R/\\omega = {}` cm", (f"{100 * 0.05 / OMEGA:.1f}",)),
        (
            "{} 1/s at 100 N/m (3.6 measured), {} at 1e3 (7.5 measured), {} for a rigid gripper",
            (f"{rate(_k_eff(1e2)):.1f}", f"{rate(_k_eff(1e3)):.1f}", f"{rate(MU_K_C):.1f}"),
        ),
        ("({} to {} N/m, a factor {}, not 1000)",
         (f"{_k_eff(1e2):.0f}", f"{MU_K_C:.0f}", f"{MU_K_C / _k_eff(1e2):.0f}")),
        ("``F_d / (K_eff,min V)`` ({} s at 100 N/m)", (f"{41.0 / (_k_eff(1e2) * 0.5):.2f}",)),
        ("(with Table II, a tip of up to {} kg)", (f"{routh:.0f}",)),
        ("the force docks {} to {} % above :math:`F_{{lim}}` ({} to {} N)",
         (f"{100 * (min(lo) / F_LIM - 1):.0f}", f"{100 * (max(hi) / F_LIM - 1):.0f}",
          f"{min(lo):.1f}", f"{max(hi):.1f}")),
        ("the docking force spans {} to {} N", (f"{min(scan):.1f}", f"{max(scan):.1f}")),
        ("A = 0.031 m/s, which rule gives {} m/s at :math:`10^3` N/m", (f"{_rule(1e3):.4f}",)),
        ("it peaks at {} N at {} s and dips to {} N at {} s (1 kg, :math:`10^4` N/m, ideal sensor)",
         (f"{light.force.max():.2f}", f"{light.t[i]:.3f}", f"{light.force[j].min():.2f}",
          f"{light.t[j]:.3f}")),
        ("between {} and {} N/m for every gripper of :math:`K_g \\ge 100` N/m",
         (f"{_k_eff(100.0):.0f}", f"{MU_K_C:.0f}")),
        ("{} to {} per second", (f"{rate(_k_eff(100.0)):.1f}", f"{rate(MU_K_C):.1f}")),
    ]  # fmt: skip


# The stiff-grippers page's "Measured limits": the force-tracking law (stiff_grasp) at its
# edges. A run that ends failed is read from the partial result its SimulationError holds; a
# path the reach check refuses, from its InputError (nothing runs). About 10 s of runs.
@functools.cache
def _attempt(name: str, **overrides):
    """The run, its partial result if it ended failed, or the one-line refusal (a str)."""
    try:
        return _run(name, **overrides)
    except SimulationError as exc:
        assert exc.partial.status == "failed"
        return exc.partial
    except InputError as exc:
        return str(exc)


def _in_band(result) -> bool:
    """The page's band: both forces at F_lim before t0 (2 s), within [36, 45] N while docking,
    no crush, no lost grasp, the run complete."""
    first = result.first_time_at_F_lim().values()
    F = result.force[result.phase == "dock"]
    kinds = {e.kind for e in result.events}
    return (result.status == "ok" and None not in first and max(first) < 2.0
            and 36.0 <= F.min() and F.max() <= 45.0 and not kinds & {"crush", "grasp_lost"})  # fmt: skip


def _elbow(result, arm: str) -> float:
    """The arm's elbow's least bend from straight over the run, degrees."""
    robot = DockingSystem(result.scenario).robot
    q = result.state[:, 3 + robot.joint_names.index(f"{arm}_elbow")]
    return math.degrees(float(np.arcsin(np.abs(np.sin(q))).min()))


def _ended(result, arm: str) -> str:
    """When a failed run ended, read with the arm its reason names."""
    assert result.status == "failed"
    assert (
        f"arm {arm[0].upper()}'s elbow came within {SINGULAR_MARGIN_DEG:g} deg of straight"
        in result.message
    )
    return f"{result.t_fail:.2f}"


def _beyond(refusal) -> str:
    """How far the refused reference lies beyond the arm's reach, mm (the refusal's figure)."""
    assert isinstance(refusal, str) and refusal.startswith("trajectory: arm R ")
    return re.search(r"it lies up to (\d+) mm beyond the arm's reach", refusal)[1]


def _limits_quotes():
    def run(**o):
        return _attempt("stiff_grasp", **{"object.mass": 10.0, **o})

    # Soft grippers: 70 N/m in band; 50 N/m past the object's centre; 30 N/m fails.
    soft = {K: run(**{"contact.K_g": K}) for K in (70.0, 50.0, 30.0)}
    assert _in_band(soft[70.0]) and not _in_band(soft[50.0])
    fl = soft[50.0].scenario.force_limit
    F_d = fl.F_lim + fl.F_margin  # N, the law's set-point
    late = soft[50.0].first_time_at_F_lim()
    assert min(late.values()) > 2.0  # both after t0
    centre = abs(soft[50.0].faces[0].offset)  # m, the face from the object's centre
    assert soft[50.0].compression.max() > centre
    assert {n.kind for n in soft[50.0].warnings} >= {"soft_gripper"}
    assert not _in_band(soft[30.0]) and None in soft[30.0].first_time_at_F_lim().values()
    # Stiff grippers: the contact's cost.
    stiff = {K: run(**{"contact.K_g": K}) for K in (1e5, 1e6, 1e7)}
    assert all(_in_band(r) for r in stiff.values())

    def k(r):
        return f"{r.nfev / 1e3:.0f}k"

    # Objects: 1 and 900 kg at three grippers, 1000 and 3000 kg refused.
    grippers = (1e2, 1e4, 1e5)
    ends = {
        (K, m): run(**{"contact.K_g": K, "object.mass": m}) for K in grippers for m in (1.0, 900.0)
    }
    assert all(_in_band(r) for r in ends.values())

    def track(r):  # the tips' midpoint from the references'
        midpoint = r.tip.mean(axis=1) - r.tip_ref.mean(axis=1)
        return np.linalg.norm(midpoint[r.phase == "dock"], axis=1).max()

    heavy = {m: run(**{"object.mass": m}) for m in (1000.0, 3000.0)}  # refused: nothing runs
    # Sensor lag: 20 ms in band at every gripper; 50 ms in band to 1e3, crushing at 1e4.
    lag = {K: run(**{"contact.K_g": K, "sensor.tau": 0.02}) for K in (1e2, 1e3, 1e4, 1e5)}
    assert all(_in_band(r) for r in lag.values())
    slow = {K: run(**{"contact.K_g": K, "sensor.tau": 0.05}) for K in (1e2, 1e3, 1e4)}
    assert _in_band(slow[1e2]) and _in_band(slow[1e3]) and not _in_band(slow[1e4])
    crushed = slow[1e4]
    assert {"crush", "grasp_lost"} <= {e.kind for e in crushed.events}

    def grasp(r):
        return r.force[r.phase == "grasp"].max()

    # Docking speed: the paper's R with a stiff gripper straightens the right elbow.
    fast = {R: run(**{"object.mass": 100.0, "trajectory.R": R}) for R in (0.08, 0.10)}
    bent = run(**{"object.mass": 100.0})
    assert bent.scenario.trajectory.R == 0.05 and _in_band(bent)
    folded = run(**{"contact.K_g": 1e2, "trajectory.R": 0.10})
    assert _in_band(folded)
    return [
        ("**Soft grippers:** down to 70 N/m in band (:math:`F_{{lim}}` at {} s, docking within "
         "{} N). At 50 N/m holding :math:`F_d` = {} N takes {} m of compression, more than the "
         "face's {} m from the object's centre: the tips pass the centre (ffdock notes it; {} m "
         "of compression at most) and reach :math:`F_{{lim}}` only at {} s (right) and {} s "
         "(left), after :math:`t_0`. At 30 N/m the force never reaches :math:`F_{{lim}}` ({} N "
         "at most) and the run ends failed at t = {} s, the left elbow within {} degrees of "
         "straight.",
         (f"{max(soft[70.0].first_time_at_F_lim().values()):.2f}", _span(soft[70.0]),
          f"{F_d:g}", f"{F_d / 50.0:.2f}", f"{centre:.3f}", f"{soft[50.0].compression.max():.2f}",
          f"{late['right_tip']:.2f}", f"{late['left_tip']:.2f}", f"{soft[30.0].force.max():.1f}",
          _ended(soft[30.0], "left"), f"{SINGULAR_MARGIN_DEG:g}")),
        ("**Stiff grippers:** up to 1e7 N/m in band (docking within {} .. {} N from 1e5 N/m up); "
         "the cost grows with the contact's frequency: {} evaluations at 1e5 N/m, {} at 1e6, {} at "
         "1e7.",
         (f"{min(r.force[r.phase == 'dock'].min() for r in stiff.values()):.2f}",
          f"{max(r.force[r.phase == 'dock'].max() for r in stiff.values()):.2f}",
          *(k(stiff[K]) for K in (1e5, 1e6, 1e7)))),
        ("**Objects:** 1 to 900 kg in band, measured at three grippers only (1e2, 1e4 and 1e5 N/m; "
         "at 900 kg the tips' midpoint stays within {} cm of the path at 1e4 N/m, {} cm at 1e5). "
         "At 1000 kg the path is refused before the run: the right arm's reference lies up to {} "
         "mm beyond the arm's reach ({} mm at 3000 kg).",
         (f"{100 * track(ends[1e4, 900.0]):.2f}", f"{100 * track(ends[1e5, 900.0]):.2f}",
          _beyond(heavy[1000.0]), _beyond(heavy[3000.0]))),
        ("**Sensor lag:** 20 ms in band at 10 kg for every gripper from 1e2 to 1e5 N/m (the peak "
         "in the grasp {} N at 1e4 N/m, {} N at 1e5). 50 ms is in band up to 1e3 N/m; at 1e4 N/m "
         "the force rings up to {} N, crushing the object and losing the grasp.",
         (f"{grasp(lag[1e4]):.1f}", f"{grasp(lag[1e5]):.1f}", f"{crushed.force.max():.0f}")),
        ("**Docking speed:** with a stiff gripper the tips stay near their initial reach, and R = "
         "0.08 or 0.10 m/s (the paper's) straightens the right elbow at the end of the path: at "
         "1e4 N/m and 100 kg those runs end failed at t = {} and {} s, the right elbow within {} "
         "degrees of straight (the docking force until then {} and {} N). That is the arms' "
         "workspace, not the law: at R = 0.05 m/s the right elbow stays bent by {} degrees or "
         "more there; the soft gripper (100 N/m, arms folded by {} m of compression) docks at "
         "R = 0.10 m/s within {} N.",
         (_ended(fast[0.08], "right"), _ended(fast[0.10], "right"), f"{SINGULAR_MARGIN_DEG:g}",
          _span(fast[0.08]), _span(fast[0.10]), f"{_elbow(bent, 'right'):.1f}",
          f"{folded.compression.max():.2f}", _span(folded))),
    ]  # fmt: skip


def _readings_quotes():
    drift = _run("paper").momentum_drift()
    fixed = _run("stiff_gripper", **{"contact.K_g": 1e4, "object.mass": 10.0})
    F = fixed.force[fixed.phase == "dock"]
    crush = [e.t for e in fixed.events if e.kind == "crush"]
    on = min(e.t for e in fixed.events if e.kind == "force_control_on")
    return [
        (
            "force control starts at {} s and the squeeze runs on for {} s past :math:`F_{{lim}}`: "
            "the force docks between {} and {} N and crosses the 60 N crush limit at {} s",
            (f"{on:.2f}", f"{2.0 - on:.1f}", f"{F.min():.0f}", f"{F.max():.0f}", f"{crush[0]:.2f}"),
        ),
        ("the paper's :math:`A` agrees with it ({} m/s at 100 N/m)", (f"{_rule(100.0):.3f}",)),
        (
            ":math:`a = \\tau = \\tau_r = K_\\tau / R_\\tau` = {} 1/s",
            (f"{load_scenario('paper').force_limit.tau_r:g}",),
        ),
        (
            "With the ``paper`` scenario it is about {}, the integration's error",
            (f"{max(drift['linear_rel'], drift['angular_rel']):.0e}".replace("e-0", "e-"),),
        ),
    ]


def _impedance_quotes():
    sc = load_scenario("paper")
    c, f = sc.controller, sc.foundation
    assert c.mu == c.beta
    return [
        (
            "task-space values: :math:`K_c = {}` N/m, :math:`R_c = {}` N s/m, :math:`M_c = I_c = {}` "
            "kg, :math:`\\mu = \\beta = {}`, :math:`M_f = {}` kg, :math:`I_f = {}` kg m², "
            ":math:`K_f = {}`, :math:`R_f = {}`",
            tuple(f"{v:g}" for v in (c.K_c, c.R_c, c.M_c, c.mu, f.M_f, f.I_f, f.K_f, f.R_f)),
        ),
    ]


def _three_arm_fixture() -> DockingSystem:
    """The contact page's three-arm grasp: the paper's robot with a third arm pressing the
    object's bottom face (``tests/test_system.py``'s arm, as ``tests/test_squeeze.py`` builds it)."""
    from test_system import THIRD_ARM

    urdf = Path(tempfile.mkdtemp()) / "three_arm.urdf"
    urdf.write_text(dy.data_path("urdf", "dual_arm_free_flyer.urdf").read_text()
                    .replace("</robot>", THIRD_ARM))  # fmt: skip
    base = load_scenario("paper")
    return DockingSystem(dataclasses.replace(
        base,
        robot=RobotSpec(urdf=str(urdf), tips=("right_tip", "left_tip", "bottom_tip"),
                        labels=("R", "L", "B")),
        initial=dataclasses.replace(base.initial, joints_deg={
            **base.initial.joints_deg, "bottom_shoulder": 30.0, "bottom_elbow": -60.0}),
    ))  # fmt: skip


def _contact_quotes():
    sc = load_scenario("paper")
    ob, cp, hc = sc.object, sc.contact, HuntCrossleyParams()
    stiff = load_scenario("stiff_gripper")

    def coulomb(mu_s, mu_k):
        return _run("paper", **{"contact.tangential": "coulomb", "contact.mu_s": mu_s,
                                "contact.mu_k": mu_k})  # fmt: skip

    # The pad-only run's friction ratio |F_t| / F, typed from the contact's forces.
    pad = _run("paper")
    ratio = np.abs(pad.series["contact.tangential"][1:]) / pad.series["contact.normal"][1:]
    peak = int(np.argmax(ratio.max(axis=1))) + 1  # t = 0 left out: both forces zero there
    grippy, slippery = coulomb(0.5, 0.45), coulomb(0.06, 0.05)
    first = min(e.t for e in grippy.events if e.kind == "slip_on")
    sticks = [e.t for e in grippy.events if e.kind == "slip_off"]
    assert len(sticks) == 2 and max(sticks) - min(sticks) < 1e-4  # both tips, once
    assert not [e for e in grippy.events if e.kind == "slip_on" and e.t > first + 1e-9]
    slid = 1e3 * grippy.series["contact.slip_distance"][-1]
    path = 1e3 * slippery.series["contact.slip_distance"]  # mm, each tip's running path
    dock = np.nonzero(slippery.phase == "dock")[0]
    docking = path[dock[-1]] - path[dock[0]]
    mantissa, exponent = f"{first:.0e}".split("e")
    # The three-arm fixture: its normals, its squeeze and the friction equal set-points need.
    tri = _three_arm_fixture()
    normals = -tri.squeeze
    angles = np.degrees(np.arctan2(normals[:, 1], normals[:, 0]))
    u = tri.grasp.null_space[:, 0] / tri.grasp.null_space[0, 0] * F_LIM
    # Without the torque: the smallest largest |t_k| whose tangents balance the normal forces'
    # force (a linear programme typed here: minimise m with |t_k| <= m).
    tangents = np.column_stack([-normals[:, 1], normals[:, 0]])
    n = len(u)
    bound = np.vstack([np.c_[np.eye(n), -np.ones(n)], np.c_[-np.eye(n), -np.ones(n)]])
    lp = linprog(np.r_[np.zeros(n), 1.0], A_ub=bound, b_ub=np.zeros(2 * n),
                 A_eq=np.c_[tangents.T, np.zeros(2)], b_eq=-normals.T @ np.full(n, F_LIM),
                 bounds=[(None, None)] * (n + 1))  # fmt: skip
    three = _run("three_arm")
    F3 = three.force[three.phase == "dock"]
    return [
        (":math:`M_b = {}` kg, :math:`I_b = {}` kg m²", (f"{ob.mass:g}", f"{ob.inertia:g}")),
        ("Table II's :math:`K_p = {}` N/m and :math:`R_p = {}` N s/m", (f"{cp.K_p:g}", f"{cp.R_p:g}")),
        (":class:`ContactParams`, :math:`K_g = {}` N/m, :math:`R_g = {}` N s/m",
         (f"{cp.K_g:g}", f"{cp.R_g:g}")),
        ("Its defaults (:math:`K = {}` N/m\\ :sup:`{}`, :math:`n = {}`, :math:`\\lambda = {}` N "
         "s/m\\ :sup:`{}`) hold 40 N at about {} m of compression, like the paper's gripper ({} m)",
         (f"{hc.K:g}", f"{hc.n:g}", f"{hc.n:g}", f"{hc.lam:g}", f"{hc.n + 1:g}",
          f"{(F_LIM / hc.K) ** (1 / hc.n):.2f}", f"{F_LIM / cp.K_g:.1f}")),
        ("``contact.crush_limit`` ({} N by default)", (f"{cp.crush_limit:g}",)),
        ("With :math:`K_g = {}` N/m, 40 N needs about {} m of compression per side",
         (f"{cp.K_g:g}", f"{F_LIM / cp.K_g:.1f}")),
        ("(:math:`K_g = {}` N/m, :math:`A = {}` m/s, :math:`R = {}` m/s) gives the same force "
         "picture with about {} cm of compression",
         (f"{stiff.contact.K_g:g}", f"{stiff.trajectory.A:g}", f"{stiff.trajectory.R:g}",
          f"{100 * F_LIM / stiff.contact.K_g:.0f}")),
        ("the contact sticks if :math:`|F_t| \\le \\mu_s F + 10^{{{}}}` N",
         (f"{math.log10(SWITCH_HYSTERESIS):.0f}",)),
        ("the pad's force reaches {} times the normal force as the squeeze starts (the friction "
         "ratio's peak, at the first sample, {} s;", (f"{ratio[peak - 1].max():.1f}",
                                                      f"{pad.t[peak]:.3f}")),
        ("start (at :math:`{} \\cdot 10^{{{}}}` s, where the cone's margin passes the switches' "
         "hysteresis of :math:`10^{{{}}}` N) and stick at {} s, never to slip again, having slid "
         "{} mm each",
         (mantissa, f"{int(exponent)}", f"{math.log10(SWITCH_HYSTERESIS):.0f}",
          f"{max(sticks):.3f}", f"{max(slid):.1f}")),
        ("{} mm (right) and {} mm (left) while docking, of {} mm and {} mm over the whole run",
         (f"{docking[0]:.1f}", f"{docking[1]:.1f}", f"{path[-1, 0]:.1f}", f"{path[-1, 1]:.1f}")),
        ("into the docking band :math:`[{}, {}]\\,F_{{lim}}`",
         (f"{SQUEEZE_BAND[0]:g}", f"{SQUEEZE_BAND[1]:g}")),
        ("its normals point at {}, {} and {} degrees, a squeeze is R : L : B = {} : {} : {} N, and "
         "equal set-points would need a friction coefficient of {} ({} if the torque is left out "
         "of the balance)",
         (*(f"{a:.1f}" for a in angles), f"{u[0]:g}", f"{u[1]:.1f}", f"{u[2]:.1f}",
          f"{tri.grasp.mu_equal:.2f}", f"{lp.x[-1] / F_LIM:.2f}")),
        ("docks with every force within {}-{} N", (f"{F3.min():.1f}", f"{F3.max():.1f}")),
    ]  # fmt: skip


#: A grip too weak for its path: a 1000 N/m gripper carrying the object 6 cm sideways and
#: 10 cm towards the base in 50 ms, within the arms' reach (tests/test_errors.py's weak grip).
WEAK_GRIP = {
    "contact.K_g": 1000.0,
    "trajectory.A": 0.031,
    "path.law": "waypoints",
    "path.poses": ((0.06, 0.372, 0.0),),
    "path.times": (2.05,),
}  # tuples: the runs are cached by their overrides


def _weak_grip_move(weak):
    """How far the weak grip's path moves the object (cm sideways, cm towards the base) and in
    how long (ms), from the object's pose at t0 to the waypoint."""
    sc = weak.scenario
    at_t0 = weak.obj[np.searchsorted(weak.t, sc.trajectory.t0)]
    goal = np.array(sc.path.poses[0][:2])
    dx, dy = goal - at_t0[:2]
    return (f"{abs(dx) * 100:.0f}", f"{abs(dy) * 100:.0f}",
            f"{(sc.path.times[0] - sc.trajectory.t0) * 1e3:.0f}")  # fmt: skip


def _energy_quotes():
    paper = _run("paper")
    tight = _run("paper", **{"solver.rtol": 1e-10, "solver.atol": 1e-12})
    loose, fine = paper.energy_residual(), tight.energy_residual()
    e = paper.energy
    coupling = [e[f"W_drive_{tip}"][-1] - e[f"W_feedback_{tip}"][-1] for tip in paper.tips]

    def exp(x):
        return f"{x:.0e}".replace("e-0", "e-")

    weak = _run("paper", **WEAK_GRIP)
    drift = _run("paper", **{"object.twist0": (0.3, 0.0, 0.0)})
    others = [weak, drift, _run("stiff_gripper"), _run("paper", **{"contact.law": "hunt_crossley"}),
              _run("paper", **{"sensor.tau": 0.05}), _run("reaction_wheel")]  # fmt: skip
    assert all(r.status == "ok" for r in others)
    worst = max(max(r.energy_residual().values()) for r in others)
    # "In none of them does a dissipated book fall": between samples by at most 1e-9 J, the
    # integrator's error on a state integrating a non-negative rate (atol = 1e-10 a step).
    for r in others:
        assert all(np.diff(r.energy[b]).min() >= -1e-9 for b in r.energy if b.startswith("D_"))

    def at(r, kind):
        return [ev.t for ev in r.events if ev.kind == kind]

    lost, made = at(weak, "grasp_lost"), at(weak, "contact_on")
    assert [ev.arm for ev in weak.events if ev.kind in ("grasp_lost", "contact_on")] == [
        "right_tip", "right_tip"]  # fmt: skip
    caught = at(drift, "contact_on")
    assert [ev.arm for ev in drift.events if ev.kind in ("contact_lost", "contact_on")] == [
        "left_tip"]  # fmt: skip
    left = drift.series["contact.normal"][:, drift.tips.index("left_tip")]
    assert np.all(left[drift.t < caught[0]] == 0.0)  # off the face from t = 0 until caught
    c = load_scenario("paper").controller
    # The series' powers against the right-hand side's rates at the samples (test_system's).
    from test_system import worst_power_error

    with pytest.MonkeyPatch.context() as patch:
        worst_power = worst_power_error(load_scenario("paper"), patch)
    return [
        ("(a central difference over {} s either side of the sample", (exp(RATE_STEP),)),
        ("agree with the right-hand side's own rates to about {} of each power's peak",
         (exp(worst_power),)),
        ("With Table II's :math:`\\beta = {}` and :math:`\\gamma = 1` before force control",
         (f"{c.beta:g}",)),
        ("Its residuals are {} (physical) and {} (controller) of the largest energy exchanged in "
         "each domain, and 100 times tighter tolerances cut them {} and {} times",
         (exp(loose["physical"]), exp(loose["controller"]),
          f"{loose['physical'] / fine['physical']:.0f}",
          f"{loose['controller'] / fine['controller']:.0f}")),
        ("The physical domain dissipates {} J, the controller domain {} J; the foundations' "
         "coupling injects {} to {} J per arm",
         (f"{e['physical_dissipated'][-1]:.2f}", f"{e['controller_dissipated'][-1]:.2f}",
          f"{min(coupling):.1f}", f"{max(coupling):.1f}")),
        ("Both books also close (their largest residual {}) with a grasp lost and made again (a "
         "{} N/m gripper carrying the object {} cm sideways and {} cm towards the base in {} ms: "
         "the right grasp lost at {} s, made again at {} s), a contact made during the run (the object drifting at 0.3 m/s along "
         ":math:`x`: the face leaves the left tip at :math:`t = 0` and catches it again at {} s)",
         (exp(worst), f"{weak.scenario.contact.K_g:g}", *_weak_grip_move(weak),
          f"{lost[0]:.3f}", f"{made[0]:.3f}", f"{caught[0]:.3f}")),
    ]  # fmt: skip


QUOTES = {
    "impedance": _impedance_quotes,
    "dynamics": _dynamics_quotes,
    "docking": _docking_quotes,
    "force_limit": _force_limit_quotes,
    "stiff_grippers": lambda: [*_stiff_quotes(), *_limits_quotes()],
    "readings": _readings_quotes,
    "contact": _contact_quotes,
    "energy": _energy_quotes,
}


# attitude.rst: the wheel's robot read through Pinocchio, its J* column against the rigid
# turn it makes (typed here), and the runs of the page's three tables (each ~1 s).
WHEEL_HOLD = {"trajectory.hold": 1.0}  # s, the wheel scenarios' hold, given to the paper run


def _peak(result) -> tuple[float, float]:
    """The base's largest |rotation| from its start, degrees, and when, s."""
    turn, t = result.peak_base_rotation()
    return abs(math.degrees(turn)), t


def _end(result) -> str:
    return f"{math.degrees(result.base[-1, 2] - result.base[0, 2]):.3f}"


def _most(result, name: str) -> float:
    return float(np.abs(result.series[f"attitude.{name}"]).max())


def _attitude_quotes():
    import pinocchio as pin

    from ffdock._data import data_path

    sc = load_scenario("reaction_wheel")
    robot = dy.load_robot(data_path("urdf", "dual_arm_free_flyer_wheel.urdf"),
                          tips=["right_tip", "left_tip"])  # fmt: skip
    data, ini = robot.data(), sc.initial
    q = dy.q_from_paper(robot, [ini.base_x, ini.base_y, math.radians(ini.base_phi_deg)],
                        {k: math.radians(v) for k, v in ini.joints_deg.items()})  # fmt: skip
    body = {n: robot.model.inertias[i] for i, n in enumerate(robot.model.names)}
    base, rotor = body["base_joint"], body["wheel"]
    J_r = rotor.inertia[2, 2]
    # The rotor turning at 1 rad/s on the base, momentum zero: the robot (arms locked, rotor
    # with them) turns about its centre of mass G at -J_r / I_G, each tip with it (typed).
    G = pin.centerOfMass(robot.model, data, q)
    pin.ccrba(robot.model, data, q, np.zeros(robot.nv))
    I_G = float(data.Ag[5, 2])
    column = {}
    for tip in ("right_tip", "left_tip"):
        J_star = dy.generalized_jacobian(robot, data, q, tip)[0]
        assert robot.joint_names[-1] == "wheel"
        r = dy.tip_position(robot, data, q, tip)[:2] - G[:2]
        np.testing.assert_allclose(J_star[:, -1], -J_r / I_G * np.array([-r[1], r[0]]),
                                   rtol=1e-12, atol=0)  # fmt: skip
        column[tip] = [f"{c:.2e}".replace("e-0", "e-") for c in J_star[:, -1]]
    I_0, _, _ = sc.attitude.gains(robot, q)
    paper, paper_hold = _run("paper"), _run("paper", **WHEEL_HOLD)
    shipped, small = _run("reaction_wheel"), _run("reaction_wheel_small")
    free = _run("reaction_wheel", **{"attitude.law": "none", "trajectory.hold": 0.0})
    limits = {
        tau: _run("reaction_wheel", **{"attitude.torque_max": tau}) for tau in (0.1, 1.0, 5.0)
    }
    limits[45.0] = shipped
    assert shipped.scenario.attitude.torque_max == 45.0 and shipped.scenario.trajectory.hold == 1.0
    bands = {w: _run("reaction_wheel", **{"attitude.bandwidth": w}) for w in (5.0, 10.0, 20.0)}
    bands[60.0] = shipped
    assert shipped.scenario.attitude.bandwidth == 60.0
    torque = shipped.series["attitude.rotor_torque"]
    i = int(np.argmax(np.abs(torque)))
    a, s = small.scenario.attitude, sc.attitude
    assert (a.torque_max, a.rotor_inertia, a.momentum_max) == (0.1, 0.001364, 1.0)
    five = [e for e in limits[5.0].events if e.arm == ""]

    def t(kind, n=0):
        return f"{[e.t for e in five if e.kind == kind][n]:.3f}"

    low, t_low = _peak(limits[5.0])
    assert limits[5.0].peak_base_rotation()[0] < 0.0  # the peak is the hold's, below the start

    def row(r):
        return f"{_peak(r)[0]:.3g}"

    quotes = [
        ("In the ``paper`` run it turns by {} degrees at its peak ({} s) and ends {} degrees off",
         (f"{_peak(paper)[0]:.3f}", f"{_peak(paper)[1]:.2f}", _end(paper).lstrip("-"))),
        ("{} kg, ``J_r = {} kg m^2`` about its spin axis. The base's own mass properties are "
         "Table II's less the rotor's ({} kg, {} kg m^2 about z), so that the base with its "
         "rotor locked is Table II's body ({} kg, {} kg m^2,",
         (f"{rotor.mass:g}", f"{J_r:g}", f"{base.mass:g}", f"{base.inertia[2, 2]:g}", f"{base.mass + rotor.mass:g}",
          f"{base.inertia[2, 2] + J_r:g}")),
        ("gives the right tip's column as ({}, {}) m/rad and the left tip's as ({}, {}) m/rad",
         (*column["right_tip"], *column["left_tip"])),
        ("at ``J_r / I_G`` = {} rad/s (``I_G`` = {} kg m^2,",
         (f"{J_r / I_G:.2e}".replace("e-0", "e-"), f"{I_G:.2f}")),
        (", {} kg m^2 for Table I's configuration)", (f"{I_0:.2f}",)),
        ("``omega_n = {} rad/s`` ({} times the docking path's", (f"{s.bandwidth:g}",
                                                                  f"{s.bandwidth / OMEGA:.0f}")),
        ("``zeta = {}``: the curve plans on an eighth of the torque", (f"{s.damping:g}",)),
        ("which the shipped loop takes up with up to {} N m", (f"{np.abs(torque).max():.2f}",)),
        ("With the shipped loop the wheel's torque peaks at {} N m at {} s, just after ``t0``, "
         "and its momentum at {} N m s",
         (f"{np.abs(torque).max():.2f}", f"{shipped.t[i]:.3f}", f"{_most(shipped, 'rotor_momentum'):.2f}")),
        ("as slow as the path ({} rad/s, against its {} rad/s) asks {} of it and lets the base "
         "turn {} degrees",
         ("5", f"{OMEGA:.1f}", f"{_most(bands[5.0], 'rotor_torque') / np.abs(torque).max():.2f}",
          f"{_peak(bands[5.0])[0]:.1f}")),
        ("whose speed carries ``h_z`` ({} N m s at {} rad/s)",
         (f"{s.momentum_max:g}", f"{s.momentum_max / J_r:g}")),
        ("0.1 N m, 7000 rpm, 0.001364 kg m^2 ({} N m s), 0.9 kg",
         (f"{0.001364 * 7000 * 2 * math.pi / 60:.1f}",)),  # J_r omega at 7000 rpm
    ]  # fmt: skip
    for w, r in bands.items():
        j = int(np.argmax(np.abs(r.series["attitude.rotor_torque"])))
        quotes.append((" ".join((f"{w:g}", f"{_most(r, 'rotor_torque'):.2f}", f"{r.t[j]:.3f}",
                                 f"{_most(r, 'rotor_momentum'):.2f}", row(r))), ()))  # fmt: skip
    quotes += [
        (" ".join(("``paper``", f"{_peak(paper)[0]:.3f}", _end(paper), "(none) (none)")), ()),
        (" ".join(("``paper``, 1 s hold", f"{_peak(paper_hold)[0]:.3f}", _end(paper_hold),
                   "(none) (none)")), ()),
        (" ".join(("``reaction_wheel`` (1 s hold)", row(shipped), _end(shipped),
                   f"{np.abs(torque).max():.2f} N m", f"{_most(shipped, 'rotor_momentum'):.2f} N m s")),
         ()),
        (" ".join(("``reaction_wheel_small`` (1 s)", f"{_peak(small)[0]:.3f}", _end(small),
                   f"{_most(small, 'rotor_torque'):g} N m",
                   f"{_most(small, 'rotor_momentum'):.3g} N m s")), ()),
        ("the 0.1 N m it gives takes {} N m s of the {} the gyro takes up",
         (f"{_most(small, 'rotor_momentum'):.3g}", f"{_most(shipped, 'rotor_momentum'):.2f}")),
        (f"(no wheel) {_peak(paper_hold)[0]:.3f} at {_peak(paper_hold)[1]:.2f} s "
         f"{_end(paper_hold)} (none)", ()),
    ]  # fmt: skip
    for tau, r in limits.items():
        peak, when = _peak(r)
        quotes.append((f"{tau:g} N m {peak:.3g} at {when:.2f} s {_end(r)} "
                       f"{_most(r, 'rotor_momentum'):.3g} N m s", ()))  # fmt: skip
    quotes += [
        ("At 5 N m the motor saturates at once ({} s), its command goes onto the braking curve at "
         "{} s, it leaves its limit at {} s and saturates the other way at {} s; the arms' "
         "reversed torque takes the base to -{} degrees in the hold ({} s), and the wheel then "
         "brings it back to {} degrees",
         (t("wheel_torque_limit"), t("wheel_braking_curve"), t("wheel_torque_free"),
          t("wheel_torque_limit", 1), f"{low:.3f}", f"{t_low:.2f}", _end(limits[5.0]))),
        ("its absolute rate stays zero ({} rad/s, round-off)",
         (f"{_most(free, 'rotor_rate'):.0e}",)),
        ("it peaks at {} degrees against the paper's {}",
         (f"{_peak(free)[0]:.4f}", f"{_peak(paper)[0]:.4f}")),
    ]  # fmt: skip
    return quotes


QUOTES["attitude"] = _attitude_quotes  # its own block, after the table's other pages


def _capture_quotes():
    """The central impact of docs/theory/capture.rst: Schwager and Poeschel's closed forms
    for the paper's gripper between the test robot's slider (15.68 kg) and the object."""
    m = 15.68 * 10.0 / (15.68 + 10.0)
    zeta = 10.0 / (2.0 * math.sqrt(100.0 * m))
    omega_d = math.sqrt(100.0 / m) * math.sqrt(1.0 - zeta**2)
    arc = math.pi - 2.0 * math.asin(zeta)
    e = math.exp(-zeta * arc / math.sqrt(1.0 - zeta**2))
    half = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta**2))
    return [
        ("with effective mass :math:`m = m_1 m_2 / (m_1 + m_2) = {}` kg", (f"{m:.3f}",)),
        (":math:`\\zeta = {}`, :math:`e = {}` and :math:`t_c = {}` s; the half period to zero "
         "compression would give {} and {} s",
         (f"{zeta:.3f}", f"{e:.3f}", f"{arc / omega_d:.3f}", f"{half:.2f}",
          f"{math.pi / omega_d:.2f}")),
    ]  # fmt: skip


def _matching_quotes():
    """The apparent masses of docs/theory/capture.rst's impedance matching: the paper's robot
    at the ``capture`` scenario's initial configuration (:mod:`ffdock.matching`)."""
    from ffdock.impedance import ClosedLoop, ControllerParams
    from ffdock.matching import apparent_mass, matched_inertia

    system = DockingSystem(load_scenario("capture"))
    robot, q0, normals = system.robot, system.q0, system.squeeze
    foundation = system.scenario.foundation

    def mass(M_c):
        loop = ClosedLoop(robot, ControllerParams(M_c=M_c), foundation, normals=normals)
        return float(np.mean(apparent_mass(loop, loop.initial_state(q0))))

    matched = matched_inertia(robot, ControllerParams(), foundation, q0, normals, 10.0)
    return [
        (":math:`m_k` = {} kg at :math:`M_c = 0`, {} kg at Table II's 1 kg and {} kg at 10 kg",
         (f"{mass(0.0):.2f}", f"{mass(1.0):.2f}", f"{mass(10.0):.1f}")),
        ("For the 10 kg target, :math:`M_c` = {} kg.", (f"{matched:.3f}",)),
    ]  # fmt: skip


def _comparison_quotes():
    """The gallery's stiff and matched impedances (``examples/capture_matching.py``), and the
    lighter tips of M_c = 0 and Table II's 1 kg on the same target."""
    example = _example("capture_matching")
    rows = {label: row for label, (_, row) in example.compare().items()}
    s, m = rows["stiff"], rows["matched"]
    light = [example.measure(simulate(load_scenario("capture", {**example.SHARED,
                                                                "controller.M_c": M_c})))
             for M_c in (0.0, 1.0)]  # fmt: skip
    # the page says these hold from the first touch: no release after it
    assert m["bounces"] == 0 and [r["bounces"] for r in light] == [0, 0]
    return [
        ("With a stiff impedance, :math:`M_c` = {} kg ({} kg at the tips), the tips bounce off {} "
         "times (releases after their first touches) and hold from {} s, with a peak force of "
         "{} N. Matched ({} kg at the tips), they hold from the first touch at {} s, with a "
         "peak force of {} N and less energy dissipated in the grippers and pads ({} against "
         "{} J). The heavy impedance also lags its reference more and touches faster ({} "
         "against {} m/s).",
         (f"{s['M_c_kg']:g}", f"{s['apparent_mass_kg']:.1f}", s["bounces"],
          f"{s['time_to_hold_s']:.2f}", f"{s['peak_force_N']:.1f}",
          f"{m['apparent_mass_kg']:.0f}", f"{m['time_to_hold_s']:.2f}",
          f"{m['peak_force_N']:.1f}", f"{m['dissipated_physical_J']:.3f}",
          f"{s['dissipated_physical_J']:.3f}", f"{s['impact_speed_m_s']:.2f}",
          f"{m['impact_speed_m_s']:.2f}")),
        ("also hold from the first touch, with peak forces of {} and {} N",
         tuple(f"{r['peak_force_N']:.0f}" for r in light)),
    ]  # fmt: skip


QUOTES["capture"] = lambda: _capture_quotes() + _matching_quotes() + _comparison_quotes()


def _space_quotes():
    """docs/theory/space.rst's table: the three scenarios on floating roots against the plane."""
    from ffdock._data import data_path

    def exp1(x):
        return f"{x:.1e}".replace("e-0", "e-")

    rows = {}
    for name, urdf in (("paper", "dual_arm_free_flyer.urdf"), ("three_arm", "tri_arm_free_flyer.urdf"),
                       ("waypoints", "dual_arm_free_flyer.urdf"),
                       ("capture", "dual_arm_free_flyer.urdf")):  # fmt: skip
        text = data_path("urdf", urdf).read_text().replace('type="planar"', 'type="floating"')
        path = Path(tempfile.mkdtemp()) / urdf
        path.write_text(text)
        plane, space = _run(name), _run(name, **{"robot.urdf": str(path)})
        rows[name] = (
            exp1(np.abs(space.force - plane.force).max()),
            exp1(np.abs(space.tip[..., :2] - plane.tip).max()),
            "0" if not np.abs(space.tip[..., 2]).any() else exp1(np.abs(space.tip[..., 2]).max()),
            space.nfev,
            plane.nfev,
            max(abs(a.t - b.t) for a, b in zip(space.events, plane.events, strict=True)),
            space.momentum_drift()["linear_rel"],
        )
    order = [rows[n] for n in ("paper", "three_arm", "waypoints", "capture")]
    return [
        ("* - gripping force (bound 1e-5 N) - {} N - {} N - {} N - {} N",
         tuple(r[0] for r in order)),
        ("* - tip in x and y (bound 1e-7 m) - {} m - {} m - {} m - {} m",
         tuple(r[1] for r in order)),
        ("* - tip out of the plane (bound 1e-9 m) - {} - {} - {} - {}",
         tuple(r[2] for r in order)),
        ("* - RHS evaluations (planar run's) - {} ({}) - {} ({}) - {} ({}) - {} ({})",
         tuple(v for r in order for v in r[3:5])),
        ("The events are the same, within {} s.", (exp1(max(r[5] for r in order)),)),
        ("drifts by {} of what the object carried in the paper run",
         (exp1(rows["paper"][6]),)),
    ]  # fmt: skip


def _dock_3d_quotes():
    """docs/theory/space.rst's docking in space: ``ffdock dock dock_3d``'s summary."""

    def exp1(x):
        return f"{x:.1e}".replace("e-0", "e-")

    r = _run("dock_3d")
    summary = r.summary()
    F = r.force[r.t >= r.scenario.trajectory.t0]
    drift = summary["momentum_drift"]
    end = summary["path_end_error"]
    return [
        ("both arms stay between {} and {} N while docking", (f"{F.min():.1f}", f"{F.max():.1f}")),
        ("drifts by {} of what the object carried (bound 1e-8)",
         (exp1(max(drift["linear_rel"], drift["angular_rel"])),)),
        ("the books close to {} (bound 1e-8)", (exp1(max(summary["energy_residual"].values())),)),
        ("the box ends {} mm and {} degrees from the last waypoint",
         (f"{end['position_m'] * 1e3:.2f}", f"{end['angle_deg']:.2f}")),
        ("The run takes {} right-hand sides", (r.nfev,)),
    ]  # fmt: skip


QUOTES["space"] = lambda: _space_quotes() + _dock_3d_quotes()


@pytest.mark.parametrize("name", sorted(QUOTES))
def test_theory_page_quotes_the_numbers_the_code_computes(name):
    page = _page(name)
    missing = []
    for template, numbers in QUOTES[name]():
        text = " ".join(template.format(*numbers).split())
        if text not in page:
            missing.append(text)
    assert not missing, f"{name}.rst does not say (or no longer says) {missing}"


def test_getting_started_lists_every_shipped_scenario():
    shipped = {p.name for p in (ROOT / "scenarios").glob("*.toml")}
    text = (ROOT / "docs" / "getting_started.rst").read_text(encoding="utf-8")
    listed = set(re.findall(r"``scenarios/([A-Za-z0-9_]+\.toml)``", text))
    assert listed == shipped


def test_shipped_scenarios_comments_name_no_issue_and_only_readme_sections_that_exist():
    # A comment that points the reader elsewhere points at something there: a README
    # section by its heading, a file that exists. Issue numbers mean nothing to a reader.
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    sections = set(re.findall(r"^#+ (.+)$", readme, flags=re.M))
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        comments = " ".join(
            line.split("#", 1)[1] for line in path.read_text().splitlines() if "#" in line
        )
        comments = " ".join(comments.split())  # a comment's lines joined
        assert not re.search(r"\bissues? *#? *\d+|#\d+", comments, flags=re.I), path.name
        for name in re.findall(r"README'?s? \"([^\"]+)\"", comments):
            assert name in sections, f"{path.name}: README has no section {name!r}"
        for cited in re.findall(
            r"\b((?:docs|scenarios|urdf|tests)/[\w/.]+\.(?:rst|toml|urdf|py))", comments
        ):
            assert (ROOT / cited).is_file(), f"{path.name}: {cited}"


# ------------------------------------------------------------------ the stiff-grippers maps
def _example(name: str):
    """``examples/<name>.py`` as a module (the gallery's scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(
        f"example_{name}", ROOT / "examples" / f"{name}.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_stiff_grippers_page_states_what_its_maps_recomputed_show():
    """Both laws over the page's grid of grippers and objects, each gripper at the page's
    tuning rule (``examples/stiff_grippers.py``'s ``force_map``, what ``--maps`` draws), against
    the page's reading of the maps: which cells of the paper's law are in band (typed from the
    page's sentence), its counts, no crush, the docking force from 1e4 N/m, and the
    force-tracking law's range. About a minute on two workers: the one check of these 70 runs."""
    from concurrent.futures import ProcessPoolExecutor

    maps = _example("stiff_grippers")
    with ProcessPoolExecutor(2) as executor:
        paper, tracking = (maps.force_map(name, executor) for name in maps.MAPS)
    page = " ".join(_page("stiff_grippers").split())
    # "every object at 100 N/m; at 300 to 3e3 N/m the objects up to 10 kg (and 100 kg at
    # 300 N/m); from 1e4 N/m none"
    stated = {(1e2, m) for m in maps.MASSES}
    stated |= {(K, m) for K in (3e2, 1e3, 3e3) for m in (1.0, 3.0, 10.0)} | {(3e2, 100.0)}
    in_band = {(r["contact.K_g"], r["object.mass"]) for r in paper.rows if r["in_band"]}
    assert in_band == stated
    n, runs = paper.counts()["in_band"], paper.counts()["runs"]
    assert f"The paper's law holds the band in {n} of {runs} runs" in page
    assert f"{n} of {runs} runs in band" in page and runs == len(maps.K_GS) * len(maps.MASSES)
    assert not any(r["crushed"] for r in paper.rows + tracking.rows)  # "No run crushes"
    stiff = [r for r in paper.rows if r["contact.K_g"] >= 1e4]
    ends = [r for r in stiff if r["status"] == "ok"]
    light = [min(r["dock_F_min_R"], r["dock_F_min_L"]) for r in ends if r["object.mass"] <= 10]
    heavy = [max(r["dock_F_max_R"], r["dock_F_max_L"]) for r in ends if r["object.mass"] >= 10]
    span = f"{min(light):.1f}-{max(light):.1f} N"
    assert f"to {span} for objects of 1 to 10 kg, and for 10 and 30 kg also rises" in page
    assert f"(to {max(heavy):.1f} N at most)" in page
    assert f"falls below the band (to {span} for 1-10 kg)" in page
    assert f"falls below the band (to {span} for 1-10 kg)" in " ".join(_page("readings").split())
    # the runs that end failed: the 100 kg object, at the singularity margin of theory/limits
    failed = [r for r in stiff if r["status"] != "ok"]
    assert {r["object.mass"] for r in failed} == {100.0} and len(failed) == 3
    assert all("arm R's elbow came within 5 deg of straight" in r["reason"] for r in failed)
    t_fail = [r["t_fail"] for r in failed]
    assert f"within 5 degrees of straight at {min(t_fail):.2f} to {max(t_fail):.2f} s" in page
    assert tracking.counts()["in_band"] == tracking.counts()["runs"] == runs
    lo = min(min(r["dock_F_min_R"], r["dock_F_min_L"]) for r in tracking.rows)
    hi = max(max(r["dock_F_max_R"], r["dock_F_max_L"]) for r in tracking.rows)
    assert f"holds the band in all {runs} runs, within {lo:.1f} .. {hi:.1f} N while docking" in page
