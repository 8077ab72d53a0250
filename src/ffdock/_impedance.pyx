# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The impedance controller, the virtual foundation and the closed loop, compiled.

The one text of readings, section 3; :mod:`ffdock.impedance` exposes it and the docking
system's right-hand side (:mod:`ffdock._system`) runs it. Each arm's controller and
foundation (:class:`ImpedanceArm`, below) is :mod:`ffdock._arm`. Each arm's force sensor and the
force-limit laws that set its gain are :mod:`ffdock._limits`; the transposed-Jacobian
controller, another :class:`ControlLoop`, is :mod:`ffdock._transpose`.

Per arm ``k`` (:class:`ImpedanceArm`), in the world frame and task dimension ``d``:

- measured tip velocity ``v_m = A_m v = J_theta theta_dot + alpha J_base v_base``;
- velocity error ``e = v_ref - v_m - (1 - gamma) P v_tf``, ``v_tf = J_f q_f_dot`` the
  tip velocity of the foundation's motion with the arm locked (Eqs 12-13),
  ``P = n n^T`` the projector on the grasp normal ``n``;
- effort ``u = M_c e_dot + R_c e + K_c z``, ``z_dot = e``;
- joint torques ``tau = J_theta^T (mu u)``, the base unactuated;
- foundation ``M_F q_f_ddot + R_F q_f_dot + K_F q_f = beta J_f^T u``.

In the plane ``J_f = [[1, 0, -rho_y], [0, 1, rho_x]]``, with the lever ``rho``
from the base's centre of mass to the tip turned by ``phi_f - phi`` (the arm as
if mounted on the foundation); the lever turns with ``phi_f`` and with the
joints' share ``w`` of the tip's velocity, so ``J_f_dot q_f_dot = -phi_f_dot^2 rho
+ phi_f_dot (-w_y, w_x)`` (``w`` turned likewise). In one DOF ``J_f = 1``.

In space (``d = 3``, an arm of three translations on a free-flying base) the foundation
is a rigid body of six DOF: its position and rotation vector ``theta_f`` (``R_f =
exp([theta_f]x)``, world), its velocity and its angular velocity ``omega_f`` (world), so that
``theta_f_dot = J_l(theta_f)^-1 omega_f`` (:mod:`ffdock._rotation`; ``J_l(theta) =
J_r(-theta)``) and its mass ``diag(M_f, M_f, M_f, I_f, I_f, I_f)`` (an isotropic inertia has
no gyroscopic torque). The lever is ``rho_f = R_f R_b^T rho``, ``J_f = [I | -[rho_f]x]``, and
``J_f_dot q_f_dot = omega_f x (omega_f x rho_f) + omega_f x (R_f R_b^T w)``: the plane's
form, of which it is the case ``theta_f = (0, 0, phi_f)``, ``R_b = R(phi)``. The spring
``K_F theta_f`` does the work ``K_F theta_f . omega_f`` (``J_l^-T theta = theta``), so the
foundation's books keep their form.

The closed loop (:class:`LoopKernel`)
-------------------------------------
``M_c e_dot`` holds accelerations, so the robot's, the foundations' and the
efforts' equations are solved together (``gamma`` held: its rate is neglected
there, readings, section 3). With ``nu_k = -mu u_k``:

- robot: ``M v_dot + S nu = -h + J^T f + tau_ext``, ``S = [0; J_theta^T]``, ``tau_ext``
  the generalised forces other parts put on the robot (a momentum wheel's motor,
  :class:`ffdock._system.AttitudeBlock`; zero without them);
- foundation ``k``: ``M_F q_f_ddot + C_k nu_k = b_q,k = -K_F q_f - R_F q_f_dot``,
  ``C_k = (beta / mu) J_f,k^T``;
- effort ``k``: ``E_k v_dot + D_k q_f_ddot - nu_k / mu = b_u,k``, ``E_k = M_c A_m,k``,
  ``D_k = M_c (1 - gamma_k) P_k J_f,k``, ``b_u,k = M_c (a_ref - A_m_dot v - (1 - gamma)
  P J_f_dot q_f_dot) + R_c e + K_c z``.

