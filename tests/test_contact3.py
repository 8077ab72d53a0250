"""A tip against a plane face of a rigid object in space (``ffdock._contact3``) against
independent references.

The harness runs the compiled block ``ContactBlock3`` alone (``run_block``) on a point mass,
the tip, either moved along a prescribed motion or free under the contact force and the loads
typed here, against a face of an object held at a tilted pose (its rotation vector drawn at
random). scipy's ``solve_ivp`` integrates it, its events at the block's slip guard; a small
loop here toggles the slip mode as :mod:`ffdock.hybrid` says (past ``SWITCH_HYSTERESIS``).
The references are typed here: the planar contact's compiled law (the special case), the
normal laws' formulas with the face's pose from scipy's ``Rotation``, finite differences,
and the closed forms of the stick, the slip and the slide.

Tolerances: the integrations run at ``rtol = 1e-11``, ``atol = 1e-13`` (lengths of 1e-2 m,
times of 1 s), so times and lengths agree to about 1e-9 of their size; the algebraic terms
agree with their references to round-off (1e-12 relative).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from ffdock._contact3 import (
    FRICTION_OUTPUTS3,
    OUTPUTS3,
    ContactBlock3,
    Face3,
    compression_acceleration3,
    contact3,
    run_block,
)
from ffdock.grasp import ContactParams, Face, HuntCrossleyParams
from ffdock.hybrid import SWITCH_HYSTERESIS

RTOL, ATOL = 1e-11, 1e-13
ROUND = 1e-12  # relative: what two evaluations of the same algebra in another order differ by
# the block's ports in the order of ContactBlock3.PORTS, and their offsets in the bench's signals
AT = (0, 3, 6, 18, 21, 22, 25, 31)
FD = 1e-9  # what the finite differences of test 4 resolve (its docstring)
N_SIGNAL = 32
MU_S, MU_K = 0.4, 0.3
K_G, R_G, K_P, R_P = 1e4, 50.0, 1000.0, 20.0


def coulomb_law(**extra):
    """The paper's gripper, stiff (F_n = 20 N at 2 mm), with Coulomb's law on the pad."""
    values = dict(K_g=K_G, R_g=R_G, K_p=K_P, R_p=R_P, crush_limit=1e3, tangential="coulomb",
                  mu_s=MU_S, mu_k=MU_K)  # fmt: skip
    return ContactParams(**{**values, **extra}).kernel()


class Bench:
    """One ContactBlock3 bound alone to its own signals: tip, object, and their accelerations
    in; force, normal force, normal rate, guards, outputs and the contact's rates out."""

    def __init__(self, law, face):
        self.block = ContactBlock3(face, law)
        self.signals = np.zeros(N_SIGNAL)
        self.guards = np.zeros(len(self.block.GUARDS))
        self.outputs = np.zeros(len(self.block.OUTPUTS))
        self.block.bind(arm=0, state=0, mode=0, guard=0, output=0, at=AT, signals=self.signals)

    def __call__(self, x, mode, tip, tip_vel, body, tip_acc=(0, 0, 0), body_acc=(0,) * 6):
        sig = self.signals
        sig[0:3], sig[3:6], sig[6:18] = tip, tip_vel, body
        sig[22:25], sig[25:31] = tip_acc, body_acc
        dx = np.zeros(len(x))
        run_block(self.block, 0.0, np.asarray(x, float), np.asarray(mode, np.intc), sig,
                  self.guards, self.outputs, dx)  # fmt: skip
        return dx, dict(zip(self.block.OUTPUTS, self.outputs, strict=True)), self.guards.copy()

    @property
    def force(self):
        return self.signals[18:21].copy()

    @property
    def normal_rate(self):
        return float(self.signals[31])


def tilted_object(rng):
    """An object at rest at a random pose: its 12-entry state and its rotation."""
    theta = rng.normal(size=3)
    body = np.concatenate([rng.normal(size=3) * 0.1, theta, np.zeros(6)])
    return body, Rotation.from_rotvec(theta)


def face_frame(face, rot, body):
    """The face's world normal, tangents and centre, from scipy's rotation (the reference)."""
    (t1b, t2b), n = face.tangents, rot.apply(face.normal)
    return n, rot.apply(t1b), rot.apply(t2b), body[:3] + rot.apply(face.centre)


