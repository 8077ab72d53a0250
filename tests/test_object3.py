"""The object as a rigid body in space (:mod:`ffdock._object3`, :mod:`ffdock.body3`) against
independent references.

- A torque-free box (principal moments 1, 2, 3 kg m^2, its principal axes turned in its own
  frame) integrated by scipy's ``solve_ivp`` on the block's rates: its kinetic energy and
  its angular momentum about the world's origin are conserved, its centre moves on a
  straight line, and the intermediate axis's flips come at the half period of the Jacobi
  elliptic solution (Landau and Lifshitz, Mechanics, section 37): ``2 K(k) / rate``; a spin
  about a stable principal axis stays there, its orientation ``exp(t [omega]x) R_0``.
- Newton and Euler typed in: ``m v_dot = F`` and ``I_w omega_dot + omega x I_w omega = tau``
  with ``I_w = R I_b R^T`` under the opposites of the tips' forces and a wrench, for random
  states (the conversion of Pinocchio's body-frame acceleration to the world's is under
  test here); the rotation vector's rate against finite differences of scipy's rotations;
  the momentum and the energy against their formulas.
- The plane as a special case: forces in the x-y plane at points of z = 0 on a plate turning
  about z give the planar :class:`ffdock._grasp.RigidBody`'s accelerations.
- :class:`ffdock.body3.Object3Params`'s errors: one line each, naming the key.

Tolerances: the integrations run at ``rtol = 1e-12`` (the issue's check), with a rotation
vector re-centred below pi at each piece (the chart is singular at 2 pi), and the conserved
quantities are held to 1e-10 relative (they drift by about 1e-11); the flips' times to 1e-8
of the half period (the phase the integration loses over four flips is about 4e-10 of it).
What is algebra (one evaluation) is held to 1e-12 relative: a few hundred round-offs.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation
from scipy.special import ellipk

from ffdock import _grasp, _system
from ffdock.body3 import Object3Params, object3_kinetic_energy, object3_momentum, plate_inertia
from ffdock.errors import InputError

RTOL = ATOL = 1e-12
MOMENTS = np.array([1.0, 2.0, 3.0])  # kg m^2, the box's principal moments
MASS = 5.0  # kg


def _rotation(theta) -> np.ndarray:
    return Rotation.from_rotvec(theta).as_matrix()


@pytest.fixture(scope="module")
def box():
    """The box, its principal axes turned by a seeded random rotation in its own frame."""
    axes = Rotation.random(random_state=np.random.default_rng(3)).as_matrix()
    params = Object3Params(mass=MASS, moments=tuple(MOMENTS), axes=axes)
    return params, params.kernel(), axes


def _integrate(body, x0, t_end, events=None):
    """``solve_ivp`` on the body's rates from ``x0``, re-centring the rotation vector where it
    passes 3 pi / 2 (scipy's rotvec of the same rotation, of norm <= pi); the samples and the
    times of ``events``' crossings."""

    def far(t, x):
        return np.linalg.norm(x[3:6]) - 1.5 * np.pi

    far.terminal = True
    t, x, ts, xs, crossings = 0.0, np.array(x0, dtype=float), [], [], []
    while t < t_end:
        sol = solve_ivp(lambda _, s: body.state_rates(s), (t, t_end), x, method="DOP853",
                        rtol=RTOL, atol=ATOL, events=[far, *([events] if events else [])])  # fmt: skip
        ts.append(sol.t)
        xs.append(sol.y.T)
        if events:
            crossings.extend(sol.t_events[1])
        t, x = sol.t[-1], sol.y[:, -1].copy()
        x[3:6] = Rotation.from_rotvec(x[3:6]).as_rotvec()
    return np.concatenate(ts), np.concatenate(xs), np.array(crossings)


def _half_period(moments, w):
    """The time between two flips of the intermediate axis's rate (``sn`` changes sign every
    ``2 K``), for the principal rates ``w`` (Landau and Lifshitz, section 37)."""
    i1, i2, i3 = moments
    energy, m2 = 0.5 * np.sum(moments * w**2), np.sum((moments * w) ** 2)
    if m2 < 2 * energy * i2:  # about the axis of least inertia: the same with 1 and 3 swapped
        i1, i3 = i3, i1
    rate = np.sqrt((i3 - i2) * (m2 - 2 * energy * i1) / (i1 * i2 * i3))
    k2 = (i2 - i1) * (2 * energy * i3 - m2) / ((i3 - i2) * (m2 - 2 * energy * i1))
    return 2 * ellipk(k2) / rate


@pytest.fixture(scope="module")
def tumbling(box):
    """The box turning near its intermediate axis, drifting: four flips (about 46 s)."""
    _, body, axes = box
    w = np.array([0.1, 1.0, 0.1])  # rad/s, along the principal axes
    theta0 = Rotation.random(random_state=np.random.default_rng(4)).as_rotvec()
    x0 = np.concatenate(
        [[0.3, -0.2, 0.1], theta0, [0.02, -0.01, 0.03], _rotation(theta0) @ axes @ w]
    )

    def flip(t, x):  # the rate about the intermediate axis, scipy's rotation
        return axes[:, 1] @ (_rotation(x[3:6]).T @ x[9:12])

    half = _half_period(MOMENTS, w)
    t, xs, crossings = _integrate(body, x0, 4.5 * half, events=flip)
    return x0, t, xs, crossings, half


def test_torque_free_box_conserves_energy_and_angular_momentum(box, tumbling):
    """Euler's torque-free body: the kinetic energy and the angular momentum about the
    world's origin stay within 1e-10 of their start; the centre moves as ``p0 + v0 t``."""
    _, body, _ = box
    x0, t, xs, _, _ = tumbling
    energy, momentum = object3_kinetic_energy(body, xs), object3_momentum(body, xs)
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-10
    drift = np.linalg.norm(momentum - momentum[0], axis=1)
    assert drift.max() < 1e-10 * np.linalg.norm(momentum[0, 3:])
    np.testing.assert_allclose(xs[:, :3], x0[:3] + np.outer(t, x0[6:9]), rtol=0, atol=1e-12)
    assert np.linalg.norm(xs[:, 3:6], axis=1).max() > np.pi  # the chart was re-centred


def test_intermediate_axis_flips_at_the_elliptic_half_period(tumbling):
    """The Dzhanibekov effect: the rate about the intermediate axis changes sign every
    ``2 K(k) / rate`` (Jacobi's ``sn``), here 11.5 s, four times."""
    *_, crossings, half = tumbling
    assert len(crossings) == 4
    np.testing.assert_allclose(np.diff(crossings), half, rtol=1e-8)


@pytest.mark.parametrize("axis", [0, 2])
def test_spin_about_a_stable_principal_axis_stays_there(box, axis):
    """A spin about the axis of least or of most inertia keeps its angular velocity, and the
    orientation is ``exp(t [omega]x) R_0`` (the rotation about a fixed axis), over 20 s."""
    _, body, axes = box
    theta0 = np.array([0.3, -0.5, 0.2])
    omega = 0.8 * _rotation(theta0) @ axes[:, axis]
    x0 = np.concatenate([np.zeros(6), [0.1, 0.0, 0.0], omega])
    x0[3:6] = theta0
    t, xs, _ = _integrate(body, x0, 20.0)
    np.testing.assert_allclose(xs[:, 9:12], np.tile(omega, (len(t), 1)), rtol=0, atol=1e-10)
    for ti, x in zip(t, xs, strict=True):
        expected = Rotation.from_rotvec(ti * omega) * Rotation.from_rotvec(theta0)
        assert (Rotation.from_rotvec(x[3:6]) * expected.inv()).magnitude() < 1e-10


@pytest.fixture(scope="module")
def random_cases(box):
    """Seeded random states, two tips' points and forces, and wrenches."""
    rng = np.random.default_rng(30)
    cases = []
    for _ in range(20):
        x = np.concatenate([rng.normal(size=3), rng.uniform(-1, 1, 3) * 2.5, rng.normal(size=6)])
        cases.append((x, x[:3] + 0.3 * rng.normal(size=(2, 3)), 20 * rng.normal(size=(2, 3)),
                      rng.normal(size=6)))  # fmt: skip
    return cases


def _bound_block(body, n_arms=2, start=5):
    """The block bound as a kernel would bind it: its state at ``start`` of a longer state,
    its ports' signals one after another in the order of PORTS."""
    block = _system.ObjectBlock(body, n_arms)
    widths = [w * (n_arms if per_arm else 1) for *_, w, per_arm in block.PORTS]
    at = np.concatenate([[0], np.cumsum(widths)[:-1]])
    signals = np.zeros(sum(widths))
    block.bind(arm=-1, state=start, mode=0, guard=0, output=0, at=at, signals=signals)
    return block, signals


def test_newton_euler_typed_in(box, random_cases):
    """The block's rates under the opposites of the tips' forces and a wrench (force at the
    centre, torque; world): ``m v_dot = F_ext - sum f_k`` and ``I_w omega_dot = tau_ext +
    sum (r_k - p) x (-f_k) - omega x I_w omega``, ``I_w = R I_b R^T``, and
    ``p_dot = v``; read from its ports as a kernel would."""
    params, body, _ = box
    block, signals = _bound_block(body)
    off = {name: block.offset(name) for *_, name, _, _ in block.PORTS}
    for x, points, forces, wrench in random_cases:
        force = wrench[:3] - forces.sum(axis=0)
        torque = wrench[3:] + np.cross(points - x[:3], -forces).sum(axis=0)
        R = _rotation(x[3:6])
        inertia = R @ params.tensor() @ R.T
        w = x[9:12]
        omega_dot = np.linalg.solve(inertia, torque - np.cross(w, inertia @ w))
        state = np.concatenate([np.zeros(5), x, np.zeros(3)])
        signals[:] = 0.0
        signals[off["contact.force"] : off["contact.force"] + 6] = forces.ravel()
        signals[off["tip.pos"] : off["tip.pos"] + 6] = points.ravel()
        signals[off["object.wrench"] : off["object.wrench"] + 6] = wrench
        rates = block.run(state, signals)
        assert not rates[:5].any() and not rates[17:].any()
        np.testing.assert_array_equal(signals[off["object.state"] : off["object.state"] + 12], x)
        acc = signals[off["object.acc"] : off["object.acc"] + 6]
        np.testing.assert_array_equal(acc, rates[11:17])
        np.testing.assert_array_equal(rates[5:8], x[6:9])
        np.testing.assert_allclose(
            acc[:3], force / MASS, rtol=1e-12, atol=1e-12 * np.abs(force).max()
        )
        np.testing.assert_allclose(
            acc[3:], omega_dot, rtol=1e-12, atol=1e-12 * np.abs(omega_dot).max()
        )
        np.testing.assert_array_equal(body.accelerate(x, points, forces, wrench), acc)


def test_the_tabulated_aba_is_pinocchios(box):
    """The block's accelerations, tabulated once from Pinocchio's ``aba`` (a free body's
    are linear in the wrench and quadratic in the twist), against ``pin.aba`` called on the
    body at random states and wrenches: to round-off (1e-13 of the largest acceleration,
    the tabulation's sums of some 40 products of numbers of order one)."""
    params, body, _ = box
    rng = np.random.default_rng(20261224)
    for _ in range(20):
        x = np.concatenate([rng.normal(size=3), rng.uniform(-3, 3, 3), rng.normal(size=6) * 2])
        wrench_b = rng.normal(size=6) * 5  # body frame, at the joint
        R = _rotation(x[3:6])
        wrench_w = np.concatenate([R @ wrench_b[:3], R @ wrench_b[3:]])  # world, at the centre
        direct = body.aba(x, wrench_b)  # Pinocchio's, body-frame coordinates' rates
        v_b, w_b = R.T @ x[6:9], R.T @ x[9:12]
        rates = body.state_rates(x, wrench=wrench_w)
        tabulated = np.concatenate(
            [R.T @ rates[6:9] - np.cross(w_b, v_b), R.T @ rates[9:12]]
        )  # the world's accelerations turned back into aba's coordinates
        scale = np.abs(direct).max()
        np.testing.assert_allclose(tabulated, direct, rtol=0, atol=1e-13 * scale)


def test_rotation_vector_rate_against_finite_differences(box, random_cases):
    """``theta_dot`` is the rotation vector's rate under the world's ``omega``:
    ``exp([theta(t +- h)]x) = exp(+-h [omega]x) R``, central differences of scipy's
    rotations (error h^2 |theta'''| / 6, about 1e-10 at h = 1e-5, round-off 1e-11), at
    rotation vectors up to 4.3 rad long (the chart holds below 2 pi)."""
    _, body, _ = box
    h = 1e-5

    def near(rotation, theta):  # the rotation's vector on theta's side of pi (scipy's: <= pi)
        r = rotation.as_rotvec()
        return r * (1 - 2 * np.pi / np.linalg.norm(r)) if np.linalg.norm(theta) > np.pi else r

    for x, *_ in random_cases:
        theta, w = x[3:6], x[9:12]
        ahead = near(Rotation.from_rotvec(h * w) * Rotation.from_rotvec(theta), theta)
        behind = near(Rotation.from_rotvec(-h * w) * Rotation.from_rotvec(theta), theta)
        np.testing.assert_allclose(body.state_rates(x)[3:6], (ahead - behind) / (2 * h),
                                   rtol=0, atol=1e-8 * np.abs(w).max())  # fmt: skip


def test_momentum_and_energy_typed_in(box, random_cases):
    """``p = m v``, ``L = R I_b R^T omega + p x m v`` about the world's origin and
    ``T = m |v|^2 / 2 + omega . I_w omega / 2`` against Pinocchio's."""
    params, body, _ = box
    states = np.array([x for x, *_ in random_cases])
    momentum, energy = object3_momentum(body, states), object3_kinetic_energy(body, states)
    for x, h, e in zip(states, momentum, energy, strict=True):
        R = _rotation(x[3:6])
        inertia = R @ params.tensor() @ R.T
        p = MASS * x[6:9]
        np.testing.assert_allclose(h[:3], p, rtol=1e-12)
        np.testing.assert_allclose(
            h[3:], inertia @ x[9:12] + np.cross(x[:3], p), rtol=1e-12, atol=1e-12
        )
        assert e == pytest.approx(
            0.5 * MASS * x[6:9] @ x[6:9] + 0.5 * x[9:12] @ inertia @ x[9:12], rel=1e-12
        )


def test_plane_is_the_planar_rigid_body():
    """Forces in the x-y plane at points of z = 0 on a plate (Table II's I_b as I_zz) turning
    about z: the accelerations are the planar RigidBody's in x, y and phi, and zero out of
    the plane."""
    rng = np.random.default_rng(31)
    params = Object3Params(mass=10.0, inertia=1.0)
    body, planar = params.kernel(), _grasp.RigidBody(mass=10.0, inertia=1.0)
    for _ in range(20):
        pose, twist = rng.normal(size=3), rng.normal(size=3)
        points, forces = pose[:2] + 0.3 * rng.normal(size=(2, 2)), 40 * rng.normal(size=(2, 2))
        x = np.zeros(12)
        x[[0, 1, 5, 6, 7, 11]] = [*pose, *twist]
        acc = body.accelerate(x, np.pad(points, ((0, 0), (0, 1))), np.pad(forces, ((0, 0), (0, 1))))
        expected = planar.accelerate(pose, points, forces)
        np.testing.assert_allclose(
            acc[[0, 1, 5]], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max()
        )
        assert np.abs(acc[[2, 3, 4]]).max() <= 1e-15 * np.abs(expected).max()


def test_inertia_forms():
    """A number is I_zz of a thin plate; moments and axes give ``A diag(moments) A^T``;
    nothing is Table II's plate of 1 kg m^2; and a body on the triangle's edge (A + B = C
    within 1e-9 of the sum) is a rigid body."""
    np.testing.assert_array_equal(Object3Params(inertia=2.0).tensor(), np.diag([1.0, 1.0, 2.0]))
    np.testing.assert_array_equal(Object3Params().tensor(), plate_inertia(1.0))
    axes = Rotation.from_rotvec([0.0, 0.0, np.pi / 2]).as_matrix()  # x -> y, y -> -x
    tensor = Object3Params(moments=(1.0, 2.0, 3.0), axes=axes).tensor()
    np.testing.assert_allclose(tensor, np.diag([2.0, 1.0, 3.0]), atol=1e-15)
    Object3Params(moments=(1.0, 1.0, 2.0 + 3e-9))
    body = Object3Params(mass=3.0, inertia=tuple(map(tuple, tensor))).kernel()
    np.testing.assert_allclose(body.model.inertias[1].inertia, tensor, atol=1e-15)
    assert body.model.inertias[1].mass == 3.0 and not body.model.inertias[1].lever.any()


@pytest.mark.parametrize(
    ("fields", "key", "words"),
    [
        (
            {"inertia": ((1.0, 0.1, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.5))},
            "object.inertia",
            "symmetric",
        ),
        (
            {"inertia": ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.5))},
            "object.inertia",
            "positive definite",
        ),
        (
            {"inertia": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 20.0))},
            "object.inertia",
            "A + B >= C",
        ),
        ({"inertia": ((1.0, 0.0), (0.0, 1.0))}, "object.inertia", "shape (3, 3)"),
        ({"inertia": -1.0}, "object.inertia", "> 0"),
        ({"moments": (1.0, 1.0, 2.0 + 5e-9)}, "object.moments", "A + B >= C"),
        (
            {"moments": (1.0, 2.0, 2.5), "axes": np.diag([1.0, 1.0, 1.1])},
            "object.axes",
            "orthonormal",
        ),
        (
            {"moments": (1.0, 2.0, 2.5), "inertia": 1.0},
            "object.inertia",
            "one of inertia or moments",
        ),
        ({"axes": np.eye(3)}, "object.axes", "without object.moments"),
        ({"mass": 0.0}, "object.mass", "> 0"),
    ],
)
def test_parameter_errors(fields, key, words):
    """Each input that is no rigid body is one line naming its key and what is accepted."""
    with pytest.raises(InputError) as err:
        Object3Params(**fields)
    message = str(err.value)
    assert message.startswith(f"{key}: ") and words in message and "\n" not in message
