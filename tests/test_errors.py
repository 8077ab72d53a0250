"""Bad input and failure: one-line errors with exit code 2 and nothing written, failed
runs that keep what was computed, grasp loss and crushing as events, and outputs that
an interrupt never leaves truncated.
"""

from __future__ import annotations

import csv
import datetime as dt
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from expected import PAPER_CSV_HEADER
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from terminal import close, read_until

import ffdock
from ffdock import cli, cli_dock
from ffdock.dynamics import data_path
from ffdock.io import MARKER
from ffdock.plots import FIGURES
from ffdock.scenario import Scenario, load_scenario, parse_override, scenario_to_dict
from ffdock.simulate import simulate

SRC = Path(ffdock.__file__).resolve().parents[1]
PAPER_URDF = data_path("urdf", "dual_arm_free_flyer.urdf").read_text(encoding="utf-8")
#: "ffdock: error: <file or key>: <what is wrong>; <what is accepted>", one line.
ERROR_LINE = re.compile(r"ffdock: error: (?P<where>[^\n]+?): (?P<wrong>[^\n]+); (?P<ok>[^\n]+)\n")


def _env():
    path = os.pathsep.join(p for p in (str(SRC), os.environ.get("PYTHONPATH", "")) if p)
    return {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg"}


# --------------------------------------------------------------------------- bad inputs


def scenario_file(text, named=None):
    """A case: write ``text`` to ``bad.toml``; the argv of ``ffdock dock`` on it.

    The message must name the file, or ``named`` (a file the scenario refers to).
    """

    def build(tmp):
        path = tmp / "bad.toml"
        path.write_text(text, encoding="utf-8")
        return ["dock", str(path)], named or str(path)

    return build


def _arm_out_of_plane(text: str) -> str:
    """The paper's robot on a floating root with its right shoulder's axis along y: an arm
    that moves its tip out of the base's x-y plane, which needs three joints or more."""
    text = text.replace('type="planar"', 'type="floating"')
    head, tail = text.split('<joint name="right_shoulder"', 1)
    return head + '<joint name="right_shoulder"' + tail.replace('xyz="0 0 1"', 'xyz="0 1 0"', 1)


def urdf_file(edit):
    """A case: a copy of the paper's URDF changed by ``edit(text)``, used by a scenario."""

    def build(tmp):
        urdf = tmp / "robot.urdf"
        urdf.write_text(edit(PAPER_URDF), encoding="utf-8")
        path = tmp / "uses_robot.toml"
        path.write_text(
            '[robot]\nurdf = "robot.urdf"\ntips = ["right_tip", "left_tip"]\n', encoding="utf-8"
        )
        return ["dock", str(path)], str(urdf)

    return build


def command(*argv, named=None):
    """A case: a command line; ``named`` is what the message must name."""

    def build(tmp):
        return list(argv), named

    return build


def sub(old, new, count=1):
    """A URDF edit replacing ``old`` by ``new`` (which must occur)."""

    def edit(text):
        assert old in text, old
        return text.replace(old, new, count)

    return edit


BAD_INPUTS = {
    # ---- scenario files: (case, what the message names besides the file)
    "unknown section": (scenario_file("[objekt]\nmass = 1\n"), "objekt"),
    "unknown key": (scenario_file("[object]\nweight = 5\n"), "object.weight"),
    "unknown top-level key": (scenario_file("speed = 1\n"), "speed"),
    "string for a number": (scenario_file('[object]\nmass = "heavy"\n'), "object.mass"),
    "bool for a number": (scenario_file("[controller]\nK_c = true\n"), "controller.K_c"),
    "array for a number": (scenario_file("[contact]\nK_g = [1, 2]\n"), "contact.K_g"),
    "section not a table": (scenario_file("object = 5\n"), "object"),
    "negative mass": (scenario_file("[object]\nmass = -1\n"), "object.mass"),
    "zero inertia": (scenario_file("[object]\ninertia = 0\n"), "object.inertia"),
    "alpha above 1": (scenario_file("[controller]\nalpha = 1.5\n"), "controller.alpha"),
    "nan": (scenario_file("[contact]\nK_g = nan\n"), "contact.K_g"),
    "inf": (scenario_file("[foundation]\nK_f = inf\n"), "foundation.K_f"),
    "-inf angle": (scenario_file("[initial]\nbase_phi_deg = -inf\n"), "initial.base_phi_deg"),
    "F_lim signed": (scenario_file("[adaptive]\nF_lim = -40.0\n"), "adaptive.F_lim"),
    "F_lim zero": (scenario_file("[adaptive]\nF_lim = 0\n"), "adaptive.F_lim"),
    "t0 = t_end": (scenario_file("[trajectory]\nt0 = 2.75\n"), "trajectory.t_end"),
    "t0 > t_end": (scenario_file("[trajectory]\nt0 = 3\nt_end = 1\n"), "trajectory.t_end"),
    "malformed TOML": (scenario_file("[object\nmass = 1\n"), "not valid TOML"),
    "unknown solver": (scenario_file('[solver]\nmethod = "Euler"\n'), "solver.method"),
    "float event count": (scenario_file("[solver]\nmax_events = 1.5\n"), "solver.max_events"),
    "integer beyond float": (scenario_file("[object]\nmass = 1" + "0" * 400 + "\n"), "mass"),
    "one tip": (scenario_file('[robot]\ntips = ["right_tip"]\n'), "robot.tips"),
    "joint not in robot": (
        scenario_file(
            "[initial]\njoints_deg = { right_shoulder = 30, right_elbow = 35,"
            " left_shoulder = 30, left_knee = 35 }\n"
        ),
        "initial.joints_deg",
    ),
    "joint angle text": (
        scenario_file('[initial]\njoints_deg = { right_elbow = "x" }\n'),
        "initial.joints_deg.right_elbow",
    ),
    "name not text": (scenario_file("name = 3\n"), "name"),
    "missing URDF": (
        scenario_file('[robot]\nurdf = "nowhere.urdf"\n', named="nowhere.urdf"),
        "no such file",
    ),
    "unknown path law": (scenario_file('[path]\nlaw = "spline"\n'), "path.law"),
    "path key of another law": (scenario_file("[path]\ntimes = [3.0]\n"), "path.times"),
    "waypoint pose of two numbers": (
        scenario_file('[path]\nlaw = "waypoints"\nposes = [[0, 0]]\ntimes = [2.5]\n'),
        "path.poses[0]",
    ),
    "missing scenario file": (command("dock", "no_such.toml", named="no_such.toml"), None),
    # ---- URDF files, named by their path
    "URDF malformed XML": (urdf_file(lambda t: t[: len(t) // 2]), "XML"),
    "URDF not a robot": (
        urdf_file(lambda t: t.replace("<robot ", "<sdf ").replace("</robot>", "</sdf>")),
        "<sdf>",
    ),
    "URDF floating root, arm out of its plane": (urdf_file(_arm_out_of_plane), "3 translations"),
    "URDF fixed root": (urdf_file(sub('type="planar"', 'type="fixed"')), "planar"),
    "URDF tip frame missing": (urdf_file(sub('"right_tip"', '"right_hand"', 2)), "right_tip"),
    "URDF zero mass": (urdf_file(sub('<mass value="15.68"/>', '<mass value="0"/>')), "mass"),
    "URDF negative mass": (urdf_file(sub('<mass value="200"/>', '<mass value="-200"/>')), "mass"),
    "URDF mass not a number": (urdf_file(sub('<mass value="200"/>', '<mass value="x"/>')), "mass"),
    "URDF zero inertia": (urdf_file(sub('izz="40"', 'izz="0"')), "izz"),
    "URDF negative inertia": (urdf_file(sub('izz="0.0929"', 'izz="-0.0929"')), "izz"),
    "URDF left arm one joint": (
        urdf_file(
            sub(
                '<joint name="left_elbow" type="revolute">',
                '<joint name="left_elbow" type="fixed">',
            )
        ),
        "left_tip",
    ),
    "URDF right arm one joint": (
        urdf_file(
            sub(
                '<joint name="right_elbow" type="revolute">',
                '<joint name="right_elbow" type="fixed">',
            )
        ),
        "right_tip",
    ),
    # ---- command lines
    "unknown flag": (command("dock", "--fast", named="--fast"), None),
    "unknown command": (command("dok", named="command"), "'dok'"),
    "no command": (command(named="command"), None),
    "--set without =": (command("dock", "--set", "object.mass", named="object.mass"), None),
    "--set unknown section": (command("dock", "--set", "objekt.mass=1", named="objekt"), None),
    "--set unknown key": (command("dock", "--set", "object.weight=1", named="object.weight"), None),
    "--set bad value": (command("dock", "--set", "object.mass=heavy", named="object.mass"), None),
    "--set nan": (command("dock", "--set", "contact.K_g=nan", named="contact.K_g"), None),
    "--set no section": (command("dock", "--set", "mass=5", named="mass"), None),
    "--set twice": (
        command("dock", "--set", "object.mass=5", "--set", "object.mass=6", named="object.mass"),
        None,
    ),
    "--set waypoints without poses": (
        command("dock", "--set", 'path.law="waypoints"', named="path.poses"),
        None,
    ),
    "--set waypoint after t_end": (
        command(
            "dock",
            "--set",
            "path.law=waypoints",
            "--set",
            "path.poses=[[0, 0.45, 10]]",
            "--set",
            "path.times=[3.0]",
            named="path.times",
        ),
        "t_end = 2.75",
    ),
    "--speed zero": (command("dock", "--speed", "0", named="--speed"), None),
    "--speed not a number": (command("dock", "--speed", "fast", named="--speed"), None),
    "model: bad URDF": (command("model", "no_such.urdf", named="no_such.urdf"), None),
    "sweep without --vary": (command("sweep", named="--vary"), None),
    "--vary without =": (command("sweep", "--vary", "object.mass", named="object.mass"), None),
    "--vary empty value": (
        command("sweep", "--vary", "object.mass=1,,2", named="object.mass"),
        None,
    ),
    "--vary unknown key": (
        command("sweep", "--vary", "object.weight=1,2", named="object.weight"),
        None,
    ),
    "--vary bad value": (
        command("sweep", "--vary", "object.mass=1,-2", named="object.mass=-2"),
        None,
    ),
    "--vary t0 beyond t_end": (
        command("sweep", "--vary", "trajectory.t0=1,3", named="trajectory.t0=3"),
        None,
    ),
    "--vary key twice": (
        command("sweep", "--vary", "object.mass=1", "--vary", "object.mass=2", named="object.mass"),
        None,
    ),
    "--vary and --set": (
        command(
            "sweep", "--vary", "object.mass=1,2", "--set", "object.mass=3", named="object.mass"
        ),
        None,
    ),
    "--vary repeated value": (
        command("sweep", "--vary", "object.mass=1,2,1", named="object.mass"),
        None,
    ),
    "--jobs zero": (
        command("sweep", "--vary", "object.mass=1", "--jobs", "0", named="--jobs"),
        None,
    ),
    "--jobs text": (
        command("sweep", "--vary", "object.mass=1", "--jobs", "x", named="--jobs"),
        None,
    ),
    "--band reversed": (
        command("sweep", "--vary", "object.mass=1", "--band", "45,36", named="--band"),
        None,
    ),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS), ids=list(BAD_INPUTS))
def test_bad_input_exits_2_with_one_line_naming_it_and_writes_nothing(case, tmp_path, capfd):
    build, names = BAD_INPUTS[case]
    argv, named = build(tmp_path)
    out = tmp_path / "out"
    if argv and argv[0] in ("dock", "sweep"):
        argv = [*argv, "--out", str(out)]
    before = sorted(p.name for p in tmp_path.iterdir())
    code = cli.main(argv)
    captured = capfd.readouterr()
    assert code == 2, captured.err
    assert captured.out == ""
    m = ERROR_LINE.fullmatch(captured.err)
    assert m, f"not one 'ffdock: error: <where>: <wrong>; <accepted>' line: {captured.err!r}"
    named_part = captured.err.split("; ", 1)[0]  # "ffdock: error: <where>: <what is wrong>"
    assert named in named_part, (named, captured.err)  # the file, key or option
    if names:
        assert names in captured.err, (names, captured.err)
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing else written either


def test_at_least_25_bad_inputs_across_scenario_urdf_and_cli():
    kinds = [
        "scenario"
        if b.__qualname__.startswith("scenario_file")
        else "urdf"
        if b.__qualname__.startswith("urdf_file")
        else "cli"
        for b, _ in BAD_INPUTS.values()
    ]
    assert len(kinds) >= 25
    assert min(kinds.count(k) for k in ("scenario", "urdf", "cli")) >= 8


def test_existing_file_as_out_is_refused_before_the_run(tmp_path, capfd):
    out = tmp_path / "results"
    out.write_text("mine\n")
    assert cli.main(["dock", "--out", str(out), "--quiet"]) == 2
    err = capfd.readouterr().err
    assert ERROR_LINE.fullmatch(err) and err.startswith("ffdock: error: --out: ")
    assert out.read_text() == "mine\n"


def test_signed_force_limit_message_explains_the_magnitude(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[adaptive]\nF_lim = -40\n")
    with pytest.raises(ffdock.ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: adaptive.F_lim: got -40.0 N, a signed force;")
    assert "magnitude" in str(info.value) and isinstance(info.value, ValueError)


def test_errors_from_a_fresh_process_are_one_line_without_traceback(tmp_path):
    # Not in-process: what a user sees, including anything a C++ library prints.
    bad_urdf = tmp_path / "robot.urdf"
    bad_urdf.write_text(_arm_out_of_plane(PAPER_URDF))
    scenario = tmp_path / "s.toml"
    scenario.write_text('[robot]\nurdf = "robot.urdf"\n')
    cases = [
        ["dock", str(scenario)],
        ["dock", "--set", "trajectory.t0=5"],
        ["sweep", "--vary", "object.mass=1,0"],
        ["dock", "--bogus"],
    ]
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "ffdock", *argv, "--out", str(tmp_path / f"out{i}")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=_env(),
            cwd=tmp_path,
        )
        for i, argv in enumerate(cases)
    ]
    for argv, proc in zip(cases, procs, strict=True):
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, (argv, err)
        assert "Traceback" not in err and ERROR_LINE.fullmatch(err), (argv, err)
        assert out == ""
    assert not any(p.name.startswith("out") for p in tmp_path.iterdir())


# --------------------------------------------------------------------------- fuzz the loader


DEFAULTS = {k: v for k, v in scenario_to_dict(Scenario()).items() if k not in ("name", "seed")}
_text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=10)
scalars = (
    st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0, 1, -1, 0.5, 40.0, 2.75, 1e-9, 1e300, "DOP853", "right_tip"])
    | _text
    | st.booleans()
    | st.datetimes()
    | st.dates()
    | st.times()
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(_text, inner, max_size=3),
    max_leaves=6,
)


