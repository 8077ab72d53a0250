# cython: language_level=3
"""Declarations of :mod:`ffdock._system`: the interface of a compiled part, for users' own parts."""

from ffdock._impedance cimport ControlLoop

cdef enum:
    # What an evaluation computes (Evaluation.task).
    RATES = 0       # the state's rates and the energy books' (the right-hand side)
    SAMPLE = 1      # every output, the controllers' stored energies included; no rates
    GUARDS = 2      # the guards and the outputs of a kinematics-only pass (the solver's events)

cdef class Evaluation:
    # One evaluation of the docking system, which every block reads and writes.
    cdef public double t
    cdef public int task
    cdef const double[::1] x          # the whole state
    cdef const int[::1] mode          # the whole mode vector (mode[0]: the phase)
    cdef double[::1] dx               # the state's rates (task RATES only)
    cdef double[::1] signals          # the signals the blocks exchange (Block.PORTS)
    cdef double[::1] guards
    cdef double[::1] outputs
    # the robot's Pinocchio pass: its Jacobians (RATES, SAMPLE) or the tips' velocities (GUARDS)
    cdef object external

cdef class Block:
    # A compiled part of the docking system: it owns blocks of the state, of the modes, of the
    # guard values and of the outputs, starting at these indices, and reads and writes the
    # signals its class declares in PORTS at their offsets, by the signals' names (bind):
    # a block resolves them once, in _bound, into its own fields.
    cdef readonly int arm, state, mode, guard, output
    cdef readonly dict offsets
    cdef int publish(self, Evaluation ev) except -1
    cdef int evaluate(self, Evaluation ev) except -1
    cdef int account(self, Evaluation ev) except -1

cdef class ContactPorts(Block):
    # A contact's ports (the plane's ContactBlock, ffdock._contact3.ContactBlock3 in space):
    # their offsets, resolved by the signals' names in _bound.
    cdef int tip_pos_at, tip_vel_at, object_state_at, force_at, normal_at, tip_acc_at
    cdef int object_acc_at, normal_rate_at

cdef class RobotBlock(Block):
    # The robot: its state and tips as signals, from the closed loop's kinematics.
    cdef readonly ControlLoop loop
    cdef int tip_pos_at, tip_vel_at, tip_acc_at, base_at, base_twist_at, joints_at, rates_at
    cdef void configuration(self, const double[::1] x, double[::1] q) noexcept
    cdef void _state(self, Evaluation ev) noexcept
