"""ffdock.paths: the docking path laws by name, the waypoints spline built linear in its
anchor, the rigid carry of the tips and their turning normals, and the shipped
``waypoints`` scenario's reach.

The spline is checked against scipy's quintic interpolating spline at rest at both ends,
through the anchor and the poses, built directly; the carry against finite differences of itself. Every random draw
is seeded.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import BSpline, PPoly, make_interp_spline

import ffdock
from ffdock import dynamics as dy
from ffdock._ext import load
from ffdock.capture import InterceptParams
from ffdock.dynamics import data_path
from ffdock.path_laws import PATH_LAWS
from ffdock.paths import (
    PaperPathParams,
    SplineTables,
    WaypointsParams,
    check_times,
    spline_tables,
)
from ffdock.scenario import BUILTIN, Scenario, Trajectory, load_scenario
from ffdock.system import DockingSystem

#: Round-off budget of the decomposition, relative to each derivative's size on the path.
#: Both constructions solve the same banded collocation system of the quintic B-spline
#: (condition number below 1e3 for knots 0.2 to 1 s apart), the decomposition for two
#: right-hand sides, then convert to polynomial pieces and sum six terms; it adds one
#: product and one sum per value. Each costs a few units of 1.1e-16 times the condition
#: number of the terms' size: measured, at most 2.3e-14; 1e-12 leaves a factor 40 over it.
ROUND_OFF = 1e-12
#: The splines' rest conditions: zero rate and acceleration at both ends.
REST = [(1, 0.0), (2, 0.0)]


def random_waypoints(rng: np.random.Generator, m: int, t0: float) -> WaypointsParams:
    """``m`` poses within a metre and 90 degrees, their knots 0.2 to 1 s apart after ``t0``."""
    times = t0 + np.cumsum(rng.uniform(0.2, 1.0, m))
    poses = np.column_stack([rng.uniform(-1, 1, (m, 2)), rng.uniform(-90, 90, m)])
    return WaypointsParams(poses=[list(p) for p in poses], times=list(times))


def random_anchor(rng: np.random.Generator) -> np.ndarray:
    return np.array([*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)])


def direct_spline(params: WaypointsParams, t0: float, anchor: np.ndarray) -> BSpline:
    """The quintic through ``[anchor, *poses]`` over ``[t0, *times]``, at rest at both ends,
    built at once."""
    poses = np.array(params.poses)
    poses[:, 2] = np.radians(poses[:, 2])
    rest = [(1, np.zeros(3)), (2, np.zeros(3))]
    return make_interp_spline(
        [t0, *params.times], np.vstack([anchor, poses]), k=5, bc_type=(rest, rest)
    )


# --------------------------------------------------------------------------- the laws


def test_the_path_laws_by_name_are_the_papers_the_waypoints_and_the_intercept():
    assert PATH_LAWS == {
        "paper": PaperPathParams,
        "waypoints": WaypointsParams,
        "intercept": InterceptParams,
    }
    # its speeds and times are [trajectory]'s; its own, the half circle's plane (x-y default)
    assert [f.name for f in dataclasses.fields(PaperPathParams)] == ["u", "v"]
    assert type(Scenario().path) is PaperPathParams  # the default: every old file keeps working
    assert load_scenario("paper").path == PaperPathParams()


def test_waypoints_params_take_lists_from_toml_as_tuples_of_floats():
    p = WaypointsParams(poses=[[0, 1, 30], [1.5, -2, -45]], times=[3, 4.5])
    assert p.poses == ((0.0, 1.0, 30.0), (1.5, -2.0, -45.0))
    assert p.times == (3.0, 4.5)
    assert all(isinstance(x, float) for pose in p.poses for x in pose)
    assert hash(p) == hash(WaypointsParams(poses=p.poses, times=p.times))  # frozen, hashable


BAD_WAYPOINTS = [
    # (poses, times, field named, words of what is accepted)
    ([], [], "path.poses", "at least one pose"),
    ("x", [1.0], "path.poses", "expected a list of poses"),
    ([[0, 0]], [3.0], "path.poses[0]", "three finite numbers"),
    ([[0, 0, 0, 0]], [3.0], "path.poses[0]", "three finite numbers"),
    ([[0, 0, 0], [0, math.nan, 0]], [3.0, 4.0], "path.poses[1][1]", "a finite number"),
    ([[math.inf, 0, 0]], [3.0], "path.poses[0][0]", "a finite number"),
    ([[0, 0, 361]], [3.0], "path.poses[0][2]", "in [-360, 360]"),
    ([[0, 0, "30"]], [3.0], "path.poses[0][2]", "in [-360, 360]"),
    ([[0, 0, 0]], [3.0, 4.0], "path.times", "one time per pose"),
    ([[0, 0, 0]], 3.0, "path.times", "expected a list of times"),
    ([[0, 0, 0]], [0.0], "path.times[0]", "> 0"),
    ([[0, 0, 0], [1, 0, 0]], [3.0, 3.0], "path.times[1]", "strictly increasing"),
    ([[0, 0, 0], [1, 0, 0]], [3.0, 2.5], "path.times[1]", "strictly increasing"),
]


@pytest.mark.parametrize(("poses", "times", "field", "accepted"), BAD_WAYPOINTS)
def test_waypoints_params_name_the_bad_field_and_what_is_accepted(poses, times, field, accepted):
    with pytest.raises(ffdock.InputError) as info:
        WaypointsParams(poses=poses, times=times)
    assert info.value.where == field, str(info.value)
    assert accepted in info.value.accepted, str(info.value)
    assert "\n" not in str(info.value)


def test_waypoints_times_must_lie_in_the_docking_phase():
    trajectory = Trajectory(t0=2.0, t_end=4.0)
    check_times(WaypointsParams(poses=[[0, 0, 0], [0, 0, 1]], times=[2.5, 4.0]), trajectory)
    check_times(PaperPathParams(), trajectory)  # no times, nothing to check
    for times in ([2.0, 3.0], [1.0, 3.0], [2.5, 4.5]):
        path = WaypointsParams(poses=[[0, 0, 0], [0, 0, 1]], times=times)
        with pytest.raises(ffdock.InputError) as info:
            check_times(path, trajectory)
        assert info.value.where == "path.times"
        assert "t0 = 2 s" in info.value.accepted and "t_end = 4 s" in info.value.accepted
        # A scenario checks them when it is built.
        with pytest.raises(ffdock.InputError, match=r"^path\.times: "):
            Scenario(trajectory=trajectory, path=path)


# --------------------------------------------------------------------------- the spline


@pytest.mark.parametrize("m", [1, 2, 5])
def test_waypoints_spline_is_shape_plus_anchor_times_basis(m):
    """The decomposition equals the spline through the anchor and the poses, in value,
    rate and acceleration, for any anchor."""
    rng = np.random.default_rng(20270101 + m)
    t0 = rng.uniform(0.5, 3.0)
    params = random_waypoints(rng, m, t0)
    tables = spline_tables(params, t0)
    t = np.linspace(t0, params.times[-1], 997)
    for _ in range(5):
        anchor = random_anchor(rng)
        direct = direct_spline(params, t0, anchor)
        got = tables.pose(t, anchor)
        for nu, value in enumerate(got):
            want = direct(t, nu=nu)
            scale = np.abs(want).max()
            np.testing.assert_allclose(value, want, rtol=0, atol=ROUND_OFF * scale, err_msg=nu)


def test_waypoints_tables_are_scipys_piecewise_polynomials_over_the_knots():
    rng = np.random.default_rng(20270110)
    params = random_waypoints(rng, 3, 2.0)
    tables = spline_tables(params, 2.0)
    np.testing.assert_array_equal(tables.breaks, [2.0, *params.times])
    t = np.linspace(2.0, params.times[-1], 501)
    # With a zero anchor the pose is the shape spline: the table's polynomials are it.
    direct = direct_spline(params, 2.0, np.zeros(3))
    for j in range(3):
        got = PPoly(tables.shape[..., j], tables.breaks)(t)
        want = direct(t)[:, j]
        np.testing.assert_allclose(got, want, rtol=0, atol=ROUND_OFF * np.abs(want).max())
    # A unit anchor coordinate adds the basis spline (through [1, 0, ..., 0]).
    unit = make_interp_spline(tables.breaks, [1.0, 0.0, 0.0, 0.0], k=5, bc_type=(REST, REST))
    np.testing.assert_allclose(
        PPoly(tables.basis, tables.breaks)(t), unit(t), rtol=0, atol=ROUND_OFF
    )
    for name in ("breaks", "shape", "basis"):
        arr = getattr(tables, name)
        assert arr.dtype == np.float64 and arr.flags.c_contiguous and not arr.flags.writeable
    with pytest.raises(ValueError):
        tables.shape[0, 0, 0] = 1.0  # read-only: the compiled part reads them as they are


def test_waypoints_spline_goes_through_the_anchor_and_the_poses_at_rest_at_both_ends():
    rng = np.random.default_rng(20270102)
    t0 = 2.0
    params = random_waypoints(rng, 3, t0)
    tables = spline_tables(params, t0)
    anchor = random_anchor(rng)
    pose, rate, acc = tables.pose(np.array([t0, *params.times]), anchor)
    expected = np.array(params.poses)
    expected[:, 2] = np.radians(expected[:, 2])
    # interpolation conditions met to round-off of the poses' size (1 m, 1.6 rad)
    np.testing.assert_allclose(pose, np.vstack([anchor, expected]), rtol=0, atol=1e-13)
    # At rest when docking starts and at the last pose, with no acceleration (not at the
    # middle ones); round-off of the rates' size (about 1 m/s and 10 m/s^2 over knots 0.2 s
    # apart: measured 1.6e-14 and 3.5e-14).
    np.testing.assert_allclose(rate[[0, -1]], 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(acc[[0, -1]], 0.0, rtol=0, atol=1e-12)
    assert np.abs(rate[1:-1]).max() > 1e-3


def test_waypoints_spline_holds_the_last_pose_after_the_last_time_and_the_anchor_before_t0():
    rng = np.random.default_rng(20270103)
    params = random_waypoints(rng, 2, 2.0)
    tables = spline_tables(params, 2.0)
    anchor = random_anchor(rng)
    last = np.array(params.poses[-1])
    last[2] = math.radians(last[2])
    after = np.linspace(tables.t_last, tables.t_last + 5.0, 11)[1:]
    pose, rate, acc = tables.pose(after, anchor)
    np.testing.assert_allclose(pose, np.broadcast_to(last, pose.shape), rtol=0, atol=1e-14)
    assert not rate.any() and not acc.any()
    pose, rate, acc = tables.pose(np.array([0.0, 1.9]), anchor)
    np.testing.assert_allclose(pose, [anchor, anchor], rtol=0, atol=1e-14)
    assert not rate.any() and not acc.any()
    # A scalar time gives one pose.
    assert tables.pose(3.0, anchor)[0].shape == (3,)


def test_spline_tables_refuse_a_t0_after_the_first_time_and_malformed_tables():
    params = WaypointsParams(poses=[[0, 0, 0]], times=[3.0])
    with pytest.raises(ffdock.InputError, match=r"^t0: got 3\.0 >= the first time 3\.0"):
        spline_tables(params, 3.0)
    with pytest.raises(ffdock.InputError, match="expected WaypointsParams"):
        spline_tables(PaperPathParams(), 2.0)
    good = spline_tables(params, 2.0)
    with pytest.raises(ffdock.InputError, match=r"^SplineTables\.shape: got shape"):
        SplineTables(breaks=good.breaks, shape=good.shape[:, :, :2], basis=good.basis)
    with pytest.raises(ffdock.InputError, match=r"^SplineTables\.breaks: .*increasing knots"):
        SplineTables(breaks=good.breaks[::-1], shape=good.shape, basis=good.basis)


# --------------------------------------------------------------------------- the rigid carry


def rotation(phi: np.ndarray) -> np.ndarray:
    """``R(phi)``, shape ``phi.shape + (2, 2)``."""
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def turn(v: np.ndarray) -> np.ndarray:
    """``J v``: each 2-vector of ``v`` (last axis) turned by 90 degrees."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def object_levers(anchor, points) -> np.ndarray:
    """Points in the object's frame at the anchor pose: ``r_k = R(-phi_a) (p_k - c_a)``."""
    return (np.asarray(points) - anchor[:2]) @ rotation(anchor[2])  # rows times R = R^T


