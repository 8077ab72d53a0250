"""ffdock.parts: the composer orders the blocks by their signals, and a part written in Python
(here, inside the test: a constant push on the object) is assembled with its book and obeys
the laws it must (Newton, the impulse-momentum theorem, the work of a constant force, the
energy books' closure)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from ffdock import load_scenario, simulate
from ffdock.books import Book
from ffdock.columns import energy_columns
from ffdock.errors import InputError
from ffdock.parts import Port, PythonPart, compose
from ffdock.system import DockingSystem


class Push(PythonPart):
    """A constant force ``F`` (N, world) on the object's centre, and the work it does."""

    kind = "push"
    STATES = ("W",)
    OUTPUTS = ("power",)
    PORTS = (
        Port("evaluate", "reads", "object.state", 6),
        Port("evaluate", "adds", "object.wrench", 3),
    )
    BOOKS = (
        Book(name="W_push", domain="physical", kind="work", source="W", rate="power",
             label="push on the object", element="push", port=True),
    )  # fmt: skip

    def __init__(self, force):
        self.force = np.asarray(force, dtype=float)

    def evaluate(self, view):
        twist = view.signal("object.state")[3:]
        view.signal("object.wrench")[:2] += self.force
        power = float(self.force @ twist[:2])
        view.outputs[0] = power
        if view.rates is not None:
            view.rates[0] = power


PUSH = (0.6, -0.4)  # N: small beside the 40 N grip, so that the grasp holds


@pytest.fixture(scope="module")
def pushed():
    return simulate(load_scenario("paper"), parts=[Push(PUSH)])


# --------------------------------------------------------------------------- the composer


def test_each_stage_runs_its_blocks_in_the_order_their_signals_flow():
    system = DockingSystem(load_scenario("paper"))
    names = {
        stage: [(type(b).__name__, b.arm) for b in blocks]
        for stage, blocks in system.kernel.stages.items()
    }
    assert names["publish"] == [("RobotBlock", -1), ("PaperPath", -1), ("ObjectBlock", -1)]
    evaluate = names["evaluate"]
    for k in (0, 1):  # contact -> sensor -> force limit -> the closed loop, per arm
        order = [
            evaluate.index((kind, k)) for kind in ("ContactBlock", "SensorBlock", "LimitBlock")
        ]
        assert order == sorted(order)
        assert order[-1] < evaluate.index(("ControllerBlock", -1))
        assert evaluate.index(("ContactBlock", k)) < evaluate.index(("ObjectBlock", -1))
    account = names["account"]
    # the tips' accelerations before the contacts' force rates, the sensors' and the laws'
    # rates before the controllers' books
    assert account[0] == ("RobotBlock", -1) and account[-1] == ("ControllerBlock", -1)


class _Fake:
    def __init__(self, *ports):
        self.PORTS = ports


def test_compose_orders_setters_then_adders_then_readers_whatever_the_list_order():
    reader = _Fake(("evaluate", "reads", "s", 1, False))
    adder = _Fake(("evaluate", "adds", "s", 1, False))
    setter = _Fake(("evaluate", "sets", "s", 1, False))
    layout, at, order = compose([reader, adder, setter], [None] * 3, 2, ["r", "a", "s"])
    assert order["evaluate"] == [2, 1, 0] and order["publish"] == order["account"] == []
    assert layout.size == 1 and [list(a) for a in at] == [[0], [0], [0]]


def test_compose_gives_a_part_of_one_arm_its_own_slot_and_a_part_of_none_all():
    per_arm = _Fake(("publish", "sets", "v", 2, True))
    whole = _Fake(("evaluate", "reads", "v", 2, True))
    layout, at, _ = compose([per_arm, per_arm, whole], [0, 1, None], 2, ["a", "b", "c"])
    assert layout.span("v") == slice(0, 4) and [list(a) for a in at] == [[0], [2], [0]]


