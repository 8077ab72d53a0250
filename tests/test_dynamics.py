"""ffdock.dynamics against the paper's Eqs 3-6, finite differences and conservation laws.

The paper's formulas are typed here, independently of the library, as the
reference. Left arm: readings, section 1 mirrors it, so Eqs 4 and 6 hold with
theta3 -> -theta3 and theta4 -> -theta4; every comparison below applies that
substitution explicitly.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import ffdock
from ffdock import dynamics as dy

R_BASE, L1, L2, L3, L4 = 0.12, 0.4, 0.3, 0.4, 0.3
REACH = R_BASE + L1 + L2  # = R_BASE + L3 + L4: base centre to a stretched arm's tip, m
EPS = np.finfo(float).eps
c, s = np.cos, np.sin


@pytest.fixture(scope="module")
def robot():
    return ffdock.load_robot()


def q_of(robot, x, y, phi, t1, t2, t3, t4):
    joints = {"right_shoulder": t1, "right_elbow": t2, "left_shoulder": t3, "left_elbow": t4}
    return dy.q_from_paper(robot, (x, y, phi), joints)


def eq3(x, y, phi, t1, t2):
    return np.array(
        [
            x + R_BASE * c(phi) + L1 * c(phi + t1) + L2 * c(phi + t1 + t2),
            y + R_BASE * s(phi) + L1 * s(phi + t1) + L2 * s(phi + t1 + t2),
        ]
    )


def eq4(x, y, phi, t3, t4):
    return np.array(
        [
            x - R_BASE * c(phi) - L3 * c(phi + t3) - L4 * c(phi + t3 + t4),
            y - R_BASE * s(phi) - L3 * s(phi + t3) - L4 * s(phi + t3 + t4),
        ]
    )


def eq5_jacobian(phi, t1, t2):
    """Eq 5 as a matrix: tip velocity = J @ (Xdot, Ydot, phidot, th1dot, th2dot)."""
    a1, a12 = phi + t1, phi + t1 + t2
    return np.array(
        [
            [
                1,
                0,
                -R_BASE * s(phi) - L1 * s(a1) - L2 * s(a12),
                -L1 * s(a1) - L2 * s(a12),
                -L2 * s(a12),
            ],
            [
                0,
                1,
                R_BASE * c(phi) + L1 * c(a1) + L2 * c(a12),
                L1 * c(a1) + L2 * c(a12),
                L2 * c(a12),
            ],
        ]
    )


def eq6_jacobian(phi, t3, t4):
    """Eq 6 as a matrix: tip velocity = J @ (Xdot, Ydot, phidot, th3dot, th4dot)."""
    a3, a34 = phi + t3, phi + t3 + t4
    return np.array(
        [
            [
                1,
                0,
                R_BASE * s(phi) + L3 * s(a3) + L4 * s(a34),
                L3 * s(a3) + L4 * s(a34),
                L4 * s(a34),
            ],
            [
                0,
                1,
                -R_BASE * c(phi) - L3 * c(a3) - L4 * c(a34),
                -L3 * c(a3) - L4 * c(a34),
                -L4 * c(a34),
            ],
        ]
    )


def columns(robot, arm):
    """Columns of xi (X, Y, phi, shoulder, elbow) of one arm, in Pinocchio's order."""
    names = robot.joint_names
    return [0, 1, 2, 3 + names.index(f"{arm}_shoulder"), 3 + names.index(f"{arm}_elbow")]


angles = st.floats(-np.pi, np.pi, allow_nan=False)
positions = st.floats(-2.0, 2.0, allow_nan=False)
configs = st.tuples(positions, positions, angles, angles, angles, angles, angles)


def test_tip_positions_at_table_I_angles(robot):
    # Paper, Section 4: initial tips (0.5932, 0.4718) and, by the mirror symmetry
    # the readings adopt (section 1), (-0.5932, 0.4718). Tolerance 1e-4 m: the paper's 4 decimals.
    data = robot.data()
    q = q_of(robot, 0, 0, 0, *np.radians([30, 35, 30, 35]))
    np.testing.assert_allclose(
        dy.tip_position(robot, data, q, "right_tip"), [0.5932, 0.4718], atol=1e-4
    )
    np.testing.assert_allclose(
        dy.tip_position(robot, data, q, "left_tip"), [-0.5932, 0.4718], atol=1e-4
    )