def carried_tips(tables, anchor, levers, t):
    """The rigid carry typed from its definition, on scipy's PPoly of the tables (the
    reference the compiled path is checked against): ``p = c + R(phi) r``, ``p_dot = c_dot
    + phi_dot J R r``, ``p_ddot = c_ddot + phi_ddot J R r - phi_dot^2 R r``."""
    pose, rate, acc = tables.pose(t, anchor)
    Rr = np.einsum("...ij,kj->...ki", rotation(pose[..., 2]), levers)
    JRr = turn(Rr)
    w, w_dot = rate[..., None, 2:3], acc[..., None, 2:3]
    position = pose[..., None, :2] + Rr
    velocity = rate[..., None, :2] + w * JRr
    acceleration = acc[..., None, :2] + w_dot * JRr - w**2 * Rr
    return position, velocity, acceleration


def turned_normals(tables, anchor, normals, t):
    """``n(t) = R(phi(t) - phi_a) n(t0)`` and ``n_dot = phi_dot J n``, typed."""
    pose, rate, _ = tables.pose(t, anchor)
    n = np.einsum("...ij,kj->...ki", rotation(pose[..., 2] - anchor[2]), normals)
    return n, rate[..., None, 2:3] * turn(n)


def carry_case(seed: int):
    """A random spline and anchor, three tips' references at t0 about the anchor, each
    squeezing towards the object's centre, and the compiled path carrying them (A = 0: the
    references at t0 are the tips at t = 0)."""
    rng = np.random.default_rng(seed)
    params = random_waypoints(rng, 3, 2.0)
    tables = spline_tables(params, 2.0)
    anchor = random_anchor(rng)
    points = anchor[:2] + rng.uniform(-0.6, 0.6, (3, 2))  # three tips' references at t0
    normals = -(points - anchor[:2]) / np.linalg.norm(points - anchor[:2], axis=1, keepdims=True)
    path = load("_paths").WaypointPath(
        normals, points, A=0.0, t0=2.0, breaks=tables.breaks, shape=tables.shape,
        basis=tables.basis,
    )  # fmt: skip
    return tables, anchor, points, normals, path