def hybrid(rhs, guard, y0, t_end, slipping=False):
    """Integrate ``y' = rhs(t, y, slipping)`` from 0 to ``t_end``, the slip mode toggled where
    ``guard(t, y, slipping)`` passes SWITCH_HYSTERESIS (rising: slip; falling: stick), also at
    a piece's start (the simulator's rule). Returns the pieces ``(sol, slipping)`` and the
    events ``(t, name)``."""
    t0, y, pieces, events = 0.0, np.asarray(y0, float), [], []
    while t0 < t_end:
        g = guard(t0, y, slipping)
        if (g > SWITCH_HYSTERESIS) if not slipping else (g < -SWITCH_HYSTERESIS):
            slipping = not slipping
            events.append((t0, "slip_on" if slipping else "slip_off"))

        def event(t, yy, s=slipping):
            return guard(t, yy, s) + (SWITCH_HYSTERESIS if s else -SWITCH_HYSTERESIS)

        event.terminal, event.direction = True, (-1 if slipping else 1)
        sol = solve_ivp(lambda t, yy, s=slipping: rhs(t, yy, s), (t0, t_end), y,
                        method="DOP853", rtol=RTOL, atol=ATOL, events=event,
                        dense_output=True)  # fmt: skip
        assert sol.success, sol.message
        pieces.append((sol, slipping))
        if sol.status != 1:
            break
        t0, y = sol.t_events[0][0], sol.y_events[0][0]
        slipping = not slipping
        events.append((t0, "slip_on" if slipping else "slip_off"))
    return pieces, events


# ----------------------------------------------------------------- 1. the plane, a special case


def planar_case(rng):
    """A planar object state, tip and face, and the same in space (tip at a height z)."""
    pose, twist = rng.normal(size=3) * [0.1, 0.1, 1.0], rng.normal(size=3) * 0.3
    normal = rng.normal(size=2)
    normal /= np.linalg.norm(normal)
    offset, along = 0.1, rng.normal() * 0.02
    face = Face(tuple(normal), offset, along)
    n_b, t_b = np.array([*normal, 0.0]), np.array([-normal[1], normal[0], 0.0])
    face3 = Face3(n_b, offset * n_b + along * t_b)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    n_w = np.array([c * normal[0] - s * normal[1], s * normal[0] + c * normal[1]])
    tip = pose[:2] + (offset - 1e-3 * rng.uniform(0.5, 2.0)) * n_w + rng.normal(size=2) * 0.02
    tip_vel = twist[:2] + rng.normal(size=2) * 0.05
    z = rng.normal() * 0.05
    body = np.array([pose[0], pose[1], 0, 0, 0, pose[2], twist[0], twist[1], 0, 0, 0, twist[2]])
    return face, face3, (tip, tip_vel), (pose, twist), ([*tip, z], [*tip_vel, 0.0], body), z


PLANAR_NAMES = {"force_x": "force_x", "force_y": "force_y", "normal": "normal",
                "tangential_1": "tangential", "compression": "compression",
                "compression_rate": "compression_rate", "slip_1": "slip", "switch": "switch",
                "potential": "potential", "dissipation": "dissipation", "power": "power",
                "touch_1": "touch"}  # fmt: skip


@pytest.mark.parametrize("params", [
    ContactParams(K_g=K_G, R_g=R_G, mu_s=MU_S, mu_k=MU_K),
    HuntCrossleyParams(K=2e5, n=1.5, lam=0.8, mu_s=MU_S, mu_k=MU_K),
], ids=["paper", "hunt_crossley"])  # fmt: skip
def test_planar_face_is_the_planar_contact(params):
    """A face whose normal lies in the x-y plane, the tip moving in the plane: every term of
    the contact, pad and Coulomb (sticking, and slipping along +t or -t), is the planar
    contact's (``ContactLaw.contact``, ``coulomb_contact``), force_z zero, to round-off."""
    rng = np.random.default_rng(30)
    pad = params.kernel()
    coulomb = dataclasses.replace(params, tangential="coulomb").kernel()
    for _ in range(20):
        face, face3, tip2, body2, (tip, tip_vel, body), z = planar_case(rng)
        anchor = rng.normal() * 0.01
        for law, slipping in ((pad, False), (coulomb, False), (coulomb, True)):
            got = contact3(law, face3, tip, tip_vel, body, True, slipping, (anchor, z))
            if law is pad:
                values = law.contact(face, tip2, body2, True, anchor)
                ref = dict(zip(PLANAR_NAMES.values(), values, strict=True))
            else:
                # the planar slip direction: the sign of what the pad would carry, q
                q = -law.contact(face, tip2, body2, True, anchor)[3]
                direction = int(np.sign(q)) if slipping else 0
                values = law.coulomb_contact(face, tip2, body2, True, direction, anchor)
                ref = dict(zip(PLANAR_NAMES.values(), values[:12], strict=True))
                ref["slip_velocity"], ref["friction"] = values[12], values[14]
                guard_ref = values[15] if direction >= 0 and slipping else values[16]
                if not slipping:
                    guard_ref = max(values[15], values[16])
                assert got["guard_slip"] == pytest.approx(guard_ref, rel=ROUND, abs=1e-12)
                assert got["slip_velocity_1"] == pytest.approx(
                    ref["slip_velocity"], rel=ROUND, abs=1e-14
                )
                assert got["slip_velocity_2"] == pytest.approx(0.0, abs=1e-14)
                assert got["friction"] == pytest.approx(ref["friction"], rel=ROUND, abs=1e-12)
            for name, planar in PLANAR_NAMES.items():
                assert got[name] == pytest.approx(ref[planar], rel=ROUND, abs=1e-14), name
            scale = ROUND * (1.0 + abs(got["normal"]))  # round-off of the forces, N
            assert got["force_z"] == pytest.approx(0.0, abs=scale)
            assert got["tangential_2"] == pytest.approx(0.0, abs=scale)


