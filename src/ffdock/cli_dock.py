"""``ffdock dock`` and ``ffdock plot``: a run, its summary table, and the writing of its
files into a directory of ffdock's own (:func:`ffdock.io.output_directory`), with what an
interrupt at each stage leaves; the helpers the other commands share (the ``--set``
overrides, ``--out`` checked). The command line itself is :mod:`ffdock.cli`.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
from pathlib import Path

from ._data import BUILTIN
from ._interrupt import (
    SIGINT_STATE,
    interrupt_says,
)
from .errors import (
    InputError,
    ScenarioError,
    SimulationError,
    SimulationInterrupted,
    show,
)
from .formats import DPI, FORMATS, check_format

__all__: list[str] = []

EXIT_USAGE, EXIT_FAILED, EXIT_INTERRUPTED = 2, 3, 130


def _figure_format(args) -> tuple[str, float]:
    """``--format`` and ``--dpi`` checked (:func:`ffdock.formats.check_format`), named as
    the command line's options."""
    try:
        return check_format(args.format, args.dpi)
    except InputError as exc:
        raise InputError(f"--{exc.where}", exc.wrong, exc.accepted) from None


def _meshcat_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("meshcat") is not None


def _print_summary(summary: dict, out: Path) -> None:
    rows = [("status", summary["status"])]
    for name, t in summary["first_time_at_F_lim"].items():
        rows.append((f"first F >= F_lim, {name}", "never" if t is None else f"{t:.4f} s"))
    for name, band in summary["docking_force"].items():
        if band:
            rows.append(
                (
                    f"docking force, {name}",
                    f"{band['min']:.2f} .. {band['max']:.2f} N (mean {band['mean']:.2f})",
                )
            )
    for phase, arms in summary["max_tracking_error"].items():
        for name, err in arms.items():
            if err is not None:
                rows.append((f"max tracking error, {phase}, {name}", f"{1000 * err:.2f} mm"))
    rows.append(("base rotation at end", f"{summary['base_rotation_end_deg']:.4f} deg"))
    if summary["base_rotation_peak_t"] is not None:
        rows.append(
            (
                "peak base rotation",
                f"{summary['base_rotation_peak_deg']:.4f} deg at "
                f"{summary['base_rotation_peak_t']:.3f} s",
            )
        )
    attitude = summary.get("base_attitude")
    if attitude:  # in space: the rotation since t = 0 about any axis
        rows.append(
            (
                "base attitude (angle from t = 0)",
                f"{attitude['end_deg']:.4f} deg at end, peak {attitude['peak_deg']:.4f} deg at "
                f"{attitude['peak_t']:.3f} s",
            )
        )
    end = summary.get("path_end_error")
    if end:
        rows.append(
            ("path end error", f"{1000 * end['position_m']:.2f} mm, {end['angle_deg']:.3f} deg")
        )
    drift = summary["momentum_drift"]
    if drift:
        rows.append(
            (
                "momentum drift (rel.)",
                f"linear {drift['linear_rel']:.2e}, angular {drift['angular_rel']:.2e}",
            )
        )
    energy, residual = summary["energy"], summary["energy_residual"]
    if energy:
        rows.append(
            (
                "energy dissipated",
                f"physical {energy['dissipated_physical_J']:.3g} J, "
                f"controller {energy['dissipated_controller_J']:.3g} J",
            )
        )
        rows.append(("peak actuator power", f"{energy['peak_actuator_power_W']:.3g} W"))
        rows.append(
            (
                "energy residual (rel.)",
                f"physical {residual['physical']:.2e}, controller {residual['controller']:.2e}",
            )
        )
    rows.append(("grasp lost / crushed", f"{summary['grasp_lost']} / {summary['crushed']}"))
    rows += _arm_rows(summary.get("arms", {}))
    rows.append(
        (
            "solver",
            f"{summary['nfev']} RHS evaluations, {summary['n_pieces']} pieces, "
            f"{summary['wall_time_s']:.2f} s",
        )
    )
    rows.append(("outputs", str(out)))
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"  {key:<{width}}  {value}")


def _arm_rows(arms: dict) -> list[tuple[str, str]]:
    """The summary table's rows of each arm's grasp: contact lost, slip, crush."""
    rows = []
    for name, arm in arms.items():
        lost = "no"
        if arm["contact_lost"]:
            lost = ", ".join(
                f"{e['t']:.4f} s ({e['phase']}, "
                + ("back at " + f"{e['back']:.4f} s)" if e["back"] is not None else "not back)")
                for e in arm["contact_lost"]
            )
        slip = arm["slip"]
        if slip["first"] is None:
            slipped = "never" if slip["distance_m"] is not None else "cannot (pad)"
        else:
            slipped = (
                f"from {slip['first']:.4f} s, {slip['count']} times, "
                f"{1000 * slip['distance_m']:.3f} mm in all"
            )
            if slip["first_docking"] is not None:
                slipped += f"; docking from {slip['first_docking']:.4f} s"
        crush = "no" if arm["crush"] is None else f"at {arm['crush']:.4f} s"
        rows.append((f"{name}: contact lost / slip / crush", f"{lost} / {slipped} / {crush}"))
    return rows