def near_default(section: str, key: str):
    """Values a user might write for this key: its default, scaled; so that many pass."""
    default = DEFAULTS[section][key]
    if isinstance(default, float):
        return st.just(default) | st.floats(0.25, 2.0).map(lambda f: default * f)
    if isinstance(default, int):
        return st.integers(-5, 5000)
    return st.just(default)


def any_value(section: str, key: str):
    return st.one_of(near_default(section, key), near_default(section, key), values)


def real_table(section: str):
    """A table of some of the section's own keys."""
    return st.lists(st.sampled_from(list(DEFAULTS[section])), unique=True, max_size=4).flatmap(
        lambda keys: st.fixed_dictionaries({k: any_value(section, k) for k in keys})
    )


section_names = st.sampled_from(list(DEFAULTS))
real_entries = section_names.flatmap(lambda sec: st.tuples(st.just(sec), real_table(sec)))
field_names = st.sampled_from(sorted({k for t in DEFAULTS.values() for k in t})) | _text
#: Mostly real sections and keys with plausible values, else anything at all.
documents = st.one_of(
    st.lists(real_entries, max_size=4).map(dict),
    st.lists(real_entries, max_size=4).map(dict),
    st.dictionaries(
        section_names | _text | st.just("name"),
        st.dictionaries(field_names, values, max_size=4) | values,
        max_size=5,
    ),
)
real_overrides = section_names.flatmap(
    lambda sec: st.sampled_from(list(DEFAULTS[sec])).flatmap(
        lambda key: st.tuples(st.just(f"{sec}.{key}"), any_value(sec, key))
    )
)
any_overrides = st.tuples(
    st.tuples(section_names | _text, field_names).map(".".join) | _text, values
)
overrides_maps = st.lists(real_overrides | real_overrides | any_overrides, max_size=3).map(dict)