@seed(20261213)
@settings(max_examples=60, deadline=None)
@given(configs)
def test_tip_positions_equal_eqs_3_4(robot, cfg):
    # 1e-12 m: both sides are a few trigonometric terms of magnitude < 3 m in double precision.
    x, y, phi, t1, t2, t3, t4 = cfg
    data = robot.data()
    q = q_of(robot, *cfg)
    np.testing.assert_allclose(
        dy.tip_position(robot, data, q, "right_tip"), eq3(x, y, phi, t1, t2), atol=1e-12
    )
    # Left arm: Eq 4 with theta3 -> -theta3, theta4 -> -theta4 (mirrored arm).
    np.testing.assert_allclose(
        dy.tip_position(robot, data, q, "left_tip"), eq4(x, y, phi, -t3, -t4), atol=1e-12
    )


@seed(20261214)
@settings(max_examples=60, deadline=None)
@given(configs)
def test_tip_jacobians_equal_eqs_5_6(robot, cfg):
    # 1e-12: entries are O(1) sums of trigonometric terms.
    x, y, phi, t1, t2, t3, t4 = cfg
    data = robot.data()
    q = q_of(robot, *cfg)
    JR = dy.tip_jacobian(robot, data, q, "right_tip")
    JL = dy.tip_jacobian(robot, data, q, "left_tip")
    np.testing.assert_allclose(
        JR[:, columns(robot, "right")], eq5_jacobian(phi, t1, t2), atol=1e-12
    )
    # Left arm: Eq 6 with theta3 -> -theta3, theta4 -> -theta4. The joint columns
    # change sign too, because d/dtheta3 = -d/d(-theta3).
    ref = eq6_jacobian(phi, -t3, -t4)
    ref[:, 3:] *= -1
    np.testing.assert_allclose(JL[:, columns(robot, "left")], ref, atol=1e-12)
    # Each tip is not moved by the other arm's joints.
    other = [i for i in range(7) if i not in columns(robot, "right")]
    np.testing.assert_array_equal(JR[:, other], 0.0)


def position_scale(qm):
    """S, m: the largest partial sum in a tip's world coordinates, |base position| + reach.

    Forward kinematics adds the base position and the arm's terms, and a lever arm in
    a Jacobian is a difference of such world positions, so both are computed to about
    an ulp of S (the central differences below stay within 0.75 eps S / h over 500
    further seeded draws, and within 0.52 on the tests' own).
    """
    return np.abs(qm[:2]).max() + REACH


def angular_rate_bound(robot, tip, rates):
    """Omega, rad/s: a bound on the rate of every angle a tip's Jacobian depends on.

    The angles are phi, phi +- theta_shoulder and phi +- theta_shoulder +- theta_elbow,
    so their rates are at most |phi dot| plus the sum of the arm's |theta dot|.
    """
    return abs(rates[2]) + np.abs(rates[robot.arm_dofs[robot.tip_index(tip)]]).sum()


def test_tip_jacobian_equals_central_differences(robot):
    # Budget of the central difference (f(q + h e_k) - f(q - h e_k)) / (2 h) of the tip
    # position f, per entry:
    # - truncation h^2/6 |f'''|: f is a sum of terms l cos(angle), each angle with slope 0
    #   or +-1 in q_k, so |f'''| <= r + l1 + l2 = REACH; 1.4e-13 m at h = 1e-6;
    # - round-off eps S / h: f(q +- h e_k), and q +- h e_k themselves, are rounded to about
    #   an ulp of S (position_scale), and their difference is divided by 2 h; <= 4.0e-10.
    # Measured: 1.4e-10, at most 0.52 of its draw's budget.
    rng = np.random.default_rng(1)
    data = robot.data()
    h = 1e-6
    for _ in range(10):
        qm = rng.uniform(-1, 1, robot.nv)
        budget = h**2 / 6 * REACH + EPS * position_scale(qm) / h
        for tip in robot.tips:
            J = dy.tip_jacobian(robot, data, dy.configuration(robot, qm), tip)
            fd = np.empty_like(J)
            for k in range(robot.nv):
                e = np.zeros(robot.nv)
                e[k] = h
                plus = dy.tip_position(robot, data, dy.configuration(robot, qm + e), tip)
                minus = dy.tip_position(robot, data, dy.configuration(robot, qm - e), tip)
                fd[:, k] = (plus - minus) / (2 * h)
            assert np.abs(J - fd).max() <= budget, tip