# ------------------------------------------------------- 4. the normal law along the normal


def compression_along(face, motion, t):
    """``(c - tip) . n`` at ``t`` along a motion of constant accelerations from ``motion`` =
    (the object's state, its accelerations, the tip's position, velocity and acceleration):
    the object turned by ``exp(omega t + alpha t^2 / 2)`` (its rate omega, its rate's rate
    alpha at t = 0)."""
    body, acc, tip, tip_vel, tip_acc = motion
    rot = Rotation.from_rotvec(body[9:] * t + acc[3:] * t * t / 2) * Rotation.from_rotvec(body[3:6])
    centre = body[:3] + body[6:9] * t + acc[:3] * t * t / 2 + rot.apply(face.centre)
    point = tip + tip_vel * t + tip_acc * t * t / 2
    return (centre - point) @ rot.apply(face.normal)


@pytest.mark.parametrize("params", [
    ContactParams(K_g=K_G, R_g=R_G),
    HuntCrossleyParams(K=2e5, n=1.5, lam=0.8),
], ids=["paper", "hunt_crossley"])  # fmt: skip
def test_normal_force_along_the_normal(params):
    """A tip pressing a tilted, moving and turning face, moving relative to it along the
    normal only: the force on the tip is ``+F n`` (out of the face), ``F`` the normal law
    typed here at the compression ``(c - tip) . n`` (scipy's rotation). Along a motion that
    also slides on the face, the compression's rate and second rate are the fourth-order
    central differences of that compression along a motion of constant accelerations (``h = 1e-3`` s: truncation ``h^4`` about 1e-11,
    round-off 1e-17 / h^2 about 1e-11; checked to FD = 1e-9), and the block's normal rate
    (its account stage) is ``dF/dt`` at those rates (to round-off)."""
    rng = np.random.default_rng(4)
    law = params.kernel()
    face = Face3(rng.normal(size=3), rng.normal(size=3) * 0.1)
    bench = Bench(law, face)
    for _ in range(10):
        theta, p = rng.normal(size=3), rng.normal(size=3) * 0.1
        v, omega, acc = rng.normal(size=3) * 0.1, rng.normal(size=3), rng.normal(size=6)
        rot = Rotation.from_rotvec(theta)
        body = np.concatenate([p, theta, v, omega])
        n, t1, t2, c = face_frame(face, rot, body)
        delta, delta_dot = rng.uniform(1e-3, 3e-3), rng.uniform(-0.02, 0.02)
        tip = c + rng.normal(size=2) @ np.array([t1, t2]) * 0.02 - delta * n
        tip_vel = v + np.cross(omega, tip - p) - delta_dot * n
        tip_acc = rng.normal(size=3)
        anchor = [(tip - c) @ t1, (tip - c) @ t2]  # the pad unstretched, and not stretching
        x = [0.0, *anchor, 0.0]
        dx, out, guards = bench(x, [1], tip, tip_vel, body, tip_acc, acc)
        if isinstance(params, ContactParams):
            force = params.K_g * delta + params.R_g * delta_dot
        else:
            force = delta**params.n * (params.K + params.lam * delta_dot)
        np.testing.assert_allclose(bench.force, force * n, rtol=ROUND, atol=1e-12)
        assert out["normal"] == pytest.approx(force, rel=ROUND)
        assert out["compression"] == pytest.approx(delta, rel=ROUND)
        assert out["compression_rate"] == pytest.approx(delta_dot, rel=1e-9, abs=1e-14)

        # the rates along a motion that also slides on the face (w with a part along t_i)
        tip_vel = tip_vel + rng.normal(size=2) @ np.array([t1, t2]) * 0.1
        _, out, _ = bench(x, [1], tip, tip_vel, body, tip_acc, acc)
        h = 1e-3
        motion = (body, acc, tip, tip_vel, tip_acc)
        f = [compression_along(face, motion, k * h) for k in (-2, -1, 0, 1, 2)]
        rate = (f[0] - 8 * f[1] + 8 * f[3] - f[4]) / (12 * h)
        second = (-f[0] + 16 * f[1] - 30 * f[2] + 16 * f[3] - f[4]) / (12 * h * h)
        assert out["compression_rate"] == pytest.approx(rate, abs=FD)
        ddot = compression_acceleration3(face, tip, tip_vel, tip_acc, body, acc)
        assert ddot == pytest.approx(second, abs=FD)
        # the normal rate the block's account stage gives: dF/dt typed here, at the rates
        # just checked
        delta_dot = out["compression_rate"]
        if isinstance(params, ContactParams):
            rate_ref = params.K_g * delta_dot + params.R_g * ddot
        else:
            rate_ref = (params.n * delta ** (params.n - 1) * delta_dot
                        * (params.K + params.lam * delta_dot)
                        + delta**params.n * params.lam * ddot)  # fmt: skip
        assert bench.normal_rate == pytest.approx(rate_ref, rel=ROUND)


