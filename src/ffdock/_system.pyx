# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The docking system's right-hand side after its Pinocchio pass, composed from its parts.

:class:`DockingKernel` calls, per evaluation, the parts that
:class:`ffdock.system.DockingSystem` assembled, each at its block of the
state: the robot and the arms' controllers (the controller law's
:class:`ffdock._impedance.ControlLoop`), each arm's contact (:class:`ffdock._grasp.Face`
and :class:`ffdock._grasp.ContactLaw`), force sensor
(:class:`ffdock._impedance.ForceSensor`) and force-limit law
(:class:`ffdock._impedance.ForceLimitLaw`, which may also correct the arm's reference
along its grasp normal), the
manoeuvre's references (:class:`PaperPath`, Eqs 16-19) and the object
(:class:`ffdock._grasp.RigidBody`). It writes no physics of its own: it
moves numbers between the parts.

Layouts (made by :mod:`ffdock.system`, checked here): the state ``x`` of
``size`` entries; the modes ``mode`` (``mode[0]`` the phase, then each arm's
contact mode and its force-limit law's modes); the guard values (each arm's
contact ``switch`` and ``normal - crush_limit``, then its law's guards) and the
outputs (each arm's contact terms, :data:`ffdock._grasp.N_CONTACT_TERMS`, its sensed
force, its law's outputs, then its controller's stored energies).

After the solve, the energy books (:meth:`DockingKernel.rhs`): each contact
integrates what it dissipates, each arm's controller its books
(:meth:`ffdock._impedance.ImpedanceArm.energy`), which need the true rates of the
terms the closed loop holds: from the tips' and the object's accelerations the
compression's, the contact force's, the sensed force's and the law's.
"""

from cpython.mem cimport PyMem_Free, PyMem_Malloc
from libc.math cimport cos, sin, isfinite

import numpy as np

from ffdock._grasp cimport ContactLaw, ContactTerms, Face, Geometry, RigidBody, N_CONTACT_TERMS
from ffdock._impedance cimport ControlLoop, ForceLimitLaw, ForceSensor, Limit


cdef class PaperPath:
    """The manoeuvre of Eqs 16-19 (MODEL.md section 4): the tips' reference velocities.

    Phase 0 (grasp, ``t < t0``): each tip moves along its squeeze direction at
    ``A``. Phase 1 (dock): every tip moves at ``(R cos(omega tau), R sin(omega tau))``,
    ``tau = t - t0``, ``omega = pi / (t_end - t0)``: along a half circle.

    Parameters
    ----------
    squeeze : (n_arms, 2) array_like
        Each tip's squeeze direction (unit, world).
    A, R : float
        Grasp and docking speeds, m/s.
    t0, t_end : float
        End of the grasp phase, end of the manoeuvre, s.
    """

    cdef readonly int n_arms
    cdef readonly double A, R, t0, omega
    cdef double[:, ::1] squeeze

    def __init__(self, squeeze, *, double A, double R, double t0, double t_end):
        self.squeeze = np.array(squeeze, dtype=float).reshape(-1, 2)
        self.n_arms = self.squeeze.shape[0]
        self.A, self.R, self.t0, self.omega = A, R, t0, np.pi / (t_end - t0)

    cdef void reference(self, double t, int phase, double* v, double* a) noexcept nogil:
        """Reference velocities ``v`` and accelerations ``a`` of every tip, ``(n_arms 2)``."""
        cdef int k
        cdef double c, s
        if phase == 0:
            for k in range(self.n_arms):
                v[2 * k], v[2 * k + 1] = self.A * self.squeeze[k, 0], self.A * self.squeeze[k, 1]
                a[2 * k] = a[2 * k + 1] = 0.0
            return
        c, s = cos(self.omega * (t - self.t0)), sin(self.omega * (t - self.t0))
        for k in range(self.n_arms):
            v[2 * k], v[2 * k + 1] = self.R * c, self.R * s
            a[2 * k], a[2 * k + 1] = -self.R * self.omega * s, self.R * self.omega * c

    def velocity(self, double t, int phase):
        """Reference tip velocities (m/s) and accelerations (m/s^2), ``(n_arms, 2)`` each."""
        v, a = np.empty((self.n_arms, 2)), np.empty((self.n_arms, 2))
        cdef double[:, ::1] vv = v
        cdef double[:, ::1] aa = a
        self.reference(t, phase, &vv[0, 0], &aa[0, 0])
        return v, a

    def position(self, t, tips0):
        """Reference tip positions ``(N, n_arms, 2)``, m: the integral of :meth:`velocity`
        from the tips ``tips0`` ``(n_arms, 2)`` at ``t = 0``, at the times ``t`` ``(N,)``."""
        t = np.asarray(t, dtype=float)
        grasp = np.minimum(t, self.t0)[:, None, None]
        out = np.asarray(tips0, dtype=float)[None] + self.A * np.asarray(self.squeeze)[None] * grasp
        tau = np.maximum(t - self.t0, 0.0)
        w = self.omega
        dock = (self.R / w) * np.stack([np.sin(w * tau), 1.0 - np.cos(w * tau)], axis=-1)
        return out + dock[:, None, :]


def _ints(name, values, int n, int low, int high):
    out = np.ascontiguousarray(values, dtype=np.intc).reshape(-1)
    if out.shape[0] != n or (n and (out.min() < low or out.max() > high)):
        raise ValueError(f"DockingKernel: {name} must be {n} offsets in [{low}, {high}]")
    return out


cdef class DockingKernel:
    """One evaluation of the docking system after its Pinocchio pass (module docstring).

    After :meth:`rhs` or :meth:`observe`, :attr:`guards` and :attr:`outputs` hold
    the parts' guard values and outputs at that state, for the solver's events
    and for the run's series.
    """

    cdef ControlLoop loop
    cdef tuple faces, contacts, sensors, limits
    cdef RigidBody body
    cdef PaperPath path
    cdef readonly int n_arms, size, obj, n_mode
    cdef int[::1] contact_state, sensor_state, limit_state, contact_mode, limit_mode
    cdef int[::1] contact_guard, limit_guard, contact_output, sensor_output, limit_output
    cdef int[::1] controller_output
    cdef double[::1] forces, gammas, v_ref, a_ref, scratch, a_corrs, tip_acc
    cdef double[::1] gamma_dots, v_corr_dots, normals
    cdef readonly object guards, outputs
    cdef double[::1] _guards, _outputs
    cdef Geometry* geometry           # each arm's contact geometry of the last _arms()
    cdef ContactTerms* terms          # and its contact's terms, which _books() reads

    def __cinit__(self, *args, **kwargs):
        self.geometry, self.terms = NULL, NULL

    def __dealloc__(self):
        PyMem_Free(self.geometry)
        PyMem_Free(self.terms)

    def __init__(self, *, ControlLoop loop, normals, tuple faces, tuple contacts, tuple sensors,
                 tuple limits, RigidBody body, PaperPath path, int size, int obj, int n_mode,
                 contact_state, sensor_state, limit_state, contact_mode, limit_mode,
                 contact_guard, limit_guard, int n_guard, contact_output, sensor_output,
                 limit_output, controller_output, int n_stored, int n_output):
        cdef int n = loop.n_arms, k, most_state = 0, most_mode = 0, most_guard = 0, most_out = 0
        cdef ForceLimitLaw law
        if loop.d != 2 or not (len(faces) == len(contacts) == len(sensors) == len(limits) == n
                               == path.n_arms):
            raise ValueError("DockingKernel: expected a planar loop and one face, contact law, "
                             "sensor, force-limit law and reference per arm")
        for k in range(n):
            if (not isinstance(faces[k], Face) or not isinstance(contacts[k], ContactLaw)
                    or not isinstance(sensors[k], ForceSensor)):
                raise TypeError("DockingKernel: expected Face, ContactLaw and ForceSensor objects")
            most_state = max(most_state, (<ForceSensor>sensors[k]).n_state)
            law = <ForceLimitLaw?>limits[k]
            most_state = max(most_state, law.n_state)
            most_mode, most_guard = max(most_mode, law.n_mode), max(most_guard, law.n_guard)
            most_out = max(most_out, law.n_output)
        if not 2 * loop.nv <= obj <= size - 6:
            raise ValueError("DockingKernel: the object's block lies outside the state")
        self.loop, self.faces, self.contacts, self.limits = loop, faces, contacts, limits
        self.sensors = sensors
        self.body, self.path = body, path
        self.n_arms, self.size, self.obj, self.n_mode = n, size, obj, n_mode
        self.contact_state = _ints("contact_state", contact_state, n, 0, size - 1)
        self.sensor_state = _ints("sensor_state", sensor_state, n, 0, size - most_state)
        self.limit_state = _ints("limit_state", limit_state, n, 0, size - most_state)
        self.contact_mode = _ints("contact_mode", contact_mode, n, 1, n_mode - 1)
        self.limit_mode = _ints("limit_mode", limit_mode, n, 1, n_mode - most_mode)
        self.contact_guard = _ints("contact_guard", contact_guard, n, 0, n_guard - 2)
        self.limit_guard = _ints("limit_guard", limit_guard, n, 0, n_guard - most_guard)
        self.contact_output = _ints("contact_output", contact_output, n, 0,
                                    n_output - N_CONTACT_TERMS)
        self.sensor_output = _ints("sensor_output", sensor_output, n, 0, n_output - 1)
        self.limit_output = _ints("limit_output", limit_output, n, 0, n_output - most_out)
        self.controller_output = _ints("controller_output", controller_output, n, 0,
                                       n_output - n_stored)
        self.normals = np.ascontiguousarray(normals, dtype=float).reshape(-1)
        if self.normals.shape[0] != 2 * n:
            raise ValueError("DockingKernel: expected one grasp normal (2,) per arm")
        self.forces, self.v_ref, self.a_ref = np.zeros(2 * n), np.zeros(2 * n), np.zeros(2 * n)
        self.gammas, self.scratch = np.zeros(n), np.zeros(max(most_state, 1))
        self.a_corrs, self.gamma_dots, self.v_corr_dots = np.zeros(n), np.zeros(n), np.zeros(n)
        self.tip_acc = np.zeros(2 * n)
        self.guards, self.outputs = np.zeros(n_guard), np.zeros(n_output)
        self._guards, self._outputs = self.guards, self.outputs
        self.geometry = <Geometry*>PyMem_Malloc(n * sizeof(Geometry))
        self.terms = <ContactTerms*>PyMem_Malloc(n * sizeof(ContactTerms))
        if self.geometry == NULL or self.terms == NULL:
            raise MemoryError()

    def configuration(self, const double[::1] x, double[::1] q):
        """Write Pinocchio's ``q`` (nq,) of the robot's state into ``q``: the planar root's
        angle as (cos, sin), as :func:`ffdock.dynamics.configuration` does."""
        cdef int nv = self.loop.nv
        if x.shape[0] < nv or q.shape[0] != nv + 1:
            raise ValueError(f"DockingKernel.configuration: q must have {nv + 1} entries")
        self._configuration(x, q)

    cdef inline void _configuration(self, const double[::1] x, double[::1] q) noexcept:
        cdef int j, nv = self.loop.nv
        q[0], q[1], q[2], q[3] = x[0], x[1], cos(x[2]), sin(x[2])
        for j in range(3, nv):
            q[j + 1] = x[j]

    cdef int _check(self, const double[::1] x, const int[::1] mode) except -1:
        if x.shape[0] != self.size or mode.shape[0] != self.n_mode:
            raise ValueError(f"DockingKernel: x has {x.shape[0]} entries and mode "
                             f"{mode.shape[0]}, expected {self.size} and {self.n_mode}")
        return 0

    cdef void _arms(self, double t, const double[::1] x, const int[::1] mode, const double* pos,
                    const double* vel, double* dx) noexcept:
        """Each arm's contact, sensor and force-limit law: ``forces``, ``gammas``, the laws'
        corrections of ``v_ref`` and ``a_ref``, the guards, the outputs and (where ``dx`` is
        not NULL) the sensors' and the laws' state rates. Keeps each arm's contact geometry
        and terms for :meth:`_books`."""
        cdef int k, i, o, r
        cdef Face face
        cdef ContactLaw contact
        cdef ForceSensor sensor
        cdef ForceLimitLaw law
        cdef Geometry* g
        cdef ContactTerms* c
        cdef Limit lim
        cdef double sensed, sensed_rate
        cdef double* rate
        for k in range(self.n_arms):
            face = <Face>self.faces[k]
            contact = <ContactLaw>self.contacts[k]
            sensor = <ForceSensor>self.sensors[k]
            law = <ForceLimitLaw>self.limits[k]
            g, c = &self.geometry[k], &self.terms[k]
            face.geometry(&pos[2 * k], &vel[2 * k], &x[self.obj], g)
            contact.evaluate(g, mode[self.contact_mode[k]], c)
            self.forces[2 * k], self.forces[2 * k + 1] = c.fx, c.fy
            o = self.contact_output[k]
            self._outputs[o], self._outputs[o + 1], self._outputs[o + 2] = c.fx, c.fy, c.normal
            self._outputs[o + 3], self._outputs[o + 4] = c.tangential, c.compression
            self._outputs[o + 5], self._outputs[o + 6] = c.compression_rate, c.slip
            self._outputs[o + 7] = c.switch
            self._outputs[o + 8], self._outputs[o + 9] = c.potential, c.dissipation
            self._outputs[o + 10] = c.power
            if dx != NULL:
                dx[self.contact_state[k]] = c.dissipation
            i = self.contact_guard[k]
            self._guards[i], self._guards[i + 1] = c.switch, c.normal - contact.crush_limit
            rate = &dx[self.sensor_state[k]] if dx != NULL else &self.scratch[0]
            sensed = sensor.measure(c.normal, &x[self.sensor_state[k]], rate, &sensed_rate)
            self._outputs[self.sensor_output[k]] = sensed
            rate = &dx[self.limit_state[k]] if dx != NULL else &self.scratch[0]
            law.limit(t, mode[0], sensed, sensed_rate, &x[self.limit_state[k]],
                      &mode[self.limit_mode[k]], &lim, rate, &self._guards[self.limit_guard[k]],
                      &self._outputs[self.limit_output[k]])
            self.gammas[k], self.a_corrs[k] = lim.gamma, lim.a_corr
            for r in range(2):
                self.v_ref[2 * k + r] += lim.v_corr * self.normals[2 * k + r]
                self.a_ref[2 * k + r] += lim.a_corr * self.normals[2 * k + r]

    cdef void _books(self, double t, const double[::1] x, const int[::1] mode,
                     double[::1] dx) noexcept:
        """The energy books after the solve and :meth:`_arms`: the true rates of what the closed
        loop held (the compression's, each contact force's, its sensed force's, its law's),
        then each arm's controller books."""
        cdef int k, o = self.obj
        cdef Face face
        cdef ContactLaw contact
        cdef ForceSensor sensor
        cdef ForceLimitLaw law
        cdef Geometry* g
        cdef double delta_ddot, force_rate, sensed, sensed_rate
        self.loop.tip_accelerations(x, dx, &self.tip_acc[0])
        for k in range(self.n_arms):
            face = <Face>self.faces[k]
            contact = <ContactLaw>self.contacts[k]
            sensor = <ForceSensor>self.sensors[k]
            law = <ForceLimitLaw>self.limits[k]
            g = &self.geometry[k]
            delta_ddot = face.compression_acceleration(g, &self.tip_acc[2 * k], &x[o], &dx[o + 3])
            force_rate = contact.force_rate(g.delta, g.delta_dot, delta_ddot,
                                            mode[self.contact_mode[k]])
            sensed = self._outputs[self.sensor_output[k]]
            sensed_rate = sensor.rate(self.terms[k].normal, force_rate,
                                      &x[self.sensor_state[k]])
            law.rates(t, mode[0], sensed, sensed_rate, &x[self.limit_state[k]],
                      &dx[self.limit_state[k]], &mode[self.limit_mode[k]], &self.gamma_dots[k],
                      &self.v_corr_dots[k])
        self.loop.energy(x, &self.v_ref[0], &self.gammas[0], &self.gamma_dots[0],
                         &self.v_corr_dots[0], &self.a_corrs[0], dx, &self._outputs[0],
                         &self.controller_output[0])

    def rhs(self, double t, const double[::1] x, const int[::1] mode, tuple jacobians):
        """The state's time derivative (a new array) in ``mode``.

        ``jacobians``: the tips' Jacobians, then their time variations, (6, nv) each,
        LOCAL_WORLD_ALIGNED, from the Pinocchio pass at ``x`` (``computeAllTerms`` and
        the frames' placements).
        """
        cdef int i, o = self.obj
        self._check(x, mode)
        dx = np.zeros(self.size)
        cdef double[::1] out = dx
        self.loop.kinematics(x, jacobians)
        self.path.reference(t, mode[0], &self.v_ref[0], &self.a_ref[0])
        self._arms(t, x, mode, &self.loop.pos[0], &self.loop.vel[0], &out[0])
        self.loop.solve(t, x, &self.v_ref[0], &self.a_ref[0], &self.gammas[0], &self.forces[0],
                        out)
        for i in range(3):
            out[o + i] = x[o + 3 + i]
        self.body.acceleration(&x[o], self.n_arms, &self.loop.pos[0], &self.forces[0],
                               &out[o + 3])
        self._books(t, x, mode, out)
        for i in range(self.size):
            if not isfinite(out[i]):
                raise FloatingPointError(f"non-finite state derivative (entry {i})")
        return dx

    def observe(self, double t, const double[::1] x, const int[::1] mode,
                const double[:, :] tip_vel):
        """Only the guards and the outputs at ``(t, x)``, from the tips' velocities
        ``(n_arms, >= 2)`` of a Pinocchio pass at ``x`` (forward kinematics and the frames'
        placements): every output but the controllers' stored energies, which need the
        closed loop's solve (:meth:`rhs`)."""
        cdef int k
        self._check(x, mode)
        if tip_vel.shape[0] != self.n_arms or tip_vel.shape[1] < 2:
            raise ValueError(f"DockingKernel.observe: tip_vel must be {self.n_arms} x 2")
        for k in range(self.n_arms):
            self.loop.vel[2 * k], self.loop.vel[2 * k + 1] = tip_vel[k, 0], tip_vel[k, 1]
        self.loop.tip_positions()
        self.path.reference(t, mode[0], &self.v_ref[0], &self.a_ref[0])
        self._arms(t, x, mode, &self.loop.pos[0], &self.loop.vel[0], NULL)

    def series(self, const double[::1] t, const double[:, ::1] X, const int[:, ::1] modes,
               observation, q, v, const double[::1] hg,
               const double[::1] com, double[:, :, ::1] tip, double[:, :, ::1] tip_vel,
               double[:, ::1] centroidal, double[::1] kinetic, double[:, ::1] guards,
               double[:, ::1] outputs):
        """Every output and guard at the samples ``(t, X)`` (N,), (N, size) in ``modes``
        (N, n_mode), without the closed loop's solve: one compiled pass.

        Per sample it writes the robot's Pinocchio ``q`` and ``v`` into the arrays ``q`` and
        ``v`` and calls ``observation(q, v)``, the Pinocchio pass of an observation
        (:meth:`ffdock.dynamics.RobotPass.observation`), which returns the tips' Jacobians
        and the robot's kinetic energy and leaves the centroidal momentum and the centre of
        mass in the live views ``hg`` (6,) and ``com`` (3,). Writes the tips' positions and
        velocities ``(N, n_arms, 2)``, ``centroidal`` (N, 9) (``hg`` then ``com``),
        ``kinetic`` (N,), the guards and every part's outputs, the controllers' stored
        energies included (functions of the state).
        """
        cdef int i, j, k, n = t.shape[0], nv = self.loop.nv
        cdef const double[::1] x
        cdef double[::1] qm = q
        cdef double[::1] vm = v
        if (X.shape[0] != n or modes.shape[0] != n or tip.shape[0] != n
                or tip_vel.shape[0] != n or centroidal.shape[0] != n or kinetic.shape[0] != n
                or guards.shape[0] != n or outputs.shape[0] != n):
            raise ValueError(f"DockingKernel.series: every array must have {n} samples")
        if (X.shape[1] != self.size or modes.shape[1] != self.n_mode
                or qm.shape[0] != nv + 1 or vm.shape[0] != nv or hg.shape[0] != 6
                or com.shape[0] != 3 or tip.shape[1] != self.n_arms or tip.shape[2] != 2
                or tip_vel.shape[1] != self.n_arms or tip_vel.shape[2] != 2
                or centroidal.shape[1] != 9 or guards.shape[1] != self._guards.shape[0]
                or outputs.shape[1] != self._outputs.shape[0]):
            raise ValueError("DockingKernel.series: an array's second size does not match "
                             "the system's layout")
        for i in range(n):
            x = X[i]
            self._configuration(x, qm)
            for j in range(nv):
                vm[j] = x[nv + j]
            jacobians, kinetic[i] = observation(q, v)
            self.loop.kinematics(x, jacobians)
            self.path.reference(t[i], modes[i, 0], &self.v_ref[0], &self.a_ref[0])
            self._arms(t[i], x, modes[i], &self.loop.pos[0], &self.loop.vel[0], NULL)
            self.loop.stored(x, &self.v_ref[0], &self.gammas[0], &self._outputs[0],
                             &self.controller_output[0])
            for k in range(self.n_arms):
                tip[i, k, 0], tip[i, k, 1] = self.loop.pos[2 * k], self.loop.pos[2 * k + 1]
                tip_vel[i, k, 0] = self.loop.vel[2 * k]
                tip_vel[i, k, 1] = self.loop.vel[2 * k + 1]
            for j in range(6):
                centroidal[i, j] = hg[j]
            for j in range(3):
                centroidal[i, 6 + j] = com[j]
            guards[i, :] = self._guards
            outputs[i, :] = self._outputs

    def tips(self):
        """The tips' positions and velocities of the last :meth:`rhs` or :meth:`observe`,
        ``(n_arms, 2)`` each."""
        shape = (self.n_arms, 2)
        return (np.asarray(self.loop.pos).reshape(shape).copy(),
                np.asarray(self.loop.vel).reshape(shape).copy())