def test_compose_refuses_a_signal_read_before_it_is_written():
    early = _Fake(("publish", "reads", "s", 1, False))
    late = _Fake(("evaluate", "sets", "s", 1, False))
    with pytest.raises(InputError, match="reads signal 's' in stage 'publish', before any part"):
        compose([early, late], [None, None], 2, ["early", "late"])


def test_compose_refuses_two_widths_and_a_loop():
    a = _Fake(("evaluate", "sets", "s", 1, False))
    b = _Fake(("evaluate", "sets", "s", 2, False))
    with pytest.raises(InputError, match="declares signal 's' with width 2"):
        compose([a, b], [None, None], 2, ["a", "b"])
    one = _Fake(("evaluate", "sets", "p", 1, False), ("evaluate", "reads", "q", 1, False))
    two = _Fake(("evaluate", "sets", "q", 1, False), ("evaluate", "reads", "p", 1, False))
    with pytest.raises(InputError, match="one, two wait for each other in stage 'evaluate'"):
        compose([one, two], [None, None], 2, ["one", "two"])


# --------------------------------------------------------------------------- a part in Python


def test_a_python_part_adds_its_force_to_the_object_by_newtons_law():
    """Same state, with and without the push: only the object's acceleration changes, by
    F / m (the contact forces are functions of the state, so they are the same)."""
    scenario = load_scenario("paper")
    plain, pushed = DockingSystem(scenario), DockingSystem(scenario, parts=[Push(PUSH)])
    rng = np.random.default_rng(7)
    x = plain.initial_state()
    x[: 2 * plain.robot.nv] += 1e-3 * rng.standard_normal(2 * plain.robot.nv)
    xp = np.concatenate([x, [0.0], np.zeros(3)])  # the push's work, then the impulse
    mode = plain.initial_mode(x)
    a, b = plain.rhs(0.3, x, mode), pushed.rhs(0.3, xp, mode)
    obj = plain.part("object").states
    m = scenario.object.mass
    expected = a.copy()
    expected[obj.start + 3 : obj.start + 5] += np.array(PUSH) / m
    # one rounding of the sum of the contact forces and F (about 1e-16 of 40 N) over m
    np.testing.assert_allclose(b[: plain.size], expected, rtol=0, atol=1e-14)
    twist = x[obj.start + 3 : obj.start + 5]
    assert b[plain.size] == pytest.approx(float(np.dot(PUSH, twist)), rel=1e-15)
    # the impulse's rate: the force, and its moment about the world origin c x F
    c = x[obj.start : obj.start + 2]
    moment = c[0] * PUSH[1] - c[1] * PUSH[0]
    np.testing.assert_allclose(b[-3:], [*PUSH, moment], rtol=1e-15, atol=0)
    assert pushed.parts[-1].kind == "impulse"


def test_a_python_part_is_assembled_with_its_book(pushed):
    assert [p.kind for p in pushed_parts()][-2:] == ["push", "impulse"]
    assert ("", Push.BOOKS[0]) in pushed.books
    columns = energy_columns(pushed.tips, pushed.books)
    assert "W_push" in columns and columns.index("W_push") < columns.index("residual_physical")
    assert "P_push" in pushed.power and pushed.series["push.power"].shape == pushed.t.shape


def pushed_parts():
    return DockingSystem(load_scenario("paper"), parts=[Push(PUSH)]).parts


def test_the_push_changes_total_momentum_by_its_impulse(pushed):
    """Impulse-momentum theorem: the push is the only external force, so the total linear
    momentum grows by F t."""
    assert pushed.status == "ok"
    gained = pushed.momentum[:, :2] - pushed.momentum[0, :2]
    impulse = np.outer(pushed.t, PUSH)
    # the integration's momentum error: the paper run's drift bar, 1e-8 of the largest
    # momentum the object carries
    scale = np.linalg.norm(pushed.momentum_object[:, :2], axis=1).max()
    assert np.abs(gained - impulse).max() <= 1e-8 * scale


