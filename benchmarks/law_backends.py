"""Cython or numba for ffdock's physics laws: both measured on one small piece, the contact law.

Usage::

    python benchmarks/law_backends.py            # full: a few minutes, the figures for the README
    python benchmarks/law_backends.py --quick    # fewer, shorter repeats: a smoke test only
    python benchmarks/law_backends.py --out benchmarks/law_backends.json

Needs numpy, numba, scipy (numba's ``np.linalg`` calls SciPy's LAPACK), Cython,
setuptools and a C compiler; a missing one is a one-line error, never a skip.

The piece is the paper's contact law, one tip against one face of the floating
object (:func:`contact_law`), written three times with the same arithmetic in
the same order: plain Python (the reference), numba (``@njit(cache=True)`` on
that very function, so ``NUMBA_DISABLE_JIT=1`` gives the Python one back) and
Cython (:data:`CYTHON_SOURCE`: a ``cdef ... noexcept nogil`` function returning
a C struct, behind a thin ``def`` returning a tuple), built by this script into
a temporary directory as ``hatch_build.py`` builds ffdock's extensions
(``cythonize`` then setuptools' ``build_ext``, default compiler flags). A self
check first asserts that the three give bit-identical outputs.

Measured, each figure the median, min and max over repeats, every ratio taken
per repeat in this process between blocks run one after the other (their order
rotated), so that the machine's load cancels out:

1. ``python_path``: microseconds per call from Python, ``f(*row)`` over a list
   of varied argument tuples (GC off during a block, as ``timeit`` does), for
   Python, Cython, numba and, as the call floor, a no-op Python function of the
   same 19 arguments;
2. ``compiled_loop``: nanoseconds per call from a compiled loop of 1e6 calls
   over varied inputs (a ``cdef`` loop calling the ``cdef`` function; an
   ``njit`` loop calling the ``njit`` function), the loop's own indexing and
   summing included;
3. ``first_run`` (fresh ``python -c`` processes): ``import numpy``,
   ``import numba``, numba's first call with an empty ``NUMBA_CACHE_DIR``
   (compile) and with the cache it left (load), for the law, for its compiled
   loop and for a bigger piece (two contacts and a 4x4 ``np.linalg.solve``),
   each alone in its process and all three in turn in one (what a later one
   costs once numba's compiler is set up);
   the Cython extension's build (the import of Cython and setuptools,
   ``cythonize``, the C compile and link) and the built module's import;
4. ``jit_disabled``: the numba functions in a process with
   ``NUMBA_DISABLE_JIT=1``, whose outputs must equal the compiled ones.

Results are printed and written as JSON (default ``benchmarks/law_backends.json``).
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from math import cos, sin
from pathlib import Path

# Run as a script, this process keeps numba's cache out of the source tree (numba reads the
# variable when it decorates, so before the definitions below); child processes get their own.
_OWN_NUMBA_CACHE = None
if __name__ == "__main__" and "NUMBA_CACHE_DIR" not in os.environ:
    _OWN_NUMBA_CACHE = os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="law-numba-")

try:
    import numpy as np
except ImportError:
    np = None
try:
    import numba
except ImportError:
    numba = None

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "law_backends.json"
MODULE = "law_cy"  # the Cython extension's name
N_ARGS = 19  # the law's arguments (the last one, `active`, a bool)
ROWS = 1024  # distinct input rows cycled through by the timed loops
SEED = 20240601

# Without numba the definitions below stay plain Python; main() refuses to run then.
_njit = numba.njit(cache=True) if numba is not None else (lambda f: f)


# --- The law, once in Python: the reference, and numba's source ------------------------------


def contact_law(
    px, py, vx, vy, ox, oy, phi, ovx, ovy, omega, bnx, bny, h, a, k_g, r_g, k_p, r_p, active
):
    """The paper's contact law: one tip against one face of the floating object.

    Tip position ``(px, py)`` and velocity ``(vx, vy)``; object pose ``(ox, oy, phi)``
    and twist ``(ovx, ovy, omega)``; the face's outward unit normal ``(bnx, bny)``
    in the object frame, its offset ``h`` from the object's centre and the pad
    anchor ``a`` along it (m); gains ``k_g, r_g`` (normal) and ``k_p, r_p``
    (tangential pad); ``active`` whether the contact is engaged.

    Returns ``(fx, fy, normal, tangential, delta, delta_dot, slip, switch)``.
    ``min``/``max`` are written as conditionals, as in the Cython version, so
    that all three versions make the same choices, signed zeros included.
    """
    c, s = cos(phi), sin(phi)
    nx = c * bnx - s * bny  # world face normal
    ny = s * bnx + c * bny
    tx, ty = -ny, nx  # tangent t = z x n
    rx, ry = px - ox, py - oy
    wx, wy = vx - ovx, vy - ovy
    r_n = rx * nx + ry * ny
    r_t = rx * tx + ry * ty
    delta = h - r_n
    delta_dot = -(wx * nx + wy * ny) - omega * r_t
    slip = r_t - a
    slip_dot = (wx * tx + wy * ty) - omega * r_n
    spring = k_g * delta
    damped = spring + r_g * delta_dot
    switch = spring if spring <= damped else damped  # min(spring, damped)
    if active:
        normal = damped if damped > 0.0 else 0.0  # max(0, damped)
        tangential = -(k_p * slip + r_p * slip_dot)
    else:
        normal = 0.0
        tangential = 0.0
    fx = normal * nx + tangential * tx
    fy = normal * ny + tangential * ty
    return fx, fy, normal, tangential, delta, delta_dot, slip, switch


def _noop19(
    px, py, vx, vy, ox, oy, phi, ovx, ovy, omega, bnx, bny, h, a, k_g, r_g, k_p, r_p, active
):
    """A Python function of the law's arguments doing nothing: the floor of a call from Python."""
    return None


