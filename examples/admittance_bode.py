"""
The admittance of the one-DOF space robot against Eq 1
======================================================

The one-DOF model of the paper's Fig 1: a vehicle ``M_v`` carrying a link ``M_p`` on a
prismatic joint, the impedance controller ``C(s)`` and the virtual foundation ``F(s)`` in the
controller domain. The lines are the simulator's admittance from tip force to tip velocity,
the frequency response of its closed loop linearised about rest
(:func:`ffdock.impedance.admittance`); the circles are the paper's Eq 1 with the same
parameters, typed in below (``eq1``). gamma = 1 rejects the foundation (rigid
tracking), gamma < 1 lets it soften the tip; alpha = 1 is the full base-velocity feedback
of Eq 2. Run from the repository root::

    python examples/admittance_bode.py --out results/admittance_bode.png --csv results/bode.csv
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: the script only writes files
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ffdock import impedance as imp  # noqa: E402

GAMMAS, ALPHAS = (1.0, 0.5, 0.0), (1.0, 0.3)
OMEGA = np.logspace(-2, 2, 200)  # rad/s
HEADER = "omega,gamma,alpha,mag,phase"  # rad/s, -, -, (m/s)/N, rad


def eq1(s, ctrl, found, gamma, m_p, m_v):
    """Y_rob(s) of Eq 1, (m/s)/N, with R = 1/(M_p s) and F_v = 1/(M_v s)."""
    R, F_v = 1 / (m_p * s), 1 / (m_v * s)
    C = (ctrl.M_c * s**2 + ctrl.R_c * s + ctrl.K_c) / s
    F = s / (found.M_f * s**2 + found.R_f * s + found.K_f)
    extra = ctrl.beta * (1 - gamma) * F * C + ctrl.mu * (1 - ctrl.alpha) * C * F_v
    return R * (1 + extra) / (1 + ctrl.mu * C * R + extra)


def _atomic(path: Path, write) -> None:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")  # same directory: rename is atomic
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="The admittance against Eq 1.")
    parser.add_argument("--out", type=Path, default=Path("results/admittance_bode.png"))
    parser.add_argument("--csv", type=Path, help=f"also write {HEADER} (simulated)")
    args = parser.parse_args(argv)

    robot = imp.load_one_dof_robot()
    m_v, m_p = (robot.model.inertias[j].mass for j in (1, 2))  # vehicle, link (kg)
    found = imp.FoundationParams()
    fig, (ax_mag, ax_ph) = plt.subplots(2, 1, sharex=True, figsize=(8, 7))
    rows = []
    for alpha in ALPHAS:
        ctrl = imp.ControllerParams(alpha=alpha)
        loop = imp.ClosedLoop(robot, ctrl, found)
        for gamma in GAMMAS:
            y_sim = imp.admittance(loop, OMEGA, gamma=gamma)[:, 0, 0]
            y_ref = eq1(1j * OMEGA[::8], ctrl, found, gamma, m_p, m_v)  # markers only
            label = f"gamma={gamma:g}, alpha={alpha:g}"
            (line,) = ax_mag.loglog(OMEGA, abs(y_sim), "-", label=f"simulated, {label}")
            style = {"ls": "none", "marker": "o", "mfc": "none", "color": line.get_color()}
            ax_mag.loglog(OMEGA[::8], abs(y_ref), label=f"Eq 1, {label}", **style)
            ax_ph.semilogx(OMEGA, np.angle(y_sim), "-", color=line.get_color())
            ax_ph.semilogx(OMEGA[::8], np.angle(y_ref), **style)
            full = np.ones_like(OMEGA)
            rows.append(
                np.column_stack([OMEGA, gamma * full, alpha * full, abs(y_sim), np.angle(y_sim)])
            )
    ax_mag.set(title="Admittance of the one-DOF space robot (Eq 1)", ylabel="|Y| ((m/s)/N)")
    ax_mag.legend(fontsize=6, ncol=2)
    ax_ph.set(title="Phase (lines: simulated, circles: Eq 1)", ylabel="arg Y (rad)")
    ax_ph.set_xlabel("omega (rad/s)")
    for ax in (ax_mag, ax_ph):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    _atomic(args.out, lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    plt.close(fig)
    if args.csv is not None:
        table = np.vstack(rows)
        kw = {"delimiter": ",", "header": HEADER, "comments": "", "fmt": "%.12g"}
        _atomic(args.csv, lambda tmp: np.savetxt(tmp, table, **kw))
    print(f"wrote {args.out}" + (f" and {args.csv}" if args.csv else ""))
    return 0


# %%
# The Bode plot: the simulated admittance (lines) on Eq 1 (circles), for each gamma and alpha.
if __name__ == "__main__":
    main()
