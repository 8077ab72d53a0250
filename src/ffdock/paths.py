"""The docking path laws, chosen by name (``[path] law = ...``).

Both laws share the grasp phase (``t < t0``): each tip's reference moves along its
squeeze direction at ``trajectory.A``. They differ in how the object is carried after it.

- ``"paper"`` (:class:`PaperPathParams`, the default): Eqs 16-19, both tips at
  ``(R cos(omega tau), R sin(omega tau))``, ``tau = t - t0``, along a half circle; its
  parameters stay in ``[trajectory]`` (``A``, ``R``, ``t0``, ``t_end``).
- ``"waypoints"`` (:class:`WaypointsParams`): the object's pose ``(x, y, phi)`` (its centre
  and orientation, world frame) goes through the given ``poses`` at the given ``times``,
  and the tips carry it as one rigid body. ``trajectory.R`` is not used.
- ``"intercept"`` (:class:`ffdock.capture.InterceptParams`): the capture of a target that
  starts apart from the tips, moving: its own approach, capture and detumbling before
  ``t0`` instead of the grasp phase's squeeze, then the half circle.

A run with ``trajectory.hold`` goes on after ``t_end`` in a phase of its own (``hold``,
phase 2), in which each law's references rest where its path ended.

The waypoints spline
--------------------
From ``t0`` the pose runs from the object's pose at ``t0`` (the *anchor* ``a``, known
only when the run reaches ``t0``, from its state) through ``pose_1 .. pose_m`` at
``times``, at rest at both ends (zero rate and acceleration): scipy's interpolating spline
of degree :data:`DEGREE` (quintic) over the knots ``[t0, *times]``, each of x, y and phi
(radians) on its own. After the last time
the last pose is held. Such a spline is linear in the values it goes through, so it is
built once, before the run, as two splines (:func:`spline_tables`)::

    pose(t) = shape(t) + a basis(t),   t0 <= t <= times[-1],

``shape`` through ``[0, pose_1, ..., pose_m]`` and ``basis`` (scalar) through
``[1, 0, ..., 0]``; at run time only the anchor is new. :class:`SplineTables` holds their
piecewise-polynomial coefficients.

The rigid carry
---------------
Each tip's reference at ``t0``, ``p_k(t0) = tip0_k + A squeeze_k t0`` (the grasp phase's
reference), is written in the object's frame at the anchor pose ``a = (c_a, phi_a)``,
``r_k = R(-phi_a) (p_k(t0) - c_a)``, and carried rigidly with the pose (the compiled
``ffdock._paths.WaypointPath`` publishes the tips' reference velocities and accelerations,
and gives their positions)::

    p_k(t)      = c(t) + R(phi) r_k
    p_k_dot     = c_dot + phi_dot J R(phi) r_k
    p_k_ddot    = c_ddot + phi_ddot J R(phi) r_k - phi_dot^2 R(phi) r_k

with ``R(phi)`` the rotation by ``phi`` and ``J = R(pi / 2)``. Each arm's grasp normal
``n_k`` (the ``P = n n^T`` of its controller, its squeeze direction and the direction of a
force-limit law's reference correction) turns with the *reference* pose::

    n_k(t) = R(phi(t) - phi_a) n_k(t0),   n_k_dot = phi_dot J n_k.

The normal follows the commanded pose, not the measured one: it is a function of time
alone, and the paper's path, whose pose does not turn, keeps its fixed normals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .errors import InputError, check_finite_array, check_number, show

if TYPE_CHECKING:
    from .scenario import Trajectory

__all__ = [
    "DEGREE",
    "PaperPathParams",
    "PathParams",
    "SplineTables",
    "WaypointsParams",
    "check_times",
    "spline_tables",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class PathParams:
    """What every docking path law has: its name in a scenario, :attr:`law`."""

    law: ClassVar[str] = ""
    """The law's name in a scenario (``[path] law = ...``); set by each law."""
    #: The path's state (none: a function of time).
    STATES: ClassVar[tuple[str, ...]] = ()
    #: What the path copies into its state when the manoeuvre's phase changes:
    #: ``(its state, a part's kind, that part's state)``.
    COPIES: ClassVar[tuple[tuple[str, str, str], ...]] = ()

    def kernel(self, squeeze, tip0, trajectory: Trajectory):
        """The compiled path (:mod:`ffdock._paths`) for tips at ``tip0`` (n_arms, 2), m,
        squeezing along ``squeeze`` (n_arms, 2), in the manoeuvre's ``trajectory``."""
        raise NotImplementedError(f"{type(self).__name__}: a path law builds its compiled path")

    @property
    def posed_in_space(self) -> bool:
        """Whether the path leaves the x-y plane (a plane or poses in space), so that only a
        run in space can follow it; False for a law without such parameters."""
        return False

    def kernel3(self, squeeze, tip0, trajectory: Trajectory):
        """The compiled path in space (:mod:`ffdock._paths3`) for tips at ``tip0``
        (n_arms, 3), m, squeezing along ``squeeze`` (n_arms, 3): a one-line error for a law
        that has none."""
        raise InputError(
            "path.law",
            f"{self.law!r} has no path in space yet",
            "expected 'paper' or 'waypoints' on a robot whose arms move in space",
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class PaperPathParams(PathParams):
    """The paper's docking path, Eqs 16-19 (law ``"paper"``): both tips along a half circle.

    It has no parameters of its own: ``A``, ``R``, ``t0`` and ``t_end`` are
    ``[trajectory]``'s (:class:`ffdock.scenario.Trajectory`).
    """

    law: ClassVar[str] = "paper"

    u: tuple[float, ...] = (1.0, 0.0, 0.0)
    """In a run in space, the half circle's plane (with ``v``): its first unit vector, world,
    dimensionless; the x-y plane by default (the plane's path)."""
    v: tuple[float, ...] = (0.0, 1.0, 0.0)
    """The plane's second unit vector, orthogonal to ``u``: the half circle ends
    ``2 R / omega`` along it."""

    def __post_init__(self):
        for name in ("u", "v"):
            vec = check_finite_array(f"path.{name}", getattr(self, name), (3,))
            if abs(float(vec @ vec) - 1.0) > 1e-12:
                raise InputError(f"path.{name}", f"got {show(list(vec))}", "expected a unit vector")
        if abs(float(np.dot(self.u, self.v))) > 1e-12:
            raise InputError(
                "path.v", f"got {show(list(self.v))}", "expected a vector orthogonal to u"
            )

    @property
    def posed_in_space(self) -> bool:
        """Whether the half circle's plane is other than x-y."""
        return (tuple(self.u), tuple(self.v)) != ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0))

    def kernel(self, squeeze, tip0, trajectory: Trajectory):
        if self.posed_in_space:
            raise InputError(
                "path.u",
                f"poses the half circle in the plane of {list(self.u)} and {list(self.v)} "
                "in a run in the plane",
                "expected the x-y plane (u = [1, 0, 0], v = [0, 1, 0]) on a robot whose arms "
                "move in the base's plane",
            )
        tr = trajectory
        return _compiled().PaperPath(squeeze, tip0, A=tr.A, R=tr.R, t0=tr.t0, t_end=tr.t_end)

    def kernel3(self, squeeze, tip0, trajectory: Trajectory):
        tr = trajectory
        return _compiled("_paths3").PaperPath3(
            squeeze, tip0, A=tr.A, R=tr.R, t0=tr.t0, t_end=tr.t_end, u=self.u, v=self.v
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class WaypointsParams(PathParams):
    """The object carried through poses at given times (law ``"waypoints"``, module docstring).

    After the grasp (``trajectory.t0``) the object's pose goes from where it is at ``t0``
    through ``poses`` at ``times``, at rest at both ends (a quintic spline), then
    holds the last pose; the tips carry it rigidly and their grasp normals turn with it.
    Every time must be after ``trajectory.t0`` and the last no later than
    ``trajectory.t_end`` (:func:`check_times`). ``trajectory.R`` is not used.
    """

    law: ClassVar[str] = "waypoints"
    #: Its state: the anchor, the object's pose at ``t0`` (m, m, rad), taken from the object's
    #: state when the docking phase begins.
    STATES: ClassVar[tuple[str, ...]] = ("anchor_x", "anchor_y", "anchor_phi")
    COPIES: ClassVar[tuple[tuple[str, str, str], ...]] = (
        ("anchor_x", "object", "x"),
        ("anchor_y", "object", "y"),
        ("anchor_phi", "object", "phi"),
    )

    poses: tuple[tuple[float, ...], ...] = ()
    """Poses ``[x, y, phi_deg]`` of the object, m, m, degrees (world frame): its centre and
    orientation at each time; at least one, phi_deg in [-360, 360]. The angles are taken as
    numbers, not the shortest way round: 350 after -10 is a full turn. In a run in space
    also ``[x, y, z, rx, ry, rz]``: the centre, m, and the orientation as a rotation vector
    in degrees (world; :mod:`ffdock._paths3`)."""
    times: tuple[float, ...] = ()
    """Times t_i at which the object is at each pose, s (> 0, strictly increasing, one per
    pose)."""

    def __post_init__(self):
        poses = _sequence("path.poses", self.poses, "poses [x, y, phi_deg]")
        if not poses:
            raise InputError(
                "path.poses",
                f"got {show(self.poses)}",
                "expected at least one pose [x, y, phi_deg] (m, m, degrees)",
            )
        checked = []
        size = len(poses[0]) if isinstance(poses[0], list | tuple) else 0
        for i, pose in enumerate(poses):
            if not isinstance(pose, list | tuple) or len(pose) != size or size not in (3, 6):
                raise InputError(
                    f"path.poses[{i}]",
                    f"got {show(pose)}",
                    "expected [x, y, phi_deg]: three finite numbers (m, m, degrees), or in "
                    "space [x, y, z, rx, ry, rz] (m, and a rotation vector in degrees), every "
                    "pose alike",
                )
            if size == 6:
                checked.append(tuple(check_number(f"path.poses[{i}][{j}]", pose[j])
                                     for j in range(6)))  # fmt: skip
                continue
            x = check_number(f"path.poses[{i}][0]", pose[0])
            y = check_number(f"path.poses[{i}][1]", pose[1])
            phi = check_number(f"path.poses[{i}][2]", pose[2], low=-360.0, high=360.0)
            checked.append((x, y, phi))
        times = _sequence("path.times", self.times, "times, s")
        if len(times) != len(checked):
            raise InputError(
                "path.times",
                f"got {len(times)} for {len(checked)} poses",
                "expected one time per pose",
            )
        times = tuple(
            check_number(f"path.times[{i}]", t, low=0.0, low_open=True) for i, t in enumerate(times)
        )
        for i in range(1, len(times)):
            if not times[i] > times[i - 1]:
                raise InputError(
                    f"path.times[{i}]",
                    f"got {times[i]!r} after {times[i - 1]!r}",
                    "expected strictly increasing times",
                )
        object.__setattr__(self, "poses", tuple(checked))
        object.__setattr__(self, "times", times)

    @property
    def posed_in_space(self) -> bool:
        """Whether the poses are poses in space, ``[x, y, z, rx, ry, rz]``."""
        return len(self.poses[0]) == 6

    def kernel(self, squeeze, tip0, trajectory: Trajectory):
        if self.posed_in_space:
            raise InputError(
                "path.poses",
                "are poses in space [x, y, z, rx, ry, rz] in a run in the plane",
                "expected [x, y, phi_deg] on a robot whose arms move in the base's plane",
            )
        tables = spline_tables(self, trajectory.t0)
        return _compiled().WaypointPath(
            squeeze, tip0, A=trajectory.A, t0=trajectory.t0, breaks=tables.breaks,
            shape=tables.shape, basis=tables.basis,
        )  # fmt: skip

    def kernel3(self, squeeze, tip0, trajectory: Trajectory):
        """The waypoints in SE(3) (:class:`ffdock._paths3.WaypointPath3`); a planar pose
        ``[x, y, phi_deg]`` is the pose in the plane z = 0 turned by phi about z."""
        poses = [p if len(p) == 6 else (p[0], p[1], 0.0, 0.0, 0.0, p[2]) for p in self.poses]
        return _compiled("_paths3").WaypointPath3(
            squeeze, tip0, A=trajectory.A, t0=trajectory.t0, poses=poses, times=self.times
        )


def _compiled(name: str = "_paths"):
    from ._ext import load

    return load(name)


def _sequence(where: str, value: object, what: str) -> tuple:
    if not isinstance(value, list | tuple):
        raise InputError(where, f"got {show(value)}", f"expected a list of {what}")
    return tuple(value)


def check_times(path: PathParams, trajectory: Trajectory) -> None:
    """A one-line :class:`~ffdock.errors.InputError` naming ``path.times`` unless the
    waypoints' times lie in the docking phase: every time after ``trajectory.t0``, the
    last no later than ``trajectory.t_end``. Other laws have no times: nothing to check."""
    if not isinstance(path, WaypointsParams):
        return
    t0, t_end = trajectory.t0, trajectory.t_end
    if path.times[0] <= t0 or path.times[-1] > t_end:
        raise InputError(
            "path.times",
            f"got {list(path.times)} with trajectory.t0 = {t0!r} s and t_end = {t_end!r} s",
            f"expected every time > t0 = {t0:g} s (the waypoints follow the grasp) and the "
            f"last <= t_end = {t_end:g} s",
        )


#: The waypoints spline's degree: quintic, so that the pose can start and end at rest with
#: zero acceleration too (the tips' reference accelerations, and the arms' torques, have no
#: jump where the last pose begins to be held).
DEGREE = 5


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class SplineTables:
    """The waypoints spline as coefficient tables, for an anchor given later (module docstring).

    ``pose(t) = shape(t) + anchor basis(t)`` on ``[breaks[0], breaks[-1]]``; each table
    holds scipy's :class:`~scipy.interpolate.PPoly` coefficients: ``c[j, i]`` multiplies
    ``(t - breaks[i])**(DEGREE - j)`` on the interval ``i``. The arrays are C-contiguous
    float64 and read-only. No ``==`` (arrays): compare the fields.
    """

    breaks: np.ndarray
    """Knots ``[t0, t_1, ..., t_m]``, s, (m + 1,)."""
    shape: np.ndarray
    """Coefficients of the spline through ``[0, pose_1, ..., pose_m]`` (x m, y m, phi rad),
    (DEGREE + 1, m, 3), highest power first."""
    basis: np.ndarray
    """Coefficients of the scalar spline through ``[1, 0, ..., 0]``, dimensionless,
    (DEGREE + 1, m), highest power first."""

    def __post_init__(self):
        breaks = np.ascontiguousarray(self.breaks, dtype=np.float64)
        m = breaks.size - 1
        if breaks.ndim != 1 or m < 1 or not np.all(np.isfinite(breaks)):
            raise InputError(
                "SplineTables.breaks",
                f"got shape {breaks.shape}",
                "expected at least two finite knots",
            )
        if not np.all(np.diff(breaks) > 0):
            raise InputError(
                "SplineTables.breaks", f"got {show(breaks.tolist())}", "expected increasing knots"
            )
        shape = check_finite_array("SplineTables.shape", self.shape, (DEGREE + 1, m, 3))
        basis = check_finite_array("SplineTables.basis", self.basis, (DEGREE + 1, m))
        for name, arr in (("breaks", breaks), ("shape", shape), ("basis", basis)):
            arr = np.ascontiguousarray(arr, dtype=np.float64).copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def t0(self) -> float:
        """Start of the spline, s: the anchor's time."""
        return float(self.breaks[0])

    @property
    def t_last(self) -> float:
        """The last waypoint's time, s; the last pose is held after it."""
        return float(self.breaks[-1])

    def pose(self, t, anchor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The object's reference pose, its rate and its acceleration at ``t``.

        Parameters
        ----------
        t : float or array_like
            Times, s, any shape ``S``.
        anchor : (3,) array_like
            The object's pose at ``t0``: x, y (m), phi (rad), world frame.

        Returns
        -------
        pose, rate, acceleration : numpy.ndarray
            Shape ``S + (3,)``: (x, y, phi) in m, rad; m/s, rad/s; m/s^2, rad/s^2. Before
            ``t0`` the pose is the anchor, after :attr:`t_last` the last pose; there the
            rates are zero.
        """
        from scipy.interpolate import PPoly

        anchor = check_finite_array("anchor", anchor, (3,))
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, self.breaks[0], self.breaks[-1])
        inside = ((t >= self.breaks[0]) & (t <= self.breaks[-1]))[..., None]
        shape, basis = PPoly(self.shape, self.breaks), PPoly(self.basis, self.breaks)
        out = []
        for nu in (0, 1, 2):
            value = shape(tc, nu) + basis(tc, nu)[..., None] * anchor
            out.append(value if nu == 0 else np.where(inside, value, 0.0))
        return out[0], out[1], out[2]


def spline_tables(params: WaypointsParams, t0: float) -> SplineTables:
    """The splines of ``params``'s poses after ``t0`` (module docstring).

    Parameters
    ----------
    params : WaypointsParams
        The poses (phi in degrees, turned into radians here) and their times.
    t0 : float
        The anchor's time, s (``trajectory.t0``): before every waypoint's time.

    Returns
    -------
    SplineTables
        ``shape`` through ``[0, pose_1, ..., pose_m]``, ``basis`` through ``[1, 0, ..., 0]``:
        scipy's :func:`~scipy.interpolate.make_interp_spline` of degree :data:`DEGREE` over
        the knots ``[t0, *params.times]``, at rest at both ends (zero rate and acceleration),
        as :class:`~scipy.interpolate.PPoly` coefficients.
    """
    from scipy.interpolate import PPoly, make_interp_spline

    if not isinstance(params, WaypointsParams):
        raise InputError(
            "params", f"got {type(params).__name__}", "expected WaypointsParams (law 'waypoints')"
        )
    t0 = check_number("t0", t0)
    if not t0 < params.times[0]:
        raise InputError(
            "t0", f"got {t0!r} >= the first time {params.times[0]!r}", "expected t0 < path.times"
        )
    knots = np.array([t0, *params.times])
    poses = np.array(params.poses, dtype=float)
    poses[:, 2] = np.radians(poses[:, 2])
    values = np.vstack([np.zeros(3), poses])
    unit = np.zeros(knots.size)
    unit[0] = 1.0
    rest = [(1, 0.0), (2, 0.0)]

    def coefficients(y):  # scipy's PPoly of one coordinate's spline, on the knots' intervals
        pp = PPoly.from_spline(make_interp_spline(knots, y, k=DEGREE, bc_type=(rest, rest)))
        return pp.c[:, np.flatnonzero(np.diff(pp.x) > 0)]  # from_spline repeats the end knots

    shape = np.stack([coefficients(values[:, j]) for j in range(3)], axis=-1)
    return SplineTables(breaks=knots, shape=shape, basis=coefficients(unit))
