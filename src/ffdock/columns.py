"""The names of a run's series: the energy books its parts declare, with their series' and
powers' names, and the columns of ``trajectory.csv`` and ``energy.csv``.

What :class:`ffdock.result.Result` names its :attr:`~ffdock.result.Result.energy`,
:attr:`~ffdock.result.Result.power` and files' columns by, and what
:func:`ffdock.collect.collect` books; the books themselves are the parts'
(:class:`ffdock.books.Book`).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import numpy as np

from .books import DOMAIN_NAMES, Book

if TYPE_CHECKING:
    from .result import Result
    from .scenario import Scenario
    from .system import DockingSystem

__all__ = [
    "BODY_BOOKS", "BOOK_TOTALS", "DOMAINS", "SERIES", "SPACE_SERIES", "SUMMARY_POWERS",
    "arm_books", "book_series", "csv_columns", "energy_columns", "part_books", "power_series",
    "rotor_columns", "series_table",
]  # fmt: skip

#: The time-major arrays of a :class:`~ffdock.result.Result` besides its
#: :attr:`~ffdock.result.Result.series`, as
#: ``trajectory.npz`` stores them: name -> (shape, unit, what it is). ``N`` samples,
#: ``n_arms`` arms; the table its docstring lists.
SERIES = {
    "t": ("(N,)", "s", "sample times"),
    "phase": ("(N,)", "-", 'the phase, "grasp", "dock" or "hold"'),
    "state": ("(N, n_state)", "SI", "the full state, laid out as the system's parts"),
    "q": ("(N, nq)", "m, rad", "Pinocchio's configurations of the robot"),
    "base": ("(N, 3)", "m, m, rad",
             "the base pose in the plane (X_CM, Y_CM, phi; in space phi is its heading)"),
    "tip": ("(N, n_arms, 2)", "m", "the tips' positions (N, n_arms, 3) in space"),
    "tip_ref": ("(N, n_arms, 2)", "m", "the tips' reference positions (N, n_arms, 3) in space"),
    "force": ("(N, n_arms)", "N", "the normal (gripping) forces"),
    "tangential": ("(N, n_arms)", "N", "the pads' forces along the faces' tangents"),
    "compression": ("(N, n_arms)", "m", "the compressions (negative: tip off the face)"),
    "gamma": ("(N, n_arms)", "-", "the force-limit law's foundation gains (Eq 14)"),
    "obj": ("(N, 3)", "m, m, rad", "the object's pose"),
    "momentum": ("(N, 3)", "kg m/s, kg m/s, kg m^2/s",
                 "p_x, p_y and L_z about the world origin, robot and object (in space (N, 6): "
                 "p, then L)"),
    "momentum_object": ("(N, 3)", "kg m/s, kg m/s, kg m^2/s",
                        "the object's own p_x, p_y, L_z (in space (N, 6))"),
}  # fmt: skip

#: The arrays a run on a free-flying root adds (:attr:`ffdock.result.Result.spatial`); there :data:`SERIES`'
#: ``tip`` and ``tip_ref`` are (N, n_arms, 3) and ``momentum`` and ``momentum_object``
#: (N, 6), ``(p_x, p_y, p_z, L_x, L_y, L_z)``.
SPACE_SERIES = {
    "base_pose": ("(N, 7)", "m, -", "the base's position and unit quaternion (x, y, z, w)"),
    "obj_pose": ("(N, 7)", "m, -", "the object's position and unit quaternion (x, y, z, w)"),
}  # fmt: skip


def series_table() -> str:
    """The list of :data:`SERIES` and the mappings of series, shape and unit, for
    :class:`~ffdock.result.Result`'s docstring."""
    rows = [
        f"- ``{name}`` {shape}, {unit}: {what}." for name, (shape, unit, what) in SERIES.items()
    ]
    rows += [
        f"- ``{name}`` {shape}, {unit}: {what}; a run in space only (:attr:`ffdock.result.Result.spatial`)."
        for name, (shape, unit, what) in SPACE_SERIES.items()
    ]
    rows += [
        '- ``series["<part>.<output>"]`` (N, n_arms) for a part of each arm, (N,) for one of'
        " no arm, SI: every output of every part.",
        "- ``energy[<book>]`` (N,), J: the energy books; ``power[<book>]`` (N,), W: their rates.",
    ]
    return "\n".join(rows)


