"""The ``ffdock`` command line.

``ffdock dock [SCENARIO] [--out DIR] [--set KEY=VALUE ...]`` runs the paper's
grasp and docking manoeuvre and writes its data, figures and replay;
``ffdock model [URDF]`` prints a robot's summary.

Exit codes: 0 success, 2 a user error (one line on stderr, nothing written),
3 a simulation that failed part-way (what was computed is written, with
``"status": "failed"`` in ``summary.json``), 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import FfdockError, InputError, SimulationError

__all__ = ["main"]

EXIT_USAGE, EXIT_FAILED, EXIT_INTERRUPTED = 2, 3, 130


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line: ``ffdock: error: ...``."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"ffdock: error: {message}; see '{self.prog} --help'\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="ffdock", description="Free-floating dual-arm space robot: grasp and dock."
    )
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    dock = sub.add_parser("dock", help="run the grasp and docking manoeuvre")
    dock.add_argument(
        "scenario",
        nargs="?",
        default="paper",
        help="scenario TOML file, or a shipped one: paper (default), stiff_gripper",
    )
    dock.add_argument(
        "--out", default="results", type=Path, help="output directory (default: results)"
    )
    dock.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value, e.g. --set object.mass=50 (repeatable)",
    )
    dock.add_argument("--no-plots", action="store_true", help="do not write the figures")
    html = dock.add_mutually_exclusive_group()
    html.add_argument(
        "--html",
        type=Path,
        metavar="FILE",
        help="write the offline 3-D replay here (default: DIR/replay.html when meshcat is installed)",
    )
    html.add_argument("--no-html", action="store_true", help="do not write the 3-D replay")
    dock.add_argument(
        "--viz",
        action="store_true",
        help="after the run, play it in a meshcat viewer on 127.0.0.1 (Ctrl-C ends)",
    )
    dock.add_argument(
        "--speed", type=float, default=1.0, help="replay speed factor for --viz (default 1)"
    )
    dock.add_argument("--quiet", action="store_true", help="no progress bar")
    model = sub.add_parser("model", help="print a robot model's summary")
    model.add_argument(
        "urdf", nargs="?", default=None, help="URDF file (default: the paper's robot)"
    )
    return parser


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
    drift = summary["momentum_drift"]
    if drift:
        rows.append(
            (
                "momentum drift (rel.)",
                f"linear {drift['linear_rel']:.2e}, angular {drift['angular_rel']:.2e}",
            )
        )
    rows.append(("grasp lost / crushed", f"{summary['grasp_lost']} / {summary['crushed']}"))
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


def _dock(args) -> int:
    from .scenario import load_scenario, parse_override
    from .simulate import DockingSystem, simulate

    if not args.speed > 0:
        raise InputError("--speed", f"got {args.speed!r}", "expected a number > 0")
    overrides = dict(parse_override(text) for text in args.overrides)
    scenario = load_scenario(args.scenario, overrides)
    DockingSystem(scenario)  # validate the robot and initial configuration before writing anything
    html = args.html
    if html is None and not args.no_html and _meshcat_available():
        html = args.out / "replay.html"
    if (html is not None or args.viz) and not _meshcat_available():
        raise InputError(
            "meshcat", "is not installed", "expected `pip install 'ffdock[viz]'` for --html/--viz"
        )
    progress = None
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(
            total=scenario.trajectory.t_end,
            unit="s sim",
            desc=f"ffdock {scenario.name}",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.2f} s [{elapsed}]",
            file=sys.stderr,
            disable=None,
        )

        def progress(t):
            bar.update(t - bar.n)

    status = 0
    try:
        result = simulate(scenario, progress=progress)
    except SimulationError as exc:
        result = exc.partial
        print(f"ffdock: error: {exc}; the partial run is written to {args.out}", file=sys.stderr)
        status = EXIT_FAILED
    finally:
        if bar is not None:
            bar.close()
    result.save(args.out)
    if not args.no_plots:
        from .plots import plot_all

        plot_all(result, args.out)
    if html is not None and result.t.size > 1:
        from .viz import write_html

        write_html(result, html)
    _print_summary(result.summary(), args.out)
    if args.viz and result.t.size > 1:
        from .viz import play

        play(result, speed=args.speed)
    return status


def _model(args) -> int:
    from .dynamics import load_robot

    print(load_robot(args.urdf).summary())
    return 0


COMMANDS = {"dock": _dock, "model": _model}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ffdock`` console script; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return COMMANDS[args.command](args)
    except InputError as exc:
        print(f"ffdock: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except FfdockError as exc:
        print(f"ffdock: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("ffdock: interrupted; files already written are complete", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
