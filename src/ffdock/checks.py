"""Where a run leaves its model: checks before, during and after the integration.

The model of :mod:`ffdock.system` holds while every arm can follow its reference away
from its singularities, while the gripper is stiff enough for the object it holds, and
while the arms do not pass through each other. None of these is part of the dynamics;
this module checks them, and :func:`ffdock.simulate.simulate` calls it:

- before the run, :func:`check_reach` refuses a path whose references leave an arm's
  reach (the virtual manipulator's bound, :func:`virtual_reach`) with a one-line
  :class:`~ffdock.errors.InputError`, and :func:`soft_gripper_before` notes a gripper that
  needs more compression at F_lim than the face's distance from the object's centre;
- during the run, :class:`SingularWatch` gives the margin of each 2-DOF arm's elbow from
  straight (or folded): the integration stops, event-exact, where it falls to zero, and
  the run fails there (:data:`SINGULAR_MARGIN_DEG`);
- after the run, :func:`run_warnings` reads the recorded series for a compression deeper
  than the face's distance from the centre (``soft_gripper``) and for two arms' links
  crossing (``links_cross``).

Each warning is a :class:`ffdock.result.Note` (``summary.json``'s ``"warnings"``) and a
``ffdock: note: ...`` line on stderr. The bounds and their reference are in the theory
pages (docs: "Where a run leaves the model").
"""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .errors import InputError
from .grasp import contact_switch
from .result import Note

if TYPE_CHECKING:
    from .dynamics import Robot
    from .result import Result
    from .system import DockingSystem

__all__ = [
    "SINGULAR_MARGIN_DEG",
    "SingularWatch",
    "check_reach",
    "held_references",
    "link_segments",
    "note_grasp",
    "print_notes",
    "reach_shortfall",
    "run_warnings",
    "segments_cross",
    "soft_gripper_before",
    "static_compression",
    "virtual_reach",
]

#: A 2-DOF arm whose elbow comes within this angle (deg) of straight (or of folded) ends
#: the run as failed: its tip Jacobian's smallest singular value, ``l1 l2 |sin q_2|`` over
#: the largest, is near zero, and the impedance law's inverse of it no longer holds. Below
#: the 13.0 deg that ``stiff_grasp``'s right elbow reaches.
SINGULAR_MARGIN_DEG = 5.0


