# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The contact laws and the floating object, compiled: the one text of each (readings, section 2).

Each law is a ``cdef`` method that the simulator's right-hand side
(:mod:`ffdock._system`) calls in C, and each class also has a Python method
that runs the same ``cdef`` method, which is what :mod:`ffdock.grasp` exposes
and the tests test. Frames: world, SI units.

- :class:`Face`: the geometry of one tip against one flat face of the object:
  compression ``delta = offset - (p_tip - p_obj) . n``, tangential offset
  ``s = (p_tip - p_obj) . t - anchor`` (``t = z x n``) and their rates along the
  motion (``d n/dt = omega t``, ``d t/dt = -omega n``).
- :class:`ContactLaw`: a normal law (the subclass's) and the soft pad, the same
  for every law: ``F_t = -(K_p s + R_p s_dot)`` while in contact. The force on
  the tip is ``F n + F_t t``; the object receives its opposite at the tip point.
- :class:`PaperContact`: the gripper spring-damper ``F = K_g delta + R_g delta_dot``.
- :class:`HuntCrossleyContact`: ``F = K delta^n + lambda delta^n delta_dot``.
- :class:`PythonContactLaw`: a normal law written in Python, run through the same interface.
- :class:`RigidBody`: the object's acceleration under the reactions of the tip forces.

A normal law never pulls: ``F = max(0, ...)`` in contact and 0 out of it. Which
contacts are in contact is a mode held by the simulator between solver events;
each law gives the continuous function ``switch`` (N) that is positive exactly
where its contact is active (its compression and its force both positive), so
that a solver event can stop where it crosses zero.

Energy (the books of :mod:`ffdock.system`): in contact, a normal law stores
``V_n(delta)`` with ``dV_n/d delta`` its spring force, the pad ``K_p s^2 / 2``; the
bodies put ``P = F delta_dot - F_t s_dot`` into the contact (the work of the force
on the tip and of its reaction on the object, both at the tip point), of which
``D = (F - dV_n/d delta) delta_dot + R_p s_dot^2 >= 0`` is dissipated: the dampers',
and where the normal force is held at zero (the tip leaving faster than the spring
relaxes) the spring's work, lost as it relaxes free of the object.
"""

from libc.math cimport cos, sin, pow, fabs, sqrt, isfinite, NAN

import numpy as np


cdef inline double pad_force(double K_p, double R_p, double s, double s_dot) noexcept nogil:
    """The soft pad of every contact law: ``F_t = -(K_p s + R_p s_dot)``, N."""
    return -(K_p * s + R_p * s_dot)


cdef inline double pad_energy(double K_p, double s) noexcept nogil:
    """The pad's spring's stored energy ``K_p s^2 / 2``, J."""
    return 0.5 * K_p * s * s


cdef inline double pad_dissipation(double R_p, double s_dot) noexcept nogil:
    """The power the pad's damper dissipates, ``R_p s_dot^2``, W."""
    return R_p * s_dot * s_dot


def _finite(name, value):
    x = float(value)
    if not isfinite(x):
        raise ValueError(f"{name}: got {value!r}; expected a finite number")
    return x


cdef class Face:
    """A flat face of the object that one tip presses, fixed in the object's frame.

    Parameters
    ----------
    normal : (2,) array_like
        Outward normal of the face in the object's frame (normalised here).
    offset : float
        Distance from the object's centre to the face's plane along ``normal``, m.
    anchor : float
        Where the tangential pad is anchored on the face, as an offset along the
        face's tangent ``t = z x n`` from the foot of the normal through the centre, m.
    """

    def __init__(self, normal, double offset, double anchor=0.0):
        nx, ny = (_finite("Face.normal", v) for v in normal)
        norm = sqrt(nx * nx + ny * ny)
        if not norm > 0:
            raise ValueError(f"Face.normal: got {tuple(normal)!r}; expected a non-zero 2-vector")
        self.normal_x, self.normal_y = nx / norm, ny / norm
        self.offset = _finite("Face.offset", offset)
        self.anchor = _finite("Face.anchor", anchor)

    @property
    def normal(self):
        """Outward unit normal in the object's frame, ``(n_x, n_y)``."""
        return (self.normal_x, self.normal_y)

    def __repr__(self):
        return f"Face(normal={self.normal!r}, offset={self.offset!r}, anchor={self.anchor!r})"

    def __reduce__(self):
        return Face, (self.normal, self.offset, self.anchor)

    def __eq__(self, other):
        return isinstance(other, Face) and self.__reduce__() == other.__reduce__()

    def __hash__(self):
        return hash(self.__reduce__()[1])

    cdef void geometry(self, const double* tip, const double* tip_vel, const double* body,
                       Geometry* g) noexcept nogil:
        """``g`` for a tip ``(x, y)``, ``(x_dot, y_dot)`` against this face of the body
        ``(x, y, phi, x_dot, y_dot, phi_dot)``."""
        cdef double c = cos(body[2]), s = sin(body[2])
        cdef double wx = tip_vel[0] - body[3], wy = tip_vel[1] - body[4], omega = body[5]
        cdef double r_n, r_t
        g.nx = c * self.normal_x - s * self.normal_y
        g.ny = s * self.normal_x + c * self.normal_y
        g.tx, g.ty = -g.ny, g.nx
        g.rx, g.ry = tip[0] - body[0], tip[1] - body[1]
        g.wx, g.wy = wx, wy
        r_n = g.rx * g.nx + g.ry * g.ny
        r_t = g.rx * g.tx + g.ry * g.ty
        g.delta = self.offset - r_n
        g.delta_dot = -(wx * g.nx + wy * g.ny) - omega * r_t
        g.slip = r_t - self.anchor
        g.slip_dot = (wx * g.tx + wy * g.ty) - omega * r_n

    cdef double compression_acceleration(self, const Geometry* g, const double* tip_acc,
                                         const double* body, const double* body_acc) noexcept nogil:
        """``delta_ddot`` from the tip's acceleration and the body's ``(x_ddot, y_ddot, phi_ddot)``.

        With ``d n/dt = omega t`` and ``d t/dt = -omega n``:
        ``delta_ddot = -(w_dot . n) - 2 omega (w . t) - omega_dot r_t + omega^2 r_n``.
        """
        cdef double omega = body[5]
        cdef double ax = tip_acc[0] - body_acc[0], ay = tip_acc[1] - body_acc[1]
        cdef double r_n = g.rx * g.nx + g.ry * g.ny, r_t = g.rx * g.tx + g.ry * g.ty
        return (-(ax * g.nx + ay * g.ny) - 2.0 * omega * (g.wx * g.tx + g.wy * g.ty)
                - body_acc[2] * r_t + omega * omega * r_n)


cdef class ContactLaw:
    """Base of the contact laws: a normal law (the subclass's) plus the soft pad.

    Parameters
    ----------
    K_p, R_p : float
        Pad stiffness (N/m) and damping (N s/m).
    crush_limit : float
        Normal force flagged as crushing the object, N (a diagnostic).
    """

    def __init__(self, *, double K_p, double R_p, double crush_limit):
        self.K_p, self.R_p, self.crush_limit = K_p, R_p, crush_limit
        self.coulomb, self.mu_s, self.mu_k = False, 0.0, 0.0

    cdef void normal_force(self, double delta, double delta_dot, bint active,
                           double* force, double* switch, double* spring,
                           double* potential) noexcept nogil:
        """The normal law: ``force`` (>= 0, N) in the mode ``active``, ``switch`` (N), and
        the energy it stores, ``potential`` (J), with its derivative ``spring`` (N) in delta."""
        force[0] = spring[0] = potential[0] = 0.0
        switch[0] = -1.0

    cdef double force_rate(self, double delta, double delta_dot, double delta_ddot,
                           bint active) noexcept nogil:
        """``dF/dt`` (N/s) of the normal force along a motion with ``delta_ddot``."""
        return 0.0

    cdef void free_end(self, double x, double* rate, double* spring,
                       double* potential) noexcept nogil:
        """The gripper out of contact, its end free at compression ``x`` (m): the rate (m/s)
        at which its spring and damper relax it with zero force, its spring force (N) and
        the energy it stores (J). The base law has no gripper: all zero."""
        rate[0] = spring[0] = potential[0] = 0.0

    cdef void released(self, double switch, double spring, double free,
                       ContactTerms* out) noexcept nogil:
        """The terms out of contact, the gripper's end free at compression ``free`` (m): what
        its spring stores (``out.potential``), the power its damper dissipates as it relaxes,
        ``-spring(free) x_dot`` (``out.dissipation``), that rate (``out.free_rate``), and the
        switch, ``min(switch, spring(delta) - spring(free))`` from the law's ``switch`` and
        ``spring = spring(delta)``: it rises through zero where the face catches the end
        (``delta = free``, the damped force >= 0 there) and is the law's own switch where
        the end has relaxed (``free = 0``)."""
        cdef double rate, spring_free, potential
        self.free_end(free, &rate, &spring_free, &potential)
        out.potential, out.free_rate = potential, rate
        out.dissipation = -spring_free * rate
        out.switch = switch if switch < spring - spring_free else spring - spring_free

    cdef void evaluate(self, const Geometry* g, bint active, double anchor, double free,
                       ContactTerms* out) noexcept nogil:
        """Every term of the contact at ``g`` in the mode ``active``, the pad anchored at
        ``anchor`` (a state, m: ``s = r . t - face.anchor - anchor``), the gripper's end
        out of contact free at compression ``free`` (a state, m; see :meth:`released`)."""
        cdef double normal, switch, spring, potential, tangential = 0.0
        cdef double s = g.slip - anchor
        self.normal_force(g.delta, g.delta_dot, active, &normal, &switch, &spring, &potential)
        out.dissipation = out.power = out.free_rate = 0.0
        if active:
            tangential = pad_force(self.K_p, self.R_p, s, g.slip_dot)
            out.potential = potential + pad_energy(self.K_p, s)
            out.dissipation = ((normal - spring) * g.delta_dot
                               + pad_dissipation(self.R_p, g.slip_dot))
            out.power = normal * g.delta_dot - tangential * g.slip_dot
            out.switch = switch
        else:
            self.released(switch, spring, free, out)
        out.fx = normal * g.nx + tangential * g.tx
        out.fy = normal * g.ny + tangential * g.ty
        out.normal, out.tangential = normal, tangential
        out.compression, out.compression_rate = g.delta, g.delta_dot
        out.slip, out.touch = s, g.slip

    def use_coulomb(self, double mu_s, double mu_k):
        """Make the tangential law Coulomb's (:meth:`evaluate_coulomb`), with its static and
        kinetic coefficients ``0 < mu_k <= mu_s``; it needs the pad's damping ``R_p > 0``."""
        if not (0.0 < mu_k <= mu_s and isfinite(mu_s)) or not self.R_p > 0.0:
            raise ValueError(f"ContactLaw.use_coulomb: expected 0 < mu_k <= mu_s and R_p > 0, "
                             f"got mu_s={mu_s!r}, mu_k={mu_k!r}, R_p={self.R_p!r}")
        self.coulomb, self.mu_s, self.mu_k = True, mu_s, mu_k
        return self

    cdef void evaluate_coulomb(self, const Geometry* g, bint active, int direction,
                               double anchor, double free, ContactTerms* out,
                               FrictionTerms* f) noexcept nogil:
        """Every term of the contact under Coulomb's tangential law, in the modes ``active``
        and ``direction`` (0: sticking; +1 or -1: slipping along +t or -t), the pad anchored
        at ``anchor`` (a state: ``s = r . t - face.anchor - anchor``), the gripper's end
        out of contact free at ``free`` (as :meth:`evaluate`'s).

        The pad (spring K_p, damper R_p) is in series with a Coulomb slider, whose position
        is the anchor. Sticking, the anchor is fixed and ``F_t = -(K_p s + R_p s_dot)``.
        Slipping along ``d``, ``F_t = -mu_k F d`` and the pad carries it, so the anchor moves
        at ``v = s_dot_tip + (K_p s - mu_k F d) / R_p`` (``s_dot_tip`` the tip's tangential
        rate on the face, ``s_dot = s_dot_tip - v`` the pad's). The guard of direction ``d``:
        sticking, ``d (-F_t) - mu_s F`` (rises through 0: slip); slipping, ``d R_p v``
        (falls through 0: stick, with ``F_t = -mu_k F d`` continuous there). At the onset it
        is ``(mu_s - mu_k) F >= 0``, at the stick ``(mu_k - mu_s) F <= 0``: neither switch
        starts past its zero. The sliding dissipates ``mu_k F |v|`` (``f.friction``), the
        damper ``R_p s_dot^2`` (in ``out.dissipation`` with the normal law's).
        """
        cdef double normal, switch, spring, potential, tangential = 0.0
        cdef double s = g.slip - anchor, s_dot = g.slip_dot, v = 0.0
        cdef double d = direction
        self.normal_force(g.delta, g.delta_dot, active, &normal, &switch, &spring, &potential)
        out.dissipation = out.power = out.free_rate = 0.0
        f.slip_velocity = f.distance_rate = f.friction = 0.0
        if active:
            if direction == 0:
                tangential = pad_force(self.K_p, self.R_p, s, g.slip_dot)
            else:
                tangential = -self.mu_k * normal * d
                v = g.slip_dot + (self.K_p * s - self.mu_k * normal * d) / self.R_p
                s_dot = g.slip_dot - v
                f.slip_velocity, f.distance_rate = v, d * v
                f.friction = self.mu_k * normal * d * v
            out.potential = potential + pad_energy(self.K_p, s)
            out.dissipation = (normal - spring) * g.delta_dot + pad_dissipation(self.R_p, s_dot)
            out.power = normal * g.delta_dot - tangential * g.slip_dot
            out.switch = switch
        else:
            self.released(switch, spring, free, out)
        f.guard_forward = (self.R_p * v if direction == 1
                           else -tangential - self.mu_s * normal)
        f.guard_back = (-self.R_p * v if direction == -1
                        else tangential - self.mu_s * normal)
        out.fx = normal * g.nx + tangential * g.tx
        out.fy = normal * g.ny + tangential * g.ty
        out.normal, out.tangential = normal, tangential
        out.compression, out.compression_rate = g.delta, g.delta_dot
        out.slip, out.touch = s, g.slip

    def coulomb_contact(self, Face face, tip, body, bint active, int direction,
                        double anchor, double free=0.0):
        """:meth:`evaluate_coulomb` from Python (arguments as :meth:`contact`'s, the modes
        and the anchor given): the 12 outputs of ``ContactTerms`` (``CONTACT_OUTPUTS``),
        then ``(slip_velocity, distance_rate, friction, guard_forward, guard_back)``."""
        cdef double p[2]
        cdef double v[2]
        cdef double b[6]
        cdef Geometry g
        cdef ContactTerms out
        cdef FrictionTerms f
        cdef int i
        if direction not in (-1, 0, 1):
            raise ValueError(f"coulomb_contact: direction {direction}; expected -1, 0 or 1")
        for i in range(2):
            p[i], v[i] = tip[0][i], tip[1][i]
        for i in range(3):
            b[i], b[3 + i] = body[0][i], body[1][i]
        face.geometry(p, v, b, &g)
        self.evaluate_coulomb(&g, active, direction, anchor, free, &out, &f)
        return (out.fx, out.fy, out.normal, out.tangential, out.compression,
                out.compression_rate, out.slip, out.switch, out.potential, out.dissipation,
                out.power, out.touch, f.slip_velocity, f.distance_rate, f.friction,
                f.guard_forward, f.guard_back)

    def contact(self, Face face, tip, body, active=None, double anchor=0.0, double free=0.0):
        """The contact of a tip with ``face`` of the body, as the simulator computes it.

        Parameters
        ----------
        face : Face
        tip : ((2,), (2,)) array_like
            Tip position (m) and velocity (m/s), world frame.
        body : ((3,), (3,)) array_like
            Object pose ``(x, y, phi)`` and its rate, world frame.
        active : bool, optional
            The mode a simulator holds; ``None``: decided from the state (in
            contact where ``switch > 0``).
        anchor : float
            The pad's anchor, a state of the simulator (m along ``t`` from ``face.anchor``).
        free : float
            Out of contact, the gripper's free compression, a state of the simulator (m).

        Returns
        -------
        tuple of float
            ``(f_x, f_y, normal, tangential, compression, compression_rate, slip,
            switch, potential, dissipation, power, touch)``: the outputs of ``ContactTerms``.
        """
        cdef double p[2]
        cdef double v[2]
        cdef double b[6]
        cdef Geometry g
        cdef ContactTerms out
        cdef int i
        for i in range(2):
            p[i], v[i] = tip[0][i], tip[1][i]
        for i in range(3):
            b[i], b[3 + i] = body[0][i], body[1][i]
        face.geometry(p, v, b, &g)
        if active is None:
            self.evaluate(&g, True, anchor, free, &out)
            if not out.switch > 0:
                self.evaluate(&g, False, anchor, free, &out)
        else:
            self.evaluate(&g, bool(active), anchor, free, &out)
        return (out.fx, out.fy, out.normal, out.tangential, out.compression,
                out.compression_rate, out.slip, out.switch, out.potential, out.dissipation,
                out.power, out.touch)

    def free_relaxation(self, double x):
        """:meth:`free_end` from Python: ``(rate, spring, potential)`` of the gripper's end
        free at compression ``x`` (m/s, N, J)."""
        cdef double rate, spring, potential
        self.free_end(x, &rate, &spring, &potential)
        return rate, spring, potential

    def switch(self, double delta, double delta_dot):
        """The law's ``switch`` (N) at compression ``delta`` (m) and its rate (m/s)."""
        cdef double force, switch, spring, potential
        self.normal_force(delta, delta_dot, True, &force, &switch, &spring, &potential)
        return switch

    def normal_rate(self, double delta, double delta_dot, double delta_ddot, active=True):
        """:meth:`force_rate` from Python: ``dF/dt`` (N/s) in contact (``active``) or not."""
        return self.force_rate(delta, delta_dot, delta_ddot, bool(active))


cdef class PaperContact(ContactLaw):
    """The paper's gripper (readings, section 2): ``F = max(0, K_g delta + R_g delta_dot)``.

    In contact while ``switch = min(K_g delta, K_g delta + R_g delta_dot) > 0``: both
    the spring's compression and the spring-damper force are positive.
    """

    def __init__(self, *, double K_g, double R_g, double K_p, double R_p, double crush_limit):
        super().__init__(K_p=K_p, R_p=R_p, crush_limit=crush_limit)
        self.K_g, self.R_g = K_g, R_g

    cdef void normal_force(self, double delta, double delta_dot, bint active,
                           double* force, double* switch, double* spring,
                           double* potential) noexcept nogil:
        cdef double elastic = self.K_g * delta
        cdef double damped = elastic + self.R_g * delta_dot
        switch[0] = elastic if elastic < damped else damped
        force[0] = (damped if damped > 0.0 else 0.0) if active else 0.0
        spring[0] = elastic  # V_n = K_g delta^2 / 2
        potential[0] = 0.5 * elastic * delta

    cdef double force_rate(self, double delta, double delta_dot, double delta_ddot,
                           bint active) noexcept nogil:
        if not active or self.K_g * delta + self.R_g * delta_dot <= 0.0:
            return 0.0
        return self.K_g * delta_dot + self.R_g * delta_ddot

    cdef void free_end(self, double x, double* rate, double* spring,
                       double* potential) noexcept nogil:
        """Free: ``K_g x + R_g x_dot = 0``, so ``x_dot = -K_g x / R_g`` (with ``R_g = 0`` a
        contact only opens at ``delta = 0``, and ``x`` stays 0)."""
        spring[0] = self.K_g * x
        potential[0] = 0.5 * spring[0] * x
        rate[0] = -spring[0] / self.R_g if self.R_g > 0.0 else 0.0


cdef class HuntCrossleyContact(ContactLaw):
    """Hunt and Crossley's contact: ``F = max(0, K delta^n + lambda delta^n delta_dot)``.

    ``n`` is the exponent (3/2 for Hertz's spheres), ``lambda`` the hysteretic
    damping; the force vanishes with the compression, so it does not jump at
    impact. With ``a = |delta|^n`` and the signed spring ``K sign(delta) a``, the
    switch is ``min(K sign(delta) a, K sign(delta) a + lambda a delta_dot)``:
    negative off the face, positive exactly where the law pushes.
    """

    def __init__(self, *, double K, double n, double lam, double K_p, double R_p,
                 double crush_limit):
        super().__init__(K_p=K_p, R_p=R_p, crush_limit=crush_limit)
        self.K, self.n, self.lam = K, n, lam

    cdef void normal_force(self, double delta, double delta_dot, bint active,
                           double* force, double* switch, double* spring,
                           double* potential) noexcept nogil:
        cdef double a = pow(fabs(delta), self.n)
        cdef double elastic = self.K * a if delta > 0.0 else -self.K * a
        cdef double damped = elastic + self.lam * a * delta_dot
        switch[0] = elastic if elastic < damped else damped
        force[0] = (damped if damped > 0.0 else 0.0) if active else 0.0
        spring[0] = elastic  # V_n = K |delta|^(n + 1) / (n + 1)
        potential[0] = self.K * a * fabs(delta) / (self.n + 1.0)

    cdef double force_rate(self, double delta, double delta_dot, double delta_ddot,
                           bint active) noexcept nogil:
        cdef double a = pow(fabs(delta), self.n)
        cdef double elastic = self.K * a if delta > 0.0 else -self.K * a
        cdef double da  # d|delta|^n / d delta
        if not active or elastic + self.lam * a * delta_dot <= 0.0:
            return 0.0
        da = self.n * pow(fabs(delta), self.n - 1.0) * (1.0 if delta > 0.0 else -1.0)
        return (self.K * self.n * pow(fabs(delta), self.n - 1.0) * delta_dot
                + self.lam * (da * delta_dot * delta_dot + a * delta_ddot))

    cdef void free_end(self, double x, double* rate, double* spring,
                       double* potential) noexcept nogil:
        """Free: ``K x^n + lambda x^n x_dot = 0``, so ``x_dot = -K / lambda`` while ``x > 0``,
        and 0 once relaxed (with ``lambda = 0`` a contact only opens at ``delta = 0``)."""
        cdef double a = pow(fabs(x), self.n)
        spring[0] = self.K * a if x > 0.0 else -self.K * a
        potential[0] = self.K * a * fabs(x) / (self.n + 1.0)
        rate[0] = -self.K / self.lam if x > 0.0 and self.lam > 0.0 else 0.0


cdef class FreeBody:
    """A free rigid body as the object's block (:class:`ffdock._system.ObjectBlock`) runs it:
    its state's rates under the opposites of the tips' forces and a wrench. ``dim`` 2: a body
    of the plane (:class:`RigidBody`, state ``(x, y, phi)`` and its rate); 3: a body in space
    (:class:`ffdock._object3.RigidBody3`, state ``(p, theta, v, omega)``)."""

    cdef int rates(self, const double* x, int n, const double* points, const double* forces,
                   const double* wrench, double* dx) except -1:
        """``dx``: the rates of the body's state ``x`` under the opposites of the ``n`` forces
        ``forces[dim k : dim (k + 1)]`` on the tips at ``points`` (world), and the ``wrench``
        (force at the centre, N, then torque, N m, world) unless it is NULL."""
        raise NotImplementedError(f"{type(self).__name__}: a body gives its state's rates")


cdef class RigidBody(FreeBody):
    """The floating object: a free planar rigid body (readings, section 2).

    Parameters
    ----------
    mass : float
        kg.
    inertia : float
        About its centre of mass, kg m^2.
    """

    def __init__(self, *, double mass, double inertia):
        self.mass, self.inertia, self.dim = mass, inertia, 2

    cdef int rates(self, const double* x, int n, const double* points, const double* forces,
                   const double* wrench, double* dx) except -1:
        """The pose's rates, then :meth:`acceleration` (:meth:`FreeBody.rates`)."""
        cdef int i
        for i in range(3):
            dx[i] = x[3 + i]
        self.acceleration(x, n, points, forces, wrench, &dx[3])
        return 0

    cdef void acceleration(self, const double* pose, int n, const double* points,
                           const double* forces, const double* wrench,
                           double* acc) noexcept nogil:
        """``acc = (x_ddot, y_ddot, phi_ddot)`` under the opposites of the ``n`` forces on
        the tips, ``forces[2k:2k+2]`` at ``points[2k:2k+2]`` (Newton's third law), and the
        ``wrench`` (force at the centre, N, then torque, N m) unless it is NULL."""
        cdef double fx = 0.0, fy = 0.0, torque = 0.0
        cdef int k
        if wrench != NULL:
            fx, fy, torque = wrench[0], wrench[1], wrench[2]
        for k in range(n):
            fx -= forces[2 * k]
            fy -= forces[2 * k + 1]
            torque -= ((points[2 * k] - pose[0]) * forces[2 * k + 1]
                       - (points[2 * k + 1] - pose[1]) * forces[2 * k])
        acc[0], acc[1], acc[2] = fx / self.mass, fy / self.mass, torque / self.inertia

    def accelerate(self, pose, points, forces):
        """:meth:`acceleration` from Python: ``pose`` (3,), ``points`` and ``forces`` (n, 2)."""
        cdef double[::1] p = np.ascontiguousarray(pose, dtype=float).reshape(-1)
        cdef double[::1] pts = np.ascontiguousarray(points, dtype=float).reshape(-1)
        cdef double[::1] f = np.ascontiguousarray(forces, dtype=float).reshape(-1)
        if p.shape[0] != 3 or pts.shape[0] != f.shape[0] or pts.shape[0] % 2:
            raise ValueError("RigidBody.accelerate: expected pose (3,), points and forces (n, 2)")
        out = np.empty(3)
        cdef double[::1] acc = out
        self.acceleration(&p[0], pts.shape[0] // 2, &pts[0] if pts.shape[0] else NULL,
                          &f[0] if f.shape[0] else NULL, NULL, &acc[0])
        return out


cdef class PythonContactLaw(ContactLaw):
    """A contact law whose normal law is written in Python (:class:`ffdock.pycontact.
    PythonContact`), run by the same :class:`ffdock._system.ContactBlock` as the compiled
    laws: the pad, Coulomb's tangential law, the gripper's free end and the energy terms
    are :class:`ContactLaw`'s; :meth:`normal_force`, :meth:`force_rate` and
    :meth:`free_end` call ``impl``'s methods of the same names (Python floats in, a float
    or a tuple of floats out). An exception they raise cannot cross the compiled
    right-hand side: the first one is kept in :attr:`error` and the terms are NaN, which
    stops the run (:func:`ffdock.simulate.simulate` names it then); this class's Python
    methods (:meth:`contact`, :meth:`switch`, ...) raise it."""

    def __init__(self, impl, *, double K_p, double R_p, double crush_limit):
        super().__init__(K_p=K_p, R_p=R_p, crush_limit=crush_limit)
        self.impl, self.error = impl, None
        self._normal, self._rate, self._free = impl.normal_force, impl.force_rate, impl.free_end

    cdef void _failed(self, exc) noexcept:
        if self.error is None:
            self.error = exc

    cdef void normal_force(self, double delta, double delta_dot, bint active,
                           double* force, double* switch, double* spring,
                           double* potential) noexcept nogil:
        with gil:
            try:
                force[0], switch[0], spring[0], potential[0] = self._normal(
                    delta, delta_dot, bool(active))
            except Exception as exc:
                self._failed(exc)
                force[0] = switch[0] = spring[0] = potential[0] = NAN

    cdef double force_rate(self, double delta, double delta_dot, double delta_ddot,
                           bint active) noexcept nogil:
        with gil:
            try:
                return self._rate(delta, delta_dot, delta_ddot, bool(active))
            except Exception as exc:
                self._failed(exc)
                return NAN

    cdef void free_end(self, double x, double* rate, double* spring,
                       double* potential) noexcept nogil:
        with gil:
            try:
                rate[0], spring[0], potential[0] = self._free(x)
            except Exception as exc:
                self._failed(exc)
                rate[0] = spring[0] = potential[0] = NAN

    def _raise(self):
        """Raise the exception the Python law raised in the last call, if it did."""
        error, self.error = self.error, None
        if error is not None:
            raise error

    def contact(self, Face face, tip, body, active=None, double anchor=0.0, double free=0.0):
        out = ContactLaw.contact(self, face, tip, body, active, anchor, free)
        self._raise()
        return out

    def coulomb_contact(self, Face face, tip, body, bint active, int direction,
                        double anchor, double free=0.0):
        out = ContactLaw.coulomb_contact(self, face, tip, body, active, direction, anchor, free)
        self._raise()
        return out

    def free_relaxation(self, double x):
        out = ContactLaw.free_relaxation(self, x)
        self._raise()
        return out

    def switch(self, double delta, double delta_dot):
        out = ContactLaw.switch(self, delta, delta_dot)
        self._raise()
        return out

    def normal_rate(self, double delta, double delta_dot, double delta_ddot, active=True):
        out = ContactLaw.normal_rate(self, delta, delta_dot, delta_ddot, active)
        self._raise()
        return out