def references(path, anchor, t):
    """The compiled path's published references at the times ``t``, (len(t), n_arms, 2) each."""
    out = [path.reference(ti, 1, anchor) for ti in t]
    return tuple(np.array([o[j] for o in out]) for j in range(4))


def test_the_carried_tips_start_where_they_are_and_keep_their_distances():
    tables, anchor, points, _, path = carry_case(20270104)
    levers = object_levers(anchor, points)
    t = np.linspace(1.0, tables.t_last + 1.0, 301)
    p = path.position(t, anchor)
    np.testing.assert_allclose(p[0], points, rtol=0, atol=1e-14)  # before t0: at rest
    pose, _, _ = tables.pose(t, anchor)
    # Rigid: each tip keeps its distance to the centre and to the other tips.
    np.testing.assert_allclose(
        np.linalg.norm(p - pose[:, None, :2], axis=-1),
        np.broadcast_to(np.linalg.norm(levers, axis=-1), p.shape[:2]),
        rtol=1e-13,
    )
    gap = np.linalg.norm(p[:, 0] - p[:, 1], axis=-1)
    np.testing.assert_allclose(gap, np.linalg.norm(points[0] - points[1]), rtol=1e-13)


def test_the_carried_velocity_and_acceleration_are_the_rates_of_the_position():
    """``c_dot + phi_dot J R r`` and ``c_ddot + phi_ddot J R r - phi_dot^2 R r`` against
    central differences of the compiled positions (truncation h^2 |p'''| / 6 ~ 1e-9 at
    h = 1e-5 s; round-off eps |p| / h ~ 1e-11)."""
    tables, anchor, _, _, path = carry_case(20270105)
    h = 1e-5
    t = np.linspace(tables.t0 + 0.01, tables.t_last - 0.01, 97)
    v, a, _, _ = references(path, anchor, t)
    v_minus, _, _, _ = references(path, anchor, t - h)
    v_plus, _, _, _ = references(path, anchor, t + h)
    p_minus, p_plus = path.position(t - h, anchor), path.position(t + h, anchor)
    np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * h), rtol=0, atol=1e-7)
    np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * h), rtol=0, atol=1e-6)


