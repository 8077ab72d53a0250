# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""One arm's impedance controller and its virtual foundation, compiled (readings, section 3).

The equations of one arm, in the plane and in space, are :mod:`ffdock._impedance`'s module
docstring; the closed loop there solves every arm's rows with the robot's.
"""

from libc.math cimport cos, sin

from ffdock._rotation cimport rv_matrix, rv_rate


cdef inline void _cross(const double* a, const double* b, double* out) noexcept nogil:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


cdef class ImpedanceArm:
    """One arm's impedance controller with its virtual foundation (readings, section 3).

    Its state block, at ``offset``: the foundation pose ``q_f`` (``nf``), its
    velocity (``nf``), the error integral ``z`` (``d``), then its energy books
    (:data:`ffdock.impedance.ARM_BOOKS`, J): the work of its actuators
    ``mu u . (J_theta theta_dot)`` (physical domain), and in the controller domain the
    work through the reference port ``u . v_ref``, out through the measurement port
    ``u . v_m``, into the foundation by its drive ``beta u . v_tf`` and out of the error's
    junction by its feedback ``(1 - gamma) u . P v_tf`` (drive and feedback are not one
    power bond: their difference is what the coupling injects), injected by the
    force-limit law into ``M_c`` (:meth:`energy`), and dissipated by ``R_c`` and ``R_F``.

    Parameters
    ----------
    d : {1, 2, 3}
        Task dimension; the foundation has ``nf = 3`` dofs in the plane, 6 in space, 1 in one
        DOF.
    offset : int
        Where the arm's state block starts in the state vector.
    normal : (d,) array_like
        Grasp normal ``n`` (unit, world).
    alpha, M_c, R_c, K_c, mu, beta : float
        The controller (:class:`ffdock.impedance.ControllerParams`).
    M_f, I_f, K_f, R_f : float
        The foundation (:class:`ffdock.impedance.FoundationParams`).
    """

    def __init__(self, *, int d, int offset, normal, double alpha, double M_c, double R_c,
                 double K_c, double mu, double beta, double M_f, double I_f, double K_f,
                 double R_f):
        cdef int r
        if d not in (1, 2, 3) or len(normal) != d:
            raise ValueError(f"ImpedanceArm: d = {d} with a normal of {len(normal)} entries; "
                             "expected d in (1, 2, 3) and a normal of d entries")
        self.d, self.nf, self.offset = d, {1: 1, 2: 3, 3: 6}[d], offset
        self.books = offset + 2 * self.nf + d
        self.alpha, self.M_c, self.R_c, self.K_c = alpha, M_c, R_c, K_c
        self.mu, self.beta, self.K_F, self.R_F = mu, beta, K_f, R_f
        for r in range(6):
            self.MF[r] = 0.0
        if d == 3:
            self.MF[0] = self.MF[1] = self.MF[2] = M_f
            self.MF[3] = self.MF[4] = self.MF[5] = I_f
        else:
            self.MF[0], self.MF[1], self.MF[2] = (M_f, M_f, I_f) if d == 2 else (M_f, 0.0, 0.0)
        for r in range(3):
            self.n[r] = normal[r] if r < d else 0.0
            self.n_dot[r] = 0.0

    @property
    def normal(self):
        """The grasp normal ``n``, world frame."""
        return tuple(self.n[r] for r in range(self.d))

    cdef void turn(self, const double* n, const double* n_dot) noexcept nogil:
        """The grasp normal ``n`` and its rate ``n_dot`` (``d`` entries each) of this evaluation."""
        cdef int r
        for r in range(self.d):
            self.n[r], self.n_dot[r] = n[r], n_dot[r]

    cdef void prepare(self, const double* x, const double* pos, const double* vel,
                      const double* vel_base, const double* Am_v, const double* Am_dv,
                      const double* base, double phi, const double* Rb, const double* v_ref,
                      const double* a_ref, double gamma) noexcept nogil:
        """``e``, ``J_f``, ``n^T J_f`` and the right-hand sides ``b_u``, ``b_q`` of the arm's rows.

        ``pos``, ``vel``, ``vel_base`` (``J_base v_base``), ``Am_v``, ``Am_dv`` and the
        references are the arm's ``d`` entries; ``base`` the base's position, ``phi`` its angle
        in the plane and ``Rb`` its rotation (row-major, read where ``d = 3``).
        """
        cdef int off = self.offset, nf = self.nf, d = self.d, r, j
        cdef const double* q_f = x + off
        cdef const double* q_f_dot = x + off + nf
        cdef const double* z = x + off + 2 * nf
        cdef double g1 = 1.0 - gamma, n_vtf = 0.0, n_drift = 0.0, nd_vtf = 0.0, v_tf, turning
        cdef double cd, sd, rx, ry, rho_x, rho_y, wx, wy, wfx, wfy, w_f
        if d == 3:
            n_drift = self._space_lever(q_f, q_f_dot, pos, vel, vel_base, base, Rb)
        elif d == 2:
            # The lever rho of Eq 12 and the joints' share w of the tip velocity, turned into
            # the foundation's frame.
            cd, sd = cos(q_f[2] - phi), sin(q_f[2] - phi)
            rx, ry = pos[0] - base[0], pos[1] - base[1]
            rho_x, rho_y = cd * rx - sd * ry, sd * rx + cd * ry
            wx, wy = vel[0] - vel_base[0], vel[1] - vel_base[1]
            wfx, wfy = cd * wx - sd * wy, sd * wx + cd * wy
            self.Jf[0][0], self.Jf[0][1], self.Jf[0][2] = 1.0, 0.0, -rho_y
            self.Jf[1][0], self.Jf[1][1], self.Jf[1][2] = 0.0, 1.0, rho_x
            w_f = q_f_dot[2]
            # n . J_f_dot q_f_dot = n . (-phi_f_dot^2 rho + phi_f_dot (-w_y, w_x))
            n_drift = w_f * (self.n[1] * wfx - self.n[0] * wfy
                             - w_f * (self.n[0] * rho_x + self.n[1] * rho_y))
        else:
            self.Jf[0][0] = 1.0
        for j in range(nf):
            self.nJf[j] = 0.0
            for r in range(d):
                self.nJf[j] += self.n[r] * self.Jf[r][j]
            n_vtf += self.nJf[j] * q_f_dot[j]
            self.b_q[j] = -self.K_F * q_f[j] - self.R_F * q_f_dot[j]
        # A turning normal: d(P v_tf)/dt also holds n_dot (n . v_tf) + n (n_dot . v_tf).
        for r in range(d):
            v_tf = 0.0
            for j in range(nf):
                v_tf += self.Jf[r][j] * q_f_dot[j]
            nd_vtf += self.n_dot[r] * v_tf
        for r in range(d):
            self.e[r] = v_ref[r] - Am_v[r] - g1 * self.n[r] * n_vtf
            turning = g1 * (self.n_dot[r] * n_vtf + self.n[r] * nd_vtf)
            self.b_u[r] = (self.M_c * (a_ref[r] - Am_dv[r] - g1 * self.n[r] * n_drift - turning)
                           + self.R_c * self.e[r] + self.K_c * z[r])

    cdef double _space_lever(self, const double* q_f, const double* q_f_dot, const double* pos,
                             const double* vel, const double* vel_base, const double* base,
                             const double* Rb) noexcept nogil:
        """In space: ``J_f = [I | -[rho_f]x]`` into ``Jf`` (module docstring); returns
        ``n . J_f_dot q_f_dot``."""
        cdef double Rf[9]
        cdef double rho[3]
        cdef double w[3]
        cdef double rho_b[3]
        cdef double w_b[3]
        cdef double rho_f[3]
        cdef double w_f[3]
        cdef double om[3]
        cdef double a[3]
        cdef double b[3]
        cdef int r, c
        rv_matrix(q_f + 3, Rf)
        for r in range(3):
            rho[r], w[r], om[r] = pos[r] - base[r], vel[r] - vel_base[r], q_f_dot[3 + r]
        for r in range(3):  # R_b^T rho and R_b^T w, then R_f of them
            rho_b[r] = Rb[r] * rho[0] + Rb[3 + r] * rho[1] + Rb[6 + r] * rho[2]
            w_b[r] = Rb[r] * w[0] + Rb[3 + r] * w[1] + Rb[6 + r] * w[2]
        for r in range(3):
            rho_f[r] = Rf[3 * r] * rho_b[0] + Rf[3 * r + 1] * rho_b[1] + Rf[3 * r + 2] * rho_b[2]
            w_f[r] = Rf[3 * r] * w_b[0] + Rf[3 * r + 1] * w_b[1] + Rf[3 * r + 2] * w_b[2]
        for r in range(3):
            for c in range(6):
                self.Jf[r][c] = 1.0 if c == r else 0.0
        # -[rho_f]x in the rotation's columns
        self.Jf[0][4], self.Jf[0][5] = rho_f[2], -rho_f[1]
        self.Jf[1][3], self.Jf[1][5] = -rho_f[2], rho_f[0]
        self.Jf[2][3], self.Jf[2][4] = rho_f[1], -rho_f[0]
        _cross(om, rho_f, a)           # omega_f x rho_f
        for r in range(3):
            a[r] += w_f[r]             # rho_f's rate: omega_f x rho_f + R_f R_b^T w
        _cross(om, a, b)
        return self.n[0] * b[0] + self.n[1] * b[1] + self.n[2] * b[2]

    cdef void foundation_rate(self, const double* x, double* dx) noexcept nogil:
        """The foundation pose's rate into ``dx`` (``nf`` entries): its velocity; in space its
        rotation vector's ``J_l(theta_f)^-1 omega_f`` (module docstring)."""
        cdef int j, nf = self.nf
        cdef const double* q_f = x + self.offset
        cdef double minus[3]
        for j in range(nf):
            dx[j] = q_f[nf + j]
        if self.d == 3:
            minus[0], minus[1], minus[2] = -q_f[3], -q_f[4], -q_f[5]
            rv_rate(minus, q_f + nf + 3, dx + 3)

    cdef void energy(self, const double* x, const double* nu, const double* vel,
                     const double* vel_base, const double* Am_v, const double* v_ref,
                     double gamma, double gamma_dot, double v_corr_dot, double a_corr,
                     double* dx, double* stored) noexcept nogil:
        """The arm's books after :meth:`prepare` and the solve: their rates into ``dx`` (W), its
        stored energies into ``stored`` (J): ``M_c |e|^2 / 2 + K_c |z|^2 / 2``, the foundation's
        kinetic ``q_f_dot^T M_F q_f_dot / 2`` and potential ``K_F |q_f|^2 / 2``.

        ``nu = -mu u``. With ``e`` depending on ``gamma`` and on ``v_ref``, whose correction by
        the force-limit law has the true rate ``v_corr_dot`` (the closed loop used ``a_corr``),
        ``d(M_c |e|^2 / 2)/dt = e . (u - R_c e - K_c z) + M_c e . (gamma_dot P v_tf +
        (v_corr_dot - a_corr) n)``: the last term is the law's injection.
        """
        cdef int nf = self.nf, d = self.d, r, j, b = self.books
        cdef const double* q_f_dot = x + self.offset + nf
        cdef double u, n_vtf = 0.0, n_e = 0.0, act = 0.0, ref = 0.0, meas = 0.0, drive = 0.0
        cdef double feedback = 0.0
        cdef double v_tf, e2 = 0.0, diss_f = 0.0
        for j in range(nf):
            n_vtf += self.nJf[j] * q_f_dot[j]
            diss_f += self.R_F * q_f_dot[j] * q_f_dot[j]
        for r in range(d):
            u = -nu[r] / self.mu
            v_tf = 0.0
            for j in range(nf):
                v_tf += self.Jf[r][j] * q_f_dot[j]
            act += -nu[r] * (vel[r] - vel_base[r])
            ref += u * v_ref[r]
            meas += u * Am_v[r]
            drive += self.beta * u * v_tf
            feedback += (1.0 - gamma) * u * self.n[r] * n_vtf
            n_e += self.n[r] * self.e[r]
            e2 += self.e[r] * self.e[r]
        dx[b], dx[b + 1], dx[b + 2], dx[b + 3], dx[b + 4] = act, ref, meas, drive, feedback
        dx[b + 5] = self.M_c * n_e * (gamma_dot * n_vtf + v_corr_dot - a_corr)
        dx[b + 6], dx[b + 7] = self.R_c * e2, diss_f
        self.stored_energy(x, stored)

    cdef void stored_energy(self, const double* x, double* stored) noexcept nogil:
        """The arm's stored energies after :meth:`prepare` (J), a function of the state alone:
        ``M_c |e|^2 / 2 + K_c |z|^2 / 2``, the foundation's kinetic ``q_f_dot^T M_F q_f_dot / 2``
        and potential ``K_F |q_f|^2 / 2``."""
        cdef int nf = self.nf, d = self.d, r, j
        cdef const double* q_f = x + self.offset
        cdef const double* q_f_dot = x + self.offset + nf
        cdef const double* z = x + self.offset + 2 * nf
        cdef double e2 = 0.0, z2 = 0.0, kin = 0.0, pot = 0.0
        for j in range(nf):
            kin += 0.5 * self.MF[j] * q_f_dot[j] * q_f_dot[j]
            pot += 0.5 * self.K_F * q_f[j] * q_f[j]
        for r in range(d):
            e2 += self.e[r] * self.e[r]
            z2 += z[r] * z[r]
        stored[0] = 0.5 * self.M_c * e2 + 0.5 * self.K_c * z2
        stored[1], stored[2] = kin, pot
