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
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .io import atomic_write_bytes
from .scenario import value_text

__all__ = ["FIGURES", "figures", "plot_all", "plot_force_band", "plot_force_map"]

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


def _energy(result):
    """Stored energy per element (stacked), dissipated energy per element, each domain's residual."""
    fig = Figure(figsize=(8.0, 9.0), layout="constrained")
    FigureCanvasAgg(fig)
    stored_ax, dissipated_ax, residual_ax = fig.subplots(3, 1, sharex=True)
    e, t, tips = result.energy, result.t, result.tips
    stored = [("T_robot", "robot kinetic"), ("T_object", "object kinetic")]
    dissipated = []
    for tip in tips:
        stored += [
            (f"V_contact_{tip}", f"contact, {tip}"),
            (f"V_controller_{tip}", f"controller M_c, K_c, {tip}"),
            (f"T_foundation_{tip}", f"foundation kinetic, {tip}"),
            (f"V_foundation_{tip}", f"foundation spring, {tip}"),
        ]
        dissipated += [
            (f"D_contact_{tip}", f"contact, {tip}"),
            (f"D_controller_{tip}", f"controller R_c, {tip}"),
            (f"D_foundation_{tip}", f"foundation R_f, {tip}"),
        ]
    stored_ax.stackplot(t, *(e[k] for k, _ in stored), labels=[label for _, label in stored])
    stored_ax.set(ylabel="stored energy (J)", title="Energy stored by each element (stacked)")
    stored_ax.legend(fontsize="x-small", ncol=2, loc="upper left")
    for k, label in dissipated:
        dissipated_ax.plot(t, e[k], lw=1.4, label=label)
    dissipated_ax.set(
        ylabel="dissipated since t = 0 (J)", title="Energy dissipated by each element"
    )
    dissipated_ax.legend(fontsize="x-small", ncol=2)
    for domain in ("physical", "controller"):
        residual_ax.plot(t, e[f"residual_{domain}"], lw=1.2, label=f"{domain} domain")
    rel = result.energy_residual()
    residual_ax.set(
        xlabel="time (s)",
        ylabel="residual (J)",
        title=(
            "Books' residual, stored - stored(0) - work + dissipated\n("
            + ", ".join(f"{d} {v:.1e}" for d, v in rel.items())
            + " of the largest energy exchanged)"
        ),
    )
    residual_ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    residual_ax.legend(fontsize="small")
    for ax in (stored_ax, dissipated_ax, residual_ax):
        _t0_line(ax, result)
        ax.grid(alpha=0.3)
    return fig