# ----------------------------------------------------------------- 2. Coulomb in the face's plane

TAU = R_P / K_P  # s, the pad's time constant


def pressed_tip(rng, delta):
    """A Coulomb contact on a face of an object held at a random tilted pose, a unit
    direction ``e`` drawn in the face's plane, and where the tip touches it: the bench, the
    object's state, the face's frame ``(n, t1, t2, c)``, ``e`` (world, and in face
    coordinates), and the tip's position pressed ``delta`` into the face."""
    face = Face3(rng.normal(size=3), rng.normal(size=3) * 0.1)
    body, rot = tilted_object(rng)
    n, t1, t2, c = face_frame(face, rot, body)
    beta = rng.uniform(0, 2 * np.pi)
    e_face = np.array([math.cos(beta), math.sin(beta)])
    sigma0 = rng.normal(size=2) * 0.02
    tip0 = c + sigma0 @ np.array([t1, t2]) - delta * n
    return Bench(coulomb_law(), face), body, (n, t1, t2, c), (e_face @ [t1, t2], e_face), tip0


def test_slip_starts_where_the_tangential_load_reaches_the_cone():
    """Stick under a tangential load that rises linearly in a tilted direction ``e`` of the
    face's plane (the tip driven along ``e`` at ``k``, pressed at ``delta``: ``F = K_g
    delta``): ``|F_t| = K_p k t + R_p k`` reaches ``mu_s F`` (plus the switch's hysteresis
    over the guard's rate) at ``t* = (mu_s F + H - R_p k) / (K_p k)``; the slip event is there
    to the root finder's resolution (the guard is exact: 1e-12 s). Slipping, the force is
    ``F n - mu_k F e`` (to round-off), and the pad's stretch along ``e`` relaxes to its own
    ``mu_k F / K_p`` as ``x' = (mu_k F - K_p x) / R_p``, while the anchor slides the rest, both
    along ``e`` (at the integration's tolerance, 1e-10 m)."""
    rng = np.random.default_rng(2)
    delta, k = 2e-3, 0.05
    bench, body, (n, t1, t2, c), (e, e_face), tip0 = pressed_tip(rng, delta)
    F = K_G * delta
    sigma0 = np.array([(tip0 - c) @ t1, (tip0 - c) @ t2])

    def run(t, x, slipping):
        return bench(x, [1, int(slipping)], tip0 + k * t * e, k * e, body)

    pieces, events = hybrid(lambda t, x, s: run(t, x, s)[0], lambda t, x, s: run(t, x, s)[2][2],
                            [0.0, *sigma0, 0.0, 0.0, 0.0], t_end=0.4)  # fmt: skip
    t_star = (MU_S * F + SWITCH_HYSTERESIS - R_P * k) / (K_P * k)
    assert [name for _, name in events] == ["slip_on"]
    assert events[0][0] == pytest.approx(t_star, abs=1e-12)
    sol = pieces[-1][0]
    for t in np.linspace(t_star + 1e-3, 0.4, 7):
        x = sol.sol(t)
        _, out, _ = run(t, x, True)
        np.testing.assert_allclose(bench.force, F * n - MU_K * F * e, rtol=0, atol=ROUND * F)
        stretch = MU_K * F / K_P + (k * t_star - MU_K * F / K_P) * math.exp(-(t - t_star) / TAU)
        np.testing.assert_allclose([out["slip_1"], out["slip_2"]], stretch * e_face, atol=1e-10)
        np.testing.assert_allclose(x[1:3], sigma0 + (k * t - stretch) * e_face, atol=1e-10)
        assert x[4] == pytest.approx(k * t - stretch, abs=1e-10)  # the slip distance


