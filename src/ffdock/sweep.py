"""Parameter sweeps: the Cartesian product of scenario values, one simulation per run.

:func:`sweep` runs :func:`ffdock.simulate.simulate` once for every combination of
the values given per ``section.key``, each in a worker process, and collects one
row of summary figures per run (:func:`columns`). A run that fails is a row with
its status and reason, not the end of the sweep.

Where the runs go
-----------------
By default a :class:`concurrent.futures.ProcessPoolExecutor` of ``jobs`` worker
processes (started with ``spawn``, so they share nothing with the caller). Any
other :class:`concurrent.futures.Executor` can be passed instead, e.g. a Dask
cluster's::

    from distributed import Client
    client = Client("tcp://scheduler:8786")
    rows = sweep("my.toml", {"object.mass": [1, 10, 100]}, executor=client.get_executor())

A worker receives the scenario's path (or built-in name, or for a
:class:`~ffdock.scenario.Scenario` its plain-data form) and the overrides of its
run, never live objects, and loads the scenario itself: a worker on another
machine needs ffdock installed and the scenario file (and its URDF, if not the
paper's) at the same path.

Columns of ``sweep.csv``
------------------------
``index`` and one column per varied key, then (``_<label>``: one column per arm,
labelled as the scenario's ``robot.labels``, R and L for the paper's; SI units):

==================================  ==============================================
``status``, ``reason``, ``t_fail``  ``ok``, ``failed`` (a SimulationError at
                                    ``t_fail``, s), ``error`` (not run),
                                    ``interrupted``; why, in words
``in_band``, ``why_not``            the docking band verdict and every reason
                                    against it
``first_time_at_F_lim_*``           first time the normal force reached F_lim
                                    (the earlier of the solver's F_lim event and
                                    the first sample at or above it), s
``dock_F_min/max/mean_*``           normal force during the docking phase, N
``max_err_grasp/dock_*``            largest tip tracking error per phase, m
``base_rotation_deg``               base angle change at the end, degrees
``momentum_drift_*_rel``            largest change of total momentum, relative
``grasp_lost``, ``t_grasp_lost``    grasp-loss event and its first time, s
``crushed``, ``t_crush``            crush-limit event and its first time, s
``force_control_on_*``              first ``force_control_on`` event (Eq 14), s
``notes``                           e.g. force control starting late
``F_lim``, ``t0``, ``t_end``        the run's force limit, N; its t0 and the
                                    time reached, s
``nfev``, ``n_pieces``              right-hand-side evaluations, solver pieces
``wall_time_s``                     the worker's wall time, s (the only column
                                    that differs between executors)
==================================  ==============================================

The docking band
----------------
A run is *in band* when it finished, each arm's normal force first reached
``F_lim`` before ``t0``, and both forces stayed within ``band`` (default
[36, 45] N, the docking issue's) for the whole docking phase. Otherwise
``why_not`` says which of these failed, for which arm, and by how much.
"""

from __future__ import annotations

import contextlib
import csv
import io
import itertools
import json
import math
import multiprocessing
import numbers
import os
import re
import signal
import sys
import time
import tomllib
import traceback
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import CancelledError, Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from .errors import FfdockError, InputError, ModelError, ScenarioError, SimulationError, show
from .io import atomic_write_bytes, atomic_write_text

__all__ = [
    "BAND",
    "columns",
    "SweepResult",
    "parse_vary",
    "plot_force_band",
    "run_one",
    "sweep",
]

#: The docking issue's band for both normal forces during docking, N.
BAND = (36.0, 45.0)


def columns(labels: Sequence[str]) -> tuple[str, ...]:
    """Columns of ``sweep.csv`` after ``index`` and the varied keys, for arms with these labels."""

    def per_arm(*names):
        return tuple(f"{name}_{a}" for name in names for a in labels)

    return (
        "status", "reason", "t_fail", "in_band", "why_not",
        *per_arm("first_time_at_F_lim"),
        *(f"dock_F_{stat}_{a}" for a in labels for stat in ("min", "max", "mean")),
        *per_arm("max_err_grasp", "max_err_dock"),
        "base_rotation_deg", "momentum_drift_linear_rel", "momentum_drift_angular_rel",
        "grasp_lost", "t_grasp_lost", "crushed", "t_crush",
        *per_arm("force_control_on"),
        "notes", "F_lim", "t0", "t_end", "nfev", "n_pieces", "wall_time_s",
    )  # fmt: skip


