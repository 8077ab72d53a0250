"""The figures of a run: the paper's Figs 8-15 and what a reader also needs to trust them.

:func:`plot_all` writes one file per figure (:func:`figures` names them), PNG by default
or SVG or PDF (:mod:`ffdock.formats`); :func:`figure` draws one (``Result.plot``). Per
arm: its tip path and its tip's x and y against time, numbered as the paper's
Figs 8-13 where the scenario says which of the paper's figures each arm
reproduces (``[robot] figures``); then the base rotation (Fig 14), the gripping
forces (Fig 15) and the figures the paper does not show. Titles carry the
paper's figure number where the figure reproduces one; axes carry units.

One style runs through them: an arm keeps its colour and line style in every
figure (arms whose curves coincide stay apart), an element of the energy books
its colour in every panel; a figure with a gripping force shows the docking band
and ``F_lim``; the events that matter (``F_lim`` first reached, force control on
and off per arm, contact and grasp lost, crush) are marked and named in the
legend; paths are drawn at equal scales, with their start and end.

Uses matplotlib's object API on its own figures (no pyplot state), with the Agg
canvas, so it runs headless; each figure is drawn once, at fixed margins. The style is
:mod:`ffdock._style`'s, shared with the sweeps' maps (:mod:`ffdock.maps`).
"""

from __future__ import annotations

import io
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ._style import (
    _BAND,
    _CRUSH,
    _ELEMENTS,
    _EVENTS,
    _F_LIM,
    _STYLES,
    _T0,
    FRICTION_FLOOR,
    _arm,
    _colour,
    _element_colours,
    _figure,
    _in_colour,
    _legend_right,
    _styled,
    _tick_text,
)
from .errors import InputError
from .formats import DPI, FORMATS, check_format
from .io import atomic_write_bytes
from .plots_capture import capture_figures
from .plots_space import space_figures

__all__ = [
    "DPI", "FIGURES", "FORMATS", "check_format", "figure", "figures", "plot_all", "plot_attitude",
    "plot_rotor",
]  # fmt: skip


def _scaled(values: np.ndarray) -> tuple[np.ndarray, str]:
    """``values`` over a power of ten and that power's text (``"1e-9 "``, or ``""`` for 1),
    for an axis label that carries the scale (no offset text to collide with a title)."""
    peak = float(np.nanmax(np.abs(values))) if values.size else 0.0
    if not np.isfinite(peak) or peak == 0.0 or 1e-2 <= peak < 1e3:
        return values, ""
    scale = 10.0 ** math.floor(math.log10(peak))
    return values / scale, f"{_tick_text(scale)} "


def _save(fig: Figure, path: Path, format: str | None = None, dpi: float = DPI) -> Path:
    """``fig`` written atomically: with ``format``, to ``path`` with its suffix made
    ``.<format>``; without, to ``path`` in the format its suffix names (PNG if none of
    :data:`FORMATS`)."""
    if format is None:
        format = path.suffix[1:] if path.suffix[1:] in FORMATS else FORMATS[0]
    else:
        path = path.with_suffix(f".{format}")
    buf = io.BytesIO()
    # A PDF or SVG would carry the time it was made: written without, a run's files are the
    # same bytes each time it is drawn
    metadata = (
        {"CreationDate": None} if format == "pdf" else {"Date": None} if format == "svg" else None
    )
    fig.savefig(buf, format=format, dpi=dpi, metadata=metadata)
    return atomic_write_bytes(path, buf.getvalue())


def _t0_line(ax, result):
    """The phases' starts: t0, and t_end where a hold follows the path."""
    tr = result.scenario.trajectory
    ax.axvline(tr.t0, **_T0, label="t0 (grasp → dock)")
    if tr.hold > 0.0:
        ax.axvline(tr.t_end, **_T0, label="t_end (dock → hold)")


def _title(fig_no: int | None, text: str) -> str:
    return f"Fig {fig_no}: {text}" if fig_no else text[0].upper() + text[1:]


def _start_end(ax, xy: np.ndarray, colour: str) -> None:
    """Start (open circle) and end (square) markers of a path ``xy`` (N, 2)."""
    ax.plot(*xy[0, :2], "o", color=colour, ms=7, mfc="white", mew=2, label="start")
    ax.plot(*xy[-1, :2], "s", color=colour, ms=7, label="end")


