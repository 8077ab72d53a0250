"""The capture of a moving target: the path law ``"intercept"`` and its phases.

The target starts apart from the tips (``[contact] gap0``), drifting and spinning
(``[object] twist0``). ``[path] law = "intercept"`` (:class:`InterceptParams`, compiled as
``ffdock._paths.InterceptPath``) gives the tips' references in four phases:

- ``approach`` (``0 <= t < t_approach``): each tip's reference is carried with the object's
  measured pose and twist and closes on its face at ``v_close`` along the face's normal;
- ``capture`` (``t_approach <= t < t_detumble``): the same, the squeeze going on into the
  faces (the force-limit law keeping each normal force below its set-point);
- ``detumble`` (``t_detumble <= t < trajectory.t0``): the squeeze fades out and the
  references' twist relaxes to the base's own with the time constant ``tau``, so the
  target's rate relative to the base falls to zero;
- ``dock`` (``trajectory.t0 <= t < t_end``): the paper's half circle (Eqs 16-19, speed
  ``trajectory.R``) from the pose the target was captured in, moving with the base.

What the controller knows of the target: its pose and twist, measured exactly (the
object's state, no noise and no delay), and nothing of its acceleration, mass or inertia.
The phases are times, stated before the run and checked there: every gap closes within
``t_approach`` (``gap / v_close``), and the references stay within the arms' reach
(:func:`ffdock.checks.check_reach`, with the target's free flight predicted from
``twist0``). The run's ``phase`` column names them (:func:`phase_labels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .errors import POSITIVE, InputError, check_fields
from .paths import PathParams

if TYPE_CHECKING:
    from .scenario import Scenario, Trajectory

__all__ = ["CAPTURE_PHASES", "InterceptParams", "check_capture", "phase_labels"]

#: The intercept law's phases, in order; the last two are the docking system's phases 1
#: and 2 (``dock``, ``hold``), the first three split its phase 0 by time.
CAPTURE_PHASES = ("approach", "capture", "detumble", "dock", "hold")


@dataclass(frozen=True, slots=True, kw_only=True)
class InterceptParams(PathParams):
    """Capture a moving target, detumble it and dock it (law ``"intercept"``, module docstring)."""

    law: ClassVar[str] = "intercept"
    #: Its state: the object's reference pose (m, m, rad) and twist (m/s, m/s, rad/s).
    STATES: ClassVar[tuple[str, ...]] = ("ref_x", "ref_y", "ref_phi", "ref_vx", "ref_vy", "ref_w")
    #: What it takes into its state at t = 0: the object's pose and twist.
    STARTS: ClassVar[tuple[tuple[str, str, str], ...]] = (
        ("ref_x", "object", "x"),
        ("ref_y", "object", "y"),
        ("ref_phi", "object", "phi"),
        ("ref_vx", "object", "x_dot"),
        ("ref_vy", "object", "y_dot"),
        ("ref_w", "object", "phi_dot"),
    )

    v_close: float = 0.05
    """Closing speed v_close of each tip's reference on its face, along the face's normal,
    m/s (> 0); it goes on through the capture phase, as the paper's squeeze does, and fades
    out with the time constant tau where detumbling begins (the compression then sets the
    grip's force)."""
    t_approach: float = 1.0
    """Approach time, s (> 0): every face must be reached within it (``gap0 <= v_close
    t_approach``, checked before the run)."""
    t_detumble: float = 1.5
    """When detumbling begins, s (>= t_approach, < trajectory.t0)."""
    tau: float = 0.25
    """Detumbling time constant tau, s (> 0): the references' twist relaxes to the base's
    as ``exp(-t / tau)``."""
    tau_filter: float = 0.02
    """Time constant of the reference twist's filter of the measured twist before
    detumbling, s (> 0): where detumbling begins, it starts from the filtered twist."""

    @property
    def t_squeeze(self) -> float:
        """How long the references close at v_close, s, in all: to where detumbling begins,
        then the fading squeeze's ``tau``."""
        return self.t_detumble + self.tau

    @property
    def breaks(self) -> tuple[float, ...]:
        """Times inside the grasp phase where the references' acceleration jumps (detumbling
        begins): the simulator ends a piece there, as it does at a phase's end."""
        return (self.t_detumble,)

    def __post_init__(self):
        check_fields(self, {name: POSITIVE for name in ("v_close", "t_approach", "t_detumble",
                                                          "tau", "tau_filter")})  # fmt: skip
        if self.t_detumble < self.t_approach:
            raise InputError(
                "path.t_detumble",
                f"got {self.t_detumble!r} s before t_approach = {self.t_approach!r} s",
                "expected t_detumble >= t_approach (detumbling follows the capture)",
            )

    def kernel(self, squeeze, tip0, trajectory: Trajectory):
        from ._ext import load

        paths = load("_paths")
        squeeze, tip0 = np.asarray(squeeze, dtype=float), np.asarray(tip0, dtype=float)
        pose0 = (*tip0.mean(axis=0), math.atan2(-squeeze[0, 1], -squeeze[0, 0]))
        tr = trajectory
        docking = paths.PaperPath(squeeze, tip0, A=tr.A, R=tr.R, t0=tr.t0, t_end=tr.t_end)
        return paths.InterceptPath(
            squeeze, tip0, np.array(pose0), v_close=self.v_close, t_detumble=self.t_detumble,
            tau_filter=self.tau_filter, tau=self.tau, docking=docking,
        )  # fmt: skip

    def predict(self, t: np.ndarray, pose0, twist0, trajectory: Trajectory) -> np.ndarray:
        """The path's states (N, 6) at ``t`` (N,) for a target in free flight from ``pose0``
        with ``twist0`` and a base at rest: what the checks before the run take it to do
        (the reference twist relaxes to rest from ``t_detumble``, then the half circle)."""
        t = np.asarray(t, dtype=float)
        pose0, twist0 = np.asarray(pose0, dtype=float), np.asarray(twist0, dtype=float)
        td, tr = self.t_detumble, trajectory
        after = np.maximum(t - td, 0.0)[:, None]
        decay = np.exp(-after / self.tau)
        pose = pose0 + twist0 * (np.minimum(t, td)[:, None] + self.tau * (1.0 - decay))
        twist = np.where(t[:, None] < td, twist0, twist0 * decay)
        w = tr.omega
        tau = np.clip(t - tr.t0, 0.0, tr.t_end - tr.t0)
        pose[:, 0] += tr.R / w * np.sin(w * tau)
        pose[:, 1] += tr.R / w * (1.0 - np.cos(w * tau))
        return np.hstack([pose, twist])


def check_capture(scenario: Scenario) -> None:
    """A one-line :class:`~ffdock.errors.InputError` where the intercept law's times do not
    fit the manoeuvre or a face cannot be reached within the approach time."""
    path, tr = scenario.path, scenario.trajectory
    if not isinstance(path, InterceptParams):
        return
    if not path.t_detumble < tr.t0:
        raise InputError(
            "path.t_detumble",
            f"got {path.t_detumble!r} s with trajectory.t0 = {tr.t0!r} s",
            "expected t_detumble < t0 (detumbling comes before docking)",
        )
    gap0 = scenario.contact.gap0
    widest = max(gap0) if isinstance(gap0, tuple) else gap0
    if widest > path.v_close * path.t_approach:
        raise InputError(
            "path.t_approach",
            f"got {path.t_approach!r} s: a gap of {widest!r} m closes at v_close = "
            f"{path.v_close!r} m/s in {widest / path.v_close:.3g} s",
            "expected every face reached within the approach time (gap0 <= v_close t_approach)",
        )


def phase_labels(path: PathParams, t: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """The samples' phase names: the docking system's (``phase``, e.g. ``"grasp"``), with the
    intercept law's phase 0 split into ``approach``, ``capture`` and ``detumble`` by time."""
    if not isinstance(path, InterceptParams):
        return phase
    t = np.asarray(t, dtype=float)
    split = np.where(
        t < path.t_approach, "approach", np.where(t < path.t_detumble, "capture", "detumble")
    )
    return np.where(phase == "grasp", split, phase).astype("<U8")