#: Row statuses: finished; stopped by a SimulationError (figures up to ``t_fail``);
#: not run (bad input or a fault in the worker); not yet run; stopped by Ctrl-C.
STATUSES = ("ok", "failed", "error", "pending", "interrupted")

_UNITS = {
    "initial.base_x": "m",
    "initial.base_y": "m",
    "initial.base_phi_deg": "deg",
    "controller.K_c": "N/m",
    "controller.R_c": "N s/m",
    "controller.M_c": "kg",
    "foundation.M_f": "kg",
    "foundation.I_f": "kg m²",
    "foundation.K_f": "N/m",
    "foundation.R_f": "N s/m",
    "adaptive.F_lim": "N",
    "adaptive.K_GP": "1/N",
    "adaptive.K_GI": "1/(N s)",
    "adaptive.K_tau": "N/m",
    "adaptive.R_tau": "N s/m",
    "object.mass": "kg",
    "object.inertia": "kg m²",
    "contact.K_g": "N/m",
    "contact.R_g": "N s/m",
    "contact.K_p": "N/m",
    "contact.R_p": "N s/m",
    "contact.crush_limit": "N",
    "trajectory.t0": "s",
    "trajectory.t_end": "s",
    "trajectory.A": "m/s",
    "trajectory.R": "m/s",
    "solver.sample_dt": "s",
}


# --------------------------------------------------------------------------- worker


def _load(source: str | dict, overrides: Mapping[str, object]):
    from .scenario import apply_overrides, load_scenario, scenario_from_dict

    if isinstance(source, dict):
        doc = apply_overrides(source, overrides, where="scenario") if overrides else source
        return scenario_from_dict(doc, where="scenario")
    return load_scenario(source, overrides)


def run_one(source: str | dict, overrides: Mapping[str, object]) -> dict:
    """Load and simulate one run; return its figures as plain data. Never raises.

    This is what a worker executes (a module-level function, so that it pickles
    by reference). ``source`` is a scenario path or built-in name, or a
    scenario's plain-data form (:func:`ffdock.scenario.scenario_to_dict`);
    ``overrides`` are ``{"section.key": value}``.

    Returns
    -------
    dict
        ``status`` (``"ok"``, ``"failed"`` or ``"error"``), ``reason``,
        ``t_fail`` and the per-run figures of :data:`COLUMNS` that do not depend
        on the band.
    """
    start = time.perf_counter()
    try:
        from .simulate import simulate

        scenario = _load(source, overrides)
        try:
            result = simulate(scenario)
            status, reason, t_fail = "ok", "", None
        except SimulationError as exc:
            result, status, reason, t_fail = exc.partial, "failed", exc.reason, exc.t
        figures = _figures(result) if result is not None else {}
    except FfdockError as exc:
        return {"status": "error", "reason": str(exc), "wall_time_s": time.perf_counter() - start}
    except Exception as exc:  # a fault in ffdock itself: record it, the sweep goes on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return {
            "status": "error",
            "reason": f"{type(exc).__name__}: {exc} (at {Path(where.filename).name}:{where.lineno})",
            "wall_time_s": time.perf_counter() - start,
        }
    figures.update(
        status=status, reason=reason, t_fail=t_fail, wall_time_s=time.perf_counter() - start
    )
    return figures


