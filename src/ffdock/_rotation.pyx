# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""A free-flying root's orientation as its rotation vector, compiled.

The state carries a floating base's orientation as its rotation vector ``theta`` in the
world frame: ``R = exp([theta]x)`` (Rodrigues), so that every state means one rotation, with
no norm to keep (readings, section 1: why not a quaternion). Pinocchio's free flyer reads the
base's angular velocity ``omega`` in the base's own frame; the state's rate is then
``theta_dot = J_r(theta)^-1 omega``, with ``J_r`` the right Jacobian of SO(3) (Pinocchio's
``Jexp3``; ``Jlog3(exp3(theta))`` is its inverse for ``|theta| <= pi``):

    ``J_r^-1(theta) omega = omega + theta x omega / 2 + c(a) theta x (theta x omega)``,
    ``c(a) = 1 / a^2 - (1 + cos a) / (2 a sin a)``, ``a = |theta|``,

regular for ``a < 2 pi``. :func:`ffdock.dynamics.recentre` keeps ``a <= pi`` at every
piece's start. Pinocchio computes the same maps (``exp3``, ``Jlog3``) for one pose at a
time from Python; these are the compiled right-hand side's, checked against them in
``tests/test_space_dynamics.py``.
"""

from libc.math cimport atan2, cos, sin, sqrt

import numpy as np


cdef inline double _norm(const double* th) noexcept nogil:
    return sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2])


cdef void rv_matrix(const double* th, double* R) noexcept nogil:
    """``R = exp([theta]x)`` (row-major 3 x 3): ``I + A [theta]x + B [theta]x^2``."""
    cdef double a = _norm(th), A, B, h, x = th[0], y = th[1], z = th[2]
    if a < 1e-8:  # A = 1 - a^2/6, B = 1/2 - a^2/24: below 1e-17 of their first terms
        A, B = 1.0, 0.5
    else:
        h = sin(0.5 * a) / (0.5 * a)
        A, B = sin(a) / a, 0.5 * h * h   # B = (1 - cos a) / a^2, without the cancellation
    R[0] = 1.0 - B * (y * y + z * z)
    R[1] = -A * z + B * x * y
    R[2] = A * y + B * x * z
    R[3] = A * z + B * x * y
    R[4] = 1.0 - B * (x * x + z * z)
    R[5] = -A * x + B * y * z
    R[6] = -A * y + B * x * z
    R[7] = A * x + B * y * z
    R[8] = 1.0 - B * (x * x + y * y)


cdef void rv_quaternion(const double* th, double* quat) noexcept nogil:
    """The unit quaternion of ``exp([theta]x)`` in Pinocchio's order ``(x, y, z, w)``."""
    cdef double a = _norm(th), s
    s = 0.5 if a < 1e-8 else sin(0.5 * a) / a   # sin(a/2) / a = 1/2 - a^2/48 ...
    quat[0], quat[1], quat[2], quat[3] = s * th[0], s * th[1], s * th[2], cos(0.5 * a)


cdef void rv_rate(const double* th, const double* w, double* th_dot) noexcept nogil:
    """``theta_dot = J_r(theta)^-1 omega`` (module docstring), ``omega`` in the base's frame."""
    cdef double a = _norm(th), a2, c, tw[3], ttw[3]
    a2 = a * a
    if a < 1e-2:  # the series: its next term, a^6 / 1209600, is below 1e-18
        c = 1.0 / 12.0 + a2 / 720.0 + a2 * a2 / 30240.0
    else:
        c = 1.0 / a2 - (1.0 + cos(a)) / (2.0 * a * sin(a))
    tw[0] = th[1] * w[2] - th[2] * w[1]
    tw[1] = th[2] * w[0] - th[0] * w[2]
    tw[2] = th[0] * w[1] - th[1] * w[0]
    ttw[0] = th[1] * tw[2] - th[2] * tw[1]
    ttw[1] = th[2] * tw[0] - th[0] * tw[2]
    ttw[2] = th[0] * tw[1] - th[1] * tw[0]
    th_dot[0] = w[0] + 0.5 * tw[0] + c * ttw[0]
    th_dot[1] = w[1] + 0.5 * tw[1] + c * ttw[1]
    th_dot[2] = w[2] + 0.5 * tw[2] + c * ttw[2]


cdef double rv_heading(const double* th) noexcept nogil:
    """The base's heading in the world's x-y plane: the angle of its x axis there,
    ``atan2(R_yx, R_xx)``; ``theta_z`` itself (within (-pi, pi]) when the base turns about z."""
    cdef double R[9]
    rv_matrix(th, R)
    return atan2(R[3], R[0])


# --------------------------------------------------------------------------- from Python


def rotation_matrix(theta):
    """``exp([theta]x)`` (3, 3) of a rotation vector ``theta`` (3,), rad."""
    cdef double[::1] th = np.ascontiguousarray(theta, dtype=float).reshape(3)
    out = np.empty((3, 3))
    cdef double[:, ::1] R = out
    rv_matrix(&th[0], &R[0, 0])
    return out


def quaternion(theta):
    """The unit quaternion ``(x, y, z, w)`` of the rotation vector ``theta`` (3,)."""
    cdef double[::1] th = np.ascontiguousarray(theta, dtype=float).reshape(3)
    out = np.empty(4)
    cdef double[::1] q = out
    rv_quaternion(&th[0], &q[0])
    return out


def rate(theta, omega):
    """``theta_dot`` (3,) of the rotation vector ``theta`` under the body-frame rate ``omega``."""
    cdef double[::1] th = np.ascontiguousarray(theta, dtype=float).reshape(3)
    cdef double[::1] w = np.ascontiguousarray(omega, dtype=float).reshape(3)
    out = np.empty(3)
    cdef double[::1] d = out
    rv_rate(&th[0], &w[0], &d[0])
    return out


def heading(theta):
    """The heading ``atan2(R_yx, R_xx)`` (rad) of the rotation vector ``theta``."""
    cdef double[::1] th = np.ascontiguousarray(theta, dtype=float).reshape(3)
    return rv_heading(&th[0])
