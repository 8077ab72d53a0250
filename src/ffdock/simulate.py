"""Grasp and docking simulation: robot + controllers + floating object, integrated piecewise.

State vector (the one place it is described)
--------------------------------------------
``x = [closed loop | object | Y]``:

==========================  ======  ===========================================
block                       size    content
==========================  ======  ===========================================
closed loop                 see     robot ``qm`` (x, y, phi, joint angles) and
                            below   Pinocchio ``v``; per arm the foundation pose
                                    and velocity and the error integral ``z``
                                    (:class:`ffdock.impedance.ClosedLoop`)
object pose                 3       ``(x, y, phi)`` world, m and rad
object velocity             3       ``(x_dot, y_dot, phi_dot)``
Y                           2       Eq 15's force-error integral of each arm, N s
==========================  ======  ===========================================

For the paper's robot (nv = 7, two arms, nf = 3, d = 2) that is
14 + 2 x 8 + 6 + 2 = 38 states. :class:`StateLayout` holds the slices.

Hybrid integration
------------------
Inside a *piece* the discrete modes are held: the phase (grasp or dock), each
arm's switch ``swi`` of Eq 14 and each contact's in-contact flag. The
right-hand side is smooth there, so DOP853 keeps its order. Terminal solver
events stop a piece exactly where a mode changes: ``F = F_lim`` (the gamma
switch), loss or onset of contact (:func:`ffdock.grasp.contact_switch`); the
phase changes at ``t0``, where the reference velocity jumps and the
integration restarts. A non-terminal event records where the normal force
crosses the crush limit. A mode switch fires where its function has passed zero
by :data:`SWITCH_HYSTERESIS` (1e-9 N), so that round-off where a piece starts,
on the zero that began it, cannot switch the mode straight back.

The right-hand side
-------------------
:meth:`DockingSystem.rhs` makes one Pinocchio pass in Python and hands the
rest of the evaluation to :class:`ffdock._rhs.DockingRhs`, compiled from
Cython: the contacts of :mod:`ffdock.grasp`, Eqs 14-15 of
:mod:`ffdock.impedance`, the references of Eqs 16-19, the closed loop of
:class:`ffdock.impedance.ClosedLoop` and the object's motion. Those Python
functions define it; ``tests/test_rhs.py`` checks the compiled one against
their composition. Events, diagnostics and post-processing use the Python
functions directly.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from . import dynamics as dy
from .errors import InputError, InstallError, SimulationError, SimulationInterrupted
from .grasp import Contact, _contact_terms, contact_force
from .impedance import ClosedLoop, gamma
from .io import atomic_write_bytes, atomic_write_text
from .scenario import Scenario, scenario_to_dict

__all__ = [
    "CSV_COLUMNS",
    "SERIES",
    "DockingSystem",
    "Event",
    "Mode",
    "Result",
    "StateLayout",
    "simulate",
]

#: Columns of ``trajectory.csv``, in order (SI units, radians).
CSV_COLUMNS = (
    "t",
    "phase",
    "x_ref_R",
    "y_ref_R",
    "x_R",
    "y_R",
    "x_ref_L",
    "y_ref_L",
    "x_L",
    "y_L",
    "F_R",
    "F_L",
    "gamma_R",
    "gamma_L",
    "base_x",
    "base_y",
    "base_phi",
    "obj_x",
    "obj_y",
    "obj_phi",
    "p_x",
    "p_y",
    "L_z",
)

PHASES = ("grasp", "dock")

#: The time-major series of a :class:`Result`, as ``trajectory.npz`` stores them.
SERIES = (
    "t", "phase", "state", "q", "base", "tip", "tip_ref", "force", "tangential",
    "compression", "gamma", "obj", "momentum", "momentum_object",
)  # fmt: skip

#: A velocity (m/s or rad/s) above which the run is declared diverged.
V_RUNAWAY = 1e3

#: How far (N) a mode-switch function must pass zero to switch: well above the
#: round-off of the contact and force functions (about 1e-14 N for the paper's robot),
#: far below anything physical (it delays a switch by 1e-9 N over the function's rate).
SWITCH_HYSTERESIS = 1e-9

#: Right-hand sides whose contacts DockingSystem keeps: a step's end and the dense output's three.
_CACHE_SIZE = 4
#: Positions in the tuples of :func:`ffdock.grasp._contact_terms`.
_NORMAL, _SWITCH = 2, 7


class Event(NamedTuple):
    """Something that happened during a run."""

    t: float
    """Simulated time, s."""
    kind: str
    """``force_control_on``/``_off`` (F crosses F_lim), ``contact_on``/``contact_lost``,
    ``grasp_lost`` (contact lost after the grasp was made), ``crush`` (F above the
    crush limit), ``phase_dock`` (t0)."""
    arm: str
    """Tip frame name, or ``""`` for both."""


class Mode(NamedTuple):
    """Discrete state held constant within one piece."""

    phase: int
    swi: tuple[int, int]
    contact: tuple[bool, bool]


@dataclass(frozen=True, slots=True)
class StateLayout:
    """Slices of the state vector (see the module docstring)."""

    loop: slice
    qm: slice
    v: slice
    obj_pose: slice
    obj_vel: slice
    y: slice
    size: int

    @classmethod
    def for_loop(cls, loop: ClosedLoop) -> StateLayout:
        n, nv = loop.size, loop.nv
        return cls(
            loop=slice(0, n),
            qm=slice(0, nv),
            v=slice(nv, 2 * nv),
            obj_pose=slice(n, n + 3),
            obj_vel=slice(n + 3, n + 6),
            y=slice(n + 6, n + 8),
            size=n + 8,
        )


class DockingSystem:
    """The paper's system for one scenario: robot, controllers, object, contacts, references.

    Owns its Pinocchio data (through its :class:`ClosedLoop`). Build one per
    simulation; :func:`simulate` does.
    """

    def __init__(self, scenario: Scenario):
        self.scenario = sc = scenario
        urdf = sc.robot.urdf or None
        self.robot = dy.load_robot(urdf, tips=sc.robot.tips)
        if self.robot.task_dim != 2:
            raise InputError("robot.urdf", "is not a planar robot", "expected a planar root joint")
        ini = sc.initial
        joints = dict(ini.joints_deg)
        if set(joints) != set(self.robot.joint_names):
            raise InputError(
                "initial.joints_deg",
                f"names {sorted(joints)}",
                f"expected exactly the robot's joints {sorted(self.robot.joint_names)}",
            )
        self.q0 = dy.q_from_paper(
            self.robot,
            (ini.base_x, ini.base_y, math.radians(ini.base_phi_deg)),
            {k: math.radians(v) for k, v in joints.items()},
        )
        data = self.robot.data()
        self.tip0 = np.array(
            [dy.tip_position(self.robot, data, self.q0, t) for t in self.robot.tips]
        )
        axis = self.tip0[0] - self.tip0[1]
        self.width = float(np.linalg.norm(axis))
        if self.width < 1e-6:
            raise InputError(
                "initial.joints_deg",
                "puts both tips at the same point",
                "expected tips apart, touching the object's two faces",
            )
        self.axis = axis / self.width  # object x-axis, from arm 1's tip to arm 0's
        # Each tip squeezes towards the object's centre; that is also its grasp normal.
        self.squeeze = np.array([-self.axis, self.axis])
        self.loop = ClosedLoop(self.robot, sc.controller, sc.foundation, normals=self.squeeze)
        self.layout = StateLayout.for_loop(self.loop)
        self._obj = self.layout.obj_pose.start  # object pose, velocity, then Y: contiguous
        assert self.layout.obj_vel.start == self._obj + 3 and self.layout.y.start == self._obj + 6
        self.sides = (1, -1)
        self.nfev = 0
        self._max_nfev = sc.solver.max_nfev
        self._t_within_budget = 0.0  # end of the last step within solver.max_nfev
        # The contacts of the last _CACHE_SIZE right-hand sides, a ring (see _contact_values).
        self._recent: list[tuple] = [(None, None, None, None)] * _CACHE_SIZE
        self._recent_next = 0
        self._compiled = _compiled_rhs(_compiled_rhs_arguments(self))
        self._q = np.zeros(self.robot.nq)  # Pinocchio's q, written by the kernel

    # ------------------------------------------------------------------ references
    def reference(self, t: float, phase: int) -> tuple[np.ndarray, np.ndarray]:
        """Reference tip velocities (2, 2) m/s and accelerations (2, 2) m/s^2 (Eqs 16-19).

        Grasp (phase 0): each tip moves towards the object's centre at ``A``.
        Dock (phase 1): both tips move along the half circle at ``R``.
        """
        tr = self.scenario.trajectory
        if phase == 0:
            return self.scenario.trajectory.A * self.squeeze, np.zeros((2, 2))
        w, tau = tr.omega, t - tr.t0
        c, s = math.cos(w * tau), math.sin(w * tau)
        return np.tile([tr.R * c, tr.R * s], (2, 1)), np.tile([-tr.R * w * s, tr.R * w * c], (2, 1))

    def reference_position(self, t: np.ndarray) -> np.ndarray:
        """Reference tip positions (N, 2, 2) m: the integral of :meth:`reference` from the initial tips."""
        tr = self.scenario.trajectory
        t = np.asarray(t, dtype=float)
        grasp_t = np.minimum(t, tr.t0)[:, None, None]
        out = self.tip0[None] + tr.A * self.squeeze[None] * grasp_t
        tau = np.maximum(t - tr.t0, 0.0)
        w = tr.omega
        dock = (tr.R / w) * np.stack([np.sin(w * tau), 1.0 - np.cos(w * tau)], axis=-1)
        return out + dock[:, None, :]

    def initial_state(self) -> np.ndarray:
        """State at t = 0: everything at rest, the object centred between the tips."""
        x = np.zeros(self.layout.size)
        x[self.layout.loop] = self.loop.initial_state(self.q0)
        centre = self.tip0.mean(axis=0)
        x[self.layout.obj_pose] = [centre[0], centre[1], math.atan2(self.axis[1], self.axis[0])]
        return x

    # ------------------------------------------------------------------ physics
    def contacts(self, t: float, x: np.ndarray, mode: Mode):
        """Kinematics at ``(t, x)``: tip positions and velocities (2, 2) and both :class:`Contact`."""
        pos, vel, cs = self._contact_values(t, x, mode)
        contacts = [Contact(np.array(c[:2]), *c[2:]) for c in cs]
        return np.reshape(pos, (2, 2)), np.reshape(vel, (2, 2)), contacts

    def _contact_values(self, t: float, x: np.ndarray, mode: Mode):
        """Tips (flat) and both contacts as ``_contact_terms`` returns them, at ``(t, x)``, for the events.

        The solver calls the event functions at the end of every step, on the
        array it evaluated the right-hand side on before the three evaluations
        of DOP853's dense output: those come from the last :data:`_CACHE_SIZE`
        right-hand sides (``x`` by identity, and ``t``, ``mode``). Other states
        (the solver's while it locates an event) run the tips' kinematics only.
        """
        for entry in self._recent:
            if entry[0] is x and entry[1] == t and entry[2] == mode:
                return entry[3]
        self.loop._update_tips(x)
        return self._contacts_at(t, x, x.tolist(), mode)

    def _contacts_at(self, t: float, x: np.ndarray, xs: list, mode: Mode):
        """:meth:`_contact_values` from the tips the closed loop has just computed at ``x``."""
        loop, cp, o = self.loop, self.scenario.contact, self._obj
        pos, vel = loop._pos, loop._vel
        ox, oy, phi, ovx, ovy, omega = xs[o : o + 6]
        c, s, half = math.cos(phi), math.sin(phi), 0.5 * self.width
        cs = []
        for k, side in enumerate(self.sides):
            i = 2 * k
            cs.append(
                _contact_terms(
                    cp,
                    pos[i],
                    pos[i + 1],
                    vel[i],
                    vel[i + 1],
                    ox,
                    oy,
                    side * c,
                    side * s,
                    ovx,
                    ovy,
                    omega,
                    half,
                    mode.contact[k],
                )
            )
        values = (pos, vel, cs)
        self._remember(x, t, mode, values)
        return values

    def rhs(self, t: float, x: np.ndarray, mode: Mode) -> np.ndarray:
        """Time derivative of the whole state with the modes held (counted in ``nfev``).

        One Pinocchio pass at ``x`` (``computeAllTerms``: M, h, the joint
        Jacobians and their time variation; then the tips' frames and
        Jacobians), then the compiled rest (:mod:`ffdock._rhs`): the contacts,
        Eqs 14-15, the references, the closed loop and the object.
        """
        self.nfev += 1
        model, data, nv, kernel = self.robot.model, self.loop.data, self.loop.nv, self._compiled
        q = self._q
        kernel.configuration(x, q)
        pin.computeAllTerms(model, data, q, x[nv : 2 * nv])
        pin.updateFramePlacements(model, data)
        J0, J1, dJ0, dJ1 = (get() for get in self.loop._tip_jacobians)  # (6, nv), LWA
        (s0, s1), (c0, c1) = mode.swi, mode.contact
        dx = kernel.rhs(t, x, J0, J1, dJ0, dJ1, mode.phase, s0, s1, c0, c1)
        terms = kernel.terms.tolist()
        self._remember(x, t, mode, (terms[:4], terms[4:8], (terms[8:16], terms[16:])))
        return dx

    def _remember(self, x: np.ndarray, t: float, mode: Mode, values: tuple) -> None:
        """Keep the contacts ``values`` at ``(t, x, mode)`` in the ring that events read."""
        i = self._recent_next
        self._recent[i] = (x, t, mode, values)  # holding x keeps its identity unique
        self._recent_next = (i + 1) % _CACHE_SIZE

    def events(self, mode: Mode):
        """Solver event functions for a piece in ``mode``, and what each one means.

        A mode switch (``F = F_lim``, contact on or off) fires where its function
        has passed zero by :data:`SWITCH_HYSTERESIS`, not at zero itself: a piece
        starts where the function that began it is zero, and round-off there
        (about 1e-14 N) must not end the new mode at once.
        """
        ap, cp = self.scenario.adaptive, self.scenario.contact
        evs, meaning = [], []
        for k in range(2):
            # A falling function (direction -1) ends its mode at -SWITCH_HYSTERESIS, a rising one at +.
            d_swi, d_touch = (-1.0 if mode.swi[k] else 1.0), (-1.0 if mode.contact[k] else 1.0)

            def force(t, x, k=k, shift=ap.F_lim + d_swi * SWITCH_HYSTERESIS):
                return self._contact_values(t, x, mode)[2][k][_NORMAL] - shift

            force.terminal, force.direction = True, d_swi
            evs.append(force)
            meaning.append(("swi", k))

            def touch(t, x, k=k, shift=d_touch * SWITCH_HYSTERESIS):
                return self._contact_values(t, x, mode)[2][k][_SWITCH] - shift

            touch.terminal, touch.direction = True, d_touch
            evs.append(touch)
            meaning.append(("contact", k))

            def crush(t, x, k=k):
                return self._contact_values(t, x, mode)[2][k][_NORMAL] - cp.crush_limit

            crush.terminal, crush.direction = False, 1.0
            evs.append(crush)
            meaning.append(("crush", k))

        def runaway(t, x):
            return V_RUNAWAY - np.abs(x[self.layout.v]).max()

        runaway.terminal, runaway.direction = True, -1.0
        evs.append(runaway)
        meaning.append(("runaway", -1))

        def budget(t, x):
            # The solver calls the events once at the end of every accepted step. While
            # evaluations remain this is 1; on the first step end past solver.max_nfev it is
            # negative and zero at the end of the step before, where the piece then stops
            # with all it computed (a step can overrun the budget by its own evaluations).
            if self.nfev <= self._max_nfev:
                self._t_within_budget = t
                return 1.0
            return self._t_within_budget - t

        budget.terminal, budget.direction = True, -1.0
        evs.append(budget)
        meaning.append(("budget", -1))
        return evs, meaning

    def initial_mode(self, x: np.ndarray) -> Mode:
        """Modes at t = 0: a contact touching with zero force counts as in contact."""
        pos, vel = self.loop.kinematics(x)
        lay, cp = self.layout, self.scenario.contact
        body = (x[lay.obj_pose], x[lay.obj_vel])
        touching = []
        for k in range(2):
            c = contact_force(cp, (pos[k], vel[k]), body, 0.5 * self.width, self.sides[k])
            touching.append(c.compression >= -1e-12 and c.switch >= -SWITCH_HYSTERESIS)
        return Mode(0, (0, 0), (touching[0], touching[1]))


def _compiled_rhs(arguments: dict):
    """The compiled rest of :meth:`DockingSystem.rhs`, :class:`ffdock._rhs.DockingRhs`."""
    try:
        from . import _rhs
    except ImportError as exc:
        raise InstallError(
            f"ffdock's compiled right-hand side is not built ({exc}); install ffdock with pip "
            "(it needs a C compiler), or run `python hatch_build.py` in a checkout"
        ) from None
    # In a checkout the source sits beside the built module (wheels leave it out).
    source, built = Path(__file__).with_name("_rhs.pyx"), Path(_rhs.__file__)
    if source.exists() and source.stat().st_mtime > built.stat().st_mtime:
        raise InstallError(
            f"{built.name} is older than {source.name}: rebuild it with `python hatch_build.py`"
        )
    return _rhs.DockingRhs(**arguments)


def _compiled_rhs_arguments(system: DockingSystem) -> dict:
    """The constants and live views of Pinocchio's data that ``DockingRhs`` is built from."""
    # Two arms and a planar root, as the kernel assumes: RobotSpec checks the first,
    # DockingSystem's task_dim == 2 the second.
    loop, robot, sc = system.loop, system.robot, system.scenario
    ctrl, fnd, ap, cp, tr = sc.controller, sc.foundation, sc.adaptive, sc.contact, sc.trajectory
    data = loop.data
    return dict(
        nv=loop.nv,
        nb=loop.nb,
        q_f_offsets=[s_q_f.start for s_q_f, _, _ in loop.arm_slices],
        obj_offset=system.layout.obj_pose.start,
        size=system.layout.size,
        M=data.M,
        nle=data.nle,
        tips=[data.oMf[f].translation for f in robot.tip_frames],
        base=data.oMi[1].translation,
        scale=loop._scale,
        normals=loop._normals,
        M_c=ctrl.M_c,
        R_c=ctrl.R_c,
        K_c=ctrl.K_c,
        mu=ctrl.mu,
        beta=ctrl.beta,
        K_F=fnd.K_f,
        R_F=fnd.R_f,
        MF=loop.MF,
        K_g=cp.K_g,
        R_g=cp.R_g,
        K_p=cp.K_p,
        R_p=cp.R_p,
        half_width=0.5 * system.width,
        sides=system.sides,
        F_lim=ap.F_lim,
        K_ini=ap.K_ini,
        K_GP=ap.K_GP,
        K_GI=ap.K_GI,
        tau_r=ap.tau_r,
        obj_mass=sc.object.mass,
        obj_inertia=sc.object.inertia,
        grasp_v_ref=(tr.A * system.squeeze).reshape(-1),
        R=tr.R,
        omega=tr.omega,
        t0=tr.t0,
    )


# --------------------------------------------------------------------------- result


def _frozen(a) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True, kw_only=True)
class Result:
    """A run, sampled every ``scenario.solver.sample_dt`` (time-major arrays, read-only).

    Arms are indexed 0 (``tips[0]``, the right arm in the paper) and 1 (left).
    All quantities are SI, world frame, angles in radians.
    """

    scenario: Scenario
    tips: tuple[str, ...]
    urdf: str
    t: np.ndarray
    """(N,) sample times, s."""
    phase: np.ndarray
    """(N,) ``"grasp"`` or ``"dock"``."""
    state: np.ndarray
    """(N, n_state) full state, laid out as :class:`StateLayout`."""
    q: np.ndarray
    """(N, nq) Pinocchio configurations of the robot."""
    base: np.ndarray
    """(N, 3) base pose (X_CM, Y_CM, phi)."""
    tip: np.ndarray
    """(N, 2, 2) actual tip positions [sample, arm, xy]."""
    tip_ref: np.ndarray
    """(N, 2, 2) reference tip positions."""
    force: np.ndarray
    """(N, 2) normal (gripping) force magnitudes, N."""
    tangential: np.ndarray
    """(N, 2) pad forces along the face tangent, N."""
    compression: np.ndarray
    """(N, 2) gripper compression, m (negative: tip off the face)."""
    gamma: np.ndarray
    """(N, 2) foundation compensation gain of Eq 14."""
    obj: np.ndarray
    """(N, 3) object pose."""
    momentum: np.ndarray
    """(N, 3) total p_x, p_y (kg m/s) and L_z about the world origin (kg m^2/s), robot + object."""
    momentum_object: np.ndarray
    """(N, 3) the object's own p_x, p_y, L_z."""
    obj_width: float
    """Uncompressed object width, m."""
    F_lim: float
    """Force limit, N."""
    events: tuple[Event, ...]
    status: str
    """``"ok"`` or ``"failed"``."""
    message: str = ""
    """Why the run failed (empty if it did not)."""
    t_fail: float | None = None
    nfev: int = 0
    """Right-hand-side evaluations by the solver."""
    n_pieces: int = 0
    wall_time_s: float = 0.0
    """Wall time spent in :func:`simulate`, s."""

    @property
    def friction_ratio(self) -> np.ndarray:
        """(N, 2) |F_t| / F, the friction coefficient a friction grasp would need (nan without force)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.force > 0, np.abs(self.tangential) / self.force, np.nan)

    def tracking_error(self) -> np.ndarray:
        """(N, 2) distance between actual and reference tip, m."""
        return np.linalg.norm(self.tip - self.tip_ref, axis=-1)

    def momentum_drift(self) -> dict[str, float]:
        """Largest change of total momentum, absolute and relative to what the object carried."""
        d = np.abs(self.momentum - self.momentum[0])
        p_scale = max(float(np.linalg.norm(self.momentum_object[:, :2], axis=1).max()), 1e-300)
        l_scale = max(float(np.abs(self.momentum_object[:, 2]).max()), 1e-300)
        lin = float(np.linalg.norm(self.momentum[:, :2] - self.momentum[0, :2], axis=1).max())
        return {
            "linear_abs": lin,
            "angular_abs": float(d[:, 2].max()),
            "linear_rel": lin / p_scale,
            "angular_rel": float(d[:, 2].max()) / l_scale,
        }

    def summary(self) -> dict:
        """Headline figures of the run (what ``summary.json`` holds)."""
        names = self.tips
        first = {}
        for k, name in enumerate(names):
            hit = np.nonzero(self.force[:, k] >= self.F_lim)[0]
            on = [e.t for e in self.events if e.kind == "force_control_on" and e.arm == name]
            first[name] = on[0] if on else (float(self.t[hit[0]]) if hit.size else None)
        dock = self.phase == "dock"
        docking_force = {}
        for k, name in enumerate(names):
            f = self.force[dock, k]
            docking_force[name] = (
                {"min": float(f.min()), "max": float(f.max()), "mean": float(f.mean())}
                if f.size
                else None
            )
        err = self.tracking_error()
        tracking = {
            ph: {
                name: (float(err[self.phase == ph, k].max()) if np.any(self.phase == ph) else None)
                for k, name in enumerate(names)
            }
            for ph in PHASES
        }
        kinds = {e.kind for e in self.events}
        return {
            "scenario": self.scenario.name,
            "status": self.status,
            "t_fail": self.t_fail,
            "reason": self.message,
            "t_end": float(self.t[-1]) if self.t.size else 0.0,
            "F_lim": self.F_lim,
            "first_time_at_F_lim": first,
            "docking_force": docking_force,
            "max_tracking_error": tracking,
            "base_rotation_end_rad": float(self.base[-1, 2] - self.base[0, 2])
            if self.t.size
            else 0.0,
            "base_rotation_end_deg": (
                math.degrees(self.base[-1, 2] - self.base[0, 2]) if self.t.size else 0.0
            ),
            "momentum_drift": self.momentum_drift() if self.t.size else None,
            "grasp_lost": "grasp_lost" in kinds,
            "crushed": "crush" in kinds,
            "events": [{"t": e.t, "kind": e.kind, "arm": e.arm} for e in self.events],
            "n_pieces": self.n_pieces,
            "nfev": self.nfev,
            "wall_time_s": self.wall_time_s,
        }

    def csv_rows(self):
        """Rows of ``trajectory.csv`` (without the header), as lists of values."""
        for i in range(self.t.size):
            tr, ta = self.tip_ref[i], self.tip[i]
            yield [
                self.t[i],
                self.phase[i],
                tr[0, 0],
                tr[0, 1],
                ta[0, 0],
                ta[0, 1],
                tr[1, 0],
                tr[1, 1],
                ta[1, 0],
                ta[1, 1],
                self.force[i, 0],
                self.force[i, 1],
                self.gamma[i, 0],
                self.gamma[i, 1],
                *self.base[i],
                *self.obj[i],
                *self.momentum[i],
            ]

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write ``trajectory.csv``, ``trajectory.npz`` and ``summary.json`` atomically.

        Returns the paths written, by name.
        """
        import csv
        import io

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(CSV_COLUMNS)
        for row in self.csv_rows():
            writer.writerow([v if isinstance(v, str) else repr(float(v)) for v in row])
        paths = {
            "csv": directory / "trajectory.csv",
            "npz": directory / "trajectory.npz",
            "summary": directory / "summary.json",
        }
        atomic_write_text(paths["csv"], buf.getvalue())
        npz = io.BytesIO()
        arrays = {name: getattr(self, name) for name in SERIES}
        np.savez_compressed(npz, columns=np.array(CSV_COLUMNS), **arrays)
        atomic_write_bytes(paths["npz"], npz.getvalue())
        summary = self.summary()
        summary["scenario_values"] = scenario_to_dict(self.scenario)
        atomic_write_text(
            paths["summary"],
            json.dumps(summary, indent=2, allow_nan=False, default=_json_default) + "\n",
        )
        return paths