def _figures(result) -> dict:
    """Per-run figures from a (possibly partial) :class:`ffdock.simulate.Result`."""

    s = result.summary()
    tips = result.tips
    out: dict[str, object] = {
        "tips": list(tips),
        "labels": list(result.labels),
        "F_lim": result.F_lim,
        "t0": result.scenario.trajectory.t0,
        "t_end": s["t_end"],
        "nfev": s["nfev"],
        "n_pieces": s["n_pieces"],
        "base_rotation_deg": s["base_rotation_end_deg"],
        "crush_limit": result.scenario.contact.crush_limit,
    }
    drift = s["momentum_drift"] or {}
    out["momentum_drift_linear_rel"] = drift.get("linear_rel")
    out["momentum_drift_angular_rel"] = drift.get("angular_rel")
    dt = result.scenario.solver.sample_dt
    notes = []
    for arm, name in zip(result.labels, tips, strict=True):
        on = [e.t for e in result.events if e.kind == "force_control_on" and e.arm == name]
        t_on, first = (on[0] if on else None), s["first_time_at_F_lim"][name]
        out[f"first_time_at_F_lim_{arm}"] = first
        out[f"force_control_on_{arm}"] = t_on
        if first is not None and (t_on is None or t_on > first + 2 * dt):
            late = "never" if t_on is None else f"only at {t_on:.4f} s"
            notes.append(
                f"{name}: F >= F_lim from {first:.4f} s but force control (Eq 14) on {late}"
            )
        band = s["docking_force"].get(name)
        for stat in ("min", "max", "mean"):
            out[f"dock_F_{stat}_{arm}"] = band[stat] if band else None
        for phase in ("grasp", "dock"):
            out[f"max_err_{phase}_{arm}"] = s["max_tracking_error"][phase][name]
    lost = [(e.t, e.arm) for e in result.events if e.kind == "grasp_lost"]
    crush = [(e.t, e.arm) for e in result.events if e.kind == "crush"]
    out["grasp_lost"], out["t_grasp_lost"] = bool(lost), (lost[0][0] if lost else None)
    out["crushed"], out["t_crush"] = bool(crush), (crush[0][0] if crush else None)
    out["grasp_lost_events"], out["crush_events"] = lost, crush
    out["notes"] = "; ".join(notes)
    return out


def _worker_init() -> None:
    """Worker processes leave Ctrl-C to the parent, which stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# --------------------------------------------------------------------------- band


def judge(figures: Mapping[str, object], band: tuple[float, float] = BAND) -> tuple[bool, str]:
    """``(in_band, why_not)`` of a run's figures (see the module docstring)."""
    lo, hi = band
    why = []
    status = figures.get("status")
    if status == "failed":
        why.append(f"run failed at t = {figures.get('t_fail'):.6g} s: {figures.get('reason')}")
    elif status != "ok":
        why.append(f"run {status}: {figures.get('reason') or 'not run'}")
        return False, "; ".join(why)
    t0, f_lim = figures.get("t0"), figures.get("F_lim")
    for arm, name in zip(figures["labels"], figures["tips"], strict=True):
        first = figures.get(f"first_time_at_F_lim_{arm}")
        if first is None:
            why.append(f"{name} never reached F_lim = {f_lim:g} N")
        elif not first < t0:
            why.append(f"{name} first reached F_lim = {f_lim:g} N at {first:.4f} s, not before t0")
        f_min, f_max = figures.get(f"dock_F_min_{arm}"), figures.get(f"dock_F_max_{arm}")
        if f_min is None:
            if status == "ok":
                why.append(f"{name} has no docking-phase samples")
            continue
        if f_min < lo:
            why.append(f"{name} docking force down to {f_min:.2f} N < {lo:g} N")
        if f_max > hi:
            why.append(f"{name} docking force up to {f_max:.2f} N > {hi:g} N")
    for t, name in figures.get("grasp_lost_events") or []:
        why.append(f"grasp lost by {name} at {t:.4f} s")
        break
    for t, name in figures.get("crush_events") or []:
        why.append(f"{name} above the crush limit {figures.get('crush_limit'):g} N at {t:.4f} s")
        break
    return (status == "ok" and not why), "; ".join(why)


# --------------------------------------------------------------------------- input


def _split_values(text: str) -> list[str]:
    """Split on commas outside brackets, braces and quotes."""
    parts, depth, quote, current = [], 0, "", []
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(current))
            current = []
            continue
        current.append(ch)
    parts.append("".join(current))
    return [p.strip() for p in parts]


def _toml_value(raw: str) -> object:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except (tomllib.TOMLDecodeError, KeyError):
        return raw


def parse_vary(text: str) -> tuple[str, list]:
    """Parse ``KEY=V1,V2,...`` from the command line; each value is read as a TOML value.

    A value that is not TOML is a string (``solver.method=DOP853,RK45``); commas
    inside brackets or quotes do not split (``robot.tips=["a","b"],["b","a"]``).
    """
    accepted = "expected KEY=V1,V2,..., e.g. object.mass=1,2,5,10"
    shown = text if re.fullmatch(r"[A-Za-z0-9_.=,-]+", text) else show(text)
    if "=" not in text:
        raise ScenarioError(f"--vary {shown}", "has no '='", accepted)
    key, raw = (part.strip() for part in text.split("=", 1))
    if not key:
        raise ScenarioError(f"--vary {shown}", "has an empty key", accepted)
    items = _split_values(raw)
    if not raw or any(not item for item in items):
        raise ScenarioError(f"--vary {key}", f"has an empty value in {show(raw)}", accepted)
    return key, [_toml_value(item) for item in items]


