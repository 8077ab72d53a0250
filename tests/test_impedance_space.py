"""ffdock.impedance in space: the impedance law and its six-DOF virtual foundation for arms of
three translations on a free-flying base (``urdf/dual_arm_free_flyer_3d.urdf``).

Against independent references: the effort law ``u = M_c e_dot + R_c e + K_c z`` with
``e_dot`` by central differences along the flow (which checks the closed loop's ``M_c e_dot``
term, the foundation lever's rate included), the foundation's equations with its Jacobian
``J_f = [I | -[rho_f]x]`` typed here, the rotation vector's rate against Pinocchio's
``exp3``, Newton-Euler (Pinocchio's RNEA) for the robot's rows, and along an integrated run
the conservation of the momentum and the controller's energy balance.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import ffdock
from ffdock import dynamics as dy
from ffdock import impedance as imp
from ffdock.dynamics import data_path

JOINTS = {"shoulder_yaw": 44.9, "shoulder_pitch": 15.0, "elbow": -35.18741555943875}  # deg


@pytest.fixture(scope="module")
def robot():
    return dy.load_robot(data_path("urdf", "dual_arm_free_flyer_3d.urdf"))


def q_start(robot):
    joints = {f"{arm}_{j}": np.radians(a) for arm in ("right", "left") for j, a in JOINTS.items()}
    return dy.q_from_paper(robot, (0.0, 0.0, 0.0), joints)


def random_state(loop, rng):
    """A closed-loop state with every block moving: the base tilted and turning, the
    foundations displaced and rotating, the integrals non-zero."""
    x = np.zeros(loop.size)
    x[: loop.nv] = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3),
                                   rng.uniform(-np.pi, np.pi, loop.nv - 6)])  # fmt: skip
    x[loop.nv :] = rng.normal(size=loop.size - loop.nv) * 0.3
    return x


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def test_a_free_flyer_with_three_joint_arms_is_controlled_in_three_translations(robot):
    assert robot.root == "floating" and robot.task_dim == 3 and robot.nb == 6
    loop = imp.ClosedLoop(robot, imp.ControllerParams(), imp.FoundationParams())
    assert loop.nf == 6 and loop.d == 3
    names = imp.ControllerParams().arm_states(3)
    assert names[:6] == tuple(f"q_f_{a}" for a in imp.FOUNDATION_AXES[3])
    assert names[12:15] == ("z_x", "z_y", "z_z")


@pytest.mark.parametrize("alpha", [1.0, 0.3])
def test_effort_is_the_impedance_law_of_the_error_in_space(robot, alpha):
    # As in the plane (tests/test_impedance.py): e_dot along the flow by central differences
    # of e(x +- h dx, v_ref +- h a_ref). Every term of M_c e_dot is checked: the tips'
    # Jacobian rates, the alpha split, the turning lever of the foundation (omega_f x
    # (omega_f x rho_f) + omega_f x R_f R_b^T w) and the rotation vectors' rates.
    rng = np.random.default_rng(20261224 + int(10 * alpha))
    ctrl = imp.ControllerParams(alpha=alpha)
    normals = [(1.0, 0.0, 0.0), (0.6, 0.0, 0.8)]
    loop = imp.ClosedLoop(robot, ctrl, imp.FoundationParams(), normals=normals)
    gammas, h = [0.6, 0.1], 1e-6

    def diag_at(x, v_ref, a_ref):
        loop.kinematics(x)
        return loop.derivative(x, v_ref, a_ref, gammas, diagnostics=True)

    for _ in range(5):
        x = random_state(loop, rng)
        v_ref, a_ref = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
        dx, diag = diag_at(x, v_ref, a_ref)
        e_plus = diag_at(x + h * dx, v_ref + h * a_ref, a_ref)[1]["e"]
        e_minus = diag_at(x - h * dx, v_ref - h * a_ref, a_ref)[1]["e"]
        e_dot = (e_plus - e_minus) / (2 * h)
        z = np.array([x[sl[2]] for sl in loop.arm_slices])
        u_ref = ctrl.M_c * e_dot + ctrl.R_c * diag["e"] + ctrl.K_c * z
        # The plane's budget: truncation h^2 |e'''| and round-off eps |e| / h, ~1e-10 m/s^2
        # times M_c = 1 kg, against u of O(100) N.
        np.testing.assert_allclose(diag["u"], u_ref, atol=1e-8 + 1e-11 * np.abs(diag["u"]).max())


def test_the_foundation_obeys_its_equations_with_the_lever_typed_here(robot):
    # M_F [v_f_dot; omega_f_dot] = beta J_f^T u - K_F q_f - R_F q_f_dot, J_f = [I | -[rho_f]x],
    # rho_f = R_f R_b^T (p_tip - p_base); e = v_ref - v_m - (1 - gamma) n n^T J_f q_f_dot.
    rng = np.random.default_rng(20261225)
    ctrl, found = imp.ControllerParams(), imp.FoundationParams()
    normals = [(1.0, 0.0, 0.0), (0.0, 0.6, 0.8)]
    loop = imp.ClosedLoop(robot, ctrl, found, normals=normals)
    data, nv = robot.data(), robot.nv
    gammas = [0.4, -0.5]
    for _ in range(5):
        x = random_state(loop, rng)
        v_ref = rng.normal(size=(2, 3))
        pos, vel = loop.kinematics(x)
        dx, diag = loop.derivative(x, v_ref, np.zeros((2, 3)), gammas, diagnostics=True)
        q, v = loop.configuration(x), x[nv : 2 * nv]
        pin.forwardKinematics(robot.model, data, q, v)
        R_b, p_b = data.oMi[1].rotation, data.oMi[1].translation
        for k in range(2):
            sq, sqd, _ = loop.arm_slices[k]
            qf, qfd = x[sq], x[sqd]
            R_f = pin.exp3(qf[3:])
            rho_f = R_f @ R_b.T @ (pos[k] - p_b)
            Jf = np.hstack([np.eye(3), -skew(rho_f)])
            n = np.asarray(normals[k]) / np.linalg.norm(normals[k])
            J = dy.tip_jacobian(robot, data, q, k, world=False)
            v_m = J @ v  # alpha = 1: the measured tip velocity is the tip's own
            e_ref = v_ref[k] - v_m - (1 - gammas[k]) * n * (n @ (Jf @ qfd))
            np.testing.assert_allclose(diag["e"][k], e_ref, atol=1e-12)  # O(1), round-off
            mf = np.array([found.M_f] * 3 + [found.I_f] * 3)
            qfdd = (ctrl.beta * Jf.T @ diag["u"][k] - found.K_f * qf - found.R_f * qfd) / mf
            scale = np.abs(ctrl.beta * Jf.T @ diag["u"][k]).max() + found.K_f * np.abs(qf).max()
            np.testing.assert_allclose(dx[sqd], qfdd, atol=1e-12 * scale)
            # The rotation vector turns at the foundation's world angular velocity:
            # exp3(theta + h theta_dot) = exp3(h omega_f) exp3(theta) to O(h^2).
            h = 1e-7
            ahead = pin.exp3(qf[3:] + h * dx[sq][3:])
            np.testing.assert_allclose(ahead, pin.exp3(h * qfd[3:]) @ R_f, atol=1e-12)
            np.testing.assert_allclose(dx[sq][:3], qfd[:3], rtol=0, atol=0)


def test_the_robot_obeys_newton_euler_with_the_controller_torques_in_space(robot):
    rng = np.random.default_rng(20261226)
    loop = imp.ClosedLoop(robot, imp.ControllerParams(), imp.FoundationParams())
    data, nv = robot.data(), robot.nv
    for _ in range(5):
        x = random_state(loop, rng)
        tips = rng.normal(size=(2, 3)) * 10
        loop.kinematics(x)
        dx, diag = loop.derivative(
            x, rng.normal(size=(2, 3)), np.zeros((2, 3)), [1.0, 0.4], tips, diagnostics=True
        )
        q, v = loop.configuration(x), x[nv : 2 * nv]
        lhs = pin.rnea(robot.model, data, q, v, dx[nv : 2 * nv])
        rhs = diag["tau"] + dy.tip_forces_to_generalized(robot, data, q, tips)
        np.testing.assert_array_equal(diag["tau"][:6], 0.0)  # the base is unactuated
        # As in the plane: a dense solve with cond(M) ~ 1e4.
        np.testing.assert_allclose(lhs, rhs, atol=1e-9 * np.abs(rhs).max())


def test_tracking_in_space_conserves_momentum_and_closes_the_controllers_books(robot):
    # Constant reference tip velocities (towards the shoulders and up), no contact, from rest:
    # the actuators are internal forces, so p and L stay zero; the controller's books close.
    loop = imp.ClosedLoop(robot, imp.ControllerParams(), imp.FoundationParams())
    x0 = loop.initial_state(q_start(robot))
    v_ref = np.array([[-0.02, -0.01, 0.01], [0.02, -0.01, -0.01]])
    a_ref, gammas, rtol, t_end = np.zeros((2, 3)), (0.5, 0.0), 1e-10, 1.0

    def rhs(_t, x):
        loop.kinematics(x)
        return loop.derivative(x, v_ref, a_ref, gammas)

    sol = solve_ivp(rhs, (0, t_end), x0, method="DOP853", rtol=rtol, atol=1e-12, dense_output=True)
    assert sol.success
    data, nv = robot.data(), robot.nv
    moments, scale = [], 0.0
    for t in np.linspace(0, t_end, 21):
        x = sol.sol(t)
        q, v = loop.configuration(x), x[nv : 2 * nv]
        p, L = dy.momentum(robot, data, q, v)
        moments.append(np.concatenate([p, L]))
        scale = max(scale, 200.0 * np.abs(v[:3]).max() + 40.0 * np.abs(v[3:6]).max())
    assert scale > 1e-2  # the base really moved and turned (in all its axes: below)
    assert np.abs(sol.y[3:6, -1]).min() > 1e-6
    # As in the plane: 10 rtol, DOP853's global error on a linear function of the state
    assert np.abs(moments).max() <= 10 * rtol * scale

    # The controller domain's books close (ffdock.impedance's books and signs): stored -
    # stored(0) = reference - measurement + drive - feedback + law - dissipated.
    def stored_at(x):
        loop.kinematics(x)
        return loop.derivative(x, v_ref, a_ref, gammas, diagnostics=True)[1]["stored"].sum()

    x = sol.y[:, -1]
    books = np.array([x[sl] for sl in loop.book_slices]).sum(axis=0)  # W_actuator .. D_foundation
    _, ref, meas, drive, feedback, law, d_c, d_f = books
    balance = stored_at(x) - stored_at(x0) - (ref - meas + drive - feedback + law) + d_c + d_f
    # 1e-8 of the largest book: the books are integrated at rtol 1e-10 along a 1 s run
    assert abs(balance) <= 1e-8 * np.abs(books).max()
    assert ffdock.dynamics.recentre(robot, x[:nv].copy()) is False  # the base turned < pi
