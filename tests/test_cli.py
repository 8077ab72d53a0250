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
