"""ffdock._paths3: the docking paths for arms in space.

PaperPath3 against the planar PaperPath (its x-y special case, bit for bit), and in a tilted
plane against its own laws: the velocity integrated by scipy's ``quad`` is the position, the
acceleration is the velocity's central difference, and the half circle ends ``2 R / omega``
along ``v``. WaypointPath3 against the waypoints themselves (positions and rotation matrices
at the knots), rest at both ends, continuity at the interior knots, the world angular
velocity against finite differences of the rotation matrices, the tips' velocities and
accelerations against finite differences of their positions, Pinocchio's ``Jexp3`` for the
left Jacobian, and the planar WaypointPath as its special case. Every random draw is seeded.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import quad

from ffdock._ext import load
from ffdock.paths import WaypointsParams, spline_tables

P2, P3 = load("_paths"), load("_paths3")
A, R_DOCK, T0, T_END = 0.01, 0.05, 1.0, 5.0
SQUEEZE2 = np.array([[1.0, 0.0], [-1.0, 0.0]])
TIP2 = np.array([[0.30, 0.45], [0.62, 0.45]])


def _bind(block, n_state=0):
    """``block`` bound alone: its ports' signals one after another, its state first."""
    widths = [w * 2 for *_, w, _ in block.PORTS]  # two arms, every port per arm
    at = np.concatenate([[0], np.cumsum(widths)[:-1]])
    signals = np.zeros(sum(widths))
    block.bind(arm=-1, state=0, mode=0, guard=0, output=0, at=at, signals=signals)
    return signals, at


def _frame(seed):
    """A seeded orthonormal pair (u, v), tilted out of every coordinate plane."""
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q[:, 0].copy(), q[:, 1].copy()


# --------------------------------------------------------------------------- PaperPath3


def test_paper_path3_in_the_xy_plane_is_the_planar_path_bit_for_bit():
    """The default plane (x, y): the x and y entries of the velocity, the acceleration and
    the position are the planar PaperPath's, exactly; z is zero; the published normals are
    the squeeze directions and their rates zero."""
    flat = P2.PaperPath(SQUEEZE2, TIP2, A=A, R=R_DOCK, t0=T0, t_end=T_END)
    space = P3.PaperPath3(SQUEEZE2, TIP2, A=A, R=R_DOCK, t0=T0, t_end=T_END)
    t = np.linspace(0.0, 6.0, 241)
    for ti in t:
        phase = 0 if ti < T0 else (1 if ti < T_END else 2)
        (v2, a2), (v3, a3) = flat.velocity(ti, phase), space.velocity(ti, phase)
        assert np.array_equal(v3[:, :2], v2) and np.array_equal(a3[:, :2], a2)
        assert np.all(v3[:, 2] == 0.0) and np.all(a3[:, 2] == 0.0)
    x2, x3 = flat.position(t), space.position(t)
    assert np.array_equal(x3[..., :2], x2) and np.all(x3[..., 2] == 0.0)
    signals, at = _bind(space)
    P3.run_publish(space, 2.5, np.zeros(0), np.array([1], np.intc), signals)
    v3, a3 = space.velocity(2.5, 1)
    assert np.array_equal(signals[at[0] : at[0] + 6], v3.ravel())
    assert np.array_equal(signals[at[1] : at[1] + 6], a3.ravel())
    assert np.array_equal(signals[at[2] : at[2] + 6], np.c_[SQUEEZE2, [0.0, 0.0]].ravel())
    assert np.all(signals[at[3] : at[3] + 6] == 0.0)


@pytest.fixture(scope="module")
def tilted():
    u, v = _frame(3)
    squeeze = np.array([u, -u])
    tip0 = np.array([[0.3, 0.45, 0.1], [0.62, 0.45, -0.05]])
    return P3.PaperPath3(squeeze, tip0, A=A, R=R_DOCK, t0=T0, t_end=T_END, u=u, v=v), u, v


