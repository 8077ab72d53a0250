"""The object as a rigid body in space: its parameters, and its energy and momentum.

A three-dimensional run's object is a free rigid body of mass ``M_b`` and rotational
inertia ``I_b`` (a 3 x 3 tensor about its centre of mass, in its own frame). Its state is
``(p, theta, v, omega)`` (12 entries, world frame: the centre's position, the orientation's
rotation vector, the centre's velocity, the angular velocity), and its dynamics are
Pinocchio's: the compiled :class:`ffdock._object3.RigidBody3` is a free flyer of one body,
and :class:`ffdock._system.ObjectBlock` the block that runs it in a right-hand side (the plane's, of its body's dimension).

:class:`Object3Params` takes the inertia in one of three forms: a 3 x 3 tensor; principal
moments and the principal axes; or one number, ``I_zz`` of a thin plate in the x-y plane
(``I_xx = I_yy = I_zz / 2``), so that the paper's planar object (Table II's ``I_b``) is a
body in space whose turn about z is the plane's.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from ._ext import load
from .dynamics import INERTIA_RTOL
from .errors import POSITIVE, InputError, check_finite_array, check_number, show

_object3 = load("_object3")

__all__ = ["Object3Params", "object3_kinetic_energy", "object3_momentum", "plate_inertia"]


def plate_inertia(izz: float) -> np.ndarray:
    """The inertia tensor of a thin plate in its x-y plane whose ``I_zz`` is ``izz`` (kg m^2):
    ``diag(izz / 2, izz / 2, izz)`` (the perpendicular-axis theorem, with equal in-plane
    moments)."""
    return np.diag([0.5 * izz, 0.5 * izz, izz])


def _principal(where: str, tensor: np.ndarray) -> None:
    """Refuse ``tensor`` unless it is a rigid body's: symmetric, positive definite, its
    principal moments ``A <= B <= C`` obeying ``A + B >= C`` within :data:`ffdock.dynamics.
    INERTIA_RTOL` of their sum (the rule :func:`ffdock.dynamics.load_robot` holds a link to)."""
    moments = np.linalg.eigvalsh(0.5 * (tensor + tensor.T))
    tol = INERTIA_RTOL * float(np.abs(moments).sum())
    if not np.allclose(tensor, tensor.T, rtol=0.0, atol=tol):
        raise InputError(where, f"got {show(tensor.tolist())}", "expected a symmetric 3 x 3 tensor")
    if not moments[0] > 0:
        raise InputError(
            where,
            f"principal moments {', '.join(f'{m:.6g}' for m in moments)} kg m^2",
            "expected a positive definite tensor (every principal moment > 0)",
        )
    if moments[0] + moments[1] < moments[2] - tol:
        raise InputError(
            where,
            f"principal moments {', '.join(f'{m:.6g}' for m in moments)} kg m^2",
            "expected a rigid body's: A + B >= C (a thin plate: I_xx = I_yy = I_zz / 2)",
        )


def _tuples(arr: np.ndarray) -> tuple:
    return tuple(map(float, arr)) if arr.ndim == 1 else tuple(map(_tuples, arr))


@dataclass(frozen=True, slots=True, kw_only=True)
class Object3Params:
    """The object to be grasped, as a rigid body in space (module docstring).

    Give the inertia as ``inertia`` (a number or a 3 x 3 tensor) or as ``moments`` with
    ``axes``, not both; with neither, it is Table II's ``I_b = 1 kg m^2`` as a thin plate.
    """

    mass: float = 10.0
    """Floating body mass M_b, kg (Table II, "Floating body mass")."""
    inertia: float | tuple[tuple[float, float, float], ...] | None = None
    """Floating body inertia I_b about its centre of mass, kg m^2: a 3 x 3 tensor in the
    body's frame (symmetric, positive definite, its principal moments obeying A + B >= C), or
    one number, I_zz of a thin plate in the body's x-y plane (I_xx = I_yy = I_zz / 2; Table
    II's "Floating body inertia" for the paper's object)."""
    moments: tuple[float, float, float] | None = None
    """The principal moments of inertia I_1, I_2, I_3 about the centre of mass, kg m^2, in
    place of ``inertia``: each > 0, A + B >= C."""
    axes: tuple[tuple[float, float, float], ...] | None = None
    """The principal axes, with ``moments``: a 3 x 3 matrix whose columns are the unit axes
    of I_1, I_2, I_3 in the body's frame (orthonormal within 1e-9), dimensionless; the
    body's own axes if omitted."""

    def __post_init__(self):
        check_number("object.mass", self.mass, **POSITIVE)
        tensor = self.tensor()
        _principal("object.moments" if self.moments is not None else "object.inertia", tensor)
        for name in ("inertia", "moments", "axes"):  # arrays as tuples: the fields stay frozen
            value = getattr(self, name)
            if value is not None and not isinstance(value, numbers.Real):
                object.__setattr__(self, name, _tuples(np.asarray(value, dtype=float)))

    def tensor(self) -> np.ndarray:
        """The inertia tensor I_b (3, 3), kg m^2, in the body's frame, checked as given."""
        if self.moments is not None:
            if self.inertia is not None:
                raise InputError(
                    "object.inertia",
                    "given with object.moments",
                    "expected one of inertia or moments (with axes)",
                )
            moments = check_finite_array("object.moments", self.moments, (3,))
            axes = np.eye(3)
            if self.axes is not None:
                axes = check_finite_array("object.axes", self.axes, (3, 3))
                if not np.allclose(axes.T @ axes, np.eye(3), rtol=0.0, atol=1e-9):
                    raise InputError(
                        "object.axes",
                        f"got {show(axes.tolist())}",
                        "expected orthonormal columns (the unit principal axes)",
                    )
            return axes @ np.diag(moments) @ axes.T
        if self.axes is not None:
            raise InputError("object.axes", "given without object.moments", "expected both")
        if self.inertia is None:
            return plate_inertia(1.0)
        if isinstance(self.inertia, numbers.Real) and not isinstance(self.inertia, bool):
            check_number("object.inertia", self.inertia, **POSITIVE)
            return plate_inertia(float(self.inertia))
        return check_finite_array("object.inertia", self.inertia, (3, 3))

    def kernel(self) -> _object3.RigidBody3:
        """The compiled body that a three-dimensional right-hand side runs."""
        return _object3.RigidBody3(mass=self.mass, inertia=self.tensor())


def _states(states) -> np.ndarray:
    states = np.asarray(states, dtype=float)
    if states.shape[-1:] != (12,):
        raise ValueError(f"expected states of shape (..., 12), got {states.shape}")
    return states.reshape(-1, 12)


def object3_kinetic_energy(body: _object3.RigidBody3, states) -> np.ndarray:
    """The object's kinetic energy (J) at ``states`` (..., 12), Pinocchio's
    (:meth:`ffdock._object3.RigidBody3.kinetic_energy`); shape (...)."""
    flat = _states(states)
    out = np.array([body.kinetic_energy(x) for x in flat])
    return out.reshape(np.shape(states)[:-1])


def object3_momentum(body: _object3.RigidBody3, states) -> np.ndarray:
    """The object's momentum ``(p_x, p_y, p_z, L_x, L_y, L_z)`` at ``states`` (..., 12):
    kg m/s and kg m^2/s, ``L`` about the world's origin, world axes, Pinocchio's
    (:meth:`ffdock._object3.RigidBody3.momentum`); shape (..., 6)."""
    flat = _states(states)
    out = np.array([np.concatenate(body.momentum(x)) for x in flat]).reshape(-1, 6)
    return out.reshape(*np.shape(states)[:-1], 6)
