"""The main job end to end: `ffdock dock` and the API example write what the docking issue lists."""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from expected import PAPER_CSV_HEADER, PAPER_FIGURES
from terminal import close, read_until

from ffdock import cli

ROOT = Path(__file__).resolve().parents[1]


def _load_example(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_outputs(out: Path):
    for name in ("trajectory.csv", "trajectory.npz", "summary.json", *PAPER_FIGURES):
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == PAPER_CSV_HEADER
    assert len(rows) == 2752  # header + 0..2.75 s every 1 ms
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert isinstance(summary["nfev"], int) and summary["nfev"] > 0
    assert summary["wall_time_s"] > 0
    return summary


def test_dock_cli_from_another_directory_writes_everything(tmp_path):
    # A subprocess from an unrelated working directory: the URDF and the
    # scenario are found as package data, not through the checkout.
    out = tmp_path / "run"
    import ffdock

    # Import ffdock from where this test process found it (the installed wheel in CI).
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(Path(ffdock.__file__).parents[1])}
    proc = subprocess.run(
        [sys.executable, "-m", "ffdock", "dock", "--out", str(out), "--quiet", "--no-html"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    summary = _check_outputs(out)
    assert "docking force, right_tip" in proc.stdout
    for band in summary["docking_force"].values():
        assert 36.0 <= band["min"] and band["max"] <= 45.0


def test_dock_cli_in_process_with_override(tmp_path, capsys):
    out = tmp_path / "heavy"
    code = cli.main(
        ["dock", "--out", str(out), "--quiet", "--no-html", "--no-plots", "--set", "object.mass=50"]
    )
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario_values"]["object"]["mass"] == 50.0
    assert "status" in capsys.readouterr().out


def test_docking_example_runs_headless(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    example = _load_example("docking")
    assert example.main(["--out", str(tmp_path)]) == 0
    _check_outputs(tmp_path)
    assert "docking force" in capsys.readouterr().out
    # The issue asks for an example under 40 lines.
    assert len((ROOT / "examples" / "docking.py").read_text().splitlines()) < 40


def test_readme_commands_are_the_ones_ci_runs():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    commands = re.findall(r"^    (python3 -m venv .*)$", readme, flags=re.M)
    assert len(commands) >= 2, "the README opens with the main-job and the test commands"
    main_job, tests = commands[0], commands[1]
    assert "ffdock dock" in main_job
    assert "pytest" in tests and tests in ci.splitlines()


@pytest.mark.parametrize("argv", [["--help"], ["dock", "--help"]])
def test_help_exits_zero(argv, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 0
    assert "usage: ffdock" in capsys.readouterr().out


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    # The README's API example is executed as written (from a scratch directory).
    readme = (ROOT / "README.md").read_text()
    code = re.search(r"```python\n(.*?)```", readme, flags=re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "results" / "heavy" / "summary.json").is_file()
    assert "0.5931" in capsys.readouterr().out


def test_dock_html_writes_one_offline_replay_under_20_mb(tmp_path):
    # Issue 5: `ffdock dock --html out/replay.html` on the paper scenario.
    html = tmp_path / "out" / "replay.html"
    code = cli.main(
        ["dock", "--out", str(tmp_path / "run"), "--quiet", "--no-plots", "--html", str(html)]
    )
    assert code == 0
    assert html.is_file() and 0 < html.stat().st_size < 20 * 2**20
    text = html.read_text()
    sources = re.findall(r"<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*['\"]([^'\"]*)", text, re.I)
    assert not [s for s in sources if s.lower().startswith(("http://", "https://", "//"))]
    assert not (tmp_path / "run" / "replay.html").exists()  # --html replaces the default place


# --------------------------------------------------------------------------- a command line that tells


def test_version_is_the_package_version(capsys):
    import importlib.metadata
    import tomllib

    import ffdock

    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0
    printed = capsys.readouterr().out
    here = Path(ffdock.__file__).resolve()
    try:
        dist = importlib.metadata.distribution("ffdock")
        installed = any(Path(dist.locate_file(f)).resolve() == here for f in dist.files or ())
    except importlib.metadata.PackageNotFoundError:
        installed = False
    if installed:  # this ffdock is an installed one: its metadata
        expected = dist.version
    else:  # a checkout: the file pyproject.toml names as the version's one place
        pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
        assert "version" in pyproject["project"]["dynamic"]
        path = ROOT / pyproject["tool"]["hatch"]["version"]["path"]
        expected = re.search(r'^__version__ = "([^"]+)"$', path.read_text(), flags=re.M)[1]
    assert printed == f"ffdock {expected}\n"
    assert ffdock.__version__ == expected


def _summary_without_wall_time(path: Path) -> dict:
    summary = json.loads(path.read_text())
    summary.pop("wall_time_s")
    return summary


def test_show_prints_a_toml_that_docks_as_the_same_run(tmp_path, capsys):
    import tomllib

    from ffdock.scenario import field_docs, load_scenario, scenario_to_dict

    assert cli.main(["show", "paper"]) == 0
    text = capsys.readouterr().out
    (tmp_path / "s.toml").write_text(text)
    # Every key of the resolved scenario, with its value and its field's docstring as comment.
    doc = tomllib.loads(text)
    scenario = load_scenario("paper")
    assert doc == scenario_to_dict(scenario)
    for section, table in doc.items():
        if section in ("name", "seed"):
            continue
        docs = field_docs(type(getattr(scenario, section)))
        for key in table:
            line = next(li for li in text.splitlines() if re.match(rf"{key} +=", li))
            comment = line.split("  # ", 1)[1]
            assert key == "law" or comment in " ".join(docs[key].replace("``", "").split()), key
    # Units, as the dataclasses' docstrings give them.
    assert re.search(r"^mass = 10\.0 +# Floating body mass M_b, kg\b", text, flags=re.M)
    assert re.search(r"^K_g = 100\.0 +# Gripper stiffness K_g, N/m\b", text, flags=re.M)
    assert re.search(
        r"^hold = 0\.0 +# Time the last pose is held after the path, s\b", text, flags=re.M
    )
    argv = ["--quiet", "--no-html", "--no-plots"]
    assert cli.main(["dock", str(tmp_path / "s.toml"), "--out", str(tmp_path / "a"), *argv]) == 0
    assert cli.main(["dock", "paper", "--out", str(tmp_path / "b"), *argv]) == 0
    a = _summary_without_wall_time(tmp_path / "a" / "summary.json")
    b = _summary_without_wall_time(tmp_path / "b" / "summary.json")
    assert a == b


def test_show_prints_the_waypoints_path_as_lists_that_read_back_the_same(tmp_path, capsys):
    import tomllib

    from ffdock.scenario import load_scenario

    assert cli.main(["show", "waypoints"]) == 0
    text = capsys.readouterr().out
    path = tomllib.loads(text)["path"]
    scenario = load_scenario("waypoints")
    assert path == {
        "law": "waypoints",
        "poses": [list(pose) for pose in scenario.path.poses],
        "times": list(scenario.path.times),
    }
    assert "# note: trajectory.R is ignored" in text
    (tmp_path / "s.toml").write_text(text)
    assert load_scenario(tmp_path / "s.toml") == scenario


def test_show_with_a_law_change_lists_that_laws_parameters(capsys):
    import tomllib

    from ffdock.grasp import HuntCrossleyParams

    assert cli.main(["show", "--set", "contact.law=hunt_crossley"]) == 0
    contact = tomllib.loads(capsys.readouterr().out)["contact"]
    defaults = HuntCrossleyParams()
    assert contact == {"law": "hunt_crossley"} | {
        f: getattr(defaults, f)
        for f in ("K_p", "R_p", "crush_limit", "tangential", "mu_s", "mu_k", "gap0", "K", "n")
        + ("lam",)
    }


def test_set_inside_a_table_merges_into_it_on_a_file_without_that_table(tmp_path, capsys):
    import tomllib

    from ffdock.scenario import load_scenario

    # stiff_grasp's file has no [initial]: the joint table is the paper's, one angle changed.
    assert "initial" not in tomllib.loads((ROOT / "scenarios" / "stiff_grasp.toml").read_text())
    paper = tomllib.loads((ROOT / "scenarios" / "paper.toml").read_text())
    joints = paper["initial"]["joints_deg"]
    s = load_scenario("stiff_grasp", {"initial.joints_deg.right_elbow": 40.0})
    assert s.initial.joints_deg == {**joints, "right_elbow": 40.0}
    assert list(s.initial.joints_deg) == list(joints)
    # And through the command line, a run that starts there.
    out = tmp_path / "run"
    argv = ["dock", "stiff_grasp", "--out", str(out), "--quiet", "--no-html", "--no-plots"]
    assert cli.main([*argv, "--set", "initial.joints_deg.right_elbow=40"]) == 0
    values = json.loads((out / "summary.json").read_text())["scenario_values"]
    assert values["initial"]["joints_deg"] == {**joints, "right_elbow": 40.0}


@pytest.mark.parametrize(
    ("override", "line"),
    [
        # An unknown key: named, blamed on --set, with the keys that exist.
        (
            "object.mas=5",
            "--set object.mas: unknown key; expected one of ['mass', 'inertia', 'moments', 'axes', 'twist0']",
        ),
        # A tip that does not exist: the robot's links are named, not the input repeated.
        (
            'robot.tips=["right_tip","nope"]',
            "has no frame named 'nope'; expected one of its links ['world', 'base', "
            "'left_upper_arm', 'left_forearm', 'left_tip', 'right_upper_arm', 'right_forearm', "
            "'right_tip'] (its leaves, the default tips: ['right_tip', 'left_tip'])",
        ),
    ],
)
def test_expected_names_what_exists(tmp_path, capsys, override, line):
    out = tmp_path / "run"
    code = cli.main(["dock", "--out", str(out), "--quiet", "--set", override])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("ffdock: error: ") and err.rstrip("\n").endswith(line)
    assert "paper.toml" not in err.split("has no frame")[0] or "urdf" in err
    assert not out.exists()


def test_default_output_directory_is_results_scenario_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["--quiet", "--no-html", "--no-plots"]
    assert cli.main(["dock", "stiff_grasp", *argv]) == 0
    assert cli.main(["dock", "paper", *argv]) == 0
    for name in ("stiff_grasp", "paper"):
        summary = json.loads((tmp_path / "results" / name / "summary.json").read_text())
        assert summary["scenario"] == name
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["paper", "stiff_grasp"]
    assert str(Path("results") / "paper") in capsys.readouterr().out


def test_a_scenario_file_writes_results_named_after_it(tmp_path, monkeypatch, capsys):
    # The README's workflow: `ffdock show paper > mine.toml`, an edit, `ffdock dock mine.toml`.
    # The file still says name = "paper"; its run goes to results/mine, results/paper stays.
    from ffdock.io import source_of

    monkeypatch.chdir(tmp_path)
    argv = ["--quiet", "--no-html", "--no-plots"]
    assert cli.main(["dock", "paper", *argv]) == 0
    paper = tmp_path / "results" / "paper"
    before = {p.name: p.read_bytes() for p in paper.iterdir()}
    capsys.readouterr()
    assert cli.main(["show", "paper"]) == 0
    text = capsys.readouterr().out
    assert 'name = "paper"' in text
    edited = re.sub(r"^mass = 10\.0", "mass = 20.0", text, count=1, flags=re.M)
    assert edited != text
    Path("mine.toml").write_text(edited)
    assert cli.main(["dock", "mine.toml", *argv]) == 0
    out, err = capsys.readouterr()
    assert err == ""  # results/mine is new: nothing replaced, nothing to say
    assert re.search(r"^  outputs +results/mine$", out, flags=re.M)
    mine = json.loads((tmp_path / "results" / "mine" / "summary.json").read_text())
    assert mine["scenario_values"]["object"]["mass"] == 20.0
    assert {p.name: p.read_bytes() for p in paper.iterdir()} == before
    assert source_of(paper) == {"builtin": "paper"}
    assert source_of(tmp_path / "results" / "mine") == {"file": str(tmp_path / "mine.toml")}
    # Replacing a run made from another source says so, in one line: the file over the
    # shipped scenario's run, another file of the same name over the first; the same source
    # again says nothing.
    assert cli.main(["dock", "mine.toml", "--out", "results/paper", *argv]) == 0
    assert capsys.readouterr().err == (
        "ffdock: note: results/paper held a run of the shipped scenario 'paper'; "
        "this run of mine.toml replaced it\n"
    )
    Path("other").mkdir()
    Path("other", "mine.toml").write_text(edited)
    assert cli.main(["dock", "other/mine.toml", *argv]) == 0
    assert capsys.readouterr().err == (
        "ffdock: note: results/mine held a run of mine.toml; "
        f"this run of {Path('other', 'mine.toml')} replaced it\n"
    )
    assert cli.main(["dock", "other/mine.toml", *argv]) == 0
    assert capsys.readouterr().err == ""
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["mine", "paper"]


def test_quiet_and_not_a_terminal_write_nothing_on_stderr(tmp_path, capfd):
    argv = ["dock", "--out", str(tmp_path / "run"), "--no-html"]
    assert cli.main([*argv, "--quiet"]) == 0
    assert capfd.readouterr().err == ""
    assert cli.main(argv) == 0  # stderr is not a terminal here: no bars either
    assert capfd.readouterr().err == ""


def test_progress_covers_the_whole_job_on_a_terminal(tmp_path):
    # stderr on a pseudo-terminal: the simulation's bar, then the writing's, to the last figure
    # and the replay. Read until the end of file, every wait bounded (select), nothing sleeps.
    import pty
    import termios
    import time

    out = tmp_path / "run"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    master, slave = pty.openpty()
    termios.tcsetwinsize(slave, (24, 200))
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "ffdock", "dock", "--out", str(out)],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave, env=env,
        )  # fmt: skip
    finally:
        os.close(slave)
    deadline = time.monotonic() + 300
    try:
        err, _ = read_until(master, deadline)  # to the end of file: every process closed it
        proc.wait(timeout=max(deadline - time.monotonic(), 1))
        stdout = proc.stdout.read().decode()
    finally:
        close(proc, master)
    assert proc.returncode == 0, err
    assert "2.750/2.75 s" in err  # the simulation's bar, to its end
    for name in ("trajectory.npz", *PAPER_FIGURES):
        assert name in err, name  # each file named as it is written
    if _have_meshcat():
        assert "replay.html" in err
    writing = err[err.index("writing") :]
    assert re.search(rf"\[{len(PAPER_FIGURES) + 1 + _have_meshcat()} done, ", writing), writing
    assert "status" in stdout


def _have_meshcat() -> bool:
    return importlib.util.find_spec("meshcat") is not None


@pytest.fixture(scope="module")
def main_job(tmp_path_factory) -> Path:
    """The main job, ``ffdock dock`` with every output, run once in this process: its directory."""
    full = tmp_path_factory.mktemp("main_job") / "full"
    assert cli.main(["dock", "--out", str(full), "--quiet"]) == 0
    return full


def _documented_files(path: Path) -> list[str]:
    """The file names in the first column of the file table of README.md (Markdown) or of
    docs/getting_started.rst's "What it writes" (a simple table), in order."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".md":
        rows = text[text.index("| file | content |") :].split("\n\n")[0].splitlines()[2:]
        cells = [row.split("|")[1] for row in rows]
        return [n for cell in cells for n in re.findall(r"`([^`]+)`", cell)]
    lines = text[text.index("What it writes\n") :].splitlines()
    borders = [i for i, line in enumerate(lines) if re.fullmatch(r"=+ +=+", line)][:3]
    width = len(lines[borders[0]].split()[0])
    cells = [line[:width] for line in lines[borders[1] + 1 : borders[2]]]
    return [n for cell in cells for n in re.findall(r"``([^`]+)``", cell)]


def test_the_docs_list_the_files_the_main_job_writes(main_job):
    # README's file table and getting_started's list the same names, each once, and they
    # are what `ffdock dock` writes: all of them, and no other, but rotor.png, which only a
    # robot with a momentum wheel draws (tests/test_attitude.py), and replay.html without
    # meshcat.
    written = {p.name for p in main_job.iterdir()} - {".ffdock"}
    for doc in (ROOT / "README.md", ROOT / "docs" / "getting_started.rst"):
        names = _documented_files(doc)
        assert len(names) == len(set(names)), doc.name
        extra = {"rotor.png"} | (set() if _have_meshcat() else {"replay.html"})
        assert set(names) == written | extra, doc.name
    assert set(PAPER_FIGURES) | {"rotor.png"} == {n for n in names if n.endswith(".png")}


def test_plot_draws_the_same_files_as_dock_without_simulating(
    main_job, tmp_path, capsys, monkeypatch
):
    full, data = main_job, tmp_path / "data"
    assert cli.main(["dock", "--out", str(data), "--quiet", "--no-plots", "--no-html"]) == 0

    def no_simulation(*args, **kwargs):
        raise AssertionError("ffdock plot simulated")

    monkeypatch.setattr(sys.modules["ffdock.simulate"], "simulate", no_simulation)
    before = {p.name: p.read_bytes() for p in data.iterdir() if p.name != ".ffdock"}
    assert cli.main(["plot", str(data), "--quiet"]) == 0
    names = sorted(p.name for p in data.iterdir())
    assert names == sorted(p.name for p in full.iterdir())
    for name in names:
        if name.endswith(".png"):  # drawn from the saved run: the same image as the run's own
            assert (data / name).read_bytes() == (full / name).read_bytes(), name
        elif name in before:
            assert (data / name).read_bytes() == before[name], name  # the data kept as it was
    # --out elsewhere: the figures (and replay) only.
    other = tmp_path / "figures"
    assert cli.main(["plot", str(data), "--out", str(other), "--quiet", "--no-html"]) == 0
    assert sorted(p.name for p in other.iterdir()) == sorted([".ffdock", *PAPER_FIGURES])


def test_plot_of_a_directory_without_a_run_is_a_user_error(tmp_path, capsys):
    assert cli.main(["plot", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"ffdock: error: {tmp_path}: has no trajectory.npz; "
        "expected a directory written by `ffdock dock` or Result.save\n"
    )


def test_dock_and_plot_write_the_figures_in_the_format_and_at_the_dpi_asked(
    main_job, tmp_path, capsys
):
    """``--format svg``: every figure the main job writes as a PNG, as an SVG instead (an
    XML document whose root is svg); ``ffdock plot --format png --dpi 50``: each PNG's
    pixels are its size in inches times 50 (Fig 15 is 8.8 x 4.8 in: 440 x 240)."""
    import struct
    import xml.etree.ElementTree as ET

    svg = tmp_path / "svg"
    args = ["dock", "--out", str(svg), "--quiet", "--no-html", "--format", "svg"]
    assert cli.main(args) == 0
    stems = {Path(n).stem for n in PAPER_FIGURES}
    assert {p.stem for p in svg.glob("*.svg")} == stems and not list(svg.glob("*.png"))
    root = ET.parse(svg / "fig15_gripper_force.svg").getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    small = tmp_path / "small"
    args = ["plot", str(main_job), "--out", str(small), "--quiet", "--no-html", "--dpi", "50"]
    assert cli.main(args) == 0
    head = (small / "fig15_gripper_force.png").read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", head[16:24]) == (440, 240)


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--format", "jpg"], "--format: got 'jpg'; expected one of ['png', 'svg', 'pdf']"),
        (["--dpi", "0"], "--dpi: got 0.0; expected a finite number in (0, 2400]"),
    ],
)
@pytest.mark.parametrize("command", ["dock", "plot"])
def test_a_bad_format_or_dpi_is_one_line_exit_2_and_writes_nothing(
    command, option, message, main_job, tmp_path, capsys
):
    out = tmp_path / "out"
    source = ["paper"] if command == "dock" else [str(main_job)]
    assert cli.main([command, *source, "--out", str(out), "--quiet", *option]) == 2
    assert capsys.readouterr().err == f"ffdock: error: {message}\n"
    assert not out.exists()
