"""A run's result: its series, sampled from the parts, its energy books, its summary and files.

:func:`ffdock.collect.collect` turns what :func:`ffdock.simulate.simulate` integrated (the
states on the sample grid, their rates and the modes they were in) into a
:class:`Result`: one compiled pass over the samples
(:meth:`ffdock.system.DockingSystem.samples`: per sample a Pinocchio pass for the
tips, the robot's momentum and kinetic energy, then the compiled parts, without the
closed loop's solve), so every series is the parts' own law at that sample. The
powers of the energy books that need the state's derivative (the controllers'
ports) are the rates of the books the solver integrated, from its dense output
(:mod:`ffdock.simulate`). Arrays are time-major and read-only.

The energy books (:attr:`Result.energy`, J, and :attr:`Result.power`, W), per
domain, each element named after its arm's tip:

- physical: stored ``T_robot`` (Pinocchio's ``v^T M v / 2``), ``T_object`` and each
  contact's ``V_contact``; the actuators' work ``W_actuator`` in; each contact's
  dissipated ``D_contact``;
- controller: stored ``V_controller`` (``M_c |e|^2 / 2 + K_c |z|^2 / 2``),
  ``T_foundation``, ``V_foundation``; the work in ``W_reference - W_measurement +
  W_drive - W_feedback + W_law`` (the reference and measurement ports, the
  foundation's drive and feedback, which are not one power bond, and the force-limit
  law's modulation); dissipated ``D_controller`` and ``D_foundation``.

The works and dissipations are integrated by the solver with the state; for each
domain ``stored(t) - stored(0) - work(t) + dissipated(t)`` is its residual, which
:meth:`Result.energy_residual` reports relative to the largest energy exchanged.

What is derived from the parts (the ``parts`` of :class:`ffdock.system.DockingSystem`):
:attr:`Result.series` holds every per-arm output of every part as
``"<part>.<output>"`` (e.g. ``"contact.normal"``, ``"force_limit.gamma"``),
``(N, n_arms)``; the columns of ``trajectory.csv`` (:func:`~ffdock.columns.csv_columns`) and the
per-arm figures of :meth:`Result.summary` follow the arms and their labels.

A run's :class:`Event` and :class:`Note` records are defined in ``ffdock._records`` and
imported from here.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ._records import Event, Note, face_entries, face_from_entries
from ._version import __version__
from .books import Book
from .columns import (
    BOOK_TOTALS,
    DOMAINS,
    SERIES,
    SPACE_SERIES,
    SUMMARY_POWERS,
    _csv_text,
    csv_columns,
    energy_columns,
    rotor_columns,
    series_table,
)
from .errors import InputError, InstallError, show
from .grasp import Face
from .io import atomic_write_bytes, atomic_write_text, json_default, mark, same_array
from .path_end import path_end_error
from .scenario import Scenario, scenario_from_dict, scenario_to_dict
from .system import IMPULSE_STATES, PHASES

__all__ = ["SERIES", "SPACE_SERIES", "Event", "Note", "Result"]


def _frozen(a) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True, kw_only=True)
class Result:
    """A run, sampled every ``scenario.solver.sample_dt`` (time-major arrays, read-only).

    Arms are indexed as ``tips`` (the scenario's order). All quantities are SI,
    world frame, angles in radians. Its series, each with its shape and unit:

    {series}

    :meth:`Result.plot` draws any of the figures ``ffdock dock`` writes.
    """

    scenario: Scenario
    tips: tuple[str, ...]
    """The arms' tip frames."""
    labels: tuple[str, ...]
    """The arms' short names in column names."""
    urdf: str
    """The robot's URDF."""
    t: np.ndarray
    """(N,) sample times, s."""
    phase: np.ndarray
    """(N,) the manoeuvre's phase, ``"grasp"``, ``"dock"`` or (after the path, in a run
    with ``trajectory.hold``) ``"hold"``."""
    state: np.ndarray
    """(N, n_state) full state, laid out as the ``parts`` of :class:`~ffdock.system.DockingSystem`."""
    q: np.ndarray
    """(N, nq) Pinocchio configurations of the robot."""
    base: np.ndarray
    """(N, 3) base pose (X_CM, Y_CM, phi)."""
    tip: np.ndarray
    """(N, n_arms, 2) actual tip positions [sample, arm, xy]."""
    tip_ref: np.ndarray
    """(N, n_arms, 2) reference tip positions."""
    force: np.ndarray
    """(N, n_arms) normal (gripping) force magnitudes, N."""
    tangential: np.ndarray
    """(N, n_arms) pad forces along the face tangent, N."""
    compression: np.ndarray
    """(N, n_arms) compression, m (negative: tip off the face)."""
    gamma: np.ndarray
    """(N, n_arms) foundation compensation gain set by the force-limit law (Eq 14)."""
    obj: np.ndarray
    """(N, 3) object pose."""
    momentum: np.ndarray
    """(N, 3) total p_x, p_y (kg m/s) and L_z about the world origin (kg m^2/s), robot + object."""
    momentum_object: np.ndarray
    """(N, 3) the object's own p_x, p_y, L_z."""
    series: Mapping[str, np.ndarray] = field(default_factory=dict)
    """Every output of every part, ``"<part>.<output>"`` -> (N, n_arms) for a part of each arm,
    (N,) for a part of no arm."""
    energy: Mapping[str, np.ndarray] = field(default_factory=dict)
    """The energy books (:data:`~ffdock.columns.DOMAINS`), J, (N,) each: every element's stored energy, its
    dissipated energy and each port's work since t = 0, by ``energy_columns`` name."""
    power: Mapping[str, np.ndarray] = field(default_factory=dict)
    """The powers (W, (N,) each), each book's rate: through each arm's ports
    ``P_actuator_<tip>`` (into the robot), ``P_contact_<tip>`` (into the contact),
    ``P_reference_<tip>``, ``P_measurement_<tip>``, ``P_drive_<tip>`` (into the foundation),
    ``P_feedback_<tip>``, ``P_law_<tip>``; dissipated ``P_dissipated_<element>_<tip>``."""
    books: tuple[tuple[str, Book], ...] = ()
    """Every energy book the run's parts declare, in layout order, with the tip of the part's
    arm (``""`` for a part of no arm): what :attr:`energy` and :attr:`power` name."""
    faces: tuple[Face, ...]
    """The face each arm presses, in the object's frame."""
    F_lim: float
    """Force limit, N."""
    events: tuple[Event, ...]
    status: str
    """``"ok"`` or ``"failed"``."""
    message: str = ""
    """Why the run failed (empty if it did not)."""
    t_fail: float | None = None
    warnings: tuple[Note, ...] = ()
    """What the run shows of conditions the model does not describe (:mod:`ffdock.checks`)."""
    nfev: int = 0
    """Right-hand-side evaluations by the solver."""
    n_pieces: int = 0
    wall_time_s: float = 0.0
    """Wall time spent in :func:`ffdock.simulate.simulate`, s."""
    base_pose: np.ndarray | None = None
    """(N, 7) a free-flying base's position (m) and unit quaternion ``(x, y, z, w)``; None in
    the plane."""
    obj_pose: np.ndarray | None = None
    """(N, 7) the object's position (m) and unit quaternion, in a run in space; None in the
    plane."""

    @property
    def spatial(self) -> bool:
        """Whether the run is in three dimensions (a free-flying root): its tips are (N, n_arms,
        3), its momenta (N, 6), and :attr:`base_pose` and :attr:`obj_pose` are given."""
        return self.base_pose is not None

    def attitude(self) -> tuple[np.ndarray, np.ndarray]:
        """The base's rotation since t = 0: its angle (N,), rad, in [0, pi], and its unit axis
        (N, 3), world frame; ``R(t) R(0)^T`` as a rotation vector (scipy's). The axis is zero
        where the angle is below 1e-12 rad, where round-off (1e-16) would choose it. In the
        plane, the axis is z and the angle ``|phi - phi(0)|``."""
        if self.spatial:
            R = Rotation.from_quat(np.array(self.base_pose[:, 3:7]))
            turn = (R * R[0].inv()).as_rotvec() if len(R) else np.zeros((0, 3))
        else:
            turn = np.zeros((self.t.size, 3))
            turn[:, 2] = self.base[:, 2] - self.base[:1, 2]
        angle = np.linalg.norm(turn, axis=1)
        axis = np.divide(
            turn, angle[:, None], out=np.zeros_like(turn), where=angle[:, None] > 1e-12
        )
        return angle, axis

    def plot(self, name: str):
        """The figure ``name`` of this run, a matplotlib :class:`~matplotlib.figure.Figure`
        (drawn as ``ffdock dock`` writes it: :func:`ffdock.plots.figure`).

        ``name`` is the file's stem, e.g. ``"fig15_gripper_force"``; another name is a
        one-line :class:`~ffdock.errors.InputError` that lists this run's. Save it with
        ``fig.savefig(path)``; in a notebook, it shows as the cell's value.
        """
        from .plots import figure

        return figure(self, name)

    @property
    def friction_ratio(self) -> np.ndarray:
        """(N, n_arms) ``|F_t| / F``, the friction coefficient a friction grasp would need (nan without force)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.force > 0, np.abs(self.tangential) / self.force, np.nan)

    def tracking_error(self) -> np.ndarray:
        """(N, n_arms) distance between actual and reference tip, m."""
        return np.linalg.norm(self.tip - self.tip_ref, axis=-1)

    def impulse(self) -> np.ndarray:
        """The impulse of the forces from outside the system since t = 0 (:mod:`ffdock.external`),
        ``(N, 3)``: linear (kg m/s, world) and angular about the world origin (kg m^2/s), as
        :attr:`momentum`; zero where no part applies one."""
        if "impulse.p_x" not in self.series:
            return np.zeros_like(self.momentum)
        J = np.column_stack([self.series[f"impulse.{k}"] for k in IMPULSE_STATES])
        if self.spatial:  # the plane's (p_x, p_y, L_z) in (p, L)
            return np.column_stack([J[:, :2], np.zeros((J.shape[0], 3)), J[:, 2]])
        return J

    def momentum_drift(self) -> dict[str, float]:
        """Largest drift of the total momentum's balance ``p(t) - p(0) - impulse(t)``
        (:meth:`impulse`; zero without forces from outside), absolute and relative to the
        largest of the initial total momentum, the largest the object carried and the largest
        impulse."""
        impulse = self.impulse()
        balance = self.momentum - impulse
        k = 3 if self.spatial else 2  # the linear entries: (p_x, p_y[, p_z]), then L

        def largest(a):
            return float(np.linalg.norm(a, axis=1).max()) if a.size else 0.0

        p_scale = max(largest(self.momentum[:1, :k]), largest(self.momentum_object[:, :k]),
                      largest(impulse[:, :k]), 1e-300)  # fmt: skip
        l_scale = max(largest(self.momentum[:1, k:]), largest(self.momentum_object[:, k:]),
                      largest(impulse[:, k:]), 1e-300)  # fmt: skip
        lin, ang = (
            largest(balance[:, :k] - balance[0, :k]),
            largest(balance[:, k:] - balance[0, k:]),
        )
        return {
            "linear_abs": lin,
            "angular_abs": ang,
            "linear_rel": lin / p_scale,
            "angular_rel": ang / l_scale,
        }

    def energy_residual(self) -> dict[str, float]:
        """Each domain's largest ``|stored - stored(0) - work + dissipated|`` over the run,
        relative to the largest of ``|stored - stored(0)|``, ``|work|`` and ``dissipated``."""
        out = {}
        for domain in DOMAINS:
            stored, work, dissipated = (self.energy[f"{domain}_{k}"] for k in BOOK_TOTALS)
            scale = max(
                float(np.abs(stored - stored[0]).max()),
                float(np.abs(work).max()),
                float(np.abs(dissipated).max()),
                1e-300,
            )
            out[domain] = float(np.abs(self.energy[f"residual_{domain}"]).max()) / scale
        return out

    def energy_summary(self) -> dict[str, float]:
        """Energy dissipated over the run by domain (J) and the actuators' peak power (W)."""
        peak = max(
            float(np.abs(v).max())
            for k, v in self.power.items()
            if k.startswith(tuple(f"{name}_" for name in SUMMARY_POWERS))
        )
        return {
            "dissipated_physical_J": float(self.energy["physical_dissipated"][-1]),
            "dissipated_controller_J": float(self.energy["controller_dissipated"][-1]),
            "peak_actuator_power_W": peak,
        }

    def _attitude_summary(self) -> dict | None:
        """In space, the base's rotation since t = 0 (:meth:`attitude`), the heading's
        ``base_rotation`` being its turn about z alone: its angle at the end and its largest
        (deg, >= 0), when, and its axis at the end (world); None in the plane."""
        if not self.spatial or not self.t.size:
            return None
        angle, axis = self.attitude()
        i = int(np.argmax(angle))
        return {"end_deg": math.degrees(float(angle[-1])), "peak_deg": math.degrees(float(angle[i])),
                "peak_t": float(self.t[i]), "axis_end": [float(a) for a in axis[-1]]}  # fmt: skip

    def peak_base_rotation(self) -> tuple[float, float | None]:
        """The base's largest rotation from its initial angle (rad, signed) and when (s).

        ``(0.0, None)`` for a run without samples.
        """
        if not self.t.size:
            return 0.0, None
        turn = self.base[:, 2] - self.base[0, 2]
        i = int(np.argmax(np.abs(turn)))
        return float(turn[i]), float(self.t[i])

    def first_time_at_F_lim(self) -> dict[str, float | None]:
        """When each arm's normal force first reached F_lim, s (None: never).

        The earlier of the first sample at or above F_lim and the arm's first
        ``force_control_on`` event (which the solver locates between samples).
        """
        out = {}
        for k, name in enumerate(self.tips):
            hit = np.nonzero(self.force[:, k] >= self.F_lim)[0]
            known = [e.t for e in self.events if e.kind == "force_control_on" and e.arm == name]
            if hit.size:
                known.append(float(self.t[hit[0]]))
            out[name] = min(known) if known else None
        return out

    def arm_summary(self) -> dict[str, dict]:
        """What happened to each arm's grasp, by tip name (``summary.json``'s ``arms``).

        ``contact_lost``: each loss of contact, ``{"t", "phase", "back"}`` (when it came
        back, None if it did not); ``slip``: the first ``slip_on`` (s, None if it never
        slipped), the first while docking, the number of slips and the total slip distance
        (m; None for a tangential law that cannot slip); ``crush``: the first crush event
        (s, None if none); ``touches`` and ``releases``: each contact made and each lost
        (``contact_on``; ``contact_lost`` or ``grasp_lost``), ``{"t", "v_n"}``, its time (s) and
        the normal velocity of the tip into its face there (m/s, ``Event.v_n``).
        """
        tr = self.scenario.trajectory
        t0 = tr.t0
        distance = self.series.get("contact.slip_distance")
        out = {}
        for k, name in enumerate(self.tips):
            mine = [e for e in self.events if e.arm == name]
            lost = []
            for i, e in enumerate(mine):
                if e.kind in ("contact_lost", "grasp_lost"):
                    back = next((f.t for f in mine[i + 1 :] if f.kind == "contact_on"), None)
                    phase = PHASES[sum(e.t >= t for t in tr.phase_ends[:-1])]
                    lost.append({"t": e.t, "phase": phase, "back": back})
            slips = [e.t for e in mine if e.kind == "slip_on"]
            crush = [e.t for e in mine if e.kind == "crush"]
            out[name] = {
                "contact_lost": lost,
                "slip": {
                    "first": slips[0] if slips else None,
                    "first_docking": next((t for t in slips if t >= t0), None),
                    "count": len(slips),
                    "distance_m": (
                        float(distance[-1, k]) if distance is not None and self.t.size else None
                    ),
                },
                "crush": crush[0] if crush else None,
                "touches": [{"t": e.t, "v_n": e.v_n} for e in mine if e.kind == "contact_on"],
                "releases": [
                    {"t": e.t, "v_n": e.v_n}
                    for e in mine
                    if e.kind in ("contact_lost", "grasp_lost")
                ],
            }
        return out

    def summary(self) -> dict:
        """Headline figures of the run (what ``summary.json`` holds), per arm by tip name."""
        dock = self.phase == "dock"
        docking_force = {}
        for k, name in enumerate(self.tips):
            f = self.force[dock, k]
            docking_force[name] = (
                {"min": float(f.min()), "max": float(f.max()), "mean": float(f.mean())}
                if f.size
                else None
            )
        err = self.tracking_error()
        tracking = {
            ph: {
                name: (float(err[self.phase == ph, k].max()) if np.any(self.phase == ph) else None)
                for k, name in enumerate(self.tips)
            }
            for ph in PHASES[: len(self.scenario.trajectory.phase_ends)]
        }
        kinds = {e.kind for e in self.events}
        arms = self.arm_summary()
        turn = float(self.base[-1, 2] - self.base[0, 2]) if self.t.size else 0.0
        peak, t_peak = self.peak_base_rotation()
        return {
            "scenario": self.scenario.name,
            "status": self.status,
            "t_fail": self.t_fail,
            "reason": self.message,
            "t_end": float(self.t[-1]) if self.t.size else 0.0,
            "F_lim": self.F_lim,
            "first_time_at_F_lim": self.first_time_at_F_lim(),
            "docking_force": docking_force,
            "max_tracking_error": tracking,
            "base_rotation_end_rad": turn,
            "base_rotation_end_deg": math.degrees(turn),
            "base_rotation_peak_rad": peak,
            "base_rotation_peak_deg": math.degrees(peak),
            "base_rotation_peak_t": t_peak,
            "base_attitude": self._attitude_summary(),
            "momentum_drift": self.momentum_drift() if self.t.size else None,
            "path_end_error": path_end_error(self),
            "energy_residual": self.energy_residual() if self.t.size else None,
            "energy": self.energy_summary() if self.t.size else None,
            "grasp_lost": "grasp_lost" in kinds
            or any(e["phase"] != "grasp" for a in arms.values() for e in a["contact_lost"]),
            "arms": arms,
            "crushed": "crush" in kinds,
            "events": [{"t": e.t, "kind": e.kind, "arm": e.arm} for e in self.events],
            "warnings": [w._asdict() for w in self.warnings],
            **self._rotor_summary(),
            "n_pieces": self.n_pieces,
            "nfev": self.nfev,
            "wall_time_s": self.wall_time_s,
        }

    def _rotor_summary(self) -> dict:
        """``{"rotor": ...}`` for a robot with a momentum wheel (:mod:`ffdock.attitude`): the
        rotor's largest rate (rad/s), momentum (N m s) and torque (N m), the law's limits and
        the time spent at each; ``{}`` without a wheel."""
        if "attitude.rotor_rate" not in self.series or not self.t.size:
            return {}
        s, att = self.series, self.scenario.attitude
        out = {
            "law": att.law,
            "peak_rate_rad_s": float(np.abs(s["attitude.rotor_rate"]).max()),
            "peak_momentum_Nms": float(np.abs(s["attitude.rotor_momentum"]).max()),
            "peak_torque_Nm": float(np.abs(s["attitude.rotor_torque"]).max()),
        }
        if att.law == "reaction_wheel":
            out["torque_max_Nm"], out["momentum_max_Nms"] = att.torque_max, att.momentum_max
        return {"rotor": out}

    def columns(self) -> list[tuple[str, Callable[[Result], np.ndarray]]]:
        """The columns of this run's ``trajectory.csv``: :func:`~ffdock.columns.csv_columns`, then for a robot
        with a momentum wheel :func:`~ffdock.columns.rotor_columns`."""
        extra = rotor_columns() if "attitude.rotor_rate" in self.series else []
        return [*csv_columns(self.labels, spatial=self.spatial), *extra]

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write ``trajectory.csv``, ``energy.csv``, ``trajectory.npz`` and ``summary.json``.

        Each file is written atomically (a reader never sees a half-written one), and
        the directory is marked as ffdock's (:func:`ffdock.io.mark`). ``trajectory.npz``
        holds every array of the run and, as ``meta`` (a JSON text), the rest: the
        scenario, the arms, the faces, the events, the status, so that
        :meth:`Result.load` gives back this result. Returns the paths written, by name.
        """
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        columns = self.columns()
        energy = energy_columns(self.tips, self.books)
        paths = {
            "csv": directory / "trajectory.csv",
            "energy": directory / "energy.csv",
            "npz": directory / "trajectory.npz",
            "summary": directory / "summary.json",
        }
        mark(directory, [p.name for p in paths.values()])
        atomic_write_text(
            paths["csv"], _csv_text({name: get(self) for name, get in columns}, self.t.size)
        )
        atomic_write_text(
            paths["energy"],
            _csv_text({"t": self.t, **{name: self.energy[name] for name in energy}}, self.t.size),
        )
        npz = io.BytesIO()
        arrays = {name: getattr(self, name) for name in SERIES}
        if self.spatial:
            arrays.update({name: getattr(self, name) for name in SPACE_SERIES})
        books = {**self.series, **self.energy, **self.power}
        clash = (set(arrays) | {"columns", "meta"}) & set(books)
        if clash or len(books) != len(self.series) + len(self.energy) + len(self.power):
            raise AssertionError(f"trajectory.npz: series names collide: {sorted(clash)}")
        np.savez_compressed(
            npz, columns=np.array([name for name, _ in columns]), meta=np.array(self._meta()),
            **arrays, **books,
        )  # fmt: skip
        atomic_write_bytes(paths["npz"], npz.getvalue())
        summary = self.summary()
        summary["scenario_values"] = scenario_to_dict(self.scenario)
        atomic_write_text(
            paths["summary"],
            json.dumps(summary, indent=2, allow_nan=False, default=json_default) + "\n",
        )
        return paths

    def _meta(self) -> str:
        """What ``trajectory.npz`` holds besides the arrays, as JSON text (:meth:`load`)."""
        meta = {
            "format": NPZ_FORMAT,
            "version": __version__,
            "scenario": scenario_to_dict(self.scenario),
            "tips": list(self.tips),
            "labels": list(self.labels),
            "urdf": self.urdf,
            "faces": [face_entries(f) for f in self.faces],
            "F_lim": self.F_lim,
            "events": [list(e) for e in self.events],
            "status": self.status,
            "message": self.message,
            "t_fail": self.t_fail,
            "warnings": [list(w) for w in self.warnings],
            "nfev": self.nfev,
            "n_pieces": self.n_pieces,
            "wall_time_s": self.wall_time_s,
            "series": list(self.series),
            "energy": list(self.energy),
            "power": list(self.power),
            "books": [[tip, dataclasses.asdict(book)] for tip, book in self.books],
        }
        return json.dumps(meta, allow_nan=False, default=json_default)

    @classmethod
    def load(cls, directory: str | Path) -> Result:
        """Read back the run that :meth:`save` (or ``ffdock dock``) wrote into ``directory``.

        Every array, the scenario, the arms, the events and the status come from its
        ``trajectory.npz``; the result equals the one that was saved (``==``), a failed
        run's included.

        Raises
        ------
        InputError
            ``directory`` has no ``trajectory.npz`` that ffdock wrote.
        """
        directory = Path(directory)
        path = directory / "trajectory.npz"
        accepted = "expected a directory written by `ffdock dock` or Result.save"
        try:
            found = path.is_file()
        except (OSError, ValueError) as exc:
            raise InputError(
                show(str(directory)), f"is not a usable path ({exc})", accepted
            ) from None
        if not found:
            wrong = "has no trajectory.npz" if directory.is_dir() else "is not a directory"
            raise InputError(str(directory), wrong, accepted)
        try:
            with np.load(path, allow_pickle=False) as npz:
                if "meta" not in npz.files:
                    raise InputError(
                        str(path), "has no 'meta' entry (written by an older ffdock)",
                        "expected one that this ffdock's Result.save wrote; run the scenario again",
                    )  # fmt: skip
                meta = json.loads(str(npz["meta"]))
                arrays = {name: npz[name] for name in npz.files if name not in ("meta", "columns")}
        except (OSError, ValueError, KeyError) as exc:
            raise InputError(str(path), f"cannot be read ({exc})", accepted) from None
        form = meta.get("format") if isinstance(meta, dict) else None
        if form != NPZ_FORMAT:
            raise InputError(
                str(path), f"has the meta format {show(form)}", f"expected {NPZ_FORMAT}"
            )
        missing = [
            n
            for n in (*SERIES, *meta["series"], *meta["energy"], *meta["power"])
            if n not in arrays
        ]
        if missing:
            raise InputError(str(path), f"lacks the arrays {show(missing)}", accepted)
        scenario = scenario_from_dict(meta["scenario"], where=f"{path}: meta.scenario")
        return cls(
            scenario=scenario,
            tips=tuple(meta["tips"]),
            labels=tuple(meta["labels"]),
            urdf=meta["urdf"],
            **{name: _frozen(arrays[name]) for name in SERIES},
            **{name: _frozen(arrays[name]) for name in SPACE_SERIES if name in arrays},
            series={name: _frozen(arrays[name]) for name in meta["series"]},
            energy={name: _frozen(arrays[name]) for name in meta["energy"]},
            power={name: _frozen(arrays[name]) for name in meta["power"]},
            books=tuple((tip, Book(**book)) for tip, book in meta["books"]),
            faces=tuple(face_from_entries(*f) for f in meta["faces"]),
            F_lim=meta["F_lim"],
            events=tuple(Event(*e) for e in meta["events"]),
            status=meta["status"],
            message=meta["message"],
            t_fail=meta["t_fail"],
            warnings=tuple(Note(*w) for w in meta.get("warnings", ())),
            nfev=meta["nfev"],
            n_pieces=meta["n_pieces"],
            wall_time_s=meta["wall_time_s"],
        )

    def __eq__(self, other: object) -> bool:
        """Equal when every field is: arrays element by element (and of the same dtype)."""
        if type(other) is not type(self):
            return NotImplemented
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if a is None or b is None:  # a run in the plane has no poses in space
                if a is not b:
                    return False
            elif isinstance(a, np.ndarray):
                if not same_array(a, b):
                    return False
            elif isinstance(a, Mapping):
                if list(a) != list(b) or not all(same_array(a[k], b[k]) for k in a):
                    return False
            elif a != b:
                return False
        return True

    def to_dataframe(self):
        """``trajectory.csv``'s columns (:func:`~ffdock.columns.csv_columns`) as a pandas DataFrame indexed by ``t``, s.

        Needs pandas (``pip install 'ffdock[data]'``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise InstallError(
                "pandas is not installed; Result.to_dataframe needs it: pip install 'ffdock[data]'"
            ) from None
        columns = self.columns()
        return pd.DataFrame(
            {name: get(self) for name, get in columns[1:]},
            index=pd.Index(self.t, name=columns[0][0]),
        )

    def _headline(self) -> list[tuple[str, str]]:
        """The rows of ``repr`` and ``_repr_html_``: (what, value)."""
        arms = ", ".join(
            f"{tip} ({label})" for tip, label in zip(self.tips, self.labels, strict=True)
        )
        rows = [("scenario", repr(self.scenario.name)), ("arms", arms), ("status", self.status)]
        if self.status != "ok":
            at = "" if self.t_fail is None else f" at t = {self.t_fail:.6g} s"
            rows.append(("failed", f"{self.message}{at}"))
        span = (
            f"{self.t[0]:.4g} .. {self.t[-1]:.4g} s, {self.t.size} samples"
            if self.t.size
            else "no samples"
        )
        rows.append(("span", span))
        rows.append(
            (
                "solver",
                f"{self.nfev} RHS evaluations, {self.n_pieces} pieces, {self.wall_time_s:.2f} s",
            )
        )
        if not self.t.size:
            return rows
        first = self.first_time_at_F_lim()
        rows.append((
            f"first F >= F_lim = {self.F_lim:g} N",
            ", ".join(f"{k} {'never' if t is None else f'{t:.2f} s'}" for k, t in first.items()),
        ))  # fmt: skip
        dock = self.phase == "dock"
        if dock.any():
            rows.append((
                "docking force",
                ", ".join(f"{tip} {self.force[dock, k].min():.1f} .. {self.force[dock, k].max():.1f} N"
                          for k, tip in enumerate(self.tips)),
            ))  # fmt: skip
        err = self.tracking_error()
        rows.append(
            (
                "max tracking error",
                ", ".join(
                    f"{tip} {100 * err[:, k].max():.2f} cm" for k, tip in enumerate(self.tips)
                ),
            )
        )
        peak, t_peak = self.peak_base_rotation()
        end = float(self.base[-1, 2] - self.base[0, 2])
        rows.append((
            "base rotation",
            f"end {math.degrees(end):.3f} deg, peak {math.degrees(peak):.2f} deg at {t_peak:.2f} s",
        ))  # fmt: skip
        return rows

    def __repr__(self) -> str:
        rows = self._headline()
        width = max(len(k) for k, _ in rows)
        return "<ffdock Result\n" + "\n".join(f"  {k:<{width}}  {v}" for k, v in rows) + ">"

    def _repr_html_(self) -> str:
        from html import escape

        cells = "".join(
            f"<tr><th style='text-align:left'>{escape(k)}</th><td style='text-align:left'>{escape(v)}</td></tr>"
            for k, v in self._headline()
        )
        return f"<table><caption>ffdock Result</caption>{cells}</table>"


Result.__doc__ = Result.__doc__.replace("{series}", series_table().replace("\n", "\n    "))

#: The layout of ``trajectory.npz``'s ``meta`` entry that :meth:`Result.load` reads.
NPZ_FORMAT = 1
