"""What a run records besides its series: its events and its notes.

An :class:`~ffdock.result.Event` is something a part logged during the run (a guard that
fired, a phase that began); a :class:`~ffdock.result.Note` is a condition the model does not
describe, seen before or during it (:mod:`ffdock.checks`). Both are kept by
:class:`ffdock.result.Result` and written to ``summary.json``; :mod:`ffdock.result`
re-exports them.
"""

from __future__ import annotations

from typing import NamedTuple

from .grasp import Face

__all__: list[str] = []  # re-exported by ffdock.result, documented there


class Event(NamedTuple):
    """Something that happened during a run."""

    t: float
    """Simulated time, s."""
    kind: str
    """What the part that logged it names it: ``force_control_on`` (the sensed force reaches
    F_lim; the arm's grasp is made), ``force_control_off`` (the paper's force-limit law stops)
    or ``below_F_lim`` (the force-tracking law's force falls below F_lim),
    ``contact_on``/``contact_lost``, ``grasp_lost`` (contact lost after the arm's grasp was
    made), ``slip_on``/``slip_off`` (Coulomb's tangential law starts and stops slipping),
    ``crush`` (F above the crush limit), ``phase_dock`` (t0)."""
    arm: str
    """Tip frame name, or ``""`` for the whole system."""
    v_n: float | None = None
    """At a contact's ``contact_on``, ``contact_lost`` or ``grasp_lost``: the normal velocity
    of the tip into its face there, the compression rate ``delta_dot`` (m/s; > 0 closing,
    < 0 opening), from the state at the located event; None for the other events."""


class Note(NamedTuple):
    """A condition the model does not describe, seen before or during a run
    (:mod:`ffdock.checks`): ``summary.json``'s ``"warnings"``."""

    kind: str
    """``soft_gripper`` (a compression deeper than the face's distance from the object's
    centre) or ``links_cross`` (two arms' links crossing)."""
    arm: str
    """Tip frame name (of the first of two arms)."""
    t: float
    """Simulated time, s, of the first instant (0 for a note before the run)."""
    message: str
    """The note, one line."""


def face_from_entries(*entries: float):
    """A face from its entries in ``trajectory.npz``: a planar face's normal, offset and
    anchor (4), or a face in space's normal, centre and first tangent (9)."""
    if len(entries) == 9:
        from ._ext import load

        return load("_contact3").Face3(entries[:3], entries[3:6], entries[6:])
    nx, ny, offset, anchor = entries
    return Face((nx, ny), offset, anchor)


def face_entries(face) -> list[float]:
    """:func:`face_from_entries`'s entries of ``face``."""
    if hasattr(face, "tangents"):  # a face in space
        return [*face.normal, *face.centre, *face.tangents[0]]
    return [*face.normal, face.offset, face.anchor]
