"""
Two controllers on the paper's manoeuvre: the impedance controller and the transposed Jacobian
==============================================================================================

The paper's controller (``[controller] law = "paper"``) is an impedance controller with a
virtual foundation that yields along the grasp normal while the adaptive gain of Eqs 14-15
holds the gripping force. The transposed-Jacobian law it cites (``law =
"jacobian_transpose"``) is a task-space spring and damper, ``tau = J*^T (K_p (x_ref - x) +
K_d (v_ref - v))`` through the free-floating robot's Generalized Jacobian ``J*``; it has no
foundation, so its gripping force is held by the force-tracking law, which moves each arm's
reference along its grasp normal (``force_limit.law = "force_tracking"``). This example docks
the ``paper`` scenario with both and draws, side by side, the gripping forces against the
docking band, the tips' distance from the manoeuvre's path (Eqs 16-19; under the
force-tracking law the reference is moved off that path on purpose while the grasp closes),
the base's rotation and the power of each arm's actuators. As a script::

    python examples/controllers.py [--out DIR]
"""

import argparse
import math
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ffdock.scenario import load_scenario
from ffdock.simulate import simulate
from ffdock.sweep import BAND

#: The two runs: the paper's controller and law, the transposed Jacobian with force tracking.
RUNS = {
    "impedance + virtual foundation (paper)": {},
    "transposed Jacobian + force tracking": {
        "controller.law": "jacobian_transpose",
        "force_limit.law": "force_tracking",
    },
}
STYLES = ("-", "--")  # one per arm, so that arms that coincide stay visible


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="The paper's controller and the transposed Jacobian."
    )
    parser.add_argument("--out", default="results/controllers", help="output directory")
    args = parser.parse_args(argv)
    fig = Figure(figsize=(11.0, 10.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 2, sharex=True, sharey="row")
    fig.suptitle("The paper's manoeuvre (Eqs 16-19) under two controllers")
    for column, (title, overrides) in enumerate(RUNS.items()):
        result = simulate(load_scenario("paper", overrides))
        s = result.summary()
        print(f"{title}:")
        for tip, band in s["docking_force"].items():
            err = max(s["max_tracking_error"]["dock"][tip], 0.0)
            print(f"  {tip}: docking force {band['min']:.1f} .. {band['max']:.1f} N, "
                  f"largest distance from the path while docking {1e3 * err:.1f} mm")  # fmt: skip
        print(f"  base rotation at the end {s['base_rotation_end_deg']:.3f} deg; "
              f"energy residuals {s['energy_residual']}")  # fmt: skip
        force, track, base, power = axes[:, column]
        t0 = result.scenario.trajectory.t0
        for k, tip in enumerate(result.tips):
            ls = STYLES[k % len(STYLES)]
            force.plot(result.t, result.force[:, k], ls=ls, lw=1.5, label=tip)
            track.plot(result.t, 1e3 * result.tracking_error()[:, k], ls=ls, lw=1.5, label=tip)
            power.plot(result.t, result.power[f"P_actuator_{tip}"], ls=ls, lw=1.3, label=tip)
        base.plot(result.t, [math.degrees(p) for p in result.base[:, 2]], color="k", lw=1.5,
                  label="base angle")  # fmt: skip
        lo, hi = BAND
        force.axhspan(lo, hi, color="tab:green", alpha=0.12, label=f"band [{lo:g}, {hi:g}] N")
        force.axhline(result.F_lim, color="k", ls=":", lw=1, label=f"F_lim = {result.F_lim:g} N")
        force.set(title=title, ylabel="gripping force (N)")
        track.set(ylabel="distance from the path (mm)", yscale="log")
        base.set(ylabel="base rotation (deg)")
        power.set(ylabel="actuator power (W)", xlabel="time (s)")
        for ax in axes[:, column]:
            ax.axvline(t0, color="0.6", lw=1, ls="-.", label="t0 (docking starts)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize="small", loc="best")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "controllers.png", dpi=100)
    return 0


# %%
# The paper's scenario docked with each controller: the figures of each run, then both drawn
# side by side.
if __name__ == "__main__":
    main()