@pytest.fixture(scope="module")
def slide():
    """A free tip (mass M) sent along a tilted direction ``e`` of a face at v0, pressed on it
    by a constant push P along -n (so at rest on the normal: F = P): it slips at once,
    slides, and sticks. The run, its events and its numbers."""
    rng = np.random.default_rng(20)
    M, P, v0 = 1.0, 20.0, 1.5
    bench, body, (n, t1, t2, c), (e, e_face), tip0 = pressed_tip(rng, P / K_G)

    def run(y, slipping):
        dx, out, guards = bench(y[6:], [1, int(slipping)], y[:3], y[3:6], body)
        return np.concatenate([y[3:6], (bench.force - P * n) / M, dx]), out, guards

    sigma0 = np.array([(tip0 - c) @ t1, (tip0 - c) @ t2])
    y0 = np.concatenate([tip0, v0 * e, [0.0, *sigma0, 0.0, 0.0, 0.0]])
    pieces, events = hybrid(lambda t, y, s: run(y, s)[0], lambda t, y, s: run(y, s)[2][2], y0,
                            t_end=0.8)  # fmt: skip
    return dict(M=M, P=P, v0=v0, e=e, e_face=e_face, n=n, tip0=tip0, sigma0=sigma0,
                pieces=pieces, events=events, run=run)  # fmt: skip


def test_slide_to_rest_over_the_coulomb_distance(slide):
    """The slide of :func:`slide`: slipping, the tip decelerates at ``mu_k g_eff``
    (``g_eff = F / m``) along ``e`` exactly; the pad's stretch grows as ``(mu_k F / K_p)
    (1 - exp(-t / tau))``, so the slip stops where ``v0 - mu_k g_eff t = (mu_k F / R_p)
    exp(-t / tau)`` (solved here), and the anchor has slid the tip's path less that
    stretch: the slip distance ``v0^2 / (2 mu_k g_eff) - mu_k F / K_p`` but terms in
    ``exp(-t_e / tau)`` (the tip stops ``v0^2 / (2 mu_k g_eff)`` along, the pad's stretch
    beyond the anchor; their budget is twice that exponential); stuck, the tip springs back
    onto the anchor as the pad's damped oscillator. Times and lengths at the integration's
    tolerance (1e-9)."""
    P, v0, e, M = slide["P"], slide["v0"], slide["e"], slide["M"]
    g = MU_K * P / M
    t_e = brentq(lambda t: v0 - g * t - MU_K * P / R_P * math.exp(-t / TAU), 0.0, v0 / g,
                 xtol=1e-15)  # fmt: skip
    assert [name for _, name in slide["events"]] == ["slip_on", "slip_off"]
    assert slide["events"][0][0] == 0.0
    assert slide["events"][1][0] == pytest.approx(t_e, abs=1e-9)
    (sliding, slipping), (sticking, stuck) = slide["pieces"]
    assert slipping and not stuck
    for t in np.linspace(0.0, t_e, 5):
        y = sliding.sol(t)
        np.testing.assert_allclose(y[3:6], (v0 - g * t) * e, atol=1e-9)
        np.testing.assert_allclose(y[:3] - slide["tip0"], (v0 * t - g * t * t / 2) * e, atol=1e-9)
    stretch = MU_K * P / K_P * (1.0 - math.exp(-t_e / TAU))
    slid = v0 * t_e - g * t_e**2 / 2 - stretch
    end = slide["pieces"][-1][0].y[:, -1]
    assert end[10] == pytest.approx(slid, abs=1e-9)
    np.testing.assert_allclose(end[7:9], slide["sigma0"] + slid * slide["e_face"], atol=1e-9)
    budget = 2.0 * MU_K * P / K_P * math.exp(-t_e / TAU)
    assert abs(slid - (v0**2 / (2 * g) - MU_K * P / K_P)) < budget
    # stuck, the tip springs back onto its anchor: m s'' + R_p s' + K_p s = 0 from the stretch
    # and the speed it had, underdamped here
    rate, w_d = R_P / (2 * M), math.sqrt(K_P / M - (R_P / (2 * M)) ** 2)
    w_e = v0 - g * t_e
    anchor = slide["tip0"] + slid * e
    for t in np.linspace(t_e, 0.8, 7):
        u = t - t_e
        s = math.exp(-rate * u) * (
            stretch * math.cos(w_d * u) + (w_e + rate * stretch) / w_d * math.sin(w_d * u)
        )
        np.testing.assert_allclose(sticking.sol(t)[:3], anchor + s * e, atol=1e-9)


# ----------------------------------------------------------------- 3. the books


@pytest.fixture(scope="module")
def cycle():
    """A free tip (mass M) at rest on a tilted face, pressed by P along -n and pulled in the
    face's plane by a Gaussian pulse of peak 2 mu_s P whose direction turns (so the slip's
    direction turns too): stick, slip, stick. The test integrates the work the bodies put
    into the contact (the block's power) and the work of the loads on the tip (typed here)."""
    rng = np.random.default_rng(3)
    M, P = 1.0, 20.0
    bench, body, (n, t1, t2, c), _, tip0 = pressed_tip(rng, P / K_G)

    def load(t):
        turn = 5.0 * t
        pulse = 2.0 * MU_S * P * math.exp(-(((t - 0.3) / 0.1) ** 2))
        return pulse * (math.cos(turn) * t1 + math.sin(turn) * t2) - P * n

    def run(t, y, slipping):
        dx, out, guards = bench(y[6:12], [1, int(slipping)], y[:3], y[3:6], body)
        f = load(t)
        rates = [y[3:6], (bench.force + f) / M, dx, [out["power"], f @ y[3:6]]]
        return np.concatenate(rates), out, guards

    sigma0 = [(tip0 - c) @ t1, (tip0 - c) @ t2]
    y0 = np.concatenate([tip0, np.zeros(3), [0.0, *sigma0, 0.0, 0.0, 0.0], [0.0, 0.0]])
    pieces, events = hybrid(lambda t, y, s: run(t, y, s)[0], lambda t, y, s: run(t, y, s)[2][2],
                            y0, t_end=1.0)  # fmt: skip
    return dict(M=M, pieces=pieces, events=events, run=run, y0=y0)