The robot's rows are eliminated by a Cholesky factorisation of ``M``
(``v_dot = a_0 - G nu`` with ``[a_0 | G] = M^-1 [-h + J^T f | S]``) and the
diagonal ``M_F`` rows by hand, which leaves one ``(n_arms d)``-square system:

    ``(E G + blockdiag(D_k M_F^-1 C_k + I / mu)) nu = E a_0 + D M_F^-1 b_q - b_u``

(``nv^3 / 3`` flops for the factorisation rather than ``2 (nv + n_arms (nf + d))^3 / 3``
for the whole system by LU). LAPACK is SciPy's (``scipy.linalg.cython_lapack``),
column-major. Pinocchio's live views (``M``, ``nle``, the base's and the tips' translations)
are read through memoryviews acquired once; the tips' Jacobians, new arrays at every pass,
through the buffer protocol (:func:`_copy_rows`), which costs a tenth of a memoryview's
acquisition.
"""

from cpython.buffer cimport PyBUF_RECORDS_RO, PyBuffer_Release, PyObject_GetBuffer
from cpython.mem cimport PyMem_Free, PyMem_Malloc
from libc.math cimport cos, sin
from scipy.linalg.cython_lapack cimport dgesv, dpotrf, dpotrs

from ffdock._arm cimport ImpedanceArm
from ffdock._rotation cimport rv_heading, rv_matrix, rv_rate

import numpy as np


# --------------------------------------------------------------------------- the closed loop


cdef bint float64_entries(const Py_buffer* view) noexcept:
    """Whether a buffer's entries are float64 (format ``d``, native or little-endian)."""
    cdef const char* f = view.format
    if f == NULL:  # no format asked for: bytes
        return False
    if f[0] in b"@=<":
        f += 1
    return view.itemsize == 8 and f[0] == b"d" and f[1] == 0


cdef int _copy_rows(object a, int rows, int cols, double* dest, int dest_stride) except -1:
    """Copy the first ``rows`` rows of the 2-D float64 array ``a`` (at least ``rows`` x exactly
    ``cols``, any strides: Pinocchio's are column-major) into ``dest`` (row ``r`` at
    ``dest + r dest_stride``), through the buffer protocol."""
    cdef Py_buffer view
    cdef int r, j
    cdef const char* base
    PyObject_GetBuffer(a, &view, PyBUF_RECORDS_RO)
    try:
        if view.ndim != 2:
            raise ValueError(f"LoopKernel: a Jacobian has {view.ndim} dimensions, expected 2")
        if not float64_entries(&view):
            raise ValueError(f"LoopKernel: a Jacobian's entries are {view.format.decode()!r}, "
                             "expected float64 ('d')")
        if view.shape[0] < rows or view.shape[1] != cols:
            raise ValueError(f"LoopKernel: a Jacobian is {view.shape[0]} x {view.shape[1]}, "
                             f"expected (>= {rows}) x {cols}")
        base = <const char*>view.buf
        for r in range(rows):
            for j in range(cols):
                dest[r * dest_stride + j] = (<const double*>(
                    base + r * view.strides[0] + j * view.strides[1]))[0]
    finally:
        PyBuffer_Release(&view)
    return 0


