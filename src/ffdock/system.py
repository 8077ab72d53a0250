"""The docking system assembled from its parts, and the layouts its parts imply.

A :class:`DockingSystem` is built from a :class:`~ffdock.scenario.Scenario`:

- the **robot**, any URDF with a planar root; its arms are the scenario's tip
  frames, in order (``robot.tips``), each with a short label (``robot.labels``);
- per arm, in the order its signals flow: its **contact law** (``[contact] law``,
  :mod:`ffdock.grasp`) on the face of the object it presses, its **force sensor**
  (``[sensor]``), its **force-limit law** (``[force_limit] law``) and its
  **controller** (``[controller] law``, :mod:`ffdock.controllers`);
- the **object**, the manoeuvre's **path** (``[path] law``, :mod:`ffdock.paths`), and on a
  robot with a momentum wheel the **attitude** part (``[attitude] law``,
  :mod:`ffdock.attitude`);
- any parts of the user's own (``parts=``, :class:`ffdock.parts.PythonPart`), last.

Each part owns its parameters, its block of the state, its modes, its guards
(with what they switch, :mod:`ffdock.hybrid`), its output series and its energy books
(:mod:`ffdock.books`), all declared by its parameters' class. The state layout, the modes,
the guards and the outputs are derived here from the list of parts, in one order: the
robot, then arm by arm its contact, sensor, force-limit law and controller, then the
object, the path, the attitude part (on a robot with a wheel) and the user's parts. Each
part's compiled block declares the signals it reads and writes (:mod:`ffdock.parts`);
:func:`ffdock.parts.compose` orders them and :class:`ffdock._kernel.DockingKernel` runs
them.

The grasp geometry at ``t = 0`` (readings, section 2, for any number of arms):
the object (at rest, or moving with ``[object] twist0``) is centred at the centroid
of the tips, its x-axis along the outward normal of the first arm's face; each arm
presses a flat face whose outward normal points from the centre to that arm's tip
and whose plane passes through the tip, so that every tip touches its face with zero
force; with ``[contact] gap0`` each face lies that gap further in, along its normal, and
the contact starts open. Each arm's grasp normal (``P = n n^T`` of the controller) and
squeeze direction is the opposite of its face's normal at ``t = 0``, fixed in the world
under the paper's path (the waypoints path turns it with the object's reference pose, the
intercept path with the target's). For two
arms this is the paper's object: midway between the tips, its x-axis along the
line joining them, its width the tips' distance.

:class:`Part` and :class:`Guard`, and the layout that appends the parts' blocks, are defined
in ``ffdock._layout`` and imported from here.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from . import attitude as att
from . import dynamics as dy
from . import space_system as sp
from ._ext import load
from ._layout import Guard, Part, _guards, _Layout
from .composition import blocks_of, check_names, named_books
from .controllers import control_loop
from .errors import InputError
from .external import force_blocks, pushes_object, wrenched_frames
from .grasp import Face, squeeze_set_points
from .hybrid import SWITCH_HYSTERESIS
from .parts import STAGES, PythonPart, View, compose, ports_of
from .scenario import Scenario

_system = load("_system")
_kernel = load("_kernel")
_forces = load("_forces")
_contact3 = load("_contact3")

__all__ = ["IMPULSE_STATES", "PHASES", "DockingSystem", "Guard", "Part"]

#: The manoeuvre's phases (Eqs 16-19), by the value of mode 0; ``"hold"`` (the references
#: at rest after the path, ``trajectory.hold``) only in a run with a hold.
PHASES = ("grasp", "dock", "hold")

#: The object's block of the state: pose (x, y, phi), then its rate.
OBJECT_STATES = ("x", "y", "phi", "x_dot", "y_dot", "phi_dot")


#: The impulse part's states and outputs (:class:`ffdock._forces.ImpulseBlock`): the impulse
#: of the forces from outside the system, N s, N s and N m s about the world origin.
IMPULSE_STATES = ("p_x", "p_y", "L_z")

#: The kinds of each arm's parts, in the order its signals flow.
_ARM_KINDS = ("contact", "sensor", "force_limit", "controller")


class DockingSystem:
    """The docking system of one scenario, from its parts (module docstring).

    Owns its Pinocchio data (through its :class:`~ffdock.impedance.ClosedLoop`).
    Build one per simulation; :func:`ffdock.simulate.simulate` does.

    Attributes
    ----------
    robot : Robot
    labels : tuple of str
        Each arm's short name (column names).
    parts : tuple of Part
        In layout order.
    guard_list : tuple of Guard
        Every part's switches and watches.
    faces : tuple of Face
        The face each arm presses, in the object's frame.
    tip0 : numpy.ndarray
        The tips at ``t = 0``, (n_arms, 2), m.
    squeeze : numpy.ndarray
        Each arm's squeeze direction and grasp normal, (n_arms, 2), world.
    size, n_modes : int
        Sizes of the state and of the mode vector.
    """

    def __init__(self, scenario: Scenario, *, parts: Sequence[PythonPart] = ()):
        self.scenario = sc = scenario
        self.robot = robot = dy.load_robot(sc.robot.urdf or None, tips=sc.robot.tips or None)
        #: Whether the arms move their tips in space: the object, its faces and the path in
        #: three dimensions (:mod:`ffdock.space_system`).
        self.space = robot.task_dim == 3
        self.rotor = att.rotor_index(robot, sc.attitude)
        self.labels = sc.robot.labels or robot.tips
        self.n_arms = n = len(robot.tips)
        if n < 2:
            raise InputError(
                "robot.tips",
                f"got {list(robot.tips)}",
                "expected at least two tips: a grasp needs faces of the object on two sides",
            )
        self.q0 = self._initial_configuration()
        data = robot.data()
        self.tip0 = np.array([dy.tip_position(robot, data, self.q0, tip) for tip in robot.tips])
        self.gaps = sc.contact.gaps(n)
        if self.space:
            self.obj0, self.faces, self.squeeze = sp.grasp_geometry(
                self.tip0, robot.tips, self.gaps
            )
            self.grasp = sp.squeeze_set_points(
                -self.squeeze, self.tip0, self.obj0, sc.force_limit.F_lim
            )
        else:
            self.obj0, self.faces, self.squeeze = _grasp_geometry(self.tip0, robot.tips)
            if any(self.gaps):  # each face that much further in: the contact starts open
                self.faces = tuple(
                    Face(f.normal, f.offset - g, f.anchor)
                    for f, g in zip(self.faces, self.gaps, strict=True)
                )
            self.grasp = squeeze_set_points(
                -self.squeeze, self.tip0, self.obj0, sc.force_limit.F_lim
            )
        layout, fl, cp, sn = _Layout(), sc.force_limit, sc.contact, sc.sensor
        nv, d = robot.nv, robot.task_dim
        users = [*(spec.build() for spec in getattr(sc, "parts", ())), *parts]
        for extra in users:
            extra.name = getattr(extra, "name", None) or extra.kind
        defaults = ["robot"]
        for k in range(n):
            defaults += [f"{kind}.{self.labels[k]}" for kind in _ARM_KINDS]
        defaults += ["object", "path"] + (["attitude"] if self.rotor is not None else [])
        check_names(defaults, [(u.name, getattr(u, "replaces", None)) for u in users])
        self.replaced = {u.replaces: u for u in users if getattr(u, "replaces", None)}

        def add(kind, arm, params, **blocks):
            name = kind if arm is None else f"{kind}.{self.labels[arm]}"
            own = self.replaced.get(name)
            if own is None:
                return layout.add(kind, arm, params, name=name, **blocks)
            return layout.add(kind, arm, own, name=name, books=named_books(own, name),
                              **blocks_of(own))  # fmt: skip

        layout.add(
            "robot", None, robot, states=_robot_states(robot, "q") + _robot_states(robot, "v")
        )
        self._contacts = [  # in space each contact's block declares its layout
            _contact3.ContactBlock3(face, cp.kernel()) for face in self.faces
        ] if self.space else [cp] * n  # fmt: skip
        for k in range(n):  # each arm's parts in the order its signals flow
            c = self._contacts[k]
            add(
                "contact", k, c, states=c.STATES, modes=c.MODES, guards=c.GUARDS,
                outputs=c.OUTPUTS,
            )  # fmt: skip
            add("sensor", k, sn, states=sn.STATES, outputs=("force",))
            add(
                "force_limit", k, fl, states=fl.STATES, modes=fl.MODES, guards=fl.GUARDS,
                outputs=fl.OUTPUTS,
            )  # fmt: skip
            layout.add(
                "controller", k, sc.controller, states=sc.controller.arm_states(d),
                outputs=sc.controller.STORED, name=f"controller.{self.labels[k]}",
            )  # fmt: skip
        if self.space:
            self.body = sc.object.in_space()
            add("object", None, self.body, states=sp.OBJECT3_STATES)
            path_part = sp.path_in_space(sc.path)
            add("path", None, path_part, states=path_part.STATES)
        else:
            add("object", None, sc.object, states=OBJECT_STATES)
            add("path", None, sc.path, states=sc.path.STATES)
        if self.rotor is not None:  # after the path: the paper's layout is unchanged
            at_ = sc.attitude
            add(
                "attitude", None, at_, states=at_.STATES, modes=at_.MODES, guards=at_.GUARDS,
                outputs=at_.OUTPUTS,
            )  # fmt: skip
        added = [u for u in users if not getattr(u, "replaces", None)]
        for extra in added:
            layout.add(extra.name, extra.arm, extra, name=extra.name,
                       books=named_books(extra, extra.name), **blocks_of(extra))  # fmt: skip
        self.frames = wrenched_frames(users)
        if self.frames or pushes_object(users):  # forces from outside: their impulse
            layout.add("impulse", None, None, states=IMPULSE_STATES, outputs=IMPULSE_STATES)
        self.parts = tuple(layout.parts)
        self.size, self.n_modes = layout.size["states"], layout.size["modes"]
        self.n_guards, self.n_outputs = layout.size["guards"], layout.size["outputs"]
        self.guard_list = tuple(g for part in self.parts for g in _guards(part))
        self.loop, self._pass = control_loop(
            sc.controller.at_capture(self), robot, sc.foundation, normals=self.squeeze,
            offsets=[p.states.start for p in self.parts_of("controller")], size=self.size,
        )  # fmt: skip
        if self.space:
            self.path = sc.path.kernel3(self.squeeze, self.tip0, sc.trajectory)
        else:
            self.path = sc.path.kernel(self.squeeze, self.tip0, sc.trajectory)
        self._compose(added)
        self._q = np.zeros(robot.nq)
        self._v = slice(nv, 2 * nv)
        books = [  # the states that integrate a book (work, dissipation): no rate reads them
            p.states.start + p.state_names.index(b.source)
            for p in self.parts
            for b in p.books
            if b.kind != "stored" and b.source in p.state_names
        ]
        if self.parts[-1].kind == "impulse":  # nor the impulse's
            books += list(range(self.parts[-1].states.start, self.parts[-1].states.stop))
        self._read = np.setdiff1d(np.arange(self.size), books).astype(np.intc)

    def _compose(self, extra) -> None:
        """Each part's block, bound to its blocks of the layout and to its signals, and the
        kernel that runs them in the order their ports imply (:func:`ffdock.parts.compose`).

        The arms' controllers are one block (the closed loop solves them together), bound to
        the first arm's controller part: the loop knows each arm's state block, and its
        stored energies go to each arm's outputs."""
        sc, n = self.scenario, self.n_arms
        robot_block = _system.RobotBlock(self.loop)
        controllers = self.parts_of("controller")

        def block(kind, arm, make):  # a shipped part's block, or the user's that replaces it
            part = self.part(kind, arm)
            return (self.replaced.get(part.name) or make(), part, arm)

        blocks = [(robot_block, self.part("robot"), None), (self.path, self.part("path"), None)]
        d = self.robot.task_dim

        def contact(k):
            if self.space:
                return self._contacts[k]
            return _system.ContactBlock(self.faces[k], sc.contact.kernel())

        for k in range(n):
            blocks += [
                block("contact", k, lambda k=k: contact(k)),
                block("sensor", k, lambda k=k: _system.SensorBlock(
                    sc.sensor.kernel(seed=sc.seed, arm=k, duration=sc.trajectory.t_final)
                )),
                block("force_limit", k, lambda k=k: _system.LimitBlock(
                    self.limit_params(k).kernel(), d
                )),
            ]  # fmt: skip
        outputs = [p.outputs.start for p in controllers]
        blocks.append((_system.ControllerBlock(self.loop, outputs), controllers[0], None))
        body = self.body if self.space else sc.object  # whose kernel is a body of space, or not
        blocks.append(block("object", None, lambda: _system.ObjectBlock(body.kernel(), n)))
        if self.rotor is not None:
            phi0 = math.radians(sc.initial.base_phi_deg)
            blocks.append(
                block("attitude", None, lambda: sc.attitude.kernel(self.robot, self.q0, phi0))
            )
        own = {id(p.params): p for p in self.parts}
        blocks += [(spec, own[id(spec)], spec.arm) for spec in extra]
        blocks += force_blocks(self)
        labels = [
            part.name
            if arm is None or part.name != part.kind
            else f"{part.kind} of arm {self.labels[arm]}"
            for _, part, arm in blocks
        ]
        signals, at, order = compose([b for b, _, _ in blocks], [a for *_, a in blocks], n, labels)
        self.signals = signals
        self.kernel = kernel = _kernel.DockingKernel(
            size=self.size, n_mode=self.n_modes, n_signal=signals.size,
            n_guard=self.n_guards, n_output=self.n_outputs,
        )  # fmt: skip
        compiled = []
        for (block, part, arm), offsets in zip(blocks, at, strict=True):
            if not isinstance(block, _system.Block):  # a part in Python
                spans = {p.name: signals.seen_by(p.name, arm) for p in ports_of(block)}
                view = View(states=part.states, modes=part.modes, guards=part.guards,
                            outputs=part.outputs, ports=spans)  # fmt: skip
                block = _system.PythonBlock(block, view)
                block.bind_arrays(
                    signals=kernel.signals, guards=kernel.guards, outputs=kernel.outputs
                )
            block.bind(
                arm=-1 if arm is None else arm, state=part.states.start, mode=part.modes.start,
                guard=part.guards.start, output=part.outputs.start, at=offsets,
                signals=kernel.signals,
            )  # fmt: skip
            compiled.append(block)
        self.blocks = tuple(compiled)
        kernel.assemble(robot_block, *(tuple(compiled[i] for i in order[s]) for s in STAGES))
        p = self._pass
        kernel.bind_pass(
            p.q, p.v, p.dynamics_calls, p.jacobians, p.observation_calls, p.frame_jacobians,
            p.kinetic_energy, p.hg, p.com, p.origins,
        )  # fmt: skip

    def limit_params(self, arm: int):
        """Arm ``arm``'s force-limit law: the scenario's, its F_lim the arm's set-point of the
        grasp's squeeze (:func:`ffdock.grasp.squeeze_set_points`; the scenario's own where
        the set-points are equal)."""
        fl, F = self.scenario.force_limit, float(self.grasp.set_points[arm])
        return fl if F == fl.F_lim else dataclasses.replace(fl, F_lim=F)

    # ------------------------------------------------------------------ parts
    def parts_of(self, kind: str) -> tuple[Part, ...]:
        """The parts of one kind, in arm order."""
        return tuple(p for p in self.parts if p.kind == kind)

    def part(self, kind: str, arm: int | None = None) -> Part:
        """The part of ``kind`` (of arm ``arm``)."""
        (found,) = [p for p in self.parts if p.kind == kind and p.arm == arm]
        return found

    def mode_index(self, kind: str, arm: int, name: str) -> int:
        """Where mode ``name`` of arm ``arm``'s part ``kind`` sits in the mode vector."""
        part = self.part(kind, arm)
        return part.modes.start + part.mode_names.index(name)

    # ------------------------------------------------------------------ set-up
    def _initial_configuration(self) -> np.ndarray:
        ini, robot = self.scenario.initial, self.robot
        joints = dict(ini.joints_deg)
        if set(joints) != set(robot.joint_names):
            raise InputError(
                "initial.joints_deg",
                f"names {sorted(joints)}",
                f"expected exactly the robot's joints {sorted(robot.joint_names)}",
            )
        return dy.q_from_paper(
            robot,
            (ini.base_x, ini.base_y, math.radians(ini.base_phi_deg)),
            {k: math.radians(v) for k, v in joints.items()},
        )

    def initial_state(self) -> np.ndarray:
        """State at t = 0: the robot at rest, the object where the grasp geometry puts it,
        moving with its ``twist0`` (at rest by default)."""
        x = np.zeros(self.size)
        robot = self.part("robot").states
        x[robot.start : robot.start + self.robot.nv] = dy.minimal_coordinates(self.robot, self.q0)
        obj = self.part("object").states
        if self.space:
            x[obj.start : obj.start + 6] = self.obj0
            x[obj.start + 6 : obj.start + 12] = sp.twist_in_space(self.scenario.object)
        else:
            x[obj.start : obj.start + 3] = self.obj0
            x[obj.start + 3 : obj.start + 6] = self.scenario.object.twist0
        self._copy(x, "STARTS")
        return x

    def recentred(self, x: np.ndarray) -> np.ndarray:
        """``x``, or a copy whose free-flying base's rotation vector is re-centred to length at
        most pi (:func:`ffdock.dynamics.recentre`: the same rotation); where a piece starts
        (:func:`ffdock.simulate.simulate`)."""
        robot = self.robot
        if not robot.floating:
            return x
        start = self.part("robot").states.start
        qm = x[start : start + robot.nv].copy()
        moved = dy.recentre(robot, qm)
        theta = None
        if self.space:  # the object's rotation vector too
            obj = self.part("object").states.start
            theta = x[obj + 3 : obj + 6].copy()
            moved = dy.recentre_rotation(theta) or moved
        if not moved:
            return x
        x = x.copy()
        x[start : start + robot.nv] = qm
        if theta is not None:
            x[obj + 3 : obj + 6] = theta
        return x

    def initial_mode(self, x: np.ndarray) -> np.ndarray:
        """Modes at t = 0 (phase 0): each switch on where its guard is at least
        -SWITCH_HYSTERESIS, or its ``initial`` mode.

        Decided part by part in layout order (a contact before the force-limit law
        that reads its force); a tip touching with zero force counts as in contact. A
        switch then past its zero toggles at t = 0, before the first piece (the simulator's
        rule at the start of every piece: a friction contact whose pad's force leaves
        Coulomb's cone slips from the start).
        """
        mode = np.zeros(self.n_modes, dtype=np.intc)
        for guard in self.guard_list:
            if guard.mode is not None and guard.initial is not None:
                mode[guard.mode] = guard.initial
            elif guard.mode is not None:
                values = self.observe(0.0, x, mode)["guards"]
                mode[guard.mode] = int(values[guard.index] >= -SWITCH_HYSTERESIS)
        return mode

    # ------------------------------------------------------------------ references
    def reference_position(self, t: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Reference tip positions (N, n_arms, 2) m at the times ``t`` (N,) of the states ``X``
        (N, size): the path's (:mod:`ffdock.paths`), from the tips at ``t = 0`` and, once
        docking began, the path's state (the waypoints' anchor)."""
        path = self.part("path").states
        if getattr(self.scenario.path, "STARTS", ()):  # carried with its state at every t
            return self.path.position(t, X[:, path])
        docking = np.flatnonzero(np.asarray(t) >= self.scenario.trajectory.t0)
        anchor = X[docking[0], path] if docking.size and path.stop > path.start else None
        return self.path.position(t, anchor)

    def enter_phase(self, x: np.ndarray) -> None:
        """What the parts copy into their states when docking begins (each part's
        ``COPIES``: ``(its state, a part's kind, that part's state)``), in ``x``."""
        self._copy(x, "COPIES")

    def _copy(self, x: np.ndarray, which: str) -> None:
        """The parts' ``which`` (``COPIES``, or ``STARTS`` at t = 0) into ``x``."""
        for part in self.parts:
            for state, kind, source in getattr(part.params, which, ()):
                other = self.part(kind)
                i = part.states.start + part.state_names.index(state)
                x[i] = x[other.states.start + other.state_names.index(source)]

    def normal_velocity(self, t: float, x: np.ndarray, mode: np.ndarray, guard: Guard):
        """The compression rate ``delta_dot`` (m/s) of ``guard``'s contact at ``(t, x)`` in
        ``mode``, where ``guard`` is a contact's switch (its ``contact_on``); None for any
        other guard."""
        if guard.on != "contact_on":
            return None
        part = self.part("contact", guard.arm)
        i = part.outputs.start + part.output_names.index("compression_rate")
        return float(self.observe(t, x, mode)["outputs"][i])

    # ------------------------------------------------------------------ evaluation
    @property
    def nfev(self) -> int:
        """The right-hand sides evaluated so far (:meth:`rhs`, :meth:`rhs_in`, :meth:`jacobian`)."""
        return self.kernel.nfev

    @nfev.setter
    def nfev(self, value: int) -> None:
        self.kernel.nfev = value

    def rhs(self, t: float, x: np.ndarray, mode: np.ndarray) -> np.ndarray:
        """Time derivative of the whole state with the modes held (counted in ``nfev``).

        One Pinocchio pass at ``x`` (:attr:`ffdock.robot_pass.RobotPass.dynamics_calls`), then
        the compiled parts: :meth:`ffdock._kernel.DockingKernel.evaluate`. ``x`` is a
        C-contiguous float array of ``size``, ``mode`` an integer array of ``n_modes``
        (``np.intc``).
        """
        return self.kernel.evaluate(t, x, mode)

    def rhs_in(self, mode: np.ndarray):
        """:meth:`rhs` in ``mode`` as ``fun(t, x)``, for a solver: a compiled callable
        (:meth:`ffdock._kernel.DockingKernel.in_mode`), the same numbers."""
        return self.kernel.in_mode(mode)

    def jacobian(self, t: float, x: np.ndarray, mode: np.ndarray) -> np.ndarray:
        """``d rhs / d x`` (size, size) at ``(t, x)`` with the modes held, for implicit methods.

        Forward differences in the compiled kernel
        (:meth:`ffdock._kernel.DockingKernel.jacobian`): one right-hand side per column, the
        Pinocchio pass re-run only for the robot's ``q`` and ``v`` columns. The columns of
        the states that integrate an energy book (the parts' works and dissipations), which
        no derivative reads, are zero without an evaluation. Its evaluations (one per other
        column, and one at ``x``) are counted in ``nfev``.
        """
        x = np.ascontiguousarray(x, dtype=float)
        out = np.empty((self.size, self.size))
        self.kernel.jacobian(t, x, mode, 2 * self.robot.nv, self._read, out)
        self.nfev += self._read.size + 1
        return out

    def _series(self, t, X, modes) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The kernel's pass over the samples (:meth:`samples`): its arrays, and the
        centroidal momentum with the centre of mass (N, 9)."""
        t = np.ascontiguousarray(t, dtype=float).reshape(-1)
        n = t.size
        X = np.ascontiguousarray(X, dtype=float).reshape(n, self.size)
        modes = np.ascontiguousarray(modes, dtype=np.intc).reshape(n, self.n_modes)
        out = {
            "kinetic": np.empty(n),
            "signals": np.empty((n, self.signals.size)),
            "guards": np.empty((n, self.n_guards)),
            "outputs": np.empty((n, self.n_outputs)),
        }
        out["joints"] = np.empty((n, len(self.robot.joint_names), 2))
        centroidal = np.empty((n, 9))
        self.kernel.series(
            t, X, modes, centroidal, out["kinetic"], out["signals"],
            out["guards"], out["outputs"], out["joints"],
        )  # fmt: skip
        return out, centroidal

    def outputs_at(self, t: float, x: np.ndarray, mode: np.ndarray) -> np.ndarray:
        """Every part's outputs (n_outputs,) at ``(t, x)`` in ``mode``: :meth:`sample`'s
        ``outputs``, without what the parts do not give (the tips, the momentum)."""
        out, _ = self._series(np.array([t]), np.asarray(x, dtype=float)[None], [mode])
        return out["outputs"][0]

    def sample(self, t: float, x: np.ndarray, mode: np.ndarray) -> dict[str, np.ndarray]:
        """Everything the parts show at ``(t, x)`` in ``mode``: :meth:`samples` at one instant."""
        out = self.samples(np.array([t]), np.asarray(x, dtype=float)[None], [mode])
        return {key: value[0] for key, value in out.items()}

    def samples(
        self, t: np.ndarray, X: np.ndarray, modes: list[np.ndarray] | np.ndarray
    ) -> dict[str, np.ndarray]:
        """Everything the parts show at the states ``X`` (N, size), times ``t`` (N,), ``modes``.

        One compiled pass over the samples (:meth:`ffdock._kernel.DockingKernel.series`),
        without the closed loop's solve: per sample a Pinocchio pass of observation
        (:attr:`ffdock.robot_pass.RobotPass.observation_calls`, which the kernel runs: forward
        kinematics, the tips' Jacobians, the centroidal momentum, the kinetic energy), then
        the compiled parts.
        Every output is a function of the state; the rates of the energy books come from the
        solver (:mod:`ffdock.simulate`). Not counted in ``nfev``.

        Returns
        -------
        dict
            Time-major arrays: ``tip`` and ``tip_vel`` (N, n_arms, 2); ``momentum`` (N, 3)
            the robot's ``(p_x, p_y, L_z)`` about the world origin, ``momentum_3d`` (N, 6)
            its ``(p, L)``; ``kinetic`` (N,) its
            kinetic energy ``v^T M v / 2`` (J); ``signals`` (N, n_signals) (laid out as the
            system's ``signals``, a :class:`ffdock.parts.SignalLayout`, says), ``guards`` and
            ``outputs``; ``joints`` (N, n_joints, 2) the actuated joints' origins in the plane
            (world, m), in ``robot.joint_names`` order.
        """
        out, centroidal = self._series(t, X, modes)
        out["tip"] = self.signals.series(out["signals"], "tip.pos")
        out["tip_vel"] = self.signals.series(out["signals"], "tip.vel")
        # Pinocchio's hg is taken at the centre of mass c with world axes; about the world
        # origin L = L_G + c x p (dynamics.momentum_from_data, for every sample at once).
        p, L_G, c = centroidal[:, :3], centroidal[:, 3:6], centroidal[:, 6:]
        L = L_G + np.cross(c, p)
        out["momentum"] = np.column_stack([p[:, 0], p[:, 1], L[:, 2]])
        out["momentum_3d"] = np.column_stack([p, L])
        return out

    def assign(
        self,
        t: float,
        x_before: np.ndarray,
        before: np.ndarray,
        x_after: np.ndarray,
        guard: Guard,
        on: bool = True,
    ) -> None:
        """Set in ``x_after`` the states a switch sets when it turns its mode on (its
        :attr:`Guard.sets`) or off (``on=False``: its :attr:`Guard.releases`), each to its
        output's value at ``(t, x_before)`` in ``before``."""
        pairs = guard.sets if on else guard.releases
        if pairs:
            old = self.outputs_at(t, x_before, before)
            for state, output in pairs:
                x_after[state] = old[output]

    def book_jumps(
        self,
        t: float,
        x_before: np.ndarray,
        before: np.ndarray,
        x_after: np.ndarray,
        after: np.ndarray,
        cause: str,
    ) -> None:
        """Book in ``x_after`` the jumps of stored energy from ``(x_before, before)`` to
        ``(x_after, after)`` at ``t``: a mode switch with its resets (``cause="switch"``) or
        the manoeuvre's next phase (``"phase"``). Each part's ``JUMPS[cause]`` say which of
        its states takes each jump, with which sign, so that the energy books stay closed."""
        old = self.outputs_at(t, x_before, before)
        new = self.outputs_at(t, x_after, after)
        for part in self.parts:
            for output, state, sign in getattr(part.params, "JUMPS", {}).get(cause, ()):
                i = part.outputs.start + part.output_names.index(output)
                j = part.states.start + part.state_names.index(state)
                x_after[j] += sign * (new[i] - old[i])

    def guard_values(self, t: float, x: np.ndarray, mode: np.ndarray) -> np.ndarray:
        """The parts' guard values at ``(t, x)`` in ``mode``, for the solver's events.

        The solver calls the event functions at the end of every step, on the
        array it evaluated the right-hand side on before the three evaluations of
        DOP853's dense output: those come from the last right-hand sides (``x`` by
        identity, and ``t``, ``mode``). Other states (the solver's while it
        locates an event, CVODE's at every step) take a forward kinematics pass and
        the compiled contacts, sensors and force-limit laws (:meth:`observe` without
        the momentum).
        """
        recent = self.kernel.recent_guards(t, x, mode)
        if recent is not None:
            return recent
        q = self._q
        self.kernel.configuration(x, q)
        self.kernel.observe(t, x, mode, self._pass.tip_velocities(q, x[self._v]))
        return self.kernel.guards.copy()

    def observe(self, t: float, x: np.ndarray, mode: np.ndarray) -> dict[str, np.ndarray]:
        """What the parts show at ``(t, x)`` in ``mode``, without the closed loop's solve.

        One Pinocchio pass for the forward kinematics, the centre of mass and the
        momentum, then the compiled contacts, sensors and force-limit laws: their guards
        and outputs (not the controllers' stored energies, which :meth:`sample` gives).

        Returns
        -------
        dict
            ``tip`` and ``tip_vel`` (n_arms, 2), ``momentum`` (3,) the robot's
            ``(p_x, p_y, L_z)`` about the world origin, ``guards`` (n_guards,) and
            ``outputs`` (n_outputs,) (copies).
        """
        q, v = self._q, x[self._v]
        self.kernel.configuration(x, q)
        tip_vel, p, L = self._pass.kinematics(q, v)
        self.kernel.observe(t, x, mode, tip_vel)
        return {
            "tip": self.kernel.signals[self.signals.span("tip.pos")]
            .reshape(self.n_arms, -1)
            .copy(),
            "tip_vel": tip_vel[:, : self.robot.task_dim],
            "momentum": np.array([p[0], p[1], L[2]]),
            "guards": self.kernel.guards.copy(),
            "outputs": self.kernel.outputs.copy(),
        }


#: A free-flying root's rotation vector's states (:mod:`ffdock._rotation`).
_ROTATION_VECTOR = ("theta_x", "theta_y", "theta_z")


def _robot_states(robot: dy.Robot, prefix: str) -> tuple[str, ...]:
    base = {"planar": ("x", "y", "phi"), "floating": ("x", "y", "z", *_ROTATION_VECTOR)}.get(
        robot.root, ("x",)
    )
    return tuple(f"{prefix}_{name}" for name in (*base, *robot.joint_names))


def _grasp_geometry(tips: np.ndarray, names: tuple[str, ...]):
    """The object's pose at t = 0, the faces in its frame and the squeeze directions (module docstring)."""
    centre, normals, reach = sp.from_the_centre(tips, names)
    phi = math.atan2(normals[0, 1], normals[0, 0])
    c, s = math.cos(phi), math.sin(phi)
    faces = tuple(
        Face((c * nx + s * ny, -s * nx + c * ny), float(r))
        for (nx, ny), r in zip(normals, reach, strict=True)
    )
    return np.array([centre[0], centre[1], phi]), faces, -normals
