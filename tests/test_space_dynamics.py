"""The free-flying root's kinematics and dynamics against independent references.

- ``ffdock._rotation`` (Rodrigues' matrix, the quaternion, the rate ``J_r(theta)^-1 omega`` and
  the heading) against Pinocchio's ``exp3``, ``Jlog3`` and ``Jexp3``, and at tiny angles, where
  its series branches act, against the closed forms typed here;
- ``configuration_rate`` against central differences of Pinocchio's ``difference``, and the
  maps between ``qm``, ``q``, ``v`` and ``xi`` against each other;
- the 3-D momentum against its sum over the bodies, typed here;
- the 3-D Generalized Jacobian against central differences of the tips along motions that keep
  a momentum nonzero in all six components;
- no gravity in orbit; a two-joint arm out of the base's plane refused with one line (it would
  move in three translations).

All on the paper's robot on a floating root, at seeded random states (about 2 s, most of it
the one command line).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ffdock
from ffdock import _rotation as rot
from ffdock import dynamics as dy
from ffdock.dynamics import data_path
from ffdock.errors import ModelError

EPS = np.finfo(float).eps
FLOATING = data_path("urdf", "dual_arm_free_flyer_floating.urdf")
REACH = 0.12 + 0.4 + 0.3  # Table II: the base's radius and one arm's two links, m
MASS = 200.0 + 2 * (15.68 + 11.76)  # Table II: the vehicle and two arms of two links, kg


@pytest.fixture(scope="module")
def robot():
    return dy.load_robot(FLOATING)


def _direction(rng) -> np.ndarray:
    u = rng.normal(size=3)
    return u / np.linalg.norm(u)


def _nonzero(rng, n: int, scale: float = 1.0) -> np.ndarray:
    """``n`` random entries of either sign, each of size within [0.5, 1.5] ``scale``."""
    return rng.choice([-1.0, 1.0], n) * rng.uniform(0.5, 1.5, n) * scale


def _state(robot, rng, angle: float, place: float = 1.0) -> np.ndarray:
    """``qm``: the base at a random place, turned by ``angle`` about a random axis, random joints."""
    return np.concatenate(
        [rng.normal(size=3) * place, angle * _direction(rng), rng.uniform(-2.0, 2.0, robot.nv - 6)]
    )


# --------------------------------------------------------------------------- closed forms


def _skew(t: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])


def _matrix(th: np.ndarray) -> np.ndarray:
    """Rodrigues: ``I + sin a / a K + (1 - cos a) / a^2 K^2``, with 1 - cos a = 2 sin^2(a/2)."""
    a, K = np.linalg.norm(th), _skew(th)
    return np.eye(3) + math.sin(a) / a * K + 2.0 * math.sin(a / 2) ** 2 / a**2 * K @ K


def _quaternion(th: np.ndarray) -> np.ndarray:
    """``(sin(a/2) theta / a, cos(a/2))``, Pinocchio's order (x, y, z, w)."""
    a = np.linalg.norm(th)
    return np.array([*(math.sin(a / 2) / a * th), math.cos(a / 2)])


def _c(a: float) -> float:
    return 1.0 / a**2 - (1.0 + math.cos(a)) / (2.0 * a * math.sin(a))


