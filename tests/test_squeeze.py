"""The grasp as a whole: the grasp matrix's squeeze, each arm's set-point, the three-arm robot.

References: the null space of the normal forces' wrench typed for faces whose normals pass
through the object's centre (no torque), ``sum_k F_k n_k = 0``; for two faces at +-125 deg
from a third, ``F_0 = 2 cos(55 deg) F_1``. Set-ups are exact to round-off (1e-12).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ffdock import dynamics as dy
from ffdock.checks import note_grasp
from ffdock.errors import SimulationError
from ffdock.grasp import SQUEEZE_BAND, squeeze_set_points
from ffdock.scenario import RobotSpec, load_scenario
from ffdock.simulate import simulate
from ffdock.system import DockingSystem


def faces(angles_deg, radius=0.1):
    n = np.array([[math.cos(math.radians(a)), math.sin(math.radians(a))] for a in angles_deg])
    return n, radius * n  # the tips on the normals through the centre (the origin)


def test_an_asymmetric_grasp_that_a_squeeze_holds_gets_unequal_set_points():
    n, p = faces([0.0, 125.0, 235.0])
    sq = squeeze_set_points(n, p, np.zeros(3), 40.0)
    u = np.array([2 * math.cos(math.radians(55.0)), 1.0, 1.0])
    expected = u * 40.0 * u.sum() / (u @ u)  # the projection of equal set-points on u
    assert sq.holds and sq.outside == ()
    np.testing.assert_allclose(sq.set_points, expected, rtol=1e-12)
    assert np.abs(sq.grasp_matrix @ sq.set_points).max() <= 1e-12 * 40.0  # a squeeze
    lo, hi = (40.0 * b for b in SQUEEZE_BAND)
    assert np.all((sq.set_points >= lo) & (sq.set_points <= hi))
    # equal set-points would need friction: the tangential forces that balance the rest
    assert sq.mu_equal > 0


def test_balanced_grasps_keep_F_lim_and_need_no_friction():
    for angles in ([0.0, 180.0], [30.0, 150.0, -90.0]):
        sq = squeeze_set_points(*faces(angles), np.zeros(3), 40.0)
        assert sq.holds and np.all(sq.set_points == 40.0) and sq.mu_equal == 0.0


def test_no_squeeze_holds_a_grasp_too_uneven_for_the_band():
    # F_0 = 2 cos(50 deg) F_1 = 1.286 F_1 > 45 / 36: no squeeze holds every arm
    sq = squeeze_set_points(*faces([0.0, 130.0, 230.0]), np.zeros(3), 40.0)
    assert not sq.holds and sq.outside


@pytest.fixture(scope="module")
def fixture_system():
    """The issue's fixture: the paper's robot with a third arm pressing the bottom face."""
    import tempfile
    from pathlib import Path

    from test_system import THIRD_ARM

    urdf = Path(tempfile.mkdtemp()) / "three_arm.urdf"
    text = dy.data_path("urdf", "dual_arm_free_flyer.urdf").read_text()
    urdf.write_text(text.replace("</robot>", THIRD_ARM))
    base = load_scenario("paper")
    sc = dataclasses.replace(
        base,
        robot=RobotSpec(
            urdf=str(urdf), tips=("right_tip", "left_tip", "bottom_tip"), labels=("R", "L", "B")
        ),  # fmt: skip
        initial=dataclasses.replace(
            base.initial,
            joints_deg={**base.initial.joints_deg, "bottom_shoulder": 30.0, "bottom_elbow": -60.0},
        ),
    )
    return DockingSystem(sc)


def test_the_fixture_names_the_bottom_arm_and_the_friction_equal_set_points_need(
    fixture_system, capsys
):
    s = fixture_system
    sq = s.grasp
    normals = -s.squeeze
    assert np.degrees(np.arctan2(normals[:, 1], normals[:, 0])) == pytest.approx(
        [4.29, 175.59, -100.46], abs=0.01
    )
    assert not sq.holds and sq.outside == (2,)
    # The null space: R : L : B = 40 : 38.9 : 6.1 (the figures).
    u = sq.null_space[:, 0] / sq.null_space[0, 0] * 40.0
    assert u == pytest.approx([40.0, 38.9, 6.1], abs=0.05)
    # Equal set-points: the tangential forces t_k (along t_k = z x n_k) that balance the
    # normal forces' force and the torque are unique with three arms; typed here.
    r = s.tip0 - s.obj0[:2]
    t = np.column_stack([-normals[:, 1], normals[:, 0]])
    A = np.vstack([t.T, r[:, 0] * t[:, 1] - r[:, 1] * t[:, 0]])
    b = -np.r_[normals.T @ np.full(3, 40.0), 0.0]
    tangential = np.linalg.solve(A, -b)
    assert sq.mu_equal == pytest.approx(np.abs(tangential).max() / 40.0, rel=1e-9)
    note_grasp(s)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "B (" in err and f"mu >= {sq.mu_equal:.2f}" in err


def test_three_arm_docks_every_arm_in_the_band():
    sc = load_scenario("three_arm")
    system = DockingSystem(sc)
    normals = -system.squeeze
    angles = np.degrees(np.arctan2(normals[:, 1], normals[:, 0]))
    assert angles == pytest.approx([30.0, 150.0, -90.0], abs=1e-9)  # 120 deg apart
    assert system.grasp.holds and np.all(system.grasp.set_points == sc.force_limit.F_lim)
    r = simulate(sc)
    assert r.status == "ok"
    dock = r.phase == "dock"
    assert np.all((r.force[dock] >= 36.0) & (r.force[dock] <= 45.0))
    summary = r.summary()
    assert not summary["grasp_lost"]
    assert all(a["contact_lost"] == [] for a in summary["arms"].values())
    assert max(summary["energy_residual"].values()) <= 1e-8


def test_the_fixtures_short_third_arm_straightens_its_elbow_and_the_run_fails_there(
    fixture_system,
):
    """The bottom arm (0.15 + 0.10 m) starts 0.218 m from its shoulder, 3 cm short of
    straight: its squeeze straightens the elbow within 0.25 s, and the run fails there
    (ffdock.checks.SingularWatch) with the partial run, before any contact is lost."""
    with pytest.raises(SimulationError) as failed:
        simulate(fixture_system.scenario)
    assert "arm B's elbow came within" in failed.value.reason and failed.value.t < 0.25
    partial = failed.value.partial
    assert partial.status == "failed" and partial.t.size > 1
    assert not any(e.kind in ("contact_lost", "grasp_lost") for e in partial.events)


#: The paper's robot with scenarios/stiff_gripper.toml's gripper carrying the object 6 cm
#: sideways and 10 cm towards the base in 50 ms, within the arms' reach: too fast for the
#: grip, the right tip leaves its face.
FAST = {
    "contact.K_g": 1000.0, "trajectory.A": 0.031, "path.law": "waypoints",
    "path.poses": [[0.06, 0.372, 0.0]], "path.times": [2.05],
}  # fmt: skip


def test_a_run_that_loses_contact_reports_it():
    r = simulate(load_scenario("paper", FAST))
    summary = r.summary()
    lost = summary["arms"]["right_tip"]["contact_lost"]
    assert lost and lost[0]["phase"] == "dock" and lost[0]["t"] >= r.scenario.trajectory.t0
    assert lost[0]["back"] is not None and lost[0]["back"] > lost[0]["t"]
    assert summary["grasp_lost"] is True
    assert any(e.kind in ("contact_lost", "grasp_lost") and e.t == lost[0]["t"] for e in r.events)