#: The two domains whose energy books close separately (:mod:`ffdock.books`).
DOMAINS = DOMAIN_NAMES

#: The bodies' stored energies, which the robot and the object hold in the physical domain:
#: the robot's kinetic energy (Pinocchio's ``v^T M v / 2``) and the object's.
BODY_BOOKS = (
    Book(name="T_robot", domain="physical", kind="stored", source="kinetic", label="robot"),
    Book(name="T_object", domain="physical", kind="stored", source="kinetic", label="object"),
)


#: The powers :meth:`ffdock.result.Result.summary` reads, by their books' ``power`` names: the actuators'
#: (its peak actuator power). A summary-only run takes from the solver's dense output the
#: rates of these books alone (:func:`~ffdock.collect.rate_states`).
SUMMARY_POWERS = ("P_actuator",)


def arm_books(scenario: Scenario) -> tuple[Book, ...]:
    """The books each arm's shipped parts declare, in the order of ``energy.csv``'s per-arm
    columns: its contact's (``[contact] law``), then its controller's (``[controller] law``).
    A run's own list, with every part's (a user's parts' too), is :attr:`ffdock.result.Result.books`."""
    return (*scenario.contact.BOOKS, *scenario.controller.BOOKS)


def part_books(system: DockingSystem) -> tuple[tuple[str, Book], ...]:
    """Every book the system's parts declare, in layout order, with the tip of the part's
    arm (``""`` for a part of no arm): what :attr:`ffdock.result.Result.books` holds."""
    tips = system.robot.tips
    return tuple(
        ("" if part.arm is None else tips[part.arm], book)
        for part in system.parts
        for book in part.books
    )


def book_series(tip: str, book: Book) -> str:
    """The name of a book's energy series: ``<name>_<tip>``, or ``<name>`` for a part of no arm."""
    return f"{book.name}_{tip}" if tip else book.name


def power_series(tip: str, book: Book) -> str:
    """The name of a book's power series (:attr:`ffdock.books.Book.power`, per arm as
    :func:`book_series`)."""
    return f"{book.power}_{tip}" if tip else book.power


def csv_columns(
    labels: tuple[str, ...], *, spatial: bool = False
) -> list[tuple[str, Callable[[Result], np.ndarray]]]:
    """The columns of ``trajectory.csv`` for arms with these labels: (name, series of a Result).

    ``t, phase``; per arm its reference and actual tip ``x_ref_<a>, y_ref_<a>, x_<a>,
    y_<a>``; the arms' normal forces ``F_<a>`` (contact law); their gains
    ``gamma_<a>`` (force-limit law); the base pose ``base_x, base_y, base_phi``; the
    object's ``obj_x, obj_y, obj_phi``; the total momentum ``p_x, p_y, L_z``. For the
    paper's two arms labelled R and L: 23 columns.

    A run in space (``spatial``, :attr:`ffdock.result.Result.spatial`) adds each tip's
    ``z_ref_<a>`` and ``z_<a>``, gives the poses as positions and unit quaternions
    (``base_x, base_y, base_z, base_qx, base_qy, base_qz, base_qw``, the object's ``obj_...``
    likewise) and the momentum as 3-vectors ``p_x, p_y, p_z, L_x, L_y, L_z``: 38 columns for
    two arms.
    """

    def col(name: str, k: int, j: int | None = None):
        if j is None:
            return lambda r: getattr(r, name)[:, k]
        return lambda r: getattr(r, name)[:, k, j]

    axes = ("x", "y", "z") if spatial else ("x", "y")
    columns = [("t", lambda r: r.t), ("phase", lambda r: r.phase)]
    for k, a in enumerate(labels):
        columns += [(f"{c}_ref_{a}", col("tip_ref", k, j)) for j, c in enumerate(axes)]
        columns += [(f"{c}_{a}", col("tip", k, j)) for j, c in enumerate(axes)]
    columns += [(f"F_{a}", col("force", k)) for k, a in enumerate(labels)]
    columns += [(f"gamma_{a}", col("gamma", k)) for k, a in enumerate(labels)]
    if spatial:
        pose = ("x", "y", "z", "qx", "qy", "qz", "qw")
        groups = (("base_pose", tuple(f"base_{c}" for c in pose)),
                  ("obj_pose", tuple(f"obj_{c}" for c in pose)),
                  ("momentum", ("p_x", "p_y", "p_z", "L_x", "L_y", "L_z")))  # fmt: skip
    else:
        groups = (("base", ("base_x", "base_y", "base_phi")),
                  ("obj", ("obj_x", "obj_y", "obj_phi")),
                  ("momentum", ("p_x", "p_y", "L_z")))  # fmt: skip
    for group, names in groups:
        columns += [(name, col(group, j)) for j, name in enumerate(names)]
    return columns