def _phase(t):
    return 0 if t < T0 else (1 if t < T_END else 2)


def test_paper_path3_velocity_integrates_to_position(tilted):
    """``position(t) - position(0)`` is the integral of the velocity, phase by phase
    (scipy's ``quad`` asked for 1e-13 relative; the pieces are cosines of 0.05 m/s over
    4 s, so 1e-14 m covers it with the round-off of position's sines)."""
    path, _, _ = tilted
    x = path.position(np.array([0.0, 0.6, 2.2, 3.9, 5.0, 5.7]))
    for i, t in enumerate([0.6, 2.2, 3.9, 5.0, 5.7]):
        for k in range(2):
            for r in range(3):
                total = 0.0
                for lo, hi in ((0.0, T0), (T0, T_END), (T_END, 6.0)):
                    if t > lo:
                        ph = _phase(0.5 * (lo + hi))

                        def entry(s, ph=ph, k=k, r=r):
                            return path.velocity(s, ph)[0][k, r]

                        total += quad(entry, lo, min(t, hi), epsabs=0.0, epsrel=1e-13)[0]
                assert abs(x[i + 1, k, r] - x[0, k, r] - total) < 1e-14


def test_paper_path3_acceleration_is_the_velocity_rate(tilted):
    """The acceleration against the velocity's central difference with h = 1e-4 s: its
    truncation, ``h^2 / 6 |v'''| = h^2 / 6 R omega^3``, is 4e-11 m/s^2, its round-off
    ``eps |v| / h`` 1e-13: 1e-10 m/s^2."""
    path, _, _ = tilted
    h = 1e-4
    for t in np.linspace(T0 + 0.01, T_END - 0.01, 23):
        fd = (path.velocity(t + h, 1)[0] - path.velocity(t - h, 1)[0]) / (2 * h)
        assert np.max(np.abs(path.velocity(t, 1)[1] - fd)) < 1e-10


def test_paper_path3_half_circle_ends_along_v(tilted):
    """The half circle ends ``2 R / omega`` along ``v``, nothing along ``u`` (``sin(pi)``,
    1.2e-16 of R / omega = 0.064 m), and holds there; the grasp phase moved each tip
    ``A t0`` along its squeeze direction. To 1e-15 m: the differences of positions of
    0.6 m, a few of their ulps (1.1e-16 m)."""
    path, u, v = tilted
    x = path.position(np.array([0.0, T0, T_END, 7.0]))
    chord = (2.0 * R_DOCK / path.omega) * v
    sq = np.array([u, -u])
    assert np.max(np.abs(x[1] - x[0] - A * T0 * sq)) < 1e-15
    assert np.max(np.abs(x[2] - x[1] - chord)) < 1e-15
    assert np.array_equal(x[3], x[2])
    assert np.all(path.velocity(6.0, 2)[0] == 0.0)


@pytest.mark.parametrize(
    ("u", "v"),
    [((1.0, 0.0, 0.0), (0.0, 1.1, 0.0)), ((1.0, 1e-6, 0.0), (0.0, 1.0, 0.0)),
     ((1.0, 0.0, 0.0), (0.6, 0.8, 0.0))],
)  # fmt: skip
def test_paper_path3_refuses_a_frame_not_orthonormal(u, v):
    with pytest.raises(ValueError, match=r"^u, v: expected orthonormal vectors"):
        P3.PaperPath3(SQUEEZE2, TIP2, A=A, R=R_DOCK, t0=T0, t_end=T_END, u=u, v=v)


# --------------------------------------------------------------------------- WaypointPath3

TIMES = np.array([2.0, 3.5, 5.0])
H = 1e-5  # central differences' step, s (each check's budget in its docstring)


def _vee(M):
    return np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]]) / 2.0


