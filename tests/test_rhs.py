"""ffdock._rhs: the compiled right-hand side equals the one composed from ffdock's Python physics.

The reference below is built only from public, separately tested functions:
:meth:`ClosedLoop.kinematics` and :meth:`ClosedLoop.derivative` (Eqs 1-2,
10-13, solved as one LU system), :func:`contact_force`, :func:`gamma` and
:func:`y_rate` (Eqs 14-15), :meth:`DockingSystem.reference` (Eqs 16-19) and
:func:`object_acceleration`. The kernel solves the same closed loop by
block elimination (Cholesky of M, then the efforts' Schur complement), so the
two agree to round-off times the conditioning of the closed-loop system, not
bit for bit.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ffdock
from ffdock import dynamics as dy
from ffdock._rhs import DockingRhs
from ffdock.errors import InstallError
from ffdock.grasp import contact_force, object_acceleration
from ffdock.impedance import gamma, y_rate
from ffdock.scenario import load_scenario
from ffdock.simulate import DockingSystem, Mode, _compiled_rhs_arguments

ROOT = Path(__file__).resolve().parents[1]
EPS = np.finfo(float).eps
#: Two backward-stable solves of one linear system differ by about eps times its condition
#: number (in the infinity norm, relative to the solution's size); this many times that, for
#: the sums of up to nv + 10 rounded terms on each side.
ROUNDING = 100.0


def reference_rhs(system: DockingSystem, t: float, x: np.ndarray, mode: Mode) -> np.ndarray:
    """The docking system's state derivative from ffdock's Python functions (see the module docstring)."""
    lay, sc, loop = system.layout, system.scenario, system.loop
    pos, vel = loop.kinematics(x)
    body = (x[lay.obj_pose], x[lay.obj_vel])
    half = 0.5 * system.width
    contacts = [
        contact_force(sc.contact, (pos[k], vel[k]), body, half, system.sides[k], mode.contact[k])
        for k in range(2)
    ]
    forces = np.array([c.force for c in contacts])
    y = x[lay.y]
    gammas = [gamma(sc.adaptive, c.normal, y[k], mode.swi[k]) for k, c in enumerate(contacts)]
    v_ref, a_ref = system.reference(t, mode.phase)
    dx = np.empty(lay.size)
    dx[lay.loop] = loop.derivative(x, v_ref, a_ref, gammas, forces)
    dx[lay.obj_pose] = x[lay.obj_vel]
    dx[lay.obj_vel] = object_acceleration(sc.object, x[lay.obj_pose], pos, forces)
    dx[lay.y] = [y_rate(sc.adaptive, c.normal, y[k], mode.swi[k]) for k, c in enumerate(contacts)]
    return dx


def closed_loop_condition(system: DockingSystem) -> float:
    """Infinity-norm condition number of the closed-loop system ClosedLoop solved last."""
    return float(np.linalg.cond(system.loop._A, np.inf))


def random_cases(system: DockingSystem, n: int, seed: int):
    """``n`` (t, x, mode): states scattered about the initial one, every mode and both phases."""
    rng = np.random.default_rng(seed)
    x0 = system.initial_state()
    t_end = system.scenario.trajectory.t_end
    for i in range(n):
        x = x0 + 0.05 * rng.standard_normal(x0.size)
        bits = [(i >> b) & 1 for b in range(5)]  # cycle through all 32 modes
        mode = Mode(bits[0], (bits[1], bits[2]), (bool(bits[3]), bool(bits[4])))
        yield float(rng.uniform(0.0, t_end)), x, mode


def n_link_scenario(n_links: int, directory: Path):
    spec = importlib.util.spec_from_file_location(
        "ffdock_benchmarks", ROOT / "benchmarks" / "run.py"
    )
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench.arm_scenario(n_links, directory)


SCENARIOS = {
    "paper": {},
    # alpha < 1 weighs the base's columns of A_m (Eq 1); M_c != 1 scales the effort rows.
    "alpha_and_M_c": {"controller.alpha": 0.4, "controller.M_c": 2.5, "adaptive.K_ini": 0.3},
    "other_object_and_gripper": {"object.mass": 2.0, "object.inertia": 0.3, "contact.K_g": 1e4},
    "no_foundation_drive": {"controller.beta": 0.0},
}


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_compiled_rhs_equals_the_python_composition(name):
    system = DockingSystem(load_scenario("paper", SCENARIOS[name]))
    for t, x, mode in random_cases(system, 64, seed=7):
        fast = system.rhs(t, x, mode)
        ref = reference_rhs(system, t, x, mode)
        tol = ROUNDING * EPS * closed_loop_condition(system) * np.abs(ref).max()
        err = float(np.abs(fast - ref).max())
        assert err <= tol, (
            f"{name}, t = {t:.3f}, {mode}: |compiled - python| = {err:.3g} > {tol:.3g}"
        )


def test_compiled_rhs_equals_the_python_composition_for_longer_arms(tmp_path):
    system = DockingSystem(n_link_scenario(5, tmp_path))
    assert system.loop.nv == 13
    for t, x, mode in random_cases(system, 32, seed=8):
        fast, ref = system.rhs(t, x, mode), reference_rhs(system, t, x, mode)
        tol = ROUNDING * EPS * closed_loop_condition(system) * np.abs(ref).max()
        assert np.abs(fast - ref).max() <= tol, mode


def test_events_read_the_contacts_of_the_right_hand_side():
    """What the kernel leaves for the solver's events is grasp.contact_force at that state."""
    system = DockingSystem(load_scenario("paper"))
    for t, x, mode in random_cases(system, 16, seed=9):
        system.rhs(t, x, mode)
        pos, vel, contacts = system.contacts(t, x, mode)  # from the ring the rhs filled
        ref_pos, ref_vel = system.loop.kinematics(x)
        np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-15)  # same Pinocchio numbers
        np.testing.assert_allclose(vel, ref_vel, rtol=0, atol=1e-14)  # J v: other summation order
        body = (x[system.layout.obj_pose], x[system.layout.obj_vel])
        for k, c in enumerate(contacts):
            ref = contact_force(
                system.scenario.contact, (ref_pos[k], ref_vel[k]), body, 0.5 * system.width,
                system.sides[k], mode.contact[k],
            )  # fmt: skip
            # Forces are K_g, R_g, K_p, R_p (<= 1e3) times lengths and speeds: 1e3 * 1e-14 N.
            for name in c._fields:
                np.testing.assert_allclose(getattr(c, name), getattr(ref, name),
                                           rtol=0, atol=1e-11, err_msg=name)  # fmt: skip