# --- The law under numba, and what a kernel would do with it ---------------------------------

contact_law_nb = _njit(contact_law)


@_njit
def law_loop_nb(rows, n):
    """``n`` calls of the law cycling over ``rows`` (one call's arguments each); the outputs' sum."""
    total = 0.0
    j = 0
    m = rows.shape[0]
    for _ in range(n):
        r = rows[j]
        o = contact_law_nb(
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9],
            r[10], r[11], r[12], r[13], r[14], r[15], r[16], r[17], r[18] != 0.0,
        )  # fmt: skip
        total += o[0] + o[1] + o[2] + o[3] + o[4] + o[5] + o[6] + o[7]
        j += 1
        if j == m:  # no modulo: a division would cost as much as the law
            j = 0
    return total


@_njit
def two_contact_solve(mass, rhs, contacts):
    """A bigger piece, for numba's compile time: two contacts' forces, then a 4x4 solve."""
    f = np.zeros(4)
    for k in range(contacts.shape[0]):
        r = contacts[k]
        o = contact_law_nb(
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9],
            r[10], r[11], r[12], r[13], r[14], r[15], r[16], r[17], r[18] != 0.0,
        )  # fmt: skip
        f[2 * k] += o[0]
        f[2 * k + 1] += o[1]
    return np.linalg.solve(mass, rhs + f)


# --- The law in Cython --------------------------------------------------------------------------