@pytest.fixture(scope="module")
def waypoints():
    """Three poses in SE(3) after an anchor, each turned 8 to 20 deg from it about seeded
    axes (world rotation vectors in degrees), the centre moving a few cm out of z = 0."""
    rng = np.random.default_rng(30)
    theta_a = rng.normal(size=3)
    theta_a *= 0.4 / np.linalg.norm(theta_a)
    anchor = np.r_[0.46, 0.40, 0.02, theta_a]
    Ra = pin.exp3(theta_a)
    poses = []
    for i, angle in enumerate(np.radians([8.0, 20.0, 15.0])):
        axis = rng.normal(size=3)
        turn = pin.exp3(angle * axis / np.linalg.norm(axis))
        centre = anchor[:3] + np.array([0.01 * i, -0.02, 0.015 * (i + 1)])
        poses.append(np.r_[centre, np.degrees(pin.log3(turn @ Ra))])
    squeeze = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    tip0 = np.array([[0.30, 0.40, 0.02], [0.62, 0.40, 0.02]])
    path = P3.WaypointPath3(squeeze, tip0, A=A, t0=T0, poses=poses, times=TIMES)
    return path, anchor, np.array(poses), squeeze, tip0


def test_waypoints3_go_through_the_poses(waypoints):
    """At the knots the centre is the anchor's, then each pose's, and the orientation
    ``R_a``, then ``exp([r_i]x)`` (r_i in degrees), to 1e-12 (the spline's round-off: its
    collocation's condition number is below 1e3, times a few ulps)."""
    path, anchor, poses, _, _ = waypoints
    c, R, *_ = path.motion(np.r_[T0, TIMES], anchor)
    assert np.max(np.abs(c - np.vstack([anchor[:3], poses[:, :3]]))) < 1e-12
    want = [pin.exp3(anchor[3:])] + [pin.exp3(np.radians(p[3:])) for p in poses]
    assert np.max(np.abs(R - np.array(want))) < 1e-12


def test_waypoints3_rest_at_both_ends_and_hold(waypoints):
    """Velocity, angular velocity and both accelerations are zero at ``t0`` and at the last
    time (to 1e-12 per s, the polynomials' round-off), exactly zero after it, where the last
    pose is held; so are the tips' reference velocities and accelerations."""
    path, anchor, poses, _, _ = waypoints
    c, R, *rates = path.motion(np.array([T0, TIMES[-1], TIMES[-1] + 1.0]), anchor)
    for rate in rates:
        assert np.max(np.abs(rate[:2])) < 1e-12 and np.all(rate[2] == 0.0)
    assert np.array_equal(c[2], c[1]) and np.array_equal(R[2], R[1])
    v, a, _, n_dot = path.reference(TIMES[-1] + 1.0, 2, anchor)
    assert np.all(v == 0.0) and np.all(a == 0.0) and np.all(n_dot == 0.0)


def test_waypoints3_continuous_at_the_interior_knots(waypoints):
    """Pose, rates and accelerations agree on both sides of each interior knot (one ulp
    before it, and at it): to 1e-11 in their units, the two polynomials' round-off."""
    path, anchor, _, _, _ = waypoints
    for knot in TIMES[:-1]:
        before = path.motion(np.array([np.nextafter(knot, 0.0)]), anchor)
        at = path.motion(np.array([knot]), anchor)
        for x, y in zip(before, at, strict=True):
            assert np.max(np.abs(x - y)) < 1e-11


