# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The base's attitude control, compiled (:mod:`ffdock.attitude` chooses the law by name): a
block of the docking system (:class:`ffdock._system.Block`) that drives a momentum wheel's
motor.
"""

import numpy as np

from ffdock._system cimport RATES, Block, Evaluation


cdef class AttitudeBlock(Block):
    """The base's attitude control through a momentum wheel (:mod:`ffdock.attitude`): the
    motor's torque on the rotor's joint, added to ``robot.torque`` (its reaction on the base
    is the robot's dynamics'), from the robot's state alone.

    With ``phi`` the base's angle, ``omega_r = phi_dot + theta_r_dot`` the rotor's absolute
    rate and ``h = J_r omega_r`` its momentum (``J_r`` about its spin axis), law 1
    (``"reaction_wheel"``) commands ``tau_c = K_p (phi - phi_0) + K_d phi_dot`` and applies

    - ``tau = 0`` in mode ``momentum_limited`` (1): the wheel holds its speed;
    - ``tau = tau_max sign(tau_c)`` in mode ``torque_limited`` (0);
    - ``tau = tau_c`` otherwise.

    Its guards: ``|tau_c| - tau_max`` (mode 0); ``|h| - h_max`` while mode 1 is off and
    ``sign(h) tau_c`` while it is on (off where the command turns to unload the wheel). Its
    state integrates the motor's power ``tau theta_r_dot`` (its work on the robot, J). Law 0
    (``"none"``) applies no torque, has no state and no guard: the rotor is free.

    Outputs: ``omega_r`` (rad/s), ``h`` (N m s), ``tau`` and ``tau_c`` (N m), the rotor's
    kinetic energy ``J_r omega_r^2 / 2`` (J, a share of the robot's, shown), the motor's power
    (W) and ``phi - phi_0`` (rad).

    Parameters
    ----------
    nv, joint : int
        The robot's velocity size and the rotor joint's velocity index.
    law : {0, 1}
        ``"none"``, ``"reaction_wheel"``.
    J_r, phi0, K_p, K_d, tau_max, h_max : float
        kg m^2, rad, N m/rad, N m s/rad, N m, N m s.
    """

    cdef readonly int nv, joint, law
    cdef readonly double J_r, phi0, K_p, K_d, tau_max, h_max

    def __init__(self, *, int nv, int joint, int law, double J_r, double phi0=0.0,
                 double K_p=0.0, double K_d=0.0, double tau_max=0.0, double h_max=0.0):
        if not (3 <= joint < nv and law in (0, 1) and J_r > 0.0):
            raise ValueError("AttitudeBlock: expected a joint after the planar root, law 0 or "
                             "1 and J_r > 0")
        self.nv, self.joint, self.law, self.J_r, self.phi0 = nv, joint, law, J_r, phi0
        self.K_p, self.K_d, self.tau_max, self.h_max = K_p, K_d, tau_max, h_max

    @property
    def PORTS(self):
        return (("evaluate", "adds", "robot.torque", self.nv, False),)

    cdef double command(self, const double[::1] x) noexcept:
        """``tau_c`` (N m) of the state ``x``."""
        return self.K_p * (x[2] - self.phi0) + self.K_d * x[self.nv + 2]

    cdef int evaluate(self, Evaluation ev) except -1:
        cdef const double[::1] x = ev.x
        cdef int nv = self.nv
        cdef double rate = x[nv + self.joint]
        cdef double omega = x[nv + 2] + rate, h = self.J_r * omega, tau = 0.0, cmd = 0.0
        cdef double s = 1.0 if h >= 0.0 else -1.0
        cdef double* out = &ev.outputs[self.output]
        if self.law == 1:
            cmd = self.command(x)
            ev.guards[self.guard] = abs(cmd) - self.tau_max
            if ev.mode[self.mode + 1]:
                ev.guards[self.guard + 1] = s * cmd
            else:
                ev.guards[self.guard + 1] = abs(h) - self.h_max
            if ev.mode[self.mode + 1]:
                tau = 0.0
            elif ev.mode[self.mode]:
                tau = self.tau_max if cmd >= 0.0 else -self.tau_max
            else:
                tau = cmd
            ev.signals[self.at[0] + self.joint] += tau
            if ev.task == RATES:
                ev.dx[self.state] = tau * rate
        out[0], out[1], out[2], out[3] = omega, h, tau, cmd
        out[4], out[5], out[6] = 0.5 * self.J_r * omega * omega, tau * rate, x[2] - self.phi0
        return 0

    def torque(self, x, mode):
        """``(tau, tau_c)`` (N m) at the state ``x`` in the part's modes ``mode`` (2,)."""
        cdef double[::1] xs = np.ascontiguousarray(x, dtype=float)
        cdef double cmd = self.command(xs) if self.law == 1 else 0.0
        if self.law == 0 or mode[1]:
            return 0.0, cmd
        if mode[0]:
            return (self.tau_max if cmd >= 0.0 else -self.tau_max), cmd
        return cmd, cmd
