"""From what the solver integrated to a :class:`~ffdock.result.Result`: the samples' pass
(:meth:`ffdock.system.DockingSystem.samples`), the parts' series and the energy books.

:func:`collect` turns the states on the sample grid, their rates and the modes they were
in into a :class:`~ffdock.result.Result` (the books' powers that need the state's
derivative are the rates of the books the solver integrated; :func:`rate_states` says
which states' rates it reads).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from . import dynamics as dy
from .body3 import object3_kinetic_energy, object3_momentum
from .capture import phase_labels
from .columns import BOOK_TOTALS, DOMAINS, SUMMARY_POWERS, book_series, part_books, power_series
from .grasp import object_kinetic_energy, object_momentum
from .result import Event, Result, _frozen
from .system import PHASES, DockingSystem

__all__ = ["collect", "rate_states"]


def _rate_books(system: DockingSystem):
    """The books whose powers are their states' rates (no ``rate`` output): (part, book, the
    state's index)."""
    for part in system.parts:
        for book in part.books:
            if book.kind in ("work", "dissipated") and not book.rate:
                yield part, book, part.states.start + part.state_names.index(book.source)


def rate_states(system: DockingSystem, summary_only: bool = False) -> np.ndarray:
    """The states whose rates the books' powers read, sorted: all that :func:`collect` reads of
    its ``dX`` (its ``rates``), or with ``summary_only`` those :meth:`ffdock.result.Result.summary` reads
    (:data:`~ffdock.columns.SUMMARY_POWERS`)."""
    return np.array(
        sorted(
            i
            for _, book, i in _rate_books(system)
            if not summary_only or book.power in SUMMARY_POWERS
        ),
        dtype=int,
    )


def _books(system: DockingSystem, X, dX, outputs, kinetic, T_object, rates=None):
    """The energy and power series (module docstring) from the samples: every book each part
    declares (:class:`ffdock.books.Book`), its power, and each domain's totals and residual.
    ``kinetic`` and ``T_object`` are the robot's and the object's kinetic energies (N,), J.
    ``rates``: the states whose rates ``dX`` holds (``None``: all); the powers of the others'
    books are left out."""
    rates = None if rates is None else set(rates.tolist())
    tips, energy, power = system.robot.tips, {}, {}
    energy["T_robot"], energy["T_object"] = kinetic, T_object
    sums = {d: {kind: [] for kind in BOOK_TOTALS} for d in DOMAINS}
    sums["physical"]["stored"] += [energy["T_robot"], energy["T_object"]]
    per_book: dict[str, list[np.ndarray]] = {}
    for part in system.parts:
        tip = "" if part.arm is None else tips[part.arm]

        def output(name, part=part):
            return outputs[:, part.outputs.start + part.output_names.index(name)]

        for book in part.books:
            if book.kind == "power":
                power[power_series(tip, book)] = output(book.source)
                continue
            if book.kind == "stored":
                series = output(book.source)
            else:
                i = part.states.start + part.state_names.index(book.source)
                series = X[:, i]
                if book.rate:
                    power[power_series(tip, book)] = output(book.rate)
                elif rates is None or i in rates:
                    power[power_series(tip, book)] = dX[:, i]
            energy[book_series(tip, book)] = series
            sums[book.domain][book.kind].append(book.sign * series)
            if book.domain == "physical" and tip:
                per_book.setdefault(book.name, []).append(series)
    for name, series in per_book.items():  # each per-arm physical book's total over the arms
        energy[name] = sum(series)
    zero = np.zeros_like(kinetic)
    for domain, kinds in sums.items():
        stored, work, dissipated = (sum(kinds[k], zero) for k in BOOK_TOTALS)
        energy[f"{domain}_stored"], energy[f"{domain}_work"] = stored, work
        energy[f"{domain}_dissipated"] = dissipated
        energy[f"residual_{domain}"] = stored - stored[:1] - work + dissipated
    return {k: _frozen(v) for k, v in energy.items()}, {k: _frozen(v) for k, v in power.items()}


