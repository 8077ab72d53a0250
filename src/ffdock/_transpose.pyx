# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The transposed-Jacobian task-space controller of every arm, compiled.

Law ``"jacobian_transpose"`` (:class:`ffdock.controllers.JacobianTransposeParams`).

A :class:`ffdock._impedance.ControlLoop` (the tips' kinematics and the mass matrix's
factor are its), with its own solve, books and stored energy; :mod:`ffdock.controllers`
exposes it.
"""

from scipy.linalg.cython_lapack cimport dpotrs

import numpy as np

from ffdock._impedance cimport ControlLoop


# ----------------------------------------------------------------------- the transposed Jacobian


cdef class TransposeArm:
    """One arm's transposed-Jacobian task-space law (:class:`TransposeLoop`).

    Its state block, at ``offset``: ``z = integral(v_ref - v) dt`` (``d``, m), the
    reference's lead on the tip, ``x_ref - x`` for a reference that starts at the tip;
    then its energy books (``N_TRANSPOSE_BOOKS``, J): its actuators' work on the robot
    (physical domain), the work in through the reference port ``F . v_ref``, out through
    the measurement port ``F . v``, and what ``K_d`` dissipates.

    Parameters
    ----------
    d : {1, 2, 3}
        Task dimension (3: an arm of three translations in space).
    offset : int
        Where the arm's state block starts in the state vector.
    K_p, K_d : float
        Task-space stiffness (N/m) and damping (N s/m) (>= 0 each; both 0: no effort, the
        law ``"none"``).
    """

    def __init__(self, *, int d, int offset, double K_p, double K_d):
        if d not in (1, 2, 3) or not (K_p >= 0.0 and K_d >= 0.0):
            raise ValueError(f"TransposeArm: d = {d}, K_p = {K_p}, K_d = {K_d}; expected d in "
                             "(1, 2, 3), K_p >= 0 and K_d >= 0")
        self.d, self.offset, self.books = d, offset, offset + d
        self.K_p, self.K_d = K_p, K_d


cdef class TransposeLoop(ControlLoop):
    """The robot and the transposed-Jacobian task-space law of every arm (law
    ``"jacobian_transpose"``), one evaluation.

    Each arm's joints take ``tau_k = J*_k^T F_k`` with the task-space force
    ``F_k = K_p (x_ref - x) + K_d (v_ref - v)``, ``x - x_ref`` and ``v`` the tip's
    measured position and velocity (``x_ref - x`` is the arm's state ``z``) and ``J*_k``
    the tip's Generalized Jacobian ``J_theta - J_b M_bb^-1 M_b,theta`` (Umetani and
    Yoshida; :func:`ffdock.dynamics.generalized_jacobian`). The torques are explicit, so
    the robot's accelerations are one solve with the mass matrix:
    ``M v_dot = -h + J^T f + [0; sum_k tau_k] + tau_ext`` (``tau_ext``: the generalised
    forces other parts put on the robot, :class:`ControlLoop`). No virtual foundation, no
    gain ``gamma``; a force-limit law may still correct ``v_ref`` (in ``z``'s rate).

    Parameters
    ----------
    nv, nb, planar, M, nle, base, tips
        As :class:`ControlLoop`'s.
    arms : tuple of TransposeArm
        One per tip.
    """

    def __init__(self, *, int nv, int nb, bint planar, M, nle, base, list tips, tuple arms):
        for a in arms:
            <TransposeArm?>a
        super().__init__(nv=nv, nb=nb, planar=planar, M=M, nle=nle, base=base, tips=tips,
                         arms=arms, alphas=[1.0] * len(arms))
        self.X = np.zeros((max(nb, 1), max(nv - nb, 1)), order="F")
        self.Jstar = np.zeros((self.n_u, max(nv - nb, 1)))
        self.F, self.b = np.zeros(self.n_u), np.zeros(nv)
        self.driven = np.ones(max(nv - nb, 1), dtype=np.intc)

    def generalized_jacobian(self):
        """The tips' Generalized Jacobian rows of the last :meth:`solve`, ``(n_arms d, nv - nb)``
        with respect to the joint rates (zero in the columns of joints that move no tip, a
        momentum wheel's: the law does not drive them)."""
        return np.asarray(self.Jstar)[:, : self.nv - self.nb].copy()

    cdef int solve(self, double t, const double[::1] x, const double* v_ref, const double* a_ref,
                   const double* gammas, const double* forces, double[::1] dx) except -1:
        """The robot's and the arms' blocks of ``dx`` after :meth:`kinematics`.

        ``v_ref`` and ``forces`` (on the tips) are ``(n_arms d)`` arrays, world; ``a_ref``
        and ``gammas`` are not read.
        """
        cdef int nv = self.nv, nb = self.nb, d = self.d, nj = self.nv - self.nb
        cdef int i, j, c, k, r, info = 0, one = 1
        cdef char lower = b"L"
        cdef double s
        cdef double[::1, :] L = self.L, X = self.X
        cdef double[::1] b = self.b
        cdef TransposeArm arm
        self.factor()
        # M = L L^T: the leading nb x nb block of L is the factor of M_bb, so that
        # X = M_bb^-1 M_b,theta is a solve with it (the base's rows of M).
        if nb > 0 and nj > 0:
            for j in range(nj):
                for i in range(nb):
                    X[i, j] = self.M[i, nb + j]
            dpotrs(&lower, &nb, &nj, &L[0, 0], &nv, &X[0, 0], &nb, &info)
            if info != 0:  # only for an illegal argument
                raise RuntimeError(f"LAPACK dpotrs info {info}")
        for j in range(nv):
            self._tau[j] = 0.0
        # A joint that moves no tip (a momentum wheel) is not the arms' to drive: its column
        # of J* is left at zero (its Jacobian column is zero for every tip, structurally).
        for j in range(nj):
            self.driven[j] = 0
            for i in range(self.n_u):
                if self.J[i, nb + j] != 0.0:
                    self.driven[j] = 1
                    break
        for k in range(self.n_arms):
            arm = <TransposeArm>self.arms[k]
            for r in range(d):
                i = d * k + r
                self.F[i] = (arm.K_p * x[arm.offset + r]
                             + arm.K_d * (v_ref[i] - self.vel[i]))
                for j in range(nj):
                    s = self.J[i, nb + j]
                    for c in range(nb):
                        s -= self.J[i, c] * X[c, j]
                    self.Jstar[i, j] = s if self.driven[j] else 0.0
                    self._tau[nb + j] += self.Jstar[i, j] * self.F[i]
                dx[arm.offset + r] = v_ref[i] - self.vel[i]
        for j in range(nv):
            s = -self.nle[j] + self._tau[j]
            for r in range(self.n_u):
                s += self.J[r, j] * forces[r]
            b[j] = s + self.tau_ext[j]
        dpotrs(&lower, &nv, &one, &L[0, 0], &nv, &b[0], &nv, &info)
        if info != 0:
            raise RuntimeError(f"LAPACK dpotrs info {info}")
        self.configuration_rate(x, dx)
        for j in range(nv):
            dx[nv + j] = b[j]
        return 0

    cdef void energy(self, const double[::1] x, const double* v_ref, const double* gammas,
                     const double* gamma_dots, const double* v_corr_dots, const double* a_corrs,
                     double[::1] dx, double* stored, const int* stored_offsets) noexcept:
        """Every arm's books after :meth:`solve`: the actuators' power ``F . (J* theta_dot)``,
        the reference port's ``F . v_ref``, the measurement port's ``F . v`` and the damper's
        ``K_d |v_ref - v|^2`` into ``dx`` (W); and the stored ``K_p |z|^2 / 2`` (J).

        With ``z_dot = v_ref - v``, ``d(K_p |z|^2 / 2)/dt = (F - K_d z_dot) . (v_ref - v)``:
        the reference port's power less the measurement port's less the damper's.
        """
        cdef int k, r, j, i, nb = self.nb, nj = self.nv - self.nb
        cdef double act, ref, meas, diss, e
        cdef TransposeArm arm
        for k in range(self.n_arms):
            arm = <TransposeArm>self.arms[k]
            act = ref = meas = diss = 0.0
            for r in range(self.d):
                i = self.d * k + r
                e = v_ref[i] - self.vel[i]
                for j in range(nj):
                    act += self.F[i] * self.Jstar[i, j] * x[self.nv + nb + j]
                ref += self.F[i] * v_ref[i]
                meas += self.F[i] * self.vel[i]
                diss += arm.K_d * e * e
            dx[arm.books], dx[arm.books + 1] = act, ref
            dx[arm.books + 2], dx[arm.books + 3] = meas, diss
        self.stored(x, v_ref, gammas, stored, stored_offsets)

    cdef void stored(self, const double[::1] x, const double* v_ref, const double* gammas,
                     double* stored, const int* stored_offsets) noexcept:
        """Every arm's stored energy ``K_p |z|^2 / 2`` (J), a function of the state."""
        cdef int k, r
        cdef double z2
        cdef TransposeArm arm
        for k in range(self.n_arms):
            arm = <TransposeArm>self.arms[k]
            z2 = 0.0
            for r in range(self.d):
                z2 += x[arm.offset + r] * x[arm.offset + r]
            stored[stored_offsets[k]] = 0.5 * arm.K_p * z2