def test_the_grasp_normals_turn_with_the_reference_pose():
    tables, anchor, _, normals, path = carry_case(20270106)
    t = np.linspace(tables.t0, tables.t_last + 0.5, 211)
    _, _, n, n_dot = references(path, anchor, t)
    p = path.position(t, anchor)
    pose, rate, _ = tables.pose(t, anchor)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, rtol=1e-14)
    # Still pointing from each carried tip at the object's reference centre.
    towards = pose[:, None, :2] - p
    towards /= np.linalg.norm(towards, axis=-1, keepdims=True)
    np.testing.assert_allclose(n, towards, rtol=0, atol=1e-13)
    # n_dot = phi_dot J n: perpendicular to n, of size |phi_dot|.
    np.testing.assert_allclose(np.sum(n * n_dot, axis=-1), 0.0, atol=1e-15)
    np.testing.assert_allclose(
        np.linalg.norm(n_dot, axis=-1), np.abs(rate[:, None, 2]) * np.ones(n.shape[:2]), atol=1e-14
    )
    np.testing.assert_allclose(n[0], normals, atol=1e-14)  # at t0, the grasp's normals


# --------------------------------------------------------------------------- the scenario


def test_waypoints_scenario_loads_by_name_and_says_what_it_ignores():
    assert "waypoints" in BUILTIN
    assert data_path("scenarios", "waypoints.toml").is_file()
    sc = load_scenario("waypoints")
    assert load_scenario(data_path("scenarios", "waypoints.toml")) == sc
    assert type(sc.path) is WaypointsParams
    assert type(sc.force_limit).law == "paper" and type(sc.controller).law == "paper"
    assert sc.path.times[-1] < sc.trajectory.t_end  # it holds its last pose before the end
    (note,) = sc.notes()
    assert note.startswith("trajectory.R is ignored") and "t_end still apply" in note