def _json_default(obj):
    if isinstance(obj, np.floating | np.integer):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


# --------------------------------------------------------------------------- simulate


@dataclass
class _Recorder:
    """Samples collected piece by piece."""

    system: DockingSystem
    grid: np.ndarray
    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    next_index: int = 0

    def add(self, sol, t_a: float, t_b: float, mode: Mode, last: bool):
        grid = self.grid
        j = self.next_index
        k = np.searchsorted(grid, t_b, side="right" if last else "left")
        ts = grid[j:k]
        ts = ts[ts >= t_a - 1e-12]
        if ts.size:
            self.t.append(ts)
            self.x.append(sol.sol(ts).T)
            self.modes.extend([mode] * ts.size)
        self.next_index = k


def _derived(system: DockingSystem, t: np.ndarray, X: np.ndarray, modes: list[Mode]):
    """Per-sample diagnostics from states (tips, forces, gamma, momentum).

    The robot's tips and momentum come from Pinocchio sample by sample
    (:func:`_robot_samples`); the contacts and gamma are evaluated with NumPy
    once per run of samples that share a mode.
    """
    lay, robot, ap = system.layout, system.robot, system.scenario.adaptive
    op, cp = system.scenario.object, system.scenario.contact
    n = t.size
    qm, v = X[:, lay.qm], X[:, lay.v]
    q = np.empty((n, robot.nq))
    q[:, 0:2], q[:, 2], q[:, 3], q[:, 4:] = (
        qm[:, 0:2],
        np.cos(qm[:, 2]),
        np.sin(qm[:, 2]),
        qm[:, 3:],
    )
    tip, tip_vel, mom_robot = _robot_samples(robot, q, v)
    (ox, oy, ophi), (vx, vy, w) = X[:, lay.obj_pose].T, X[:, lay.obj_vel].T
    force, tang, comp, gam = (np.empty((n, 2)) for _ in range(4))
    half = 0.5 * system.width
    start = 0
    for mode, run in itertools.groupby(modes):
        s = slice(start, start + len(list(run)))
        start = s.stop
        for k in range(2):
            side = system.sides[k]
            (_, _, normal, tangential, delta, *_) = _contact_terms(
                cp, tip[s, k, 0], tip[s, k, 1], tip_vel[s, k, 0], tip_vel[s, k, 1], ox[s], oy[s],
                side * np.cos(ophi[s]), side * np.sin(ophi[s]), vx[s], vy[s], w[s], half,
                mode.contact[k], minimum=np.minimum, maximum=np.maximum,
            )  # fmt: skip
            force[s, k], tang[s, k], comp[s, k] = normal, tangential, delta
            gam[s, k] = gamma(ap, force[s, k], X[s, lay.y.start + k], mode.swi[k])
    mom_obj = np.stack(
        [op.mass * vx, op.mass * vy, op.inertia * w + op.mass * (ox * vy - oy * vx)], axis=-1
    )
    return q, tip, force, tang, comp, gam, mom_robot + mom_obj, mom_obj