CYTHON_SOURCE = """\
# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
# The contact law of benchmarks/law_backends.py, same arithmetic in the same order.
from libc.math cimport cos, sin


cdef struct LawOut:
    double fx, fy, normal, tangential, delta, delta_dot, slip
    double switch_  # `switch` is a C keyword


cdef LawOut law(
    double px, double py, double vx, double vy, double ox, double oy, double phi,
    double ovx, double ovy, double omega, double bnx, double bny, double h, double a,
    double k_g, double r_g, double k_p, double r_p, bint active,
) noexcept nogil:  # noexcept: no error check after each call
    cdef LawOut o
    cdef double c = cos(phi), s = sin(phi)
    cdef double nx = c * bnx - s * bny, ny = s * bnx + c * bny
    cdef double tx = -ny, ty = nx
    cdef double rx = px - ox, ry = py - oy, wx = vx - ovx, wy = vy - ovy
    cdef double r_n = rx * nx + ry * ny, r_t = rx * tx + ry * ty
    cdef double slip_dot, spring, damped
    o.delta = h - r_n
    o.delta_dot = -(wx * nx + wy * ny) - omega * r_t
    o.slip = r_t - a
    slip_dot = (wx * tx + wy * ty) - omega * r_n
    spring = k_g * o.delta
    damped = spring + r_g * o.delta_dot
    o.switch_ = spring if spring <= damped else damped
    if active:
        o.normal = damped if damped > 0.0 else 0.0
        o.tangential = -(k_p * o.slip + r_p * slip_dot)
    else:
        o.normal = 0.0
        o.tangential = 0.0
    o.fx = o.normal * nx + o.tangential * tx
    o.fy = o.normal * ny + o.tangential * ty
    return o


def contact_law(
    double px, double py, double vx, double vy, double ox, double oy, double phi,
    double ovx, double ovy, double omega, double bnx, double bny, double h, double a,
    double k_g, double r_g, double k_p, double r_p, bint active,
):
    \"\"\"The law from Python: its outputs as a tuple.\"\"\"
    cdef LawOut o = law(
        px, py, vx, vy, ox, oy, phi, ovx, ovy, omega, bnx, bny, h, a, k_g, r_g, k_p, r_p, active
    )
    return o.fx, o.fy, o.normal, o.tangential, o.delta, o.delta_dot, o.slip, o.switch_


cdef double loop(const double[:, ::1] rows, Py_ssize_t n) noexcept nogil:
    cdef Py_ssize_t i, j = 0, m = rows.shape[0]
    cdef double total = 0.0
    cdef LawOut o
    for i in range(n):
        o = law(
            rows[j, 0], rows[j, 1], rows[j, 2], rows[j, 3], rows[j, 4], rows[j, 5],
            rows[j, 6], rows[j, 7], rows[j, 8], rows[j, 9], rows[j, 10], rows[j, 11],
            rows[j, 12], rows[j, 13], rows[j, 14], rows[j, 15], rows[j, 16], rows[j, 17],
            rows[j, 18] != 0.0,
        )
        total += o.fx + o.fy + o.normal + o.tangential + o.delta + o.delta_dot + o.slip + o.switch_
        j += 1
        if j == m:
            j = 0
    return total


def law_loop(const double[:, ::1] rows, Py_ssize_t n):
    \"\"\"`n` calls of the law in C, cycling over `rows`; the outputs' sum.\"\"\"
    return loop(rows, n)
"""


def build_cython(build_dir: Path) -> tuple[Path, dict]:
    """Write, cythonize and compile :data:`CYTHON_SOURCE` under ``build_dir`` (as hatch_build.py).

    Returns the built module's path and the seconds of each phase: importing
    Cython and setuptools, ``cythonize`` (.pyx to .c) and ``build_ext`` (C compile and link).
    """
    t0 = time.perf_counter()
    from Cython.Build import cythonize
    from setuptools import Distribution, Extension

    t1 = time.perf_counter()
    build_dir.mkdir(parents=True, exist_ok=True)
    pyx = build_dir / f"{MODULE}.pyx"
    pyx.write_text(CYTHON_SOURCE)
    extension = Extension(MODULE, [str(pyx)])
    modules = cythonize([extension], quiet=True, force=True, build_dir=str(build_dir / "c"))
    t2 = time.perf_counter()
    command = Distribution({"ext_modules": modules}).get_command_obj("build_ext")
    command.build_lib, command.build_temp = str(build_dir / "lib"), str(build_dir / "tmp")
    command.ensure_finalized()
    command.run()
    t3 = time.perf_counter()
    phases = {"tools_import": t1 - t0, "cythonize": t2 - t1, "compile": t3 - t2, "total": t3 - t0}
    return Path(command.get_ext_fullpath(MODULE)), phases