def test_configuration_is_pinocchios_q():
    system = DockingSystem(load_scenario("paper"))
    x = system.initial_state() + np.random.default_rng(3).standard_normal(system.layout.size)
    q = np.zeros(system.robot.nq)
    system._compiled.configuration(x, q)
    np.testing.assert_array_equal(q, dy.configuration(system.robot, x[: system.loop.nv]))


def test_a_piece_integrated_with_either_rhs_agrees_in_units_of_the_solver_tolerance():
    """The first 0.5 s of the paper run (contact held, force control off) with both right-hand sides."""
    system = DockingSystem(load_scenario("paper"))
    x0 = system.initial_state()
    mode = system.initial_mode(x0)
    rtol, atol = 1e-10, 1e-12
    runs = [
        solve_ivp(
            lambda t, x, f=f: f(t, x, mode), (0.0, 0.5), x0, method="DOP853", rtol=rtol, atol=atol
        )  # fmt: skip
        for f in (system.rhs, lambda t, x, m: reference_rhs(system, t, x, m))
    ]
    a, b = runs[0].y[:, -1], runs[1].y[:, -1]
    scale = atol + rtol * np.abs(a)
    # Each run is within a few tolerances of the true solution; the two differ by far less,
    # since their right-hand sides differ by round-off only.
    assert np.max(np.abs(a - b) / scale) < 1.0


def test_kernel_reports_a_mass_matrix_that_is_not_positive_definite():
    system = DockingSystem(load_scenario("paper"))
    x = system.initial_state()
    nv = system.loop.nv
    bad = np.zeros((nv, nv), order="F")  # a view of Pinocchio's M would be positive definite
    kernel = DockingRhs(**{**_compiled_rhs_arguments(system), "M": bad})
    jac = np.zeros((6, nv))
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        kernel.rhs(0.0, x, jac, jac, jac, jac, 0, 0, 0, True, True)


def test_kernel_reports_a_non_finite_derivative_by_entry():
    system = DockingSystem(load_scenario("paper"))
    x = system.initial_state()
    x[system.layout.obj_vel.start] = np.inf  # the object's x velocity is also its pose rate
    no_contact = Mode(0, (0, 0), (False, False))  # so that nothing else sees it
    with pytest.raises(FloatingPointError, match=f"entry {system.layout.obj_pose.start}\\)"):
        system.rhs(0.0, x, no_contact)


def test_a_missing_extension_is_an_install_error_that_says_how_to_build_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ffdock._rhs", None)  # makes the import fail ...
    monkeypatch.delattr(ffdock, "_rhs")  # ... once the package has no such attribute either
    with pytest.raises(InstallError, match="not built.*hatch_build.py"):
        DockingSystem(load_scenario("paper"))


def test_kernel_checks_sizes_before_its_unchecked_loops():
    """Its loops run without bounds checks, so a wrong size must stop at the door, not read past."""
    system = DockingSystem(load_scenario("paper"))
    kernel, x, nv = system._compiled, system.initial_state(), system.loop.nv
    jac, narrow = np.zeros((6, nv)), np.zeros((6, nv - 1))
    with pytest.raises(ValueError, match=f"x has {x.size - 1} entries, expected {x.size}"):
        kernel.rhs(0.0, x[:-1], jac, jac, jac, jac, 0, 0, 0, True, True)
    with pytest.raises(ValueError, match=f"a Jacobian is 6 x {nv - 1}"):
        kernel.rhs(0.0, x, jac, jac, jac, narrow, 0, 0, 0, True, True)
    with pytest.raises(ValueError, match="inconsistent sizes"):
        DockingRhs(**{**_compiled_rhs_arguments(system), "nle": np.zeros(nv - 1)})
    with pytest.raises(ValueError, match="q must have"):
        kernel.configuration(x, np.zeros(nv))