def test_the_push_does_the_work_of_a_constant_force(pushed):
    """A constant force's work is F . (c(t) - c(0)), c the object's centre."""
    displacement = pushed.obj[:, :2] - pushed.obj[0, :2]
    expected = displacement @ np.array(PUSH)
    # W is integrated by the solver with the state: its error is of the order of the
    # tolerances on the object's position, rtol 1e-8 of the path's 0.05 m scale times F
    np.testing.assert_allclose(pushed.energy["W_push"], expected, rtol=0, atol=1e-8 * 0.05)
    assert abs(expected[-1]) > 1e-3  # the push did work: the check above means something


def test_the_books_close_with_the_push(pushed):
    assert pushed.energy_residual()["physical"] <= 1e-8
    assert pushed.energy_residual()["controller"] <= 1e-8


def test_the_push_appears_in_the_energy_and_power_figures(pushed):
    from ffdock import plots

    for draw in (plots._power,):
        fig = draw(pushed)
        labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
        assert "push on the object" in labels


def test_the_push_is_written_to_energy_csv_and_read_back(pushed, tmp_path):
    from ffdock.result import Result

    pushed.save(tmp_path)
    header = (tmp_path / "energy.csv").read_text().splitlines()[0].split(",")
    assert "W_push" in header
    column = np.loadtxt(tmp_path / "energy.csv", delimiter=",", skiprows=1)[
        :, header.index("W_push")
    ]
    np.testing.assert_array_equal(column, pushed.energy["W_push"])  # repr(float) reads back exactly
    assert Result.load(tmp_path) == pushed


# --------------------------------------------------------------------------- parts by name

# The plugin's thruster, from its source (it is installed beside ffdock in use)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "plugin"))
from ffdock_example_plugin.thruster import Thruster  # noqa: E402

# Two thrusters, of different forces and bands, both firing during the docking half circle
# (the object's speed peaks at about 0.13 m/s near t = 2.45 s)
THRUST_A = {"F": (0.0, 2.0), "v_on": 0.10, "v_off": 0.07}
THRUST_B = {"F": (1.5, -0.5), "v_on": 0.12, "v_off": 0.11}


def _thrusters():
    a, b = Thruster(**THRUST_A), Thruster(**THRUST_B)
    a.name, b.name = "thruster_a", "thruster_b"
    return [a, b]


@pytest.fixture(scope="module")
def thrust():
    return simulate(load_scenario("paper"), parts=_thrusters())


def _intervals(result, name):
    """The thruster's firing intervals, from its switch's events."""
    on = [e.t for e in result.events if e.kind == f"{name}_on"]
    off = [e.t for e in result.events if e.kind == f"{name}_off"]
    off += [result.t[-1]] * (len(on) - len(off))
    return list(zip(on, off, strict=True))


def test_thrusters_fire_in_their_bands_and_change_momentum_by_their_impulse(thrust):
    """Impulse-momentum theorem: the total linear momentum changes by sum F T_on, each
    thruster's force times the time it fired (its events), and the balance with the
    integrated impulse drifts no more than a run without external forces."""
    assert thrust.status == "ok"
    expected = np.zeros(2)
    for name, params in (("thruster_a", THRUST_A), ("thruster_b", THRUST_B)):
        spans = _intervals(thrust, name)
        assert spans, f"{name} never fired"
        expected += np.array(params["F"]) * sum(t1 - t0 for t0, t1 in spans)
    gained = thrust.momentum[-1, :2] - thrust.momentum[0, :2]
    scale = np.linalg.norm(thrust.momentum_object[:, :2], axis=1).max()
    # the events are located to the solver's tolerance: the paper's drift bar, 1e-8 of the
    # largest momentum the object carries
    assert np.abs(gained - expected).max() <= 1e-8 * scale
    assert np.linalg.norm(expected) > 1e-2 * scale  # the impulse is no rounding
    drift = thrust.momentum_drift()
    assert drift["linear_rel"] <= 1e-8 and drift["angular_rel"] <= 1e-8
    # The impulse the run integrated is the one the events give (F T_on), and the momentum
    # figure draws the balance, p(t) - p(0) - J(t), not the change the thrusters made.
    assert np.abs(thrust.impulse()[-1, :2] - expected).max() <= 1e-8 * scale
    (p_x, _), balance = thrust.plot("momentum_drift").axes[0].get_lines(), thrust.momentum
    balance = balance[:, 0] - balance[0, 0] - thrust.impulse()[:, 0]
    scale = np.abs(balance).max() / np.abs(p_x.get_ydata()).max()  # the axis' power of ten
    scale = 10.0 ** round(np.log10(scale))
    np.testing.assert_allclose(p_x.get_ydata() * scale, balance, rtol=1e-12, atol=0)


