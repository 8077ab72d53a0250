# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The docking system's right-hand side, composed from its parts' compiled blocks.

Every part of the docking system (the robot, each arm's contact, force sensor and
force-limit law, the arms' controllers, the manoeuvre's path, the object, and a user's
own) is a :class:`Block`: it owns blocks of the state, the modes, the guard values and the
outputs (their starts set by :meth:`Block.bind`), and it declares in its class attribute
``PORTS`` the **signals** it reads and writes, and when. The kernel
(:class:`ffdock._kernel.DockingKernel`) runs the blocks in three stages, each in the order
:mod:`ffdock.system` derived from the ports:

1. ``publish``: what a block knows from the state alone (the robot's tips from its
   Pinocchio pass, the path's references, the object's pose and twist);
2. ``evaluate``: the rest, in the order the signals flow (a contact's force before the
   sensor that measures it, the force-limit law that reads the sensor, the closed loop
   that takes them all, the object that the forces push); guards and outputs;
3. ``account`` (the right-hand side only): the energy books, which need the rates that the
   closed loop's solve gave (the tips' and the object's accelerations, the contact forces'
   and the sensed forces' true rates).

It writes no physics of its own: each block calls its law (:mod:`ffdock._grasp`,
:mod:`ffdock._impedance`) and moves numbers between the laws and the signals. The paths'
blocks are in :mod:`ffdock._paths`, the attitude law's in :mod:`ffdock._attitude`. A part can
also be written in Python (:class:`PythonBlock`), to prototype a law.