@_styled
def _tip_path(result, k: int, fig_no: int | None):
    fig, ax = _figure(8.5, 4.8, legend=1.6)
    ax.plot(result.tip_ref[:, k, 0], result.tip_ref[:, k, 1], "k--", lw=1.2, label="reference")
    ax.plot(result.tip[:, k, 0], result.tip[:, k, 1], color=_colour(k), lw=1.8, label="actual")
    _start_end(ax, result.tip[:, k], _colour(k))
    ax.plot(*result.tip_ref[-1, k, :2], "k+", ms=10, mew=1.5, label="end, reference")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="X tip (m)", ylabel="Y tip (m)")
    ax.set_title(_title(fig_no, f"reference and actual tip path, {result.tips[k]}"), loc="left")
    _legend_right(ax)
    return fig


@_styled
def _tip_coordinate(result, k: int, axis: int, fig_no: int | None):
    name = "XY"[axis]
    fig, ax = _figure(legend=1.7)
    ax.plot(result.t, result.tip_ref[:, k, axis], "k--", lw=1.2, label="reference")
    ax.plot(result.t, result.tip[:, k, axis], color=_colour(k), lw=1.8, label="actual")
    _t0_line(ax, result)
    ax.set(
        xlabel="time (s)",
        ylabel=f"{name} tip (m)",
        title=_title(fig_no, f"tip {name} displacement of {result.tips[k]} versus time"),
    )
    _legend_right(ax)
    return fig


@_styled
def _base_rotation(result):
    fig, ax = _figure(legend=2.3)
    phi = np.degrees(result.base[:, 2])
    ax.plot(result.t, phi, color=_ELEMENTS["robot"], lw=1.8, label="base angle phi")
    _t0_line(ax, result)
    peak_rad, t_peak = result.peak_base_rotation()
    peak = math.degrees(peak_rad)
    end = float(phi[-1] - phi[0])
    ax.plot(t_peak, phi[0] + peak, "o", color="k", ms=7, mfc="white", mew=2,
            label=f"largest: {peak:.2f} deg at {t_peak:.2f} s")  # fmt: skip
    ax.plot(result.t[-1], phi[-1], "s", color="k", ms=7,
            label=f"end: {end:.2f} deg at {result.t[-1]:.2f} s")  # fmt: skip
    ax.annotate(f"{peak:.2f} deg", (t_peak, phi[0] + peak), textcoords="offset points",
                xytext=(0, 8), ha="center", va="bottom")  # fmt: skip
    ax.annotate(f"{end:.2f} deg", (result.t[-1], phi[-1]), textcoords="offset points",
                xytext=(-6, 8), ha="right", va="bottom")  # fmt: skip
    ax.margins(y=0.12)
    ax.set(
        xlabel="time (s)",
        ylabel="phi (deg)",
        title="Fig 14: robot base rotation versus time (" + _attitude_text(result) + ")",
    )
    _legend_right(ax)
    return fig


def _mark_events(ax, result, values: np.ndarray, kinds=_EVENTS, after=None) -> None:
    """Mark each arm's events of ``kinds`` on its curve ``values`` (N, n_arms), one legend
    entry per arm and kind; with ``after`` (tip -> s or None), only those after that time."""
    for k, tip in enumerate(result.tips):
        for kind, (marker, filled, what) in kinds.items():
            ts = [e.t for e in result.events if e.kind == kind and e.arm == tip]
            since = (after or {}).get(tip)
            ts = [t for t in ts if since is None or t > since]
            if ts:
                ax.plot(ts, np.interp(ts, result.t, values[:, k]), marker, color=_colour(k),
                        ms=9 if k == 0 else 6, mew=1.8, mfc=_colour(k) if filled else "white",
                        ls="none", label=f"{what}, {tip}", zorder=5)  # fmt: skip


