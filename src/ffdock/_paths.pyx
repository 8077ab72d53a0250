# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The docking paths' compiled parts (:mod:`ffdock.paths` chooses one by name): blocks of
the docking system (:class:`ffdock._system.Block`) that publish the tips' reference
velocities, accelerations and grasp normals.

- :class:`PaperPath`: Eqs 16-19, the paper's half circle;
- :class:`WaypointPath`: the object's pose through waypoints on a spline, the tips carried
  rigidly with it and their grasp normals turning with it;
- :class:`InterceptPath`: the capture of a moving target, then its detumbling and docking.
"""

from libc.math cimport cos, exp, sin

import numpy as np

from ffdock._system cimport RATES, Block, Evaluation


cdef inline void _grasp_phase(int n_arms, double A, const double[:, ::1] squeeze, double* v,
                              double* a, double* n, double* n_dot) noexcept nogil:
    """The grasp phase of every path (``t < t0``): each tip along its squeeze direction at
    ``A``; the grasp normals are the squeeze directions."""
    cdef int k, r
    for k in range(n_arms):
        for r in range(2):
            v[2 * k + r], a[2 * k + r] = A * squeeze[k, r], 0.0
            n[2 * k + r], n_dot[2 * k + r] = squeeze[k, r], 0.0


cdef class PaperPath(Block):
    """The manoeuvre of Eqs 16-19 (readings, section 4): the tips' reference velocities.

    Phase 0 (grasp, ``t < t0``): each tip moves along its squeeze direction at
    ``A``. Phase 1 (dock): every tip moves at ``(R cos(omega tau), R sin(omega tau))``,
    ``tau = t - t0``, ``omega = pi / (t_end - t0)``: along a half circle. Phase 2 (hold,
    after ``t_end``): every tip's reference rests where the half circle ended. The grasp
    normals are the squeeze directions, fixed in the world.

    Parameters
    ----------
    squeeze, tip0 : (n_arms, 2) array_like
        Each tip's squeeze direction (unit, world) and its position at ``t = 0``, m.
    A, R : float
        Grasp and docking speeds, m/s.
    t0, t_end : float
        End of the grasp phase, end of the manoeuvre, s.
    """

    PORTS = (
        ("publish", "sets", "path.v_ref", 2, True),
        ("publish", "sets", "path.a_ref", 2, True),
        ("publish", "sets", "path.normal", 2, True),
        ("publish", "sets", "path.normal_dot", 2, True),
    )
    cdef readonly int n_arms
    cdef readonly double A, R, t0, t_end, omega
    cdef double[:, ::1] squeeze, tip0
    cdef int v_ref_at, a_ref_at, normal_at, normal_dot_at  # the ports' offsets (_bound)

    def __init__(self, squeeze, tip0, *, double A, double R, double t0, double t_end):
        self.squeeze = np.array(squeeze, dtype=float).reshape(-1, 2)
        self.n_arms = self.squeeze.shape[0]
        self.tip0 = np.array(tip0, dtype=float).reshape(self.n_arms, 2)
        self.A, self.R, self.t0, self.t_end = A, R, t0, t_end
        self.omega = np.pi / (t_end - t0)

    cdef void reference(self, double t, int phase, double* v, double* a) noexcept nogil:
        """Reference velocities ``v`` and accelerations ``a`` of every tip, ``(n_arms 2)``."""
        cdef int k
        cdef double c, s
        if phase == 0:
            for k in range(self.n_arms):
                v[2 * k], v[2 * k + 1] = self.A * self.squeeze[k, 0], self.A * self.squeeze[k, 1]
                a[2 * k] = a[2 * k + 1] = 0.0
            return
        if phase == 2:
            for k in range(2 * self.n_arms):
                v[k] = a[k] = 0.0
            return
        c, s = cos(self.omega * (t - self.t0)), sin(self.omega * (t - self.t0))
        for k in range(self.n_arms):
            v[2 * k], v[2 * k + 1] = self.R * c, self.R * s
            a[2 * k], a[2 * k + 1] = -self.R * self.omega * s, self.R * self.omega * c

    def _bound(self, signals):
        self.v_ref_at, self.a_ref_at = self.offset("path.v_ref"), self.offset("path.a_ref")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")

    cdef int publish(self, Evaluation ev) except -1:
        cdef int k, n = self.normal_at, nd = self.normal_dot_at
        self.reference(ev.t, ev.mode[0], &ev.signals[self.v_ref_at], &ev.signals[self.a_ref_at])
        for k in range(self.n_arms):
            ev.signals[n + 2 * k] = self.squeeze[k, 0]
            ev.signals[n + 2 * k + 1] = self.squeeze[k, 1]
            ev.signals[nd + 2 * k] = ev.signals[nd + 2 * k + 1] = 0.0
        return 0

    def velocity(self, double t, int phase):
        """Reference tip velocities (m/s) and accelerations (m/s^2), ``(n_arms, 2)`` each."""
        v, a = np.empty((self.n_arms, 2)), np.empty((self.n_arms, 2))
        cdef double[:, ::1] vv = v
        cdef double[:, ::1] aa = a
        self.reference(t, phase, &vv[0, 0], &aa[0, 0])
        return v, a

    def position(self, t, anchor=None):
        """Reference tip positions ``(N, n_arms, 2)``, m: the integral of :meth:`velocity`
        from the tips at ``t = 0``, at the times ``t`` ``(N,)``, held after ``t_end``
        (``anchor``: unused, the path has no state)."""
        t = np.asarray(t, dtype=float)
        grasp = np.minimum(t, self.t0)[:, None, None]
        out = np.asarray(self.tip0)[None] + self.A * np.asarray(self.squeeze)[None] * grasp
        tau = np.maximum(np.minimum(t, self.t_end) - self.t0, 0.0)
        w = self.omega
        dock = (self.R / w) * np.stack([np.sin(w * tau), 1.0 - np.cos(w * tau)], axis=-1)
        return out + dock[:, None, :]


cdef class WaypointPath(Block):
    """The object carried through waypoints (:mod:`ffdock.paths`): after the grasp phase its
    reference pose is ``shape(t) + anchor basis(t)``, the piecewise polynomials scipy
    computed (:func:`ffdock.paths.spline_tables`), evaluated here by Horner's rule; the
    last pose is held after the last knot (and so through the hold phase, 2). The anchor
    (the object's pose at ``t0``) is the block's state, set when docking begins
    (:attr:`ffdock.paths.WaypointsParams.COPIES`).

    Each tip's reference at ``t0``, ``grip_k = tip0_k + A squeeze_k t0``, is carried
    rigidly: with ``r_k = R(phi - phi_a) (grip_k - c_a)`` (world), ``v_k = c_dot + phi_dot
    J r_k`` and ``a_k = c_ddot + phi_ddot J r_k - phi_dot^2 r_k``; each grasp normal turns
    with the pose, ``n_k = R(phi - phi_a) squeeze_k``, ``n_dot_k = phi_dot J n_k``.

    Parameters
    ----------
    squeeze, tip0 : (n_arms, 2) array_like
        Each tip's squeeze direction (unit, world) and its position at ``t = 0``, m.
    A, t0 : float
        Grasp speed, m/s, and the end of the grasp phase, s.
    breaks, shape, basis : array_like
        :class:`ffdock.paths.SplineTables`'s: (m + 1,), (k + 1, m, 3), (k + 1, m).
    """

    PORTS = PaperPath.PORTS
    cdef readonly int n_arms, m, k
    cdef readonly double A, t0
    cdef double[:, ::1] squeeze, tip0, grip
    cdef int v_ref_at, a_ref_at, normal_at, normal_dot_at  # the ports' offsets (_bound)
    cdef double[::1] breaks
    cdef double[:, :, ::1] shape
    cdef double[:, ::1] basis

    def __init__(self, squeeze, tip0, *, double A, double t0, breaks, shape, basis):
        self.squeeze = np.array(squeeze, dtype=float).reshape(-1, 2)
        self.n_arms = self.squeeze.shape[0]
        self.tip0 = np.array(tip0, dtype=float).reshape(self.n_arms, 2)
        self.grip = np.asarray(self.tip0) + A * t0 * np.asarray(self.squeeze)
        self.A, self.t0 = A, t0
        self.breaks = np.array(breaks, dtype=float)
        self.shape = np.array(shape, dtype=float)
        self.basis = np.array(basis, dtype=float)
        self.m, self.k = self.breaks.shape[0] - 1, self.shape.shape[0] - 1
        if (self.m < 1 or self.shape.shape[1] != self.m or self.shape.shape[2] != 3
                or self.basis.shape[0] != self.k + 1 or self.basis.shape[1] != self.m):
            raise ValueError("WaypointPath: expected breaks (m + 1,), shape (k + 1, m, 3) "
                             "and basis (k + 1, m)")

    cdef void pose(self, double t, const double* anchor, double* p, double* v,
                   double* a) noexcept nogil:
        """The reference pose ``p``, its rate ``v`` and acceleration ``a`` (3 each) at ``t``."""
        cdef int i = 0, j, c
        cdef bint hold = t >= self.breaks[self.m]
        cdef double s, b, db, ddb
        while i < self.m - 1 and t >= self.breaks[i + 1]:
            i += 1
        s = (self.breaks[self.m] if hold else t) - self.breaks[i]
        for c in range(3):
            p[c] = v[c] = a[c] = 0.0
        b = db = ddb = 0.0
        for j in range(self.k + 1):  # Horner's rule, with the first two derivatives
            for c in range(3):
                a[c] = a[c] * s + 2.0 * v[c]
                v[c] = v[c] * s + p[c]
                p[c] = p[c] * s + self.shape[j, i, c]
            ddb = ddb * s + 2.0 * db
            db = db * s + b
            b = b * s + self.basis[j, i]
        for c in range(3):
            p[c] += anchor[c] * b
            v[c] = 0.0 if hold else v[c] + anchor[c] * db
            a[c] = 0.0 if hold else a[c] + anchor[c] * ddb

    cdef void carry(self, double t, const double* anchor, double* v, double* a, double* n,
                    double* n_dot) noexcept nogil:
        """Every tip's reference velocity and acceleration, its normal and the normal's rate."""
        cdef double p[3]
        cdef double pd[3]
        cdef double pdd[3]
        cdef double c, s, dx, dy, rx, ry
        cdef int k
        self.pose(t, anchor, p, pd, pdd)
        c, s = cos(p[2] - anchor[2]), sin(p[2] - anchor[2])
        for k in range(self.n_arms):
            dx, dy = self.grip[k, 0] - anchor[0], self.grip[k, 1] - anchor[1]
            rx, ry = c * dx - s * dy, s * dx + c * dy
            v[2 * k], v[2 * k + 1] = pd[0] - pd[2] * ry, pd[1] + pd[2] * rx
            a[2 * k] = pdd[0] - pdd[2] * ry - pd[2] * pd[2] * rx
            a[2 * k + 1] = pdd[1] + pdd[2] * rx - pd[2] * pd[2] * ry
            n[2 * k] = c * self.squeeze[k, 0] - s * self.squeeze[k, 1]
            n[2 * k + 1] = s * self.squeeze[k, 0] + c * self.squeeze[k, 1]
            n_dot[2 * k], n_dot[2 * k + 1] = -pd[2] * n[2 * k + 1], pd[2] * n[2 * k]

    def _bound(self, signals):
        self.v_ref_at, self.a_ref_at = self.offset("path.v_ref"), self.offset("path.a_ref")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")

    cdef int publish(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        if ev.mode[0] == 0:
            _grasp_phase(self.n_arms, self.A, self.squeeze, sig + self.v_ref_at,
                         sig + self.a_ref_at, sig + self.normal_at, sig + self.normal_dot_at)
        else:
            self.carry(ev.t, &ev.x[self.state], sig + self.v_ref_at, sig + self.a_ref_at,
                       sig + self.normal_at, sig + self.normal_dot_at)
        return 0

    def position(self, t, anchor):
        """Reference tip positions ``(N, n_arms, 2)``, m, at the times ``t`` ``(N,)``: the
        grasp phase's squeeze before ``t0``, then each ``grip_k`` carried with the pose from
        the ``anchor`` (3,) (m, m, rad; None if the run never reached ``t0``)."""
        cdef const double[::1] ts = np.ascontiguousarray(t, dtype=float).reshape(-1)
        cdef const double[::1] an = np.ascontiguousarray(
            np.zeros(3) if anchor is None else anchor, dtype=float).reshape(3)
        out = np.empty((ts.shape[0], self.n_arms, 2))
        cdef double[:, :, ::1] o = out
        cdef double p[3]
        cdef double pd[3]
        cdef double pdd[3]
        cdef double c, s, dx, dy, tau
        cdef int i, k
        for i in range(ts.shape[0]):
            if ts[i] < self.t0 or anchor is None:
                tau = min(ts[i], self.t0)
                for k in range(self.n_arms):
                    o[i, k, 0] = self.tip0[k, 0] + self.A * self.squeeze[k, 0] * tau
                    o[i, k, 1] = self.tip0[k, 1] + self.A * self.squeeze[k, 1] * tau
                continue
            self.pose(ts[i], &an[0], p, pd, pdd)
            c, s = cos(p[2] - an[2]), sin(p[2] - an[2])
            for k in range(self.n_arms):
                dx, dy = self.grip[k, 0] - an[0], self.grip[k, 1] - an[1]
                o[i, k, 0], o[i, k, 1] = p[0] + c * dx - s * dy, p[1] + s * dx + c * dy
        return out

    def reference(self, double t, int phase, anchor):
        """``(v, a, n, n_dot)``, ``(n_arms, 2)`` each, at ``t`` in ``phase`` from the
        ``anchor`` (3,) (m, m, rad): what the block publishes."""
        cdef const double[::1] an = np.ascontiguousarray(anchor, dtype=float).reshape(3)
        out = np.empty((4, self.n_arms, 2))
        cdef double[:, :, ::1] o = out
        if phase == 0:
            _grasp_phase(self.n_arms, self.A, self.squeeze, &o[0, 0, 0], &o[1, 0, 0],
                         &o[2, 0, 0], &o[3, 0, 0])
        else:
            self.carry(t, &an[0], &o[0, 0, 0], &o[1, 0, 0], &o[2, 0, 0], &o[3, 0, 0])
        return tuple(out)


cdef class InterceptPath(Block):
    """The capture of a moving target (:class:`ffdock.capture.InterceptParams`): each tip's
    reference closes on its face of the object as the object moves and turns, holds it,
    brings its twist to the base's, then docks it along the paper's half circle.

    The block's state is the object's reference pose ``P = (c, phi)`` (m, m, rad) and its
    reference twist ``W = (v, omega)`` (m/s, rad/s), both starting at the object's at
    ``t = 0``. Each tip's reference is carried rigidly with ``P``:
    ``x_k = c + R(phi) (rho_k + s nu_k)``, ``rho_k`` the tip at ``t = 0`` and ``nu_k`` its
    face's outward normal in the object's frame, ``s`` the closing: ``s_dot = -v_close``
    until detumbling begins, then fading as ``exp(-(t - t_detumble) / tau)`` (a reference
    velocity without a jump, so that no stored energy jumps);
    so ``v_k = c_dot + phi_dot J R r_k + s_dot R nu_k`` and ``a_k = c_ddot + phi_ddot J R r_k
    - phi_dot^2 R r_k + 2 phi_dot s_dot J R nu_k + s_ddot R nu_k`` (``r_k = rho_k + s nu_k``),
    and the grasp
    normal ``n_k = -R(phi) nu_k`` turns with ``P``: ``n_dot_k = phi_dot J n_k``.

    What ``P`` moves with (``P_dot``), by phase:

    - approach and capture (phase 0, ``t < t_detumble``): ``W``, a first-order filter of
      the object's measured twist (the signal ``object.state``, exact),
      ``W_dot = (twist - W) / tau_filter``, so that the reference's acceleration is known
      (``W_dot``; the object's own is not measured);
    - detumble (phase 0 from ``t_detumble``): ``W``, which relaxes to the base's rigid
      motion at the reference centre, ``W_b = (v_b + omega_b J (c - p_b), omega_b)`` (the
      base's measured pose and twist), ``W_dot = (W_b - W) / tau``;
    - dock (phase 1): ``W``, still relaxing to ``W_b``, plus the paper's half circle
      (:class:`PaperPath`'s velocity and acceleration, Eqs 16-19); hold (phase 2): ``W``.

    The reference's acceleration is always the rate of its velocity (``W_dot``, the half
    circle's), so that the controller's energy books balance.

    Parameters
    ----------
    squeeze, tip0 : (n_arms, 2) array_like
        Each tip's squeeze direction (unit, world) and its position at ``t = 0``, m.
    pose0 : (3,) array_like
        The object's pose at ``t = 0`` (m, m, rad).
    v_close, t_detumble, tau_filter, tau : float
        Closing speed (m/s), when detumbling begins (s), the twist filter's and the
        detumbling's time constants (s).
    docking : PaperPath
        The half circle of the docking phase.
    """

    PORTS = (
        ("publish", "sets", "path.v_ref", 2, True),
        ("publish", "sets", "path.a_ref", 2, True),
        ("publish", "sets", "path.normal", 2, True),
        ("publish", "sets", "path.normal_dot", 2, True),
        ("publish", "reads", "object.state", 6, False),
        ("publish", "reads", "robot.base", 3, False),
        ("publish", "reads", "robot.base_twist", 3, False),
    )
    cdef readonly int n_arms
    cdef readonly double v_close, t_detumble, tau_filter, tau, t0
    cdef double[:, ::1] rho, nu
    cdef readonly PaperPath docking
    cdef double[::1] _v, _a
    cdef int v_ref_at, a_ref_at, normal_at, normal_dot_at, object_at  # the ports' (_bound)
    cdef int base_at, base_twist_at

    def __init__(self, squeeze, tip0, pose0, *, double v_close, double t_detumble,
                 double tau_filter, double tau, PaperPath docking):
        sq = np.array(squeeze, dtype=float).reshape(-1, 2)
        self.n_arms = sq.shape[0]
        tips = np.array(tip0, dtype=float).reshape(self.n_arms, 2)
        c, s = np.cos(pose0[2]), np.sin(pose0[2])
        back = np.array([[c, s], [-s, c]])  # R(-phi0)
        self.rho = np.ascontiguousarray((tips - np.asarray(pose0[:2])) @ back.T)
        self.nu = np.ascontiguousarray(-sq @ back.T)
        self.v_close, self.t_detumble, self.t0 = v_close, t_detumble, docking.t0
        self.tau_filter, self.tau, self.docking = tau_filter, tau, docking
        self._v, self._a = np.zeros(2 * self.n_arms), np.zeros(2 * self.n_arms)

    cdef void twist(self, double t, int phase, const double* base, const double* base_twist,
                    const double* P, const double* W, const double* measured, double* rate,
                    double* acc, double* W_dot) noexcept:
        """The reference pose's rate ``rate`` and its acceleration ``acc`` (3 each), and
        ``W_dot`` (3), by phase (class docstring); ``base`` and ``base_twist`` are the robot's
        signals (its pose in the plane, its origin's velocity and its rate of turn, world)."""
        cdef int i
        cdef double wb = base_twist[2]
        cdef double Wb[3]
        Wb[0] = base_twist[0] - wb * (P[1] - base[1])
        Wb[1] = base_twist[1] + wb * (P[0] - base[0])
        Wb[2] = wb
        for i in range(3):
            if phase == 0 and t < self.t_detumble:
                W_dot[i] = (measured[i] - W[i]) / self.tau_filter
            else:
                W_dot[i] = (Wb[i] - W[i]) / self.tau
            rate[i], acc[i] = W[i], W_dot[i]
        if phase == 1:
            self.docking.reference(t, 1, &self._v[0], &self._a[0])
            for i in range(2):
                rate[i] += self._v[i]
                acc[i] += self._a[i]

    cdef void carry(self, double t, int phase, const double* P, const double* rate,
                    const double* acc, double* v, double* a, double* n,
                    double* n_dot) noexcept nogil:
        """Every tip's reference velocity and acceleration, its normal and the normal's rate,
        carried with the reference pose ``P`` moving at ``rate`` with ``acc``."""
        cdef double c = cos(P[2]), s = sin(P[2]), w = rate[2]
        cdef double after = t - self.t_detumble if t > self.t_detumble else 0.0
        cdef double fade = exp(-after / self.tau)
        cdef double close = -self.v_close * (t - after + self.tau * (1.0 - fade))
        cdef double s_dot = -self.v_close * fade
        cdef double s_ddot = self.v_close * fade / self.tau if after > 0.0 else 0.0
        cdef double rx, ry, qx, qy, mx, my
        cdef int k
        for k in range(self.n_arms):
            rx = self.rho[k, 0] + close * self.nu[k, 0]
            ry = self.rho[k, 1] + close * self.nu[k, 1]
            qx, qy = c * rx - s * ry, s * rx + c * ry  # R r_k
            mx = c * self.nu[k, 0] - s * self.nu[k, 1]  # R nu_k
            my = s * self.nu[k, 0] + c * self.nu[k, 1]
            v[2 * k] = rate[0] - w * qy + s_dot * mx
            v[2 * k + 1] = rate[1] + w * qx + s_dot * my
            a[2 * k] = acc[0] - acc[2] * qy - w * w * qx - 2.0 * w * s_dot * my + s_ddot * mx
            a[2 * k + 1] = (acc[1] + acc[2] * qx - w * w * qy + 2.0 * w * s_dot * mx
                            + s_ddot * my)
            n[2 * k], n[2 * k + 1] = -mx, -my
            n_dot[2 * k], n_dot[2 * k + 1] = w * my, -w * mx

    def _bound(self, signals):
        self.v_ref_at, self.a_ref_at = self.offset("path.v_ref"), self.offset("path.a_ref")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")
        self.object_at = self.offset("object.state")
        self.base_at = self.offset("robot.base")
        self.base_twist_at = self.offset("robot.base_twist")

    cdef int publish(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        cdef const double* P = &ev.x[self.state]
        cdef double rate[3]
        cdef double acc[3]
        cdef double W_dot[3]
        cdef double measured[3]
        cdef int i, phase = ev.mode[0]
        for i in range(3):
            measured[i] = sig[self.object_at + 3 + i]
        self.twist(ev.t, phase, sig + self.base_at, sig + self.base_twist_at, P, P + 3, measured,
                   rate, acc, W_dot)
        self.carry(ev.t, phase, P, rate, acc, sig + self.v_ref_at, sig + self.a_ref_at,
                   sig + self.normal_at, sig + self.normal_dot_at)
        if ev.task == RATES:
            for i in range(3):
                ev.dx[self.state + i] = rate[i]
                ev.dx[self.state + 3 + i] = W_dot[i]
        return 0

    def position(self, t, states):
        """Reference tip positions ``(N, n_arms, 2)``, m, at the times ``t`` ``(N,)`` from the
        path's states ``(N, 6)`` there (the reference pose, then the twist)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        P = np.asarray(states, dtype=float).reshape(t.size, -1)[:, :3]
        after = np.maximum(t - self.t_detumble, 0.0)
        close = -self.v_close * (t - after + self.tau * (1.0 - np.exp(-after / self.tau)))
        r = np.asarray(self.rho)[None] + close[:, None, None] * np.asarray(self.nu)[None]
        c, s = np.cos(P[:, 2])[:, None], np.sin(P[:, 2])[:, None]
        x = P[:, None, 0] + c * r[..., 0] - s * r[..., 1]
        y = P[:, None, 1] + s * r[..., 0] + c * r[..., 1]
        return np.stack([x, y], axis=-1)