def test_waypoints3_angular_velocity_against_the_rotation_matrices(waypoints):
    """``omega`` against the skew part of ``(R(t + h) R(t - h)^T - I) / (2 h)`` (truncation
    ``|omega|^3 h^2`` and the alpha term's ``h^2 |omega_ddot|``, below 1e-11 rad/s; round-off
    ``eps / h`` = 1e-11): 1e-9 rad/s; and ``alpha`` against omega's central difference (to
    1e-9 rad/s^2, by the same budget). The left Jacobian is Pinocchio's ``Jexp3(-theta)``:
    ``omega`` is ``Jexp3(-theta) theta_dot`` with ``theta_dot`` the rate of
    ``log(R R_a^T)`` by central differences."""
    path, anchor, _, _, _ = waypoints
    t = np.linspace(T0 + 0.05, TIMES[-1] - 0.05, 17)
    _, R, _, omega, _, alpha = path.motion(t, anchor)
    _, Rp, _, wp, _, _ = path.motion(t + H, anchor)
    _, Rm, _, wm, _, _ = path.motion(t - H, anchor)
    Ra = pin.exp3(anchor[3:])
    for i in range(t.size):
        fd = _vee(Rp[i] @ Rm[i].T - np.eye(3)) / (2 * H)
        assert np.max(np.abs(omega[i] - fd)) < 1e-9
        assert np.max(np.abs(alpha[i] - (wp[i] - wm[i]) / (2 * H))) < 1e-9
        theta = pin.log3(R[i] @ Ra.T)
        theta_dot = (pin.log3(Rp[i] @ Ra.T) - pin.log3(Rm[i] @ Ra.T)) / (2 * H)
        assert np.max(np.abs(omega[i] - pin.Jexp3(-theta) @ theta_dot)) < 1e-9
    assert np.max(np.linalg.norm(omega, axis=1)) > 0.05  # the check turned the object


def test_waypoints3_tips_and_normals_carried_rigidly(waypoints):
    """Published by the block from its state (the anchor): each tip's velocity against the
    central difference of ``position`` (h = 1e-5 s: truncation h^2 |p'''| / 6 below 1e-11,
    round-off eps |p| / h = 1e-11: 1e-9 m/s), its acceleration against the second
    difference (h = 2e-4 s: truncation h^2 |p''''| / 12 below 5e-9, round-off
    4 eps |p| / h^2 = 1e-8: 3e-8 m/s^2); each normal is ``R R_a^T`` times its squeeze
    direction (to round-off) and its rate its central difference (1e-9 /s); the tips keep
    their distance (a rigid carry)."""
    path, anchor, _, squeeze, _ = waypoints
    signals, at = _bind(path)
    x = np.r_[anchor]
    Ra = pin.exp3(anchor[3:])
    for t in np.linspace(T0 + 0.1, TIMES[-1] - 0.1, 11):
        P3.run_publish(path, t, x, np.array([1], np.intc), signals)
        v, a, n, n_dot = (signals[o : o + 6].reshape(2, 3) for o in at)
        p = path.position(np.array([t - 2e-4, t - H, t, t + H, t + 2e-4]), anchor)
        assert np.max(np.abs(v - (p[3] - p[1]) / (2 * H))) < 1e-9
        assert np.max(np.abs(a - (p[4] - 2 * p[2] + p[0]) / 2e-4**2)) < 3e-8
        R = path.motion(np.array([t]), anchor)[1][0]
        assert np.max(np.abs(n - squeeze @ (R @ Ra.T).T)) < 1e-15
        np_, nm = path.reference(t + H, 1, anchor)[2], path.reference(t - H, 1, anchor)[2]
        assert np.max(np.abs(n_dot - (np_ - nm) / (2 * H))) < 1e-9
        grip = path.position(np.array([T0]), anchor)[0]
        assert abs(np.linalg.norm(p[2, 0] - p[2, 1]) - np.linalg.norm(grip[0] - grip[1])) < 1e-15