@_styled
def _forces(result):
    fig, ax = _figure(8.8, 4.8, legend=2.9)
    crush = result.scenario.contact.crush_limit
    force = result.force
    (lo, hi), f_lim = _docking_band(), result.F_lim
    ax.axhspan(lo, hi, **_BAND, label=f"docking band [{lo:g}, {hi:g}] N")
    ax.axhline(f_lim, **_F_LIM, label=f"F_lim = {f_lim:g} N")
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, force[:, k], **_arm(k), label=f"gripper, {tip}")
    _t0_line(ax, result)
    first = result.first_time_at_F_lim()
    for k, (tip, t) in enumerate(first.items()):
        if t is not None:
            ax.plot(t, f_lim, "o", color=_colour(k), ms=13 if k == 0 else 7, mfc="none", mew=2,
                    label=f"F_lim first reached, {tip}: {t:.2f} s", zorder=6)  # fmt: skip
    # Force control's first start is that ring; its later starts and its stops are marked.
    _mark_events(ax, result, force, _EVENTS, after=first)
    top = 1.12 * max(float(force.max()), hi, f_lim)
    if crush <= top:
        ax.axhline(crush, color=_CRUSH, ls="-.", lw=1, label=f"crush limit = {crush:g} N")
    else:  # off the scale: a mark on the top edge, so that the forces keep the axes' height
        ax.plot([0.985], [top], "^", color=_CRUSH, ms=9, clip_on=False, zorder=6,
                transform=ax.get_yaxis_transform(),
                label=f"crush limit = {crush:g} N (above the axes)")  # fmt: skip
    ax.set_ylim(min(0.0, float(force.min())), top)
    lost = [e for e in result.events if e.kind == "grasp_lost"]
    crushed = [e for e in result.events if e.kind == "crush"]
    if lost:
        ax.plot([e.t for e in lost], [0.0] * len(lost), "kx", ms=9, mew=2, label="grasp lost")
    if crushed:
        ax.plot([e.t for e in crushed], [crush] * len(crushed), "v", color=_CRUSH, ms=8,
                label="crush")  # fmt: skip
    ax.set(
        xlabel="time (s)",
        ylabel="normal gripping force (N)",
        title="Fig 15: gripper force generated versus time",
    )
    _legend_right(ax)
    return fig


def _docking_band() -> tuple[float, float]:
    """The docking band a run is judged against, N (the sweeps' verdict's)."""
    from .sweep.table import BAND

    return BAND


@_styled
def _gamma(result):
    fig, ax = _figure(8.8, 4.6, legend=2.6)
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, result.gamma[:, k], **_arm(k), label=f"gamma, {tip}")
    _t0_line(ax, result)
    _mark_events(ax, result, result.gamma)
    ax.margins(y=0.08)
    ax.set(
        xlabel="time (s)",
        ylabel="gamma (-)",
    )
    ax.set_title(
        "Foundation compensation gain gamma of Eq 14 (marks: force control per arm)",
        fontsize="medium",
    )
    _legend_right(ax)
    return fig


@_styled
def _momentum(result):
    fig, (lin, ang) = _figure(7.5, 6.0, rows=2, top=0.65, gap=0.3)
    # The balance p(t) - p(0) - J(t): J the impulse of the forces from outside (zero without)
    d = result.momentum - result.momentum[0] - result.impulse()
    less = "impulse.p_x" in result.series

    def label(x: str) -> str:
        return f"{x} - {x}(0)" + (f" - J_{x[-1]}" if less else "")

    k = 3 if result.spatial else 2  # the linear entries, then the angular ones
    p, p_scale = _scaled(d[:, :k])
    L, L_scale = _scaled(d[:, k:])
    styles = (("tab:blue", "-"), ("tab:red", "--"), ("tab:green", ":"))
    for c in range(k):
        lin.plot(result.t, p[:, c], color=styles[c][0], ls=styles[c][1], lw=1.5,
                 label=label(f"p_{'xyz'[c]}"))  # fmt: skip
    names = ("L_x", "L_y", "L_z") if result.spatial else ("L_z",)
    for c, name in enumerate(names):
        colour, style = ("0.2", "-") if name == "L_z" else styles[c]
        ang.plot(result.t, L[:, c], color=colour, ls=style, lw=1.5,
                 label=label(name) + ", about the origin")  # fmt: skip
    drift = result.momentum_drift()
    what = "less the impulse J of the forces from outside" if less else "change since t = 0"
    fig.suptitle(
        f"Total momentum of robot + object, {what}\n"
        f"largest drift {drift['linear_rel']:.1e} (linear), {drift['angular_rel']:.1e} "
        "(angular) of what the object carried",
        fontsize="medium",
    )
    lin.set(ylabel=f"linear ({p_scale}kg m/s)")
    ang.set(ylabel=f"angular ({L_scale}kg m²/s)", xlabel="time (s)")
    for ax in (lin, ang):
        ax.legend(loc="upper left", fontsize="small")
    return fig


