"""ffdock.scenario: the shipped scenarios equal Tables I-II and readings, section 4;
TOML files, overrides and plain dicts are validated with messages that name the
file, the ``section.key`` and what is accepted.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

import ffdock
from ffdock.dynamics import data_path
from ffdock.scenario import (
    BUILTIN,
    Scenario,
    load_scenario,
    parse_override,
    scenario_from_dict,
    scenario_to_dict,
)

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- shipped scenarios


def test_paper_scenario_is_tables_i_and_ii_and_equals_the_defaults():
    s = load_scenario("paper")
    assert s == Scenario()
    assert s.name == "paper"
    # Table I, degrees.
    assert s.initial.joints_deg == {
        "right_shoulder": 30.0,
        "right_elbow": 35.0,
        "left_shoulder": 30.0,
        "left_elbow": 35.0,
    }
    assert (s.initial.base_x, s.initial.base_y, s.initial.base_phi_deg) == (0.0, 0.0, 0.0)
    # Table II, typed here (exact: every value is a short decimal read the same way twice).
    c = s.controller
    assert (c.K_c, c.R_c, c.M_c, c.mu, c.beta, c.alpha) == (1000.0, 100.0, 1.0, 2.0, 2.0, 1.0)
    f = s.foundation
    assert (f.M_f, f.I_f, f.K_f, f.R_f) == (10.0, 40.0, 1000.0, 100.0)
    a = dataclasses.asdict(s.force_limit)
    assert a == {
        "F_lim": 40.0,
        "K_ini": 0.0,
        "K_GP": 0.1,
        "K_GI": 0.1,
        "K_tau": 100.0,
        "R_tau": 80.0,
    }
    assert (s.object.mass, s.object.inertia) == (10.0, 1.0)
    g = s.contact
    assert (g.K_g, g.R_g, g.K_p, g.R_p) == (100.0, 10.0, 1000.0, 100.0)
    # Eqs 16-19 with readings, section 4's speeds.
    t = s.trajectory
    assert (t.t0, t.t_end, t.A, t.R) == (2.0, 2.75, 0.21, 0.10)
    assert t.omega == math.pi / 0.75
    assert s.robot.urdf == "" and s.robot.tips == ("right_tip", "left_tip")


def test_stiff_gripper_differs_from_paper_only_in_k_g_a_and_r():
    paper, stiff = load_scenario("paper"), load_scenario("stiff_gripper")
    assert stiff.contact.K_g == 1000.0
    assert (stiff.trajectory.A, stiff.trajectory.R) == (0.031, 0.05)
    expected = dataclasses.replace(
        paper,
        name="stiff_gripper",
        contact=dataclasses.replace(paper.contact, K_g=1000.0),
        trajectory=dataclasses.replace(paper.trajectory, A=0.031, R=0.05),
    )
    assert stiff == expected


@pytest.mark.parametrize(
    "name", ["paper", "stiff_gripper", "waypoints", "reaction_wheel", "reaction_wheel_small"]
)
def test_builtin_scenarios_load_by_name_and_are_package_data(name):
    assert name in BUILTIN
    path = data_path("scenarios", f"{name}.toml")
    assert path.is_file()
    # Loading the file by path gives the same as loading it by name.
    assert load_scenario(path) == load_scenario(name)
    # The wheel ships the scenarios directory inside the package (pyproject.toml).
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = pyproject["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    assert include["scenarios"] == "ffdock/scenarios"
    assert (ROOT / "scenarios" / f"{name}.toml").is_file()


# --------------------------------------------------------------------------- TOML errors


def write(tmp_path, text, name="scenario.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_a_toml_file_with_some_keys_takes_defaults_for_the_rest(tmp_path):
    path = write(tmp_path, 'name = "mine"\n[object]\nmass = 25\n[solver]\nrtol = 1e-8\n')
    s = load_scenario(path)
    assert s.name == "mine" and s.object.mass == 25.0 and isinstance(s.object.mass, float)
    assert s.solver.rtol == 1e-8
    assert s == dataclasses.replace(
        Scenario(),
        name="mine",
        object=dataclasses.replace(Scenario().object, mass=25.0),
        solver=dataclasses.replace(Scenario().solver, rtol=1e-8),
    )


def test_relative_urdf_is_resolved_against_the_scenario_file(tmp_path):
    path = write(tmp_path, '[robot]\nurdf = "robots/r.urdf"\n')
    assert load_scenario(path).robot.urdf == str(tmp_path / "robots" / "r.urdf")


BAD_FILES = [
    # (TOML text, key named in the message, words of what is accepted)
    ("[objekt]\nmass = 1\n", "objekt", "expected one of"),
    (
        "[object]\nmas = 1\n",
        "object.mas",
        "expected one of ['mass', 'inertia', 'moments', 'axes', 'twist0']",
    ),
    ('[object]\nmass = "heavy"\n', "object.mass", "expected a number"),
    ("[object]\nmass = true\n", "object.mass", "expected a number"),
    ("[object]\nmass = -1.0\n", "object.mass", "expected a finite number > 0"),
    ("[object]\nmass = nan\n", "object.mass", "expected a finite number > 0"),
    ("[contact]\nK_g = inf\n", "contact.K_g", "expected a finite number > 0"),
    ("[controller]\nalpha = 2\n", "controller.alpha", "expected a finite number in [0, 1]"),
    ("[trajectory]\nt_end = 2.0\n", "trajectory.t_end", "expected t_end > t0"),
    ("[trajectory]\nt0 = 3.0\n", "trajectory.t_end", "expected t_end > t0"),
    ("[solver]\nrtol = 0\n", "solver.rtol", "expected a finite number in [1e-14, 0.01]"),
    ('[solver]\nmethod = "Euler"\n', "solver.method", "expected one of ['DOP853'"),
    ("[solver]\nmax_events = 1.5\n", "solver.max_events", "expected an integer"),
    ("[robot]\ntips = ['a', 'a']\n", "robot.tips", "expected a list of distinct, non-empty names"),
    ("[initial]\njoints_deg = { right_shoulder = 'x' }\n", "initial.joints_deg", "number"),
    ("object = 3\n", "object", "expected a table"),
    ('[path]\nlaw = "spline"\n', "path.law", "expected one of ['paper', 'waypoints', 'intercept']"),
    (
        "[path]\nposes = [[0, 0, 0]]\n",
        "path.poses",
        "unknown key for law 'paper'; expected one of ['law', 'u', 'v']",
    ),
    ('[path]\nlaw = "waypoints"\n', "path.poses", "expected at least one pose"),
    ('[path]\nlaw = "waypoints"\nposes = [[0, 0]]\ntimes = [3]\n', "path.poses[0]", "three finite"),
    (
        '[path]\nlaw = "waypoints"\nposes = [0, 0, 0]\ntimes = [3]\n',
        "path.poses[0]",
        "a list of numbers",
    ),
    ('[path]\nlaw = "waypoints"\nposes = 5\ntimes = [3]\n', "path.poses", "lists of numbers"),
    (
        '[path]\nlaw = "waypoints"\nposes = [[0, 0, 0]]\ntimes = [3, 4]\n',
        "path.times",
        "one time per pose",
    ),
    ("name = 3\n", "name", "expected a string"),
]


@pytest.mark.parametrize(("text", "key", "accepted"), BAD_FILES)
def test_bad_value_in_file_names_file_key_and_what_is_accepted(tmp_path, text, key, accepted):
    path = write(tmp_path, text)
    with pytest.raises(ffdock.ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    # "<file>: <section.key>...: <what is wrong>; <what is accepted>"
    assert msg.startswith(f"{path}: {key}"), msg
    assert accepted in msg, msg
    assert isinstance(info.value, ffdock.InputError) and isinstance(info.value, ffdock.FfdockError)


def test_integer_too_large_for_a_float_is_a_scenario_error(tmp_path):
    # tomllib reads integers of any size; a number field must still refuse
    # politely rather than let float() overflow.
    path = write(tmp_path, "[object]\nmass = " + "9" * 400 + "\n")
    with pytest.raises(ffdock.ScenarioError, match=re.escape(f"{path}: object.mass")):
        load_scenario(path)


def test_malformed_toml_and_missing_file(tmp_path):
    path = write(tmp_path, "[object\nmass = 1\n")
    with pytest.raises(ffdock.ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: is not valid TOML")
    assert "expected a TOML document" in str(info.value)
    missing = tmp_path / "absent.toml"
    with pytest.raises(ffdock.ScenarioError) as info:
        load_scenario(missing)
    assert str(info.value).startswith(f"{missing}: no such file")
    assert (
        "expected a TOML scenario file or one of "
        "['paper', 'stiff_gripper', 'stiff_grasp', 'waypoints', 'three_arm', 'reaction_wheel', "
        "'reaction_wheel_small', 'capture', 'dock_3d']" in str(info.value)
    )
    with pytest.raises(ffdock.ScenarioError, match="^papr: no such file"):
        load_scenario("papr")  # a misspelt built-in name


def test_non_utf8_file_is_a_scenario_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "Müller"\n'.encode("latin-1"))
    with pytest.raises(ffdock.ScenarioError, match=re.escape(f"{path}: is not valid TOML")):
        load_scenario(path)


# --------------------------------------------------------------------------- overrides


def test_overrides_apply_on_top_of_a_scenario():
    s = load_scenario("paper", {"object.mass": 50})
    assert s.object.mass == 50.0
    assert s == dataclasses.replace(
        Scenario(), object=dataclasses.replace(Scenario().object, mass=50.0)
    )
    stiff = load_scenario("stiff_gripper", {"trajectory.t_end": 3.0, "solver.method": "RK45"})
    assert stiff.contact.K_g == 1000.0 and stiff.trajectory.t_end == 3.0
    assert stiff.solver.method == "RK45"
    joint = load_scenario("paper", {"initial.joints_deg.right_elbow": 40})
    assert joint.initial.joints_deg["right_elbow"] == 40.0
    assert joint.initial.joints_deg["left_elbow"] == 35.0  # the rest of the table is kept


def test_an_override_sets_one_entry_of_a_list_and_the_runs_seed():
    s = load_scenario("paper", {"object.twist0[2]": 0.01, "seed": 12})
    assert s.object.twist0 == (0.0, 0.0, 0.01) and s.seed == 12  # the default's other entries
    twice = load_scenario("paper", {"object.twist0": [0.1, 0.2, 0.3], "object.twist0[0]": -1})
    assert twice.object.twist0 == (-1.0, 0.2, 0.3)  # an entry of the list given beside it
    with pytest.raises(
        ffdock.ScenarioError,
        match=r"^overrides\[\"object\.twist0\[3\]\"\]: 'twist0' is a list of 3;",
    ):
        load_scenario("paper", {"object.twist0[3]": 1.0})
    with pytest.raises(
        ffdock.ScenarioError, match=r"^overrides\[\"object\.mass\[0\]\"\]: 'mass' is not a list;"
    ):
        load_scenario("paper", {"object.mass[0]": 1.0})
    with pytest.raises(
        ffdock.ScenarioError, match=r"^overrides\[\"object\.twist0\[1\]\"\]: got 'x'"
    ):
        load_scenario("paper", {"object.twist0[1]": "x"})
    with pytest.raises(
        ffdock.InputError, match=r"^seed: got -1; expected an integer in \[0, 2\^63\)"
    ):
        Scenario(seed=-1)


def test_parse_override_reads_toml_values_else_strings():
    assert parse_override("object.mass=50") == ("object.mass", 50)
    assert parse_override(" object.mass = 2.5 ") == ("object.mass", 2.5)
    assert parse_override("solver.method=RK45") == ("solver.method", "RK45")
    assert parse_override('name="x=y"') == ("name", "x=y")
    assert parse_override("controller.alpha=true") == ("controller.alpha", True)
    key, value = parse_override("contact.K_g=nan")
    assert key == "contact.K_g" and math.isnan(value)


@pytest.mark.parametrize(
    ("text", "match"),
    [("nokey", r"^--set nokey: has no '='; expected KEY=VALUE"), ("=1", "empty key or value")],
)
def test_parse_override_refuses_text_without_key_value(text, match):
    with pytest.raises(ffdock.ScenarioError, match=match):
        parse_override(text)


@pytest.mark.parametrize(
    ("override", "match"),
    [
        (
            "foo.bar=1",
            r'^overrides\["foo\.bar"\]: unknown section \'foo\'; expected one of \[\'robot\'',
        ),
        (
            "mass=1",
            r'^overrides\["mass"\]: is not a section\.key name; expected e\.g\. \'object\.mass\'',
        ),
        ("object..mass=1", r"is not a section\.key name"),
        # An override's error is the override's, not the file's: it names --set and its key.
        (
            "object.mas=1",
            r'^overrides\["object\.mas"\]: unknown key; expected one of \[\'mass\', \'inertia\', \'moments\', \'axes\', \'twist0\'\]$',
        ),
        (
            "object.mass=-1",
            r'^overrides\["object\.mass"\]: got -1\.0; expected a finite number > 0',
        ),
        ("object.mass=heavy", r'^overrides\["object\.mass"\]: got \'heavy\' of type str'),
        ("object.mass.x=1", r"'mass' is not a table|object\.mass"),
    ],
)
def test_bad_overrides_raise_scenario_error(override, match):
    key, value = parse_override(override)
    with pytest.raises(ffdock.ScenarioError, match=match):
        load_scenario("paper", {key: value})


# --------------------------------------------------------------------------- round trip


def _custom():
    """Every kind of field changed: floats, a tuple, a nested table, a string, an int."""
    base = load_scenario(
        "paper",
        {
            "object.mass": 2.0,
            "robot.tips": ["left_tip", "right_tip"],
            "initial.joints_deg.left_shoulder": -12.5,
            "solver.method": "Radau",
            "solver.max_events": 7,
        },
    )
    return dataclasses.replace(base, name="custom")  # "name" is no section.key override


@pytest.mark.parametrize("which", ["paper", "stiff_gripper", "waypoints", "custom"])
def test_scenario_to_dict_round_trips(which):
    scenario = _custom() if which == "custom" else load_scenario(which)
    doc = scenario_to_dict(scenario)
    assert scenario_from_dict(doc) == scenario
    # Through JSON too (what summary.json stores): plain data only.
    assert scenario_from_dict(json.loads(json.dumps(doc, allow_nan=False))) == scenario


# --------------------------------------------------------------------------- fuzz


SECTION_KEYS = {
    k: list(v) for k, v in scenario_to_dict(Scenario()).items() if k not in ("name", "seed")
}

toml_scalars = (
    st.text(max_size=8)
    | st.integers()  # tomllib reads integers of any size
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.booleans()
)
toml_values = st.recursive(
    toml_scalars,
    lambda children: (
        st.lists(children, max_size=3) | st.dictionaries(st.text(max_size=6), children, max_size=3)
    ),
    max_leaves=8,
)
# Values a user might plausibly type, so that some documents pass and the range
# checks (not only the type checks) are reached.
plausible = st.floats(-10, 2000) | st.integers(-5, 2000) | st.sampled_from([1e-9, 1e-12, 0.5])


def section_table(section):
    """A table of this section's own keys with plausible or arbitrary values."""
    keys = st.sampled_from(SECTION_KEYS[section])
    return st.tuples(st.just(section), st.dictionaries(keys, plausible | toml_values, max_size=4))