def test_books_close_across_stick_slip_stick(cycle):
    """Across stick -> slip -> stick: the contact's books close, ``V - V(0) + D + D_friction
    = W_in`` (the work the bodies put in, the integral of its power), and so do the tip's,
    ``T + V + D + D_friction - W_loads = const`` (the loads' work typed here); neither
    dissipated book falls. Energies of about 2 J at rtol 1e-11: closed to 1e-10 J (the runs
    close to 1e-11)."""
    assert [name for _, name in cycle["events"]] == ["slip_on", "slip_off"]
    _, out0, _ = cycle["run"](0.0, cycle["y0"], False)
    v0 = out0["potential"]
    last_d = last_friction = 0.0
    for sol, slipping in cycle["pieces"]:
        for t in np.linspace(sol.t[0], sol.t[-1], 40):
            y = sol.sol(t)
            _, out, _ = cycle["run"](t, y, slipping)
            d, friction, w_in, w_loads = y[6], y[11], y[12], y[13]
            kinetic = 0.5 * cycle["M"] * y[3:6] @ y[3:6]
            assert out["potential"] - v0 + d + friction - w_in == pytest.approx(0.0, abs=1e-10)
            assert kinetic + out["potential"] + d + friction - w_loads == pytest.approx(
                v0, abs=1e-10
            )
            assert d >= last_d - 1e-12 and friction >= last_friction - 1e-12
            last_d, last_friction = d, friction
    assert last_friction > 0.1  # the slip dissipated: the check above saw it


def test_coulomb_cone_along_a_turning_slip(cycle):
    """Coulomb's law in the face's plane along :func:`cycle`'s turning pull: sticking, the
    pad's force stays inside the cone, ``|F_t| <= mu_s F`` (plus the switch's hysteresis);
    slipping, it is on the kinetic cone, ``|F_t| = mu_k F``, against the slip velocity
    (``F_t . v = -|F_t| |v|``), both to round-off, while the slip's direction turns (by more
    than 30 deg: the law is checked in two dimensions)."""
    directions = []
    for sol, slipping in cycle["pieces"]:
        for t in np.linspace(sol.t[0], sol.t[-1], 40):
            _, out, _ = cycle["run"](t, sol.sol(t), slipping)
            f_t = np.array([out["tangential_1"], out["tangential_2"]])
            F = out["normal"]
            if not slipping:
                # at the slip's event the guard is H to the root finder's round-off
                assert np.linalg.norm(f_t) <= MU_S * F + SWITCH_HYSTERESIS + ROUND * F
                continue
            v = np.array([out["slip_velocity_1"], out["slip_velocity_2"]])
            assert np.linalg.norm(f_t) == pytest.approx(MU_K * F, rel=ROUND)
            if np.linalg.norm(v) > 1e-6:  # m/s; at the ends of the slip it passes zero
                cos = f_t @ v / (np.linalg.norm(f_t) * np.linalg.norm(v))
                assert cos == pytest.approx(-1.0, abs=ROUND)
                directions.append(v / np.linalg.norm(v))
    turned = math.degrees(math.acos(np.clip(directions[0] @ directions[-1], -1, 1)))
    assert turned > 30.0


def test_opening_with_a_stretched_pad_is_a_jump_into_D():
    """A contact that opens (the gripper's end left free at its compression) with the pad
    stretched by ``s``: its stored energy falls by the pad's ``K_p |s|^2 / 2`` (typed here),
    the jump the block's JUMPS book into ``D``; the gripper's ``K_g delta^2 / 2`` stays."""
    rng = np.random.default_rng(5)
    law, face = coulomb_law(), Face3(rng.normal(size=3), rng.normal(size=3) * 0.1)
    body, rot = tilted_object(rng)
    n, t1, t2, c = face_frame(face, rot, body)
    delta, anchor = 2e-3, rng.normal(size=2) * 0.01
    tip = c - delta * n
    closed = contact3(law, face, tip, np.zeros(3), body, True, False, anchor)
    opened = contact3(law, face, tip, np.zeros(3), body, False, False, anchor, free=delta)
    pad = 0.5 * K_P * anchor @ anchor
    assert closed["potential"] == pytest.approx(0.5 * K_G * delta**2 + pad, rel=ROUND)
    assert opened["potential"] == pytest.approx(0.5 * K_G * delta**2, rel=ROUND)
    assert ContactBlock3(face, law).JUMPS["switch"] == (("potential", "D", -1.0),)


