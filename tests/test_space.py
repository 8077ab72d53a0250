"""A robot in space (a free-flying root): the plane as its exact special case.

The paper's robot, the three-arm robot, the waypoints and the capture runs, each with its URDF's
``base_joint`` a ``type="floating"`` joint (Pinocchio's free flyer, six base DOF), against the
same scenario on the planar root. Nothing pushes out of the plane (the arms turn about z, the
object is planar, orbit is free fall), so the runs must agree:

- the gripping forces within 1e-5 N at every sample and the tips within 1e-7 m in x and y,
  about 30x and 60x the runs' own integration error at the scenarios' tolerances (changing
  atol or rtol by 20 % moves the planar paper run's forces by 3e-7 N and its tips by 1.4e-9 m;
  the free flyer's larger state changes the solver's error norm, and its steps, about as much);
- the tips out of the plane by at most 1e-9 m, and the base neither lifts nor tilts;
- the same events, within 1e-6 s (the solver locates them to 1e-9 s or so);
- the total momentum, now a 3-vector each, conserved to 1e-8 of what the object carried, and
  the energy books closed to 1e-8.

Each pair runs once per module (about 1 s in all).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import ffdock
from ffdock.errors import InputError
from ffdock.plots import figures
from ffdock.result import SPACE_SERIES, Result
from ffdock.scenario import load_scenario
from ffdock.simulate import simulate
from ffdock.system import DockingSystem

URDF = Path(ffdock.__file__).resolve().parents[2] / "urdf"
if not URDF.is_dir():  # an installed ffdock: its data files
    from ffdock.dynamics import data_path

    URDF = data_path("urdf", "dual_arm_free_flyer.urdf").parent

F_TOL, XY_TOL, Z_TOL, T_TOL = 1e-5, 1e-7, 1e-9, 1e-6  # N, m, m, s: the module docstring's


def _floating(tmp: Path, name: str) -> Path:
    """The shipped URDF ``name`` with its root joint a free flyer, written under ``tmp``."""
    text = (URDF / name).read_text()
    assert text.count('type="planar"') == 1
    path = tmp / name
    path.write_text(text.replace('type="planar"', 'type="floating"'))
    return path


CASES = {  # scenario: its robot's URDF
    "paper": "dual_arm_free_flyer.urdf",
    "three_arm": "tri_arm_free_flyer.urdf",
    "waypoints": "dual_arm_free_flyer.urdf",
    "capture": "dual_arm_free_flyer.urdf",  # its intercept reads the base's signals
}


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("space")
    out = {}
    for name, urdf in CASES.items():
        plane = simulate(load_scenario(name))
        space = simulate(load_scenario(name, {"robot.urdf": str(_floating(tmp, urdf))}))
        out[name] = (plane, space)
    return out


@pytest.mark.parametrize("name", CASES)
def test_the_plane_is_the_free_flyers_special_case(pairs, name):
    plane, space = pairs[name]
    assert plane.status == space.status == "ok"
    assert not plane.spatial and space.spatial
    assert space.t.shape == plane.t.shape and np.array_equal(space.t, plane.t)
    assert np.abs(space.force - plane.force).max() <= F_TOL
    assert space.tip.shape == (*plane.tip.shape[:2], 3)
    assert np.abs(space.tip[..., :2] - plane.tip).max() <= XY_TOL
    assert np.abs(space.tip[..., 2]).max() <= Z_TOL
    # The base stays in the plane: no lift, no tilt (the quaternion's x and y parts)
    assert np.abs(space.base_pose[:, 2]).max() <= Z_TOL
    assert np.abs(space.base_pose[:, 3:5]).max() <= Z_TOL
    assert np.abs(space.base - plane.base).max() <= XY_TOL
    # The same events, in order
    assert [(e.kind, e.arm) for e in space.events] == [(e.kind, e.arm) for e in plane.events]
    assert max(abs(a.t - b.t) for a, b in zip(space.events, plane.events, strict=True)) <= T_TOL


@pytest.mark.parametrize("name", CASES)
def test_momentum_in_three_dimensions_and_the_books_close(pairs, name):
    plane, space = pairs[name]
    assert space.momentum.shape == (space.t.size, 6)
    # Its planar components are the planar run's (p_x, p_y, L_z), to the runs' agreement
    scale = float(np.abs(plane.momentum_object).max())
    planar = space.momentum[:, [0, 1, 5]]
    assert np.abs(planar - plane.momentum).max() <= 1e-6 * scale
    drift = space.momentum_drift()
    assert drift["linear_rel"] <= 1e-8 and drift["angular_rel"] <= 1e-8
    assert max(space.energy_residual().values()) <= 1e-8


def test_quaternions_are_unit_and_turn_the_base_as_the_plane_does(pairs):
    plane, space = pairs["paper"]
    for pose in (space.base_pose, space.obj_pose):
        assert np.abs(np.linalg.norm(pose[:, 3:7], axis=1) - 1.0).max() <= 1e-12
    # About z by the planar angle: q = (0, 0, sin(phi/2), cos(phi/2))
    phi = plane.base[:, 2]
    quat = space.base_pose[:, 3:7] * np.sign(space.base_pose[:, 6:7])
    assert np.abs(quat[:, 2] - np.sin(phi / 2)).max() <= XY_TOL
    angle, axis = space.attitude()
    assert np.abs(angle - np.abs(phi - phi[0])).max() <= XY_TOL
    moved = angle > 1e-6
    assert np.abs(np.abs(axis[moved, 2]) - 1.0).max() <= 1e-9


def test_a_run_in_space_writes_its_3d_columns_and_figures(pairs, tmp_path):
    _, space = pairs["paper"]
    space.save(tmp_path)
    with (tmp_path / "trajectory.csv").open() as f:
        header = next(csv.reader(f))
    for arm in ("R", "L"):
        assert {f"z_ref_{arm}", f"z_{arm}"} <= set(header)
    pose = ("x", "y", "z", "qx", "qy", "qz", "qw")
    assert [f"base_{c}" for c in pose] == [h for h in header if h.startswith("base_")]
    assert [f"obj_{c}" for c in pose] == [h for h in header if h.startswith("obj_")]
    assert header[-6:] == ["p_x", "p_y", "p_z", "L_x", "L_y", "L_z"]
    assert len(header) == 38  # 2 + 2 arms x (6 + 2) + 7 + 7 + 6
    with np.load(tmp_path / "trajectory.npz") as npz:
        assert npz["tip"].shape == (space.t.size, 2, 3)
        assert set(SPACE_SERIES) <= set(npz.files)
    assert Result.load(tmp_path) == space
    assert {"base_attitude.png", "tip_paths_3d.png", "tip_z.png"} <= set(figures(space))


def test_the_plane_writes_no_3d_arrays(pairs):
    plane, _ = pairs["paper"]
    assert plane.base_pose is None and plane.obj_pose is None
    assert {"base_attitude.png", "tip_paths_3d.png", "tip_z.png"}.isdisjoint(figures(plane))
    assert plane.summary()["base_attitude"] is None


def test_the_attitude_of_a_turn_in_the_plane_is_its_heading(pairs):
    # the free flyer's rotation since t = 0 is the plane's turn about z: its angle the
    # heading's, its axis z. 1e-5 deg: the tips' XY_TOL (1e-7 m) over a lever of 0.5 m is
    # 1.1e-5 deg, the bound the runs' agreement is held to
    plane, space = pairs["paper"]
    att, s = space.summary()["base_attitude"], plane.summary()
    assert att["end_deg"] == pytest.approx(abs(s["base_rotation_end_deg"]), abs=1e-5)
    assert att["peak_deg"] == pytest.approx(abs(s["base_rotation_peak_deg"]), abs=1e-5)
    np.testing.assert_allclose(np.abs(att["axis_end"]), [0.0, 0.0, 1.0], atol=1e-9)


def test_the_rotation_vector_is_recentred_where_a_piece_starts(tmp_path):
    # The base starts at -179.9 deg and the paper's docking turns it by up to -0.71 deg: its
    # rotation vector passes pi, and where a piece starts beyond it, it is re-centred to the
    # same rotation the other way round (2 pi shorter). The run is the planar one throughout.
    urdf = _floating(tmp_path, "dual_arm_free_flyer.urdf")
    over = {"initial.base_phi_deg": -179.9, "trajectory.hold": 0.2}
    plane = simulate(load_scenario("paper", over))
    space = simulate(load_scenario("paper", {**over, "robot.urdf": str(urdf)}))
    theta_z, phi = space.state[:, 5], plane.base[:, 2]
    assert np.abs(space.state[:, 3:5]).max() == 0.0  # a turn about z only
    turns = (theta_z - phi) / (2 * math.pi)
    assert np.abs(turns - np.round(turns)).max() <= XY_TOL  # the same rotation at every sample
    assert phi.min() < -math.pi and np.round(turns).max() == 1  # re-centred past -pi
    assert np.abs(theta_z).max() <= math.pi + math.radians(1.0)  # at most a piece's turn past
    assert np.abs(space.force - plane.force).max() <= F_TOL
    assert np.abs(space.base[:, 2] - phi).max() <= XY_TOL  # the heading, unwrapped


def test_what_a_free_flyer_cannot_run_yet_is_one_line(tmp_path):
    urdf = str(_floating(tmp_path, "dual_arm_free_flyer_wheel.urdf"))
    with pytest.raises(InputError, match=r"attitude\.law.*free-flying robot"):
        DockingSystem(load_scenario("reaction_wheel", {"robot.urdf": urdf}))


def test_the_shipped_floating_urdf_is_the_papers_robot():
    # urdf/dual_arm_free_flyer_floating.urdf differs from the planar file in its root joint
    # (and the comment that says so): nothing else may drift apart.
    plane = (URDF / "dual_arm_free_flyer.urdf").read_text()
    space = (URDF / "dual_arm_free_flyer_floating.urdf").read_text()

    def body(text):
        return text[text.index("<robot ") :]

    assert body(space) == body(plane).replace('type="planar"', 'type="floating"')