A port is ``(stage, how, name, width, per_arm)``: ``how`` is ``"sets"`` (the block writes
the signal), ``"adds"`` (it adds to it; every signal starts at zero in each evaluation),
``"reads"`` or ``"sums"`` (it reads what other blocks added, zero if none did); a signal
``per_arm`` has ``width`` entries per arm, of which a block of one arm reads and writes its
own, a block of no arm all of them (arm by arm). A block finds its ports' offsets by the
signals' names (:meth:`Block.offset`), once, when it is bound: the order of ``PORTS`` is
free. A world-frame wrench that parts put on a body of the robot is mapped to generalised
forces by :class:`ffdock._forces.WrenchBlock`.
"""

from libc.math cimport cos, sin

from ffdock._rotation cimport rv_matrix, rv_quaternion

import numpy as np

from ffdock._grasp cimport ContactLaw, ContactTerms, Face, FreeBody, FrictionTerms, Geometry
from ffdock._impedance cimport ControlLoop
from ffdock._limits cimport ForceLimitLaw, ForceSensor, Limit


cdef class Evaluation:
    """One evaluation of the system: the time, the state, the modes, the rates and the
    signals, guard values and outputs that the blocks exchange (:mod:`ffdock._system`)."""

    def __init__(self, int n_signal, int n_guard, int n_output):
        self.signals = np.zeros(n_signal)
        self.guards = np.zeros(n_guard)
        self.outputs = np.zeros(n_output)

    @property
    def arrays(self):
        """The current ``(x, mode, dx or None)`` as NumPy views (the signals, guards and
        outputs are the kernel's arrays, :class:`ffdock._kernel.DockingKernel`)."""
        return (np.asarray(self.x), np.asarray(self.mode),
                np.asarray(self.dx) if self.task == RATES else None)


cdef class Block:
    """A compiled part (module docstring): subclass it, declare ``PORTS`` and override the
    stages it works in; each is called with the :class:`Evaluation` and does nothing here."""

    PORTS = ()

    def __cinit__(self, *args, **kwargs):
        self.arm = -1

    def bind(self, *, int arm, int state, int mode, int guard, int output, at, signals):
        """Where the block's blocks start, and its ports' offsets ``at`` in ``signals`` (the
        kernel's signal array, which the block may keep views of), in the order of
        ``PORTS``: kept by the signals' names (:meth:`offset`), which :meth:`_bound` reads."""
        self.arm, self.state, self.mode, self.guard, self.output = arm, state, mode, guard, output
        self.offsets = _offsets(type(self).__name__, self.PORTS, at)
        self._bound(signals)

    def offset(self, str name):
        """The offset in the signal array of the block's port on signal ``name`` (its arm's
        slot of a per-arm signal), as bound."""
        try:
            return self.offsets[name]
        except KeyError:
            raise ValueError(f"{type(self).__name__}: no port on signal {name!r}; its ports "
                             f"are on {list(self.offsets)}") from None

    def _bound(self, signals):
        """After :meth:`bind`: a subclass resolves its ports' offsets here, by name."""
        pass

    cdef int publish(self, Evaluation ev) except -1:
        return 0

    cdef int evaluate(self, Evaluation ev) except -1:
        return 0

    cdef int account(self, Evaluation ev) except -1:
        return 0


def _offsets(str owner, ports, at):
    """``{signal name: offset}`` of a block's ``ports`` and their offsets ``at``, in order."""
    names = [p.name if hasattr(p, "name") else p[2] for p in ports]
    offsets = [int(a) for a in np.asarray(at, dtype=np.intc).reshape(-1)]
    if len(offsets) != len(names):
        raise ValueError(f"{owner}.bind: {len(offsets)} offsets for {len(names)} ports")
    if len(set(names)) != len(names):
        raise ValueError(f"{owner}: two ports on one signal in {names}")
    return dict(zip(names, offsets))


cdef class PythonBlock(Block):
    """A part written in Python, run as a block: ``impl`` has the class attribute ``PORTS``
    and any of the methods ``publish(view)``, ``evaluate(view)``, ``account(view)``, each
    called with a :class:`ffdock.parts.View` of the evaluation. Slower than a compiled block
    (NumPy views made at each call); for prototyping a law."""

    cdef readonly object impl, view
    cdef object _stages

    def __init__(self, impl, view):
        self.impl, self.view = impl, view
        self._stages = tuple(getattr(impl, name, None)
                             for name in ("publish", "evaluate", "account"))

    @property
    def PORTS(self):
        return tuple(self.impl.PORTS)

    def bind(self, *, int arm, int state, int mode, int guard, int output, at, signals):
        self.arm, self.state, self.mode, self.guard, self.output = arm, state, mode, guard, output
        self.offsets = _offsets(type(self.impl).__name__, self.PORTS, at)

    def bind_arrays(self, *, signals, guards, outputs):
        """The kernel's signal, guard and output arrays, of which the view keeps views."""
        self.view._bind(signals, guards, outputs)

    cdef int _call(self, int stage, Evaluation ev) except -1:
        method = self._stages[stage]
        if method is not None:
            self.view._enter(ev)
            method(self.view)
        return 0

    cdef int publish(self, Evaluation ev) except -1:
        return self._call(0, ev)

    cdef int evaluate(self, Evaluation ev) except -1:
        return self._call(1, ev)

    cdef int account(self, Evaluation ev) except -1:
        return self._call(2, ev)


# --------------------------------------------------------------------------- the parts' blocks


cdef class RobotBlock(Block):
    """The robot (:class:`ffdock._impedance.ControlLoop`'s kinematics): its state, world
    frame, as signals (``robot.base``: the base's pose ``(x, y, phi)``, m and rad;
    ``robot.base_twist``: the velocity of its origin and its rate of turn, m/s and rad/s;
    ``robot.q``, ``robot.v``: the joints' positions and rates), the tips from its Pinocchio
    pass, and after the solve their accelerations. The loop's tip positions and velocities
    are views of the signals ``tip.pos`` and ``tip.vel``."""

    def __init__(self, ControlLoop loop):
        if loop.d not in (2, 3):
            raise ValueError(f"RobotBlock: expected a loop of 2 or 3 task directions, got {loop.d}")
        self.loop = loop

    @property
    def PORTS(self):
        """The tips' signals of the loop's task directions (2 in the plane, 3 in space) per
        arm, the base's pose and twist in the x-y plane, the joints' positions and rates."""
        cdef int joints = self.loop.nv - self.loop.nb, d = self.loop.d
        return (
            ("publish", "sets", "tip.pos", d, True),
            ("publish", "sets", "tip.vel", d, True),
            ("account", "sets", "tip.acc", d, True),
            ("publish", "sets", "robot.base", 3, False),
            ("publish", "sets", "robot.base_twist", 3, False),
            ("publish", "sets", "robot.q", joints, False),
            ("publish", "sets", "robot.v", joints, False),
        )

    def _bound(self, signals):
        cdef int n = self.loop.n_u
        self.tip_pos_at = self.offset("tip.pos")
        self.tip_vel_at = self.offset("tip.vel")
        self.tip_acc_at = self.offset("tip.acc")
        self.base_at = self.offset("robot.base")
        self.base_twist_at = self.offset("robot.base_twist")
        self.joints_at = self.offset("robot.q")
        self.rates_at = self.offset("robot.v")
        self.loop.pos = signals[self.tip_pos_at:self.tip_pos_at + n]
        self.loop.vel = signals[self.tip_vel_at:self.tip_vel_at + n]

    cdef void configuration(self, const double[::1] x, double[::1] q) noexcept:
        """Pinocchio's ``q`` (nq,) of the robot's state: the planar root's angle as (cos, sin); a
        free-flying root's rotation vector as its unit quaternion (:mod:`ffdock._rotation`)."""
        cdef int j, nv = self.loop.nv, nb = self.loop.nb
        if self.loop.floating:
            q[0], q[1], q[2] = x[0], x[1], x[2]
            rv_quaternion(&x[3], &q[3])
        else:
            q[0], q[1], q[2], q[3] = x[0], x[1], cos(x[2]), sin(x[2])
        for j in range(nb, nv):
            q[j + 1] = x[j]

    cdef void _state(self, Evaluation ev) noexcept:
        """The robot's state as its signals: the root's velocity ``v`` (its own frame) turned
        into the world's, as :func:`ffdock.dynamics.configuration_rate` does; a free-flying
        root's pose and twist in the x-y plane (its heading, its rate of turn about z)."""
        cdef int i, j, k, nv = self.loop.nv, nb = self.loop.nb
        cdef double c = cos(ev.x[2]), s = sin(ev.x[2])
        cdef double R[9]
        cdef double* sig = &ev.signals[0]
        sig[self.base_at], sig[self.base_at + 1] = ev.x[0], ev.x[1]
        if self.loop.floating:
            rv_matrix(&ev.x[3], R)
            sig[self.base_at + 2] = self.loop.heading(ev.x)
            for i in range(3):  # the world's x and y of R v_linear, then z of R omega
                k = nv if i < 2 else nv + 3
                sig[self.base_twist_at + i] = (R[3 * i] * ev.x[k] + R[3 * i + 1] * ev.x[k + 1]
                                               + R[3 * i + 2] * ev.x[k + 2])
        else:
            sig[self.base_at + 2] = ev.x[2]
            sig[self.base_twist_at] = c * ev.x[nv] - s * ev.x[nv + 1]
            sig[self.base_twist_at + 1] = s * ev.x[nv] + c * ev.x[nv + 1]
            sig[self.base_twist_at + 2] = ev.x[nv + 2]
        for j in range(nb, nv):
            sig[self.joints_at + j - nb], sig[self.rates_at + j - nb] = ev.x[j], ev.x[nv + j]

    cdef int publish(self, Evaluation ev) except -1:
        cdef int k, r, d = self.loop.d
        cdef const double[:, :] tip_vel
        self._state(ev)
        if ev.task != GUARDS:
            return self.loop.kinematics(ev.x, <tuple?>ev.external)
        tip_vel = ev.external
        if tip_vel.shape[0] != self.loop.n_arms or tip_vel.shape[1] < d:
            raise ValueError(f"DockingKernel.observe: tip_vel must be {self.loop.n_arms} x {d}")
        for k in range(self.loop.n_arms):
            for r in range(d):
                self.loop.vel[d * k + r] = tip_vel[k, r]
        return self.loop.tip_positions()

    cdef int account(self, Evaluation ev) except -1:
        self.loop.tip_accelerations(ev.x, ev.dx, &ev.signals[self.tip_acc_at])
        return 0


def contact_ports(int d):
    """One arm's contact's ports, ``d`` entries per arm for the tip and its force (2 in the
    plane, 3 in space): it reads the tip and the object's state (6 in the plane, 12 in
    space), sets the force and the normal force, and in ``account`` reads the tip's and the
    object's accelerations (3 or 6) and sets the normal force's rate."""
    cdef int state = 6 if d == 2 else 12
    return (
        ("evaluate", "reads", "tip.pos", d, True),
        ("evaluate", "reads", "tip.vel", d, True),
        ("evaluate", "reads", "object.state", state, False),
        ("evaluate", "sets", "contact.force", d, True),
        ("evaluate", "sets", "contact.normal", 1, True),
        ("account", "reads", "tip.acc", d, True),
        ("account", "reads", "object.acc", state // 2, False),
        ("account", "sets", "contact.normal_rate", 1, True),
    )


cdef class ContactPorts(Block):
    """What every contact block shares: its ports' offsets (:func:`contact_ports`), resolved
    by the signals' names when it is bound."""

    def _bound(self, signals):
        self.tip_pos_at = self.offset("tip.pos")
        self.tip_vel_at = self.offset("tip.vel")
        self.object_state_at = self.offset("object.state")
        self.force_at = self.offset("contact.force")
        self.normal_at = self.offset("contact.normal")
        self.tip_acc_at = self.offset("tip.acc")
        self.object_acc_at = self.offset("object.acc")
        self.normal_rate_at = self.offset("contact.normal_rate")


cdef class ContactBlock(ContactPorts):
    """One arm's contact: its tip against its face of the object (:class:`ffdock._grasp.Face`)
    under its law (:class:`ffdock._grasp.ContactLaw`). Its states: what it dissipates, the
    pad's anchor and the gripper's free compression (:attr:`ffdock.grasp.PadParams.
    PAD_STATES`); its guards are its switch and ``normal - crush_limit``; its outputs the
    law's :data:`ffdock.grasp.CONTACT_OUTPUTS`."""

    PORTS = contact_ports(2)
    cdef readonly Face face
    cdef readonly ContactLaw law
    cdef Geometry g                   # of the last evaluate(), which account() reads
    cdef ContactTerms c

    def __init__(self, Face face, ContactLaw law):
        self.face, self.law = face, law

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef double* out = &ev.outputs[self.output]
        cdef ContactTerms* c = &self.c
        cdef int o = self.state
        self.face.geometry(sig + self.tip_pos_at, sig + self.tip_vel_at,
                           sig + self.object_state_at, &self.g)
        if self.law.coulomb:
            return self._coulomb(ev)
        self.law.evaluate(&self.g, ev.mode[self.mode], ev.x[o + 1], ev.x[o + 2], c)
        sig[self.force_at], sig[self.force_at + 1], sig[self.normal_at] = c.fx, c.fy, c.normal
        self._outputs(out)
        if ev.task == RATES:
            ev.dx[o], ev.dx[o + 1], ev.dx[o + 2] = c.dissipation, 0.0, c.free_rate
        ev.guards[self.guard], ev.guards[self.guard + 1] = c.switch, c.normal - self.law.crush_limit
        return 0

    cdef void _outputs(self, double* out) noexcept nogil:
        """The law's :data:`ffdock.grasp.CONTACT_OUTPUTS` from ``self.c``, into ``out``."""
        cdef ContactTerms* c = &self.c
        out[0], out[1], out[2], out[3] = c.fx, c.fy, c.normal, c.tangential
        out[4], out[5], out[6], out[7] = c.compression, c.compression_rate, c.slip, c.switch
        out[8], out[9], out[10], out[11] = c.potential, c.dissipation, c.power, c.touch

    cdef int _coulomb(self, Evaluation ev) except -1:
        """evaluate() under Coulomb's tangential law (:meth:`ffdock._grasp.ContactLaw.
        evaluate_coulomb`): modes in contact, slipping along +t, along -t; states the
        dissipation (pad and normal law), the anchor, the gripper's free compression, the
        slip distance and the friction's dissipation; guards the switch, the crush margin,
        then the two slip guards; outputs :data:`ffdock.grasp.CONTACT_OUTPUTS` then
        :data:`ffdock.grasp.FRICTION_OUTPUTS`."""
        cdef double* sig = &ev.signals[0]
        cdef double* out = &ev.outputs[self.output]
        cdef double* guard = &ev.guards[self.guard]
        cdef ContactTerms* c = &self.c
        cdef FrictionTerms f
        cdef int direction = ev.mode[self.mode + 1] - ev.mode[self.mode + 2]
        cdef int o = self.state
        self.law.evaluate_coulomb(&self.g, ev.mode[self.mode], direction, ev.x[o + 1],
                                  ev.x[o + 2], c, &f)
        sig[self.force_at], sig[self.force_at + 1], sig[self.normal_at] = c.fx, c.fy, c.normal
        self._outputs(out)
        out[12], out[13], out[14] = f.slip_velocity, ev.x[o + 3], f.friction
        if ev.task == RATES:
            ev.dx[o], ev.dx[o + 1], ev.dx[o + 2] = c.dissipation, f.slip_velocity, c.free_rate
            ev.dx[o + 3], ev.dx[o + 4] = f.distance_rate, f.friction
        guard[0], guard[1] = c.switch, c.normal - self.law.crush_limit
        guard[2], guard[3] = f.guard_forward, f.guard_back
        return 0

    cdef int account(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef double delta_ddot = self.face.compression_acceleration(
            &self.g, sig + self.tip_acc_at, sig + self.object_state_at, sig + self.object_acc_at)
        sig[self.normal_rate_at] = self.law.force_rate(self.g.delta, self.g.delta_dot,
                                                       delta_ddot, ev.mode[self.mode])
        return 0


cdef class SensorBlock(Block):
    """One arm's force sensor (:class:`ffdock._limits.ForceSensor`) on its contact's
    normal force; its output is the sensed force."""

    PORTS = (
        ("evaluate", "reads", "contact.normal", 1, True),
        ("evaluate", "sets", "sensor.force", 1, True),
        ("evaluate", "sets", "sensor.rate", 1, True),
        ("account", "reads", "contact.normal_rate", 1, True),
        ("account", "sets", "sensor.true_rate", 1, True),
    )
    cdef readonly ForceSensor sensor
    cdef double scratch[2]
    # the ports' offsets (_bound)
    cdef int normal_at, force_at, rate_at, normal_rate_at, true_rate_at

    def __init__(self, ForceSensor sensor):
        if sensor.n_state > 2:
            raise ValueError("SensorBlock: a sensor of at most 2 states")
        self.sensor = sensor

    def _bound(self, signals):
        self.normal_at = self.offset("contact.normal")
        self.force_at = self.offset("sensor.force")
        self.rate_at = self.offset("sensor.rate")
        self.normal_rate_at = self.offset("contact.normal_rate")
        self.true_rate_at = self.offset("sensor.true_rate")

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef double* rate = &ev.dx[self.state] if ev.task == RATES else self.scratch
        sig[self.force_at] = self.sensor.measure(ev.t, sig[self.normal_at], &ev.x[self.state],
                                                 rate, sig + self.rate_at)
        ev.outputs[self.output] = sig[self.force_at]
        return 0

    cdef int account(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        sig[self.true_rate_at] = self.sensor.rate(ev.t, sig[self.normal_at],
                                                  sig[self.normal_rate_at], &ev.x[self.state])
        return 0


cdef class LimitBlock(Block):
    """One arm's force-limit law (:class:`ffdock._limits.ForceLimitLaw`): the gain
    ``gamma`` its controller reads, and its correction of the arm's reference along the
    grasp normal ``n``: ``v_ref += v_corr n``, ``a_ref += a_corr n + v_corr n_dot``."""

    cdef readonly ForceLimitLaw law
    cdef readonly int d
    cdef double[::1] scratch
    # the ports' offsets (_bound)
    cdef int force_at, rate_at, normal_at, normal_dot_at, v_ref_at, a_ref_at, gamma_at, a_corr_at
    cdef int true_rate_at, gamma_dot_at, v_corr_dot_at

    def __init__(self, ForceLimitLaw law, int d=2):
        if d not in (2, 3):
            raise ValueError(f"LimitBlock: expected d = 2 or 3 task directions, got {d}")
        self.law, self.d = law, d
        self.scratch = np.zeros(max(law.n_state, 1))

    @property
    def PORTS(self):
        """The sensed force, the grasp normal and its rate and the references it corrects
        (``d`` entries per arm: 2 in the plane, 3 in space), its gain and corrections."""
        cdef int d = self.d
        return (
            ("evaluate", "reads", "sensor.force", 1, True),
            ("evaluate", "reads", "sensor.rate", 1, True),
            ("evaluate", "reads", "path.normal", d, True),
            ("evaluate", "reads", "path.normal_dot", d, True),
            ("evaluate", "adds", "path.v_ref", d, True),
            ("evaluate", "adds", "path.a_ref", d, True),
            ("evaluate", "sets", "limit.gamma", 1, True),
            ("evaluate", "sets", "limit.a_corr", 1, True),
            ("account", "reads", "sensor.true_rate", 1, True),
            ("account", "sets", "limit.gamma_dot", 1, True),
            ("account", "sets", "limit.v_corr_dot", 1, True),
        )

    def _bound(self, signals):
        self.force_at = self.offset("sensor.force")
        self.rate_at = self.offset("sensor.rate")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")
        self.v_ref_at = self.offset("path.v_ref")
        self.a_ref_at = self.offset("path.a_ref")
        self.gamma_at = self.offset("limit.gamma")
        self.a_corr_at = self.offset("limit.a_corr")
        self.true_rate_at = self.offset("sensor.true_rate")
        self.gamma_dot_at = self.offset("limit.gamma_dot")
        self.v_corr_dot_at = self.offset("limit.v_corr_dot")

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef double* rate = &ev.dx[self.state] if ev.task == RATES else &self.scratch[0]
        cdef Limit lim
        cdef int r
        self.law.limit(ev.t, ev.mode[0], sig[self.force_at], sig[self.rate_at], &ev.x[self.state],
                       &ev.mode[self.mode], &lim, rate, &ev.guards[self.guard],
                       &ev.outputs[self.output])
        sig[self.gamma_at], sig[self.a_corr_at] = lim.gamma, lim.a_corr
        for r in range(self.d):
            sig[self.v_ref_at + r] += lim.v_corr * sig[self.normal_at + r]
            sig[self.a_ref_at + r] += lim.a_corr * sig[self.normal_at + r]
            sig[self.a_ref_at + r] += lim.v_corr * sig[self.normal_dot_at + r]
        return 0

    cdef int account(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        self.law.rates(ev.t, ev.mode[0], sig[self.force_at], sig[self.true_rate_at],
                       &ev.x[self.state], &ev.dx[self.state], &ev.mode[self.mode],
                       sig + self.gamma_dot_at, sig + self.v_corr_dot_at)
        return 0


cdef class ControllerBlock(Block):
    """The arms' controllers (the controller law's :class:`ffdock._impedance.ControlLoop`):
    with the robot, the closed loop's solve for the robot's and the controllers' rates, then
    their books; outside the right-hand side, their stored energies. Each arm's controller
    part has its own state block (the loop knows where) and its stored energies at its own
    outputs, ``outputs`` (one start per arm)."""

    @property
    def SHARED_PORTS(self):
        """What every arm's controller reads: the tips, their references and grasp normals,
        the contacts' forces (the loop's ``d`` entries per arm: 2 in the plane, 3 in space),
        the force-limit laws' gains and corrections."""
        cdef int d = self.loop.d
        return (
            ("evaluate", "reads", "tip.pos", d, True),
            ("evaluate", "reads", "tip.vel", d, True),
            ("evaluate", "reads", "path.v_ref", d, True),
            ("evaluate", "reads", "path.a_ref", d, True),
            ("evaluate", "reads", "limit.gamma", 1, True),
            ("evaluate", "reads", "contact.force", d, True),
            ("account", "reads", "limit.gamma_dot", 1, True),
            ("account", "reads", "limit.v_corr_dot", 1, True),
            ("account", "reads", "limit.a_corr", 1, True),
            ("evaluate", "reads", "path.normal", d, True),
            ("evaluate", "reads", "path.normal_dot", d, True),
        )
    cdef readonly ControlLoop loop
    cdef int[::1] stored_at
    # the ports' offsets (_bound)
    cdef int v_ref_at, a_ref_at, gamma_at, force_at, gamma_dot_at, v_corr_dot_at, a_corr_at
    cdef int normal_at, normal_dot_at, torque_at

    @property
    def PORTS(self):
        """:attr:`SHARED_PORTS`, then ``robot.torque`` (nv, summed): the generalised forces
        other parts put on the robot (a momentum wheel's motor), in the robot's rows."""
        return (*self.SHARED_PORTS, ("evaluate", "sums", "robot.torque", self.loop.nv, False))

    def _bound(self, signals):
        self.v_ref_at = self.offset("path.v_ref")
        self.a_ref_at = self.offset("path.a_ref")
        self.gamma_at = self.offset("limit.gamma")
        self.force_at = self.offset("contact.force")
        self.gamma_dot_at = self.offset("limit.gamma_dot")
        self.v_corr_dot_at = self.offset("limit.v_corr_dot")
        self.a_corr_at = self.offset("limit.a_corr")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")
        self.torque_at = self.offset("robot.torque")
        # The loop reads each arm's grasp normal and its rate from the path's signals, and
        # the generalised forces on the robot from robot.torque.
        cdef int n = self.loop.n_u
        self.loop.normals = signals[self.normal_at:self.normal_at + n]
        self.loop.normal_dots = signals[self.normal_dot_at:self.normal_dot_at + n]
        self.loop.tau_ext = signals[self.torque_at:self.torque_at + self.loop.nv]

    def __init__(self, ControlLoop loop, outputs):
        self.loop = loop
        self.stored_at = np.ascontiguousarray(outputs, dtype=np.intc).reshape(-1)
        if self.stored_at.shape[0] != loop.n_arms:
            raise ValueError("ControllerBlock: expected one output start per arm")

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        if ev.task == RATES:
            return self.loop.solve(ev.t, ev.x, sig + self.v_ref_at, sig + self.a_ref_at,
                                   sig + self.gamma_at, sig + self.force_at, ev.dx)
        if ev.task == SAMPLE:
            self.loop.stored(ev.x, sig + self.v_ref_at, sig + self.gamma_at, &ev.outputs[0],
                             &self.stored_at[0])
        return 0

    cdef int account(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        self.loop.energy(ev.x, sig + self.v_ref_at, sig + self.gamma_at, sig + self.gamma_dot_at,
                         sig + self.v_corr_dot_at, sig + self.a_corr_at, ev.dx, &ev.outputs[0],
                         &self.stored_at[0])
        return 0


cdef class ObjectBlock(Block):
    """The object (a :class:`ffdock._grasp.FreeBody`): its state as the signal ``object.state``;
    its rates under the contacts' forces (their opposites, at the tips) and the wrench
    ``object.wrench`` that other parts add (force at its centre, N, then torque, N m, world);
    its accelerations as ``object.acc``, in the right-hand side only.

    In the plane (:class:`ffdock._grasp.RigidBody`) the state is the pose ``(x, y, phi)`` and
    its rate (6), the forces 2 per arm, the wrench and the accelerations 3; in space
    (:class:`ffdock._object3.RigidBody3`) the state is ``(p, theta, v, omega)`` (12), the forces
    3 per arm, the wrench ``(F, tau)`` and the accelerations ``(v_dot, omega_dot)`` 6."""

    cdef readonly FreeBody body
    cdef readonly int n_arms
    cdef int half  # the state's half: the pose's coordinates (3 in the plane, 6 in space)
    cdef int object_state_at, force_at, tip_pos_at, wrench_at, acc_at  # the ports' offsets (_bound)

    def __init__(self, FreeBody body, int n_arms):
        if body.dim not in (2, 3):
            raise ValueError(f"ObjectBlock: a body of dim 2 or 3, got {body.dim}")
        self.body, self.n_arms = body, n_arms
        self.half = 3 if body.dim == 2 else 6

    @property
    def PORTS(self):
        """The object's state and accelerations, the tips' forces and positions, the wrench:
        widths of its body's dimension (class docstring)."""
        cdef int d = self.body.dim, h = self.half
        return (
            ("publish", "sets", "object.state", 2 * h, False),
            ("evaluate", "reads", "contact.force", d, True),
            ("evaluate", "reads", "tip.pos", d, True),
            ("evaluate", "sums", "object.wrench", h, False),
            ("evaluate", "sets", "object.acc", h, False),
        )

    def _bound(self, signals):
        self.object_state_at = self.offset("object.state")
        self.force_at = self.offset("contact.force")
        self.tip_pos_at = self.offset("tip.pos")
        self.wrench_at = self.offset("object.wrench")
        self.acc_at = self.offset("object.acc")

    cdef int publish(self, Evaluation ev) except -1:
        cdef int i
        for i in range(2 * self.half):
            ev.signals[self.object_state_at + i] = ev.x[self.state + i]
        return 0

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef int i, o = self.state, h = self.half
        cdef double* sig = &ev.signals[0]
        if ev.task != RATES:
            return 0
        self.body.rates(&ev.x[o], self.n_arms, sig + self.tip_pos_at, sig + self.force_at,
                        sig + self.wrench_at, &ev.dx[o])
        for i in range(h):
            sig[self.acc_at + i] = ev.dx[o + h + i]
        return 0

    def run(self, x, signals):
        """The block's stages on one state from Python (tests): ``publish`` then ``evaluate``
        of a right-hand side at the whole state ``x`` on the signal array ``signals`` that
        the block was bound to (:meth:`Block.bind`); the rates of ``x`` (its own block set,
        the rest zero)."""
        cdef Evaluation ev = Evaluation(0, 0, 0)
        ev.task, ev.t = RATES, 0.0
        ev.x = np.ascontiguousarray(x, dtype=float)
        ev.mode = np.zeros(1, dtype=np.intc)
        rates = np.zeros(ev.x.shape[0])
        ev.dx, ev.signals = rates, signals
        self.publish(ev)
        self.evaluate(ev)
        return rates
