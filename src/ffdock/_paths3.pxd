# cython: language_level=3
"""Declarations of :mod:`ffdock._paths3`: docking paths for arms in space, for the compiled
blocks."""

from ffdock._system cimport Block

cdef class PaperPath3(Block):
    # The paper's half circle (Eqs 16-19) in the plane spanned by u and v.
    cdef readonly int n_arms
    cdef readonly double A, R, t0, t_end, omega
    cdef double[:, ::1] squeeze, tip0
    cdef double[::1] u, v
    cdef int v_ref_at, a_ref_at, normal_at, normal_dot_at  # the ports' offsets (_bound)
    cdef void reference(self, double t, int phase, double* v, double* a) noexcept nogil

cdef class WaypointPath3(Block):
    # The object's pose through waypoints in SE(3), the tips carried rigidly with it.
    cdef readonly int n_arms, m, k
    cdef readonly double A, t0
    cdef double[:, ::1] squeeze, tip0, grip, rotvec
    cdef double[::1] breaks, cached
    cdef double[:, :, ::1] shape, cardinal, turn
    cdef double[:, ::1] basis
    cdef int v_ref_at, a_ref_at, normal_at, normal_dot_at  # the ports' offsets (_bound)
    cdef int relative(self, const double* anchor) except -1
    cdef void pose(self, double t, const double* anchor, double* p, double* v,
                   double* a) noexcept nogil
    cdef void carry(self, double t, const double* anchor, double* v, double* a, double* n,
                    double* n_dot) noexcept nogil
