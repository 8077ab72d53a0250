# cython: language_level=3
"""Declarations of :mod:`ffdock._grasp`, for the other compiled modules and users' own laws."""

cdef struct Geometry:
    # One tip against one face of the object, world frame (m, m/s).
    double nx, ny           # the face's outward normal n
    double tx, ty           # its tangent t = z x n
    double rx, ry           # the tip relative to the object's centre
    double wx, wy           # the tip's velocity relative to the object's centre
    double delta            # compression delta = offset - r . n (negative: off the face)
    double delta_dot        # its rate
    double slip             # tangential offset s of the tip from the pad's anchor
    double slip_dot         # its rate

cdef struct ContactTerms:
    # What a contact law gives for one Geometry; the field order is ffdock.grasp.CONTACT_OUTPUTS.
    double fx, fy           # force on the tip, N, world (the object receives the opposite)
    double normal           # normal (gripping) force F >= 0, N
    double tangential       # pad force F_t along t, N
    double compression      # delta, m
    double compression_rate  # delta_dot, m/s
    double slip             # s, m
    double switch           # in contact: > 0 while it holds; out of it: > 0 where it is made, N
    double potential        # energy stored in the gripper and the pad, J
    double dissipation      # power the contact dissipates, W (>= 0)
    double power            # power the bodies put into the contact, F delta_dot - F_t s_dot, W
    double touch            # the pad's anchor that puts s = 0 (where the tip touches), m
    double free_rate        # out of contact: the rate of the gripper's free compression, m/s

cdef enum:
    N_CONTACT_TERMS = 13    # doubles in ContactTerms

cdef struct FrictionTerms:
    # What the Coulomb tangential law adds to ContactTerms; the field order is
    # ffdock.grasp.FRICTION_OUTPUTS, then its two guards.
    double slip_velocity    # the slider's (the anchor's) velocity along t, m/s (0 sticking)
    double distance_rate    # |slip_velocity|: the slip distance's rate, m/s
    double friction         # power the sliding dissipates, mu_k F |slip_velocity|, W
    double guard_forward    # slip along +t: rises through 0 to slip, falls through 0 to stick, N
    double guard_back       # the same along -t, N

cdef class Face:
    cdef readonly double normal_x, normal_y, offset, anchor
    cdef void geometry(self, const double* tip, const double* tip_vel, const double* body,
                       Geometry* g) noexcept nogil
    cdef double compression_acceleration(self, const Geometry* g, const double* tip_acc,
                                         const double* body, const double* body_acc) noexcept nogil

cdef class ContactLaw:
    cdef readonly double crush_limit
    cdef readonly double K_p, R_p
    cdef void normal_force(self, double delta, double delta_dot, bint active,
                           double* force, double* switch, double* spring,
                           double* potential) noexcept nogil
    cdef double force_rate(self, double delta, double delta_dot, double delta_ddot,
                           bint active) noexcept nogil
    cdef void free_end(self, double x, double* rate, double* spring,
                       double* potential) noexcept nogil
    cdef void released(self, double switch, double spring, double free,
                       ContactTerms* out) noexcept nogil
    cdef readonly bint coulomb
    cdef readonly double mu_s, mu_k
    cdef void evaluate(self, const Geometry* g, bint active, double anchor, double free,
                       ContactTerms* out) noexcept nogil
    cdef void evaluate_coulomb(self, const Geometry* g, bint active, int direction,
                               double anchor, double free, ContactTerms* out,
                               FrictionTerms* f) noexcept nogil

cdef class PaperContact(ContactLaw):
    cdef readonly double K_g, R_g

cdef class HuntCrossleyContact(ContactLaw):
    cdef readonly double K, n, lam

cdef class FreeBody:
    # A free rigid body whose state the object's block integrates (ffdock._system.ObjectBlock):
    # in the plane (dim 2) its pose (x, y, phi) and rate, in space (dim 3) 12 entries.
    cdef readonly int dim
    cdef int rates(self, const double* x, int n, const double* points, const double* forces,
                   const double* wrench, double* dx) except -1

cdef class RigidBody(FreeBody):
    cdef readonly double mass, inertia
    cdef void acceleration(self, const double* pose, int n, const double* points,
                           const double* forces, const double* wrench,
                           double* acc) noexcept nogil

cdef class PythonContactLaw(ContactLaw):
    cdef readonly object impl
    cdef object _normal, _rate, _free
    cdef public object error
    cdef void _failed(self, exc) noexcept