def _robot_samples(robot: dy.Robot, q: np.ndarray, v: np.ndarray):
    """Tip positions and velocities (n, n_tips, 2) and momentum ``(p_x, p_y, L_z)`` (n, 3).

    One Pinocchio pass per sample (``computeCentroidalMomentum``: forward
    kinematics with ``v``, the centre of mass and the centroidal momentum), then
    the tip placements and velocities from it; ``L_z`` is shifted from the centre
    of mass to the world origin, as :func:`ffdock.dynamics.momentum` does. The
    placements, the CoM and the momentum are read through views into
    ``data``, which Pinocchio overwrites in place, and leave NumPy once per
    sample as one row of floats.
    """
    model, data, frames = robot.model, robot.data(), robot.tip_frames
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    placements = [data.oMf[f].translation for f in frames]
    com, h_g = data.com[0], data.hg
    rows = []
    for q_i, v_i in zip(q, v, strict=True):
        pin.computeCentroidalMomentum(model, data, q_i, v_i)
        pin.updateFramePlacements(model, data)
        row = []
        for p in placements:
            row += p.tolist()[:2]
        for f in frames:
            row += pin.getFrameVelocity(model, data, f, lwa).linear.tolist()[:2]
        p_x, p_y, _, _, _, l_g = h_g.vector.tolist()
        c_x, c_y, _ = com.tolist()
        row += (p_x, p_y, l_g + c_x * p_y - c_y * p_x)
        rows.append(row)
    nt = 2 * len(frames)
    out = np.array(rows).reshape(len(rows), 2 * nt + 3)
    tips = out[:, :nt].reshape(-1, len(frames), 2)
    tip_vel = out[:, nt : 2 * nt].reshape(-1, len(frames), 2)
    return tips, tip_vel, out[:, 2 * nt :]