def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def toml_value(v) -> str:
    """TOML text of a value (strings through JSON escapes, which TOML shares)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, dt.date | dt.time):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_document(doc: dict) -> str:
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for k, table in doc.items():
        if isinstance(table, dict):
            lines.append(f"[{toml_key(k)}]")
            lines.extend(f"{toml_key(f)} = {toml_value(v)}" for f, v in table.items())
    return "\n".join(lines) + "\n"


def check_outcome(call, where: str):
    """``call()`` gives a valid Scenario or raises an FfdockError worded as one line."""
    try:
        result = call()
    except ffdock.FfdockError as exc:
        msg = str(exc)
        assert "\n" not in msg and ": " in msg and "; " in msg, msg
        assert msg.startswith(where), msg
        return exc
    assert isinstance(result, Scenario)
    numbers = []

    def walk(obj):
        if isinstance(obj, dict):
            for v in obj.values():
                walk(v)
        elif isinstance(obj, int | float) and not isinstance(obj, bool):
            numbers.append(obj)

    walk(scenario_to_dict(result))
    assert all(math.isfinite(x) for x in numbers)
    return result


@seed(20261213)
@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(doc=documents)
def test_any_toml_document_gives_a_scenario_or_an_ffdock_error(doc, tmp_path):
    path = tmp_path / "fuzz.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    check_outcome(lambda: load_scenario(path), str(path))


@seed(20261214)
@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(raw=st.binary(max_size=80) | _text.map(lambda s: s.encode("utf-8")))
def test_any_bytes_as_a_scenario_file_give_a_scenario_or_an_ffdock_error(raw, tmp_path):
    path = tmp_path / "bytes.toml"
    path.write_bytes(raw)
    check_outcome(lambda: load_scenario(path), str(path))


@seed(20261215)
@settings(max_examples=300, deadline=None)
@given(overrides=overrides_maps, texts=st.lists(_text, max_size=3))
def test_any_overrides_give_a_scenario_or_an_ffdock_error(overrides, texts):
    paper = str(data_path("scenarios", "paper.toml"))
    outcome = check_outcome(lambda: load_scenario("paper", overrides), "")
    if isinstance(outcome, ffdock.FfdockError):
        assert str(outcome).startswith(("overrides[", paper)), str(outcome)
    for text in texts:  # what `--set TEXT` would do
        try:
            key, value = parse_override(text)
        except ffdock.FfdockError as exc:
            assert str(exc).startswith("--set ") and "\n" not in str(exc)
            continue
        check_outcome(lambda key=key, value=value: load_scenario("paper", {key: value}), "")


# --------------------------------------------------------------------------- faults


def read_csv(path: Path) -> list[list[str]]:
    """All rows of a CSV, checking that none is truncated."""
    text = path.read_text(encoding="utf-8")
    assert text.endswith("\n"), "last line truncated"
    rows = list(csv.reader(text.splitlines()))
    assert rows[0] == PAPER_CSV_HEADER
    for row in rows[1:]:
        assert len(row) == len(PAPER_CSV_HEADER), row
        for i, cell in enumerate(row):  # every cell complete: a number, or the phase
            assert cell in ("grasp", "dock") if i == 1 else math.isfinite(float(cell)), row
    return rows


def test_solver_failure_writes_the_partial_run_and_a_failed_summary(tmp_path, capfd):
    # An absurd gain: K_ini = 1e300 makes gamma overflow as soon as force control
    # starts (F reaches F_lim at about 1.9 s), so the run fails there.
    out = tmp_path / "run"
    argv = ["dock", "--out", str(out), "--quiet", "--no-html", "--no-plots"]
    code = cli.main([*argv, "--set", "adaptive.K_ini=1e300"])
    err = capfd.readouterr().err
    assert code == 3
    assert err.count("\n") == 1 and err.startswith("ffdock: error: simulation failed at t = ")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    t_fail = summary["t_fail"]
    assert 1.5 < t_fail < summary["scenario_values"]["trajectory"]["t0"]
    assert summary["reason"] and summary["reason"] in err
    rows = read_csv(out / "trajectory.csv")
    t = np.array([float(r[0]) for r in rows[1:]])
    dt_sample = summary["scenario_values"]["solver"]["sample_dt"]
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t_fail - 2 * dt_sample <= t[-1] <= t_fail  # everything computed, nothing more
    assert summary["t_end"] == t[-1]
    with np.load(out / "trajectory.npz") as npz:
        assert npz["t"].shape == t.shape


@pytest.mark.parametrize(
    ("gains", "reason"),
    [
        # Stiff enough that DOP853 crawls: the evaluation budget turns it into a failure.
        (["controller.K_c=1e9", "solver.max_nfev=20000"], "step size collapsed"),
        # Stiffer still: the run fails on its own within a second.
        (["controller.K_c=1e12", "controller.M_c=0"], ""),
    ],
)
def test_step_size_collapse_is_a_simulation_error_not_a_hang(tmp_path, gains, reason):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "ffdock", "dock", "--out", str(out), "--quiet", "--no-html"]
    cmd += ["--no-plots"] + [arg for g in gains for arg in ("--set", g)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, env=_env(), timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("no SimulationError within 60 s (a paper run takes about 0.3 s)")
    assert proc.returncode == 3, proc.stderr
    assert reason in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["t_fail"] is not None
    assert reason in summary["reason"]


WEAK_GRIP = """\
# The paper's robot with scenarios/stiff_gripper.toml's gripper (1000 N/m) carrying the
# object 6 cm sideways and 10 cm towards the base in 50 ms: the grip (F_lim = 40 N) is too
# weak for that acceleration. (The path stays within the arms' reach, elbows bent.)
name = "weak_grip"
[contact]
K_g = 1000.0
[trajectory]
A = 0.031
[path]
law = "waypoints"
poses = [[0.06, 0.372, 0.0]]
times = [2.05]
"""


def test_weak_grip_reports_grasp_loss_and_crush_with_times_and_runs_on(tmp_path, capfd):
    scenario = tmp_path / "weak_grip.toml"
    scenario.write_text(WEAK_GRIP)
    out = tmp_path / "run"
    code = cli.main(
        ["dock", str(scenario), "--out", str(out), "--quiet", "--no-html", "--no-plots"]
    )
    assert code == 0, capfd.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["t_end"] == 2.75  # the run went on
    t0 = summary["scenario_values"]["trajectory"]["t0"]
    lost = [e for e in summary["events"] if e["kind"] == "grasp_lost"]
    assert summary["grasp_lost"] is True and lost
    assert t0 < lost[0]["t"] < 2.75 and lost[0]["arm"] in ("right_tip", "left_tip")
    # Where the grasp was lost, that arm's force is zero in the data.
    rows = read_csv(out / "trajectory.csv")
    t = np.array([float(r[0]) for r in rows[1:]])
    col = PAPER_CSV_HEADER.index("F_R" if lost[0]["arm"] == "right_tip" else "F_L")
    after = np.searchsorted(t, lost[0]["t"], side="right")
    assert float(rows[1 + after][col]) == 0.0
    crushed = [e for e in summary["events"] if e["kind"] == "crush"]
    assert summary["crushed"] is True and all(t0 < e["t"] < 2.75 for e in crushed)


def test_force_plot_marks_grasp_loss_and_crush(tmp_path):
    scenario = tmp_path / "weak_grip.toml"
    scenario.write_text(WEAK_GRIP)
    result = simulate(load_scenario(scenario))
    fig = FIGURES["fig15_gripper_force.png"](result)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "grasp lost" in labels and "crush" in labels
    marks = {line.get_label(): line.get_xdata() for line in fig.axes[0].get_lines()}
    lost_t = [e.t for e in result.events if e.kind == "grasp_lost"]
    assert list(marks["grasp lost"]) == lost_t


# --------------------------------------------------------------------------- interrupts


def _check_outputs_complete(out: Path) -> list[str]:
    """Every file present parses completely; no temporary file is left. Returns the names."""
    if not out.exists():
        return []
    names = sorted(p.name for p in out.iterdir() if p.name != MARKER)
    assert not [n for n in names if n.endswith(".tmp") or n.startswith(".")], names
    # Nothing is left beside it either (ffdock writes a run beside its directory first).
    assert not [p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]
    if "trajectory.csv" in names:
        read_csv(out / "trajectory.csv")
    if "summary.json" in names:
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] in ("ok", "failed")
    if "trajectory.npz" in names:
        with np.load(out / "trajectory.npz") as npz:
            assert npz["t"].shape[0] == npz["force"].shape[0]
    for name in names:
        if name.endswith(".png"):
            data = (out / name).read_bytes()
            assert data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82"), name
    return names


#: The progress bar's "<n>/<total> s" (cli_dock._dock's bar_format), n in simulated seconds.
BAR_PROGRESS = re.compile(r"(\d+\.\d{3})/\d+\.\d{2} s \[")


def test_sigint_during_the_run_exits_130_without_traceback_or_partial_files(tmp_path):
    # `ffdock dock` in a subprocess with its stderr on a pseudo-terminal, so the CLI's
    # progress bar (tqdm, disable=None: on for a TTY) is drawn as a user would see it. With
    # F_lim out of reach force control never switches, so the docking phase is one solver
    # piece, here 1000 simulated seconds (about 25 s of computing; the bar moves at every
    # solver step). One SIGINT, sent once the bar shows that piece under way (t0 + 10 s): the
    # run must stop in it, exit 130 and write the grasp phase it completed, whole and saying so.
    import pty
    import termios

    t0 = load_scenario("paper").trajectory.t0
    t_end = t0 + 1000.0
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "ffdock", "dock", "--out", str(out), "--no-html"]
    cmd += ["--set", f"trajectory.t_end={t_end}", "--set", "adaptive.F_lim=1e6"]
    cmd += ["--set", "trajectory.R=0"]  # the tips held: a half circle over 1000 s is out of reach
    cmd += ["--set", "solver.max_nfev=1000000000"]  # the long piece is not a step-size collapse

    def docking(text):
        return any(float(m) >= t0 + 10.0 for m in BAR_PROGRESS.findall(text))

    master, slave = pty.openpty()
    termios.tcsetwinsize(slave, (24, 120))  # a terminal's size (0 x 0 would hide the bar)
    try:
        proc = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave, env=_env()
        )
    finally:
        os.close(slave)
    try:
        deadline = time.monotonic() + 120
        before, eof = read_until(master, deadline, docking)
        assert not eof, f"the run ended before the bar showed it docking: {before!r}"
        proc.send_signal(signal.SIGINT)
        after, _ = read_until(master, deadline)
        proc.wait(timeout=max(deadline - time.monotonic(), 0.1))
        stdout = proc.stdout.read().decode()
    finally:
        close(proc, master)
    err = before + after
    assert BAR_PROGRESS.search(before), before  # the bar was on
    assert proc.returncode == 130, err
    assert "Traceback" not in err + stdout
    line = f"ffdock: interrupted at t = {t0:.6g} s; the partial run, to t = {t0:.6g} s, is written"
    assert f"{line} to {out}" in after
    names = _check_outputs_complete(out)
    assert {"trajectory.csv", "trajectory.npz", "summary.json"} <= set(names), names
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["reason"] == "interrupted by the user"
    assert summary["t_fail"] == t0  # in the docking piece, which starts at t0
    # The data: every sample of the grasp phase (sampled every sample_dt), nothing after.
    rows = read_csv(out / "trajectory.csv")
    dt_sample = summary["scenario_values"]["solver"]["sample_dt"]
    assert t0 - 2 * dt_sample <= float(rows[-1][0]) <= t0


def test_sigint_while_writing_leaves_the_previous_run_whole(tmp_path, monkeypatch, capfd):
    # In-process and deterministic: Ctrl-C (SIGINT to this process) arrives while the new
    # run's data is being written, after its first file is in place. A run is written
    # beside its directory and put in place in one step at the end (ffdock.io), so the
    # directory keeps the previous run, whole: 130, nothing of the new run, nothing left over.
    from ffdock.result import Result

    out = tmp_path / "run"
    argv = ["dock", "--out", str(out), "--quiet", "--no-html", "--no-plots"]
    assert cli.main(argv) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capfd.readouterr()
    real_save, real_replace = Result.save, os.replace
    renames = []  # files put in place by Result.save (atomic writes end with os.replace)

    def replace(src, dst):
        real_replace(src, dst)
        renames.append(Path(dst).name)
        if len(renames) == 1:
            os.kill(os.getpid(), signal.SIGINT)

    def save(self, directory):
        with monkeypatch.context() as patch:
            patch.setattr(os, "replace", replace)
            return real_save(self, directory)

    monkeypatch.setattr(Result, "save", save)
    try:
        code = cli.main([*argv, "--set", "object.mass=20"])
    except KeyboardInterrupt:
        pytest.fail("Ctrl-C while writing escaped cli.main")
    err = capfd.readouterr().err
    assert code == 130, err
    assert err == (
        f"ffdock: interrupted while writing; nothing of this run is written; {out} keeps the run "
        "it held\n"
    )
    assert renames and renames[0] == MARKER  # the signal came as the new run's files began
    _check_outputs_complete(out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


class _Dropped:
    """An object whose finalizer gets the Ctrl-C: SIGINT sent from ``__del__``, whose
    ``KeyboardInterrupt`` Python cannot raise from there (it prints ``Exception ignored``)."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        self.after = "the interrupt is raised in here"


