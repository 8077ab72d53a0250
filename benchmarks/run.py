"""ffdock's speed, as ratios to the floor: one bare ``pinocchio.aba`` call on the same robot.

Usage::

    python benchmarks/run.py            # full: about a minute
    python benchmarks/run.py --quick    # a few seconds, for the test suite
    python benchmarks/run.py --profile benchmarks/profile.txt   # and where a run's time goes

It prints, and writes to ``benchmarks/results.json`` (``--out``), each figure as
the median of repeated measurements with their min and max, every time ratio
taken in this process against ``aba`` timed alongside it (blocks of one and of
the other interleaved, after a warm-up), so that the machine's speed and load
cancel out:

1. ``rhs``: one right-hand-side evaluation of the paper scenario
   (``DockingSystem.rhs`` on states near the start, each a new array, so no
   cache helps) against one ``aba`` call; ``rhs_space``, the same on the paper's robot
   on a free-flying root (``urdf/dual_arm_free_flyer_floating.urdf``) against ``aba`` on that
   robot; ``rhs_3d``, the same for ``dock_3d`` (arms of three joints on a free flyer, the
   object a rigid body in space) against ``aba`` on its robot;
2. ``run``: one full ``paper`` docking run (``simulate`` only) against one
   ``aba`` call, its real-time factor (simulated seconds per wall second) and
   its number of right-hand-side evaluations; and, as ``summary_only_ratio_to_aba``,
   the same run summary-only (``simulate(..., summary_only=True)``, a sweep's), the
   two interleaved;
3. ``scaling``: the right-hand side for planar arms of 2, 4, 8, 16 and 32 links
   each (generated URDFs, same length and mass per arm) against one ``aba`` call
   on that same robot (``ratio_to_aba``, by links per arm), and against the
   2-link right-hand side (``ratio_to_2_links``);
4. ``sweep``: 16 paper runs over the object's mass, each what a sweep's worker
   runs (:func:`ffdock.sweep.run_one`: a summary-only run and its figures), on one
   worker process against two;
5. ``end_to_end``: a fresh process running ``ffdock dock`` with every output (data,
   figures, replay; into a temporary ``--out``) against a fresh process that only
   imports pinocchio, scipy.integrate, matplotlib.pyplot and meshcat (the floor of any
   such job), the two interleaved, as ``ratio_to_import``;
6. with ``--profile FILE``: paper runs under pyinstrument, its call tree
   written to FILE and the shares of the right-hand side, the rest of the
   solver and the post-processing in ``profile`` (a sampling profiler slows
   Python more than C, so the shares are a guide, the ratios above the measure);
7. ``stiff``: one full ``stiff_grasp`` run (``simulate`` only, with the method
   its scenario file names) at K_g = 1e4 and 1e6 N/m against one ``aba`` call,
   keyed ``"1e4"`` and ``"1e6"``, with each run's evaluations;
8. ``montecarlo``: a 200-run study of the paper scenario (``ffdock.montecarlo.study``,
   the object's mass uniform in [5, 20] kg, no figures) on one local worker, its wall time
   against the sum of its runs' own ``simulate`` time (``overhead_ratio``: the pool's start,
   loading each run, its figures and persisting its row), and the same study on two workers
   against one (``two_jobs_speedup``). ``--montecarlo-only`` runs this entry alone.
9. ``first_run``: in fresh processes, the first paper ``simulate`` against the later
   ones in the same process (``first_extra_s``: what the first pays once, e.g. every
   ``ffdock dock``), and what it imports on first use.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

try:
    import ffdock
except ImportError:  # a checkout without ffdock installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import ffdock

import pinocchio as pin

from ffdock import dynamics as dy
from ffdock.scenario import RobotSpec, load_scenario
from ffdock.simulate import simulate
from ffdock.sweep import run_one
from ffdock.system import DockingSystem

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results.json"
LINKS = (2, 4, 8, 16, 32)
ARM_LENGTH, ARM_MASS = 0.7, 27.44  # m, kg: the paper's arm, l1 + l2 and m1 + m2 (Table II)


def summary(values) -> dict:
    """Median, min and max of a sequence of numbers."""
    values = [float(v) for v in values]
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def paired(block_a, block_b, *, n_a: int, n_b: int, repeats: int, warmup: int = 3):
    """Interleave ``block_a(n_a)`` and ``block_b(n_b)`` (seconds per call); both series and their ratios."""
    for _ in range(warmup):
        block_a(n_a)
        block_b(n_b)
    a, b = [], []
    for _ in range(repeats):
        a.append(block_a(n_a))
        b.append(block_b(n_b))
    return a, b, [x / y for x, y in zip(a, b, strict=True)]


class AbaFloor:
    """One bare ``pinocchio.aba`` call on a system's robot, at a state of that system."""

    def __init__(self, system: DockingSystem, x: np.ndarray, seed: int = 0):
        model = system.robot.model
        self.model, self.data = model, model.createData()
        robot = system.part("robot").states
        self.q = dy.configuration(system.robot, x[: system.robot.nv])
        self.v = np.array(x[robot.start + model.nv : robot.stop])
        self.tau = np.random.default_rng(seed).standard_normal(model.nv)

    def block(self, n: int) -> float:
        """Seconds per call over ``n`` back-to-back calls (nothing else in the loop)."""
        aba, model, data, q, v, tau = pin.aba, self.model, self.data, self.q, self.v, self.tau
        t0 = time.perf_counter()
        for _ in range(n):
            aba(model, data, q, v, tau)
        return (time.perf_counter() - t0) / n