def test_each_thruster_keeps_its_own_book_and_the_books_close(thrust):
    """Two parts of one kind: two books named after them, two columns of energy.csv; the
    work of a constant force is F . (r(t) - r(t_on)) of the base's origin while it fires."""
    assert {"W_thruster_a", "W_thruster_b"} <= set(thrust.energy)
    header = energy_columns(thrust.tips, thrust.books)  # energy.csv's columns
    assert header.count("W_thruster_a") == header.count("W_thruster_b") == 1
    for name, params in (("thruster_a", THRUST_A), ("thruster_b", THRUST_B)):
        t0, t1 = _intervals(thrust, name)[0]
        inside = np.flatnonzero((thrust.t > t0) & (thrust.t < t1))
        i, j = inside[0], inside[-1]
        work = thrust.energy[f"W_{name}"]
        expected = np.dot(params["F"], thrust.base[j, :2] - thrust.base[i, :2])
        # integrated with the state: the tolerance on the base's position (atol 1e-10 m
        # per step, rtol 1e-8 of the path's 0.05 m) times F
        assert work[j] - work[i] == pytest.approx(expected, rel=0, abs=1e-8 * 0.05 * 2.0)
    assert thrust.energy_residual()["physical"] <= 1e-8


def test_two_parts_of_one_name_are_refused_in_one_line():
    a, b = Thruster(**THRUST_A), Thruster(**THRUST_B)
    with pytest.raises(InputError) as info:
        DockingSystem(load_scenario("paper"), parts=[a, b])
    message = str(info.value)
    assert "parts[1].name" in message and "parts[0]" in message and "\n" not in message


def test_a_parts_table_names_a_part_by_its_kind(monkeypatch, tmp_path):
    from ffdock import composition
    from ffdock.scenario import scenario_to_toml

    monkeypatch.setitem(composition.PART_KINDS.shipped, "thruster", Thruster)
    path = tmp_path / "t.toml"
    path.write_text('[[parts]]\nkind = "thruster"\nname = "t1"\nF = [0.0, 1.0]\n')
    scenario = load_scenario(path)
    (spec,) = scenario.parts
    assert spec.table() == {"kind": "thruster", "name": "t1", "F": [0.0, 1.0]}
    system = DockingSystem(scenario)
    assert [p.name for p in system.parts][-2:] == ["t1", "impulse"]
    assert system.parts[-2].books[0].name == "W_t1"
    path.write_text(scenario_to_toml(scenario))  # ffdock show's TOML reads back equal
    assert load_scenario(path) == scenario
    path.write_text('[[parts]]\nkind = "thruster"\nv_on = 0.05\nv_off = 0.06\n')
    with pytest.raises(InputError, match=r"parts\[0\]\.v_off: got v_off = 0.06"):
        load_scenario(path)