def _reach_geometry(sc: Scenario):
    """The paper robot's tips at t = 0, the object's pose then (the tips' centroid, its
    x-axis along the first arm's outward normal), each arm's shoulder and its reach."""
    robot = dy.load_robot(sc.robot.urdf or None, tips=sc.robot.tips)
    ini = sc.initial
    q = dy.q_from_paper(
        robot,
        (ini.base_x, ini.base_y, math.radians(ini.base_phi_deg)),
        {k: math.radians(v) for k, v in ini.joints_deg.items()},
    )
    data = robot.data()
    tips = np.array([dy.tip_position(robot, data, q, tip) for tip in robot.tips])
    pin.framesForwardKinematics(robot.model, data, q)
    shoulders, reach, fold = [], [], []
    for frame, dofs in zip(robot.tip_frames, robot.arm_dofs, strict=True):
        joints = [robot.model.getJointId(robot.joint_names[i - robot.nb]) for i in dofs]
        points = [data.oMi[j].translation[:2] for j in joints] + [data.oMf[frame].translation[:2]]
        links = np.linalg.norm(np.diff(points, axis=0), axis=1)  # shoulder-elbow, elbow-tip
        shoulders.append(points[0])
        reach.append(links.sum())
        fold.append(abs(links[0] - links[1]))
    centre = tips.mean(axis=0)
    normal = (tips[0] - centre) / np.linalg.norm(tips[0] - centre)
    anchor = np.array([*centre, math.atan2(normal[1], normal[0])])
    squeeze = -(tips - centre) / np.linalg.norm(tips - centre, axis=1, keepdims=True)
    return tips, anchor, squeeze, np.array(shoulders), np.array(reach), np.array(fold)


def test_waypoints_scenario_keeps_every_tip_within_its_arms_reach_along_the_path():
    """The scenario file's reach figures: the references, carried rigidly, stay 0.25 to
    0.65 m from their shoulders (elbows bent, neither straight nor folded); the tips' points
    at t = 0 (the faces), carried the same way, inside the arms' reach."""
    sc = load_scenario("waypoints")
    tips, anchor, squeeze, shoulders, reach, fold = _reach_geometry(sc)
    np.testing.assert_allclose(reach, 0.70, rtol=1e-12)  # the URDF's links, 0.40 and 0.30 m
    tr = sc.trajectory
    references = tips + tr.A * squeeze * tr.t0  # the grasp phase's reference at t0
    tables = spline_tables(sc.path, tr.t0)
    t = np.linspace(tr.t0, tr.t_end, 2201)
    # The last pose is turned 30 degrees from the object's start.
    assert math.isclose(math.radians(sc.path.poses[-1][2]) - anchor[2], math.radians(30.0))
    for points, low, high in ((references, 0.25, 0.65), (tips, fold.max(), reach.min())):
        p, _, _ = carried_tips(tables, anchor, object_levers(anchor, points), t)
        distance = np.linalg.norm(p - shoulders, axis=-1)
        assert distance.min() >= low and distance.max() <= high, (distance.min(), distance.max())
    # Turning about the centre alone would take the right face out of reach: why the last
    # pose also brings the centre towards the base.
    turned = dataclasses.replace(sc.path, poses=[[*anchor[:2], p[2]] for p in sc.path.poses])
    p, _, _ = carried_tips(spline_tables(turned, tr.t0), anchor, object_levers(anchor, tips), t)
    assert np.linalg.norm(p - shoulders, axis=-1).max() > reach.min()