@_styled
def _object_path(result):
    fig, ax = _figure(7.5, 5.6, legend=1.9)
    paths = [
        (result.obj[:, :2], _ELEMENTS["object"], "-", 1.8, "object centre"),
        (result.base[:, :2], _ELEMENTS["robot"], "-", 1.5, "base centre of mass"),
    ]
    paths += [(result.tip[:, k], _colour(k), _STYLES[k % len(_STYLES)], 1.0, f"tip, {tip}")
              for k, tip in enumerate(result.tips)]  # fmt: skip
    for xy, colour, style, width, label in paths:
        ax.plot(xy[:, 0], xy[:, 1], color=colour, ls=style, lw=width, label=label)
        ax.plot(*xy[0, :2], "o", color=colour, ms=6, mfc="white", mew=1.5)
        ax.plot(*xy[-1, :2], "s", color=colour, ms=6)
    ax.plot([], [], "o", color="k", mfc="white", mew=1.5, label="start (t = 0)")
    ax.plot([], [], "s", color="k", label=f"end (t = {result.t[-1]:.2f} s)")
    ax.set(xlabel="X (m)", ylabel="Y (m)", title="Object, base and tip paths")
    ax.set_aspect("equal", adjustable="datalim")
    _legend_right(ax)
    return fig


@_styled
def _friction(result):
    fig, ax = _figure(legend=1.6)
    floor = FRICTION_FLOOR * result.F_lim
    ratio = np.where(result.force >= floor, result.friction_ratio, np.nan)
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, ratio[:, k], **_arm(k), label=f"contact, {tip}")
    _t0_line(ax, result)
    contact = result.scenario.contact
    coulomb = getattr(contact, "tangential", "pad") == "coulomb"
    if coulomb:  # the cone the contacts slip at, and what they carry while slipping
        ax.axhline(contact.mu_s, color="k", ls="--", lw=1.0, label=f"mu_s = {contact.mu_s:g}")
        ax.axhline(contact.mu_k, color="k", ls=":", lw=1.0, label=f"mu_k = {contact.mu_k:g}")
    ax.set(xlabel="time (s)", ylabel="|F_t| / F (-)", ylim=(0, None))
    what = (
        "Friction ratio of the Coulomb contacts (tangential over normal force)"
        if coulomb
        else "Friction ratio a friction grasp would need (pad force over normal force)"
    )
    ax.set_title(
        f"{what}\ndrawn where F ≥ {FRICTION_FLOOR:g} F_lim = {floor:g} N (below it the grip "
        "is still closing)",
        fontsize="medium",
    )
    _legend_right(ax)
    return fig