class TwinObject(PythonPart):
    """The object as a rigid body, typed here: m a = sum of -F_k, I phi_ddot = sum of
    (r_k - c) x (-F_k), the contacts' forces on the tips acting back at them."""

    kind = "twin_object"
    replaces = "object"
    STATES = ("x", "y", "phi", "x_dot", "y_dot", "phi_dot")
    PORTS = (
        Port("publish", "sets", "object.state", 6),
        Port("evaluate", "reads", "contact.force", 2, True),
        Port("evaluate", "reads", "tip.pos", 2, True),
        Port("evaluate", "sums", "object.wrench", 3),
        Port("evaluate", "sets", "object.acc", 3),
    )

    def __init__(self, mass, inertia):
        self.mass, self.inertia = mass, inertia

    def publish(self, view):
        view.signal("object.state")[:] = view.state

    def evaluate(self, view):
        if view.rates is None:
            return
        x = view.state
        forces = -view.signal("contact.force").reshape(-1, 2)
        arms = view.signal("tip.pos").reshape(-1, 2) - x[:2]
        push = view.signal("object.wrench")
        torque = np.sum(arms[:, 0] * forces[:, 1] - arms[:, 1] * forces[:, 0]) + push[2]
        acc = [*(forces.sum(axis=0) + push[:2]) / self.mass, torque / self.inertia]
        view.rates[:3], view.rates[3:] = x[3:], acc
        view.signal("object.acc")[:] = acc


def _perturbed(system, seed=7):
    rng = np.random.default_rng(seed)
    x = system.initial_state()
    x[: 2 * system.robot.nv] += 1e-3 * rng.standard_normal(2 * system.robot.nv)
    return x, system.initial_mode(x)


def test_a_part_replaces_the_object_and_gives_its_numbers():
    scenario = load_scenario("paper")
    plain = DockingSystem(scenario)
    twin = DockingSystem(
        scenario, parts=[TwinObject(scenario.object.mass, scenario.object.inertia)]
    )
    assert [p.name for p in twin.parts] == [p.name for p in plain.parts]
    assert isinstance(twin.part("object").params, TwinObject)
    x, mode = _perturbed(plain)
    x[plain.part("object").states.start + 3 :] = (0.01, -0.02, 0.1)  # the object moving
    # the same sums in another order: a few roundings of 40 N over 10 kg
    np.testing.assert_allclose(twin.rhs(0.3, x, mode), plain.rhs(0.3, x, mode), rtol=0, atol=1e-13)


_REORDERED = {
    "ContactBlock": "PORTS", "SensorBlock": "PORTS", "LimitBlock": "PORTS",
    "ObjectBlock": "PORTS", "ControllerBlock": "SHARED_PORTS",
}  # fmt: skip


def test_reordering_a_blocks_ports_changes_no_number(monkeypatch):
    """Ports are found by the signals' names: every shipped block's PORTS reversed (so the
    signals are laid out in another order) gives the same rates, guards and outputs."""
    import ffdock.system as system_module

    scenario = load_scenario("paper")
    plain = DockingSystem(scenario)
    built = {type(b).__name__: b for b in plain.blocks}  # a block's ports may depend on its d
    for name, attribute in _REORDERED.items():
        base = getattr(system_module._system, name)
        reversed_ports = tuple(reversed(getattr(built[name], attribute)))
        monkeypatch.setattr(
            system_module._system, name, type(name, (base,), {attribute: reversed_ports})
        )
    shuffled = DockingSystem(scenario)
    assert shuffled.signals.start != plain.signals.start  # the layout did change
    x, mode = _perturbed(plain)
    np.testing.assert_array_equal(shuffled.rhs(0.3, x, mode), plain.rhs(0.3, x, mode))
    np.testing.assert_array_equal(shuffled.kernel.guards, plain.kernel.guards)
    np.testing.assert_array_equal(shuffled.kernel.outputs, plain.kernel.outputs)