def rotor_columns() -> list[tuple[str, Callable[[Result], np.ndarray]]]:
    """The columns ``trajectory.csv`` adds for a robot with a momentum wheel: the rotor's
    absolute rate ``rotor_rate`` (rad/s) and the motor's torque ``rotor_torque`` (N m)."""
    return [
        ("rotor_rate", lambda r: r.series["attitude.rotor_rate"]),
        ("rotor_torque", lambda r: r.series["attitude.rotor_torque"]),
    ]


#: The totals each domain's books add up to, as ``<domain>_<total>`` series.
BOOK_TOTALS = ("stored", "work", "dissipated")


def energy_columns(
    tips: tuple[str, ...], books: tuple[Book, ...] | tuple[tuple[str, Book], ...]
) -> list[str]:
    """The columns of ``energy.csv`` after ``t`` (J): the bodies' ``T_robot, T_object``, each
    per-arm physical book's total over the arms (``V_contact, D_contact, W_actuator`` for the
    paper's parts), then per arm its books (``<name>_<tip>``; the physical domain's first),
    then the books of the parts of no arm (``<name>``), then each domain's residual.

    ``books`` are a run's (:attr:`ffdock.result.Result.books`: ``(tip, book)`` pairs), or books that every
    arm's parts declare (:func:`arm_books`)."""
    pairs = [
        item if isinstance(item, tuple) else (tip, item)
        for tip in (tips if books and not isinstance(books[0], tuple) else ("",))
        for item in books
    ]
    pairs = [(tip, b) for tip, b in pairs if b.kind != "power"]
    per_arm = [b for tip, b in pairs if tip]
    columns = [b.name for b in BODY_BOOKS]
    columns += list(dict.fromkeys(b.name for b in per_arm if b.domain == "physical"))
    for tip in tips:
        own = [b for t, b in pairs if t == tip]
        columns += [book_series(tip, b) for b in own if b.domain == "physical"]
        columns += [book_series(tip, b) for b in own if b.domain != "physical"]
    columns += [book_series("", b) for t, b in pairs if not t]
    return [*columns, *(f"residual_{domain}" for domain in DOMAINS)]


def _csv_text(columns: Mapping[str, np.ndarray], n: int) -> str:
    """A CSV file's text: a header and ``n`` rows of the series ``columns`` (name -> (n,)),
    numbers as ``repr(float)`` (they read back exactly), strings as they are."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    cells = [  # each column's cells as text, then the rows in one call of the csv module
        v[:n].tolist() if v.dtype.kind == "U" else list(map(repr, v[:n].astype(float).tolist()))
        for v in columns.values()
    ]
    writer.writerows(zip(*cells, strict=True))
    return buf.getvalue()