def _extension_init():
    """SIGINT during an extension module's initialization, which (as pybind11's do) turns
    the KeyboardInterrupt into ``ImportError: initialization failed``."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.monotonic()  # the handler runs here at the latest
    except KeyboardInterrupt:
        raise ImportError("initialization failed") from None


@pytest.mark.parametrize("where", ["setup", "finalizer", "extension"])
def test_sigint_before_the_run_writes_nothing_and_says_so(tmp_path, monkeypatch, capfd, where):
    # In-process and deterministic: SIGINT to this process as the scenario's system is
    # checked, before the simulation. Directly, inside a finalizer (as the import system's
    # module locks' weak-reference callbacks get it), or in an extension's initialization
    # that reports it as an ImportError (matplotlib's _image does): never lost, never a
    # traceback or "Exception ignored", the one line says what is left.
    out = tmp_path / "run"
    argv = ["dock", "--out", str(out), "--quiet", "--no-html", "--no-plots"]
    real = cli_dock._check_system

    def check_system(*args):
        real(*args)
        if where == "setup":
            os.kill(os.getpid(), signal.SIGINT)
        elif where == "finalizer":
            _Dropped()  # dropped at once: its __del__ runs here
        else:
            _extension_init()

    monkeypatch.setattr(cli_dock, "_check_system", check_system)
    assert cli.main(argv) == 130
    assert capfd.readouterr().err == "ffdock: interrupted; nothing is written\n"
    assert not out.exists()
    monkeypatch.setattr(cli_dock, "_check_system", real)
    assert cli.main(argv) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(cli_dock, "_check_system", check_system)
    capfd.readouterr()
    assert cli.main([*argv, "--set", "object.mass=20"]) == 130
    assert capfd.readouterr().err == (
        f"ffdock: interrupted; nothing of this run is written; {out} keeps the run it held\n"
    )
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


#: Run as ``python -c``: ffdock's command line (``cli.main()``, reading ``sys.argv``) with
#: TARGET (a function of ffdock.cli_dock) wrapped to print ``WAITING`` on stderr the first time
#: it returns and then wait for SIGINT. Whichever thread the kernel gives the signal to
#: (the figures' pool has threads), its handler writes to the wakeup descriptor, which ends
#: the select, and the KeyboardInterrupt is raised here, in the main thread.
_WAIT_IN = """
import os
import select
import signal
import socket
import sys
from ffdock import cli, cli_dock

