"""PNG figures of a run: the paper's Figs 8-15 and what a reader also needs to trust them.

:func:`plot_all` writes one PNG per figure (:func:`figures` names them). Per
arm: its tip path and its tip's x and y against time, numbered as the paper's
Figs 8-13 where the scenario says which of the paper's figures each arm
reproduces (``[robot] figures``); then the base rotation (Fig 14), the gripping
forces (Fig 15) and the figures the paper does not show. Titles carry the
paper's figure number where the figure reproduces one; axes carry units. Uses
matplotlib's object API on its own figures (no pyplot state), with the Agg
canvas, so it runs headless.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .io import atomic_write_bytes

__all__ = ["FIGURES", "figures", "plot_all"]

_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def _colour(k: int) -> str:
    return _COLOURS[k % len(_COLOURS)]


def _figure():
    fig = Figure(figsize=(7.0, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _save(fig: Figure, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return atomic_write_bytes(path, buf.getvalue())


def _t0_line(ax, result):
    ax.axvline(result.scenario.trajectory.t0, color="0.6", ls=":", lw=1, label="t0 (grasp → dock)")


def _title(fig_no: int | None, text: str) -> str:
    return f"Fig {fig_no}: {text}" if fig_no else text[0].upper() + text[1:]


def _tip_path(result, k: int, fig_no: int | None):
    fig, ax = _figure()
    ax.plot(result.tip_ref[:, k, 0], result.tip_ref[:, k, 1], "k--", lw=1.2, label="reference")
    ax.plot(result.tip[:, k, 0], result.tip[:, k, 1], color=_colour(k), lw=1.8, label="actual")
    ax.plot(*result.tip[0, k], "o", color=_colour(k), ms=5, label="start")
    ax.set(
        xlabel="X tip (m)",
        ylabel="Y tip (m)",
        title=_title(fig_no, f"reference and actual tip displacement, {result.tips[k]}"),
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _tip_coordinate(result, k: int, axis: int, fig_no: int | None):
    name = "XY"[axis]
    fig, ax = _figure()
    ax.plot(result.t, result.tip_ref[:, k, axis], "k--", lw=1.2, label="reference")
    ax.plot(result.t, result.tip[:, k, axis], color=_colour(k), lw=1.8, label="actual")
    _t0_line(ax, result)
    ax.set(
        xlabel="time (s)",
        ylabel=f"{name} tip (m)",
        title=_title(fig_no, f"tip {name} displacement of {result.tips[k]} versus time"),
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _base_rotation(result):
    fig, ax = _figure()
    ax.plot(result.t, np.degrees(result.base[:, 2]), color="0.2", lw=1.8, label="base angle phi")
    _t0_line(ax, result)
    ax.set(
        xlabel="time (s)",
        ylabel="phi (deg)",
        title="Fig 14: robot base rotation versus time (no attitude control)",
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _event_marks(ax, result, kinds, style):
    for e in result.events:
        if e.kind in kinds:
            ax.axvline(e.t, **style)


def _forces(result):
    fig, ax = _figure()
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, result.force[:, k], color=_colour(k), lw=1.8, label=f"gripper, {tip}")
    ax.axhline(result.F_lim, color="k", ls="--", lw=1, label=f"F_lim = {result.F_lim:g} N")
    crush = result.scenario.contact.crush_limit
    ax.axhline(crush, color="tab:purple", ls="-.", lw=1, label=f"crush limit = {crush:g} N")
    _t0_line(ax, result)
    lost = [e for e in result.events if e.kind == "grasp_lost"]
    crushed = [e for e in result.events if e.kind == "crush"]
    if lost:
        ax.plot([e.t for e in lost], [0.0] * len(lost), "kx", ms=9, mew=2, label="grasp lost")
    if crushed:
        ax.plot(
            [e.t for e in crushed],
            [crush] * len(crushed),
            "v",
            color="tab:purple",
            ms=8,
            label="crush",
        )
    ax.set(
        xlabel="time (s)",
        ylabel="normal gripping force (N)",
        title="Fig 15: gripper force generated versus time",
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def _gamma(result):
    fig, ax = _figure()
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, result.gamma[:, k], color=_colour(k), lw=1.8, label=f"gamma, {tip}")
    _t0_line(ax, result)
    _event_marks(ax, result, {"force_control_on"}, {"color": "tab:green", "lw": 0.6, "alpha": 0.6})
    ax.set(
        xlabel="time (s)",
        ylabel="gamma (-)",
        title="Foundation compensation gain gamma of Eq 14 (green: force control on)",
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _momentum(result):
    fig, ax = _figure()
    d = result.momentum - result.momentum[0]
    ax.plot(result.t, d[:, 0], label="p_x - p_x(0) (kg m/s)")
    ax.plot(result.t, d[:, 1], label="p_y - p_y(0) (kg m/s)")
    ax.plot(result.t, d[:, 2], label="L_z - L_z(0) (kg m²/s)")
    drift = result.momentum_drift()
    ax.set(
        xlabel="time (s)",
        ylabel="change of total momentum",
        title=(
            f"Momentum of robot + object: drift {drift['linear_rel']:.1e} (linear), "
            f"{drift['angular_rel']:.1e} (angular) relative"
        ),
    )
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _object_path(result):
    fig, ax = _figure()
    ax.plot(result.obj[:, 0], result.obj[:, 1], color="tab:green", lw=1.8, label="object centre")
    ax.plot(result.base[:, 0], result.base[:, 1], color="0.3", lw=1.5, label="base centre of mass")
    for k, tip in enumerate(result.tips):
        ax.plot(
            result.tip[:, k, 0], result.tip[:, k, 1], color=_colour(k), lw=0.8, alpha=0.6,
            label=tip,
        )  # fmt: skip
    ax.set(xlabel="X (m)", ylabel="Y (m)", title="Object, base and tip paths")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _friction(result):
    fig, ax = _figure()
    ratio = result.friction_ratio
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, ratio[:, k], color=_colour(k), lw=1.5, label=f"contact, {tip}")
    _t0_line(ax, result)
    ax.set(
        xlabel="time (s)",
        ylabel="|F_t| / F (-)",
        ylim=(0, None),
        title="Friction ratio a friction grasp would need (pad force over normal force)",
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


#: The figures of the whole run, by file name (the per-arm ones are :func:`figures`'s).
FIGURES = {
    "fig14_base_rotation.png": _base_rotation,
    "fig15_gripper_force.png": _forces,
    "gamma.png": _gamma,
    "momentum_drift.png": _momentum,
    "object_path.png": _object_path,
    "friction_ratio.png": _friction,
}


def figures(result) -> dict[str, Callable]:
    """Every figure of ``result``, file name -> maker: per arm its tip path, x and y, then :data:`FIGURES`.

    An arm that reproduces the paper's Fig ``n`` (``result.scenario.robot.figures``)
    has ``fig<n>_<tip>_path.png``, ``fig<n+2>_<tip>_x.png`` and ``fig<n+4>_<tip>_y.png``
    (the paper's Figs 8-13 for its two arms), in the paper's order; another arm
    ``<tip>_path.png``, ``<tip>_x.png`` and ``<tip>_y.png``.
    """
    numbers = result.scenario.robot.figures or (None,) * len(result.tips)
    makers = {}
    for shift, what in ((0, "path"), (2, "x"), (4, "y")):
        for k in range(len(result.tips)):
            n = numbers[k] and numbers[k] + shift
            name = (
                f"fig{n:02d}_{result.tips[k]}_{what}.png" if n else f"{result.tips[k]}_{what}.png"
            )
            if what == "path":
                makers[name] = lambda r, k=k, n=n: _tip_path(r, k, n)
            else:
                makers[name] = lambda r, k=k, n=n, a=shift // 2 - 1: _tip_coordinate(r, k, a, n)
    return dict(sorted(makers.items())) | FIGURES


def plot_all(result, directory: str | Path) -> list[Path]:
    """Write every figure of :func:`figures` for ``result`` into ``directory``; return the paths."""
    directory = Path(directory)
    if result.t.size < 2:
        return []
    return [_save(make(result), directory / name) for name, make in figures(result).items()]