def _check_out(out: Path) -> None:
    """Refuse, before anything runs, an output directory that could not be written."""
    try:
        is_file = out.exists() and not out.is_dir()
        parent = out
        while not parent.exists():
            parent = parent.parent
        writable = parent.is_dir() and os.access(parent, os.W_OK | os.X_OK)
    except (OSError, ValueError) as exc:
        raise InputError(
            "--out", f"{show(str(out))} is not usable ({exc})", "expected a directory path"
        ) from None
    if is_file:
        raise InputError("--out", f"{out} is not a directory", "expected a directory")
    if not writable:
        raise InputError(
            "--out", f"{parent} is not a writable directory", "expected a writable place"
        )


def _check_system(factory, scenario, where: str) -> None:
    """Build the system once, before writing anything: the robot and the initial configuration.

    A URDF error names its file; another input error gets the scenario's name in front.
    """
    from .errors import ModelError

    try:
        factory(scenario)
    except ModelError:
        raise
    except InputError as exc:
        raise ScenarioError(f"{where}: {exc.where}", exc.wrong, exc.accepted) from None


def _overrides(texts: list[str]) -> dict:
    from .scenario import parse_override

    out = {}
    for text in texts:
        key, value = parse_override(text)
        if key in out:
            raise InputError(f"--set {key}", "is given twice", "expected each key once")
        out[key] = value
    return out


def _source(scenario: str) -> dict:
    """What ``ffdock dock SCENARIO`` runs, as its output directory's marker records it:
    ``{"builtin": name}`` for a shipped scenario (also given as its shipped file), else
    ``{"file": absolute path}``."""
    from ._data import data_path

    if scenario in BUILTIN:
        return {"builtin": scenario}
    path = Path(scenario)
    with contextlib.suppress(OSError, ValueError):
        path = path.resolve()
        if path.stem in BUILTIN and path == data_path("scenarios", path.name).resolve():
            return {"builtin": path.stem}
    return {"file": str(path)}


def _described(source: object) -> str:
    """A source (:func:`_source`) in words."""
    if isinstance(source, dict) and "builtin" in source:
        return f"the shipped scenario {source['builtin']!r}"
    if isinstance(source, dict) and "file" in source:
        path = Path(str(source["file"]))
        with contextlib.suppress(OSError, ValueError):
            path = path.relative_to(Path.cwd())
        return str(path)
    return show(source)


def _note_replaced(out: Path, previous: object, source: object) -> None:
    """One line when ``out`` held a run made from another source than this one."""
    if previous is not None and source is not None and previous != source:
        print(
            f"ffdock: note: {out} held a run of {_described(previous)}; "
            f"this run of {_described(source)} replaced it",
            file=sys.stderr,
        )


def _held(out: Path | None) -> str:
    """What an interrupt before the new run is in place leaves: nothing new, and the old run."""
    from .io import MARKER

    if out is not None and (out / MARKER).is_file():
        return f"nothing of this run is written; {out} keeps the run it held"
    return "nothing is written"


def _default_out(scenario: str) -> Path:
    """``results/<name>``: a shipped scenario's name, or a scenario file's stem, made a file name."""
    name = scenario if scenario in BUILTIN else Path(scenario).stem
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", name).strip(".") or "run"
    return Path("results") / safe


