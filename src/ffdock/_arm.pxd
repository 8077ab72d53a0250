# cython: language_level=3
"""Declarations of :mod:`ffdock._arm`, for the closed loop (:mod:`ffdock._impedance`)."""

cdef class ImpedanceArm:
    cdef readonly int d, nf
    cdef readonly int offset          # where its state block (q_f, q_f_dot, z, books) starts
    cdef readonly int books           # where its energy accumulators start
    cdef readonly double alpha, M_c, R_c, K_c, mu, beta, K_F, R_F
    cdef double MF[6]
    cdef double n[3]                  # grasp normal (world), P = n n^T
    cdef double n_dot[3]              # its rate (a path that turns the object), 1/s
    # What prepare() leaves for the closed loop's solve
    cdef double e[3]                  # velocity error
    cdef double b_u[3]                # the effort rows' right-hand side
    cdef double b_q[6]                # the foundation rows' right-hand side
    cdef double Jf[3][6]              # foundation Jacobian (Eqs 12-13)
    cdef double nJf[6]                # n^T J_f
    cdef void turn(self, const double* n, const double* n_dot) noexcept nogil
    cdef void prepare(self, const double* x, const double* pos, const double* vel,
                      const double* vel_base, const double* Am_v, const double* Am_dv,
                      const double* base, double phi, const double* Rb, const double* v_ref,
                      const double* a_ref, double gamma) noexcept nogil
    cdef double _space_lever(self, const double* q_f, const double* q_f_dot, const double* pos,
                             const double* vel, const double* vel_base, const double* base,
                             const double* Rb) noexcept nogil
    cdef void foundation_rate(self, const double* x, double* dx) noexcept nogil
    cdef void energy(self, const double* x, const double* nu, const double* vel,
                     const double* vel_base, const double* Am_v, const double* v_ref,
                     double gamma, double gamma_dot, double v_corr_dot, double a_corr,
                     double* dx, double* stored) noexcept nogil
    cdef void stored_energy(self, const double* x, double* stored) noexcept nogil