def _value_text(value: object) -> str:
    """A value as written on the command line (TOML-like), for messages and CSV cells."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str | int):
        return str(value)
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        return str(value)


def _check_vary(vary: Mapping[str, Sequence], overrides: Mapping[str, object]) -> dict[str, list]:
    if not isinstance(vary, Mapping) or not vary:
        raise InputError(
            "vary", f"got {show(vary)}", "expected a mapping {'section.key': [values...]}"
        )
    out = {}
    for key, values in vary.items():
        if not isinstance(key, str) or not key:
            raise InputError(f"vary {show(key)}", "is not a key", "expected 'section.key'")
        if key in overrides:
            raise InputError(
                f"--vary {key}", "is also set with --set", "expected each key either set or varied"
            )
        if isinstance(values, str | bytes) or not isinstance(values, Sequence) or not values:
            raise InputError(
                f"--vary {key}", f"got {show(values)}", "expected a non-empty list of values"
            )
        seen = set()
        for value in values:
            text = _value_text(value)
            if text in seen:
                raise InputError(
                    f"--vary {key}", f"value {text} appears twice", "expected distinct values"
                )
            seen.add(text)
        out[key] = list(values)
    return out


def _check_jobs(jobs: object) -> int:
    if isinstance(jobs, bool) or not isinstance(jobs, numbers.Integral) or jobs < 1:
        raise InputError("--jobs", f"got {show(jobs)}", "expected an integer >= 1")
    return int(jobs)


def _check_band(band: object) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in band)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError("--band", f"got {show(band)}", "expected two numbers LO,HI") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError("--band", f"got {lo:g},{hi:g}", "expected finite LO < HI, in N")
    return lo, hi


def _source(scenario) -> tuple[str | dict, str]:
    """What a worker is sent for the base scenario, and a label for it."""
    from .scenario import BUILTIN, Scenario, scenario_to_dict

    if isinstance(scenario, Scenario):
        return scenario_to_dict(scenario), scenario.name
    if isinstance(scenario, str | os.PathLike):
        text = os.fspath(scenario)
        if text in BUILTIN:
            return text, text
        path = Path(text)
        try:
            return (str(path.resolve()) if path.is_file() else text), text
        except (OSError, ValueError):
            return text, text  # load_scenario words the error
    raise InputError(
        "scenario", f"got {show(scenario)}", "expected a TOML path, a built-in name or a Scenario"
    )


def _validate(source, label: str, base: Mapping[str, object], combos: list[dict]):
    """Load every run's scenario (and robot) in the caller, before any run starts; the arms' labels."""
    from .system import DockingSystem

    base_scenario = _load(source, base)
    robots = {}
    for combo in combos:
        try:
            scenario = _load(source, {**base, **combo})
        except InputError as exc:
            # Name the one value that is bad on its own, else the combination.
            for key, value in combo.items():
                try:
                    _load(source, {**base, key: value})
                except InputError as single:
                    where = f"--vary {key}={_value_text(value)}"
                    # The key the check is about, without the file or option in front.
                    inner = single.where.rsplit(": ", 1)[-1].removeprefix("--set ")
                    wrong = single.wrong if inner == key else f"{inner} {single.wrong}"
                    raise ScenarioError(where, wrong, single.accepted) from None
            label = " ".join(f"{k}={_value_text(v)}" for k, v in combo.items())
            raise ScenarioError(
                f"{exc.where} (with --vary {label})", exc.wrong, exc.accepted
            ) from None
        robots.setdefault(repr((scenario.robot, scenario.initial)), scenario)
    robots.setdefault(repr((base_scenario.robot, base_scenario.initial)), base_scenario)
    arms = set()
    for scenario in robots.values():
        try:
            system = DockingSystem(scenario)  # the URDF, its tips and the joint names
        except ModelError:
            raise
        except InputError as exc:
            raise ScenarioError(f"{label}: {exc.where}", exc.wrong, exc.accepted) from None
        arms.add((system.robot.tips, tuple(system.labels)))
    if len(arms) > 1:
        raise ScenarioError(
            f"{label}: robot",
            f"the runs have different arms {sorted(arms)}",
            "expected the same tips and labels in every run (one sweep.csv layout)",
        )
    return next(iter(arms))[1]


# --------------------------------------------------------------------------- result


@dataclass
class SweepResult:
    """Rows of a sweep, one per run in product order, with what produced them."""

    scenario: str
    """The base scenario (path, built-in name or Scenario name)."""
    vary: dict[str, list]
    """The varied values, by ``section.key``."""
    overrides: dict[str, object]
    """Values set for every run."""
    band: tuple[float, float]
    """The docking band, N."""
    labels: tuple[str, ...]
    """The arms' labels (``robot.labels``), which name their columns."""
    rows: list[dict] = field(default_factory=list)
    """One dict per run: ``index``, the varied keys, then :func:`columns`."""

    @property
    def columns(self) -> list[str]:
        """Column names of :attr:`rows` and of ``sweep.csv``."""
        return ["index", *self.vary, *columns(self.labels)]

    @property
    def complete(self) -> bool:
        """Whether every run has finished (ok, failed or error)."""
        return all(r["status"] in ("ok", "failed", "error") for r in self.rows)

    def counts(self) -> dict[str, int]:
        """Runs by status, and how many are in band."""
        out = {s: sum(r["status"] == s for r in self.rows) for s in STATUSES}
        out["in_band"] = sum(bool(r["in_band"]) for r in self.rows)
        out["runs"] = len(self.rows)
        return out

    def not_in_band(self) -> list[dict]:
        """The rows of runs that are not in band (failed ones included)."""
        return [r for r in self.rows if not r["in_band"]]

    def csv_text(self) -> str:
        """``sweep.csv``: a header and one row per run (empty cell: no value)."""
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.columns)
        for row in self.rows:
            writer.writerow([_cell(row[c]) for c in self.columns])
        return buf.getvalue()

    def summary(self) -> dict:
        """What ``sweep.json`` holds: the set-up, the counts and the runs not in band."""
        return {
            "scenario": self.scenario,
            "vary": self.vary,
            "overrides": self.overrides,
            "band": list(self.band),
            "complete": self.complete,
            **{f"n_{k}": v for k, v in self.counts().items()},
            "not_in_band": [
                {"index": r["index"], **{k: r[k] for k in self.vary}, "why": r["why_not"]}
                for r in self.not_in_band()
            ],
            "rows": self.rows,
        }

    def save(self, directory: str | Path, *, plots: bool = True) -> dict[str, Path]:
        """Write ``sweep.csv``, ``sweep.json`` and (``plots``) ``force_band_<key>.png``, atomically."""
        directory = Path(directory)
        paths = {
            "csv": atomic_write_text(directory / "sweep.csv", self.csv_text()),
            "json": atomic_write_text(
                directory / "sweep.json",
                json.dumps(_plain(self.summary()), indent=2, allow_nan=False, default=str) + "\n",
            ),
        }
        if plots:
            for key in self.vary:
                fig = plot_force_band(self, key)
                buf = io.BytesIO()
                fig.savefig(buf, format="png", dpi=120)
                name = "force_band_" + re.sub(r"[^A-Za-z0-9_.-]", "_", key) + ".png"
                paths[f"plot {key}"] = atomic_write_bytes(directory / name, buf.getvalue())
        return paths


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, bool | int | str):
        return str(value)
    return _value_text(value)