def test_jacobian_time_derivative_equals_central_differences(robot):
    # Both forms of J dot against central differences of J along a motion through q with
    # the velocity given, per entry:
    # - world form: J_world(qm + t xi), xi constant (a straight line in the paper's qm);
    # - Pinocchio's form (world=False): J_pin(pin.integrate(q, t v)), v constant: the base
    #   moves with a constant body-frame twist, the joints at constant rates. J dot is the
    #   derivative at t = 0, which depends only on q(0) = q and q'(0) = v.
    # Budget, as for the Jacobian above:
    # - truncation h^2/6 |f'''|: the entries are sums of terms a trig(angle) with sum |a| <= 1
    #   (the world form's phi column: the lever arms, <= REACH; Pinocchio's base columns:
    #   R(phi)), each angle at a rate <= Omega (angular_rate_bound), so |f'''| <= Omega^3;
    #   <= 4.5e-12 at h = 1e-6, Omega <= 3;
    # - round-off eps S / h: the entries are lever arms, differences of world positions of
    #   size S, and the perturbed configurations are rounded to about an ulp of S too.
    # Measured: 1.6e-10 (world) and 1.4e-10 (Pinocchio's), at most 0.48 and 0.45 of the
    # budget of their draw.
    rng = np.random.default_rng(2)
    data = robot.data()
    h = 1e-6
    for _ in range(10):
        qm, xi = rng.uniform(-1, 1, robot.nv), rng.uniform(-1, 1, robot.nv)
        q = dy.configuration(robot, qm)
        v = dy.v_from_world(robot, q, xi)
        S = position_scale(qm)
        for tip in robot.tips:
            budget = h**2 / 6 * angular_rate_bound(robot, tip, xi) ** 3 + EPS * S / h
            Jp = dy.tip_jacobian(robot, data, dy.configuration(robot, qm + h * xi), tip)
            Jm = dy.tip_jacobian(robot, data, dy.configuration(robot, qm - h * xi), tip)
            dJ = dy.tip_jacobian_time_derivative(robot, data, q, v, tip)
            assert np.abs(dJ - (Jp - Jm) / (2 * h)).max() <= budget, tip

            Jp = dy.tip_jacobian(
                robot, data, pin.integrate(robot.model, q, h * v), tip, world=False
            )
            Jm = dy.tip_jacobian(
                robot, data, pin.integrate(robot.model, q, -h * v), tip, world=False
            )
            dJ_pin = dy.tip_jacobian_time_derivative(robot, data, q, v, tip, world=False)
            assert np.abs(dJ_pin - (Jp - Jm) / (2 * h)).max() <= budget, tip
            # And J_pin is the Jacobian of Pinocchio's v: J_pin v is the tip velocity of
            # forward kinematics (no Jacobian involved), to the round-off of nv products
            # of lever arms of size S with v_k: eps S sum |v_k| (measured: 0.42 of it).
            J_pin = dy.tip_jacobian(robot, data, q, tip, world=False)
            vt = dy.tip_velocity(robot, data, q, v, tip)
            assert np.abs(J_pin @ v - vt).max() <= EPS * S * np.abs(v).sum(), tip


def test_paper_coordinates_round_trip_by_name(robot):
    joints = {"right_shoulder": 0.1, "right_elbow": -0.2, "left_shoulder": 0.3, "left_elbow": 0.4}
    q = dy.q_from_paper(robot, (0.5, -0.25, 3.0), joints)
    base, back = dy.paper_from_q(robot, q)
    np.testing.assert_allclose(base, [0.5, -0.25, 3.0], atol=1e-15)  # atan2 round-off
    assert back.keys() == joints.keys()
    np.testing.assert_allclose([back[k] for k in joints], list(joints.values()), atol=0)
    with pytest.raises(ffdock.InputError, match="missing"):
        dy.q_from_paper(robot, (0, 0, 0), {"right_shoulder": 0.1})