def _rate(th: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``J_r^-1(theta) w = w + theta x w / 2 + c(a) theta x (theta x w)``."""
    return w + np.cross(th, w) / 2 + _c(np.linalg.norm(th)) * np.cross(th, np.cross(th, w))


def _rate_budget(th: np.ndarray, w: np.ndarray) -> float:
    """Round-off of the rate: 8 eps on the sum of its three terms' sizes, both codes together."""
    a = np.linalg.norm(th)
    return 8 * EPS * (1.0 + a / 2 + abs(_c(a)) * a**2) * np.linalg.norm(w)


# --------------------------------------------------------------------------- _rotation


def test_rotation_maps_are_pinocchios():
    rng = np.random.default_rng(1)
    # Rotation vectors up to 2 pi (within a piece the state may pass pi), away from pi, where
    # the quaternion's w changes sign, and from 2 pi, where J_r is singular
    angles = [*rng.uniform(1e-3, np.pi - 0.1, 100), *rng.uniform(np.pi + 0.1, 5.0, 100)]
    for a in angles:
        th, w = a * _direction(rng), rng.normal(size=3)
        R = pin.exp3(th)
        # each entry sums terms of size at most 3 (|A theta_i| <= 1, B theta_i theta_j <= 2),
        # each to 2 eps in either code
        assert np.abs(rot.rotation_matrix(th) - R).max() <= 12 * EPS
        # Pinocchio's quaternion of R has either sign; the rotation vector's has w = cos(a/2)
        ref = pin.Quaternion(R).coeffs().copy()
        ref *= np.sign(ref[3] * math.cos(a / 2))
        assert np.abs(rot.quaternion(th) - ref).max() <= 4 * EPS  # entries of size <= 1
        if a < 3.0:  # Jlog3 reads theta back from R: log3 loses digits as a -> pi
            ref = pin.Jlog3(R) @ w
        elif a > np.pi:  # beyond pi log3 returns the other rotation vector: invert Jexp3
            ref = np.linalg.solve(pin.Jexp3(th), w)
        else:
            continue
        # times cond(J_r): the reference's solve, or log3's reading of theta from R
        tol = _rate_budget(th, w) * np.linalg.cond(pin.Jexp3(th))
        assert np.abs(rot.rate(th, w) - ref).max() <= tol


# The series branches: the matrix's and the quaternion's below 1e-8, the rate's below 1e-2,
# each side of each threshold
TINY = [1e-12, 1e-9, 1e-5, *(t * (1 + d) for t in (1e-8, 1e-2) for d in (-1e-6, 1e-6))]


@pytest.mark.parametrize("a", TINY)
def test_rotation_maps_at_tiny_angles_are_the_closed_forms(a):
    rng = np.random.default_rng(2)
    th, w = a * _direction(rng), rng.normal(size=3)
    # Every entry to a few eps of itself (the off-diagonal ones are of size a): the first-order
    # terms must be exact, not merely small
    R = _matrix(th)
    assert np.all(np.abs(rot.rotation_matrix(th) - R) <= 4 * EPS * np.abs(R))
    q = _quaternion(th)
    assert np.all(np.abs(rot.quaternion(th) - q) <= 4 * EPS * np.abs(q))
    # The closed form's cancellation in c(a) (eps / a^2) is multiplied by a^2: the reference
    # holds to eps |w| at any a; at 1e-2 a series off by 1e-9 of c would show (the a^2 / 720
    # term is 1.7e-6 of c there)
    assert np.abs(rot.rate(th, w) - _rate(th, w)).max() <= _rate_budget(th, w)


def test_the_heading_of_a_turn_about_z_is_its_angle_in_minus_pi_to_pi():
    rng = np.random.default_rng(3)
    for phi in rng.uniform(-3 * np.pi, 3 * np.pi, 200):
        wrapped = phi - 2 * np.pi * round(phi / (2 * np.pi))
        assert abs(rot.heading([0.0, 0.0, phi]) - wrapped) <= 4 * EPS * max(1.0, abs(phi))
    # The double np.pi is below pi: +-np.pi are both inside (-pi, pi], each its own heading
    assert rot.heading([0.0, 0.0, np.pi]) == np.pi and rot.heading([0.0, 0.0, -np.pi]) == -np.pi
    assert rot.heading([0.0, 0.0, 2 * np.pi]) == pytest.approx(0.0, abs=4 * EPS)


# --------------------------------------------------------------------------- coordinates


def test_configuration_rate_is_pinocchios_difference_along_the_line(robot):
    """``qm(t) = qm + t rate``: ``difference(q(-h), q(h)) / 2h`` is the twist ``v`` at t = 0 to
    O(h^2): the truncation is h^2 v'' / 6, v'' of size ``|rate|^3`` (the maps' second
    derivatives are of order one), the tolerance; the round-off, eps |q| / h = 1e-11, is far
    below it. A wrong rate would leave an error that does not fall with h; this one falls 100x
    from 10 h to h (within 10 %: the round-off is 1e-3 of it)."""
    rng, h = np.random.default_rng(4), 1e-4
    for a in (0.3, 1.5, 2.9, 3.5, 4.2, 5.0):  # both sides of pi: the state's theta may pass it
        qm, v = _state(robot, rng, a), rng.normal(size=robot.nv)
        rate = dy.configuration_rate(robot, qm, v)
        errors = []
        for step in (10 * h, h):
            ends = (
                dy.configuration(robot, qm - step * rate),
                dy.configuration(robot, qm + step * rate),
            )
            errors.append(np.abs(pin.difference(robot.model, *ends) / (2 * step) - v).max())
        assert errors[1] <= h**2 * np.linalg.norm(rate) ** 3 / 6
        assert 90 <= errors[0] / errors[1] <= 110


def test_the_velocity_maps_are_inverses_and_give_the_tips_velocity(robot):
    rng = np.random.default_rng(5)
    for a in rng.uniform(0.0, 3.0, 20):  # velocity_map reads theta back from q: |theta| < pi
        qm, v = _state(robot, rng, a), rng.normal(size=robot.nv)
        q, xi = dy.configuration(robot, qm), dy.configuration_rate(robot, qm, v)
        T = dy.velocity_map(robot, q)
        # log3's round-off grows as eps / (pi - a), 7 eps at a = 3, and J_r's norm is <= 1.5
        tol = 16 * EPS * np.abs(v).max()
        assert np.abs(T @ xi - v).max() <= tol
        assert np.abs(dy.v_from_world(robot, q, xi) - v).max() <= tol
        assert np.abs(dy.world_from_v(robot, q, v) - xi).max() <= tol
        data = robot.data()
        for tip in robot.tips:
            J = dy.tip_jacobian(robot, data, q, tip)  # against the world-frame xi
            assert np.abs(J @ xi - dy.tip_velocity(robot, data, q, v, tip)).max() <= tol


def test_minimal_coordinates_invert_the_configuration_and_recentre_keeps_the_rotation(robot):
    rng = np.random.default_rng(6)
    for a in rng.uniform(0.0, np.pi - 1e-6, 50):
        qm = _state(robot, rng, a)
        q = dy.configuration(robot, qm)
        assert np.abs(np.linalg.norm(q[3:7]) - 1.0) <= 2 * EPS
        assert np.abs(dy.minimal_coordinates(robot, q) - qm).max() <= 4 * EPS * np.abs(qm).max()
        assert not dy.recentre(robot, qm.copy())
    # What a piece can leave (below 2 pi), and longer vectors, given from outside
    for a in [
        *rng.uniform(np.pi + 1e-6, 2 * np.pi - 1e-6, 50),
        *rng.uniform(2 * np.pi, 6 * np.pi, 20),
    ]:
        qm = _state(robot, rng, a)
        moved = qm.copy()
        assert dy.recentre(robot, moved)
        assert np.linalg.norm(moved[3:6]) <= np.pi
        # The same rotation: theta shorter by 2 pi k, its quaternion (-1)^k q; the angles to
        # eps a (a's own round-off, and the argument's of the typed sines)
        k, tol = round(a / (2 * np.pi)), 4 * EPS * a
        assert np.linalg.norm(moved[3:6]) == pytest.approx(abs(a - 2 * np.pi * k), abs=tol)
        assert np.abs(_quaternion(moved[3:6]) - (-1) ** k * _quaternion(qm[3:6])).max() <= tol
        assert np.array_equal(np.delete(moved, [3, 4, 5]), np.delete(qm, [3, 4, 5]))


# --------------------------------------------------------------------------- momentum


def _momentum_sum(model, data, q, v):
    """``(p, L about the origin)``: the sum over bodies of ``m v_c`` and ``I_c w + c x m v_c``,
    from each body's placement, inertia and local velocity; and the sum of the terms' sizes."""
    pin.forwardKinematics(model, data, q, v)
    p, L, size = np.zeros(3), np.zeros(3), 0.0
    for j in range(1, model.njoints):
        body, R, r = model.inertias[j], data.oMi[j].rotation, data.oMi[j].translation
        nu, w = data.v[j].linear, data.v[j].angular  # in the body's frame, at its origin
        c = r + R @ body.lever
        v_c = R @ (nu + np.cross(w, body.lever))
        spin = R @ body.inertia @ w  # I_c w in the world: R I R^T (R w)
        p += body.mass * v_c
        L += spin + np.cross(c, body.mass * v_c)
        size += body.mass * np.linalg.norm(v_c) * (1.0 + np.linalg.norm(c)) + np.linalg.norm(spin)
    return p, L, size


def test_the_momentum_in_space_is_the_sum_over_the_bodies(robot):
    rng = np.random.default_rng(7)
    qm = _state(robot, rng, 2.0, place=2.0)  # far from the origin: L's c x m v_c terms count
    v = _nonzero(rng, robot.nv)  # every base component, z, roll and pitch too
    model, data = robot.model, robot.data()
    q = dy.configuration(robot, qm)
    p_ref, L_ref, size = _momentum_sum(model, data, q, v)
    assert sum(body.mass for body in model.inertias) == pytest.approx(MASS, rel=1e-15)
    p, L = dy.momentum(robot, robot.data(), q, v)
    tol = 4 * EPS * size  # a dozen terms, each rounded to eps of its size, in either sum
    assert np.abs(p - p_ref).max() <= tol and np.abs(L - L_ref).max() <= tol
    assert min(np.abs(p_ref).min(), np.abs(L_ref).min()) > 1e6 * tol  # no component vanishes


# --------------------------------------------------------------------------- Generalized Jacobian


def test_the_generalized_jacobian_predicts_the_tips_along_momentum_conserving_motions(robot):
    """From q0 with momentum (p, L), the joints at rates ``theta_dot`` and the base's twist from
    ``M_bb v_b = h_b - M_bm theta_dot``, ``h_b`` the momentum as the base's generalised one
    (``R^T p``; ``R^T (L - r x p)`` about the base's origin r), typed here. A tip's velocity
    depends only on the motion's tangent, so one ``pin.integrate`` step each way with that
    twist gives its central difference: O(h^2) truncation, h^2 |x'''| / 6 with
    ``|x'''| <= l W^3``, l the arm's reach from the base's centre and W the sum of the base's
    and the joints' angular rates (no link turns faster), the tolerance; the round-off
    eps l / h is 2e-12. The error falls 100x from 10 h to h (within 10 %)."""
    rng, h = np.random.default_rng(8), 1e-4
    model, data = robot.model, robot.data()
    q0 = dy.configuration(robot, _state(robot, rng, 1.2))
    p, L = _nonzero(rng, 3, 5.0), _nonzero(rng, 3, 5.0)  # kg m/s, kg m^2/s
    theta_dot = rng.normal(size=robot.nv - 6) * 0.5
    M = pin.crba(model, data, q0)
    M = np.triu(M) + np.triu(M, 1).T
    pin.forwardKinematics(model, data, q0)
    R, r = data.oMi[1].rotation, data.oMi[1].translation
    h_b = np.concatenate([R.T @ p, R.T @ (L - np.cross(r, p))])
    v0 = np.concatenate([np.linalg.solve(M[:6, :6], h_b - M[:6, 6:] @ theta_dot), theta_dot])
    # The twist carries the momentum asked for (the bodies' sum above: h_b typed right)
    p0, L0, size = _momentum_sum(model, data, q0, v0)
    assert np.abs(np.concatenate([p0 - p, L0 - L])).max() <= 8 * EPS * size
    tol = h**2 / 6 * REACH * (np.linalg.norm(v0[3:6]) + np.abs(theta_dot).sum()) ** 3
    for tip in robot.tips:
        frame = model.getFrameId(tip)

        def position(q, frame=frame):
            pin.framesForwardKinematics(model, data, q)
            return data.oMf[frame].translation[:2].copy()

        J_star, drift = dy.generalized_jacobian(robot, robot.data(), q0, tip, (p, L))
        predicted = J_star @ theta_dot + drift
        assert np.linalg.norm(drift) > 1e-3  # the momentum's share is in the prediction
        errors = []
        for step in (10 * h, h):
            ahead = position(pin.integrate(model, q0, step * v0))
            behind = position(pin.integrate(model, q0, -step * v0))
            errors.append(np.abs((ahead - behind) / (2 * step) - predicted).max())
        assert errors[1] <= tol
        assert 90 <= errors[0] / errors[1] <= 110


# --------------------------------------------------------------------------- orbit


def test_a_robot_in_orbit_at_rest_does_not_fall(robot):
    # Tilted and away from the origin, at rest, no torque: no acceleration. With Pinocchio's
    # default gravity the same robot falls as one body (equivalence): the base at g, seen
    # in its own frame, and no joint moves
    rng = np.random.default_rng(9)
    q = dy.configuration(robot, _state(robot, rng, 1.0))
    zero = np.zeros(robot.nv)
    assert np.array_equal(dy.forward_dynamics(robot, robot.data(), q, zero, zero[6:]), zero)
    heavy = pin.Model(robot.model)
    heavy.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    a = pin.aba(heavy, heavy.createData(), q, zero, zero)
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    assert np.abs(a[:3] - R.T @ heavy.gravity.linear).max() <= 1e-12
    assert np.abs(a[3:]).max() <= 1e-12


# --------------------------------------------------------------------------- refusal


def _tilted(tmp_path: Path) -> Path:
    """The floating paper robot with its right shoulder turning about the base's y axis."""
    text = FLOATING.read_text()
    start = text.index('<joint name="right_shoulder"')
    end = text.index("</joint>", start)
    joint = text[start:end]
    assert joint.count('<axis xyz="0 0 1"/>') == 1
    path = tmp_path / "tilted.urdf"
    path.write_text(text[:start] + joint.replace('"0 0 1"', '"0 1 0"') + text[end:])
    return path


def test_an_arm_out_of_the_base_plane_is_refused_with_one_line(tmp_path):
    path = _tilted(tmp_path)
    with pytest.raises(ModelError) as refused:
        dy.load_robot(path)
    message = str(refused.value)
    assert "\n" not in message
    # It leaves the plane, so it moves in three translations, which two joints cannot
    assert message.startswith(f"{path}: arm 'right_tip'") and "3 translations" in message
    # The command line: exit 2, that line alone on stderr, nothing written
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(ffdock.__file__).resolve().parents[1])}
    argv = ["dock", "paper", "--set", f"robot.urdf={path}", "--out", str(out), "--quiet"]
    proc = subprocess.run(
        [sys.executable, "-m", "ffdock", *argv, "--no-html"],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr == f"ffdock: error: {message}\n"
    assert proc.stdout == "" and not out.exists()