class _Writing:
    """The progress of writing a run's files (a bar on stderr when it is a terminal)."""

    def __init__(self, label: str, quiet: bool):
        self.bar = None
        if not quiet:
            from tqdm import tqdm

            self.bar = tqdm(
                desc=f"ffdock {label}: writing",
                unit="file",
                bar_format="{desc} {postfix} [{n} done, {elapsed}]",
                file=sys.stderr,
                disable=None,
                mininterval=0,  # each file named as it is written, however close together
            )

    def __call__(self, name: str) -> None:
        SIGINT_STATE.check()
        if self.bar is not None:
            self.bar.set_postfix_str(name, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _write_run(
    result,
    out: Path,
    *,
    label: str,
    quiet: bool,
    data: bool,
    plots: bool,
    html: bool,
    keep: Path | None = None,
    source: object = None,
    what: str = "the run",
    figure_format: tuple[str, float] = (FORMATS[0], DPI),
) -> None:
    """Write a run into ``out`` as one step (:func:`ffdock.io.output_directory`).

    ``data``: its data files (:meth:`~ffdock.result.Result.save`); ``plots``: its figures;
    ``html``: ``replay.html``; ``keep``: a directory whose files are carried over first;
    ``source``: what the run was made from, for the marker (:func:`_source`); ``what``:
    the run in words; ``figure_format``: the figures' format and dpi. Ctrl-C meanwhile leaves ``out`` as it was, or, once the new run is
    in place, keeps it; the :class:`Interrupted` raised says which. A run that replaces
    a run of another source says so.
    """
    from .io import MARKER, output_directory, source_of

    previous = source_of(out)
    left = _held(out)
    placed = []
    progress = _Writing(label, quiet)

    def said():
        if placed:
            return f"interrupted; {what} is written to {out}"
        return f"interrupted while writing; {left}"

    try:
        with (
            interrupt_says(said),
            output_directory(out, source=source, placed=lambda: placed.append(out)) as dest,
        ):
            if keep is not None:
                for path in keep.iterdir():
                    if path.is_file() and path.name != MARKER:
                        _link_or_copy(path, dest / path.name)

            def files():  # the data and the replay, written while the figures are drawn
                if data:
                    result.save(dest)
                    progress("trajectory.csv, energy.csv, trajectory.npz, summary.json")
                if html and result.t.size > 1:
                    from .viz import write_html

                    write_html(result, dest / "replay.html")
                    progress("replay.html")

            if plots:
                from .plots import plot_all

                format, dpi = figure_format
                plot_all(result, dest, progress=progress, meanwhile=files, format=format, dpi=dpi)
            else:
                files()
            SIGINT_STATE.check()
    finally:
        progress.close()
    _note_replaced(out, previous, source)


def _link_or_copy(src: Path, dst: Path) -> None:
    import shutil

    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _dock(args) -> int:
    if not args.speed > 0:
        raise InputError("--speed", f"got {args.speed!r}", "expected a number > 0")
    _figure_format(args)
    out = _default_out(args.scenario) if args.out is None else args.out
    with interrupt_says(lambda: f"interrupted; {_held(out)}"):  # before the run is written
        return _dock_in(args, out)


def _dock_in(args, out: Path) -> int:
    """``ffdock dock`` into ``out``; Ctrl-C before the simulation propagates as KeyboardInterrupt."""
    from .io import check_owned
    from .scenario import load_scenario
    from .simulate import simulate
    from .system import DockingSystem

    if args.out is not None:  # a bad --out first; the default one after the scenario
        _check_out(out)
        check_owned(out)
    overrides = _overrides(args.overrides)
    scenario = load_scenario(args.scenario, overrides)
    if args.out is None:
        _check_out(out)
        check_owned(out)
    _check_system(DockingSystem, scenario, args.scenario)
    for note in scenario.notes():
        print(f"  note  {note}")
    html, html_inside = args.html, False
    if html is not None:
        _check_out(html.parent)  # created if missing, like --out
        html_inside = html.absolute().parent == out.absolute()
        if html_inside and html.name != "replay.html":
            raise InputError(
                "--html", f"{html} is inside --out", "expected DIR/replay.html or a file elsewhere"
            )
    elif not args.no_html and _meshcat_available():
        html, html_inside = out / "replay.html", True
    if (html is not None or args.viz) and not _meshcat_available():
        raise InputError(
            "meshcat", "is not installed", "expected `pip install 'ffdock[viz]'` for --html/--viz"
        )
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(
            total=scenario.trajectory.t_final,
            unit="s sim",
            desc=f"ffdock {scenario.name}",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.2f} s [{elapsed}]",
            file=sys.stderr,
            disable=None,
        )

    def progress(t):  # also where a Ctrl-C that a finalizer dropped is raised
        SIGINT_STATE.check()
        if bar is not None:
            bar.update(t - bar.n)

    SIGINT_STATE.check()
    status, failed, what = 0, None, "the run"
    try:
        result = simulate(scenario, progress=progress)
    except SimulationInterrupted as exc:
        SIGINT_STATE.handled()
        result, status = exc.partial, EXIT_INTERRUPTED
        what = f"the partial run, to t = {exc.t:.6g} s,"
        failed = f"ffdock: interrupted at t = {exc.t:.6g} s; {what} is written to {out}"
    except SimulationError as exc:
        result, status, what = exc.partial, EXIT_FAILED, "the partial run"
        failed = f"ffdock: error: {exc}; the partial run is written to {out}"
    finally:
        if bar is not None:
            bar.close()
    _write_run(
        result, out, label=scenario.name, quiet=args.quiet, data=True,
        plots=not args.no_plots, html=html is not None and html_inside,
        source=_source(args.scenario), what=what, figure_format=_figure_format(args),
    )  # fmt: skip
    with interrupt_says(f"interrupted; {what} is written to {out}"):
        if failed is not None:
            print(failed, file=sys.stderr)
        if html is not None and not html_inside and result.t.size > 1:
            from .viz import write_html

            write_html(result, html)
        _print_summary(result.summary(), out)
        if args.viz and result.t.size > 1:
            from .viz import play

            play(result, speed=args.speed)
        SIGINT_STATE.check()
    return status


def _plot(args) -> int:
    from .io import check_owned, source_of
    from .result import Result

    figure_format = _figure_format(args)
    result = Result.load(args.dir)
    out = args.dir if args.out is None else args.out
    _check_out(out)
    check_owned(out)
    same = out.resolve() == args.dir.resolve()
    html = not args.no_html and _meshcat_available()
    _write_run(
        result, out, label=result.scenario.name, quiet=args.quiet, data=False, plots=True,
        html=html, keep=args.dir if same else None, source=source_of(args.dir),
        what="the figures", figure_format=figure_format,
    )  # fmt: skip
    with interrupt_says(f"interrupted; the figures are written to {out}"):
        print(f"  outputs  {out}")
        SIGINT_STATE.check()
    return 0