# --------------------------------------------------------------------------- the compiled path


def compiled_and_tables(seed):
    rng = np.random.default_rng(seed)
    system = DockingSystem(load_scenario("waypoints"))
    sc = system.scenario
    tables = spline_tables(sc.path, sc.trajectory.t0)
    anchor = system.obj0 + np.array([*rng.uniform(-0.02, 0.02, 2), rng.uniform(-0.1, 0.1)])
    grip = system.tip0 + sc.trajectory.A * sc.trajectory.t0 * system.squeeze
    return rng, system, tables, anchor, object_levers(anchor, grip)


def test_the_compiled_path_publishes_the_carry_of_scipys_spline():
    """WaypointPath (Horner's rule on the tables, in C) against the carry typed here on
    scipy's PPoly of the same tables, docking and after the last pose."""
    rng, system, tables, anchor, levers = compiled_and_tables(20271217)
    t = np.sort(rng.uniform(tables.t0, tables.t_last + 0.5, 200))
    p_want, v_want, a_want = carried_tips(tables, anchor, levers, t)
    # positions: round-off of the 0.5 m terms
    np.testing.assert_allclose(system.path.position(t, anchor), p_want, rtol=0, atol=1e-15)
    n_want, nd_want = turned_normals(tables, anchor, system.squeeze, t)
    for i, ti in enumerate(t):
        v, a, n, n_dot = system.path.reference(ti, 1, anchor)
        # the same polynomials summed in another order: round-off of the terms (the tips'
        # speeds 0.2 m/s, accelerations 1 m/s^2)
        np.testing.assert_allclose(v, v_want[i], rtol=0, atol=1e-14)
        np.testing.assert_allclose(a, a_want[i], rtol=0, atol=1e-13)
        np.testing.assert_allclose(n, n_want[i], rtol=0, atol=1e-15)
        np.testing.assert_allclose(n_dot, nd_want[i], rtol=0, atol=1e-15)
    # in the grasp phase, the paper's squeeze along fixed normals
    v, a, n, n_dot = system.path.reference(1.0, 0, anchor)
    np.testing.assert_allclose(v, system.scenario.trajectory.A * system.squeeze, rtol=0, atol=0)
    assert not a.any() and not n_dot.any()
    np.testing.assert_array_equal(n, system.squeeze)


def test_the_carried_references_are_the_rates_of_the_carried_positions():
    """Central differences of the positions: truncation h^2 p'''/6 with h = 1e-4 s and
    p''' below 10 m/s^3 is 2e-8; round-off eps 0.5 m / h is 1e-12."""
    rng, system, tables, anchor, levers = compiled_and_tables(20271218)
    h = 1e-4
    t = rng.uniform(tables.t0 + h, tables.t_last - h, 50)
    pos = [system.path.position(t + s * h, anchor) for s in (-1, 0, 1)]
    for i, ti in enumerate(t):
        v, a, _, _ = system.path.reference(ti, 1, anchor)
        np.testing.assert_allclose(v, (pos[2][i] - pos[0][i]) / (2 * h), rtol=0, atol=2e-8)
        second = (pos[2][i] - 2 * pos[1][i] + pos[0][i]) / h**2  # round-off eps 0.5 / h^2
        np.testing.assert_allclose(a, second, rtol=0, atol=1e-6)
    # the carried points stay at their distances from the object's reference centre
    pose, _, _ = tables.pose(t, anchor)
    dist = np.linalg.norm(pos[1] - pose[:, None, :2], axis=-1)
    want = np.broadcast_to(np.linalg.norm(levers, axis=1), dist.shape)
    np.testing.assert_allclose(dist, want, rtol=0, atol=1e-15)