def collect(
    system: DockingSystem,
    t: np.ndarray,
    X: np.ndarray,
    dX: np.ndarray,
    modes: list[np.ndarray] | np.ndarray,
    *,
    rates: np.ndarray | None = None,
    events: tuple[Event, ...],
    status: str,
    message: str = "",
    t_fail: float | None = None,
    nfev: int = 0,
    n_pieces: int = 0,
    wall_time_s: float = 0.0,
    samples: dict[str, np.ndarray] | None = None,
) -> Result:
    """The :class:`Result` of the samples ``X`` (N, n_state), their rates ``dX`` (N, n_state),
    at times ``t`` in ``modes`` (one per sample, or (N, n_modes)). ``rates``: the states whose
    rates ``dX`` holds (``None``: all; :func:`rate_states` gives those that the books read, or
    that the summary reads); the powers of the other states' books are left out of
    :attr:`ffdock.result.Result.power`. ``samples``: ``system.samples(t, X, modes)`` if the caller has
    them (:meth:`ffdock.system.DockingSystem.samples`)."""
    sc, robot, n = system.scenario, system.robot, t.size
    modes = np.ascontiguousarray(modes, dtype=np.intc).reshape(n, system.n_modes)
    if samples is None:
        samples = system.samples(t, X, modes)
    outputs = samples["outputs"]
    series = {}
    for part in system.parts:
        for j, name in enumerate(part.output_names):
            key, column = f"{part.kind}.{name}", outputs[:, part.outputs.start + j]
            if part.arm is None:
                series[key] = column
            else:
                series.setdefault(key, np.empty((n, system.n_arms)))[:, part.arm] = column
    series = {key: _frozen(value) for key, value in series.items()}
    robot_states = system.part("robot").states.start
    obj = system.part("object").states
    qm = X[:, robot_states : robot_states + robot.nv]
    q = dy.configuration(robot, qm)
    mom_robot, tip = samples["momentum"], samples["tip"]
    tip_ref, base, space = system.reference_position(t, X), qm[:, :3], {}
    if system.space:  # the arms and the object in space
        pose, T_object, mom_obj, space = _object_in_space(system, X[:, obj])
        base = _heading(system, samples)
        space["base_pose"] = q[:, :7]
        mom_robot = samples["momentum_3d"]
        series["contact.tangential"] = _frozen(
            np.hypot(series["contact.tangential_1"], series["contact.tangential_2"])
        )
    else:
        pose, twist = X[:, obj.start : obj.start + 3], X[:, obj.start + 3 : obj.start + 6]
        mom_obj = object_momentum(sc.object, pose, twist)
        T_object = object_kinetic_energy(sc.object, twist)
    if robot.floating and not system.space:  # planar arms on a free flyer: a run in space
        tip, tip_ref, base, mom_obj, space = _in_space(system, q, samples, pose, tip_ref, mom_obj)
        mom_robot = samples["momentum_3d"]
    energy, power = _books(system, X, dX, outputs, samples["kinetic"], T_object, rates)
    phase = phase_labels(system.scenario.path, t, np.array(PHASES, dtype="<U5")[modes[:, 0]])
    return Result(
        scenario=sc,
        tips=robot.tips,
        labels=tuple(system.labels),
        urdf=robot.source,
        t=_frozen(t),
        phase=_frozen(phase),
        state=_frozen(X),
        q=_frozen(q),
        base=_frozen(base),
        tip=_frozen(tip),
        tip_ref=_frozen(tip_ref),
        force=series["contact.normal"],
        tangential=series["contact.tangential"],
        compression=series["contact.compression"],
        gamma=series["force_limit.gamma"],
        obj=_frozen(pose),
        momentum=_frozen(mom_robot + mom_obj),
        momentum_object=_frozen(mom_obj),
        series=series,
        energy=energy,
        power=power,
        books=part_books(system),
        faces=system.faces,
        F_lim=sc.force_limit.F_lim,
        events=events,
        status=status,
        message=message,
        t_fail=t_fail,
        nfev=nfev,
        n_pieces=n_pieces,
        wall_time_s=wall_time_s,
        **{name: _frozen(value) for name, value in space.items()},
    )


def _in_space(system: DockingSystem, q, samples, pose, tip_ref, mom_obj):
    """A free-flying robot's run in three dimensions: the tips in space (N, n_arms, 3), their
    references in the plane z = 0, the base's pose in the plane (its signal ``robot.base``: x, y
    and its heading, unwrapped), the object's planar momentum as ``(p, L)`` (N, 6), and the poses as positions
    and quaternions (N, 7): ``base_pose`` (Pinocchio's) and ``obj_pose`` (the plane's object,
    turned about z)."""
    robot = system.robot
    model, data = robot.model, robot.data()
    tip = np.empty((q.shape[0], system.n_arms, 3))
    for i, qi in enumerate(q):
        pin.framesForwardKinematics(model, data, qi)
        for k, f in enumerate(robot.tip_frames):
            tip[i, k] = data.oMf[f].translation
    base = _heading(system, samples)
    zeros = np.zeros(pose.shape[0])
    turn = Rotation.from_rotvec(np.column_stack([zeros, zeros, pose[:, 2]])).as_quat()
    momentum = np.column_stack([mom_obj[:, :2], zeros, zeros, zeros, mom_obj[:, 2]])
    space = {
        "base_pose": q[:, :7],
        "obj_pose": np.column_stack([pose[:, :2], zeros, turn]),
    }
    tip_ref = np.concatenate([tip_ref, np.zeros((*tip_ref.shape[:2], 1))], axis=2)
    return tip, tip_ref, base, momentum, space


def _heading(system: DockingSystem, samples) -> np.ndarray:
    """The base's pose in the plane (N, 3): its signal ``robot.base`` (x, y and its heading,
    the robot's own), the heading unwrapped."""
    base = system.signals.series(samples["signals"], "robot.base").copy()
    base[:, 2] = np.unwrap(base[:, 2])
    return base


def _object_in_space(system: DockingSystem, states: np.ndarray):
    """The object's series in space from its states (N, 12): its pose in the plane (N, 3),
    the centre's x and y and its heading (the angle of its x-axis about z, unwrapped), its
    kinetic energy (N,) and momentum ``(p, L)`` (N, 6) (Pinocchio's, :mod:`ffdock.body3`),
    and its pose as position and quaternion ``obj_pose`` (N, 7; scipy's and Pinocchio's
    order, ``x, y, z, w``)."""
    body = system.body.kernel()
    R = Rotation.from_rotvec(states[:, 3:6])
    x_axis = R.apply([1.0, 0.0, 0.0])
    heading = np.unwrap(np.arctan2(x_axis[:, 1], x_axis[:, 0]))
    pose = np.column_stack([states[:, :2], heading])
    space = {"obj_pose": np.column_stack([states[:, :3], R.as_quat()])}
    return pose, object3_kinetic_energy(body, states), object3_momentum(body, states), space