def test_waypoints3_turn_about_z_is_the_planar_waypoints():
    """Poses in z = 0 turning about z alone (every angle within pi of the anchor's): the
    x, y entries of every published quantity and of the positions are the planar
    WaypointPath's (built by ffdock.paths.spline_tables), z zero, to 1e-12 (the two
    splines' round-off: one solved for the values, the other for cardinal splines)."""
    planar_poses = [(0.50, 0.38, 25.0), (0.47, 0.30, -40.0), (0.40, 0.33, 10.0)]
    params = WaypointsParams(poses=planar_poses, times=tuple(TIMES))
    tables = spline_tables(params, T0)
    flat = P2.WaypointPath(SQUEEZE2, TIP2, A=A, t0=T0, breaks=tables.breaks,
                           shape=tables.shape, basis=tables.basis)  # fmt: skip
    poses = [(x, y, 0.0, 0.0, 0.0, phi) for x, y, phi in planar_poses]
    space = P3.WaypointPath3(SQUEEZE2, TIP2, A=A, t0=T0, poses=poses, times=TIMES)
    anchor2 = np.array([0.46, 0.45, np.radians(-12.0)])
    anchor3 = np.array([0.46, 0.45, 0.0, 0.0, 0.0, anchor2[2]])
    t = np.linspace(0.0, 6.0, 61)
    x2, x3 = flat.position(t, anchor2), space.position(t, anchor3)
    assert np.max(np.abs(x3[..., :2] - x2)) < 1e-12 and np.max(np.abs(x3[..., 2])) < 1e-15
    for ti in t:
        phase = _phase(ti)
        for q2, q3 in zip(flat.reference(ti, phase, anchor2),
                          space.reference(ti, phase, anchor3), strict=True):  # fmt: skip
            assert np.max(np.abs(q3[:, :2] - q2)) < 1e-12 and np.max(np.abs(q3[:, 2])) < 1e-15


def test_grip_axis_warning(waypoints):
    """A turn about one axis perpendicular to the grip axis (the line joining the tips, x
    here) gets no warning; one about the grip axis gets a message naming it, with its angle
    (30 deg, to the quadrature's 1e-3 deg); and so do turns about two perpendicular axes
    one after the other."""
    _, anchor, _, squeeze, tip0 = waypoints
    Ra = pin.exp3(anchor[3:])
    for axis, angle, warned in (((0.0, 0.6, 0.8), 30.0, False), ((1.0, 0.0, 0.0), 30.0, True)):
        turn = pin.exp3(np.radians(angle) * np.array(axis))
        pose = np.r_[anchor[:3], np.degrees(pin.log3(turn @ Ra))]
        path = P3.WaypointPath3(squeeze, tip0, A=A, t0=T0, poses=[pose], times=[3.0])
        message = path.grip_axis_warning(anchor)
        if not warned:
            assert message is None
        else:
            assert message.startswith("path.poses: the path turns the object by up to 30 deg")
            assert "grip axis" in message
    # 20 deg about y, then 20 deg about z from the anchor: both axes perpendicular to the grip
    # axis, but the spline's axis turns, and omega = J_l theta_dot gains B theta x theta_dot
    # along x: a turn about the grip axis all the same (warned, above a tenth of a degree)
    poses = [np.r_[anchor[:3], np.degrees(pin.log3(pin.exp3(np.radians(r)) @ Ra))]
             for r in ((0.0, 20.0, 0.0), (0.0, 0.0, 20.0))]  # fmt: skip
    path = P3.WaypointPath3(squeeze, tip0, A=A, t0=T0, poses=poses, times=[2.5, 4.0])
    assert "grip axis" in path.grip_axis_warning(anchor)


@pytest.mark.parametrize(
    ("poses", "times", "match"),
    [([[0, 0, 0, 0, 0]], [2.0], "^poses: "), ([[0, 0, 0, 0, 0, np.nan]], [2.0], "^poses: "),
     ([[0, 0, 0, 0, 0, 0]], [0.5], "^times: "), ([[0] * 6] * 2, [3.0, 2.0], "^times: ")],
)  # fmt: skip
def test_waypoints3_refuses_bad_poses(poses, times, match):
    with pytest.raises(ValueError, match=match):
        P3.WaypointPath3(SQUEEZE2, TIP2, A=A, t0=T0, poses=poses, times=times)