def _plain(obj):
    """JSON-ready copy: non-finite floats become null, tuples lists."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def _row(index: int, combo: Mapping[str, object], figures: Mapping, band, labels) -> dict:
    row = {"index": index, **combo}
    for col in columns(labels):
        row[col] = figures.get(col)
    row["reason"] = figures.get("reason") or ""
    row["notes"] = figures.get("notes") or ""
    if row["status"] in ("ok", "failed", "error"):
        row["in_band"], row["why_not"] = judge(figures, band)
    else:
        row["in_band"], row["why_not"] = False, f"run {row['status']}"
        if row["status"] == "interrupted":
            row["reason"] = "the sweep was interrupted before this run finished"
    return row


# --------------------------------------------------------------------------- plot


def plot_force_band(result: SweepResult, key: str):
    """The docking force band (min..max per arm) of every run against the values of ``key``.

    Returns a matplotlib ``Figure`` (Agg canvas, no pyplot state).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    values = result.vary[key]
    numeric = all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values
    )
    # Beyond what a log axis can hold with margins, the values are shown as categories.
    numeric = numeric and max(abs(v) for v in values) < 1e100
    log = numeric and all(v > 0 for v in values) and max(values) / min(values) >= 20
    if log and max(values) / min(values) > 1e30:
        numeric = log = False
    # The arms' bars side by side around each value: arm k shifted by spread[k] in [-1, 1].
    n_arms = len(result.labels)
    spread = [1.0 - 2.0 * k / (n_arms - 1) if n_arms > 1 else 0.0 for k in range(n_arms)]
    if numeric:
        span = (max(values) - min(values)) or 1.0

        def place(v, k):
            if log:
                return v * 1.04 ** spread[k]
            return v + 0.008 * spread[k] * span

    else:
        position = {_value_text(v): i for i, v in enumerate(values)}

        def place(v, k):
            return position[_value_text(v)] + 0.08 * spread[k]

    lo, hi = result.band
    ax.axhspan(lo, hi, color="tab:green", alpha=0.12, label=f"band [{lo:g}, {hi:g}] N")
    f_lims = {r["F_lim"] for r in result.rows if r["F_lim"] is not None}
    if len(f_lims) == 1:
        (f_lim,) = f_lims
        ax.axhline(f_lim, color="k", ls="--", lw=1, label=f"F_lim = {f_lim:g} N")
    colours = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")
    for k, arm in enumerate(result.labels):
        rows = [r for r in result.rows if r[f"dock_F_min_{arm}"] is not None]
        xs = [place(r[key], k) for r in rows]
        ax.vlines(
            xs,
            [r[f"dock_F_min_{arm}"] for r in rows],
            [r[f"dock_F_max_{arm}"] for r in rows],
            color=colours[k % len(colours)],
            lw=3,
            alpha=0.8,
            label=f"arm {arm}: min..max",
        )
        ax.plot(
            xs, [r[f"dock_F_mean_{arm}"] for r in rows], "o", color=colours[k % len(colours)], ms=4
        )
        if len(f_lims) > 1:
            ax.plot(
                xs, [r["F_lim"] for r in rows], "_", color="k", ms=10, label="F_lim" if k else None
            )
    blended = ax.get_xaxis_transform()
    out = [r for r in result.rows if r["status"] == "ok" and not r["in_band"]]
    bad = [r for r in result.rows if r["status"] not in ("ok", "pending")]
    if out:
        ax.plot(
            [place(r[key], 0) for r in out],
            [0.04] * len(out),
            "v",
            color="tab:orange",
            ms=8,
            transform=blended,
            label="not in band (why_not in sweep.csv)",
        )
    if bad:
        ax.plot(
            [place(r[key], 0) for r in bad],
            [0.04] * len(bad),
            "X",
            color="k",
            ms=8,
            transform=blended,
            label="run failed or not run (reason in sweep.csv)",
        )
    if log:
        ax.set_xscale("log")
    if not numeric:
        ax.set_xticks(range(len(values)), [_value_text(v) for v in values])
    unit = _UNITS.get(key) or ("deg" if key.startswith("initial.joints_deg.") else "")
    counts = result.counts()
    ax.set(
        xlabel=f"{key} ({unit})" if unit else key,
        ylabel="normal gripping force while docking (N)",
        title=(
            f"Docking force band against {key}: {counts['in_band']} of {counts['runs']} runs "
            "in band"
        ),
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return fig


# --------------------------------------------------------------------------- sweep


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the worker processes now."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()


def sweep(
    scenario,
    vary: Mapping[str, Sequence],
    *,
    overrides: Mapping[str, object] | None = None,
    executor: Executor | None = None,
    jobs: int = 1,
    progress: bool | None = True,
    out: str | Path | None = None,
    band: tuple[float, float] = BAND,
    plots: bool = True,
    on_row: Callable[[dict], None] | None = None,
) -> SweepResult:
    """Simulate every combination of ``vary``'s values; one row of figures per run.

    Parameters
    ----------
    scenario : str, Path or Scenario
        Base scenario: a TOML file, a built-in name (``paper``, ``stiff_gripper``)
        or a :class:`~ffdock.scenario.Scenario`.
    vary : mapping
        ``{"section.key": [values...]}``; the runs are their Cartesian product, in
        the order given (the last key varies fastest).
    overrides : mapping, optional
        ``{"section.key": value}`` set for every run (like ``--set``).
    executor : concurrent.futures.Executor, optional
        Where the runs go, e.g. ``distributed.Client(...).get_executor()``. Not
        shut down here. Default: a process pool of ``jobs`` workers, shut down at
        the end.
    jobs : int
        Worker processes of the default pool (at most one per run).
    progress : bool or None
        Progress bar on stderr: ``True`` always, ``None`` when stderr is a
        terminal, ``False`` never.
    out : str or Path, optional
        Directory for ``sweep.csv`` and ``sweep.json``, rewritten (atomically)
        as runs finish, and the force band plots at the end.
    band : (float, float)
        Docking band of both normal forces, N.
    plots : bool
        Write ``force_band_<key>.png`` per varied key into ``out``.
    on_row : callable, optional
        Called with each row as its run finishes (in completion order).

    Returns
    -------
    SweepResult
        Rows in product order (identical whatever the executor, but for
        ``wall_time_s``).

    Raises
    ------
    InputError
        A key, a value or a combination is invalid, or the robot cannot be
        loaded; raised before any run starts and before anything is written.
    KeyboardInterrupt
        After the rows finished so far are written to ``out`` (the others with
        status ``"interrupted"``).
    """
    overrides = dict(overrides or {})
    vary = _check_vary(vary, overrides)
    band = _check_band(band)
    if executor is None:
        jobs = _check_jobs(jobs)
    elif not isinstance(executor, Executor) and not hasattr(executor, "submit"):
        raise InputError(
            "executor", f"got {show(executor)}", "expected a concurrent.futures.Executor"
        )
    source, label = _source(scenario)
    keys = list(vary)
    combos = [dict(zip(keys, values, strict=True)) for values in itertools.product(*vary.values())]
    labels = _validate(source, label, overrides, combos)

    result = SweepResult(scenario=label, vary=vary, overrides=overrides, band=band, labels=labels)
    result.rows = [_row(i, c, {"status": "pending"}, band, labels) for i, c in enumerate(combos)]
    last_write = [0.0]

    def write(final: bool = False, with_plots: bool = False) -> None:
        if out is None:
            return
        now = time.monotonic()
        if final or now - last_write[0] >= 1.0:
            result.save(out, plots=plots and with_plots)
            last_write[0] = now

    write(final=False)
    own = executor is None
    if own:
        executor = ProcessPoolExecutor(
            max_workers=min(jobs, len(combos)),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_worker_init,
        )
    from tqdm import tqdm

    bar = tqdm(
        total=len(combos),
        unit="run",
        desc="ffdock sweep",
        file=sys.stderr,
        disable=None if progress is None else not progress,
    )
    futures = {}
    try:
        for i, combo in enumerate(combos):
            futures[executor.submit(run_one, source, {**overrides, **combo})] = i
        for future in as_completed(futures):
            i = futures[future]
            try:
                figures = future.result()
            except (Exception, CancelledError) as exc:  # the worker died, or the executor broke
                figures = {"status": "error", "reason": f"worker: {type(exc).__name__}: {exc}"}
            result.rows[i] = row = _row(i, combos[i], figures, band, labels)
            bar.update(1)
            n_bad = sum(r["status"] in ("failed", "error") for r in result.rows)
            bar.set_postfix(failed=n_bad, refresh=False)
            if on_row is not None:
                on_row(row)
            write()
    except KeyboardInterrupt:
        for future in futures:
            future.cancel()
        for future, i in futures.items():  # finished but not yet collected: keep them
            if result.rows[i]["status"] == "pending" and future.done() and not future.cancelled():
                with contextlib.suppress(Exception):
                    result.rows[i] = _row(i, combos[i], future.result(timeout=0), band, labels)
        if own:
            _stop_pool(executor)
        for i, row in enumerate(result.rows):
            if row["status"] == "pending":
                result.rows[i] = _row(i, combos[i], {"status": "interrupted"}, band, labels)
        write(final=True)  # the rows paid for; no plots, the user is waiting
        raise
    finally:
        bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    write(final=True, with_plots=True)
    return result