def rhs_states(system: DockingSystem, count: int = 16, seed: int = 1):
    """A state near the start (at rest, slightly perturbed), its mode, and ``count`` distinct copies."""
    rng = np.random.default_rng(seed)
    x = system.initial_state()
    x = x + 1e-3 * rng.standard_normal(x.size)
    mode = system.initial_mode(x)
    return x, mode, [x + 1e-9 * k for k in range(count)]


def rhs_block(system: DockingSystem, t: float = 0.5):
    """``block(n)``: seconds per ``system.rhs`` call over ``n`` calls, each on a new state."""
    x, mode, states = rhs_states(system)
    count, rhs = len(states), system.rhs

    def block(n: int) -> float:
        t0 = time.perf_counter()
        for i in range(n):
            rhs(t, states[i % count], mode)
        return (time.perf_counter() - t0) / n

    return block, x


# --------------------------------------------------------------------------- 1. rhs


def bench_rhs(repeats: int, block: int, urdf: str = "", scenario: str = "paper") -> dict:
    system = DockingSystem(load_scenario(scenario, {"robot.urdf": urdf} if urdf else None))
    rhs, x = rhs_block(system)
    aba = AbaFloor(system, x)
    t_rhs, t_aba, ratio = paired(rhs, aba.block, n_a=block, n_b=10 * block, repeats=repeats)
    return {
        "ratio_to_aba": summary(ratio),
        "rhs_us": summary(1e6 * t for t in t_rhs),
        "aba_us": summary(1e6 * t for t in t_aba),
        "repeats": repeats,
        "calls_per_block": block,
    }


# --------------------------------------------------------------------------- 2. full run


