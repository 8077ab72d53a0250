"""What :func:`ffdock.dynamics.load_robot` checks of a URDF beyond what Pinocchio does: the
file's text (masses and moments that Pinocchio would refuse unclearly or accept silently), each
body's inertia (a rigid body's); and whether a free-flying robot's arms leave its base's
plane."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import ModelError

__all__ = ["check_inertia", "check_urdf_text", "out_of_plane"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def check_urdf_text(path: Path) -> list[str]:
    """Reject what Pinocchio would refuse with an unclear message, or silently accept.

    Returns the tree's leaves: the links that are no joint's parent, in the file's order.
    """
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise ModelError(
            str(path), f"is not well-formed XML ({exc})", "expected a URDF file"
        ) from None
    root = tree.getroot()
    if root.tag != "robot":
        raise ModelError(str(path), f"top element is <{root.tag}>", "expected a URDF <robot>")
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name", "?")
        mass = inertial.find("mass")
        try:
            m = float(mass.get("value")) if mass is not None else float("nan")
        except (TypeError, ValueError):
            m = float("nan")
        if not m > 0 or not np.isfinite(m):
            raise ModelError(
                f"{path}: link {name!r}",
                f"mass is {mass.get('value') if mass is not None else None}",
                "expected a finite mass > 0 kg",
            )
        inertia = inertial.find("inertia")
        for key in ("ixx", "iyy", "izz"):
            raw = inertia.get(key) if inertia is not None else None
            try:
                value = float(raw)
            except (TypeError, ValueError):
                value = float("nan")
            if not value > 0 or not np.isfinite(value):
                raise ModelError(
                    f"{path}: link {name!r}",
                    f"inertia {key} is {raw}",
                    "expected a finite moment of inertia > 0 kg m^2",
                )
    parents = {
        parent.get("link") for joint in root.iter("joint") for parent in joint.iter("parent")
    }
    return [link.get("name") for link in root.iter("link") if link.get("name") not in parents]


def check_inertia(path: Path, model, jid: int, rtol: float) -> None:
    """Refuse joint ``jid``'s body (its link and the links fixed to it, as Pinocchio merges
    them) unless its rotational inertia about its centre of mass is a rigid body's: symmetric,
    positive definite, its principal moments (numpy's ``eigvalsh``) obeying ``A + B >= C``
    within ``rtol`` of their sum
    (:data:`ffdock.dynamics.INERTIA_RTOL`). A body of zero mass and zero inertia (frame-only) passes."""
    inertia = model.inertias[jid]
    tensor = np.asarray(inertia.inertia, dtype=float)
    if inertia.mass == 0 and not tensor.any():
        return
    moments = np.linalg.eigvalsh(0.5 * (tensor + tensor.T))
    tol = rtol * float(np.abs(moments).sum())
    symmetric = np.allclose(tensor, tensor.T, rtol=0.0, atol=tol)
    if symmetric and moments[0] > 0 and moments[0] + moments[1] >= moments[2] - tol:
        return
    body = next(
        (f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == jid),
        model.names[jid],
    )
    raise ModelError(
        f"{path}: link {body!r}",
        f"principal moments {', '.join(f'{m:.6g}' for m in moments)} kg m^2"
        + ("" if symmetric else " (not symmetric)"),
        "expected a rigid body's: all > 0 and A + B >= C (a thin disc: I_xx = I_yy = I_zz / 2)",
    )


def out_of_plane(model, tip_frames) -> bool:
    """Whether a free-flying robot's joints move a tip out of its base's x-y plane.

    Planar arms have each tip's Jacobian rows of ``z``, ``omega_x`` and ``omega_y`` (in the
    base's frame) zero in every joint's column. Checked at the neutral configuration and at
    three seeded random ones, to 1e-12 of the largest entry: a joint axis tilted by 1e-6 rad
    leaves 1e-6.
    """
    data, rng = model.createData(), np.random.default_rng(0)
    for k in range(4):
        q = pin.neutral(model)  # the base at the world's origin: its frame is the world's
        if k:
            q[7:] = rng.uniform(-np.pi, np.pi, model.nq - 7)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for fid in tip_frames:
            J = pin.getFrameJacobian(model, data, fid, _LWA)[:, 6:]
            if np.abs(J[[2, 3, 4]]).max(initial=0.0) > 1e-12 * max(np.abs(J).max(initial=0.0), 1.0):
                return True
    return False