def load_module(path: Path):
    """Import the extension module built at ``path``."""
    spec = importlib.util.spec_from_file_location(MODULE, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --- Inputs -------------------------------------------------------------------------------------


def make_rows(n: int, seed: int = SEED):
    """``n`` varied argument rows (float64, ``active`` as 0/1), tips near the face.

    The tips lie within 1 cm of the face plane either side and move at up to
    0.1 m/s, so that both signs of ``delta`` and of the damped force come up;
    one contact in four is inactive.
    """
    rng = np.random.default_rng(seed)
    rows = np.empty((n, N_ARGS))
    beta = rng.uniform(-np.pi, np.pi, n)  # the face normal's angle in the object frame
    phi = rng.uniform(-np.pi, np.pi, n)
    h = rng.uniform(0.05, 0.2, n)
    ox, oy = rng.uniform(-0.1, 0.1, (2, n))
    nx, ny = np.cos(phi + beta), np.sin(phi + beta)
    gap, along = rng.uniform(-0.01, 0.01, n), rng.uniform(-0.05, 0.05, n)
    rows[:, 0] = ox + (h + gap) * nx - along * ny  # px
    rows[:, 1] = oy + (h + gap) * ny + along * nx  # py
    rows[:, 2:4] = rng.uniform(-0.1, 0.1, (n, 2))  # vx, vy
    rows[:, 4], rows[:, 5], rows[:, 6] = ox, oy, phi
    rows[:, 7:9] = rng.uniform(-0.05, 0.05, (n, 2))  # ovx, ovy
    rows[:, 9] = rng.uniform(-0.5, 0.5, n)  # omega
    rows[:, 10], rows[:, 11] = np.cos(beta), np.sin(beta)
    rows[:, 12] = h
    rows[:, 13] = rng.uniform(-0.05, 0.05, n)  # a
    rows[:, 14] = rng.uniform(1e3, 1e5, n)  # k_g
    rows[:, 15] = rng.uniform(1e1, 1e3, n)  # r_g
    rows[:, 16] = rng.uniform(1e3, 1e5, n)  # k_p
    rows[:, 17] = rng.uniform(1e1, 1e3, n)  # r_p
    rows[:, 18] = rng.random(n) < 0.75  # active
    return rows


def as_args(rows) -> list[tuple]:
    """The rows as Python argument tuples: floats, and ``active`` a bool."""
    return [(*map(float, r[:-1]), bool(r[-1])) for r in rows]


def big_piece_inputs(seed: int = SEED):
    """Arguments of :func:`two_contact_solve`: a symmetric positive definite 4x4, a vector, two rows."""
    rng = np.random.default_rng(seed + 1)
    b = rng.standard_normal((4, 4))
    return b @ b.T + 4.0 * np.eye(4), rng.standard_normal(4), make_rows(2, seed + 2)


def hexed(values) -> list[str]:
    """Floats as exact hex strings, to compare across processes bit for bit."""
    return [float(v).hex() for v in values]


# --- Statistics and timing ----------------------------------------------------------------------


def summary(values, unit: str) -> dict:
    """Median, min and max of a series, with its unit and raw values."""
    values = [float(v) for v in values]
    return {
        "unit": unit,
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "repeats": len(values),
        "values": values,
    }


def rotated(items: list, r: int) -> list:
    """``items`` starting at position ``r`` (mod its length): the order of repeat ``r``."""
    k = r % len(items)
    return items[k:] + items[:k]


def seconds_per_python_call(fn, calls: list[tuple]) -> float:
    """Seconds per call of ``fn(*args)`` over ``calls``, GC off."""
    gc.disable()
    try:
        t0 = time.perf_counter()
        for args in calls:
            fn(*args)
        return (time.perf_counter() - t0) / len(calls)
    finally:
        gc.enable()


def run_child(code: str, env_extra: dict | None = None, timeout: float = 600.0) -> dict:
    """Run ``python -c code`` in a fresh process; the JSON on its last stdout line, plus ``wall``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONDONTWRITEBYTECODE"] = "1"  # no __pycache__ of this file in the source tree
    # nor numba's: a child that compiles nothing still sets up a cache directory when this module
    # decorates its functions (benchmarks/__pycache__ by default). Timed children pass their own.
    env["NUMBA_CACHE_DIR"] = os.environ.get("NUMBA_CACHE_DIR") or tempfile.gettempdir()
    env.update(env_extra or {})
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=timeout
    )
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"child process failed: {done.stderr.strip().splitlines()[-1:]}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["wall"] = wall
    return result


_IMPORT_HERE = f"import sys; sys.path.insert(0, {str(HERE)!r}); import law_backends as m"


def child_first_call(targets: str, t_start: float, t_numba: float, t_module: float) -> None:
    """In a child process: time the first and second calls of numba functions in turn; print JSON.

    ``targets``: comma-separated names of :data:`FIRST_CALL_TARGETS`, called in that
    order (a later one pays only what the earlier ones did not). ``t_start``,
    ``t_numba``, ``t_module``: ``perf_counter`` before ``import numba``, after it
    and after importing this module.
    """
    calls = {}
    for target in targets.split(","):
        fn, make_args = FIRST_CALL_TARGETS[target]
        args = make_args()
        t0 = time.perf_counter()
        fn(*args)
        t1 = time.perf_counter()
        fn(*args)
        t2 = time.perf_counter()
        stats = fn.stats  # cache hits and misses: to confirm cold was cold and warm was warm
        calls[target] = {
            "first_call": t1 - t0,
            "second_call": t2 - t1,
            "cache_hits": sum(stats.cache_hits.values()),
            "cache_misses": sum(stats.cache_misses.values()),
        }
    out = {"import_numba": t_numba - t_start, "import_module": t_module - t_numba, "calls": calls}
    print(json.dumps(out))


# What child_first_call can call: each target's function and a maker of its arguments.
FIRST_CALL_TARGETS = {
    "law": (contact_law_nb, lambda: as_args(make_rows(1))[0]),
    "loop": (law_loop_nb, lambda: (make_rows(16), 100)),
    "big": (two_contact_solve, big_piece_inputs),
}
# The fresh-process scenarios: each function alone, and all three in turn in one process.
FIRST_CALL_SCENARIOS = {"law": "law", "loop": "loop", "big": "big", "seq": "law,loop,big"}


def first_call_code(targets: str) -> str:
    """``python -c`` code: import numba, then this module, then :func:`child_first_call`."""
    return (
        "import time; t0 = time.perf_counter(); import numba; t1 = time.perf_counter(); "
        f"{_IMPORT_HERE}; t2 = time.perf_counter(); m.child_first_call({targets!r}, t0, t1, t2)"
    )


def child_build(build_dir: str) -> None:
    """In a child process: build the Cython extension under ``build_dir``; print its phases."""
    _, phases = build_cython(Path(build_dir))
    print(json.dumps(phases))


def child_jit_disabled() -> None:
    """In a child process run with ``NUMBA_DISABLE_JIT=1``: what the numba functions are and give."""
    rows = make_rows(ROWS)
    print(
        json.dumps(
            {
                "numba_config_disable_jit": bool(numba.config.DISABLE_JIT),
                "law_type": type(contact_law_nb).__name__,
                "law_is_python_function": contact_law_nb is contact_law,
                "law": [hexed(contact_law_nb(*args)) for args in as_args(rows)],
                "loop": float(law_loop_nb(rows, 3 * ROWS + 5)).hex(),
                "big": hexed(two_contact_solve(*big_piece_inputs())),
            }
        )
    )


# --- The measurements ---------------------------------------------------------------------------


def self_check(cy) -> dict:
    """Assert that Python, Cython and numba give bit-identical outputs; what was checked."""
    rows = make_rows(ROWS)
    calls = as_args(rows)
    reference = [hexed(contact_law(*args)) for args in calls]
    for name, fn in (("cython", cy.contact_law), ("numba", contact_law_nb)):
        got = [hexed(fn(*args)) for args in calls]
        bad = sum(g != r for g, r in zip(got, reference, strict=True))
        assert bad == 0, f"{name} differs from Python on {bad} of {len(calls)} inputs"
    n = 3 * ROWS + 5  # wraps around the rows
    loops = {
        "python": law_loop_nb.py_func(rows, n),
        "cython": cy.law_loop(rows, n),
        "numba": law_loop_nb(rows, n),
    }
    assert len({v.hex() for v in loops.values()}) == 1, f"loop sums differ: {loops}"
    big = two_contact_solve(*big_piece_inputs())
    big_py = two_contact_solve.py_func(*big_piece_inputs())
    out = np.array([contact_law(*args) for args in calls])
    active = rows[:, 18] != 0.0
    return {
        "inputs": len(calls),
        "bit_identical_law": True,
        "bit_identical_loop_sum": True,
        "loop_calls": n,
        "active_with_normal_clipped_to_0": int(np.sum(active & (out[:, 2] == 0.0))),
        "active_with_normal_positive": int(np.sum(active & (out[:, 2] > 0.0))),
        "inactive": int(np.sum(~active)),
        "big_piece_max_abs_diff_numba_vs_numpy": float(np.max(np.abs(big - big_py))),
    }


def measure_python_path(cy, calls_per_block: int, repeats: int) -> dict:
    """Microseconds per call from Python for each backend, blocks interleaved; and ratios."""
    calls = as_args(make_rows(ROWS))
    calls = (calls * (calls_per_block // len(calls) + 1))[:calls_per_block]
    backends = {
        "python": contact_law,
        "cython": cy.contact_law,
        "numba": contact_law_nb,
        "noop_python": _noop19,
    }
    names = list(backends)
    for name in names:  # warm-up
        seconds_per_python_call(backends[name], calls)
    times = {name: [] for name in names}
    for r in range(repeats):
        for name in rotated(names, r):
            times[name].append(seconds_per_python_call(backends[name], calls) * 1e6)
    out = {name: summary(times[name], "us/call") for name in names}
    for num, den in (("numba", "cython"), ("python", "cython"), ("python", "numba")):
        ratios = [a / b for a, b in zip(times[num], times[den], strict=True)]
        out[f"ratio_{num}_over_{den}"] = summary(ratios, "x")
    out["calls_per_block"] = calls_per_block
    return out


def measure_compiled_loop(cy, n: int, repeats: int) -> dict:
    """Nanoseconds per law call inside each backend's compiled loop, interleaved; and their ratio."""
    rows = make_rows(ROWS)
    loops = {"cython": cy.law_loop, "numba": law_loop_nb}
    names = list(loops)
    totals = {name: loops[name](rows, n) for name in names}  # warm-up (and numba's compile)
    assert totals["cython"] == totals["numba"], totals
    times = {name: [] for name in names}
    for r in range(repeats):
        for name in rotated(names, r):
            t0 = time.perf_counter()
            loops[name](rows, n)
            times[name].append((time.perf_counter() - t0) / n * 1e9)
    out = {name: summary(times[name], "ns/call") for name in names}
    ratios = [a / b for a, b in zip(times["numba"], times["cython"], strict=True)]
    out["ratio_numba_over_cython"] = summary(ratios, "x")
    out["calls_per_block"] = n
    return out


def measure_first_run(cy_lib: Path, tmp: Path, repeats: int) -> dict:
    """Fresh-process timings, each kind once per repeat in turn (see the module docstring)."""
    raw: dict[str, list[dict]] = {}

    def record(key: str, result: dict) -> None:
        raw.setdefault(key, []).append(result)

    import_cy = (
        f"import json, sys, time; sys.path.insert(0, {str(cy_lib)!r}); t0 = time.perf_counter(); "
        f"import {MODULE}; print(json.dumps({{'import': time.perf_counter() - t0}}))"
    )
    import_of = (
        "import json, time; t0 = time.perf_counter(); import {0}; "
        "print(json.dumps({{'import': time.perf_counter() - t0}}))"
    )
    for r in range(repeats):
        record("python_startup", run_child("print('{}')"))
        record("import_numpy", run_child(import_of.format("numpy")))
        record("import_numba", run_child(import_of.format("numba")))
        record("cython_import", run_child(import_cy))
        build_dir = tmp / f"build-{r}"
        build_dir.mkdir()
        record("cython_build", run_child(f"{_IMPORT_HERE}; m.child_build({str(build_dir)!r})"))
        for scenario, targets in FIRST_CALL_SCENARIOS.items():
            cache = {"NUMBA_CACHE_DIR": str(tmp / f"numba-{scenario}-{r}")}  # new, so empty
            record(f"numba_{scenario}_cold", run_child(first_call_code(targets), cache))
            record(f"numba_{scenario}_warm", run_child(first_call_code(targets), cache))

    def series(key: str, field: str, scale: float = 1e3, unit: str = "ms", target=None) -> dict:
        items = raw[key] if target is None else [x["calls"][target] for x in raw[key]]
        return summary([x[field] * scale for x in items], unit)

    out = {
        "python_startup_wall": series("python_startup", "wall"),
        "import_numpy": series("import_numpy", "import"),
        "import_numba": series("import_numba", "import"),
        "cython_import_module": series("cython_import", "import"),
    }
    for phase in ("tools_import", "cythonize", "compile", "total"):
        out[f"cython_build_{phase}"] = series("cython_build", phase, 1.0, "s")
    for scenario, targets in FIRST_CALL_SCENARIOS.items():
        for state in ("cold", "warm"):
            key = f"numba_{scenario}_{state}"
            out[f"{key}_import_module"] = series(key, "import_module")
            for target in targets.split(","):
                name = key if scenario == target else f"{key}_{target}"
                out[f"{name}_first_call"] = series(key, "first_call", target=target)
                out[f"{name}_second_call"] = series(key, "second_call", 1e6, "us", target)
                out[f"{name}_cache_hits_misses"] = [
                    (x["calls"][target]["cache_hits"], x["calls"][target]["cache_misses"])
                    for x in raw[key]
                ]
    return out


def check_jit_disabled(cy) -> dict:
    """Run the numba functions with ``NUMBA_DISABLE_JIT=1`` in a child; compare with compiled ones."""
    child = run_child(f"{_IMPORT_HERE}; m.child_jit_disabled()", {"NUMBA_DISABLE_JIT": "1"})
    rows = make_rows(ROWS)
    compiled_law = [hexed(contact_law_nb(*args)) for args in as_args(rows)]
    compiled_loop = float(law_loop_nb(rows, 3 * ROWS + 5)).hex()
    compiled_big = two_contact_solve(*big_piece_inputs())
    big_off = np.array([float.fromhex(v) for v in child["big"]])
    return {
        "numba_config_disable_jit": child["numba_config_disable_jit"],
        "njit_returns": child["law_type"],
        "njit_returns_the_python_function": child["law_is_python_function"],
        "law_outputs_bit_identical": child["law"] == compiled_law,
        "loop_sum_bit_identical": child["loop"] == compiled_loop,
        "big_piece_bit_identical": child["big"] == hexed(compiled_big),
        "big_piece_max_abs_diff": float(np.max(np.abs(big_off - compiled_big))),
    }


# --- Report -------------------------------------------------------------------------------------


def environment() -> dict:
    """Versions and machine facts the figures depend on."""
    import Cython
    import llvmlite
    import scipy
    import setuptools

    try:
        cc = subprocess.run(
            [sysconfig.get_config_var("CC").split()[0], "--version"], capture_output=True, text=True
        ).stdout.splitlines()[0]
    except (OSError, IndexError):
        cc = None
    return {
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "scipy": scipy.__version__,
        "cython": Cython.__version__,
        "setuptools": setuptools.__version__,
        "cc": cc,
        "cflags": sysconfig.get_config_var("CFLAGS"),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "numba_target_cpu": numba.config.CPU_NAME or "host",
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


TABLE = [  # (section, key, label)
    ("python_path", "python", "law from Python: plain Python"),
    ("python_path", "cython", "law from Python: Cython def -> cdef"),
    ("python_path", "numba", "law from Python: numba dispatcher"),
    ("python_path", "noop_python", "no-op Python function, 19 args (call floor)"),
    ("python_path", "ratio_numba_over_cython", "  ratio numba / Cython"),
    ("python_path", "ratio_python_over_cython", "  ratio Python / Cython"),
    ("python_path", "ratio_python_over_numba", "  ratio Python / numba"),
    ("compiled_loop", "cython", "law in compiled loop: Cython cdef loop"),
    ("compiled_loop", "numba", "law in compiled loop: numba njit loop"),
    ("compiled_loop", "ratio_numba_over_cython", "  ratio numba / Cython"),
    ("first_run", "python_startup_wall", "fresh process: python -c (wall, reference)"),
    ("first_run", "import_numpy", "fresh process: import numpy"),
    ("first_run", "import_numba", "fresh process: import numba (numpy included)"),
    ("first_run", "numba_law_cold_first_call", "numba law: 1st call, empty cache (compile)"),
    ("first_run", "numba_law_warm_first_call", "numba law: 1st call, warm cache (load)"),
    ("first_run", "numba_loop_cold_first_call", "numba loop+law: 1st call, empty cache"),
    ("first_run", "numba_loop_warm_first_call", "numba loop+law: 1st call, warm cache"),
    ("first_run", "numba_big_cold_first_call", "numba 2 contacts+4x4 solve: 1st, empty cache"),
    ("first_run", "numba_big_warm_first_call", "numba 2 contacts+4x4 solve: 1st, warm cache"),
    ("first_run", "numba_seq_cold_loop_first_call", "  same process, after law: loop, empty cache"),
    ("first_run", "numba_seq_warm_loop_first_call", "  same process, after law: loop, warm cache"),
    (
        "first_run",
        "numba_seq_cold_big_first_call",
        "  ... after law, loop: 2 contacts+solve, empty",
    ),
    ("first_run", "numba_seq_warm_big_first_call", "  ... after law, loop: 2 contacts+solve, warm"),
    ("first_run", "cython_build_tools_import", "Cython build: import Cython + setuptools"),
    ("first_run", "cython_build_cythonize", "Cython build: cythonize (.pyx -> .c)"),
    ("first_run", "cython_build_compile", "Cython build: build_ext (C compile + link)"),
    ("first_run", "cython_build_total", "Cython build: total"),
    ("first_run", "cython_import_module", "Cython: import of the built module"),
]


def format_table(results: dict) -> str:
    """The figures as an aligned text table."""
    lines = [f"{'figure':<48} {'unit':>8} {'median':>10} {'min':>10} {'max':>10} {'n':>3}"]
    for section, key, label in TABLE:
        s = results[section][key]
        lines.append(
            f"{label:<48} {s['unit']:>8} {s['median']:>10.4g} {s['min']:>10.4g} "
            f"{s['max']:>10.4g} {s['repeats']:>3}"
        )
    return "\n".join(lines)


def missing_requirement() -> str | None:
    """The first missing requirement, as a sentence; None if all are there."""
    if np is None:
        return "numpy is not installed (pip install numpy)"
    if numba is None:
        return "numba is not installed (pip install numba)"
    for name, why in (
        ("Cython", "pip install cython"),
        ("setuptools", "pip install setuptools"),
        ("scipy", "numba's np.linalg needs it: pip install scipy"),
    ):
        if importlib.util.find_spec(name) is None:
            return f"{name} is not installed ({why})"
    if numba.config.DISABLE_JIT:
        return "NUMBA_DISABLE_JIT is set: unset it to measure numba"
    return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--quick", action="store_true", help="few short repeats (smoke test)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON output file")
    args = parser.parse_args(argv)
    try:
        return run(args)
    finally:
        if _OWN_NUMBA_CACHE:
            shutil.rmtree(_OWN_NUMBA_CACHE, ignore_errors=True)


def run(args: argparse.Namespace) -> int:
    """Check the requirements, measure, print and write; the exit status."""
    problem = missing_requirement()
    if problem:
        print(f"law_backends: error: {problem}", file=sys.stderr)
        return 2
    if args.quick:
        repeats, calls_per_block, loop_calls, child_repeats = 3, 2_000, 100_000, 1
    else:
        repeats, calls_per_block, loop_calls, child_repeats = 21, 20_000, 1_000_000, 5

    tmp = Path(tempfile.mkdtemp(prefix="law-backends-"))
    try:
        print("building the Cython extension ...", flush=True)
        try:
            built, _ = build_cython(tmp / "main")
        except Exception as exc:  # a compiler or Cython error: its own output is above
            print(
                f"law_backends: error: building the Cython extension failed: {exc}", file=sys.stderr
            )
            return 2
        cy = load_module(built)
        print("self check ...", flush=True)
        results = {"environment": environment(), "quick": args.quick, "check": self_check(cy)}
        print("calls from Python ...", flush=True)
        results["python_path"] = measure_python_path(cy, calls_per_block, repeats)
        print("compiled loops ...", flush=True)
        results["compiled_loop"] = measure_compiled_loop(cy, loop_calls, repeats)
        print("fresh processes ...", flush=True)
        results["first_run"] = measure_first_run(built.parent, tmp, child_repeats)
        print("NUMBA_DISABLE_JIT=1 ...", flush=True)
        results["jit_disabled"] = check_jit_disabled(cy)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    env = results["environment"]
    print()
    print(
        f"Python {env['python']}, numpy {env['numpy']}, numba {env['numba']} "
        f"(llvmlite {env['llvmlite']}), Cython {env['cython']}, {env['cc']}, CFLAGS {env['cflags']}"
    )
    print(format_table(results))
    print(f"self check: {results['check']}")
    print(f"NUMBA_DISABLE_JIT=1: {results['jit_disabled']}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