@pytest.mark.parametrize("coulomb", [False, True], ids=["pad", "coulomb"])
def test_layout_names_what_the_switches_set(coulomb):
    """The block's switches set, by name, the states they mean: making the contact anchors
    the pad where the tip touches (anchor_i from touch_i), opening it frees the gripper's end
    at its compression (free from compression); Coulomb's slip switch toggles ``slipping``
    on the slip guard; the outputs are OUTPUTS3 (and FRICTION_OUTPUTS3)."""
    law = coulomb_law() if coulomb else ContactParams().kernel()
    block = ContactBlock3(Face3((1, 0, 0), (0.1, 0, 0)), law)
    assert block.OUTPUTS == OUTPUTS3 + (FRICTION_OUTPUTS3 if coulomb else ())
    contact = block.SWITCHES[0]
    assert [(block.STATES[i], o) for i, o in contact.sets] == [
        ("anchor_1", "touch_1"),
        ("anchor_2", "touch_2"),
    ]
    assert [(block.STATES[i], o) for i, o in contact.releases] == [("free", "compression")]
    assert block.GUARDS[contact.guard] == "switch" and block.MODES[contact.mode] == "in_contact"
    if coulomb:
        slip = block.SWITCHES[1]
        assert (block.GUARDS[slip.guard], block.MODES[slip.mode]) == ("slip", "slipping")
        assert [block.MODES[i] for i in contact.clears] == ["slipping"]
        assert {b.source for b in block.BOOKS} >= {"D", "D_friction", "potential", "power"}


def test_books_close_with_a_free_turning_object():
    """A free light object (mass M_O, isotropic inertia I_O: its rotation ``I_O omega' =
    torque`` exactly, its attitude integrated as ``R' = [omega]x R``) spinning, and a free
    tip pushed onto one of its tilted faces by a constant force P; the object receives the
    opposite of the force on the tip, at the tip. The bodies' kinetic energy, the contact's
    stored and dissipated books and the push's work close, ``T + V + D + D_friction - W_P =
    const``, through a stick and a slip: the block's books against the work its force does on
    both bodies, the face moving and turning. The push does 1.8 J at rtol 1e-11: 2e-11 J."""
    rng = np.random.default_rng(7)
    m, M_O, I_O = 1.0, 2.0, 0.05
    face = Face3(rng.normal(size=3), rng.normal(size=3) * 0.05)
    bench = Bench(coulomb_law(), face)
    rot0 = Rotation.from_rotvec(rng.normal(size=3))
    (t1b, t2b), centre = face.tangents, rot0.apply(face.centre)
    tip0 = centre + rot0.apply(t1b) * 0.01  # touching, the object's centre at the origin
    push = -10.0 * rot0.apply(face.normal)
    omega0, v_tip0 = rng.normal(size=3) * 0.5, rng.normal(size=3) * 0.05
    sigma0 = [(tip0 - centre) @ rot0.apply(t) for t in (t1b, t2b)]
    y0 = np.concatenate([tip0, v_tip0, np.zeros(6), omega0, rot0.as_matrix().ravel(),
                         [0.0, *sigma0, 0.0, 0.0, 0.0], [0.0]])  # fmt: skip

    def run(y, slipping):
        R = y[15:24].reshape(3, 3)
        body = np.concatenate([y[6:9], Rotation.from_matrix(R).as_rotvec(), y[9:12], y[12:15]])
        dx, out, guards = bench(y[24:30], [1, int(slipping)], y[:3], y[3:6], body)
        f, w = bench.force, y[12:15]
        wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        rates = [y[3:6], (f + push) / m, y[9:12], -f / M_O, np.cross(y[:3] - y[6:9], -f) / I_O,
                 (wx @ R).ravel(), dx, [push @ y[3:6]]]  # fmt: skip
        return np.concatenate(rates), out, guards

    pieces, events = hybrid(lambda t, y, s: run(y, s)[0], lambda t, y, s: run(y, s)[2][2], y0,
                            t_end=0.3)  # fmt: skip
    assert [name for _, name in events] == ["slip_on"]

    def energy(y, slipping):
        _, out, guards = run(y, slipping)
        assert guards[0] > 0  # in contact throughout
        kinetic = m * y[3:6] @ y[3:6] + M_O * y[9:12] @ y[9:12] + I_O * y[12:15] @ y[12:15]
        return 0.5 * kinetic + out["potential"] + y[24] + y[29] - y[30]

    start = energy(y0, False)
    for sol, slipping in pieces:
        for t in np.linspace(sol.t[0], sol.t[-1], 30):
            assert energy(sol.sol(t), slipping) == pytest.approx(start, abs=2e-11)
    assert pieces[-1][0].y[30, -1] > 1.0  # the push did work: the check above saw it


