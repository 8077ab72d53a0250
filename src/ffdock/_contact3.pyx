# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""A tip against a plane face of a rigid object in space, compiled (the planar contact's laws
in three dimensions).

- :class:`Face3`: a plane of the object, given in its body frame by its outward unit normal
  ``n_b`` and a point ``c_b`` on it (its centre), with an orthonormal tangent basis
  ``(t1_b, t2_b)`` fixed in the body (``(t1, t2, n)`` right-handed). The object's state is
  ``(p, theta, v, omega)``: its centre, its rotation vector (``R = exp([theta]x)``,
  :mod:`ffdock._rotation`), the centre's velocity and the angular velocity, all world. Then
  ``n = R n_b``, ``c = p + R c_b``, the compression ``delta = (c - tip) . n`` and the tip's
  coordinates in the face's plane ``sigma_i = (tip - c) . t_i``. Their rates come from the
  tip's velocity relative to the material point of the object under it,
  ``w = v_tip - (v + omega x r)`` with ``r = tip - p``: ``delta_dot = -w . n`` and
  ``sigma_dot_i = w . t_i`` (the terms of the face's turning cancel).
- :func:`contact_terms3`: the normal law along ``n`` is the compiled
  :class:`ffdock._grasp.ContactLaw`'s (its ``normal_force``, ``force_rate``, ``released``);
  the tangential law acts in the face's plane, on the offset ``s = sigma - a`` of the tip
  from the pad's anchor ``a`` (two states, face coordinates):

  - the pad: the 2-D spring-damper ``F_t = -(K_p s + R_p s_dot)``;
  - Coulomb (``law.coulomb``): the pad in series with a slider, whose position is the anchor.
    With ``q = K_p s + R_p sigma_dot`` (what the pad would carry with the anchor held),
    sticking: the anchor is held and ``F_t = -q``; slipping: ``F_t = -mu_k F u`` along the
    unit slip velocity ``u``, and the pad's balance ``R_p v = q - mu_k F u`` makes ``v``
    parallel to ``q``: ``u = q / |q|`` and ``v = (|q| - mu_k F) u / R_p``.

  One guard decides both switches, a smooth scalar that changes sign at each: sticking
  ``|F_t| - mu_s F`` (rises through zero: slip), slipping ``|q| - mu_k F = R_p |v|`` (falls
  through zero: stick, ``F_t`` continuous there). Near either zero ``|q|`` is about
  ``mu F > 0``, where it is smooth (a unit slip velocity in 2-D never changes sign, its
  magnitude does): the solver's event locates each switch to its tolerance. At the onset the
  slipping guard is ``(mu_s - mu_k) F >= 0``, at the stick the sticking one
  ``(mu_k - mu_s) F <= 0``: neither switch starts past its zero.
- :class:`ContactBlock3`: one arm's contact as a block of the docking system
  (:mod:`ffdock._system`), its layout (states, modes, guards, switches, books) as the planar
  block's (:mod:`ffdock.grasp`).

Energy: in contact the gripper stores ``V_n(delta)`` and the pad ``K_p |s|^2 / 2``; the bodies
put ``P = F delta_dot - F_t . sigma_dot`` into the contact (the work of the force on the tip
and of its reaction on the object, at the tip point), of which the normal law dissipates
``(F - dV_n/d delta) delta_dot``, the pad's damper ``R_p |s_dot|^2`` (``s_dot = sigma_dot -
v``) and the slider ``mu_k F |v|``: ``P = dV/dt + D``.
"""

from libc.math cimport sqrt

import numpy as np

from ffdock._grasp cimport ContactLaw, ContactTerms
from ffdock._rotation cimport rv_matrix
from ffdock._system cimport GUARDS, RATES, Block, Evaluation

from ffdock._system import contact_ports


cdef inline double _dot(const double* a, const double* b) noexcept nogil:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


cdef inline void _cross(const double* a, const double* b, double* out) noexcept nogil:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


cdef inline void _turn(const double* R, const double* a, double* out) noexcept nogil:
    """``out = R a`` (R row-major 3 x 3)."""
    cdef int i
    for i in range(3):
        out[i] = R[3 * i] * a[0] + R[3 * i + 1] * a[1] + R[3 * i + 2] * a[2]


def _vector3(name, value):
    try:
        v = np.asarray(value, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: got {value!r}; expected 3 numbers") from None
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: got {value!r}; expected 3 finite numbers")
    return v


cdef class Face3:
    """A plane face of the object that one tip presses, fixed in the object's frame.

    Parameters
    ----------
    normal : (3,) array_like
        Outward normal ``n_b`` of the face in the object's frame (normalised here).
    centre : (3,) array_like
        A point ``c_b`` of the face's plane in the object's frame (its centre), m: the origin
        of the pad's anchor.
    tangent : (3,) array_like, optional
        The first tangent ``t1_b``: its part in the face's plane, normalised. Default
        ``z_b x n_b`` normalised (the planar face's tangent ``t = z x n``), or ``x_b x n_b``
        where ``n_b`` is within 25 deg of the z axis (``|n_b,z| > 0.9``). ``t2_b = n_b x t1_b``
        (``t2_b = z_b`` for a normal in the x-y plane).
    """

    def __init__(self, normal, centre, tangent=None):
        cdef int i
        n = _vector3("Face3.normal", normal)
        if not np.linalg.norm(n) > 0:
            raise ValueError(f"Face3.normal: got {tuple(n)!r}; expected a non-zero 3-vector")
        n = n / np.linalg.norm(n)
        if tangent is None:
            axis = np.array([1.0, 0.0, 0.0]) if abs(n[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
            t1 = np.cross(axis, n)
        else:
            t1 = _vector3("Face3.tangent", tangent)
            t1 = t1 - t1.dot(n) * n
            if not np.linalg.norm(t1) > 1e-9 * max(np.linalg.norm(tangent), 1.0):
                raise ValueError(f"Face3.tangent: got {tuple(tangent)!r} along the normal; "
                                 "expected a vector with a part in the face's plane")
        t1 = t1 / np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        c = _vector3("Face3.centre", centre)
        for i in range(3):
            self.n_b[i], self.t1_b[i], self.t2_b[i], self.c_b[i] = n[i], t1[i], t2[i], c[i]

    @property
    def normal(self):
        """Outward unit normal ``n_b`` in the object's frame."""
        return tuple(self.n_b[i] for i in range(3))

    @property
    def centre(self):
        """The face's centre ``c_b`` in the object's frame, m."""
        return tuple(self.c_b[i] for i in range(3))

    @property
    def offset(self):
        """The face's distance from the object's centre along its normal, ``c_b . n_b``, m
        (the planar :class:`ffdock._grasp.Face`'s ``offset``)."""
        return self.c_b[0] * self.n_b[0] + self.c_b[1] * self.n_b[1] + self.c_b[2] * self.n_b[2]

    @property
    def tangents(self):
        """``(t1_b, t2_b)``, the face's tangent basis in the object's frame."""
        return (tuple(self.t1_b[i] for i in range(3)), tuple(self.t2_b[i] for i in range(3)))

    def __repr__(self):
        return (f"Face3(normal={self.normal!r}, centre={self.centre!r}, "
                f"tangent={self.tangents[0]!r})")

    def __reduce__(self):
        return Face3, (self.normal, self.centre, self.tangents[0])

    def __eq__(self, other):
        return isinstance(other, Face3) and self.__reduce__() == other.__reduce__()

    def __hash__(self):
        return hash(self.__reduce__()[1])

    cdef void geometry(self, const double* tip, const double* tip_vel, const double* body,
                       Geometry3* g) noexcept nogil:
        """``g`` for a tip (position, velocity) against this face of the body ``(p, theta,
        v, omega)`` (12 entries, world)."""
        cdef double R[9]
        cdef double cw[3]
        cdef double wr[3]
        cdef int i
        rv_matrix(body + 3, R)
        _turn(R, self.n_b, g.n)
        _turn(R, self.t1_b, g.t1)
        _turn(R, self.t2_b, g.t2)
        _turn(R, self.c_b, cw)
        for i in range(3):
            g.r[i] = tip[i] - body[i]
        _cross(body + 9, g.r, wr)
        for i in range(3):
            g.w[i] = tip_vel[i] - body[6 + i] - wr[i]
            cw[i] = g.r[i] - cw[i]       # tip - c
        g.delta = -_dot(cw, g.n)
        g.delta_dot = -_dot(g.w, g.n)
        g.face[0], g.face[1] = _dot(cw, g.t1), _dot(cw, g.t2)
        g.face_dot[0], g.face_dot[1] = _dot(g.w, g.t1), _dot(g.w, g.t2)

    cdef double compression_acceleration(self, const Geometry3* g, const double* tip_acc,
                                         const double* body, const double* body_acc) noexcept nogil:
        """``delta_ddot`` from the tip's acceleration and the body's ``(a, alpha)`` (world).

        With ``delta_dot = (v_m - v_tip) . n``, ``v_m = v + omega x r`` and ``n_dot = omega x n``:
        ``delta_ddot = (a + alpha x r + omega x (v_tip - v) - a_tip) . n - w . (omega x n)``,
        where ``v_tip - v = w + omega x r``.
        """
        cdef const double* omega = body + 9
        cdef double ar[3]
        cdef double u[3]
        cdef double wn[3]
        cdef double rel[3]
        cdef int i
        _cross(body_acc + 3, g.r, ar)
        _cross(omega, g.r, u)
        for i in range(3):
            u[i] += g.w[i]                # v_tip - v
        _cross(omega, u, rel)
        _cross(omega, g.n, wn)
        for i in range(3):
            rel[i] += body_acc[i] + ar[i] - tip_acc[i]
        return _dot(rel, g.n) - _dot(g.w, wn)


cdef void contact_terms3(ContactLaw law, const Geometry3* g, bint active, bint slipping,
                         const double* anchor, double free, Contact3Terms* out) noexcept nogil:
    """Every term of the contact at ``g`` in the modes ``active`` and ``slipping`` (Coulomb's
    law only), the pad anchored at ``anchor`` (two states, m, face coordinates), the gripper's
    end out of contact free at compression ``free`` (a state, m;
    :meth:`ffdock._grasp.ContactLaw.released`). Module docstring for the laws."""
    cdef double normal, switch, spring, potential, qn, speed, mu_k = law.mu_k
    cdef double q[2]
    cdef double s_dot[2]
    cdef ContactTerms free_terms
    cdef int i
    law.normal_force(g.delta, g.delta_dot, active, &normal, &switch, &spring, &potential)
    out.dissipation = out.power = out.free_rate = out.distance_rate = out.friction = 0.0
    for i in range(2):
        out.slip[i] = g.face[i] - anchor[i]
        out.touch[i] = g.face[i]
        out.tangential[i] = out.slip_velocity[i] = 0.0
    if active:
        for i in range(2):
            q[i] = law.K_p * out.slip[i] + law.R_p * g.face_dot[i]
            s_dot[i] = g.face_dot[i]
        qn = sqrt(q[0] * q[0] + q[1] * q[1])
        if slipping and law.coulomb:
            speed = (qn - mu_k * normal) / law.R_p
            for i in range(2):
                q[i] = q[i] / qn if qn > 0.0 else 0.0      # u
                out.tangential[i] = -mu_k * normal * q[i]
                out.slip_velocity[i] = speed * q[i]
                s_dot[i] = g.face_dot[i] - out.slip_velocity[i]
            out.distance_rate, out.friction = speed, mu_k * normal * speed
            out.guard_slip = qn - mu_k * normal
        else:
            for i in range(2):
                out.tangential[i] = -q[i]
            out.guard_slip = qn - law.mu_s * normal
        out.potential = potential + 0.5 * law.K_p * (out.slip[0] * out.slip[0]
                                                     + out.slip[1] * out.slip[1])
        out.dissipation = ((normal - spring) * g.delta_dot
                           + law.R_p * (s_dot[0] * s_dot[0] + s_dot[1] * s_dot[1]))
        out.power = normal * g.delta_dot - (out.tangential[0] * g.face_dot[0]
                                            + out.tangential[1] * g.face_dot[1])
        out.switch = switch
    else:
        law.released(switch, spring, free, &free_terms)
        out.potential, out.dissipation = free_terms.potential, free_terms.dissipation
        out.free_rate, out.switch = free_terms.free_rate, free_terms.switch
        out.guard_slip = -1.0   # no slip out of contact (the mode is cleared there)
    for i in range(3):
        out.f[i] = normal * g.n[i] + out.tangential[0] * g.t1[i] + out.tangential[1] * g.t2[i]
    out.normal = normal
    out.compression, out.compression_rate = g.delta, g.delta_dot


#: The outputs of a contact in space, in the order its block writes them (SI units, world):
#: the force on the tip (x, y, z), the normal force F, the pad force F_t along (t1, t2), the
#: compression delta, its rate, the offset s from the pad's anchor (t1, t2), the switch, the
#: energy stored (J), dissipated (W) and put in by the bodies (W), and where the tip touches:
#: the anchor that puts s = 0 (t1, t2; m, a contact made is anchored there).
OUTPUTS3 = (
    "force_x", "force_y", "force_z", "normal", "tangential_1", "tangential_2", "compression",
    "compression_rate", "slip_1", "slip_2", "switch", "potential", "dissipation", "power",
    "touch_1", "touch_2",
)  # fmt: skip
#: What Coulomb's law adds: the anchor's slip velocity on the face (t1, t2; m/s, 0 sticking),
#: the slip distance (m, a state) and the power the sliding dissipates, ``mu_k F |v|`` (W).
FRICTION_OUTPUTS3 = ("slip_velocity_1", "slip_velocity_2", "slip_distance", "friction")

cdef enum:
    N_OUT = 16


cdef void _write(const Contact3Terms* c, double* out) noexcept nogil:
    """:data:`OUTPUTS3` from ``c``, into ``out``."""
    out[0], out[1], out[2], out[3] = c.f[0], c.f[1], c.f[2], c.normal
    out[4], out[5] = c.tangential[0], c.tangential[1]
    out[6], out[7] = c.compression, c.compression_rate
    out[8], out[9], out[10], out[11] = c.slip[0], c.slip[1], c.switch, c.potential
    out[12], out[13], out[14], out[15] = c.dissipation, c.power, c.touch[0], c.touch[1]


def contact3(ContactLaw law, Face3 face, tip, tip_vel, body, bint active, bint slipping=False,
             anchor=(0.0, 0.0), double free=0.0):
    """:func:`contact_terms3` from Python.

    Parameters
    ----------
    law : ffdock._grasp.ContactLaw
        Its normal law, pad and (with ``law.coulomb``) friction coefficients.
    face : Face3
    tip, tip_vel : (3,) array_like
        Tip position (m) and velocity (m/s), world.
    body : (12,) array_like
        The object's ``(p, theta, v, omega)``, world.
    active, slipping : bool
        The modes a simulator holds (in contact; slipping, Coulomb only).
    anchor : (2,) array_like
        The pad's anchor, face coordinates (m).
    free : float
        Out of contact, the gripper's free compression (m).

    Returns
    -------
    dict
        :data:`OUTPUTS3` and :data:`FRICTION_OUTPUTS3` but ``slip_distance`` (the slip
        distance's rate ``distance_rate`` instead), and ``guard_slip``.
    """
    cdef double[::1] p = _vector3("tip", tip)
    cdef double[::1] v = _vector3("tip_vel", tip_vel)
    cdef double[::1] b = np.ascontiguousarray(body, dtype=float).reshape(12)
    cdef double[::1] a = np.ascontiguousarray(anchor, dtype=float).reshape(2)
    cdef Geometry3 g
    cdef Contact3Terms c
    cdef double out[N_OUT]
    face.geometry(&p[0], &v[0], &b[0], &g)
    contact_terms3(law, &g, active, slipping, &a[0], free, &c)
    _write(&c, out)
    terms = {name: out[i] for i, name in enumerate(OUTPUTS3)}
    terms.update(slip_velocity_1=c.slip_velocity[0], slip_velocity_2=c.slip_velocity[1],
                 distance_rate=c.distance_rate, friction=c.friction, guard_slip=c.guard_slip,
                 free_rate=c.free_rate)
    return terms


def compression_acceleration3(Face3 face, tip, tip_vel, tip_acc, body, body_acc):
    """:meth:`Face3.compression_acceleration` from Python: ``delta_ddot`` (m/s^2) of a tip
    (position, velocity, acceleration; (3,) each) against ``face`` of the body (12,) whose
    centre's and angular accelerations are ``body_acc`` (6,), world."""
    cdef double[::1] p = _vector3("tip", tip)
    cdef double[::1] v = _vector3("tip_vel", tip_vel)
    cdef double[::1] acc = _vector3("tip_acc", tip_acc)
    cdef double[::1] b = np.ascontiguousarray(body, dtype=float).reshape(12)
    cdef double[::1] ba = np.ascontiguousarray(body_acc, dtype=float).reshape(6)
    cdef Geometry3 g
    face.geometry(&p[0], &v[0], &b[0], &g)
    return face.compression_acceleration(&g, &acc[0], &b[0], &ba[0])


cdef class ContactBlock3(ContactPorts):
    """One arm's contact in space: its tip against its plane face of the object
    (:class:`Face3`) under its law (:class:`ffdock._grasp.ContactLaw`), the object's state the
    12 entries ``(p, theta, v, omega)`` of ``object.state``. Its states: what it dissipates,
    the pad's anchor (2, face coordinates) and the gripper's free compression, then with
    Coulomb's law the slip distance and the friction's dissipation (:attr:`STATES`); its modes
    in contact, then slipping; its guards the switch, ``normal - crush_limit``, then the slip
    guard (module docstring); its outputs :data:`OUTPUTS3`, then :data:`FRICTION_OUTPUTS3`.
    The layout's Python side (:attr:`SWITCHES`, :attr:`BOOKS`, :attr:`JUMPS`) is the planar
    contact's (:class:`ffdock.grasp.PadParams`), with two anchor states."""

    PORTS = contact_ports(3)

    def __init__(self, Face3 face, ContactLaw law):
        if law.coulomb and not law.R_p > 0:
            raise ValueError(f"ContactBlock3: R_p = {law.R_p!r} with Coulomb's law; expected "
                             "R_p > 0 (the pad's damper sets the slip velocity)")
        self.face, self.law = face, law

    @property
    def STATES(self):
        """The contact's states."""
        pad = ("D", "anchor_1", "anchor_2", "free")
        return pad + ("slip_distance", "D_friction") if self.law.coulomb else pad

    @property
    def MODES(self):
        """The contact's modes."""
        return ("in_contact", "slipping") if self.law.coulomb else ("in_contact",)

    @property
    def GUARDS(self):
        """The contact's guards."""
        return ("switch", "crush", "slip") if self.law.coulomb else ("switch", "crush")

    @property
    def OUTPUTS(self):
        """The contact's outputs."""
        return OUTPUTS3 + (FRICTION_OUTPUTS3 if self.law.coulomb else ())

    @property
    def SWITCHES(self):
        """What its guards switch (:mod:`ffdock.hybrid`): the contact, made with the pad
        anchored unstretched under the tip and opened with the gripper's end left free at its
        compression (as the planar contact's); with Coulomb's law, losing contact ends a slip,
        and the slip guard toggles slipping (off at t = 0 and where the contact is made)."""
        from ffdock.hybrid import Switch

        contact = dict(guard=0, mode=0, on="contact_on", off="contact_lost",
                       off_engaged="grasp_lost", sets=((1, "touch_1"), (2, "touch_2")),
                       releases=((3, "compression"),))
        if not self.law.coulomb:
            return (Switch(**contact),)
        return (Switch(**contact, clears=(1,)),
                Switch(guard=2, mode=1, on="slip_on", off="slip_off", initial=0))

    @property
    def WATCHES(self):
        """The crush margin's watch."""
        from ffdock.hybrid import Watch

        return (Watch(guard=1, event="crush"),)

    @property
    def BOOKS(self):
        """Its energy books, the planar contact's (:attr:`ffdock.grasp.PadParams.PAD_BOOKS`,
        with Coulomb's the friction's)."""
        from ffdock.grasp import _Coulomb, PadParams

        return PadParams.PAD_BOOKS + (_Coulomb.BOOKS if self.law.coulomb else ())

    @property
    def JUMPS(self):
        """Where a jump of its stored energy goes: a contact that opens with its pad stretched
        loses ``K_p |s|^2 / 2`` into ``D`` (:attr:`ffdock.grasp.PadParams.JUMPS`); the other
        switches leave the stored energy continuous."""
        from ffdock.grasp import PadParams

        return PadParams.JUMPS

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef double* out = &ev.outputs[self.output]
        cdef double* guard = &ev.guards[self.guard]
        cdef Contact3Terms* c = &self.c
        cdef int o = self.state, i
        cdef bint coulomb = self.law.coulomb
        cdef bint slipping = coulomb and ev.mode[self.mode + 1]
        self.face.geometry(sig + self.tip_pos_at, sig + self.tip_vel_at,
                           sig + self.object_state_at, &self.g)
        contact_terms3(self.law, &self.g, ev.mode[self.mode], slipping, &ev.x[o + 1],
                       ev.x[o + 3], c)
        for i in range(3):
            sig[self.force_at + i] = c.f[i]
        sig[self.normal_at] = c.normal
        _write(c, out)
        if coulomb:
            out[N_OUT], out[N_OUT + 1] = c.slip_velocity[0], c.slip_velocity[1]
            out[N_OUT + 2], out[N_OUT + 3] = ev.x[o + 4], c.friction
        if ev.task == RATES:
            ev.dx[o], ev.dx[o + 3] = c.dissipation, c.free_rate
            ev.dx[o + 1], ev.dx[o + 2] = c.slip_velocity[0], c.slip_velocity[1]
            if coulomb:
                ev.dx[o + 4], ev.dx[o + 5] = c.distance_rate, c.friction
        guard[0], guard[1] = c.switch, c.normal - self.law.crush_limit
        if coulomb:
            guard[2] = c.guard_slip
        return 0

    cdef int account(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef double delta_ddot = self.face.compression_acceleration(
            &self.g, sig + self.tip_acc_at, sig + self.object_state_at, sig + self.object_acc_at)
        sig[self.normal_rate_at] = self.law.force_rate(self.g.delta, self.g.delta_dot,
                                                       delta_ddot, ev.mode[self.mode])
        return 0


def run_block(Block block, double t, x, mode, signals, guards, outputs, dx=None):
    """Run one bound compiled ``block`` alone, as the kernel runs it (:mod:`ffdock._system`):
    its ``evaluate`` stage on ``signals`` (the array it was bound to; its read ports filled by
    the caller), then, with ``dx`` (the state's rates, written in place), its ``account``
    stage; without, a guards' pass. For a block's tests and prototypes; the docking system
    runs its blocks through :class:`ffdock._kernel.DockingKernel`."""
    cdef Evaluation ev = Evaluation.__new__(Evaluation)
    ev.t, ev.task, ev.external = t, (GUARDS if dx is None else RATES), None
    ev.x = np.ascontiguousarray(x, dtype=float)
    ev.mode = np.ascontiguousarray(mode, dtype=np.intc)
    ev.signals, ev.guards, ev.outputs = signals, guards, outputs
    if dx is not None:
        ev.dx = dx
    block.evaluate(ev)
    if dx is not None:
        block.account(ev)
    for value in (np.asarray(guards), np.asarray(outputs)):
        if not np.all(np.isfinite(value)):
            raise FloatingPointError(f"{type(block).__name__}: a non-finite guard or output")
    return None
