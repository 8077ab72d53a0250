# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The docking simulator's right-hand side, compiled (:class:`ffdock.simulate.DockingSystem`).

:meth:`DockingSystem.rhs <ffdock.simulate.DockingSystem.rhs>` makes the
Pinocchio calls (``computeAllTerms``, the frames, the tips' Jacobians and their
time variation) and hands their results to :class:`DockingRhs`, which does the
rest of one evaluation in C: the tips' velocities, both contacts
(:func:`ffdock.grasp.contact_force`), Eqs 14-15 (:func:`ffdock.impedance.gamma`,
:func:`~ffdock.impedance.y_rate`), the references of Eqs 16-19, the closed loop
of :class:`ffdock.impedance.ClosedLoop` and the object's motion
(:func:`ffdock.grasp.object_acceleration`).

Those Python functions are the definitions. This file computes the same
quantities in the same state layout (:class:`ffdock.simulate.StateLayout`), and
``tests/test_rhs.py`` checks it against the right-hand side composed from
them. It does no physics of its own beyond theirs, with one difference of
method: the closed loop's linear system is solved by block elimination.
:meth:`ClosedLoop._evaluate <ffdock.impedance.ClosedLoop>` solves all of

- robot: ``M v_dot + S nu = -h + J^T f``, with ``S = [0; J_theta^T]`` and ``nu = -mu u``;
- foundations: ``M_F q_f_ddot + (beta / mu) J_f^T nu_k = -K_F q_f - R_F q_f_dot``;
- efforts: ``E_k v_dot + D_k q_f_ddot,k - nu_k / mu = b_u,k``, with
  ``E = M_c A_m`` and ``D_k = M_c (1 - gamma_k) P_k J_f,k``

at once by LU. Here the robot rows go first through a Cholesky factorisation of
``M`` (``v_dot = a_0 - G nu`` with ``[a_0 | G] = M^-1 [-h + J^T f | S]``) and
the diagonal ``M_F`` rows by hand, which leaves one ``(n_arms d)``-square
system for ``nu``:

    ``(E G + blockdiag(D_k M_F^-1 C_k + I / mu)) nu = E a_0 + D_k M_F^-1 b_q,k - b_u,k``

with ``C_k = (beta / mu) J_f,k^T``. That costs ``nv^3 / 3`` rather than
``2 (nv + 10)^3 / 3``, which matters for long arms (``benchmarks/``).