sections = st.sampled_from(list(SECTION_KEYS))
# Real sections with their own keys most of the time, else the fuzz would stop at
# "unknown key" before reaching the type and range checks.
entries = st.one_of(
    sections.flatmap(section_table),
    sections.flatmap(section_table),
    sections.flatmap(section_table),
    st.tuples(sections, st.dictionaries(st.text(max_size=6), toml_values, max_size=2)),
    st.tuples(st.just("name"), toml_values),
    st.tuples(st.text(max_size=6), toml_values),
)
documents = st.lists(entries, max_size=5).map(dict)


@seed(20261230)
@settings(max_examples=200, deadline=None)
@given(documents)
def test_any_toml_like_document_gives_a_scenario_or_an_ffdock_error(doc):
    try:
        result = scenario_from_dict(doc, where="fuzz.toml")
    except ffdock.FfdockError as exc:
        assert str(exc).startswith("fuzz.toml")
    else:
        assert isinstance(result, Scenario)


# --------------------------------------------------------------------------- laws by name


def test_a_contact_law_is_chosen_by_name_with_its_parameters_beside_it(tmp_path):
    path = tmp_path / "hc.toml"
    path.write_text('[contact]\nlaw = "hunt_crossley"\nK = 300.0\nn = 1.4\n')
    s = load_scenario(path)
    assert type(s.contact).law == "hunt_crossley"
    assert (s.contact.K, s.contact.n, s.contact.lam) == (300.0, 1.4, 50.0)  # lam: default
    assert scenario_to_dict(s)["contact"]["law"] == "hunt_crossley"
    # Another law's parameter is refused, naming the law and what it accepts.
    path.write_text('[contact]\nlaw = "hunt_crossley"\nK_g = 300.0\n')
    with pytest.raises(ffdock.ScenarioError, match=r"contact\.K_g: unknown key for law "):
        load_scenario(path)