@_styled
def _energy(result):
    """Stored energy per element (stacked), dissipated energy per element, each domain's residual."""
    fig, (stored_ax, dissipated_ax, residual_ax) = _figure(
        10.0, 9.8, rows=3, legend=3.1, top=0.4, gap=0.75
    )
    from .columns import BODY_BOOKS, book_series

    e, t, tips, colour = result.energy, result.t, result.tips, _element_colours(result)
    # What the parts declare (ffdock.books): the bodies' stored energies, then every stored and
    # every dissipated book of every part (per arm: its contact's and its controller's).
    stored = [(b.name, b.part_of, f"{b.label} kinetic", 0) for b in BODY_BOOKS]
    dissipated = []
    for tip, b in result.books:
        k = tips.index(tip) if tip else 0
        entry = (book_series(tip, b), b.part_of, f"{b.label}, {tip}" if tip else b.label, k)
        if b.kind == "stored":
            stored.append(entry)
        elif b.kind == "dissipated":
            dissipated.append(entry)
    stored = stored[:2] + sorted(stored[2:], key=lambda item: item[3])  # arm by arm
    dissipated.sort(key=lambda item: item[3])
    layers = stored_ax.stackplot(
        t, *(e[name] for name, *_ in stored), labels=[label for _, _, label, _ in stored],
        colors=[colour[element] for _, element, _, _ in stored], alpha=0.85,
    )  # fmt: skip
    for layer, (name, _, _, k) in zip(layers, stored, strict=True):
        if k % 2 and name not in ("T_robot", "T_object"):
            layer.set_hatch("///")  # the second arm's layers hatched
            layer.set_edgecolor("white")
    stored_ax.set(ylabel="stored energy (J)", title="Energy stored by each element (stacked)")
    _legend_right(stored_ax, ncols=1)
    for name, element, label, k in dissipated:
        dissipated_ax.plot(t, e[name], **_in_colour(k, colour[element]), label=label)
    dissipated_ax.set(
        ylabel="dissipated since t = 0 (J)", title="Energy dissipated by each element"
    )
    _legend_right(dissipated_ax)
    residuals, scale = _scaled(np.array([e["residual_physical"], e["residual_controller"]]))
    residual_ax.plot(t, residuals[0], color="k", lw=1.3, label="physical domain")
    residual_ax.plot(t, residuals[1], color="0.5", ls="--", lw=1.3, label="controller domain")
    rel = result.energy_residual()
    residual_ax.set(
        xlabel="time (s)",
        ylabel=f"residual ({scale}J)",
        title=(
            "Books' residual, stored - stored(0) - work + dissipated\n("
            + ", ".join(f"{d} {v:.1e}" for d, v in rel.items())
            + " of the largest energy exchanged)"
        ),
    )
    _legend_right(residual_ax)
    for ax in (stored_ax, dissipated_ax, residual_ax):
        _t0_line(ax, result)
        ax.title.set_fontsize("medium")
    return fig


@_styled
def _power(result):
    """The power through each arm's main ports, with force control's events marked per arm."""
    fig, ax = _figure(10.0, 5.6, legend=3.1)
    from .columns import power_series

    # The ports the parts declare (ffdock.books.Book.port), arm by arm.
    colour, tips = _element_colours(result), result.tips
    ports = [(tip, b) for tip, b in result.books if b.port]
    ports.sort(key=lambda item: tips.index(item[0]) if item[0] else len(tips))
    for tip, b in ports:
        k = tips.index(tip) if tip else len(tips)
        ax.plot(result.t, result.power[power_series(tip, b)],
                **_in_colour(k, colour[b.part_of]),
                label=f"{b.label}, {tip}" if tip else b.label)  # fmt: skip
    _t0_line(ax, result)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.06 * (len(result.tips) + 1) * (hi - lo))  # room for the marks
    for k, tip in enumerate(result.tips):  # force control's events in a row per arm, on top
        for kind, (marker, filled, what) in _EVENTS.items():
            ts = [e.t for e in result.events if e.kind == kind and e.arm == tip]
            if ts:
                ax.plot(ts, [0.96 - 0.05 * k] * len(ts), marker, color=_colour(k), ms=8,
                        mew=1.5, mfc=_colour(k) if filled else "white", ls="none",
                        transform=ax.get_xaxis_transform(), label=f"{what}, {tip}")  # fmt: skip
    ax.set(
        xlabel="time (s)",
        ylabel="power (W)",
        title="Power through the ports (marks: force control on and off, per arm)",
    )
    _legend_right(ax)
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


def _attitude_text(result) -> str:
    """How the run's base is held: ``"no attitude control"`` (the paper's), or its wheel's law."""
    law = result.scenario.attitude.law
    return "no attitude control" if law == "none" else f"attitude: {law.replace('_', ' ')}"


def _rotor_limits(result) -> tuple[float | None, float | None]:
    """The wheel's torque (N m) and speed (rad/s) limits, None for a free rotor."""
    att = result.scenario.attitude
    if att.law != "reaction_wheel":
        return None, None
    J_r = float(
        np.max(np.abs(result.series["attitude.rotor_momentum"]))
        / max(float(np.max(np.abs(result.series["attitude.rotor_rate"]))), 1e-300)
    )
    return att.torque_max, att.momentum_max / J_r if J_r > 0 else None