def bench_run(repeats: int, aba_block: int) -> dict:
    scenario = load_scenario("paper")
    system = DockingSystem(scenario)
    aba = AbaFloor(system, system.initial_state())
    simulate(scenario)  # warm-up (imports, caches)
    simulate(scenario, summary_only=True)
    walls, abas, nfev, summary_walls = [], [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate(scenario)
        walls.append(time.perf_counter() - t0)
        nfev.append(result.nfev)
        abas.append(aba.block(aba_block))
        t0 = time.perf_counter()
        simulate(scenario, summary_only=True)
        summary_walls.append(time.perf_counter() - t0)
    t_sim = float(result.t[-1])
    return {
        "ratio_to_aba": summary(w / a for w, a in zip(walls, abas, strict=True)),
        "summary_only_ratio_to_aba": summary(
            w / a for w, a in zip(summary_walls, abas, strict=True)
        ),
        "wall_s": summary(walls),
        "aba_us": summary(1e6 * a for a in abas),
        "real_time_factor": summary(t_sim / w for w in walls),
        "simulated_s": t_sim,
        "nfev": nfev[-1],
        "solver": dataclasses.asdict(scenario.solver),
        "repeats": repeats,
    }


# --------------------------------------------------------------------------- 7. stiff grippers

#: The gripper stiffnesses of ``stiff``, N/m, by their keys in the JSON.
STIFF_K_G = {"1e4": 1e4, "1e6": 1e6}


def stiff(repeats: int, aba_block: int) -> dict:
    """``stiff_grasp`` runs (``simulate`` only) at each of :data:`STIFF_K_G` against one ``aba``."""
    out = {"ratio_to_aba": {}, "wall_s": {}, "nfev": {}, "aba_us": {}, "repeats": repeats}
    for key, k_g in STIFF_K_G.items():
        scenario = load_scenario("stiff_grasp", {"contact.K_g": k_g})
        system = DockingSystem(scenario)
        aba = AbaFloor(system, system.initial_state())
        result = simulate(scenario)  # warm-up
        walls, abas = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = simulate(scenario)
            walls.append(time.perf_counter() - t0)
            abas.append(aba.block(aba_block))
        out["ratio_to_aba"][key] = summary(w / a for w, a in zip(walls, abas, strict=True))
        out["wall_s"][key] = summary(walls)
        out["aba_us"][key] = summary(1e6 * a for a in abas)
        out["nfev"][key] = result.nfev
    out["solver"] = dataclasses.asdict(scenario.solver)
    return out


# --------------------------------------------------------------------------- 3. scaling


def arm_urdf(n_links: int) -> str:
    """A URDF of the paper's base with two planar arms of ``n_links`` equal links each.

    Same total length (0.7 m) and mass (27.44 kg) per arm as the paper's robot;
    each link a uniform rod (centre of mass at its middle, I = m l^2 / 12; about its axis
    1/100 of that, a thin rod's, so that ``load_robot`` takes it for a rigid body);
    revolute joints with limits; the left arm the mirror image of the right one,
    as in ``urdf/dual_arm_free_flyer.urdf``; tips ``right_tip`` and ``left_tip``.
    """
    length, mass = ARM_LENGTH / n_links, ARM_MASS / n_links
    izz = mass * length**2 / 12.0
    parts = [
        '<?xml version="1.0"?>',
        f'<robot name="dual_arm_{n_links}_links">',
        '  <link name="world"/>',
        '  <link name="base"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="200"/>'
        '<inertia ixx="20" ixy="0" ixz="0" iyy="20" iyz="0" izz="40"/></inertial></link>',
        '  <joint name="base_joint" type="planar"><parent link="world"/><child link="base"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>',
    ]
    for side, x0, yaw, axis in (("right", 0.12, 0.0, 1), ("left", -0.12, math.pi, -1)):
        parent = "base"
        for k in range(1, n_links + 1):
            link = f"{side}_link{k}"
            origin = f'xyz="{x0} 0 0" rpy="0 0 {yaw!r}"' if k == 1 else f'xyz="{length!r} 0 0"'
            parts += [
                f'  <link name="{link}"><inertial><origin xyz="{length / 2!r} 0 0" rpy="0 0 0"/>'
                f'<mass value="{mass!r}"/><inertia ixx="{izz / 100!r}" ixy="0" ixz="0" iyy="{izz!r}" '
                f'iyz="0" izz="{izz!r}"/></inertial></link>',
                f'  <joint name="{side}_j{k}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{link}"/><origin {origin}/><axis xyz="0 0 {axis}"/>'
                '<limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/></joint>',
            ]
            parent = link
        parts += [
            f'  <link name="{side}_tip"/>',
            f'  <joint name="{side}_tip_joint" type="fixed"><parent link="{parent}"/>'
            f'<child link="{side}_tip"/><origin xyz="{length!r} 0 0" rpy="0 0 0"/></joint>',
        ]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def arm_scenario(n_links: int, directory: Path):
    """The paper scenario on the ``n_links`` robot: first joints 30 deg, second 35 deg, rest 0."""
    path = directory / f"dual_arm_{n_links}.urdf"
    path.write_text(arm_urdf(n_links))
    angles = {1: 30.0, 2: 35.0}
    joints = {
        f"{side}_j{k}": angles.get(k, 0.0)
        for side in ("right", "left")
        for k in range(1, n_links + 1)
    }
    paper = load_scenario("paper")
    return dataclasses.replace(
        paper,
        name=f"paper_{n_links}_links",
        robot=RobotSpec(urdf=str(path), tips=paper.robot.tips, labels=paper.robot.labels),
        initial=dataclasses.replace(paper.initial, joints_deg=joints),
    )


def bench_scaling(repeats: int, block: int) -> dict:
    out = {
        "links": list(LINKS),
        "ratio_to_aba": {},
        "ratio_to_2_links": {},
        "rhs_us": {},
        "aba_us": {},
        "nv": {},
        "tip_width_m": {},
    }
    with tempfile.TemporaryDirectory(prefix="ffdock-bench-") as tmp:
        systems = {n: DockingSystem(arm_scenario(n, Path(tmp))) for n in LINKS}
        base, _ = rhs_block(systems[LINKS[0]])
        for n, system in systems.items():
            rhs, x = rhs_block(system)
            aba = AbaFloor(system, x)
            t_n, t_aba, to_aba = paired(rhs, aba.block, n_a=block, n_b=10 * block, repeats=repeats)
            _, _, to_2 = paired(rhs, base, n_a=block, n_b=block, repeats=repeats)
            key = str(n)
            out["ratio_to_aba"][key] = summary(to_aba)
            out["ratio_to_2_links"][key] = summary(to_2)
            out["rhs_us"][key] = summary(1e6 * t for t in t_n)
            out["aba_us"][key] = summary(1e6 * t for t in t_aba)
            out["nv"][key] = system.robot.nv
            out["tip_width_m"][key] = float(np.linalg.norm(system.tip0[0] - system.tip0[1]))
    return out


# --------------------------------------------------------------------------- 4. sweep


def _sweep_run(mass: float) -> tuple[float, int]:
    """One paper run with the object's mass as a sweep's worker runs it, in a worker process."""
    figures = run_one("paper", {"object.mass": mass})
    return figures["dock_F_max_R"], figures["nfev"]


def _sweep(masses, workers: int) -> float:
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(_sweep_run, masses))
    return time.perf_counter() - t0


