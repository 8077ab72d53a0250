"""The paper's grasp and docking run through the Python API (what `ffdock dock` does).

python examples/docking.py [--out DIR] [--mass KG]
"""

import argparse

from ffdock.plots import plot_all
from ffdock.scenario import load_scenario
from ffdock.simulate import simulate


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/example", help="output directory")
    parser.add_argument(
        "--mass", type=float, default=None, help="object mass, kg (unknown to the controller)"
    )
    args = parser.parse_args(argv)
    overrides = {} if args.mass is None else {"object.mass": args.mass}
    scenario = load_scenario("paper", overrides)  # Tables I and II, A = 0.21 m/s, R = 0.10 m/s
    result = simulate(scenario)
    result.save(args.out)  # trajectory.csv, trajectory.npz, summary.json
    plot_all(result, args.out)  # Figs 8-15 and diagnostics
    band = result.summary()["docking_force"]
    for tip, f in band.items():
        print(f"{tip}: docking force {f['min']:.1f} .. {f['max']:.1f} N")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
