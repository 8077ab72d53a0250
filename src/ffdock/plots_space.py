"""The figures of a run in space (a free-flying root, :attr:`ffdock.result.Result.spatial`).

- ``tip_paths_3d.png``: every tip's actual and reference path in two projections, the x-y
  plane (seen from above) and the x-z plane (from the side), at equal scales;
- ``tip_z.png``: each tip's z against time, and its reference's;
- ``base_attitude.png``: the base's rotation angle since t = 0 and the components of its
  axis (:meth:`ffdock.result.Result.attitude`).

:func:`space_figures` is the entry :func:`ffdock.plots.figures` adds to a run's figures.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._style import _T0, _arm, _figure, _legend_right, _styled

__all__ = ["space_figures"]


def _t0(ax, result) -> None:
    ax.axvline(result.scenario.trajectory.t0, **_T0, label="t0 (grasp → dock)")


@_styled
def _tip_paths(result):
    fig, (top, side) = _figure(8.6, 8.0, rows=2, legend=2.2, gap=0.55)
    for ax, (i, j), view in ((top, (0, 1), "from above"), (side, (0, 2), "from the side")):
        for k, tip in enumerate(result.tips):
            ax.plot(result.tip_ref[:, k, i], result.tip_ref[:, k, j], "k--", lw=1.0,
                    label="reference" if k == 0 else None)  # fmt: skip
            ax.plot(result.tip[:, k, i], result.tip[:, k, j], **_arm(k), label=f"tip, {tip}")
            ax.plot(*result.tip[0, k, [i, j]], "o", color=_arm(k)["color"], mfc="white", mew=1.5)
            ax.plot(*result.tip[-1, k, [i, j]], "s", color=_arm(k)["color"])
        ax.plot([], [], "o", color="k", mfc="white", mew=1.5, label="start (t = 0)")
        ax.plot([], [], "s", color="k", label=f"end (t = {result.t[-1]:.2f} s)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel="X (m)", ylabel=f"{'XYZ'[j]} (m)", title=f"Tip paths, {view}")
        _legend_right(ax)
    return fig


@_styled
def _tip_z(result):
    fig, ax = _figure(legend=1.9)
    for k, tip in enumerate(result.tips):
        ax.plot(result.t, 1e3 * result.tip_ref[:, k, 2], "k--", lw=1.0,
                label="reference" if k == 0 else None)  # fmt: skip
        ax.plot(result.t, 1e3 * result.tip[:, k, 2], **_arm(k), label=f"tip, {tip}")
    _t0(ax, result)
    ax.set(
        xlabel="time (s)", ylabel="Z tip (mm)", title="Tips' Z (out of the x-y plane) versus time"
    )
    _legend_right(ax)
    return fig


@_styled
def _base_attitude(result):
    fig, (angle_ax, axis_ax) = _figure(7.5, 6.0, rows=2, legend=1.9, gap=0.35)
    angle, axis = result.attitude()
    axis = np.where(angle[:, None] > 1e-8, axis, np.nan)  # no axis to draw below 1e-6 deg
    angle_ax.plot(result.t, np.degrees(angle), color="0.3", lw=1.8, label="angle")
    for c, name, colour in zip(range(3), "xyz", ("tab:blue", "tab:red", "tab:green"), strict=True):
        axis_ax.plot(result.t, axis[:, c], color=colour, lw=1.5, label=f"axis, {name}")
    for ax in (angle_ax, axis_ax):
        _t0(ax, result)
        _legend_right(ax)
    i = int(np.argmax(angle)) if angle.size else 0
    angle_ax.set(
        ylabel="rotation since t = 0 (deg)",
        title=f"Base attitude: largest rotation {np.degrees(angle[i]):.3g} deg at "
        f"{result.t[i]:.2f} s",
    )
    axis_ax.set(xlabel="time (s)", ylabel="unit axis, world (-)", ylim=(-1.1, 1.1),
                title="Its axis (drawn where the angle exceeds 1e-6 deg)")  # fmt: skip
    return fig


def space_figures(result) -> dict[str, Callable]:
    """The figures of a run in space (module docstring), by file name; ``{}`` in the plane."""
    if not result.spatial:
        return {}
    return {
        "base_attitude.png": _base_attitude,
        "tip_paths_3d.png": _tip_paths,
        "tip_z.png": _tip_z,
    }