cdef class ControlLoop:
    """The robot and its arms' controllers, one evaluation after a Pinocchio pass.

    What every controller law shares: built from the live views of a Pinocchio data
    (``data.M``, ``data.nle``, the base's and the tips' translations), which Pinocchio
    overwrites in place, :meth:`kinematics` reads the tips' Jacobians of a pass and
    :meth:`factor` the mass matrix; each law (a subclass) then solves for the robot's and
    its arms' blocks of the state derivative (:meth:`solve`), and writes its energy books
    (:meth:`energy`) and stored energies (:meth:`stored`).

    Parameters
    ----------
    nv, nb : int
        Robot velocity size and root (base) velocity size.
    planar : bool
        Planar root ``(x, y, phi)`` (else a prismatic one, or with ``nb = 6`` a free-flying
        one, ``(x, y, z, theta)``: its rotation vector, :mod:`ffdock._rotation`).
    M, nle : array_like
        Views of ``data.M`` (its upper triangle is read) and ``data.nle``.
    base : array_like
        View of the base's translation (``data.oMi[1].translation``).
    tips : list of array_like
        Views of the tips' translations (``data.oMf[f].translation``), in arm order.
    arms : tuple
        One compiled controller per tip, each with its task dimension ``d``.
    alphas : sequence of float
        Per arm, the weight of the base's columns in the measured velocity ``A_m v`` (Eq 1).

    ``tau_ext`` (nv) holds the generalised forces that other parts put on the robot (a
    momentum wheel's motor on its joint), added to the robot's rows of every law; zero
    unless the docking system binds it to its signal ``robot.torque``.
    """

    def __init__(self, *, int nv, int nb, bint planar, M, nle, base, list tips, tuple arms,
                 alphas):
        name = type(self).__name__
        self.nv, self.nb, self.planar, self.n_arms = nv, nb, planar, len(arms)
        self.floating = nb == 6
        self.M, self.nle, self.base, self.tips, self.arms = M, nle, base, tips, arms
        if not arms or len(tips) != len(arms) or len(alphas) != len(arms):
            raise ValueError(f"{name}: expected one tip and one alpha per arm, at least one arm")
        cdef const double[:] p
        cdef int k
        self._tip_views = []  # each tip's view acquired once; Pinocchio writes in place
        self._tip_at = <const double**>PyMem_Malloc(len(tips) * sizeof(double*))
        self._tip_step = <Py_ssize_t*>PyMem_Malloc(len(tips) * sizeof(Py_ssize_t))
        if self._tip_at == NULL or self._tip_step == NULL:
            raise MemoryError()
        for k, tip in enumerate(tips):
            p = tip
            self._tip_views.append(p)
            self._tip_at[k], self._tip_step[k] = &p[0], p.strides[0] // sizeof(double)
        self.d = arms[0].d
        if any(a.d != self.d for a in arms):
            raise ValueError(f"{name}: every arm must have the same task dimension")
        self.n_u = self.n_arms * self.d
        # The loops below do not check bounds: check the sizes once, here and in kinematics().
        if (self.M.shape[0] != nv or self.M.shape[1] != nv or self.nle.shape[0] != nv
                or self.base.shape[0] < self.d or not 0 <= nb <= nv
                or any(np.shape(tip)[0] < self.d for tip in tips)):
            raise ValueError(f"{name}: inconsistent sizes of M, nle, base or the tips")
        n_u = self.n_u
        self.alphas = np.array(alphas, dtype=float)
        self.J = np.zeros((n_u, nv))
        self.Jd = np.zeros((n_u, nv))
        self.L = np.zeros((nv, nv), order="F")
        self.pos, self.vel, self.vel_base = np.zeros(n_u), np.zeros(n_u), np.zeros(n_u)
        self.Am_v, self.Am_dv = np.zeros(n_u), np.zeros(n_u)
        self.normals, self.normal_dots = np.zeros(n_u), np.zeros(n_u)
        self.tau = np.zeros(nv)
        self._tau = self.tau
        self.tau_ext = np.zeros(nv)

    def __dealloc__(self):
        PyMem_Free(self._tip_at)
        PyMem_Free(self._tip_step)

    cdef int factor(self) except -1:
        """The Cholesky factor of the mass matrix into ``L`` (lower, column-major)."""
        cdef int nv = self.nv, i, j, info = 0
        cdef char lower = b"L"
        cdef double[::1, :] L = self.L
        # Pinocchio's algorithms write the upper triangle of M; LAPACK reads L's lower one.
        for j in range(nv):
            for i in range(j, nv):
                L[i, j] = self.M[j, i]
        dpotrf(&lower, &nv, &L[0, 0], &nv, &info)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"mass matrix not positive definite (LAPACK dpotrf info {info})")
        return 0

    cdef double heading(self, const double[::1] x) noexcept:
        """The base's angle in the x-y plane of the state ``x``: the planar root's ``phi``; a
        free-flying root's heading (:func:`ffdock._rotation.heading`); 0 for a prismatic one."""
        if self.floating:
            return rv_heading(&x[3])
        return x[2] if self.planar else 0.0

    cdef const double* base_rotation(self, const double[::1] x) noexcept:
        """A free-flying base's rotation (row-major 3 x 3) in the state ``x``, in ``Rb``; NULL
        for another root (only an arm in space, ``d = 3``, which needs a free flyer, reads it)."""
        if not self.floating:
            return NULL
        rv_matrix(&x[3], self.Rb)
        return self.Rb

    cdef void configuration_rate(self, const double[::1] x, double[::1] dx) noexcept:
        """The configuration's rate into ``dx[:nv]``: the planar root's position turns its
        base-frame velocity into the world; a free-flying root's too, and its rotation
        vector's rate is ``J_r^-1 omega`` (:mod:`ffdock._rotation`); every other coordinate's
        rate is its velocity."""
        cdef int i, j = 0, nv = self.nv
        cdef double phi
        cdef double R[9]
        if self.planar:
            phi = x[2]
            dx[0] = cos(phi) * x[nv] - sin(phi) * x[nv + 1]
            dx[1] = sin(phi) * x[nv] + cos(phi) * x[nv + 1]
            j = 2
        elif self.floating:
            rv_matrix(&x[3], R)
            for i in range(3):
                dx[i] = R[3 * i] * x[nv] + R[3 * i + 1] * x[nv + 1] + R[3 * i + 2] * x[nv + 2]
            rv_rate(&x[3], &x[nv + 3], &dx[3])
            j = 6
        while j < nv:
            dx[j] = x[nv + j]
            j += 1

    cdef int solve(self, double t, const double[::1] x, const double* v_ref, const double* a_ref,
                   const double* gammas, const double* forces, double[::1] dx) except -1:
        # Each controller law solves its own loop; the base class holds what they share.
        raise NotImplementedError(f"{type(self).__name__} does not solve: use a controller law")

    cdef void energy(self, const double[::1] x, const double* v_ref, const double* gammas,
                     const double* gamma_dots, const double* v_corr_dots, const double* a_corrs,
                     double[::1] dx, double* stored, const int* stored_offsets) noexcept:
        pass

    cdef void stored(self, const double[::1] x, const double* v_ref, const double* gammas,
                     double* stored, const int* stored_offsets) noexcept:
        pass

    cdef int tip_positions(self) except -1:
        """Copy the tips' positions from Pinocchio's data into ``pos``."""
        cdef int k, r
        for k in range(self.n_arms):
            for r in range(self.d):
                self.pos[self.d * k + r] = self._tip_at[k][r * self._tip_step[k]]
        return 0

    cdef int kinematics(self, const double[::1] x, tuple jacobians) except -1:
        """The tips' positions, velocities ``J v``, ``J_base v_base``, ``A_m v`` and ``A_m_dot v``.

        ``jacobians``: the tips' Jacobians, then their time variations, (>= d, nv) each,
        LOCAL_WORLD_ALIGNED, from the Pinocchio pass at ``x``. Without the time variations
        (``n_arms`` Jacobians: an observation, no solve follows), ``A_m_dot v`` is zero.
        """
        cdef int nv = self.nv, nb = self.nb, d = self.d, k, r, i, j
        cdef double s, sb, sd, sdb, vj, g1, Jij, dJij
        cdef bint rates = len(jacobians) == 2 * self.n_arms
        if x.shape[0] < 2 * nv or not (rates or len(jacobians) == self.n_arms):
            raise ValueError(f"LoopKernel: x has {x.shape[0]} entries (expected >= {2 * nv}) "
                             f"and {len(jacobians)} Jacobians (expected {2 * self.n_arms}, or "
                             f"{self.n_arms} without their time variations)")
        self.tip_positions()
        if not rates:
            self.Jd[:, :] = 0.0
        for k in range(self.n_arms):
            _copy_rows(jacobians[k], d, nv, &self.J[d * k, 0], nv)
            if rates:
                _copy_rows(jacobians[self.n_arms + k], d, nv, &self.Jd[d * k, 0], nv)
            g1 = 1.0 - self.alphas[k]
            for r in range(d):
                i = d * k + r
                s = sb = sd = sdb = 0.0
                for j in range(nv):
                    vj = x[nv + j]
                    Jij, dJij = self.J[i, j], self.Jd[i, j]
                    s += Jij * vj
                    if rates:
                        sd += dJij * vj
                    if j < nb:
                        sb += Jij * vj
                        if rates:
                            sdb += dJij * vj
                self.vel[i], self.vel_base[i] = s, sb
                self.Am_v[i], self.Am_dv[i] = s - g1 * sb, sd - g1 * sdb
        return 0

    cdef void tip_accelerations(self, const double[::1] x, const double[::1] dx,
                                double* out) noexcept:
        """The tips' accelerations ``J v_dot + J_dot v`` (n_arms d) after :meth:`solve`."""
        cdef int i, j, nv = self.nv
        cdef double s
        for i in range(self.n_u):
            s = 0.0
            for j in range(nv):
                s += self.J[i, j] * dx[nv + j] + self.Jd[i, j] * x[nv + j]
            out[i] = s

    # ------------------------------------------------------------------ from Python

    def tip_state(self, x, tuple jacobians):
        """Tip positions and velocities ``(n_arms, d)`` each, from a Pinocchio pass at ``x``."""
        cdef double[::1] xs = np.ascontiguousarray(x, dtype=float)
        self.kinematics(xs, jacobians)
        shape = (self.n_arms, self.d)
        pos, vel = np.asarray(self.pos).reshape(shape), np.asarray(self.vel).reshape(shape)
        return pos.copy(), vel.copy()