@_styled
def _rotor(result):
    """The momentum wheel: the base's rotation, the rotor's speed and the motor's torque
    against their limits, the saturations marked."""
    fig, axes = _figure(8.0, 7.2, rows=3, legend=2.6)
    s, t = result.series, result.t
    turn = np.degrees(result.base[:, 2] - result.base[0, 2])
    axes[0].plot(t, turn, color=_ELEMENTS["robot"], lw=1.8, label="base rotation")
    axes[0].set(ylabel="phi - phi(0) (deg)",
                title=f"Base and momentum wheel ({_attitude_text(result)})")  # fmt: skip
    tau_max, w_max = _rotor_limits(result)
    axes[1].plot(t, s["attitude.rotor_rate"], color="tab:blue", lw=1.6, label="rotor rate")
    axes[2].plot(t, s["attitude.rotor_torque"], color="tab:red", lw=1.6, label="motor torque")
    if tau_max is not None:
        axes[2].plot(t, s["attitude.torque_command"], color="tab:red", lw=1.0, ls=":",
                     label="commanded")  # fmt: skip
        for sign in (1, -1):
            axes[2].axhline(sign * tau_max, color="k", lw=0.9, ls="--",
                            label=f"torque limit {tau_max:g} N m" if sign > 0 else None)  # fmt: skip
            if w_max is not None:
                axes[1].axhline(sign * w_max, color="k", lw=0.9, ls="--",
                                label=f"speed limit {w_max:.0f} rad/s" if sign > 0 else None)  # fmt: skip
        axes[2].set_ylim(*_padded(s["attitude.rotor_torque"], tau_max))
        axes[1].set_ylim(*_padded(s["attitude.rotor_rate"], w_max))
    for e in result.events:
        if e.kind.startswith("wheel_"):
            for ax in axes:
                ax.axvline(e.t, color="0.5", lw=0.8, ls="-.")
    axes[1].set(ylabel="omega_r (rad/s)")
    axes[2].set(ylabel="tau (N m)", xlabel="time (s)")
    for ax in axes:
        _t0_line(ax, result)
        _legend_right(ax)
    return fig


def _padded(values: np.ndarray, limit: float | None) -> tuple[float, float]:
    """Axis limits that show ``values`` and, if it is near them, ``+-limit``."""
    top = float(np.max(np.abs(values))) or 1.0
    if limit is not None and limit < 4 * top:
        top = limit
    return -1.15 * top, 1.15 * top


@_styled
def plot_attitude(results, path) -> Path:
    """The base's rotation (deg) of several runs in one figure (e.g. ``paper``, ``reaction_wheel``
    and ``reaction_wheel_small``: without a wheel, with one that holds it, with one that
    saturates), each named by its scenario and its largest rotation; written to ``path``."""
    fig, ax = _figure(8.6, 4.6, legend=3.2)
    for k, r in enumerate(results):
        turn = np.degrees(r.base[:, 2] - r.base[0, 2])
        peak = math.degrees(r.peak_base_rotation()[0])
        ax.plot(r.t, turn, color=_colour(k), lw=1.8,
                label=f"{r.scenario.name}: peak {peak:.3g} deg")  # fmt: skip
    _t0_line(ax, results[0])
    ax.set(xlabel="time (s)", ylabel="phi - phi(0) (deg)",
           title="Base rotation with and without a momentum wheel")  # fmt: skip
    _legend_right(ax)
    return _save(fig, Path(path))


def plot_rotor(result, path) -> Path:
    """``rotor.png`` of a run with a momentum wheel (its base's rotation, the rotor's speed and
    the motor's torque against their limits), written to ``path``."""
    return _save(_rotor(result), Path(path))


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
    rotor = {"rotor.png": _rotor} if "attitude.rotor_rate" in result.series else {}
    return (
        dict(sorted(makers.items())) | FIGURES | rotor | capture_figures(result)
        | space_figures(result)
    )  # fmt: skip


def figure(result, name: str) -> Figure:
    """The figure ``name`` of ``result`` (:meth:`ffdock.result.Result.plot`): a matplotlib
    :class:`~matplotlib.figure.Figure` on an Agg canvas, drawn as :func:`plot_all` writes it.

    ``name`` is its file's stem (``"fig15_gripper_force"``); another is a one-line
    :class:`~ffdock.errors.InputError` naming those of this run (:func:`figures`).
    """
    makers = {Path(file).stem: make for file, make in figures(result).items()}
    if name not in makers:
        raise InputError("figure", f"got {name!r}", f"expected one of {list(makers)}")
    return makers[name](result)


