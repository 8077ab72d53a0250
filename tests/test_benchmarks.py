"""The benchmark entry point runs and writes what it promises (no timing is asserted here)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

from expected import PAPER_FIGURES

from ffdock.io import MARKER

RUN = Path(__file__).resolve().parents[1] / "benchmarks" / "run.py"


def _is_summary(s) -> bool:
    return (
        isinstance(s, dict)
        and set(s) == {"median", "min", "max"}
        and all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in s.values())
        and s["min"] <= s["median"] <= s["max"]
    )


def test_quick_benchmark_runs_and_writes_every_figure(tmp_path):
    out, profile = tmp_path / "results.json", tmp_path / "profile.txt"
    proc = subprocess.run(
        [sys.executable, str(RUN), "--quick", "--out", str(out), "--profile", str(profile)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    lines = (
        "1. rhs:",
        "1b. rhs on a free-flying root:",
        "1c. rhs of dock_3d",
        "2. paper run:",
        "3. rhs for n links",
        "4. sweep of",
        "5. ffdock dock",
        "6. profile",
        "7. stiff",
        "8. montecarlo",
        "9. first simulate",
    )
    for line in lines:
        assert line in proc.stdout, proc.stdout
    results = json.loads(out.read_text())
    assert set(results) == {
        "meta", "rhs", "rhs_space", "rhs_3d", "run", "scaling", "sweep", "end_to_end",
        "profile", "stiff", "montecarlo", "first_run",
    }  # fmt: skip
    first = results["first_run"]
    for key in ("first_s", "later_s", "first_extra_s", "ratio_first_to_later", "import_s"):
        assert _is_summary(first[key]), (key, first[key])
    # ffdock.simulate imports SciPy's integrators and root finder with itself: the first
    # run imports none of SciPy's modules on first use.
    assert first["scipy_modules_first_imported"] == []
    assert results["meta"]["quick"] is True

    for entry in ("rhs", "rhs_space", "rhs_3d"):
        rhs = results[entry]
        for key in ("ratio_to_aba", "rhs_us", "aba_us"):
            assert _is_summary(rhs[key]), (entry, key, rhs[key])

    run = results["run"]
    for key in (
        "ratio_to_aba",
        "summary_only_ratio_to_aba",
        "wall_s",
        "aba_us",
        "real_time_factor",
    ):
        assert _is_summary(run[key]), (key, run[key])
    assert isinstance(run["nfev"], int) and run["nfev"] > 0
    assert run["simulated_s"] == 2.75
    assert run["solver"]["method"] in ("DOP853", "RK45")

    scaling = results["scaling"]
    assert scaling["links"] == [2, 4, 8, 16, 32]
    for n in scaling["links"]:
        assert _is_summary(scaling["ratio_to_aba"][str(n)]), n
        assert _is_summary(scaling["aba_us"][str(n)]), n
        assert _is_summary(scaling["ratio_to_2_links"][str(n)]), n
        assert _is_summary(scaling["rhs_us"][str(n)]), n
        assert scaling["nv"][str(n)] == 3 + 2 * n  # planar base + two arms of n joints
        assert scaling["tip_width_m"][str(n)] > 0.1  # the generated arms start apart

    stiff = results["stiff"]
    for key in ("1e4", "1e6"):
        assert _is_summary(stiff["ratio_to_aba"][key]), key
        assert _is_summary(stiff["wall_s"][key]), key
        assert isinstance(stiff["nfev"][key], int) and stiff["nfev"][key] > 0
    assert stiff["solver"]["method"] == "DOP853"  # what scenarios/stiff_grasp.toml names

    sweep = results["sweep"]
    assert sweep["runs"] == len(sweep["masses"]) >= 2
    for key in ("speedup_2_vs_1", "wall_1_process_s", "wall_2_processes_s"):
        assert _is_summary(sweep[key]), (key, sweep[key])

    montecarlo = results["montecarlo"]
    assert montecarlo["runs"] == 4
    for key in ("overhead_ratio", "two_jobs_speedup", "wall_1_job_s", "wall_2_jobs_s"):
        assert _is_summary(montecarlo[key]), (key, montecarlo[key])

    # The end-to-end job wrote every output: data, each figure ffdock draws, the replay, and
    # the mark of a directory ffdock owns.
    e2e = results["end_to_end"]
    for key in ("ratio_to_import", "dock_s", "import_s"):
        assert _is_summary(e2e[key]), (key, e2e[key])
    assert set(e2e["outputs"]) == {"trajectory.csv", "energy.csv", "trajectory.npz",
                                   "summary.json", "replay.html", MARKER, *PAPER_FIGURES}  # fmt: skip

    # The profile found the frames it sums: the shares are named and the call tree holds
    # the functions they are taken from (their sizes are timings, for benchmarks/ only).
    prof = results["profile"]
    assert prof["file"] == str(profile) and prof["runs"] >= 1
    assert set(prof["share"]) == {"rhs", "solver_without_rhs", "post_processing", "other"}
    # The frames were found: each large share is positive (the solver's is its pieces').
    for key in ("rhs", "solver_without_rhs", "post_processing"):
        assert prof["share"][key] > 0.0, prof["share"]
    assert math.isclose(sum(prof["share"].values()), 1.0, rel_tol=1e-12)  # they partition the run
    text = profile.read_text()
    assert "DockingSystem.rhs" in text and "collect" in text