def _power(result):
    """The power through each arm's main ports, with force control's start marked."""
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    styles = {
        "P_actuator": ("-", "actuators into the robot"),
        "P_contact": (":", "into the contact"),
        "P_drive": ("--", "drive into the foundation"),
        "P_feedback": ("-.", "foundation's feedback"),
    }
    for k, tip in enumerate(result.tips):
        for name, (style, label) in styles.items():
            ax.plot(
                result.t, result.power[f"{name}_{tip}"], style, color=_colour(k), lw=1.3,
                label=f"{label}, {tip}",
            )  # fmt: skip
    _t0_line(ax, result)
    _event_marks(ax, result, {"force_control_on"}, {"color": "tab:green", "lw": 0.6, "alpha": 0.6})
    ax.set(
        xlabel="time (s)",
        ylabel="power (W)",
        title="Power through the ports (green: force control on, F at F_lim)",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small", ncol=2)
    return fig


#: The figures of the whole run, by file name (the per-arm ones are :func:`figures`'s).
FIGURES = {
    "fig14_base_rotation.png": _base_rotation,
    "fig15_gripper_force.png": _forces,
    "gamma.png": _gamma,
    "momentum_drift.png": _momentum,
    "object_path.png": _object_path,
    "friction_ratio.png": _friction,
    "energy.png": _energy,
    "power.png": _power,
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


def plot_all(result, directory: str | Path, *, progress=None) -> list[Path]:
    """Write every figure of :func:`figures` for ``result`` into ``directory``; return the paths.

    ``progress(name)``, if given, is called with each figure's file name once it is written.
    """
    directory = Path(directory)
    if result.t.size < 2:
        return []
    paths = []
    for name, make in figures(result).items():
        paths.append(_save(make(result), directory / name))
        if progress is not None:
            progress(name)
    return paths


# --------------------------------------------------------------------------- sweeps

#: SI units of the scenario keys a sweep may vary, for the axis labels.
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
    "force_limit.F_lim": "N",
    "force_limit.K_GP": "1/N",
    "force_limit.K_GI": "1/(N s)",
    "force_limit.K_tau": "N/m",
    "force_limit.R_tau": "N s/m",
    "force_limit.F_margin": "N",
    "force_limit.R_A": "N s/m",
    "force_limit.v_max": "m/s",
    "force_limit.T_s": "s",
    "sensor.tau": "s",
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


def _key_label(key: str) -> str:
    """An axis label for a scenario key: the key and its unit (:data:`_UNITS`)."""
    unit = _UNITS.get(key.replace("adaptive.", "force_limit.", 1)) or (
        "deg" if key.startswith("initial.joints_deg.") else ""
    )
    return f"{key} ({unit})" if unit else key


def plot_force_band(result, key: str):
    """The docking force band (min..max per arm) of every run of a sweep against ``key``'s values.

    ``result`` is a :class:`ffdock.sweep.SweepResult`.

    Returns a matplotlib ``Figure`` (Agg canvas, no pyplot state).
    """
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
        position = {value_text(v): i for i, v in enumerate(values)}

        def place(v, k):
            return position[value_text(v)] + 0.08 * spread[k]

    lo, hi = result.band
    ax.axhspan(lo, hi, color="tab:green", alpha=0.12, label=f"band [{lo:g}, {hi:g}] N")
    f_lims = {r["F_lim"] for r in result.rows if r["F_lim"] is not None}
    if len(f_lims) == 1:
        (f_lim,) = f_lims
        ax.axhline(f_lim, color="k", ls="--", lw=1, label=f"F_lim = {f_lim:g} N")
    for k, arm in enumerate(result.labels):
        rows = [r for r in result.rows if r[f"dock_F_min_{arm}"] is not None]
        xs = [place(r[key], k) for r in rows]
        ax.vlines(
            xs,
            [r[f"dock_F_min_{arm}"] for r in rows],
            [r[f"dock_F_max_{arm}"] for r in rows],
            color=_colour(k),
            lw=3,
            alpha=0.8,
            label=f"arm {arm}: min..max",
        )
        ax.plot(xs, [r[f"dock_F_mean_{arm}"] for r in rows], "o", color=_colour(k), ms=4)
        if len(f_lims) > 1:
            ax.plot(
                xs, [r["F_lim"] for r in rows], "_", color="k", ms=10, label="F_lim" if k else None
            )
    # The runs out of the band and those that failed, marked at the foot of the axes.
    marks = (
        (lambda r: r["status"] == "ok" and not r["in_band"], "v", "tab:orange",
         "not in band (why_not in sweep.csv)"),
        (lambda r: r["status"] not in ("ok", "pending"), "X", "k",
         "run failed or not run (reason in sweep.csv)"),
    )  # fmt: skip
    for which, marker, colour, label in marks:
        runs = [r for r in result.rows if which(r)]
        if runs:
            ax.plot(
                [place(r[key], 0) for r in runs], [0.04] * len(runs), marker, color=colour, ms=8,
                transform=ax.get_xaxis_transform(), label=label,
            )  # fmt: skip
    if log:
        ax.set_xscale("log")
    if not numeric:
        ax.set_xticks(range(len(values)), [value_text(v) for v in values])
    counts = result.counts()
    ax.set(
        xlabel=_key_label(key),
        ylabel="normal gripping force while docking (N)",
        title=(
            f"Docking force band against {key}: {counts['in_band']} of {counts['runs']} runs "
            "in band"
        ),
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return fig


#: What each cell of a sweep's force map says, and its colour: the run finished in the
#: band; finished out of it; went above the crush limit; failed or was not run.
_MAP_VERDICTS = {
    "in band": "#7fc97f",
    "out of band": "#fdc086",
    "crushed": "#e7298a",
    "failed": "0.55",
}


def _map_axis(values: list) -> tuple[list, np.ndarray, str]:
    """A map axis: the values in plotting order, the cell edges and the scale.

    Positive numbers spanning at least a factor 20 sit on a ``"log"`` axis, each cell
    between the geometric means of its neighbours; other numbers on a ``"linear"`` one;
    anything else (or a single value) as ``"categories"`` at 0, 1, 2, ...
    """
    numeric = len(values) > 1 and all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        and abs(v) < 1e100 for v in values
    )  # fmt: skip
    if not numeric:
        return list(values), np.arange(len(values) + 1) - 0.5, "categories"
    order = sorted(values)
    log = min(order) > 0 and max(order) / min(order) >= 20
    x = np.log(np.array(order, dtype=float)) if log else np.array(order, dtype=float)
    inner = 0.5 * (x[1:] + x[:-1])
    edges = np.concatenate([[2 * x[0] - inner[0]], inner, [2 * x[-1] - inner[-1]]])
    return order, (np.exp(edges) if log else edges), ("log" if log else "linear")


def _verdict(row: dict) -> str:
    """A sweep row's cell in the force map (:data:`_MAP_VERDICTS`)."""
    if row.get("crushed"):
        return "crushed"
    if row["status"] != "ok":
        return "failed"
    return "in band" if row["in_band"] else "out of band"


def plot_force_map(result, row_key: str, col_key: str):
    """A sweep over two keys as a map: a cell per run, coloured by its docking-band verdict.

    ``row_key``'s values run up the vertical axis, ``col_key``'s along the horizontal one
    (log axes for positive values spanning a factor 20 or more, as K_g and the object's
    mass do). Each cell is coloured by whether its run stayed in the band (reached F_lim
    before t0, both forces in the band while docking, no lost grasp, no crush), left it,
    went above the crush limit, or failed; it shows the run's peak normal force over the
    whole run (N, both arms) and, below, the docking force's min..max.

    ``result`` is a :class:`ffdock.sweep.SweepResult` varying both keys.

    Returns a matplotlib ``Figure`` (Agg canvas, no pyplot state).
    """
    from matplotlib.patches import Patch

    for key in (row_key, col_key):
        if key not in result.vary:
            raise ValueError(f"plot_force_map: {key!r} is not a varied key of the sweep")
    fig = Figure(figsize=(6.4, 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    rows, row_edges, row_scale = _map_axis(result.vary[row_key])
    cols, col_edges, col_scale = _map_axis(result.vary[col_key])
    row_at = {value_text(v): i for i, v in enumerate(rows)}
    col_at = {value_text(v): j for j, v in enumerate(cols)}
    seen = set()
    for r in result.rows:
        i, j = row_at[value_text(r[row_key])], col_at[value_text(r[col_key])]
        verdict = _verdict(r)
        seen.add(verdict)
        x0, x1, y0, y1 = col_edges[j], col_edges[j + 1], row_edges[i], row_edges[i + 1]
        ax.fill([x0, x1, x1, x0], [y0, y0, y1, y1], color=_MAP_VERDICTS[verdict], ec="white",
                lw=2)  # fmt: skip
        peaks = [r.get(f"peak_F_{arm}") for arm in result.labels]
        peaks = [p for p in peaks if p is not None]
        lows = [r.get(f"dock_F_min_{arm}") for arm in result.labels]
        highs = [r.get(f"dock_F_max_{arm}") for arm in result.labels]
        text = f"{max(peaks):.1f} N" if peaks else "–"
        if None not in lows and None not in highs and lows:
            text += f"\n{min(lows):.1f}..{max(highs):.1f}"
        xc = math.sqrt(x0 * x1) if col_scale == "log" else 0.5 * (x0 + x1)
        yc = math.sqrt(y0 * y1) if row_scale == "log" else 0.5 * (y0 + y1)
        ax.text(xc, yc, text, ha="center", va="center", fontsize=8.5, linespacing=1.3)
    for scale, edges, values, set_scale, set_ticks, set_lim in (
        (col_scale, col_edges, cols, ax.set_xscale, ax.set_xticks, ax.set_xlim),
        (row_scale, row_edges, rows, ax.set_yscale, ax.set_yticks, ax.set_ylim),
    ):
        if scale == "log":
            set_scale("log")
        set_lim(edges[0], edges[-1])
        if scale == "categories":
            set_ticks(range(len(values)), [value_text(v) for v in values])
        else:
            set_ticks(values, [f"{v:g}" for v in values])
        set_ticks([], minor=True)
    counts = result.counts()
    lo, hi = result.band
    ax.set(xlabel=_key_label(col_key), ylabel=_key_label(row_key))
    ax.set_title(
        f"{result.scenario}: {counts['in_band']} of {counts['runs']} runs in band "
        f"[{lo:g}, {hi:g}] N\npeak normal force (N); below: docking min..max",
        fontsize=10,
    )
    handles = [Patch(color=c, label=v) for v, c in _MAP_VERDICTS.items() if v in seen]
    ax.legend(handles=handles, fontsize="small", loc="upper center", ncols=len(handles),
              bbox_to_anchor=(0.5, -0.12), frameon=False)  # fmt: skip
    return fig
