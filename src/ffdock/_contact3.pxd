# cython: language_level=3
"""Declarations of :mod:`ffdock._contact3`: a tip against a plane face of a rigid object in
space, for the other compiled modules and users' own parts."""

from ffdock._grasp cimport ContactLaw
from ffdock._system cimport ContactPorts

cdef struct Geometry3:
    # One tip against one plane face of the object, world frame (m, m/s).
    double n[3]             # the face's outward normal n = R n_b
    double t1[3]            # its tangents t_i = R t_ib: (t1, t2, n) right-handed
    double t2[3]
    double r[3]             # the tip relative to the object's centre
    double w[3]             # the tip's velocity relative to the material point under it
    double delta            # compression (c - tip) . n (negative: off the face)
    double delta_dot        # its rate, -w . n
    double face[2]          # the tip's coordinates in the face's plane, (tip - c) . t_i
    double face_dot[2]      # their rates, w . t_i

cdef struct Contact3Terms:
    # Every term of one contact; the outputs in the order of ContactBlock3.OUTPUTS.
    double f[3]             # force on the tip, N, world (the object receives the opposite)
    double normal           # normal (gripping) force F >= 0, N
    double tangential[2]    # pad force F_t in the face's plane, along (t1, t2), N
    double compression      # delta, m
    double compression_rate  # delta_dot, m/s
    double slip[2]          # the tip's offset s from the pad's anchor, along (t1, t2), m
    double switch           # the normal law's switch (ContactLaw.evaluate), N
    double potential        # energy stored in the gripper and the pad, J
    double dissipation      # power the normal law and the pad's damper dissipate, W (>= 0)
    double power            # power the bodies put into the contact, F delta_dot - F_t . s_dot, W
    double touch[2]         # the pad's anchor that puts s = 0 (where the tip touches), m
    double free_rate        # out of contact: the rate of the gripper's free compression, m/s
    double slip_velocity[2]  # the anchor's velocity on the face, along (t1, t2), m/s (0 sticking)
    double distance_rate    # the slip distance's rate, m/s
    double friction         # power the sliding dissipates, mu_k F |v|, W
    double guard_slip       # sticking: |F_t| - mu_s F; slipping: |q| - mu_k F (= R_p |v|), N

cdef class Face3:
    cdef double n_b[3]
    cdef double t1_b[3]
    cdef double t2_b[3]
    cdef double c_b[3]
    cdef void geometry(self, const double* tip, const double* tip_vel, const double* body,
                       Geometry3* g) noexcept nogil
    cdef double compression_acceleration(self, const Geometry3* g, const double* tip_acc,
                                         const double* body, const double* body_acc) noexcept nogil

cdef void contact_terms3(ContactLaw law, const Geometry3* g, bint active, bint slipping,
                         const double* anchor, double free, Contact3Terms* out) noexcept nogil

cdef class ContactBlock3(ContactPorts):
    cdef readonly Face3 face
    cdef readonly ContactLaw law
    cdef Geometry3 g                  # of the last evaluate(), which account() reads
    cdef Contact3Terms c