Matrices from Pinocchio are read through strided memoryviews; LAPACK is
SciPy's (``scipy.linalg.cython_lapack``), column-major.
"""

from libc.math cimport cos, sin, isfinite
from scipy.linalg.cython_lapack cimport dgesv, dpotrf, dpotrs

import numpy as np

cdef enum:
    N_ARMS = 2           # arms
    D = 2                # task dimension
    NF = 3               # foundation dofs per arm
    NU = 4               # efforts, N_ARMS D
    N_CONTACT_TERMS = 8  # entries of one contact in DockingRhs.terms (ffdock.grasp._contact_terms)


cdef class DockingRhs:
    """One evaluation of the docking system's right-hand side after its Pinocchio pass.

    Built once per :class:`~ffdock.simulate.DockingSystem` from its constants
    and the live views of its Pinocchio data (``data.M``, ``data.nle``, the
    tips' and the base's translations), which Pinocchio overwrites in place.

    After each :meth:`rhs`, :attr:`terms` holds ``[tip positions (4), tip
    velocities (4), contact 0 (8), contact 1 (8)]``, the contacts as
    ``ffdock.grasp._contact_terms`` returns them, for the solver's events.
    """

    cdef:
        int nv, nb, size, obj
        int q_f[2]
        # Live views of Pinocchio's data
        const double[:, :] M
        const double[:] nle, tip0, tip1, base
        # Constants (names as in ffdock.impedance, ffdock.grasp and ffdock.simulate)
        double[::1] scale         # A_m = J diag(scale): alpha on the base's columns (Eq 1)
        bint alpha_one
        double n_arm[2][2]        # grasp normals n
        double M_c, R_c, K_c, mu, c_beta, K_F, R_F
        double MF[3]
        double K_g, R_g, K_p, R_p, half_width
        double sides[2]
        double F_lim, K_ini, K_GP, K_GI, tau_r, obj_mass, obj_inertia
        double grasp_v_ref[4]
        double R, omega, t0
        # Work buffers
        double[:, ::1] J          # the tips' Jacobian rows (arm k's: 2k, 2k + 1), (4, nv)
        double[::1, :] L          # Cholesky factor of M (lower), column-major
        double[::1, :] B          # [-h + J^T f | S], then M^-1 of it, column-major (nv, 5)
        double pos[4]
        double vel[4]
        double vel_base[4]        # the base's part of vel, J_base v_base
        double Am_v[4]            # A_m v
        double Am_dv[4]           # A_m_dot v
        double[::1] _terms
        readonly object terms

    def __init__(self, *, nv, nb, q_f_offsets, obj_offset, size, M, nle, tips, base,
                 scale, normals, M_c, R_c, K_c, mu, beta, K_F, R_F, MF,
                 K_g, R_g, K_p, R_p, half_width, sides,
                 F_lim, K_ini, K_GP, K_GI, tau_r, obj_mass, obj_inertia,
                 grasp_v_ref, R, omega, t0):
        cdef int k, j
        self.nv, self.nb, self.obj, self.size = nv, nb, obj_offset, size
        self.M, self.nle, self.base = M, nle, base
        self.tip0, self.tip1 = tips
        self.scale = np.array(scale, dtype=float)
        # The loops below do not check bounds: check the sizes once, here and in rhs().
        if (self.M.shape[0] != nv or self.M.shape[1] != nv or self.nle.shape[0] != nv
                or self.scale.shape[0] != nv or self.tip0.shape[0] < D or self.tip1.shape[0] < D
                or self.base.shape[0] < D or not 0 <= nb <= nv or obj_offset + 8 > size
                or any(not 2 * nv <= o <= obj_offset - 2 * NF - D for o in q_f_offsets)):
            raise ValueError(
                "DockingRhs: inconsistent sizes of M, nle, scale, tips, base or the layout")
        self.alpha_one = bool(np.all(self.scale.base == 1.0))
        for k in range(N_ARMS):
            self.q_f[k] = q_f_offsets[k]
            self.n_arm[k][0], self.n_arm[k][1] = normals[k]
            self.sides[k] = sides[k]
        self.M_c, self.R_c, self.K_c, self.mu = M_c, R_c, K_c, mu
        self.c_beta, self.K_F, self.R_F = beta / mu, K_F, R_F
        for j in range(NF):
            self.MF[j] = MF[j]
        self.K_g, self.R_g, self.K_p, self.R_p = K_g, R_g, K_p, R_p
        self.half_width = half_width
        self.F_lim, self.K_ini, self.K_GP, self.K_GI, self.tau_r = F_lim, K_ini, K_GP, K_GI, tau_r
        self.obj_mass, self.obj_inertia = obj_mass, obj_inertia
        for j in range(NU):
            self.grasp_v_ref[j] = grasp_v_ref[j]
        self.R, self.omega, self.t0 = R, omega, t0
        self.J = np.zeros((NU, nv))
        self.L = np.zeros((nv, nv), order="F")
        self.B = np.zeros((nv, 1 + NU), order="F")
        self.terms = np.zeros(2 * NU + N_ARMS * N_CONTACT_TERMS)
        self._terms = self.terms

    def configuration(self, const double[::1] x, double[::1] q):
        """Write Pinocchio's ``q`` (nq,) of the robot's state into ``q``: the planar root's
        angle as (cos, sin), as :func:`ffdock.dynamics.configuration` does."""
        cdef int j
        if x.shape[0] < self.nv or q.shape[0] != self.nv + 1:
            raise ValueError(f"DockingRhs.configuration: q must have {self.nv + 1} entries")
        q[0], q[1], q[2], q[3] = x[0], x[1], cos(x[2]), sin(x[2])
        for j in range(3, self.nv):
            q[j + 1] = x[j]

    def rhs(self, double t, const double[::1] x, const double[:, :] J0, const double[:, :] J1,
            const double[:, :] dJ0, const double[:, :] dJ1, int phase, int swi0, int swi1,
            bint on0, bint on1):
        """The state's time derivative (a new array) in the mode ``(phase, swi, contact)``.

        ``J0, J1, dJ0, dJ1``: the tips' Jacobians and their time variations
        (6, nv), LOCAL_WORLD_ALIGNED, from the Pinocchio pass at ``x``.
        """
        cdef int i
        if x.shape[0] != self.size:
            raise ValueError(f"DockingRhs.rhs: x has {x.shape[0]} entries, expected {self.size}")
        self._check_jacobian(J0)
        self._check_jacobian(J1)
        self._check_jacobian(dJ0)
        self._check_jacobian(dJ1)
        dx = np.empty(self.size)
        cdef double[::1] out = dx
        cdef double f[4]
        cdef double gam[2]
        self._kinematics(x, J0, dJ0, 0)
        self._kinematics(x, J1, dJ1, 1)
        self._contacts(x, out, f, gam, swi0, swi1, on0, on1)
        self._closed_loop(t, x, out, f, gam, phase)
        for i in range(self.size):
            if not isfinite(out[i]):
                raise FloatingPointError(f"non-finite state derivative (entry {i})")
        return dx

    cdef int _check_jacobian(self, const double[:, :] Jk) except -1:
        if Jk.shape[0] < D or Jk.shape[1] != self.nv:
            raise ValueError(f"DockingRhs.rhs: a Jacobian is {Jk.shape[0]} x {Jk.shape[1]}, "
                             f"expected (>= {D}) x {self.nv}")
        return 0

    cdef void _kinematics(self, const double[::1] x, const double[:, :] Jk, const double[:, :] dJk,
                          int k):
        """Arm ``k``'s tip: position, ``J v``, ``J_base v_base``, ``A_m v``, ``A_m_dot v``."""
        cdef int nv = self.nv, r, j, i
        cdef double s, sb, sd, sa, sda, vj
        for r in range(D):
            i = D * k + r
            s = sb = sd = sa = sda = 0.0
            for j in range(nv):
                vj = x[nv + j]
                self.J[i, j] = Jk[r, j]
                s += Jk[r, j] * vj
                sd += dJk[r, j] * vj
                sa += Jk[r, j] * (self.scale[j] * vj)
                sda += dJk[r, j] * (self.scale[j] * vj)
                if j < self.nb:
                    sb += Jk[r, j] * vj
            self.vel[i], self.vel_base[i] = s, sb
            self.Am_v[i] = s if self.alpha_one else sa
            self.Am_dv[i] = sd if self.alpha_one else sda
            self.pos[i] = self.tip0[r] if k == 0 else self.tip1[r]

    cdef void _contacts(self, const double[::1] x, double[::1] dx, double* f, double* gam,
                        int swi0, int swi1, bint on0, bint on1):
        """Both contacts (forces on the tips ``f``), Eq 14's gamma, Eq 15's Y rates and the
        object's motion."""
        cdef int o = self.obj, k, row
        cdef double ox = x[o], oy = x[o + 1], c = cos(x[o + 2]), s = sin(x[o + 2])
        cdef double ovx = x[o + 3], ovy = x[o + 4], w = x[o + 5]
        cdef double nx, ny, tx, ty, rx, ry, wx, wy, r_n, r_t, delta, delta_dot, s_dot
        cdef double spring, damped, normal, tangential, y
        cdef double Fx = 0.0, Fy = 0.0, torque = 0.0
        cdef int swi[2]
        cdef bint on[2]
        swi[0], swi[1], on[0], on[1] = swi0, swi1, on0, on1
        for k in range(NU):
            self._terms[k], self._terms[NU + k] = self.pos[k], self.vel[k]
        for k in range(N_ARMS):
            nx, ny = self.sides[k] * c, self.sides[k] * s
            tx, ty = -ny, nx
            rx, ry = self.pos[2 * k] - ox, self.pos[2 * k + 1] - oy
            wx, wy = self.vel[2 * k] - ovx, self.vel[2 * k + 1] - ovy
            r_n, r_t = rx * nx + ry * ny, rx * tx + ry * ty
            delta = self.half_width - r_n
            delta_dot = -(wx * nx + wy * ny) - w * r_t
            s_dot = (wx * tx + wy * ty) - w * r_n
            spring, damped = self.K_g * delta, self.K_g * delta + self.R_g * delta_dot
            if on[k]:
                normal = damped if damped > 0.0 else 0.0
                tangential = -(self.K_p * r_t + self.R_p * s_dot)
            else:
                normal = tangential = 0.0
            f[2 * k] = normal * nx + tangential * tx
            f[2 * k + 1] = normal * ny + tangential * ty
            row = 2 * NU + N_CONTACT_TERMS * k
            self._terms[row], self._terms[row + 1] = f[2 * k], f[2 * k + 1]
            self._terms[row + 2], self._terms[row + 3] = normal, tangential
            self._terms[row + 4], self._terms[row + 5] = delta, delta_dot
            self._terms[row + 6] = r_t
            self._terms[row + 7] = spring if spring < damped else damped
            # Eqs 14-15
            y = x[o + 6 + k]
            if swi[k]:
                gam[k] = 1.0 - (self.K_ini + self.K_GP * (normal - self.F_lim) + self.K_GI * y)
                dx[o + 6 + k] = -self.tau_r * y + (normal - self.F_lim)
            else:
                gam[k] = 1.0
                dx[o + 6 + k] = 0.0
            # The object receives the opposite of each tip force, at the tip.
            Fx, Fy = Fx - f[2 * k], Fy - f[2 * k + 1]
            torque -= rx * f[2 * k + 1] - ry * f[2 * k]
        dx[o], dx[o + 1], dx[o + 2] = ovx, ovy, w
        dx[o + 3], dx[o + 4] = Fx / self.obj_mass, Fy / self.obj_mass
        dx[o + 5] = torque / self.obj_inertia

    cdef int _closed_loop(self, double t, const double[::1] x, double[::1] dx, double* f,
                          double* gam, int phase) except -1:
        """The closed loop's block of ``dx`` (ClosedLoop._evaluate, by block elimination)."""
        cdef int nv = self.nv, nb = self.nb, i, j, k, r, c, off, info = 0
        cdef int nrhs = 1 + NU, n_u = NU, one = 1
        cdef char lower = b"L"
        cdef double[::1, :] L = self.L, B = self.B
        cdef double s, phi = x[2]
        # References, Eqs 16-19
        cdef double v_ref[4]
        cdef double a_ref[4]
        cdef double cw, sw
        for k in range(N_ARMS):
            if phase == 0:
                v_ref[2 * k] = self.grasp_v_ref[2 * k]
                v_ref[2 * k + 1] = self.grasp_v_ref[2 * k + 1]
                a_ref[2 * k] = a_ref[2 * k + 1] = 0.0
            else:
                cw, sw = cos(self.omega * (t - self.t0)), sin(self.omega * (t - self.t0))
                v_ref[2 * k], v_ref[2 * k + 1] = self.R * cw, self.R * sw
                a_ref[2 * k], a_ref[2 * k + 1] = self.R * self.omega * -sw, self.R * self.omega * cw
        # The robot's rows: [a_0 | G] = M^-1 [-h + J^T f | S], S = [0; J_theta^T].
        # Pinocchio's algorithms write the upper triangle of M; LAPACK reads L's lower one.
        for j in range(nv):
            for i in range(j, nv):
                L[i, j] = self.M[j, i]
            s = -self.nle[j]
            for r in range(NU):
                s += self.J[r, j] * f[r]
                B[j, 1 + r] = self.J[r, j] if j >= nb else 0.0
            B[j, 0] = s
        dpotrf(&lower, &nv, &L[0, 0], &nv, &info)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"mass matrix not positive definite (LAPACK dpotrf info {info})")
        dpotrs(&lower, &nv, &nrhs, &L[0, 0], &nv, &B[0, 0], &nv, &info)
        if info != 0:  # only for an illegal argument
            raise RuntimeError(f"LAPACK dpotrs info {info}")
        # Per arm, the foundation's and the effort's rows
        # (ClosedLoop._foundation_jacobian and _evaluate).
        cdef double bx = self.base[0], by = self.base[1]
        cdef double g1, cd, sd, rx, ry, rho_x, rho_y, wx, wy, wfx, wfy, n0, n1, n_r, n_vtf, n_drift
        cdef double e[4]
        cdef double b_u[4]
        cdef double b_q[2][3]
        cdef double C[2][3][2]   # C_k = (beta / mu) J_f^T, (nf, d)
        cdef double nJf[2][3]    # n^T J_f: D_k = M_c (1 - gamma_k) n (n^T J_f)
        for k in range(N_ARMS):
            off, i = self.q_f[k], 2 * k
            n0, n1, g1 = self.n_arm[k][0], self.n_arm[k][1], 1.0 - gam[k]
            # The lever rho of Eq 12 and the joint-driven tip velocity w, in the foundation's frame.
            cd, sd = cos(x[off + 2] - phi), sin(x[off + 2] - phi)
            rx, ry = self.pos[i] - bx, self.pos[i + 1] - by
            rho_x, rho_y = cd * rx - sd * ry, sd * rx + cd * ry
            wx, wy = self.vel[i] - self.vel_base[i], self.vel[i + 1] - self.vel_base[i + 1]
            wfx, wfy = cd * wx - sd * wy, sd * wx + cd * wy
            n_r = n1 * rho_x - n0 * rho_y
            n_vtf = n0 * x[off + 3] + n1 * x[off + 4] + n_r * x[off + 5]
            n_drift = x[off + 5] * (n1 * wfx - n0 * wfy - x[off + 5] * (n0 * rho_x + n1 * rho_y))
            for r in range(D):
                e[i + r] = v_ref[i + r] - self.Am_v[i + r] - g1 * self.n_arm[k][r] * n_vtf
                b_u[i + r] = (self.M_c * (a_ref[i + r] - self.Am_dv[i + r]
                                          - g1 * self.n_arm[k][r] * n_drift)
                              + self.R_c * e[i + r] + self.K_c * x[off + 6 + r])
            for j in range(NF):
                b_q[k][j] = -self.K_F * x[off + j] - self.R_F * x[off + NF + j]
            C[k][0][0], C[k][0][1] = self.c_beta, 0.0
            C[k][1][0], C[k][1][1] = 0.0, self.c_beta
            C[k][2][0], C[k][2][1] = -self.c_beta * rho_y, self.c_beta * rho_x
            nJf[k][0], nJf[k][1], nJf[k][2] = n0, n1, n_r
        # The efforts' system for nu, column-major: E G + blockdiag(D_k M_F^-1 C_k + I / mu).
        cdef double H[16]
        cdef double nu[4]
        cdef int piv[4]
        cdef double d_k
        for r in range(NU):
            k = r // 2
            d_k = self.M_c * (1.0 - gam[k]) * self.n_arm[k][r % 2]   # D_k's row factor
            s = 0.0
            for j in range(NF):
                s += nJf[k][j] / self.MF[j] * b_q[k][j]
            nu[r] = d_k * s - b_u[r]
            for c in range(1 + NU):
                s = 0.0
                for j in range(nv):
                    s += self.J[r, j] * (self.M_c * self.scale[j]) * B[j, c]
                if c == 0:
                    nu[r] += s       # E a_0
                else:
                    H[r + NU * (c - 1)] = s
            for c in range(D):
                s = 0.0
                for j in range(NF):
                    s += nJf[k][j] / self.MF[j] * C[k][j][c]
                H[r + NU * (2 * k + c)] += d_k * s
            H[r + NU * r] += 1.0 / self.mu
        dgesv(&n_u, &one, H, &n_u, piv, nu, &n_u, &info)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular closed-loop system (LAPACK dgesv info {info})")
        # The derivative: configuration rate, v_dot = a_0 - G nu, then per arm q_f_dot, q_f_ddot, e.
        dx[0] = cos(phi) * x[nv] - sin(phi) * x[nv + 1]
        dx[1] = sin(phi) * x[nv] + cos(phi) * x[nv + 1]
        for j in range(2, nv):
            dx[j] = x[nv + j]
        for j in range(nv):
            s = B[j, 0]
            for c in range(NU):
                s -= B[j, 1 + c] * nu[c]
            dx[nv + j] = s
        for k in range(N_ARMS):
            off = self.q_f[k]
            for j in range(NF):
                dx[off + j] = x[off + NF + j]
                dx[off + NF + j] = (b_q[k][j] - C[k][j][0] * nu[2 * k]
                                    - C[k][j][1] * nu[2 * k + 1]) / self.MF[j]
            dx[off + 2 * NF], dx[off + 2 * NF + 1] = e[2 * k], e[2 * k + 1]
        return 0
