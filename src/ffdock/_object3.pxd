# cython: language_level=3
"""Declarations of :mod:`ffdock._object3`: the object as a rigid body in space, for the
compiled blocks."""

from ffdock._grasp cimport FreeBody

cdef class RigidBody3(FreeBody):
    # A free rigid body in space, its dynamics Pinocchio's (a free flyer of one body).
    cdef readonly double mass
    cdef readonly object model, data
    cdef object _aba
    cdef double[::1] _q, _v, _fext
    cdef const double[::1] _ddq
    cdef double[:, ::1] _inverse        # M^-1 (6 x 6), Pinocchio's aba of unit wrenches
    cdef double[:, :, ::1] _quadratic   # aba at zero wrench as v^T Q_i v (6 x 6 x 6)
    cdef void accelerations(self, double* a) noexcept
    cdef void configure(self, const double* x, double* R) noexcept
    cdef int rates(self, const double* x, int n, const double* points, const double* forces,
                   const double* wrench, double* dx) except -1