@pytest.fixture(scope="module")
def waypoints_run():
    return ffdock.simulate(load_scenario("waypoints"))


def test_the_waypoints_scenario_docks_the_object_at_its_last_pose(waypoints_run):
    r = waypoints_run
    sc = r.scenario
    assert r.status == "ok"
    x, y, phi_deg = sc.path.poses[-1]
    assert math.hypot(r.obj[-1, 0] - x, r.obj[-1, 1] - y) <= 0.01
    assert abs(math.degrees(r.obj[-1, 2]) - phi_deg) <= 1.0
    dock = r.phase == "dock"
    assert 36.0 <= r.force[dock].min() and r.force[dock].max() <= 45.0
    assert r.momentum_drift()["linear_rel"] < 1e-8 and r.momentum_drift()["angular_rel"] < 1e-8
    assert max(r.energy_residual().values()) <= 1e-8
    # the tips' reference at the end is where the carry puts it: the last pose's points
    assert np.abs(r.tip_ref[-1] - r.tip_ref[np.searchsorted(r.t, sc.path.times[-1])]).max() < 1e-12


def test_path_end_error_is_the_distance_from_the_last_waypoint(waypoints_run):
    r = waypoints_run
    x, y, phi_deg = -0.14, 0.34, 30.0  # scenarios/waypoints.toml's last pose, typed
    assert r.scenario.path.poses[-1] == (x, y, phi_deg)
    err = r.summary()["path_end_error"]
    # round-off of the rigid carry through the tips' references (1e-12 m, 1e-9 deg)
    assert abs(err["position_m"] - math.hypot(r.obj[-1, 0] - x, r.obj[-1, 1] - y)) < 1e-12
    assert abs(err["angle_deg"] - (math.degrees(r.obj[-1, 2]) - phi_deg)) < 1e-9
    assert err["position_m"] <= 0.01 and abs(err["angle_deg"]) <= 1.0


def test_both_paths_hold_their_last_pose_after_t_end():
    """``trajectory.hold``: in phase 2 (hold) each law's references rest where its path
    ended. The paper's half circle (Eqs 16-19) ends at ``tip(t0) + (0, 2 R / omega)`` with
    its velocity ``(-R, 0)``, typed here; in the hold the velocity and acceleration are
    zero and the position stays there. The waypoints' carry is at rest after its last
    time: in the hold it publishes what it publishes in phase 1 there (zero rates, the last
    pose's normals)."""
    sc = load_scenario("paper", {"trajectory.hold": 0.5})
    tr = sc.trajectory
    assert tr.t_final == tr.t_end + 0.5 and tr.phase_ends == (tr.t0, tr.t_end, tr.t_final)
    assert load_scenario("paper").trajectory.phase_ends == (tr.t0, tr.t_end)  # no hold phase
    system = DockingSystem(sc)
    path = system.path
    v, a = path.velocity(tr.t_end, 1)
    np.testing.assert_allclose(v, [[-tr.R, 0.0]] * 2, rtol=0, atol=1e-16)  # cos(pi) R
    for t in (tr.t_end, tr.t_end + 0.2, tr.t_final):
        v, a = path.velocity(t, 2)
        assert not v.any() and not a.any()
    t = np.array([tr.t_end, tr.t_end + 0.2, tr.t_final])
    end = system.tip0 + tr.A * tr.t0 * system.squeeze + [0.0, 2 * tr.R / tr.omega]
    # sin(pi) and 1 - cos(pi) of the half circle: round-off of the 0.5 m terms
    np.testing.assert_allclose(
        path.position(t), np.broadcast_to(end, (3, 2, 2)), rtol=0, atol=2.3e-16
    )
    rng, system, tables, anchor, _ = compiled_and_tables(20271219)
    for ti in np.sort(rng.uniform(tables.t_last, tables.t_last + 1.0, 20)):
        held, docking = system.path.reference(ti, 2, anchor), system.path.reference(ti, 1, anchor)
        np.testing.assert_array_equal(np.array(held), np.array(docking))
        assert not held[0].any() and not held[1].any() and not held[3].any()