def test_velocity_conversions_round_trip(robot):
    rng = np.random.default_rng(3)
    data = robot.data()
    for _ in range(5):
        qm, xi = rng.uniform(-2, 2, robot.nv), rng.normal(size=robot.nv)
        q = dy.configuration(robot, qm)
        np.testing.assert_allclose(dy.minimal_coordinates(robot, q), qm, atol=1e-15)
        v = dy.v_from_world(robot, q, xi)
        np.testing.assert_allclose(dy.world_from_v(robot, q, v), xi, atol=1e-14)
        np.testing.assert_allclose(dy.configuration_rate(robot, qm, v), xi, atol=1e-14)
        np.testing.assert_allclose(dy.velocity_map(robot, q) @ xi, v, atol=1e-14)
        # The base frame velocity: Pinocchio's base twist, world-aligned, is xi[:2].
        for tip in robot.tips:
            np.testing.assert_allclose(
                dy.tip_velocity(robot, data, q, v, tip),
                dy.tip_jacobian(robot, data, q, tip) @ xi,
                atol=1e-13,
            )


def test_aba_equals_crba_solve_and_mass_matrix_is_spd(robot):
    rng = np.random.default_rng(4)
    data = robot.data()
    for _ in range(10):
        q = dy.configuration(robot, rng.uniform(-np.pi, np.pi, robot.nv))
        v, tau_j = rng.normal(size=robot.nv), rng.normal(size=robot.nv - robot.nb) * 10
        forces = rng.normal(size=(2, 2)) * 5
        M = dy.mass_matrix(robot, data, q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        tau = np.concatenate([np.zeros(robot.nb), tau_j])
        tau += dy.tip_forces_to_generalized(robot, data, q, forces)
        ref = np.linalg.solve(M, tau - dy.nonlinear_effects(robot, data, q, v))
        got = dy.forward_dynamics(robot, data, q, v, tau_j, forces)
        # ABA (O(n) recursions) against an LU solve with M from CRBA: each solves M a = b
        # with a backward error of a few eps, so their normwise relative difference is at
        # most eps cond(M), measured here: cond(M) = 860 to 2600 over these draws, a budget
        # of 1.9e-13 to 5.8e-13. Measured: <= 1.2e-15, at most 0.0032 of its draw's budget.
        assert np.linalg.norm(got - ref) <= EPS * np.linalg.cond(M) * np.linalg.norm(ref)


def test_mass_matrix_kinetic_energy_matches_pinocchio(robot):
    # Independent check of M: 1/2 v^T M v equals Pinocchio's kinetic energy by
    # forward kinematics (sum over bodies), to round-off.
    import pinocchio as pin

    rng = np.random.default_rng(5)
    data = robot.data()
    q = dy.configuration(robot, rng.uniform(-1, 1, robot.nv))
    v = rng.normal(size=robot.nv)
    M = dy.mass_matrix(robot, data, q)
    pin.forwardKinematics(robot.model, data, q, v)
    kinetic = sum(
        0.5 * robot.model.inertias[j].vtiv(data.v[j]) for j in range(1, robot.model.njoints)
    )
    assert 0.5 * v @ M @ v == pytest.approx(kinetic, rel=1e-12)


# --------------------------------------------------------------------------- free floating


def _free_floating(robot, qm0, xi0, t_end=2.0, rtol=1e-10):
    """Integrate the robot under internal joint torques only; returns the solution."""
    data = robot.data()
    nv = robot.nv
    q0 = dy.configuration(robot, qm0)
    v0 = dy.v_from_world(robot, q0, xi0)

    def torques(t):
        return np.array([3 * np.sin(2 * t), -2 * np.cos(3 * t), 4 * np.sin(1.5 * t + 1), np.cos(t)])

    def rhs(t, x):
        qm, v = x[:nv], x[nv:]
        q = dy.configuration(robot, qm)
        return np.concatenate(
            [
                dy.configuration_rate(robot, qm, v),
                dy.forward_dynamics(robot, data, q, v, torques(t)),
            ]
        )

    sol = solve_ivp(
        rhs,
        (0, t_end),
        np.concatenate([qm0, v0]),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-2,
        dense_output=True,
    )
    assert sol.success
    return sol


def root_momentum(q, p, L):
    """A world momentum (p, L about the origin) as the planar root's generalised momentum.

    The base-frame force and the torque about the base centre: (R(phi)^T p_xy,
    L_z - (r x p)_z) with r the base position, the right-hand side of
    M_bb v_b + M_bm theta_dot for that momentum.
    """
    c_phi, s_phi = q[2], q[3]
    return np.array(
        [
            c_phi * p[0] + s_phi * p[1],
            -s_phi * p[0] + c_phi * p[1],
            L[2] - (q[0] * p[1] - q[1] * p[0]),
        ]
    )


QM0 = np.array([0.1, -0.2, 0.3, *np.radians([30, 35, 30, 35])])


@pytest.mark.parametrize("start", ["rest", "moving"])
def test_momentum_is_conserved_and_generalized_jacobian_predicts_tips(robot, start):
    rng = np.random.default_rng(6)
    xi0 = np.zeros(robot.nv) if start == "rest" else rng.normal(size=robot.nv) * 0.3
    rtol = 1e-10
    sol = _free_floating(robot, QM0, xi0, rtol=rtol)
    data = robot.data()
    nv = robot.nv
    ts = np.linspace(0, 2.0, 41)
    moments, coms, tips_err, tips_budget = [], [], [], []
    h0 = None
    for t in ts:
        x = sol.sol(t)
        q, v = dy.configuration(robot, x[:nv]), x[nv:]
        p, L = dy.momentum(robot, data, q, v)
        coms.append(dy.center_of_mass(robot, data, q))
        moments.append(np.concatenate([p[:2], [L[2]]]))
        h0 = (p, L) if h0 is None else h0
        dh_b = root_momentum(q, h0[0] - p, h0[1] - L)
        Mbb = dy.mass_matrix(robot, data, q)[: robot.nb, : robot.nb]
        for tip in robot.tips:
            J_star, drift = dy.generalized_jacobian(robot, data, q, tip, h0)
            vt = dy.tip_velocity(robot, data, q, v, tip)
            tips_err.append(np.abs(J_star @ v[robot.nb :] + drift - vt).max())
            # The prediction uses the initial momentum h0, so it is off by the drift term of
            # the momentum the integrator lost, J_b M_bb^-1 (h_b(h0) - h_b(h(t))): at most
            # ||J_b M_bb^-1|| ||dh_b||, plus the round-off of the solves with M_bb (as in
            # test_generalized_jacobian_drift_is_needed_when_moving). The momentum error
            # enters through ||J_b M_bb^-1||, not times cond(M_bb) (4.9 to 6.0 here), which
            # only scales the round-off.
            J_b = dy.tip_jacobian(robot, data, q, tip, world=False)[:, : robot.nb]
            gain = np.linalg.norm(np.linalg.solve(Mbb, J_b.T).T, 2)
            round_off = (
                EPS * np.linalg.cond(Mbb) * np.abs([*(J_star @ v[robot.nb :]), *drift]).sum()
            )
            tips_budget.append(gain * np.linalg.norm(dh_b) + round_off)
    moments = np.array(moments)
    # Momentum scale: what the base alone carries (it is what the arms exchange with it).
    base_p = 200.0 * np.abs(sol.y[nv : nv + 2]).max() + 40.0 * np.abs(sol.y[nv + 2]).max()
    scale = max(np.abs(moments[0]).max(), base_p)
    # 1e-9 relative = 10 x rtol: DOP853's global error on a linear function of the state.
    assert np.abs(moments - moments[0]).max() <= 1e-9 * scale
    # Generalized Jacobian with the drift term, from the initial momentum, within the
    # budget above at every sample. Measured: 6.2e-12 m/s (rest), 1.7e-11 m/s (moving),
    # up to 0.99 of their sample's budget: the error is the lost momentum's share, which
    # the norm bound nearly attains. A wrong J_star or drift is off by ~0.1 m/s.
    assert all(e <= b for e, b in zip(tips_err, tips_budget, strict=True))
    if start == "rest":
        coms = np.array(coms)
        # CoM stays put to 1e-9 m (position error of the integrator at rtol 1e-10).
        assert np.abs(coms - coms[0]).max() <= 1e-9
        # The base really moved, so the checks above are not vacuous.
        assert np.abs(sol.y[2]).max() > 1e-3


def test_generalized_jacobian_drift_is_needed_when_moving(robot):
    # SpaceDyn's calc_gj drops the drift; with non-zero momentum that is wrong by
    # much more than the tolerance, so the drift term is exercised.
    data = robot.data()
    q = dy.configuration(robot, QM0)
    v = np.array([0.2, -0.1, 0.3, 0.5, -0.4, 0.2, 0.1])
    h = dy.momentum(robot, data, q, v)
    J_star, drift = dy.generalized_jacobian(robot, data, q, "right_tip", h)
    vt = dy.tip_velocity(robot, data, q, v, "right_tip")
    # With the state's own momentum the identity is exact but for round-off: J_star and
    # the drift come out of solves with M_bb, relative error eps cond(M_bb) (cond = 4.9
    # here), on terms of size |J_star theta_dot| + |drift|: 2.8e-16 m/s. Measured: 8.3e-17.
    cond = np.linalg.cond(dy.mass_matrix(robot, data, q)[:3, :3])
    budget = EPS * cond * np.abs([*(J_star @ v[3:]), *drift]).sum()
    assert np.abs(J_star @ v[3:] + drift - vt).max() <= budget
    assert np.abs(drift).max() > 0.1


# --------------------------------------------------------------------------- errors


def _write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _paper_urdf():
    return dy.data_path("urdf", "dual_arm_free_flyer.urdf").read_text()


def test_root_not_planar_is_named(tmp_path):
    # A floating root is read as one (a robot in space), unless the caller asks for a plane.
    path = _write(tmp_path, _paper_urdf().replace('type="planar"', 'type="floating"'))
    assert ffdock.load_robot(path).root == "floating"
    with pytest.raises(
        ffdock.ModelError, match=r"robot\.urdf: root joint 'base_joint' is JointModelFreeFlyer"
    ):
        ffdock.load_robot(path, root="planar")
    # Any other root: the default expects a planar one and names what it found.
    path = _write(tmp_path, _paper_urdf().replace('type="planar"', 'type="continuous"'))
    with pytest.raises(
        ffdock.ModelError, match=r"robot\.urdf: root joint 'base_joint' is JointModelRUBZ"
    ):
        ffdock.load_robot(path)


def test_missing_tip_is_named(tmp_path):
    path = _write(tmp_path, _paper_urdf().replace('left_tip"', 'left_hand"'))
    with pytest.raises(
        ffdock.ModelError, match=r"robot\.urdf: has no frame named 'left_tip'"
    ) as info:
        ffdock.load_robot(path, tips=("right_tip", "left_tip"))
    assert isinstance(info.value, ValueError)
    # Without tips, the arms are the tree's leaves in the file's order, whatever their names.
    assert ffdock.load_robot(path).tips == ("right_tip", "left_hand")


def test_missing_file_and_bad_xml(tmp_path):
    with pytest.raises(ffdock.ModelError, match="no such file"):
        ffdock.load_robot(tmp_path / "absent.urdf")
    with pytest.raises(ffdock.ModelError, match="not well-formed XML"):
        ffdock.load_robot(_write(tmp_path, "<robot><link></robot>"))


def test_bad_mass_and_short_arm(tmp_path):
    bad_mass = _paper_urdf().replace('<mass value="11.76"/>', '<mass value="-1"/>', 1)
    with pytest.raises(ffdock.ModelError, match=r"link 'right_forearm': mass is -1"):
        ffdock.load_robot(_write(tmp_path, bad_mass))
    bad_inertia = _paper_urdf().replace('izz="40"', 'izz="0"')
    with pytest.raises(ffdock.ModelError, match=r"link 'base': inertia izz is 0"):
        ffdock.load_robot(_write(tmp_path, bad_inertia))
    # A one-joint right arm: hang the right tip on the upper arm.
    short = _paper_urdf().replace(
        '<parent link="right_forearm"/>\n    <child link="right_tip"/>',
        '<parent link="right_upper_arm"/>\n    <child link="right_tip"/>',
    )
    with pytest.raises(ffdock.ModelError, match=r"arm 'right_tip': has 1 joint"):
        ffdock.load_robot(_write(tmp_path, short))


SHIPPED_URDFS = {  # every robot ffdock ships, with its tips and root
    "dual_arm_free_flyer.urdf": ({}, "planar"),
    "dual_arm_free_flyer_wheel.urdf": ({"tips": ("right_tip", "left_tip")}, "planar"),
    "tri_arm_free_flyer.urdf": ({}, "planar"),
    "two_slider_space_robot.urdf": ({}, "planar"),
    "one_dof_space_robot.urdf": ({}, "prismatic"),
}


@pytest.mark.parametrize("name", sorted(SHIPPED_URDFS))
def test_shipped_inertias_are_rigid_bodies(name):
    """Every shipped body obeys the triangle inequality of a rigid body's principal moments:
    ``A + B - C = 2 int z^2 dm >= 0`` for C the largest (typed here as the sums of the
    moments, the URDF's diagonal tensors being principal already), and loads."""
    kwargs, root = SHIPPED_URDFS[name]
    robot = ffdock.load_robot(dy.data_path("urdf", name), root=root, **kwargs)
    for j in range(1, robot.model.njoints):
        d = np.diag(robot.model.inertias[j].inertia)  # each shipped tensor is diagonal
        assert np.allclose(robot.model.inertias[j].inertia, np.diag(d), rtol=0, atol=0)
        assert d.min() > 0 and d.sum() - 2 * d.max() >= -1e-12 * d.sum(), (name, j, d)


def test_unphysical_inertia_refused(tmp_path):
    # The old three-arm base, (1, 1, 20): 1 + 1 < 20 breaks the triangle inequality.
    text = dy.data_path("urdf", "tri_arm_free_flyer.urdf").read_text()
    old = '<inertia ixx="10.0" ixy="0" ixz="0" iyy="10.0" iyz="0" izz="20.0"/>'
    assert old in text
    bad = text.replace(old, old.replace('"10.0"', '"1.0"'))
    with pytest.raises(
        ffdock.ModelError,
        match=r"robot\.urdf: link 'base': principal moments 1, 1, 20 kg m\^2; expected a rigid",
    ):
        ffdock.load_robot(_write(tmp_path, bad))
    # The limit itself, a thin disc (A + B = C), passes; C 1e-6 of it above is refused.
    ffdock.load_robot(_write(tmp_path, text))
    short = text.replace(old, old.replace('izz="20.0"', 'izz="20.00002"'))
    with pytest.raises(ffdock.ModelError, match=r"link 'base': principal moments 10, 10, 20"):
        ffdock.load_robot(_write(tmp_path, short))
    # Not positive definite: ixy = 0.3 on the forearm's (0.001, 0.0929, 0.0929) gives a
    # negative moment (0.001 * 0.0929 - 0.3^2 < 0); the message names the link.
    paper = _paper_urdf()
    fore = '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0929"'
    assert fore in paper
    with pytest.raises(ffdock.ModelError, match=r"link 'right_forearm': principal moments -0\.2"):
        ffdock.load_robot(
            _write(tmp_path, paper.replace(fore, fore.replace('ixy="0"', 'ixy="0.3"'), 1))
        )


def test_continuous_joint_refused(tmp_path):
    text = _paper_urdf().replace(
        'name="right_elbow" type="revolute"', 'name="right_elbow" type="continuous"'
    )
    with pytest.raises(ffdock.ModelError, match=r"joint 'right_elbow': is JointModelRUBZ"):
        ffdock.load_robot(_write(tmp_path, text))


def test_model_stays_reachable_and_summary(robot):
    assert robot.model.nq == 8 and robot.model.nv == 7
    assert set(robot.joint_names) == {
        "right_shoulder",
        "right_elbow",
        "left_shoulder",
        "left_elbow",
    }
    assert "254.9 kg" in robot.summary()


def test_a_free_floating_robot_without_control_or_contact_conserves_its_kinetic_energy(robot):
    # No torque, no external force: the robot's kinetic energy v^T M v / 2 (M by CRBA here,
    # an independent path from the ABA that integrates it) is a constant of the motion.
    rng = np.random.default_rng(12)
    data, nv = robot.data(), robot.nv
    qm0 = QM0
    v0 = rng.normal(size=nv) * 0.5
    rtol = 1e-10

    def rhs(t, x):
        qm, v = x[:nv], x[nv:]
        q = dy.configuration(robot, qm)
        accel = dy.forward_dynamics(robot, data, q, v, np.zeros(nv - robot.nb))
        return np.concatenate([dy.configuration_rate(robot, qm, v), accel])

    sol = solve_ivp(rhs, (0, 2.0), np.concatenate([qm0, v0]), method="DOP853", rtol=rtol,
                    atol=rtol * 1e-2, dense_output=True)  # fmt: skip
    assert sol.success

    def kinetic(x):
        q, v = dy.configuration(robot, x[:nv]), x[nv:]
        return 0.5 * v @ dy.mass_matrix(robot, data, q) @ v

    energy = np.array([kinetic(sol.sol(t)) for t in np.linspace(0, 2.0, 41)])
    # DOP853 keeps the state within a few rtol over the run; the energy is quadratic in v,
    # so its relative error is about twice the velocities': 20 rtol of the energy.
    assert np.abs(energy - energy[0]).max() <= 20 * rtol * energy[0]
    # Not vacuous: the joints and the base really move (energy passes between them).
    assert np.ptp(sol.y[nv + robot.nb :], axis=1).max() > 0.1