def bench_sweep(n_runs: int, repeats: int) -> dict:
    masses = [float(m) for m in np.linspace(5.0, 20.0, n_runs)]
    one, two = [], []
    for _ in range(repeats):
        one.append(_sweep(masses, 1))
        two.append(_sweep(masses, 2))
    return {
        "runs": n_runs,
        "masses": masses,
        "speedup_2_vs_1": summary(a / b for a, b in zip(one, two, strict=True)),
        "wall_1_process_s": summary(one),
        "wall_2_processes_s": summary(two),
        "cpu_count": os.cpu_count(),
        "repeats": repeats,
    }


# --------------------------------------------------------------------------- 8. montecarlo


def _study(n_runs: int, jobs: int) -> tuple[float, float]:
    """A study's wall time and the sum of its runs' ``simulate`` times, s."""
    from ffdock.montecarlo import parse_disperse, study

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = study(
            "paper", [parse_disperse("object.mass=uniform(5,20)")], runs=n_runs, seed=1,
            out=Path(tmp) / "study", jobs=jobs, progress=False, plots=False,
        )  # fmt: skip
        wall = time.perf_counter() - t0
    return wall, sum(r["simulate_time_s"] for r in result.rows)


def bench_montecarlo(n_runs: int, repeats: int) -> dict:
    overhead, speedup, one, two = [], [], [], []
    for _ in range(repeats):
        wall_1, simulated = _study(n_runs, 1)
        wall_2, _ = _study(n_runs, 2)
        overhead.append(wall_1 / simulated)
        speedup.append(wall_1 / wall_2)
        one.append(wall_1)
        two.append(wall_2)
    return {
        "runs": n_runs,
        "overhead_ratio": summary(overhead),
        "two_jobs_speedup": summary(speedup),
        "wall_1_job_s": summary(one),
        "wall_2_jobs_s": summary(two),
        "cpu_count": os.cpu_count(),
        "repeats": repeats,
    }


