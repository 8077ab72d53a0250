# cython: language_level=3
"""Declarations of :mod:`ffdock._rotation`: a free-flying root's orientation as its rotation
vector, for the compiled blocks."""

cdef void rv_matrix(const double* th, double* R) noexcept nogil
cdef void rv_quaternion(const double* th, double* quat) noexcept nogil
cdef void rv_rate(const double* th, const double* w, double* th_dot) noexcept nogil
cdef double rv_heading(const double* th) noexcept nogil