def _build_result(system, rec: _Recorder, events, status, message, t_fail, nfev, n_pieces, t_start):
    sc = system.scenario
    if rec.t:
        t = np.concatenate(rec.t)
        X = np.vstack(rec.x)
    else:
        t, X = np.empty(0), np.empty((0, system.layout.size))
    q, tip, force, tang, comp, gam, mom, mom_obj = _derived(system, t, X, rec.modes)
    base = X[:, system.layout.qm][:, :3] if t.size else np.empty((0, 3))
    phase = np.array([PHASES[m.phase] for m in rec.modes], dtype="<U5")
    wall = time.perf_counter() - t_start
    return Result(
        scenario=sc,
        tips=system.robot.tips,
        urdf=system.robot.source,
        t=_frozen(t),
        phase=_frozen(phase),
        state=_frozen(X),
        q=_frozen(q),
        base=_frozen(base),
        tip=_frozen(tip),
        tip_ref=_frozen(system.reference_position(t)),
        force=_frozen(force),
        tangential=_frozen(tang),
        compression=_frozen(comp),
        gamma=_frozen(gam),
        obj=_frozen(X[:, system.layout.obj_pose]),
        momentum=_frozen(mom),
        momentum_object=_frozen(mom_obj),
        obj_width=system.width,
        F_lim=sc.adaptive.F_lim,
        events=tuple(events),
        status=status,
        message=message,
        t_fail=t_fail,
        nfev=nfev,
        n_pieces=n_pieces,
        wall_time_s=wall,
    )


