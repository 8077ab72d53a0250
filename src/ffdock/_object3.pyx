# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The object as a rigid body in space, compiled: its state's rates from Pinocchio.

The state of the object (12 entries, world frame): the position ``p`` of its centre of mass
(m), the rotation vector ``theta`` of its orientation, ``R = exp([theta]x)``
(:mod:`ffdock._rotation`, as the robot's floating base), the velocity ``v`` of its centre
(m/s) and its angular velocity ``omega`` (rad/s). Its rates are

- ``p_dot = v`` and ``theta_dot = J_l(theta)^-1 omega = J_r(theta)^-1 omega_b``, with
  ``omega_b = R^T omega`` (``J_l = R J_r``; the compiled ``rv_rate``);
- the accelerations, which are Pinocchio's: :class:`RigidBody3` holds a ``pin.Model`` of one
  body on a ``JointModelFreeFlyer`` (its centre at the joint's origin, its inertia tensor in
  its own frame, no gravity) whose ``pin.aba``, with the total wrench as the joint's external
  force, it tabulates once ("Cost" below). No Euler equation is written here.

Pinocchio's free flyer reads ``q = (p, quaternion)`` and the body-frame twist
``v_q = (R^T v, R^T omega)``; ``aba`` returns ``a = d v_q / dt``, the derivative of those
body-frame coordinates. Differentiating ``v_b = R^T v`` and ``omega_b = R^T omega`` with
``R_dot = R [omega_b]x``:

    ``a_lin = R^T v_dot - omega_b x v_b``, ``a_ang = R^T omega_dot - omega_b x omega_b``,

so the world's accelerations are ``v_dot = R (a_lin + omega_b x v_b)`` and
``omega_dot = R a_ang`` (``tests/test_object3.py`` checks them against Newton-Euler typed in).

The wrench is that of the contacts and of ``object.wrench``: each arm's force ``f_k`` acts
on its tip, the object receives ``-f_k`` at the tip's point ``r_k``, so ``F = F_ext - sum f_k``
and ``tau = tau_ext - sum (r_k - p) x f_k`` about the centre, world axes, then turned into the
body's frame for Pinocchio (``F_b = R^T F``, ``tau_b = R^T tau``).

Cost: a Python call of ``pin.aba`` on the one-body model takes about 1.4 us (against 3.6 us
for one ``pin.aba`` on the paper's planar robot), most of it the call itself; a right-hand side
in space would spend a tenth of its time there. The body's ``aba`` is therefore tabulated once,
when the body is built, from Pinocchio's own ``aba`` (``RigidBody3._tabulate``): without
gravity a free body's body-frame accelerations do not depend on its configuration and are
``a = M^-1 f + (v^T Q_i v)_i``, linear in the wrench ``f`` and quadratic in the twist ``v``, so
six calls under unit wrenches at rest give the columns of ``M^-1`` and 21 calls under no wrench
give the quadratic forms ``Q_i`` by polarisation. Each evaluation then takes about 250
floating-point operations and no Python call; the tables are Pinocchio's numbers, and
``tests/test_object3.py`` holds them to ``pin.aba`` at random states and wrenches to round-off.

The chart ``theta`` is regular for ``|theta| < 2 pi``: whoever integrates the state
re-centres it where a piece starts, as :func:`ffdock.dynamics.recentre` does the robot's
(``theta (1 - 2 pi / |theta|)`` once ``|theta| > pi``).
"""

from functools import partial

import numpy as np
import pinocchio as pin

from ffdock._rotation cimport rv_matrix, rv_quaternion, rv_rate
from ffdock._grasp cimport FreeBody


cdef inline void _cross(const double* a, const double* b, double* out) noexcept nogil:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


cdef inline void _turn(const double* R, const double* a, double* out,
                       bint transposed) noexcept nogil:
    """``out = R a`` or, ``transposed``, ``R^T a`` (``R`` row-major 3 x 3)."""
    cdef int i
    for i in range(3):
        if transposed:
            out[i] = R[i] * a[0] + R[3 + i] * a[1] + R[6 + i] * a[2]
        else:
            out[i] = R[3 * i] * a[0] + R[3 * i + 1] * a[1] + R[3 * i + 2] * a[2]


def _flat(value, int size, str expected):
    """``value`` as a C-contiguous array of ``size`` floats, or an error saying ``expected``."""
    arr = np.ascontiguousarray(value if value is not None else (), dtype=float).reshape(-1)
    if arr.shape[0] != size:
        raise ValueError(f"RigidBody3: expected {expected}")
    return arr


cdef class RigidBody3(FreeBody):
    """The object, a free rigid body in space (module docstring); its dynamics Pinocchio's.

    Parameters
    ----------
    mass : float
        kg.
    inertia : array_like
        The rotational inertia about its centre of mass, (3, 3), kg m^2, in its own frame
        (:class:`ffdock.body3.Object3Params` checks it).

    Attributes
    ----------
    model, data : pinocchio.Model, pinocchio.Data
        The free flyer of one body (joint 1, its inertia ``model.inertias[1]``; gravity zero,
        the object falls freely with the robot) and the data the calls run on.
    """

    def __init__(self, *, double mass, inertia):
        tensor = np.asarray(inertia, dtype=float).reshape(3, 3)
        model = pin.Model()
        model.gravity = pin.Motion.Zero()
        joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object")
        model.appendBodyToJoint(joint, pin.Inertia(mass, np.zeros(3), tensor), pin.SE3.Identity())
        self.mass, self.model, self.data = mass, model, model.createData()
        self.dim = 3
        q, v, tau = np.zeros(7), np.zeros(6), np.zeros(6)
        fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            fext.append(pin.Force.Zero())
        self._q, self._v = q, v
        self._fext = fext[joint].vector  # a live view of the joint's external force
        self._aba = partial(pin.aba, model, self.data, q, v, tau, fext)
        self._ddq = self.data.ddq  # a live view: aba writes its result there
        self._tabulate()

    def _tabulate(self):
        """Pinocchio's ``aba`` of the body, tabulated (module docstring, "Cost"): the inverse
        of the spatial inertia ``M^-1`` (its columns the accelerations under unit wrenches at
        rest) and the quadratic form of the twist ``Q_i`` (the accelerations under no wrench,
        ``a_i(v) = v^T Q_i v``, by polarisation: ``Q_jj = a(e_j)``, ``2 Q_jk = a(e_j + e_k) -
        a(e_j) - a(e_k)``)."""
        inverse, quadratic = np.zeros((6, 6)), np.zeros((6, 6, 6))
        q, v, fext = np.asarray(self._q), np.asarray(self._v), np.asarray(self._fext)
        q[:] = pin.neutral(self.model)

        def aba(twist, wrench):
            v[:], fext[:] = twist, wrench
            self._aba()
            return np.array(self._ddq)

        unit, zero = np.eye(6), np.zeros(6)
        for c in range(6):
            inverse[:, c] = aba(zero, unit[c])
            quadratic[:, c, c] = aba(unit[c], zero)
        for j in range(6):
            for k in range(j + 1, 6):
                both = aba(unit[j] + unit[k], zero) - quadratic[:, j, j] - quadratic[:, k, k]
                quadratic[:, j, k] = quadratic[:, k, j] = 0.5 * both
        v[:], fext[:] = zero, zero
        self._inverse, self._quadratic = inverse, quadratic

    def aba(self, state, wrench):
        """Pinocchio's ``aba`` of the body itself (not tabulated), for the tests: the
        body-frame accelerations (6,) at ``state`` (12,) under the body-frame ``wrench``
        (6,) at the joint."""
        self._configured(state)
        np.asarray(self._fext)[:] = wrench
        self._aba()
        out = np.array(self._ddq)
        np.asarray(self._fext)[:] = 0.0
        return out

    cdef void accelerations(self, double* a) noexcept:
        """The body-frame accelerations ``a`` (6,) under the wrench ``_fext`` at the twist
        ``_v``: ``M^-1 f + (v^T Q_i v)_i``, the tabulated ``aba``."""
        cdef int i, j, k
        cdef double s, t
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += self._inverse[i, j] * self._fext[j]
                t = 0.0
                for k in range(6):
                    t += self._quadratic[i, j, k] * self._v[k]
                s += self._v[j] * t
            a[i] = s

    cdef void configure(self, const double* x, double* R) noexcept:
        """Pinocchio's ``q`` and body-frame ``v`` of the state ``x`` (12,), and ``R`` (3 x 3)."""
        cdef int i
        rv_matrix(&x[3], R)
        for i in range(3):
            self._q[i] = x[i]
        rv_quaternion(&x[3], &self._q[3])
        _turn(R, &x[6], &self._v[0], True)
        _turn(R, &x[9], &self._v[3], True)

    cdef int rates(self, const double* x, int n, const double* points, const double* forces,
                   const double* wrench, double* dx) except -1:
        """``dx`` (12,): the rates of the state ``x`` (12,) under the opposites of the ``n``
        forces on the tips ``forces[3k:3k+3]``, at ``points[3k:3k+3]`` (world), and the
        ``wrench`` (force at the centre, N, then torque, N m, world) unless it is NULL."""
        cdef double R[9]
        cdef double F[3]
        cdef double tau[3]
        cdef double r[3]
        cdef double m[3]
        cdef double w_v[3]
        cdef double acc[3]
        cdef double a[6]
        cdef int i, k
        self.configure(x, R)
        for i in range(3):
            F[i] = wrench[i] if wrench != NULL else 0.0
            tau[i] = wrench[3 + i] if wrench != NULL else 0.0
        for k in range(n):
            for i in range(3):
                r[i] = points[3 * k + i] - x[i]
            _cross(r, &forces[3 * k], m)
            for i in range(3):
                F[i] -= forces[3 * k + i]
                tau[i] -= m[i]
        _turn(R, F, &self._fext[0], True)
        _turn(R, tau, &self._fext[3], True)
        self.accelerations(a)
        for i in range(3):
            dx[i] = x[6 + i]
        rv_rate(&x[3], &self._v[3], &dx[3])
        _cross(&self._v[3], &self._v[0], w_v)
        for i in range(3):
            acc[i] = a[i] + w_v[i]
        _turn(R, acc, &dx[6], False)
        _turn(R, &a[3], &dx[9], False)
        return 0

    # ----------------------------------------------------------------------- from Python

    def state_rates(self, state, points=None, forces=None, wrench=None):
        """:meth:`rates` from Python: ``state`` (12,), ``points`` and ``forces`` (n, 3) (the
        forces on the tips), ``wrench`` (6,) or None; the rates (12,)."""
        cdef double[::1] x = np.ascontiguousarray(state, dtype=float).reshape(-1)
        if x.shape[0] != 12:
            raise ValueError("RigidBody3: expected a state of 12 entries")
        cdef int n = np.size(forces) // 3 if forces is not None else 0
        cdef double[::1] pts = _flat(points, 3 * n, f"points of shape ({n}, 3), as the forces")
        cdef double[::1] f = _flat(forces, 3 * n, "forces of shape (n, 3)")
        cdef double[::1] w = None
        if wrench is not None:
            w = _flat(wrench, 6, "a wrench of 6 entries")
        out = np.empty(12)
        cdef double[::1] dx = out
        self.rates(&x[0], n, &pts[0] if n else NULL, &f[0] if n else NULL,
                   &w[0] if w is not None else NULL, &dx[0])
        return out

    def accelerate(self, state, points=None, forces=None, wrench=None):
        """The accelerations ``(v_dot, omega_dot)`` (6,), world, of :meth:`state_rates`."""
        return self.state_rates(state, points, forces, wrench)[6:]

    def _configured(self, state):
        cdef double[::1] x = np.ascontiguousarray(state, dtype=float).reshape(-1)
        cdef double R[9]
        if x.shape[0] != 12:
            raise ValueError("RigidBody3: expected a state of 12 entries")
        self.configure(&x[0], R)
        return np.asarray(self._q), np.asarray(self._v)

    def kinetic_energy(self, state):
        """The kinetic energy (J) at ``state`` (12,): Pinocchio's ``computeKineticEnergy``."""
        q, v = self._configured(state)
        return float(pin.computeKineticEnergy(self.model, self.data, q, v))

    def momentum(self, state):
        """``(p, L)`` (3,) each at ``state`` (12,): the linear momentum (kg m/s) and the angular
        momentum about the world's origin (kg m^2/s), world axes: the body's spatial momentum
        ``I v_q`` (Pinocchio's ``Inertia * Motion``) carried to the world's origin by its
        placement (``SE3.act``)."""
        q, v = self._configured(state)
        pin.forwardKinematics(self.model, self.data, q, v)
        h = self.data.oMi[1].act(self.model.inertias[1] * self.data.v[1])
        return np.array(h.linear), np.array(h.angular)