def _print_montecarlo(r: dict) -> None:
    print(
        f"8. montecarlo study of {r['runs']} runs: overhead {_fmt(r['overhead_ratio'], ' x', 3)}"
        f" its runs' simulate time; 2 jobs {_fmt(r['two_jobs_speedup'], ' x', 2)} as fast as 1"
        f"   [1: {r['wall_1_job_s']['median']:.2f} s, 2: {r['wall_2_jobs_s']['median']:.2f} s]",
        flush=True,
    )


# --------------------------------------------------------------------------- 5. end to end

#: What a fresh process imports before it can run, draw and replay a docking run.
FLOOR_IMPORTS = "import pinocchio, scipy.integrate, matplotlib.pyplot, meshcat"


def _wall(argv: list[str], env: dict) -> float:
    """Wall time of a fresh process running ``argv``, s (it must succeed)."""
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{argv[1:4]} exited {proc.returncode}: {proc.stderr.strip()[-500:]}")
    return wall


def bench_end_to_end(repeats: int) -> dict:
    """``ffdock dock`` with every output in a fresh process, against the imports' floor."""
    src = str(Path(ffdock.__file__).resolve().parents[1])
    env = {**os.environ, "MPLBACKEND": "Agg"}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH")) if p)
    floor = [sys.executable, "-c", FLOOR_IMPORTS]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "paper"
        dock = [sys.executable, "-m", "ffdock", "dock", "--quiet", "--out", str(out)]
        _wall(floor, env)  # warm-up: the files in the page cache
        _wall(dock, env)
        outputs = sorted(p.name for p in out.iterdir())
        imports, docks = [], []
        for _ in range(repeats):
            imports.append(_wall(floor, env))
            docks.append(_wall(dock, env))
    return {
        "ratio_to_import": summary(d / i for d, i in zip(docks, imports, strict=True)),
        "dock_s": summary(docks),
        "import_s": summary(imports),
        "outputs": outputs,
        "repeats": repeats,
    }


# --------------------------------------------------------------------------- 9. first run

#: What a fresh process times: its imports, then ``simulate`` of the paper scenario
#: ``runs`` times, and the modules the first run imports on first use (SciPy's optimize and
#: integrate cost a first run about 0.5 s when they were imported there), as JSON on stdout.
FIRST_RUN = """
import json, sys, time
t0 = time.perf_counter()
from ffdock.scenario import load_scenario
from ffdock.simulate import simulate
t1 = time.perf_counter()
scenario = load_scenario("paper")
before = set(sys.modules)
walls = []
for _ in range({runs}):
    t = time.perf_counter()
    simulate(scenario)
    walls.append(time.perf_counter() - t)
    if len(walls) == 1:
        first = sorted(set(sys.modules) - before)
print(json.dumps({{"import_s": t1 - t0, "walls": walls, "imported": first}}))
"""


