"""
Where the energy goes: the books of the paper's run
===================================================

Every part of the docking system keeps its energy books (:mod:`ffdock.result`): what it
stores, what it dissipates and what passes through its ports, the works and dissipations
integrated by the solver with the state. This example runs the ``paper`` scenario, prints
each domain's books at the end of the run (stored energy gained, work in, dissipated, and
the residual that closes them) and what the foundation's coupling and the force-limit law
inject into the controller domain, and draws the books (``energy.png``) and the power
through the main ports (``power.png``). As a script::

    python examples/energy_audit.py [--out DIR]
"""

import argparse
from pathlib import Path

from ffdock.plots import FIGURES
from ffdock.scenario import load_scenario
from ffdock.simulate import simulate


def main(argv=None):
    parser = argparse.ArgumentParser(description="The paper's run and its energy books.")
    parser.add_argument("--out", default="results/energy_audit", help="output directory")
    args = parser.parse_args(argv)
    result = simulate(load_scenario("paper"))
    e, residual = result.energy, result.energy_residual()
    print("domain      stored gained (J)  work in (J)  dissipated (J)  residual (rel.)")
    for domain in ("physical", "controller"):
        gained = e[f"{domain}_stored"][-1] - e[f"{domain}_stored"][0]
        work, lost = e[f"{domain}_work"][-1], e[f"{domain}_dissipated"][-1]
        print(f"{domain:10}  {gained:17.4f}  {work:11.4f}  {lost:14.4f}  {residual[domain]:.1e}")
    for tip in result.tips:  # what is not one power bond: the coupling and the law's modulation
        coupling = e[f"W_drive_{tip}"][-1] - e[f"W_feedback_{tip}"][-1]
        print(f"{tip}: the foundation's coupling injects {coupling:.4f} J, the law "
              f"{e[f'W_law_{tip}'][-1]:.2e} J")  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in ("energy.png", "power.png"):
        FIGURES[name](result).savefig(out / name, dpi=120)
    return 0


# %%
# The books of both domains, then the figures: stored energy per element (stacked),
# dissipated energy per element and the residual; the power through the ports.
if __name__ == "__main__":
    main()