# ---------------------------------------------------------------------- the reach bound
def virtual_reach(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Each arm's reach about the robot's centre of mass (the virtual manipulator's), m.

    With ``c`` the robot's centre of mass, ``M`` its mass and ``T`` a tip, ``T - c`` is a
    sum of one vector per body, each fixed in its body (Vafa and Dubowsky's virtual
    links, ICRA 1987, for a tree)::

        w_b = [b on the tip's chain] (e_b - o_b)
              - (m_b (c_b - o_b) + sum_children M_c (o_c - o_b)) / M

    ``o_b`` the origin of body ``b``'s joint, ``e_b`` the next joint on the tip's chain (the
    tip itself in the tip's body), ``c_b`` its centre of mass, ``m_b`` its mass, ``M_c`` the
    mass of the subtree of child ``c``. So ``|T - c| <= sum_b |w_b|`` in every
    configuration: the reach. Every length comes from Pinocchio (the joints' and frames'
    placements, the bodies' inertias and the subtrees' masses at ``q``); none depends on
    ``q``.

    Returns
    -------
    reach : numpy.ndarray
        (n_arms,), m.
    M : float
        The robot's mass, kg.
    com : numpy.ndarray
        (task_dim,), the robot's centre of mass at ``q``, m (its x and y in the plane).
    """
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.centerOfMass(model, data, q)
    M = float(data.mass[0])
    origin = [data.oMi[j].translation for j in range(model.njoints)]
    own = np.zeros((model.njoints, 3))  # the mass terms of each body, fixed in it
    for b in range(1, model.njoints):
        inertia = model.inertias[b]
        own[b] -= inertia.mass * (data.oMi[b].act(inertia.lever) - origin[b]) / M
    for c in range(2, model.njoints):
        b = model.parents[c]
        own[b] -= data.mass[c] * (origin[c] - origin[b]) / M
    reach = []
    for frame in robot.tip_frames:
        w = own.copy()
        nxt, j = data.oMf[frame].translation, model.frames[frame].parentJoint
        while j > 0:
            w[j] += nxt - origin[j]
            nxt, j = origin[j], model.parents[j]
        reach.append(np.linalg.norm(w[1:, : robot.task_dim], axis=1).sum())
    return np.array(reach), M, np.array(data.com[0][: robot.task_dim])


def held_references(system: DockingSystem, t: np.ndarray) -> np.ndarray:
    """The tips' references (N, n_arms, 2), m, at the times ``t`` (N,), with each squeeze
    stopped where it holds its set-point.

    The path's references are functions of time
    (:meth:`ffdock.system.DockingSystem.reference_position`; the waypoints' anchor taken as
    the object's pose at ``t0`` in free flight, from its pose and ``twist0`` at ``t = 0``).
    The grasp phase's squeeze runs them ``A min(t, t0)`` into the object, by design beyond
    the face (0.42 m in the paper's run): the force-limit law holds each tip where its
    normal force is its set-point, ``delta_k`` (:func:`static_compression`) past the face.
    So each reference is drawn back along its grasp normal by ``max(0, A min(t, t0) -
    delta_k)``, the normal turned as the path turns the tips (the angle between the first
    two references, from ``t0``).
    """
    sc, tr = system.scenario, system.scenario.trajectory
    if system.space:
        return _held_in_space(system, t)
    obj = system.part("object").states
    x0 = system.initial_state()
    pose0, twist0 = x0[obj.start : obj.start + 3], x0[obj.start + 3 : obj.start + 6]
    X = np.zeros((t.size, system.size))
    path = system.part("path").states
    predict = getattr(sc.path, "predict", None)  # a path carried with the target (intercept)
    if predict is not None:
        X[:, path] = predict(t, pose0, twist0, tr)
    elif path.stop > path.start:  # the waypoints' anchor: the object's pose at t0, in free flight
        X[:, path] = pose0 + twist0 * tr.t0
    ref = system.reference_position(t, X)
    at_t0 = system.reference_position(np.array([tr.t0]), X[:1])[0]
    chord, chord0 = ref[:, 0] - ref[:, 1], at_t0[0] - at_t0[1]
    turn = np.where(
        t >= tr.t0,
        np.arctan2(chord[:, 1], chord[:, 0]) - math.atan2(chord0[1], chord0[0]),
        0.0,
    )
    if predict is not None:  # its normals turn with the reference pose from t = 0
        turn = X[:, path.start + 2] - pose0[2]
    c, s = np.cos(turn), np.sin(turn)
    n = system.squeeze  # (n_arms, 2), each arm's squeeze direction at t0
    normal = np.stack([c[:, None] * n[:, 0] - s[:, None] * n[:, 1],
                       s[:, None] * n[:, 0] + c[:, None] * n[:, 1]], axis=-1)  # fmt: skip
    return ref - normal * _drawn_back(system, t)[:, :, None]


def _drawn_back(system: DockingSystem, t: np.ndarray) -> np.ndarray:
    """How far (N, n_arms), m, each squeeze's reference runs past where it holds its
    set-point (:func:`held_references`)."""
    sc, tr = system.scenario, system.scenario.trajectory
    held = np.array([static_compression(sc.contact, float(F)) for F in system.grasp.set_points])
    held = held + np.asarray(system.gaps)  # a gap closes before the face is pressed
    speed = getattr(sc.path, "v_close", tr.A)
    squeeze_end = getattr(sc.path, "t_squeeze", tr.t0)
    return np.maximum(speed * np.minimum(t, squeeze_end)[:, None] - held, 0.0)


def _object_start(system: DockingSystem) -> tuple[np.ndarray, np.ndarray]:
    """The object's centre (m) and its velocity (m/s) at ``t = 0``: (2,) each in the plane,
    (3,) in space."""
    obj, x0 = system.part("object").states.start, system.initial_state()
    if system.space:
        return x0[obj : obj + 3], x0[obj + 6 : obj + 9]
    return x0[obj : obj + 2], x0[obj + 3 : obj + 5]


def _held_in_space(system: DockingSystem, t: np.ndarray) -> np.ndarray:
    """:func:`held_references` in space (N, n_arms, 3): the waypoints' anchor the object's
    pose at ``t0`` in free flight (its centre moved by its velocity, its orientation turned
    by its angular velocity), each grasp normal turned with the path's reference pose."""
    tr, obj = system.scenario.trajectory, system.part("object").states.start
    x0, X = system.initial_state(), np.zeros((t.size, system.size))
    path = system.part("path").states
    normal = np.broadcast_to(system.squeeze, (t.size, *system.squeeze.shape)).copy()
    if path.stop > path.start:
        R0 = pin.exp3(x0[obj + 3 : obj + 6])
        anchor = np.r_[
            x0[obj : obj + 3] + tr.t0 * x0[obj + 6 : obj + 9],
            pin.log3(pin.exp3(tr.t0 * x0[obj + 9 : obj + 12]) @ R0),
        ]
        X[:, path] = anchor
        after = t >= tr.t0
        R = system.path.motion(t[after], anchor)[1]
        turn = R @ pin.exp3(anchor[3:]).T
        normal[after] = np.einsum("nij,kj->nki", turn, system.squeeze)
    ref = system.reference_position(t, X)
    return ref - normal * _drawn_back(system, t)[:, :, None]


def reach_shortfall(system: DockingSystem, t: np.ndarray) -> np.ndarray:
    """How far (m) each arm's reference lies beyond its reach at the times ``t`` (N,):
    ``|p_k(t) - c(t)| - reach_k``, (N, n_arms); positive where the arm cannot follow it.

    ``p_k`` is the reference with the squeeze stopped where it holds the set-point
    (:func:`held_references`), ``reach_k`` the arm's virtual manipulator's
    (:func:`virtual_reach`). ``c`` is the robot's centre of mass as momentum conservation
    moves it when the object is where its tips' references put it (their centroid, where
    the object's centre starts): ``M c + m x_o = M c_0 + m x_o(0) + m v_o t``, the robot
    at rest at ``t = 0``.
    """
    sc = system.scenario
    reach, M, com0 = virtual_reach(system.robot, system.q0)
    centre0, velocity0 = _object_start(system)
    ref = held_references(system, t)
    m = sc.object.mass
    centre = ref.mean(axis=1)
    com = com0 + (m * (centre0 + velocity0 * t[:, None] - centre)) / M
    return np.linalg.norm(ref - com[:, None, :], axis=2) - reach


def check_reach(system: DockingSystem) -> None:
    """A one-line :class:`~ffdock.errors.InputError` naming the first arm and time at which
    a reference lies beyond the arm's reach (:func:`reach_shortfall`, on the run's sample
    grid), and by how much. Necessary, not sufficient: a path that passes may still
    straighten an elbow, which the run then watches (:class:`SingularWatch`)."""
    sc = system.scenario
    dt, t_end = sc.solver.sample_dt, sc.trajectory.t_end
    t = np.linspace(0.0, t_end, max(2, int(math.ceil(t_end / dt)) + 1))
    short = reach_shortfall(system, t)
    bad = np.argwhere(short > 0.0)
    if not bad.size:
        return
    i, k = bad[0]
    worst = short[:, k].max()
    where = "path" if sc.path.law != "paper" else "trajectory"
    raise InputError(
        where,
        f"arm {system.labels[k]} ({system.robot.tips[k]}) cannot follow its reference from "
        f"t = {t[i]:.3f} s: it lies up to {worst * 1e3:.0f} mm beyond the arm's reach about "
        f"the centre of mass ({virtual_reach(system.robot, system.q0)[0][k]:.3f} m, the "
        f"virtual manipulator's), at t = {t[np.argmax(short[:, k])]:.3f} s",
        "expected references within every arm's reach",
    )


# ---------------------------------------------------------------------- singularities
class SingularWatch:
    """The margin of each 2-DOF arm's elbow from straight or folded: ``|sin q_e| -
    sin(margin)``, zero where the run must stop (:data:`SINGULAR_MARGIN_DEG`).

    ``system``: the docking system; its 2-DOF arms with a revolute elbow are watched, others
    not (an arm of more joints would need its tip Jacobian's singular values at every step;
    a slider's Jacobian column does not turn). ``bool()`` is
    False where no arm is watched.
    """

    def __init__(self, system: DockingSystem, margin_deg: float = SINGULAR_MARGIN_DEG):
        robot, start = system.robot, system.part("robot").states.start
        kinds = {
            robot.model.idx_vs[j]: robot.model.joints[j].shortname()
            for j in range(2, robot.model.njoints)
        }
        self.arms = [  # an elbow is a revolute joint: a slider has no such singularity
            k for k, dofs in enumerate(robot.arm_dofs)
            if len(dofs) == 2 and kinds[int(dofs[1])].startswith("JointModelR")
        ]  # fmt: skip
        self.index = np.array([start + robot.arm_dofs[k][1] for k in self.arms], dtype=np.intp)
        self._entries = tuple(int(i) for i in self.index)
        self.margin_deg, self.floor = margin_deg, math.sin(math.radians(margin_deg))
        self.labels = [system.labels[k] for k in self.arms]

    def __bool__(self) -> bool:
        return bool(self.arms)

    def __call__(self, x: np.ndarray) -> float:
        """The least margin over the watched arms at the state ``x`` (> 0: clear)."""
        # Once a solver step: math.sin on a few entries, a fifth of numpy's cost on an array
        return min(abs(math.sin(x[i])) for i in self._entries) - self.floor

    def check_initial(self, x: np.ndarray) -> None:
        """A one-line :class:`~ffdock.errors.InputError` naming ``initial.joints_deg`` if an
        arm starts within the margin (the run could not stop where it reaches it)."""
        if self and self(x) <= 0.0:
            k = int(np.argmin(np.abs(np.sin(x[self.index]))))
            raise InputError(
                "initial.joints_deg",
                f"puts arm {self.labels[k]}'s elbow at "
                f"{math.degrees(float(x[self.index[k]])):.2f} deg",
                f"expected every 2-DOF arm's elbow more than {self.margin_deg:g} deg from "
                "straight and from folded",
            )

    def reason(self, x: np.ndarray) -> str:
        """Which arm reached the margin at ``x``, in words."""
        k = int(np.argmin(np.abs(np.sin(x[self.index]))))
        elbow = math.degrees(float(x[self.index[k]]))
        return (
            f"arm {self.labels[k]}'s elbow came within {self.margin_deg:g} deg of straight "
            f"(at {elbow:.2f} deg): a singularity, where the arm cannot follow its reference"
        )


# ---------------------------------------------------------------------- the gripper
def static_compression(params, F: float) -> float:
    """The compression (m) at which the contact law ``params`` holds ``F`` (N) at rest: the
    root of its switch (:func:`ffdock.grasp.contact_switch`, ``delta_dot = 0``) less ``F``."""
    from scipy.optimize import brentq

    def f(delta):
        return contact_switch(params, delta, 0.0) - F

    hi = 1e-3
    while f(hi) < 0.0 and hi < 1e6:
        hi *= 2.0
    return float(brentq(f, 0.0, hi, xtol=1e-12))


def soft_gripper_before(system: DockingSystem) -> list[Note]:
    """A ``soft_gripper`` note at ``t = 0`` for each arm whose law needs more compression at
    its set-point than its face's distance from the object's centre."""
    out = []
    for k, face in enumerate(system.faces):
        F = float(system.grasp.set_points[k])
        delta = static_compression(system.scenario.contact, F)
        if delta > face.offset:
            out.append(
                Note(
                    "soft_gripper",
                    system.robot.tips[k],
                    0.0,
                    f"arm {system.labels[k]}'s gripper is too soft for its object: holding "
                    f"{F:g} N takes {delta:.3f} m of compression, more than the face's "
                    f"{face.offset:.3f} m from the object's centre (the tip would pass it)",
                )  # fmt: skip
            )
    return out


# ---------------------------------------------------------------------- the links
def link_segments(
    robot: Robot, q: np.ndarray, tip: np.ndarray, joints: np.ndarray | None = None
) -> list[np.ndarray]:
    """Each arm's links as planar segments, from Pinocchio's placements: per arm an
    ``(N, n_links + 1, 2)`` array of its revolute joints' origins from the shoulder out (at
    the configurations ``q``, (N, nq)), then its tip, ``tip`` (N, n_arms, 2), the run's tip
    positions (Pinocchio's frame placements).

    ``joints`` (N, n_joints, 2): the actuated joints' origins at ``q`` as the run's pass over
    its samples recorded them (:meth:`ffdock.system.DockingSystem.samples`, Pinocchio's
    forward kinematics, in ``robot.joint_names`` order); without them they are read from
    Pinocchio's world Jacobian, one call a sample."""
    model, data = robot.model, robot.model.createData()
    chains = []
    for frame in robot.tip_frames:
        j, chain = model.frames[frame].parentJoint, []
        while model.parents[j] > 0:  # up to the joint on the root body
            if model.joints[j].shortname().startswith("JointModelR"):  # a slider: no origin
                chain.append(j)
            j = model.parents[j]
        chains.append(chain[::-1])
    ids = [j for chain in chains for j in chain]
    if joints is not None:  # Pinocchio's joint j is joint_names[j - 2] (after the root)
        xy = joints[:, [j - 2 for j in ids]]
    else:
        cols = [model.joints[j].idx_v for j in ids]  # each a revolute joint's velocity column
        J = np.empty((len(q), 6, model.nv))
        for i, qi in enumerate(q):  # one call a sample: reading each oMi costs 5x it
            J[i] = pin.computeJointJacobians(model, data, qi)
        # A revolute joint's column of the world Jacobian is its twist at the world's
        # origin, (v, w) = (p x w, w) for its axis w through its origin p: p = w x v / |w|^2
        # in the plane.
        v, w = J[:, :3][:, :, cols], J[:, 3:][:, :, cols]
        origin = np.cross(w, v, axis=1) / np.einsum("nij,nij->nj", w, w)[:, None, :]
        xy = np.moveaxis(origin[:, :2], 1, 2)  # (N, joints, 2)
    out, at = [], 0
    for arm, chain in enumerate(chains):
        out.append(np.concatenate([xy[:, at : at + len(chain)], tip[:, arm, None]], axis=1))
        at += len(chain)
    return out


def segments_cross(a0, a1, b0, b1) -> np.ndarray:
    """Whether the planar segments ``a0 a1`` and ``b0 b1`` (..., 2) intersect: each pair's
    end points on opposite sides of (or on) the other's line."""

    def side(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
            r[..., 0] - p[..., 0]
        )

    return (side(a0, a1, b0) * side(a0, a1, b1) <= 0.0) & (
        side(b0, b1, a0) * side(b0, b1, a1) <= 0.0
    )


def run_warnings(
    system: DockingSystem, result: Result, joints: np.ndarray | None = None
) -> list[Note]:
    """What the recorded run shows of conditions the model does not describe, the first
    instant of each per arm (or pair of arms): a compression deeper than the face's
    distance from the object's centre (``soft_gripper``), two arms' links crossing
    (``links_cross``, in the plane: arms in space pass above and below each other, which
    this check does not tell from a crossing). ``joints``: the joints' origins at the samples, if the run's pass
    recorded them (:func:`link_segments`)."""
    out, t, tips, labels = [], result.t, system.robot.tips, system.labels
    for k, face in enumerate(system.faces):
        deep = np.flatnonzero(result.compression[:, k] > face.offset)
        if deep.size:
            i = deep[0]
            out.append(
                Note(
                    "soft_gripper",
                    tips[k],
                    float(t[i]),
                    f"arm {labels[k]}'s tip passed {face.offset:.3f} m into the object at "
                    f"t = {t[i]:.3f} s, beyond its centre (compression "
                    f"{result.compression[:, k].max():.3f} m at most): the gripper is too soft",
                )  # fmt: skip
            )
    if not t.size or system.space:  # links crossing in the plane: arms in space pass apart
        return out
    links = link_segments(system.robot, result.q, result.tip[..., :2], joints)
    n = len(links)
    for a in range(n):
        for b in range(a + 1, n):
            pa, pb = links[a], links[b]
            hit = np.zeros(t.size, dtype=bool)
            for i in range(pa.shape[1] - 1):
                for j in range(pb.shape[1] - 1):
                    hit |= segments_cross(pa[:, i], pa[:, i + 1], pb[:, j], pb[:, j + 1])
            if hit.any():
                i = int(np.argmax(hit))
                out.append(
                    Note(
                        "links_cross",
                        tips[a],
                        float(t[i]),
                        f"the links of arms {labels[a]} and {labels[b]} cross at "
                        f"t = {t[i]:.3f} s (the model has no contact between links)",
                    )  # fmt: skip
                )
    return out


def print_notes(notes) -> None:
    """Each note as one ``ffdock: note: ...`` line on stderr."""
    for note in notes:
        print(f"ffdock: note: {note.message}", file=sys.stderr)


def note_grasp(system: DockingSystem) -> None:
    """One line on stderr before the run where no squeeze holds every arm in the band, and
    in space where the path turns the object about its grip axis, about which two point
    contacts exert no torque (:meth:`ffdock._paths3.WaypointPath3.grip_axis_warning`, from
    the object's pose at ``t = 0``)."""
    if not system.grasp.holds:
        note = system.grasp.note(system.labels, system.scenario.force_limit.F_lim)
        print(f"ffdock: note: {note}", file=sys.stderr)
    warn = getattr(system.path, "grip_axis_warning", None) if system.space else None
    if warn is not None:
        message = warn(system.obj0)
        if message:
            print(f"ffdock: warning: {message}", file=sys.stderr)