cdef class LoopKernel(ControlLoop):
    """The robot and its arms' impedance controllers (law ``"paper"``), one evaluation.

    :meth:`solve` gives the robot's and the arms' blocks of the state derivative after
    :meth:`ControlLoop.kinematics`: the robot's rows eliminated through the mass matrix's
    factor, then one ``(n_arms d)``-square system for the efforts.

    Parameters
    ----------
    nv, nb, planar, M, nle, base, tips
        As :class:`ControlLoop`'s.
    arms : tuple of ImpedanceArm
        One per tip.
    """

    def __init__(self, *, int nv, int nb, bint planar, M, nle, base, list tips, tuple arms):
        for a in arms:
            <ImpedanceArm?>a
        super().__init__(nv=nv, nb=nb, planar=planar, M=M, nle=nle, base=base, tips=tips,
                         arms=arms, alphas=[(<ImpedanceArm>a).alpha for a in arms])
        cdef int k, r
        for k in range(self.n_arms):  # the arms' fixed normals, until a path turns them
            for r in range(self.d):
                self.normals[self.d * k + r] = (<ImpedanceArm>arms[k]).n[r]
        self.B = np.zeros((nv, 1 + self.n_u), order="F")
        self.H = np.zeros((self.n_u, self.n_u), order="F")
        self.nu = np.zeros(self.n_u)
        self.piv = np.zeros(self.n_u, dtype=np.intc)

    cdef int solve(self, double t, const double[::1] x, const double* v_ref, const double* a_ref,
                   const double* gammas, const double* forces, double[::1] dx) except -1:
        """The robot's and the arms' blocks of ``dx`` after :meth:`kinematics` (module docstring).

        ``v_ref``, ``a_ref`` and ``forces`` (on the tips) are ``(n_arms d)`` arrays, world.
        """
        cdef int nv = self.nv, nb = self.nb, d = self.d, n_u = self.n_u, nrhs = 1 + n_u
        cdef int i, j, k, r, c, cc, off, info = 0, one = 1
        cdef char lower = b"L"
        cdef double s, d_k, n_M_bq, phi = self.heading(x)
        cdef const double* Rb = self.base_rotation(x)
        cdef double n_M_C[3]
        cdef double[::1, :] L = self.L, B = self.B, H = self.H
        cdef double[::1] nu = self.nu
        cdef ImpedanceArm arm
        cdef double base[3]
        # The robot's rows: [a_0 | G] = M^-1 [-h + J^T f | S], S = [0; J_theta^T].
        self.factor()
        for j in range(nv):
            s = -self.nle[j]
            for r in range(n_u):
                s += self.J[r, j] * forces[r]
                B[j, 1 + r] = self.J[r, j] if j >= nb else 0.0
            B[j, 0] = s + self.tau_ext[j]
        dpotrs(&lower, &nv, &nrhs, &L[0, 0], &nv, &B[0, 0], &nv, &info)
        if info != 0:  # only for an illegal argument
            raise RuntimeError(f"LAPACK dpotrs info {info}")
        for r in range(3):
            base[r] = self.base[r] if r < d else 0.0
        # Per arm, the foundation's and the effort's rows, then the efforts' system for nu:
        # E G + blockdiag(D_k M_F^-1 C_k + I / mu), column-major.
        for k in range(self.n_arms):
            arm = <ImpedanceArm>self.arms[k]
            i = d * k
            arm.turn(&self.normals[i], &self.normal_dots[i])
            arm.prepare(&x[0], &self.pos[i], &self.vel[i], &self.vel_base[i], &self.Am_v[i],
                        &self.Am_dv[i], base, phi, Rb, &v_ref[i], &a_ref[i], gammas[k])
            # n^T J_f M_F^-1 of b_q and of C_k = (beta / mu) J_f^T, shared by the arm's rows
            n_M_bq = 0.0
            for j in range(arm.nf):
                n_M_bq += arm.nJf[j] / arm.MF[j] * arm.b_q[j]
            for cc in range(d):
                n_M_C[cc] = 0.0
                for j in range(arm.nf):
                    n_M_C[cc] += arm.nJf[j] / arm.MF[j] * (arm.beta / arm.mu) * arm.Jf[cc][j]
            for r in range(d):
                i = d * k + r
                d_k = arm.M_c * (1.0 - gammas[k]) * arm.n[r]   # D_k's row factor
                nu[i] = d_k * n_M_bq - arm.b_u[r]
                for c in range(1 + n_u):
                    s = 0.0
                    for j in range(nv):
                        s += self.J[i, j] * (arm.M_c * (arm.alpha if j < nb else 1.0)) * B[j, c]
                    if c == 0:
                        nu[i] += s       # E a_0
                    else:
                        H[i, c - 1] = s
                for cc in range(d):
                    H[i, d * k + cc] += d_k * n_M_C[cc]
                H[i, i] += 1.0 / arm.mu
        dgesv(&n_u, &one, &H[0, 0], &n_u, &self.piv[0], &nu[0], &n_u, &info)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular closed-loop system (LAPACK dgesv info {info})")
        # The derivative: configuration rate, v_dot = a_0 - G nu, then per arm q_f_dot,
        # q_f_ddot and e; the generalised actuator force -S nu = J_theta^T (mu u).
        self.configuration_rate(x, dx)
        for j in range(nv):
            s = B[j, 0]
            self._tau[j] = 0.0
            for c in range(n_u):
                s -= B[j, 1 + c] * nu[c]
                if j >= nb:
                    self._tau[j] -= self.J[c, j] * nu[c]
            dx[nv + j] = s
        for k in range(self.n_arms):
            arm = <ImpedanceArm>self.arms[k]
            off = arm.offset
            arm.foundation_rate(&x[0], &dx[off])
            for j in range(arm.nf):
                s = arm.b_q[j]
                for cc in range(d):
                    s -= (arm.beta / arm.mu) * arm.Jf[cc][j] * nu[d * k + cc]
                dx[off + arm.nf + j] = s / arm.MF[j]
            for r in range(d):
                dx[off + 2 * arm.nf + r] = arm.e[r]
        return 0

    cdef void energy(self, const double[::1] x, const double* v_ref, const double* gammas,
                     const double* gamma_dots, const double* v_corr_dots, const double* a_corrs,
                     double[::1] dx, double* stored, const int* stored_offsets) noexcept:
        """Every arm's books after :meth:`solve` (:meth:`ImpedanceArm.energy`); arm ``k``'s stored
        energies go to ``stored + stored_offsets[k]``."""
        cdef int k, i
        cdef ImpedanceArm arm
        for k in range(self.n_arms):
            arm = <ImpedanceArm>self.arms[k]
            i = self.d * k
            arm.energy(&x[0], &self.nu[i], &self.vel[i], &self.vel_base[i], &self.Am_v[i],
                       &v_ref[i], gammas[k], gamma_dots[k], v_corr_dots[k], a_corrs[k], &dx[0],
                       stored + stored_offsets[k])

    cdef void stored(self, const double[::1] x, const double* v_ref, const double* gammas,
                     double* stored, const int* stored_offsets) noexcept:
        """Every arm's stored energies after :meth:`kinematics`, without the solve
        (:meth:`ImpedanceArm.stored_energy`); arm ``k``'s go to ``stored + stored_offsets[k]``."""
        cdef int k, i, r, d = self.d
        cdef double phi = self.heading(x)
        cdef const double* Rb = self.base_rotation(x)
        cdef ImpedanceArm arm
        cdef double base[3]
        for r in range(3):
            base[r] = self.base[r] if r < d else 0.0
        for k in range(self.n_arms):
            arm = <ImpedanceArm>self.arms[k]
            i = d * k
            # prepare() also forms the effort rows' right-hand side from a_ref, unused here
            arm.turn(&self.normals[i], &self.normal_dots[i])
            arm.prepare(&x[0], &self.pos[i], &self.vel[i], &self.vel_base[i], &self.Am_v[i],
                        &self.Am_dv[i], base, phi, Rb, &v_ref[i], &v_ref[i], gammas[k])
            arm.stored_energy(&x[0], stored + stored_offsets[k])

    # ------------------------------------------------------------------ from Python

    def derivative(self, x, tuple jacobians, v_ref, a_ref, gammas, forces, int size):
        """One evaluation from Python: ``(dx, u, e, tau, stored)``.

        ``x`` is a state of ``size`` entries (the robot's block first, each arm's at its
        offset); ``v_ref``, ``a_ref`` and ``forces`` are ``(n_arms, d)``, ``gammas``
        ``(n_arms,)``, held (their rates are zero). ``dx`` has ``size`` entries, the books'
        rates among them; those of other blocks are left at 0. ``stored`` is ``(n_arms,
        N_ARM_STORED)``, each arm's stored energies.
        """
        cdef double[::1] xs = np.ascontiguousarray(x, dtype=float)
        cdef double[::1] vr = np.ascontiguousarray(v_ref, dtype=float).reshape(-1)
        cdef double[::1] ar = np.ascontiguousarray(a_ref, dtype=float).reshape(-1)
        cdef double[::1] g = np.ascontiguousarray(gammas, dtype=float).reshape(-1)
        cdef double[::1] f = np.ascontiguousarray(forces, dtype=float).reshape(-1)
        cdef int k
        cdef ImpedanceArm arm
        if (xs.shape[0] != size or vr.shape[0] != self.n_u or ar.shape[0] != self.n_u
                or f.shape[0] != self.n_u or g.shape[0] != self.n_arms):
            raise ValueError(f"LoopKernel.derivative: expected x of {size}, references and "
                             f"forces of {self.n_arms} x {self.d}, {self.n_arms} gammas")
        for k in range(self.n_arms):
            arm = <ImpedanceArm>self.arms[k]
            if not 2 * self.nv <= arm.offset <= size - 2 * arm.nf - self.d - N_ARM_BOOKS:
                raise ValueError("LoopKernel.derivative: an arm's block lies outside x")
        dx = np.zeros(size)
        stored = np.zeros((self.n_arms, N_ARM_STORED))
        zeros = np.zeros(self.n_arms)
        offsets = np.arange(0, N_ARM_STORED * self.n_arms, N_ARM_STORED, dtype=np.intc)
        cdef double[::1] zs = zeros
        cdef double[:, ::1] st = stored
        cdef int[::1] offs = offsets
        self.kinematics(xs, jacobians)
        self.solve(0.0, xs, &vr[0], &ar[0], &g[0], &f[0], dx)
        self.energy(xs, &vr[0], &g[0], &zs[0], &zs[0], &zs[0], dx, &st[0, 0], &offs[0])
        shape = (self.n_arms, self.d)
        u = -np.asarray(self.nu).reshape(shape) / np.array(
            [(<ImpedanceArm>a).mu for a in self.arms])[:, None]
        e = np.array([[(<ImpedanceArm>a).e[r] for r in range(self.d)] for a in self.arms])
        return dx, u, e, self.tau.copy(), stored
