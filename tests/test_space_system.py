"""ffdock.space_system: the docking system with arms in space, and ``ffdock dock dock_3d``.

The 3-D robot (``urdf/dual_arm_free_flyer_3d.urdf``, arms of a shoulder yaw, a shoulder pitch
and an elbow pitch) squeezes a 10 kg box on two opposite faces to F_lim, then docks it 5 cm
out of the base's plane while turning it 15 deg about an axis tilted 45 deg out of that plane
and perpendicular to the grip axis (``scenarios/dock_3d.toml``). One run, checked many ways:

- every arm in [36, 45] N while docking, no contact lost (the issue's band);
- the total momentum (robot and object, 3-vectors each) against its value at t = 0, relative
  to what the object carried, at most 1e-8, and the object's own momentum against its sum
  over the box typed here (m v, and R I_b R^T omega + c x m v about the origin);
- no dissipated book falls by more than the integrator's error on a rising state (1e-7 J,
  as tests/test_energy.py), no stored one is negative, the books close to 1e-8;
- the object within 1 cm and 1 deg of the last waypoint typed here;
- the grasp geometry at t = 0: the object at the tips' centroid, its x-axis (the grip axis)
  a principal axis of its inertia, each face through its tip with zero compression;
- the outputs in 3-D: the CSV's z and quaternion columns, the npz's tips (N, 2, 3), the
  figures and the replay written.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from ffdock.errors import InputError
from ffdock.plots import figures
from ffdock.scenario import load_scenario
from ffdock.simulate import simulate
from ffdock.system import DockingSystem

BAND = (36.0, 45.0)  # N: the band while docking
DRIFT = 1e-8  # the bound on the momentum drift, relative
FALL = 1e-7  # J: the integrator's error on a state that integrates a non-negative rate
BOOKS_CLOSE = 1e-8  # the issue's bound on the books' relative residual
END = (0.01, 1.0)  # m, deg: the bound on the object's distance from its last pose


@pytest.fixture(scope="module")
def run():
    result = simulate(load_scenario("dock_3d"))
    assert result.status == "ok", result.message
    return result


@pytest.fixture(scope="module")
def system():
    return DockingSystem(load_scenario("dock_3d"))


def test_the_grasp_geometry_in_space(system):
    x0 = system.initial_state()
    obj = system.part("object").states.start
    centre, R = x0[obj : obj + 3], pin.exp3(x0[obj + 3 : obj + 6])
    np.testing.assert_allclose(centre, system.tip0.mean(axis=0), rtol=0, atol=1e-15)
    grip = system.tip0[0] - system.tip0[1]
    np.testing.assert_allclose(R[:, 0], grip / np.linalg.norm(grip), rtol=0, atol=1e-15)
    # the grip axis a principal axis: the body's x-axis is an eigenvector of I_b
    I_b = system.body.tensor()
    np.testing.assert_allclose(I_b @ [1.0, 0, 0], I_b[0, 0] * np.array([1.0, 0, 0]), atol=0)
    out = system.outputs_at(0.0, x0, system.initial_mode(x0))
    for k in range(2):
        part = system.part("contact", k)
        at = {n: out[part.outputs.start + i] for i, n in enumerate(part.output_names)}
        assert abs(at["compression"]) <= 1e-15 and at["normal"] == 0.0
    assert system.path.grip_axis_warning(system.obj0) is None  # the path's axis is off the grip


def test_forces_stay_in_the_band_and_no_contact_is_lost(run):
    dock = run.t >= run.scenario.trajectory.t0
    F = run.force[dock]
    assert F.min() >= BAND[0] and F.max() <= BAND[1], (F.min(), F.max())
    lost = [e for e in run.events if e.kind in ("contact_lost", "grasp_lost", "crush")]
    assert lost == []


def test_momentum_is_conserved_in_three_dimensions(run, system):
    p, L = run.momentum[:, :3], run.momentum[:, 3:]
    drift = run.summary()["momentum_drift"]
    carried = np.abs(run.momentum_object).max(axis=0)
    assert np.abs(p - p[0]).max() / carried[:3].max() <= DRIFT
    assert np.abs(L - L[0]).max() / carried[3:].max() <= DRIFT
    assert drift["linear_rel"] <= DRIFT and drift["angular_rel"] <= DRIFT
    # the object's own momentum, typed: m v, and R I_b R^T omega + c x m v about the origin
    sc = run.scenario
    I_b = np.diag(sc.object.moments)
    obj = np.array(run.state[:, system.part("object").states])  # scipy wants it writable
    c, theta, v, w = obj[:, :3], obj[:, 3:6], obj[:, 6:9], obj[:, 9:]
    R = Rotation.from_rotvec(theta).as_matrix()
    m = sc.object.mass
    L_typed = np.einsum("nij,jk,nlk,nl->ni", R, I_b, R, w) + np.cross(c, m * v)
    np.testing.assert_allclose(run.momentum_object[:, :3], m * v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.momentum_object[:, 3:], L_typed, rtol=0, atol=1e-12)


def test_the_books_never_hide_a_violation(run):
    for arm, book in run.books:
        series = run.energy.get(f"{book.name}_{arm}" if arm else book.name)
        if book.kind == "dissipated":
            assert np.diff(series).min() >= -FALL, (book.name, arm)
        elif book.kind == "stored":
            assert series.min() >= 0.0, (book.name, arm)
    assert run.energy["T_object"].min() >= 0.0
    assert max(run.summary()["energy_residual"].values()) <= BOOKS_CLOSE


def test_the_object_ends_at_the_last_waypoint(run):
    last = np.array(run.scenario.path.poses[-1])  # [x, y, z, rx, ry, rz], degrees
    end = run.obj_pose[-1]
    distance = np.linalg.norm(end[:3] - last[:3])
    R_end = Rotation.from_quat(end[3:])
    angle = math.degrees((R_end * Rotation.from_rotvec(np.radians(last[3:])).inv()).magnitude())
    assert distance <= END[0] and angle <= END[1], (distance, angle)
    err = run.summary()["path_end_error"]
    assert err["position_m"] == pytest.approx(distance, rel=1e-12, abs=1e-15)
    assert err["angle_deg"] == pytest.approx(angle, rel=1e-9, abs=1e-12)
    # the turn is out of the plane: the object's z-axis tilts by about the path's 15 deg x 0.7
    tilt = math.degrees(math.acos(R_end.apply([0, 0, 1.0])[2]))
    assert 9.0 <= tilt <= 12.0, tilt


def test_a_run_in_space_writes_3d_outputs(run, tmp_path):
    run.save(tmp_path)
    with (tmp_path / "trajectory.csv").open() as f:
        header = next(csv.reader(f))
    assert {"z_R", "z_L", "z_ref_R", "z_ref_L", "obj_z", "obj_qw", "base_qw", "L_x"} <= set(header)
    with np.load(tmp_path / "trajectory.npz") as npz:
        assert npz["tip"].shape == (run.t.size, 2, 3)
    # the tips leave the base's plane with the object: the last waypoint is 5 cm above it
    assert run.tip[-1, :, 2].mean() == pytest.approx(0.05, abs=0.01)
    assert {"base_attitude.png", "tip_paths_3d.png", "tip_z.png"} <= set(figures(run))


def test_a_turn_about_the_grip_axis_is_warned_before_the_run(capsys):
    over = {"path.poses": [[0.0, 0.42, 0.05, 15.0, 0.0, 0.0]]}  # about x: the grip axis
    system = DockingSystem(load_scenario("dock_3d", over))
    from ffdock.checks import note_grasp

    note_grasp(system)
    assert "about its grip axis" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"object.twist0": [0.0, 0.1]}, r"object\.twist0.*2 entries"),
        ({"object.moments": [1.0, 1.0, 3.0]}, r"object\.moments.*A \+ B >= C"),
        ({"object.moments": [], "object.inertia": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]},
         r"object\.inertia.*symmetric"),
        ({"attitude.law": "reaction_wheel"}, r"attitude\.law.*three wheels"),
    ],
)  # fmt: skip
def test_bad_input_in_space_is_one_line_naming_the_key(overrides, match):
    with pytest.raises(InputError, match=match) as info:
        DockingSystem(load_scenario("dock_3d", overrides))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"object.twist0": [0, 0, 0, 0, 0, 0.1]}, r"object\.twist0.*6 entries"),
        ({"object.moments": [0.5, 0.5, 1.0]}, r"object\.inertia.*tensor"),
        ({"path.law": "waypoints", "path.poses": [[0, 0.4, 0.05, 0, 0, 10]], "path.times": [2.5]},
         r"path\.poses.*in space"),
    ],
)  # fmt: skip
def test_what_only_space_has_is_refused_in_the_plane(overrides, match):
    with pytest.raises(InputError, match=match) as info:
        DockingSystem(load_scenario("paper", overrides))
    assert "\n" not in str(info.value)


def test_the_half_circles_plane_is_two_orthonormal_vectors():
    from ffdock.paths import PaperPathParams

    with pytest.raises(InputError, match=r"path\.u.*unit vector"):
        PaperPathParams(u=(1.0, 1.0, 0.0))
    with pytest.raises(InputError, match=r"path\.v.*orthogonal to u"):
        PaperPathParams(u=(1.0, 0.0, 0.0), v=(0.6, 0.8, 0.0))


VARIANTS = {  # the other laws in space, each on the same manoeuvre
    "jacobian_transpose": {"controller.law": "jacobian_transpose",
                           "force_limit.law": "force_tracking"},
    "coulomb": {"contact.tangential": "coulomb"},
}  # fmt: skip


@pytest.fixture(scope="module")
def variants():
    return {name: simulate(load_scenario("dock_3d", over)) for name, over in VARIANTS.items()}


@pytest.mark.parametrize("name", VARIANTS)
def test_the_other_laws_dock_in_space_with_the_same_books(variants, name):
    # The transposed-Jacobian law acts in the same three translations (its force tracking
    # on the normal force), and Coulomb's law in each face's plane: the momentum, the books
    # and the band hold as for the paper's laws.
    run = variants[name]
    assert run.status == "ok", run.message
    drift = run.summary()["momentum_drift"]
    assert drift["linear_rel"] <= DRIFT and drift["angular_rel"] <= DRIFT
    assert max(run.summary()["energy_residual"].values()) <= BOOKS_CLOSE
    for arm, book in run.books:
        if book.kind == "dissipated":
            series = run.energy[f"{book.name}_{arm}" if arm else book.name]
            assert np.diff(series).min() >= -FALL, (book.name, arm)
    F = run.force[run.t >= run.scenario.trajectory.t0]
    assert F.min() >= BAND[0] and F.max() <= BAND[1], (F.min(), F.max())


def test_friction_in_space_stays_inside_its_cone(variants):
    # |F_t| <= mu_s F at every sample (Coulomb's cone in the face's plane), to the pad
    # force's rounding (1e-9 N): the sticking guard |F_t| - mu_s F is an event the solver
    # locates, so a sample past it would be a missed slip.
    run = variants["coulomb"]
    mu_s = run.scenario.contact.mu_s
    excess = np.abs(run.tangential) - mu_s * run.force
    assert excess.max() <= 1e-9, excess.max()
    assert (
        np.hypot(run.series["contact.tangential_1"], run.series["contact.tangential_2"]).max() > 0
    )


def test_the_half_circle_in_a_tilted_plane_docks_in_that_plane():
    # The paper's path law in the plane of u = x and v = (0, 0.8, 0.6) on the 3-D robot: the
    # tips' references end 2 R / omega along v from where docking began (Eqs 16-19 typed:
    # the integral of R sin(omega tau) over the half circle), the momentum and the books
    # hold, and the object leaves the base's plane with them.
    v = np.array([0.0, 0.8, 0.6])
    run = simulate(load_scenario("dock_3d", {
        "path.law": "paper", "path.v": v.tolist(), "trajectory.t_end": 2.75,
    }))  # fmt: skip
    tr = run.scenario.trajectory
    assert run.status == "ok", run.message
    omega = math.pi / (tr.t_end - tr.t0)
    i0 = int(np.searchsorted(run.t, tr.t0))
    shift = run.tip_ref[-1] - run.tip_ref[i0]
    np.testing.assert_allclose(shift, np.tile(2 * tr.R / omega * v, (2, 1)), rtol=0, atol=1e-12)
    drift = run.summary()["momentum_drift"]
    assert drift["linear_rel"] <= DRIFT and drift["angular_rel"] <= DRIFT
    assert max(run.summary()["energy_residual"].values()) <= BOOKS_CLOSE
    rise = run.obj_pose[-1, 2] - run.obj_pose[i0, 2]
    # the tips track their references to about 2 cm (as in the plane): here 2 mm of 29 mm
    assert rise == pytest.approx(2 * tr.R / omega * v[2], rel=0.1)


def test_the_summary_gives_the_bases_attitude_in_space(run):
    # The rotation since t = 0 about any axis, against Pinocchio's log3 of R(t) R(0)^T from
    # the base's quaternions; the heading's turn about z is a part of it only.
    att = run.summary()["base_attitude"]

    def matrix(pose):
        x, y, z, w = pose[3:7]
        return pin.Quaternion(w, x, y, z).matrix()

    turns = [pin.log3(matrix(p) @ matrix(run.base_pose[0]).T) for p in run.base_pose]
    angles = np.degrees(np.linalg.norm(turns, axis=1))
    assert att["end_deg"] == pytest.approx(angles[-1], abs=1e-9)
    assert att["peak_deg"] == pytest.approx(angles.max(), abs=1e-9)
    np.testing.assert_allclose(att["axis_end"], turns[-1] / np.linalg.norm(turns[-1]), atol=1e-9)
    assert att["end_deg"] > 5 * abs(run.summary()["base_rotation_end_deg"])  # not about z