def test_adaptive_is_the_paper_force_limit_laws_table_under_its_earlier_name(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text("[adaptive]\nK_GP = 0.2\n")
    assert load_scenario(path).force_limit.K_GP == 0.2
    # Either name takes an override, which goes to the table the file has.
    assert load_scenario(path, {"force_limit.K_GI": 0.3}).force_limit.K_GI == 0.3
    assert load_scenario("paper", {"adaptive.K_GP": 0.3}).force_limit.K_GP == 0.3
    # The same parameter in both tables is refused.
    path.write_text("[adaptive]\nK_GP = 0.2\n[force_limit]\nK_GP = 0.3\n")
    with pytest.raises(ffdock.ScenarioError, match="adaptive.K_GP: is also given as force_limit"):
        load_scenario(path)


def test_setting_another_law_drops_the_files_parameters_of_the_old_one():
    s = load_scenario("stiff_gripper", {"contact.K": 500.0, "contact.law": "hunt_crossley"})
    assert type(s.contact).law == "hunt_crossley" and s.contact.K == 500.0
    # Setting the same law keeps the file's parameters.
    assert load_scenario("stiff_gripper", {"contact.law": "paper"}).contact.K_g == 1000.0


def test_arm_labels_and_figures_must_match_the_tips(tmp_path):
    path = tmp_path / "arms.toml"
    path.write_text('[robot]\ntips = ["a", "b"]\nlabels = ["A"]\n')
    with pytest.raises(ffdock.ScenarioError, match="robot.labels: got 1 for 2 tips"):
        load_scenario(path)
    path.write_text('[robot]\ntips = ["a", "b"]\nfigures = [8]\n')
    with pytest.raises(ffdock.ScenarioError, match="robot.figures: got 1 for 2 tips"):
        load_scenario(path)
    path.write_text('[robot]\ntips = ["a", "b"]\n')
    spec = load_scenario(path).robot
    assert spec.labels == () and spec.figures == ()  # the tip names label the columns


#: A waypoints path inside the paper's docking phase (t0 = 2 s, t_end = 2.75 s).
WAYPOINTS = {"path.law": "waypoints", "path.poses": [[0.0, 0.45, 10.0]], "path.times": [2.5]}


def test_a_path_law_is_chosen_by_name_with_its_parameters_beside_it():
    from ffdock.paths import WaypointsParams

    s = load_scenario("paper", WAYPOINTS)
    assert s.path == WaypointsParams(poses=[[0.0, 0.45, 10.0]], times=[2.5])
    assert scenario_to_dict(s)["path"] == {
        "law": "waypoints",
        "poses": [[0.0, 0.45, 10.0]],
        "times": [2.5],
    }
    assert scenario_from_dict(scenario_to_dict(s)) == s
    # The paper's path has one parameter of its own, its plane, and [path] no other key.
    assert scenario_to_dict(load_scenario("paper"))["path"] == {
        "law": "paper", "u": [1.0, 0.0, 0.0], "v": [0.0, 1.0, 0.0],
    }  # fmt: skip
    with pytest.raises(
        ffdock.ScenarioError, match=r'^overrides\["path\.poses"\]: unknown key for law '
    ):
        load_scenario("paper", {"path.poses": [[0.0, 0.45, 10.0]]})
    with pytest.raises(
        ffdock.ScenarioError,
        match=r'^overrides\["path\.law"\]: got \'spline\'; expected one of \[\'paper\'',
    ):
        load_scenario("paper", {"path.law": "spline"})


def test_the_waypoints_law_without_poses_is_a_one_line_error_naming_them():
    key, value = parse_override('path.law="waypoints"')
    with pytest.raises(ffdock.ScenarioError) as info:
        load_scenario("paper", {key: value})
    message = str(info.value)
    assert "\n" not in message and ": path.poses: got (); expected at least one pose" in message
    # A bad entry of an override is named with its index.
    bad = {**WAYPOINTS, "path.poses": [[0.0, 0.45, 400.0]]}
    with pytest.raises(
        ffdock.ScenarioError, match=r'^overrides\["path\.poses"\]\[0\]\[2\]: got 400\.0'
    ):
        load_scenario("paper", bad)


def test_waypoints_times_outside_the_docking_phase_are_refused_naming_them():
    with pytest.raises(ffdock.InputError, match=r"^path\.times: got \[3\.0\] .* t_end = 2\.75"):
        load_scenario("paper", {**WAYPOINTS, "path.times": [3.0]})
    # Moving t_end is what makes them fit.
    s = load_scenario("paper", {**WAYPOINTS, "path.times": [3.0], "trajectory.t_end": 3.5})
    assert s.path.times == (3.0,)


def test_the_waypoints_path_notes_that_trajectory_r_is_ignored():
    assert load_scenario("paper").notes() == []
    (note,) = load_scenario("paper", WAYPOINTS).notes()
    assert note.startswith("trajectory.R is ignored: path.law = 'waypoints'")


@pytest.mark.parametrize(
    ("overrides", "where"),
    [
        ({"object.mas": 1.0}, 'overrides["object.mas"]: unknown key'),
        ({"object.mass": -1.0}, 'overrides["object.mass"]: got -1.0'),
        ({"obj.mass": 1.0}, 'overrides["obj.mass"]: unknown section'),
    ],
)
def test_a_bad_override_from_python_names_its_key_as_python_indexes_it(overrides, where):
    """load_scenario's message names the key of its ``overrides`` argument, never the
    command line's ``--set`` (which ffdock.cli's messages keep: tests/test_cli.py)."""
    from ffdock import FfdockError

    with pytest.raises(FfdockError) as info:
        load_scenario("paper", overrides)
    assert str(info.value).startswith(where) and "--set" not in str(info.value)
    assert "\n" not in str(info.value)