def wait_in(real):
    def wrapped(*args, **kwargs):
        out = real(*args, **kwargs)
        if not wrapped.waited:
            wrapped.waited = True
            wake, woken = socket.socketpair()
            woken.setblocking(False)
            signal.set_wakeup_fd(woken.fileno())
            os.write(2, b"WAITING\\n")  # one system call: once it is read, the wait is next
            select.select([wake], [], [])
        return out
    wrapped.waited = False
    return wrapped

TARGET = wait_in(TARGET)
sys.argv = ["ffdock", *sys.argv[1:]]
sys.exit(cli.main())
"""


@pytest.mark.parametrize(
    ("target", "line"),
    [
        ("cli_dock._check_system", "interrupted; nothing of this run is written; {out} keeps the run it held"),
        ("cli_dock._Writing.__call__", "interrupted while writing; nothing of this run is written; {out} keeps the run it held"),
        ("cli_dock._print_summary", "interrupted; the run is written to {out}"),
    ],
    ids=["before the run", "while drawing", "run in place"],
)  # fmt: skip
def test_ctrl_c_at_each_stage_says_what_it_left_without_a_traceback(tmp_path, target, line):
    # The command line in a subprocess, its stderr on a pseudo-terminal, Ctrl-C as a
    # terminal sends it: SIGINT to the whole process group (the figures' worker processes
    # too). The command waits in the stage (for the signal, after printing WAITING), so the
    # signal lands there: 130, one line saying what is left, no traceback, and the
    # directory holds the run it should, whole. (While drawing, it waits after the first
    # figure is written, the others being drawn by the workers.)
    import pty
    import termios

    out = tmp_path / "run"
    argv = ["dock", "--out", str(out), "--no-html"]
    assert cli.main([*argv, "--quiet", "--no-plots"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code = _WAIT_IN.replace("TARGET", target)
    cmd = [sys.executable, "-c", code, *argv, "--set", "object.mass=20"]
    master, slave = pty.openpty()
    termios.tcsetwinsize(slave, (24, 120))
    try:
        proc = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave, env=_env(),
            start_new_session=True,
        )  # fmt: skip
    finally:
        os.close(slave)
    try:
        deadline = time.monotonic() + 120
        shown, eof = read_until(master, deadline, lambda text: "WAITING\r\n" in text)
        assert not eof, shown
        os.killpg(proc.pid, signal.SIGINT)
        after, _ = read_until(master, deadline)
        proc.wait(timeout=max(deadline - time.monotonic(), 0.1))
        stdout = proc.stdout.read().decode()
    finally:
        close(proc, master)
    err = (shown + after).replace("\r", "\n")
    assert proc.returncode == 130, err
    assert "Traceback" not in err + stdout and "Exception ignored" not in err, err
    said = [text for text in err.splitlines() if text.startswith("ffdock: ")]
    assert said == [f"ffdock: {line.format(out=out)}"], err
    _check_outputs_complete(out)
    now = {p.name: p.read_bytes() for p in out.iterdir()}
    if target == "cli_dock._print_summary":
        assert json.loads(now["summary.json"])["scenario_values"]["object"]["mass"] == 20.0
        assert set(FIGURES) <= set(now)
    else:
        assert now == before