#: What a worker process of :func:`plot_all` draws from: ``(result, directory)``, set in
#: the parent before the workers fork (so the run is never pickled).
_JOB: tuple | None = None


def _draw(name: str) -> Path:
    result, directory, format, dpi = _JOB
    return _save(figures(result)[name](result), directory / name, format, dpi)


def _die_with_parent(parent: int) -> None:
    """A worker of :func:`plot_all` ends with the process that started it, and leaves Ctrl-C
    to it.

    Forked workers hold each other's ends of the pool's pipes, so a parent killed outright
    (SIGKILL) would leave them waiting on the pipe for ever: Linux's ``PR_SET_PDEATHSIG``
    has the kernel kill the worker when its parent dies (and a parent that died before
    the call has already left it to another). A terminal's Ctrl-C reaches every process
    of its group: the worker ignores it, and the parent, which handles it, stops the pool.
    """
    import ctypes
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    ctypes.CDLL(None).prctl(1, int(signal.SIGKILL))  # 1: PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(0)


def _workers(n_figures: int) -> int:
    """Worker processes for ``n_figures``: one per core this process may use, 1 without fork."""
    import multiprocessing

    if (
        sys.platform != "linux"
        or "fork" not in multiprocessing.get_all_start_methods()
        or multiprocessing.current_process().daemon  # a daemon may not start processes
    ):
        return 1
    return max(1, min(len(os.sched_getaffinity(0)), n_figures))


#: Figures that take longest, drawn first so that the workers finish together.
_SLOW_FIRST = ("energy.png", "power.png", "fig15_gripper_force.png")


def plot_all(
    result,
    directory: str | Path,
    *,
    progress: Callable[[str], object] | None = None,
    meanwhile: Callable[[], object] | None = None,
    format: str = "png",
    dpi: float = DPI,
) -> list[Path]:
    """Write every figure of :func:`figures` for ``result`` into ``directory``; return the paths.

    Each figure is drawn once (fixed margins, Agg) and written atomically, in ``format``
    (one of :data:`FORMATS`, the file's suffix: ``fig15_gripper_force.svg``) at ``dpi``
    dots per inch (:data:`DPI` by default; :func:`check_format` says what is accepted).
    ``progress`` is called with each file's name. With
    two or more cores (and ``fork``, on Linux) the figures are drawn by that many worker
    processes, otherwise one after the other; ``progress(name)`` is called in this process
    after each figure is written. The paths come in :func:`figures`'s order either way.
    ``meanwhile()``, if given, is called once in this process while the workers draw (with
    one core, before the figures are drawn): the caller's other work, overlapped with theirs.
    """
    global _JOB
    format, dpi = check_format(format, dpi)
    directory = Path(directory)
    if result.t.size < 2:
        if meanwhile is not None:
            meanwhile()
        return []
    names = list(figures(result))
    done: dict[str, Path] = {}
    workers = _workers(len(names))
    if workers > 1:
        import concurrent.futures
        import multiprocessing
        from concurrent.futures.process import BrokenProcessPool

        order = [n for n in _SLOW_FIRST if n in names] + [n for n in names if n not in _SLOW_FIRST]
        _JOB = (result, directory, format, dpi)
        try:
            with concurrent.futures.ProcessPoolExecutor(
                workers, mp_context=multiprocessing.get_context("fork"),
                initializer=_die_with_parent, initargs=(os.getpid(),),
            ) as pool:  # fmt: skip
                try:
                    futures = {pool.submit(_draw, name): name for name in order}
                    if meanwhile is not None:
                        meanwhile, work = None, meanwhile
                        work()
                    for future in concurrent.futures.as_completed(futures):
                        done[futures[future]] = path = future.result()
                        if progress is not None:
                            progress(path.name)
                except BaseException:  # Ctrl-C included: the figures not begun are not drawn
                    pool.shutdown(wait=True, cancel_futures=True)
                    raise
        except (OSError, BrokenProcessPool):
            pass  # no processes to be had: what is missing is drawn here
        finally:
            _JOB = None
    if meanwhile is not None:
        meanwhile()
    for name in names:
        if name not in done:
            done[name] = _save(figures(result)[name](result), directory / name, format, dpi)
            if progress is not None:
                progress(done[name].name)
    return [done[name] for name in names]
