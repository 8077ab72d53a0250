"""
A force limit for stiff grippers: the paper's law against the force-tracking law
================================================================================

The paper's gripper is very soft (K_g = 100 N/m). With a real gripper of K_g = 1e4 N/m the
paper's adaptive gain (Eqs 14-15, ``scenarios/stiff_gripper.toml``) no longer holds the
force: it settles 30-50 % above F_lim and crosses the 60 N crush limit. The force-tracking
law (``force_limit.law = "force_tracking"``, ``scenarios/stiff_grasp.toml``) moves each
arm's reference along its grasp normal by the force error and holds 41 N whatever the
gripper. This example runs both at 1e4 N/m with a 10 kg object, prints their docking
forces and draws both arms' normal forces against the band. As a script::

    python examples/stiff_grippers.py [--out DIR] [--K-g N_PER_M]
"""

import argparse
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ffdock.scenario import load_scenario
from ffdock.simulate import simulate
from ffdock.sweep import BAND

LAWS = {"stiff_gripper": "the paper's law (Eqs 14-15)", "stiff_grasp": "force-tracking law"}


def main(argv=None):
    parser = argparse.ArgumentParser(description="The paper's law and the force-tracking law.")
    parser.add_argument("--out", default="results/stiff_grippers", help="output directory")
    parser.add_argument("--K-g", type=float, default=1e4, help="gripper stiffness, N/m")
    args = parser.parse_args(argv)
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True, sharey=True)
    for ax, (name, label) in zip(axes, LAWS.items(), strict=True):
        result = simulate(load_scenario(name, {"contact.K_g": args.K_g}))
        band = result.summary()["docking_force"]
        crushed = [e.t for e in result.events if e.kind == "crush"]
        print(f"{label}: docking force " + ", ".join(
            f"{tip} {b['min']:.1f} .. {b['max']:.1f} N" for tip, b in band.items()
        ) + (f"; crush at {crushed[0]:.2f} s" if crushed else "; no crush"))  # fmt: skip
        for k, tip in enumerate(result.tips):
            ax.plot(result.t, result.force[:, k], lw=1.6, label=f"gripper, {tip}")
        lo, hi = BAND
        ax.axhspan(lo, hi, color="tab:green", alpha=0.12, label=f"band [{lo:g}, {hi:g}] N")
        ax.axhline(result.F_lim, color="k", ls="--", lw=1, label=f"F_lim = {result.F_lim:g} N")
        crush = result.scenario.contact.crush_limit
        ax.axhline(crush, color="tab:purple", ls="-.", lw=1, label=f"crush limit = {crush:g} N")
        ax.axvline(result.scenario.trajectory.t0, color="0.6", ls=":", lw=1, label="t0")
        ax.set(ylabel="normal force (N)", title=f"{label}, K_g = {args.K_g:g} N/m, 10 kg")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small", loc="lower right")
    axes[-1].set_xlabel("time (s)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "stiff_grippers.png", dpi=120)
    return 0


# %%
# Both laws with a gripper of 1e4 N/m: the docking forces, then both arms' normal forces.
if __name__ == "__main__":
    main()
