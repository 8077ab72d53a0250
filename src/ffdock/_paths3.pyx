# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""Docking paths for arms in space, compiled: blocks of the docking system
(:class:`ffdock._system.Block`) that publish each tip's reference velocity and acceleration
and its grasp normal and the normal's rate, three entries per arm in the world frame, under
the planar paths' names (``path.v_ref``, ``path.a_ref``, ``path.normal``,
``path.normal_dot``), and give the tips' reference positions ``(N, n_arms, 3)``.

- :class:`PaperPath3`: the paper's path law (Eqs 16-19, :class:`ffdock._paths.PaperPath`)
  posed in the plane spanned by two orthonormal vectors ``u`` and ``v``; in the x-y plane
  (the default) its x and y entries are the planar block's, bit for bit.
- :class:`WaypointPath3`: the object's pose through waypoints in SE(3), the tips carried
  rigidly with it and their grasp normals turning with it.

The waypoints' orientation
--------------------------
A waypoint is ``[x, y, z, rx, ry, rz]``: the object's centre (m, world) and its orientation as
a rotation vector in **degrees** (world; its direction the axis, its length the angle), so
``R_i = exp([r_i]x)``. The reference orientation is ``R(t) = exp([theta(t)]x) R_a``, ``R_a``
the anchor's (the object's orientation at ``t0``, the block's state): ``theta`` is the
rotation from the anchor, in the world frame, a clamped quintic spline over the knots
``[t0, *times]`` through ``0`` and the waypoints' rotations from the anchor,
``theta_i = log(R_i R_a^T)`` (Pinocchio's ``log3``: the shorter way, ``|theta_i| <= pi``),
at rest at both ends like the positions (zero rate and acceleration). The spline is linear in
the values it goes through: its cardinal splines are built once (scipy, as
:func:`ffdock.paths.spline_tables` builds the positions'), and ``theta_i`` are computed
again only when the anchor changes. A turn about z alone is the planar waypoints' angle
spline of ``phi - phi_a`` (when each waypoint's angle is within pi of the anchor's: the
planar law reads its angles as numbers, so that it can turn more than half a turn between
two waypoints).

The world angular velocity and acceleration follow from ``theta``'s rates through the left
Jacobian of SO(3), ``R_dot R^T = [omega]x`` with ``omega = J_l(theta) theta_dot``, typed
here (Pinocchio's ``Jexp3`` gives the right Jacobian, ``J_l(theta) = J_r(-theta)``; the tests
check the one against the other)::

    J_l(theta) w = w + B(a) theta x w + C(a) theta x (theta x w),   a = |theta|,
    B = (1 - cos a) / a^2,   C = (a - sin a) / a^3,
    alpha = J_l theta_ddot + B_dot theta x theta_dot + C_dot theta x (theta x theta_dot)
            + C theta_dot x (theta x theta_dot),
    B_dot = B'(a) / a (theta . theta_dot),   C_dot = C'(a) / a (theta . theta_dot),

with their Taylor series below ``a = 0.1`` (the path starts at ``theta = 0``).

The rigid carry: each tip's reference at ``t0``, ``grip_k = tip0_k + A squeeze_k t0``, is
carried with the pose, ``q_k = exp([theta]x) (grip_k - c_a) = R r_k``::

    p_k = c + q_k,   v_k = c_dot + omega x q_k,
    a_k = c_ddot + alpha x q_k + omega x (omega x q_k),

and each grasp normal turns with it, ``n_k = exp([theta]x) squeeze_k``,
``n_dot_k = omega x n_k``. Two point contacts cannot exert a torque about the line that joins
them (the grip axis): :meth:`WaypointPath3.grip_axis_warning` says when the path turns the
object about it.
"""

from libc.math cimport cos, sin, sqrt

import numpy as np
import pinocchio as pin
from scipy.integrate import cumulative_simpson
from scipy.interpolate import PPoly, make_interp_spline

from ffdock._rotation cimport rv_matrix
from ffdock._system cimport SAMPLE, Block, Evaluation

#: The waypoints spline's degree (the planar waypoints': :data:`ffdock.paths.DEGREE`).
DEGREE = 5


cdef inline void _cross(const double* a, const double* b, double* out) noexcept nogil:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


cdef void _left(const double* th, const double* th_dot, const double* th_ddot, double* w,
                double* alpha) noexcept nogil:
    """``omega = J_l(theta) theta_dot`` and its rate ``alpha`` (module docstring)."""
    cdef double a2 = th[0] * th[0] + th[1] * th[1] + th[2] * th[2], a = sqrt(a2)
    cdef double B, C, dB, dC, h, s, td
    cdef double x1[3]
    cdef double x2[3]
    cdef double y1[3]
    cdef double y2[3]
    cdef double z[3]
    cdef int i
    if a < 0.1:  # the series: the first term left out is below 3e-18 (B', 2e-8 a^8)
        B = 0.5 - a2 / 24.0 + a2 * a2 / 720.0 - a2 * a2 * a2 / 40320.0
        C = 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0 - a2 * a2 * a2 / 362880.0
        dB = -1.0 / 12.0 + a2 / 180.0 - a2 * a2 / 6720.0 + a2 * a2 * a2 / 453600.0
        dC = -1.0 / 60.0 + a2 / 1260.0 - a2 * a2 / 60480.0 + a2 * a2 * a2 / 4989600.0
    else:
        h, s = sin(0.5 * a) / (0.5 * a), sin(a)
        B = 0.5 * h * h  # (1 - cos a) / a^2 without the cancellation
        C = (a - s) / (a2 * a)
        dB = (a * s - 2.0 * a2 * B) / (a2 * a2)  # B'(a) / a
        dC = (a2 * a * B - 3.0 * (a - s)) / (a2 * a2 * a)  # C'(a) / a
    td = th[0] * th_dot[0] + th[1] * th_dot[1] + th[2] * th_dot[2]
    _cross(th, th_dot, x1)
    _cross(th, x1, x2)
    _cross(th, th_ddot, y1)
    _cross(th, y1, y2)
    _cross(th_dot, x1, z)
    for i in range(3):
        w[i] = th_dot[i] + B * x1[i] + C * x2[i]
        alpha[i] = (th_ddot[i] + B * y1[i] + C * y2[i] + dB * td * x1[i] + dC * td * x2[i]
                    + C * z[i])


cdef inline void _turn(const double* R, const double* a, double* out) noexcept nogil:
    """``out = R a`` (``R`` row-major 3 x 3)."""
    cdef int i
    for i in range(3):
        out[i] = R[3 * i] * a[0] + R[3 * i + 1] * a[1] + R[3 * i + 2] * a[2]


cdef inline void _grasp_phase3(int n_arms, double A, const double[:, ::1] squeeze, double* v,
                               double* a, double* n, double* n_dot) noexcept nogil:
    """The grasp phase (``t < t0``): each tip along its squeeze direction at ``A``; the grasp
    normals are the squeeze directions."""
    cdef int k, r
    for k in range(n_arms):
        for r in range(3):
            v[3 * k + r], a[3 * k + r] = A * squeeze[k, r], 0.0
            n[3 * k + r], n_dot[3 * k + r] = squeeze[k, r], 0.0


def _points(name, value, n_arms=None):
    """``value`` as ``(n_arms, 3)`` floats, world; a planar ``(n_arms, 2)`` gets ``z = 0``."""
    arr = np.array(value, dtype=float)
    arr = arr.reshape(-1, arr.shape[arr.ndim - 1] if arr.ndim > 1 else 3)  # no wraparound
    if arr.shape[1] == 2:
        arr = np.hstack([arr, np.zeros((arr.shape[0], 1))])
    if arr.shape[1] != 3 or (n_arms is not None and arr.shape[0] != n_arms):
        raise ValueError(f"{name}: expected (n_arms, 3) (or (n_arms, 2) in the x-y plane), "
                         f"got shape {np.shape(value)}")
    return np.ascontiguousarray(arr)


PORTS3 = (
    ("publish", "sets", "path.v_ref", 3, True),
    ("publish", "sets", "path.a_ref", 3, True),
    ("publish", "sets", "path.normal", 3, True),
    ("publish", "sets", "path.normal_dot", 3, True),
)


cdef class PaperPath3(Block):
    """The paper's manoeuvre (Eqs 16-19, :class:`ffdock._paths.PaperPath`) in the plane
    spanned by ``u`` and ``v``: the tips' reference velocities, world.

    Phase 0 (grasp, ``t < t0``): each tip moves along its squeeze direction at ``A``.
    Phase 1 (dock): every tip moves at ``R (cos(omega tau) u + sin(omega tau) v)``,
    ``tau = t - t0``, ``omega = pi / (t_end - t0)``: along a half circle that ends
    ``2 R / omega`` along ``v``. Phase 2 (hold): every reference rests where the half circle
    ended. The grasp normals are the squeeze directions, fixed in the world.

    Parameters
    ----------
    squeeze, tip0 : (n_arms, 3) array_like
        Each tip's squeeze direction (unit, world) and its position at ``t = 0``, m; planar
        ``(n_arms, 2)`` entries are taken in the plane z = 0.
    A, R : float
        Grasp and docking speeds, m/s.
    t0, t_end : float
        End of the grasp phase, end of the manoeuvre, s.
    u, v : (3,) array_like
        The half circle's plane: orthonormal, world (x and y by default: the planar path).
    """

    PORTS = PORTS3

    def __init__(self, squeeze, tip0, *, double A, double R, double t0, double t_end,
                 u=(1.0, 0.0, 0.0), v=(0.0, 1.0, 0.0)):
        uu = np.array(u, dtype=float).reshape(-1)
        vv = np.array(v, dtype=float).reshape(-1)
        finite = np.all(np.isfinite(uu)) and np.all(np.isfinite(vv))
        if uu.shape != (3,) or vv.shape != (3,) or not finite:
            raise ValueError(f"u, v: expected two finite 3-vectors, got {u!r} and {v!r}")
        # a unit vector typed to 16 digits is within a few 1e-16 of norm 1
        if abs(uu @ uu - 1.0) > 1e-12 or abs(vv @ vv - 1.0) > 1e-12 or abs(uu @ vv) > 1e-12:
            raise ValueError(f"u, v: expected orthonormal vectors (unit, u . v = 0), got "
                             f"|u| = {np.linalg.norm(uu):.17g}, |v| = {np.linalg.norm(vv):.17g},"
                             f" u . v = {uu @ vv:.3g}")
        self.squeeze = _points("squeeze", squeeze)
        self.n_arms = self.squeeze.shape[0]
        self.tip0 = _points("tip0", tip0, self.n_arms)
        self.u, self.v = uu, vv
        self.A, self.R, self.t0, self.t_end = A, R, t0, t_end
        self.omega = np.pi / (t_end - t0)

    cdef void reference(self, double t, int phase, double* v, double* a) noexcept nogil:
        """Reference velocities ``v`` and accelerations ``a`` of every tip, ``(n_arms 3)``."""
        cdef int k, r
        cdef double c, s, vc, vs, ac, as_
        if phase == 0:
            for k in range(self.n_arms):
                for r in range(3):
                    v[3 * k + r], a[3 * k + r] = self.A * self.squeeze[k, r], 0.0
            return
        if phase == 2:
            for k in range(3 * self.n_arms):
                v[k] = a[k] = 0.0
            return
        c, s = cos(self.omega * (t - self.t0)), sin(self.omega * (t - self.t0))
        # the planar block's products, then along u and v: exact when (u, v) = (x, y)
        vc, vs = self.R * c, self.R * s
        ac, as_ = -self.R * self.omega * s, self.R * self.omega * c
        for k in range(self.n_arms):
            for r in range(3):
                v[3 * k + r] = vc * self.u[r] + vs * self.v[r]
                a[3 * k + r] = ac * self.u[r] + as_ * self.v[r]

    def _bound(self, signals):
        self.v_ref_at, self.a_ref_at = self.offset("path.v_ref"), self.offset("path.a_ref")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")

    cdef int publish(self, Evaluation ev) except -1:
        cdef int k, r, n = self.normal_at, nd = self.normal_dot_at
        self.reference(ev.t, ev.mode[0], &ev.signals[self.v_ref_at], &ev.signals[self.a_ref_at])
        for k in range(self.n_arms):
            for r in range(3):
                ev.signals[n + 3 * k + r] = self.squeeze[k, r]
                ev.signals[nd + 3 * k + r] = 0.0
        return 0

    def velocity(self, double t, int phase):
        """Reference tip velocities (m/s) and accelerations (m/s^2), ``(n_arms, 3)`` each."""
        v, a = np.empty((self.n_arms, 3)), np.empty((self.n_arms, 3))
        cdef double[:, ::1] vv = v
        cdef double[:, ::1] aa = a
        self.reference(t, phase, &vv[0, 0], &aa[0, 0])
        return v, a

    def position(self, t, states=None):
        """Reference tip positions ``(N, n_arms, 3)``, m: the integral of :meth:`velocity`
        from the tips at ``t = 0``, at the times ``t`` ``(N,)``, held after ``t_end``
        (``states``: unused, the path has no state)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        grasp = np.minimum(t, self.t0)[:, None, None]
        out = np.asarray(self.tip0)[None] + self.A * np.asarray(self.squeeze)[None] * grasp
        tau = np.maximum(np.minimum(t, self.t_end) - self.t0, 0.0)
        w = self.omega
        along_u, along_v = (self.R / w) * np.sin(w * tau), (self.R / w) * (1.0 - np.cos(w * tau))
        dock = along_u[:, None] * np.asarray(self.u) + along_v[:, None] * np.asarray(self.v)
        return out + dock[:, None, :]


def _cardinal(knots, values):
    """scipy's clamped quintic spline through ``values`` (knots, c) at ``knots``, at rest at
    both ends, as PPoly coefficients (DEGREE + 1, m, c) on the knots' intervals."""
    rest = [(1, 0.0), (2, 0.0)]
    out = []
    for j in range(values.shape[1]):
        spline = make_interp_spline(knots, values[:, j], k=DEGREE, bc_type=(rest, rest))
        pp = PPoly.from_spline(spline)
        out.append(pp.c[:, np.flatnonzero(np.diff(pp.x) > 0)])  # from_spline repeats the ends
    return np.ascontiguousarray(np.stack(out, axis=-1))


cdef class WaypointPath3(Block):
    """The object carried through waypoints in SE(3) (module docstring): after the grasp
    phase its reference pose is ``c(t) = shape(t) + c_a basis(t)`` and
    ``R(t) = exp([theta(t)]x) R_a``, clamped quintic splines over ``[t0, *times]`` at rest at
    both ends, evaluated by Horner's rule; the last pose is held after the last time (and so
    through the hold phase, 2). The anchor, the object's pose at ``t0``
    ``(x, y, z, theta_x, theta_y, theta_z)`` (m, rad: its centre and its rotation vector,
    world), is the block's state (6), set when docking begins.

    Parameters
    ----------
    squeeze, tip0 : (n_arms, 3) array_like
        Each tip's squeeze direction (unit, world) and its position at ``t = 0``, m.
    A, t0 : float
        Grasp speed, m/s, and the end of the grasp phase, s.
    poses : (m, 6) array_like
        The waypoints ``[x, y, z, rx, ry, rz]``: the object's centre, m, and its orientation
        as a rotation vector in degrees (world).
    times : (m,) array_like
        When the object is at each pose, s: after ``t0``, strictly increasing.
    """

    PORTS = PORTS3

    def __init__(self, squeeze, tip0, *, double A, double t0, poses, times):
        self.squeeze = _points("squeeze", squeeze)
        self.n_arms = self.squeeze.shape[0]
        self.tip0 = _points("tip0", tip0, self.n_arms)
        self.grip = np.asarray(self.tip0) + A * t0 * np.asarray(self.squeeze)
        self.A, self.t0 = A, t0
        P = np.array(poses, dtype=float)
        T = np.array(times, dtype=float).reshape(-1)
        if P.ndim != 2 or P.shape[1] != 6 or P.shape[0] < 1 or not np.all(np.isfinite(P)):
            raise ValueError(f"poses: expected at least one [x, y, z, rx, ry, rz] (m, degrees), "
                             f"got shape {P.shape}")
        if T.shape != (P.shape[0],) or not np.all(np.diff(np.r_[t0, T]) > 0):
            raise ValueError(f"times: expected one per pose, strictly increasing after t0 = "
                             f"{t0!r}, got {T.tolist()}")
        self.m, self.k = P.shape[0], DEGREE
        knots = np.r_[t0, T]
        self.breaks = knots
        start = np.zeros((1, 3))
        unit = np.zeros((self.m + 1, 1))
        unit[0] = 1.0
        self.shape = _cardinal(knots, np.vstack([start, P[:, :3]]))
        self.basis = np.ascontiguousarray(_cardinal(knots, unit)[..., 0])
        self.cardinal = _cardinal(knots, np.vstack([np.zeros((1, self.m)), np.eye(self.m)]))
        self.rotvec = np.ascontiguousarray(np.radians(P[:, 3:]))
        self.turn = np.zeros((self.k + 1, self.m, 3))
        self.cached = np.full(3, np.nan)

    cdef int relative(self, const double* anchor) except -1:
        """The rotation spline's coefficients ``turn`` for the anchor's orientation (its
        rotation vector ``anchor[3:6]``): again only when it changed."""
        cdef int j, i, w, c
        cdef double acc
        if (anchor[3] == self.cached[0] and anchor[4] == self.cached[1]
                and anchor[5] == self.cached[2]):
            return 0
        Ra = pin.exp3(np.array([anchor[3], anchor[4], anchor[5]]))
        cdef double[:, ::1] rel = np.ascontiguousarray(
            [pin.log3(pin.exp3(np.asarray(self.rotvec[w])) @ Ra.T) for w in range(self.m)])
        for j in range(self.k + 1):
            for i in range(self.m):
                for c in range(3):
                    acc = 0.0
                    for w in range(self.m):
                        acc = acc + self.cardinal[j, i, w] * rel[w, c]
                    self.turn[j, i, c] = acc
        self.cached[0], self.cached[1], self.cached[2] = anchor[3], anchor[4], anchor[5]
        return 0

    cdef void pose(self, double t, const double* anchor, double* p, double* v,
                   double* a) noexcept nogil:
        """The reference centre and rotation vector from the anchor ``p`` (6), their rates
        ``v`` and accelerations ``a`` (6 each) at ``t`` (:meth:`relative` first)."""
        cdef int i = 0, j, c
        cdef bint hold = t >= self.breaks[self.m]
        cdef double s, b, db, ddb
        while i < self.m - 1 and t >= self.breaks[i + 1]:
            i += 1
        s = (self.breaks[self.m] if hold else t) - self.breaks[i]
        for c in range(6):
            p[c] = v[c] = a[c] = 0.0
        b = db = ddb = 0.0
        for j in range(self.k + 1):  # Horner's rule, with the first two derivatives
            for c in range(6):
                a[c] = a[c] * s + 2.0 * v[c]
                v[c] = v[c] * s + p[c]
                p[c] = p[c] * s + (self.shape[j, i, c] if c < 3 else self.turn[j, i, c - 3])
            ddb = ddb * s + 2.0 * db
            db = db * s + b
            b = b * s + self.basis[j, i]
        for c in range(3):
            p[c] += anchor[c] * b
            v[c] += anchor[c] * db
            a[c] += anchor[c] * ddb
        if hold:
            for c in range(6):
                v[c] = a[c] = 0.0

    cdef void carry(self, double t, const double* anchor, double* v, double* a, double* n,
                    double* n_dot) noexcept nogil:
        """Every tip's reference velocity and acceleration, its normal and the normal's rate
        (:meth:`relative` first)."""
        cdef double p[6]
        cdef double pd[6]
        cdef double pdd[6]
        cdef double Rt[9]
        cdef double w[3]
        cdef double al[3]
        cdef double d[3]
        cdef double q[3]
        cdef double wq[3]
        cdef double e1[3]
        cdef double e2[3]
        cdef int k, r
        self.pose(t, anchor, p, pd, pdd)
        rv_matrix(&p[3], Rt)
        _left(&p[3], &pd[3], &pdd[3], w, al)
        for k in range(self.n_arms):
            for r in range(3):
                d[r] = self.grip[k, r] - anchor[r]
            _turn(Rt, d, q)
            _cross(w, q, wq)
            _cross(al, q, e1)
            _cross(w, wq, e2)
            for r in range(3):
                v[3 * k + r] = pd[r] + wq[r]
                a[3 * k + r] = pdd[r] + e1[r] + e2[r]
                d[r] = self.squeeze[k, r]
            _turn(Rt, d, &n[3 * k])
            _cross(w, &n[3 * k], &n_dot[3 * k])

    def _bound(self, signals):
        self.v_ref_at, self.a_ref_at = self.offset("path.v_ref"), self.offset("path.a_ref")
        self.normal_at = self.offset("path.normal")
        self.normal_dot_at = self.offset("path.normal_dot")

    cdef int publish(self, Evaluation ev) except -1:
        cdef double* sig = &ev.signals[0]
        if ev.mode[0] == 0:
            _grasp_phase3(self.n_arms, self.A, self.squeeze, sig + self.v_ref_at,
                          sig + self.a_ref_at, sig + self.normal_at, sig + self.normal_dot_at)
        else:
            self.relative(&ev.x[self.state])
            self.carry(ev.t, &ev.x[self.state], sig + self.v_ref_at, sig + self.a_ref_at,
                       sig + self.normal_at, sig + self.normal_dot_at)
        return 0

    def motion(self, t, anchor):
        """The reference pose and its rates at the times ``t`` ``(N,)`` from the ``anchor``
        (6,) (m, rad): ``(c, R, c_dot, omega, c_ddot, alpha)``, shapes ``(N, 3)`` but ``R``
        ``(N, 3, 3)``; m, m/s, m/s^2; rad/s, rad/s^2 (world). Before ``t0``: the anchor."""
        cdef const double[::1] ts = np.ascontiguousarray(t, dtype=float).reshape(-1)
        cdef const double[::1] an = np.ascontiguousarray(anchor, dtype=float).reshape(6)
        self.relative(&an[0])
        N = ts.shape[0]
        out = np.zeros((5, N, 3))
        rot = np.empty((N, 3, 3))
        cdef double[:, :, ::1] o = out
        cdef double[:, :, ::1] Ro = rot
        cdef double p[6]
        cdef double pd[6]
        cdef double pdd[6]
        cdef double Rt[9]
        cdef int i, r, c
        Ra = pin.exp3(np.asarray(an[3:]))
        for i in range(N):
            self.pose(max(ts[i], self.t0), &an[0], p, pd, pdd)
            if ts[i] < self.t0:
                for r in range(6):
                    pd[r] = pdd[r] = 0.0
            rv_matrix(&p[3], Rt)
            _left(&p[3], &pd[3], &pdd[3], &o[3, i, 0], &o[4, i, 0])
            for r in range(3):
                o[0, i, r], o[1, i, r], o[2, i, r] = p[r], pd[r], pdd[r]
                for c in range(3):
                    Ro[i, r, c] = Rt[3 * r + c]
        rot = rot @ Ra
        return out[0], rot, out[1], out[3], out[2], out[4]

    def position(self, t, anchor):
        """Reference tip positions ``(N, n_arms, 3)``, m, at the times ``t`` ``(N,)``: the
        grasp phase's squeeze before ``t0``, then each ``grip_k`` carried with the pose from
        the ``anchor`` (6,) (m, rad; None if the run never reached ``t0``)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        sq, tip0 = np.asarray(self.squeeze), np.asarray(self.tip0)
        out = tip0[None] + self.A * sq[None] * np.minimum(t, self.t0)[:, None, None]
        if anchor is None:
            return out
        an = np.asarray(anchor, dtype=float).reshape(6)
        after = t >= self.t0
        c, R = self.motion(t[after], an)[:2]
        turn = R @ pin.exp3(an[3:]).T  # exp([theta]x)
        out[after] = c[:, None] + np.einsum("nij,kj->nki", turn, np.asarray(self.grip) - an[:3])
        return out

    def reference(self, double t, int phase, anchor):
        """``(v, a, n, n_dot)``, ``(n_arms, 3)`` each, at ``t`` in ``phase`` from the
        ``anchor`` (6,) (m, rad): what the block publishes."""
        cdef const double[::1] an = np.ascontiguousarray(anchor, dtype=float).reshape(6)
        out = np.empty((4, self.n_arms, 3))
        cdef double[:, :, ::1] o = out
        if phase == 0:
            _grasp_phase3(self.n_arms, self.A, self.squeeze, &o[0, 0, 0], &o[1, 0, 0],
                          &o[2, 0, 0], &o[3, 0, 0])
        else:
            self.relative(&an[0])
            self.carry(t, &an[0], &o[0, 0, 0], &o[1, 0, 0], &o[2, 0, 0], &o[3, 0, 0])
        return tuple(out)

    def grip_axis_warning(self, anchor, double tol_deg=0.1, int samples=2001):
        """A message (str) when the path turns the object about its grip axis by more than
        ``tol_deg`` degrees, else None: the turn ``int omega . e dt`` about the line joining
        the two tips' grips, ``e = exp([theta]x) e_a`` (it turns with the object), over the
        path from ``t0`` to the last time, from the ``anchor`` (6,) (the object's pose at
        ``t0``, or its pose at the start before a run). Two point contacts cannot exert a
        torque about that line; a path of more or fewer than two arms gets None."""
        if self.n_arms != 2:
            return None
        an = np.asarray(anchor, dtype=float).reshape(6)
        ea = np.asarray(self.grip[1]) - np.asarray(self.grip[0])
        ea = ea / np.linalg.norm(ea)
        t = np.linspace(self.t0, self.breaks[self.m], samples)
        _, R, _, omega, _, _ = self.motion(t, an)
        e = (R @ pin.exp3(an[3:]).T) @ ea
        about = cumulative_simpson(np.einsum("ni,ni->n", omega, e), x=t, initial=0.0)
        worst = float(np.degrees(np.max(np.abs(about))))
        if worst <= tol_deg:
            return None
        return (f"path.poses: the path turns the object by up to {worst:.3g} deg about its grip "
                f"axis (the line joining the two tips), about which two point contacts cannot "
                f"exert a torque")


def run_publish(Block block, double t, x, mode, signals):
    """Run one bound compiled ``block``'s ``publish`` stage alone, as the kernel runs it
    (:mod:`ffdock._system`), on ``signals`` (the array it was bound to), with the state ``x``
    and the modes ``mode``. For a block's tests and prototypes."""
    cdef Evaluation ev = Evaluation.__new__(Evaluation)
    ev.t, ev.task, ev.external = t, SAMPLE, None
    ev.x = np.ascontiguousarray(x, dtype=float)
    ev.mode = np.ascontiguousarray(mode, dtype=np.intc)
    ev.signals = signals
    block.publish(ev)