def bench_first_run(repeats: int, runs: int = 4) -> dict:
    """The first ``simulate`` in a fresh process against the later ones (each process's
    best later run): what a first run pays once, e.g. every ``ffdock dock``."""
    src = str(Path(ffdock.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": src}
    firsts, laters, extra, imports = [], [], [], []
    for _ in range(repeats):
        proc = subprocess.run([sys.executable, "-c", FIRST_RUN.format(runs=runs)], env=env,
                              capture_output=True, text=True, check=True)  # fmt: skip
        out = json.loads(proc.stdout.strip().splitlines()[-1])
        first, later = out["walls"][0], min(out["walls"][1:])
        firsts.append(first)
        laters.append(later)
        extra.append(first - later)
        imports.append(out["import_s"])
    return {
        "first_s": summary(firsts),
        "later_s": summary(laters),
        "first_extra_s": summary(extra),
        "ratio_first_to_later": summary(f / g for f, g in zip(firsts, laters, strict=True)),
        "import_s": summary(imports),
        "modules_first_imported": len(out["imported"]),
        "scipy_modules_first_imported": sorted(
            {m.split(".")[1] for m in out["imported"] if m.startswith("scipy.")}
        ),
        "repeats": repeats,
    }


# --------------------------------------------------------------------------- 6. profile


#: pyinstrument's sampling interval, s: about 300 samples per profiled paper run.
PROFILE_INTERVAL_S = 1e-3


def _time_in(frame, function: str) -> float:
    """Seconds pyinstrument spent in the outermost calls of ``function`` under ``frame``."""
    if frame.function == function:
        return frame.time
    return sum(_time_in(child, function) for child in frame.children)


def profile_run(path: Path, runs: int) -> dict:
    """``runs`` paper runs under pyinstrument; the call tree (text) to ``path``, the shares returned."""
    from pyinstrument import Profiler

    scenario = load_scenario("paper")
    simulate(scenario)  # warm-up
    profiler = Profiler(interval=PROFILE_INTERVAL_S)
    # The solver calls the right-hand side compiled (DockingSystem.rhs_in), where a sampling
    # profiler sees no frame; here it calls it through DockingSystem.rhs, a Python frame
    # (about 0.2 us a call more), so that the rhs's share can be told from the solver's.
    compiled = DockingSystem.rhs_in
    DockingSystem.rhs_in = lambda system, mode: lambda t, x: system.rhs(t, x, mode)
    try:
        profiler.start()
        for _ in range(runs):
            simulate(scenario)
        profiler.stop()
    finally:
        DockingSystem.rhs_in = compiled
    path.parent.mkdir(parents=True, exist_ok=True)
    # ffdock's frames stay in view when it is installed in site-packages, where
    # pyinstrument would fold them away with the libraries.
    show = {"show_regex": r".*[/\\]ffdock[/\\]"}
    path.write_text(profiler.output_text(unicode=False, color=False, processor_options=show))
    root = profiler.last_session.root_frame()
    total = _time_in(root, "simulate")
    solver = _time_in(root, "_scipy_piece") + _time_in(root, "_cvode_piece")
    rhs, post = _time_in(root, "rhs"), _time_in(root, "collect")
    share = {
        "rhs": rhs / total,
        "solver_without_rhs": (solver - rhs) / total,
        "post_processing": post / total,
        "other": (total - solver - post) / total,
    }
    return {"file": str(path), "runs": runs, "interval_s": PROFILE_INTERVAL_S, "share": share}


def _fmt(s: dict, unit: str = "", digits: int = 1) -> str:
    return f"{s['median']:.{digits}f}{unit} (min {s['min']:.{digits}f}, max {s['max']:.{digits}f})"


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repeats and a small sweep")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON file to write")
    parser.add_argument(
        "--profile", type=Path, metavar="FILE", help="also profile paper runs, call tree to FILE"
    )
    parser.add_argument(
        "--montecarlo-only", action="store_true", help="run only entry 8, montecarlo"
    )
    args = parser.parse_args(argv)
    q = args.quick
    results = {
        "meta": {
            "quick": q,
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "pinocchio": pin.__version__,
            "ffdock": ffdock.__version__ if hasattr(ffdock, "__version__") else "",
            "machine": platform.machine(),
            "cpu_count": os.cpu_count(),
        }
    }
    print("ffdock benchmarks" + (" (quick)" if q else ""), flush=True)
    montecarlo = {"n_runs": 4 if q else 200, "repeats": 1}
    if args.montecarlo_only:
        _print_montecarlo(results.setdefault("montecarlo", bench_montecarlo(**montecarlo)))
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=2) + "\n")
        return results
    r = results["rhs"] = bench_rhs(repeats=5 if q else 101, block=100 if q else 300)
    print(
        f"1. rhs: {_fmt(r['ratio_to_aba'])} x aba   [rhs {r['rhs_us']['median']:.1f} us,"
        f" aba {r['aba_us']['median']:.2f} us]",
        flush=True,
    )
    r = results["rhs_space"] = bench_rhs(
        repeats=5 if q else 101, block=100 if q else 300,
        urdf=str(dy.data_path("urdf", "dual_arm_free_flyer_floating.urdf")),
    )  # fmt: skip
    print(
        f"1b. rhs on a free-flying root: {_fmt(r['ratio_to_aba'])} x aba on that robot   [rhs "
        f"{r['rhs_us']['median']:.1f} us, aba {r['aba_us']['median']:.2f} us]",
        flush=True,
    )
    r = results["rhs_3d"] = bench_rhs(
        repeats=5 if q else 101, block=100 if q else 300, scenario="dock_3d"
    )
    print(
        f"1c. rhs of dock_3d (arms in space): {_fmt(r['ratio_to_aba'])} x aba on its robot   "
        f"[rhs {r['rhs_us']['median']:.1f} us, aba {r['aba_us']['median']:.2f} us]",
        flush=True,
    )
    r = results["run"] = bench_run(repeats=2 if q else 9, aba_block=2000 if q else 20000)
    print(
        f"2. paper run: {_fmt(r['ratio_to_aba'], digits=0)} x aba   [wall "
        f"{_fmt(r['wall_s'], ' s', 3)}; real-time factor {_fmt(r['real_time_factor'], '', 1)};"
        f" {r['nfev']} rhs evaluations]; summary-only"
        f" {_fmt(r['summary_only_ratio_to_aba'], digits=0)} x aba",
        flush=True,
    )
    r = results["scaling"] = bench_scaling(repeats=3 if q else 31, block=20 if q else 100)
    print("3. rhs for n links per arm, against aba on that robot and against 2 links:", flush=True)
    for n in LINKS:
        a, b = r["ratio_to_aba"][str(n)], r["ratio_to_2_links"][str(n)]
        print(
            f"     {n:2d} links (nv {r['nv'][str(n)]:2d}): {_fmt(a, ' x aba', 2)};"
            f" {_fmt(b, ' x 2 links', 2)}",
            flush=True,
        )
    r = results["sweep"] = bench_sweep(n_runs=4 if q else 16, repeats=1 if q else 3)
    print(
        f"4. sweep of {r['runs']} runs: 2 processes {_fmt(r['speedup_2_vs_1'], ' x', 2)} as fast"
        f" as 1   [1: {r['wall_1_process_s']['median']:.2f} s,"
        f" 2: {r['wall_2_processes_s']['median']:.2f} s]",
        flush=True,
    )
    r = results["end_to_end"] = bench_end_to_end(repeats=1 if q else 5)
    print(
        f"5. ffdock dock, every output ({len(r['outputs'])} files), in a fresh process: "
        f"{_fmt(r['ratio_to_import'], ' x', 2)} the imports alone   [dock "
        f"{r['dock_s']['median']:.2f} s, imports {r['import_s']['median']:.2f} s]",
        flush=True,
    )
    if args.profile is not None:
        r = results["profile"] = profile_run(args.profile, runs=2 if q else 10)
        shares = ", ".join(f"{k} {100 * v:.0f}%" for k, v in r["share"].items())
        print(f"6. profile of {r['runs']} paper runs: {shares}   [{args.profile}]", flush=True)
    r = results["stiff"] = stiff(repeats=1 if q else 5, aba_block=2000 if q else 20000)
    print(f"7. stiff_grasp runs ({r['solver']['method']}) against aba:", flush=True)
    for key in STIFF_K_G:
        print(
            f"     K_g = {key} N/m: {_fmt(r['ratio_to_aba'][key], ' x aba', 0)}   [wall "
            f"{_fmt(r['wall_s'][key], ' s', 3)}; {r['nfev'][key]} rhs evaluations]",
            flush=True,
        )
    _print_montecarlo(results.setdefault("montecarlo", bench_montecarlo(**montecarlo)))
    r = results["first_run"] = bench_first_run(repeats=1 if q else 5)
    print(
        f"9. first simulate in a fresh process: {_fmt(r['first_s'], ' s', 3)} against"
        f" {_fmt(r['later_s'], ' s', 3)} for the later ones: {_fmt(r['first_extra_s'], ' s', 3)}"
        f" once ({r['modules_first_imported']} modules imported on first use, of SciPy's:"
        f" {', '.join(r['scipy_modules_first_imported']) or 'none'})",
        flush=True,
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.out}")
    return results


if __name__ == "__main__":
    main()