#: An event function this close to zero (N) where a piece stops switches there too.
_SIMULTANEOUS = 1e-9


def _fired(sol, i: int, t_new: float, event, kind: str, x_new, switched_at: dict, k: int) -> bool:
    """Whether terminal event ``i`` (of ``kind``, arm ``k``) happened where the piece ``sol`` stopped.

    Either the solver found it at ``t_new``, or it is a mode switch whose function is
    past zero there or within ``_SIMULTANEOUS`` of it: it crosses with the event that
    stopped the piece, to round-off (two arms reaching F_lim together), and the
    solver reports events only up to the first terminal one. A switch made at
    ``t_new`` already (its function is then zero to round-off) does not count again.
    """
    if sol.t_events[i].size and float(sol.t_events[i][-1]) == t_new:
        return True
    if kind not in ("swi", "contact") or switched_at.get((kind, k)) == t_new:
        return False
    return event(t_new, x_new) * event.direction > -_SIMULTANEOUS


def simulate(scenario: Scenario, *, progress=None) -> Result:
    """Run the grasp and docking manoeuvre of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    progress : callable, optional
        Called as ``progress(t)`` after each piece with the simulated time reached.

    Returns
    -------
    Result
        Sampled every ``scenario.solver.sample_dt`` from 0 to ``t_end``.

    Raises
    ------
    SimulationError
        The solver failed, the step size collapsed (``solver.max_nfev``), the
        state diverged, or the modes chattered. Its ``partial`` attribute is the
        :class:`Result` computed up to ``t`` (``status == "failed"``).
    SimulationInterrupted
        Ctrl-C (KeyboardInterrupt) during the integration; ``partial`` holds the
        pieces completed before it.
    """
    t_start = time.perf_counter()
    system = DockingSystem(scenario)
    sv, tr = scenario.solver, scenario.trajectory
    n_samples = int(round(tr.t_end / sv.sample_dt))
    grid = np.linspace(0.0, n_samples * sv.sample_dt, n_samples + 1)
    grid = grid[grid <= tr.t_end + 1e-12]
    rec = _Recorder(system, grid)
    x = system.initial_state()
    mode = system.initial_mode(x)
    t = 0.0
    events: list[Event] = []
    grasped = [False, False]
    switched_at: dict[tuple[str, int], float] = {}  # when each mode last switched
    nfev = n_pieces = 0
    names = system.robot.tips

    def fail(t_fail, reason):
        result = _build_result(
            system, rec, events, "failed", reason, t_fail, nfev, n_pieces, t_start
        )
        raise SimulationError(t_fail, reason, result)

    for phase, t_stop in ((0, tr.t0), (1, tr.t_end)):
        mode = mode._replace(phase=phase)
        if phase == 1:
            events.append(Event(t, "phase_dock", ""))
        while t < t_stop:
            if n_pieces >= sv.max_events:
                fail(t, f"more than {sv.max_events} solver events (modes chattering)")
            evs, meaning = system.events(mode)
            try:
                with np.errstate(over="raise", invalid="raise", divide="raise"):
                    sol = solve_ivp(
                        partial(system.rhs, mode=mode),
                        (t, t_stop),
                        x,
                        method=sv.method,
                        rtol=sv.rtol,
                        atol=sv.atol,
                        events=evs,
                        dense_output=True,
                    )
            except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
                fail(t, f"the right-hand side could not be evaluated ({exc})")
            except KeyboardInterrupt:
                result = _build_result(
                    system,
                    rec,
                    events,
                    "failed",
                    "interrupted by the user",
                    t,
                    nfev,
                    n_pieces,
                    t_start,
                )
                raise SimulationInterrupted(t, "interrupted by the user", result) from None
            n_pieces += 1
            nfev += sol.nfev
            t_new = float(sol.t[-1])
            last = sol.status == 0 and phase == 1
            if sol.status == -1:
                rec.add(sol, t, t_new, mode, last=False)
                fail(t_new, f"solver failed: {sol.message}")
            x_new = sol.y[:, -1].copy()
            if not np.all(np.isfinite(x_new)):
                fail(t_new, "the state became non-finite")
            rec.add(sol, t, t_new, mode, last=last)
            for i, (kind, k) in enumerate(meaning):
                if kind == "crush":
                    events.extend(Event(float(te), "crush", names[k]) for te in sol.t_events[i])
            if sol.status == 1:
                swi, contact = list(mode.swi), list(mode.contact)
                for i, (kind, k) in enumerate(meaning):
                    if kind == "crush" or not _fired(
                        sol, i, t_new, evs[i], kind, x_new, switched_at, k
                    ):
                        continue
                    switched_at[kind, k] = t_new
                    if kind == "runaway":
                        fail(t_new, f"the state diverged (a velocity exceeded {V_RUNAWAY:g})")
                    if kind == "budget":
                        fail(
                            t_new,
                            f"step size collapsed: {sv.max_nfev} right-hand-side evaluations "
                            f"reached only t = {t_new:.6g} s (the gains make the system too stiff "
                            f'for {sv.method}; try solver.method = "Radau" or softer gains)',
                        )
                    if kind == "swi":
                        swi[k] = 1 - swi[k]
                        if swi[k]:
                            grasped[k] = True
                        else:
                            x_new[system.layout.y.start + k] = (
                                0.0  # Y reset when force control stops
                            )
                        events.append(
                            Event(
                                t_new,
                                "force_control_on" if swi[k] else "force_control_off",
                                names[k],
                            )
                        )
                    else:
                        contact[k] = not contact[k]
                        kind_name = (
                            "contact_on"
                            if contact[k]
                            else ("grasp_lost" if grasped[k] else "contact_lost")
                        )
                        events.append(Event(t_new, kind_name, names[k]))
                        if not contact[k] and swi[k]:
                            swi[k] = 0
                            switched_at["swi", k] = t_new
                            x_new[system.layout.y.start + k] = 0.0
                            events.append(Event(t_new, "force_control_off", names[k]))
                mode = Mode(phase, (swi[0], swi[1]), (contact[0], contact[1]))
            t, x = t_new, x_new
            if progress is not None:
                progress(t)
    events.sort(key=lambda e: e.t)
    return _build_result(system, rec, events, "ok", "", None, nfev, n_pieces, t_start)
