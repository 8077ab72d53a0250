# cython: language_level=3
"""Declarations of :mod:`ffdock._impedance`, for the other compiled modules and users' own laws."""

from cpython.buffer cimport Py_buffer

cdef bint float64_entries(const Py_buffer* view) noexcept

cdef enum:
    N_ARM_BOOKS = 8                   # an arm's energy accumulators (ffdock.impedance.ARM_BOOKS)
    N_ARM_STORED = 3                  # its stored energies (ffdock.impedance.ARM_STORED)

cdef class ControlLoop:
    # The robot and its arms' controllers, one evaluation after a Pinocchio pass: what every
    # controller law shares (the tips' kinematics, the mass matrix's factor); each law is a
    # subclass with its own solve, books and stored energies.
    cdef readonly int nv, nb, n_arms, d, n_u
    cdef bint planar
    cdef bint floating                # a free-flying root (nb = 6): see ffdock._rotation
    cdef double Rb[9]                 # its rotation (row-major), where the loop's d is 3
    cdef tuple arms
    cdef const double[:, :] M
    cdef const double[:] nle, base
    cdef list tips
    cdef list _tip_views              # the tips' memoryviews, acquired once
    cdef const double** _tip_at       # where each tip's translation lies, and its stride
    cdef Py_ssize_t* _tip_step
    cdef double[::1] alphas           # per arm, the weight of the base's columns in A_m (Eq 1)
    cdef double[:, ::1] J             # the tips' Jacobian rows, (n_arms d, nv)
    cdef double[:, ::1] Jd            # their time variation
    cdef double[::1, :] L             # Cholesky factor of M, column-major
    cdef double[::1] pos, vel, vel_base, Am_v, Am_dv
    cdef double[::1] normals          # per arm its grasp normal (d), world
    cdef double[::1] normal_dots      # and its rate
    cdef readonly object tau          # generalised actuator force of the last solve, (nv,)
    cdef double[::1] tau_ext          # generalised forces other parts put on the robot, (nv,)
    cdef double[::1] _tau
    cdef double heading(self, const double[::1] x) noexcept
    cdef const double* base_rotation(self, const double[::1] x) noexcept
    cdef int factor(self) except -1
    cdef void configuration_rate(self, const double[::1] x, double[::1] dx) noexcept
    cdef int tip_positions(self) except -1
    cdef int kinematics(self, const double[::1] x, tuple jacobians) except -1
    cdef int solve(self, double t, const double[::1] x, const double* v_ref, const double* a_ref,
                   const double* gammas, const double* forces, double[::1] dx) except -1
    cdef void tip_accelerations(self, const double[::1] x, const double[::1] dx,
                                double* out) noexcept
    cdef void energy(self, const double[::1] x, const double* v_ref, const double* gammas,
                     const double* gamma_dots, const double* v_corr_dots, const double* a_corrs,
                     double[::1] dx, double* stored, const int* stored_offsets) noexcept
    cdef void stored(self, const double[::1] x, const double* v_ref, const double* gammas,
                     double* stored, const int* stored_offsets) noexcept

cdef class LoopKernel(ControlLoop):
    # The paper's impedance controllers with their virtual foundations (law "paper").
    cdef double[::1, :] B             # [-h + J^T f | S], then M^-1 of it, column-major
    cdef double[::1, :] H             # the efforts' system, column-major
    cdef double[::1] nu
    cdef int[::1] piv
    cdef int solve(self, double t, const double[::1] x, const double* v_ref, const double* a_ref,
                   const double* gammas, const double* forces, double[::1] dx) except -1
    cdef void energy(self, const double[::1] x, const double* v_ref, const double* gammas,
                     const double* gamma_dots, const double* v_corr_dots, const double* a_corrs,
                     double[::1] dx, double* stored, const int* stored_offsets) noexcept
    cdef void stored(self, const double[::1] x, const double* v_ref, const double* gammas,
                     double* stored, const int* stored_offsets) noexcept
