"""
The paper's grasp and docking run
=================================

What ``ffdock dock`` does, through the Python API: the ``paper`` scenario simulated, its data
written, Figs 8-15 and the diagnostics drawn, and the 3-D replay (with the ``viz`` extra).
As a script: ``python examples/docking.py [--out DIR] [--mass KG]``.
"""

import argparse
import importlib.util

from ffdock.plots import plot_all
from ffdock.scenario import load_scenario
from ffdock.simulate import simulate


def main(argv=None):
    parser = argparse.ArgumentParser(description="The paper's grasp and docking run.")
    parser.add_argument("--out", default="results/example", help="output directory")
    parser.add_argument("--mass", type=float, help="object mass, kg (unknown to the controller)")
    args = parser.parse_args(argv)
    overrides = {} if args.mass is None else {"object.mass": args.mass}
    result = simulate(load_scenario("paper", overrides))
    result.save(args.out)  # trajectory.csv, trajectory.npz, summary.json
    plot_all(result, args.out)  # Figs 8-15 and diagnostics
    if importlib.util.find_spec("meshcat"):  # the viz extra: the replay, one HTML file
        from ffdock.viz import write_html

        write_html(result, f"{args.out}/replay.html")
    for tip, f in result.summary()["docking_force"].items():
        print(f"{tip}: docking force {f['min']:.1f} .. {f['max']:.1f} N")
    return 0


# %%
# The run: what it prints, its figures (Figs 8-15, the diagnostics) and its 3-D replay.
if __name__ == "__main__":
    main()