def test_contact_made_and_opened_books_its_jump():
    """A free tip thrown obliquely at a tilted face from 1 mm off it, the block's switches
    applied as :mod:`ffdock.hybrid` says (the contact made where its switch rises through
    SWITCH_HYSTERESIS, its pad anchored at ``touch``; opened where it falls, the gripper's end
    left free at ``compression``, the slip cleared; the slip toggled on its guard): the tip
    hits, slips, bounces off with the pad stretched, and the energy the pad held is booked
    into ``D`` (the block's JUMPS). The tip's kinetic energy and the books then close, ``T +
    V + D + D_friction = T(0)`` (the face is fixed): 0.065 J at rtol 1e-11, to 1e-12 J."""
    rng = np.random.default_rng(8)
    m = 1.0
    bench, body, (n, t1, t2, c), (e, _), tip0 = pressed_tip(rng, -1e-3)  # 1 mm off the face
    block = bench.block
    states = block.STATES
    contact, slip = block.SWITCHES
    y = np.concatenate([tip0, -0.2 * n + 0.3 * e, np.zeros(6)])
    mode, t, t_end, events, jumps = [0, 0], 0.0, 0.1, [], []

    def run(y, mode):
        dx, out, guards = bench(y[6:], mode, y[:3], y[3:6], body)
        return np.concatenate([y[3:6], bench.force / m, dx]), out, guards

    def toggle(y, mode, which):
        """The switch ``which`` applied at ``y`` (``sets``, ``releases``, ``clears``, the jump)."""
        _, before, _ = run(y, mode)
        y, mode = y.copy(), list(mode)
        sw = (contact, slip)[which]
        mode[sw.mode] = 1 - mode[sw.mode]
        on = mode[sw.mode] == 1
        for state, output in sw.sets if on else sw.releases:
            y[6 + state] = before[output]
        if not on:
            for cleared in sw.clears:
                mode[cleared] = 0
        _, after, _ = run(y, mode)
        for output, state, sign in block.JUMPS["switch"]:
            jump = sign * (after[output] - before[output])
            y[6 + states.index(state)] += jump
            jumps.append((jump, 0.5 * K_P * (before["slip_1"] ** 2 + before["slip_2"] ** 2)))
        events.append((sw.on if on else sw.off, t))
        return y, mode

    pieces = []
    while t < t_end:
        for which, sw in enumerate((contact, slip)):
            g = run(y, mode)[2][sw.guard]
            live = which == 0 or mode[0] == 1
            if live and ((g > SWITCH_HYSTERESIS) if not mode[sw.mode] else
                         (g < -SWITCH_HYSTERESIS)):  # fmt: skip
                y, mode = toggle(y, mode, which)
        watched = [(contact, 0)] + ([(slip, 1)] if mode[0] else [])
        fns = []
        for sw, _ in watched:
            sign = 1.0 if mode[sw.mode] else -1.0

            def fn(tt, yy, sw=sw, sign=sign, md=tuple(mode)):
                return run(yy, list(md))[2][sw.guard] + sign * SWITCH_HYSTERESIS

            fn.terminal, fn.direction = True, (-1 if mode[sw.mode] else 1)
            fns.append(fn)
        sol = solve_ivp(lambda tt, yy, md=tuple(mode): run(yy, list(md))[0], (t, t_end), y,
                        method="DOP853", rtol=RTOL, atol=ATOL, events=fns,
                        dense_output=True)  # fmt: skip
        pieces.append((sol, tuple(mode)))
        if sol.status != 1:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if len(te))
        t, y = sol.t_events[hit][0], sol.y_events[hit][0]
        y, mode = toggle(y, mode, watched[hit][1])
    names = [name for name, _ in events]
    assert names[0] == "contact_on" and names[-1] == "contact_lost" and "slip_on" in names
    assert jumps[0][0] == pytest.approx(0.0, abs=1e-15)  # made unstretched: no jump
    opened = names.index("contact_lost")
    jump, pad = jumps[opened]
    assert jump == pytest.approx(pad, rel=ROUND) and pad > 1e-4  # J: the pad's energy ...
    total = 0.5 * m * (0.2**2 + 0.3**2)
    last_d = 0.0
    for sol, md in pieces:
        for tt in np.linspace(sol.t[0], sol.t[-1], 30):
            yy = sol.sol(tt)
            _, out, _ = run(yy, list(md))
            d = yy[6] + yy[11]  # ... went into D; with the friction's
            assert 0.5 * m * yy[3:6] @ yy[3:6] + out["potential"] + d == pytest.approx(
                total, abs=1e-12
            )
            assert d >= last_d - 1e-15
            last_d = d