class LinkPush(PythonPart):
    """A constant world-frame wrench on one body of the robot."""

    kind = "link_push"
    PORTS = (Port("evaluate", "adds", "robot.wrench.right_forearm", 3),)
    WRENCH = np.array([0.7, -1.1, 0.3])  # N, N, N m

    def evaluate(self, view):
        view.signal("robot.wrench.right_forearm")[:] += self.WRENCH


def test_the_robot_publishes_its_state_and_takes_a_wrench_as_pinocchios_jacobian_maps_it():
    """The base's twist (world frame) is Pinocchio's velocity of the base frame,
    LOCAL_WORLD_ALIGNED; the joint rates are the state's; a wrench on a link enters the
    robot's generalised forces as J^T w, J that link frame's Jacobian from Pinocchio."""
    import pinocchio as pin

    from ffdock import dynamics as dy

    system = DockingSystem(load_scenario("paper"), parts=[LinkPush()])
    x, mode = _perturbed(system)
    nv, model = system.robot.nv, system.robot.model
    x[nv : 2 * nv] += np.linspace(0.05, -0.05, nv)
    system.rhs(0.3, x, mode)
    signals, layout = system.kernel.signals, system.signals
    q, v = dy.configuration(system.robot, x[:nv]), x[nv : 2 * nv]
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    twist = pin.getFrameVelocity(model, data, model.getFrameId("base"), lwa)
    np.testing.assert_allclose(
        signals[layout.span("robot.base_twist")],
        [*twist.linear[:2], twist.angular[2]],
        rtol=0,
        atol=1e-15,
    )
    np.testing.assert_array_equal(signals[layout.span("robot.base")], x[:3])
    np.testing.assert_array_equal(signals[layout.span("robot.q")], x[3:nv])
    np.testing.assert_array_equal(signals[layout.span("robot.v")], x[nv + 3 : 2 * nv])
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("right_forearm"), lwa)
    w = LinkPush.WRENCH
    expected = J.T @ np.array([w[0], w[1], 0.0, 0.0, 0.0, w[2]])
    np.testing.assert_allclose(signals[layout.span("robot.torque")], expected, rtol=0, atol=1e-14)


def test_the_docs_signal_table_lists_every_signal():
    """docs/parts.rst's table against the signals a system lays out: the shipped parts', a
    robot with a wheel, the wrenches on two bodies and the object."""
    import re

    text = (Path(__file__).resolve().parents[1] / "docs" / "parts.rst").read_text()
    table = text.split("The signals\n-----------", 1)[1].split("\n\n", 3)[2]
    rows = [line.split("  ")[0] for line in table.splitlines() if line.startswith("``")]
    listed = {name for row in rows for name in re.findall(r"``([^`]+)``", row)}
    system = DockingSystem(
        load_scenario("reaction_wheel"), parts=[Push(PUSH), LinkPush(), *_thrusters()]
    )
    laid_out = set(system.signals.start)
    frames = {n for n in laid_out if n.startswith("robot.wrench.")}
    assert frames == {"robot.wrench.base", "robot.wrench.right_forearm"}
    assert laid_out - frames == listed - {"robot.wrench.<frame>"}


def test_ffdock_show_lists_the_plugins_thruster_and_its_parameters(monkeypatch, capsys):
    """``ffdock show examples/plugin/thruster.toml`` lists the part among the run's parts and
    its parameters with their docs and units (``ffdock dock`` on it is the run of the
    fixture ``thrust`` with one thruster)."""
    from ffdock import cli, composition

    monkeypatch.setitem(composition.PART_KINDS.shipped, "thruster", Thruster)  # as its entry point
    toml = Path(__file__).resolve().parents[1] / "examples" / "plugin" / "thruster.toml"
    assert cli.main(["show", str(toml)]) == 0
    shown = capsys.readouterr().out
    assert "#   thruster       thruster (ffdock_example_plugin.thruster.Thruster)" in shown
    assert "v_on = 0.1  # The object's speed above which it fires, m/s" in shown
    assert "#   impulse        impulse: 3 states; 3 outputs" in shown
