"""Grasp and docking simulation: the hybrid integration of a docking system, piece by piece.

Inside a *piece* the discrete modes are held: the phase (grasp or dock) and
each part's modes (an arm in contact or not, its force control on or off), so
the right-hand side is smooth and DOP853 keeps its order. The parts declare
their guards (:mod:`ffdock.hybrid`): a terminal solver event stops a piece
exactly where a :class:`~ffdock.hybrid.Switch`'s guard crosses zero (by
:data:`~ffdock.hybrid.SWITCH_HYSTERESIS`, so that round-off where a piece starts,
on the zero that began it, cannot switch the mode straight back); the mode
toggles, the switch's resets apply, and the next piece starts there. A
:class:`~ffdock.hybrid.Watch` only logs where its guard rises through zero. The
phase changes at ``t0``, where the reference velocity jumps and the integration
restarts. This loop reads nothing else about the parts: the state, the modes,
the guards and the outputs are laid out by :class:`ffdock.system.DockingSystem`
and sampled into a :class:`ffdock.result.Result` by :func:`ffdock.result.collect`.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from functools import partial

import numpy as np
from scipy.integrate import solve_ivp

from .errors import SimulationError, SimulationInterrupted
from .hybrid import SWITCH_HYSTERESIS
from .result import Event, Result, collect
from .scenario import Scenario
from .system import PHASES, DockingSystem

__all__ = ["V_RUNAWAY", "simulate"]

#: A velocity (m/s or rad/s) above which the run is declared diverged.
V_RUNAWAY = 1e3

#: A switch's guard this close to zero where a piece stops switches there too.
_SIMULTANEOUS = 1e-9


#: Half the step (s) of the central difference of the solver's dense output that gives the
#: state's rate at a sample (see _Recorder).
RATE_STEP = 1e-6


class _Recorder:
    """The samples of the grid that the pieces cover, with the mode each was in.

    Each sample's state comes from the solver's dense output, and so does its rate: the
    central difference of the dense output over ``RATE_STEP`` either side, in one evaluation
    with the states. The energy books read their powers there (the rates of the states that
    integrate them), so the run's series need no second evaluation of the closed loop. The
    dense output is a polynomial on each step (degree 7 for DOP853): the difference's error is
    ``RATE_STEP^2 / 6`` times its third derivative, and its round-off ``eps |x| / RATE_STEP``,
    both about 1e-9 of a power of the paper's run; where a sample falls on a step's end the
    two sides are the two steps' interpolants, which differ by the solver's local error.
    """

    def __init__(self, grid: np.ndarray) -> None:
        self.grid, self.next_index = grid, 0
        self.t: list[np.ndarray] = []
        self.x: list[np.ndarray] = []
        self.dx: list[np.ndarray] = []
        self.modes: list[np.ndarray] = []

    def add(self, sol, t_a: float, t_b: float, mode: np.ndarray, last: bool) -> None:
        j = self.next_index
        k = np.searchsorted(self.grid, t_b, side="right" if last else "left")
        ts = self.grid[j:k]
        ts = ts[ts >= t_a - 1e-12]
        if ts.size:
            n = ts.size
            y = sol.sol(np.concatenate([ts, ts - RATE_STEP, ts + RATE_STEP]))
            self.t.append(ts)
            self.x.append(y[:, :n].T)
            self.dx.append(((y[:, 2 * n :] - y[:, n : 2 * n]) / (2.0 * RATE_STEP)).T)
            self.modes.extend([mode] * n)
        self.next_index = k

    def samples(self, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sample times (N,), states (N, size) and their rates (N, size)."""
        if not self.t:
            return np.empty(0), np.empty((0, size)), np.empty((0, size))
        return np.concatenate(self.t), np.vstack(self.x), np.vstack(self.dx)


def _guard_events(system: DockingSystem, mode: np.ndarray) -> list:
    """One solver event per guard of the parts, for a piece in ``mode``.

    A switch's guard ends its mode where it has passed zero by SWITCH_HYSTERESIS
    (falling, direction -1, while the mode is on; rising while it is off); a
    watch's guard is logged where it rises through zero.
    """
    events = []
    for g in system.guard_list:
        if g.mode is None:
            shift, direction, terminal = 0.0, 1.0, False
        else:
            direction = -1.0 if mode[g.mode] else 1.0
            shift, terminal = direction * SWITCH_HYSTERESIS, True

        def event(t, x, i=g.index, shift=shift):
            return system.guard_values(t, x, mode)[i] - shift

        event.terminal, event.direction = terminal, direction
        events.append(event)
    return events


def _runaway_event(system: DockingSystem):
    v = system.part("robot").states
    v = slice(v.start + system.robot.nv, v.stop)

    def runaway(t, x):
        return V_RUNAWAY - np.abs(x[v]).max()

    runaway.terminal, runaway.direction = True, -1.0
    return runaway


class _Budget:
    """``solver.max_nfev`` as a terminal event checked at the end of every accepted step.

    The solver calls the events once at the end of every accepted step. While
    evaluations remain it is 1; on the first step end past the budget it is
    negative and zero at the end of the step before, where the piece then stops
    with all it computed (a step can overrun the budget by its own evaluations).
    It holds state: the last step end within the budget.
    """

    terminal, direction = True, -1.0

    def __init__(self, system: DockingSystem, max_nfev: int) -> None:
        self.system, self.max_nfev, self.t_within = system, max_nfev, 0.0

    def __call__(self, t, x) -> float:
        if self.system.nfev <= self.max_nfev:
            self.t_within = t
            return 1.0
        return self.t_within - t


def _switch(system, sol, guards, mode, x_new, switched_at, engaged, events) -> np.ndarray:
    """The modes after a piece that a switch stopped; applies the switches' resets to ``x_new``.

    A switch fires where the piece stopped if the solver found it there, or if its
    guard is past zero there to round-off (it crosses with the event that stopped the
    piece, e.g. both arms reaching F_lim together: the solver reports events only up to
    the first terminal one). A mode switched at that instant already does not switch back.
    The jumps of stored energy the switches make are booked in ``x_new``.
    """
    t_new, names = float(sol.t[-1]), system.robot.tips
    values = system.guard_values(t_new, x_new, mode)
    before, x_before, mode = mode, x_new.copy(), mode.copy()
    for i, g in enumerate(system.guard_list):
        if g.mode is None or switched_at.get(g.mode) == t_new:
            continue
        crossed = sol.t_events[i].size and float(sol.t_events[i][-1]) == t_new
        direction = guards[i].direction
        if not (
            crossed
            or (values[g.index] - direction * SWITCH_HYSTERESIS) * direction > -_SIMULTANEOUS
        ):
            continue
        switched_at[g.mode] = t_new
        mode[g.mode] = on = 1 - mode[g.mode]
        if g.engages and on:
            engaged[g.arm] = True
        if not on:
            x_new[list(g.reset)] = 0.0
        kind = g.on if on else (g.off_engaged or g.off if engaged[g.arm] else g.off)
        events.append(Event(t_new, kind, names[g.arm]))
    if not np.array_equal(mode, before):
        system.book_jumps(t_new, x_before, before, x_new, mode, "switch")
    return mode


class _Progress:
    """``progress(t)`` at the end of every accepted step, as an event that never fires."""

    terminal, direction = False, 0.0

    def __init__(self, progress) -> None:
        self.progress = progress

    def __call__(self, t, x) -> float:
        self.progress(t)
        return 1.0


def simulate(scenario: Scenario, *, progress=None) -> Result:
    """Run the grasp and docking manoeuvre of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    progress : callable, optional
        Called as ``progress(t)`` with the simulated time reached (s) at the end of every
        solver step and of every piece.

    Returns
    -------
    Result
        Sampled every ``scenario.solver.sample_dt`` from 0 to ``t_end``.

    Raises
    ------
    SimulationError
        The solver failed, the step size collapsed (``solver.max_nfev``), the
        state diverged, or the modes chattered. Its ``partial`` attribute is the
        :class:`~ffdock.result.Result` computed up to ``t`` (``status == "failed"``).
    SimulationInterrupted
        Ctrl-C (KeyboardInterrupt) during the integration; ``partial`` holds the
        pieces completed before it.
    """
    t_start = time.perf_counter()
    system = DockingSystem(scenario)
    sv, tr = scenario.solver, scenario.trajectory
    n_samples = int(round(tr.t_end / sv.sample_dt))
    grid = np.linspace(0.0, n_samples * sv.sample_dt, n_samples + 1)
    rec = _Recorder(grid[grid <= tr.t_end + 1e-12])
    x = system.initial_state()
    mode = system.initial_mode(x)
    t = 0.0
    events: list[Event] = []
    engaged = [False] * system.n_arms
    switched_at: dict[int, float] = {}  # when each mode last switched
    nfev = n_pieces = 0
    names = system.robot.tips
    runaway, budget = _runaway_event(system), _Budget(system, sv.max_nfev)
    step_ends = [] if progress is None else [_Progress(progress)]

    def result(status, message="", t_fail=None):
        t_s, X, dX = rec.samples(system.size)
        return collect(
            system, t_s, X, dX, rec.modes, events=tuple(sorted(events, key=lambda e: e.t)),
            status=status, message=message, t_fail=t_fail, nfev=nfev, n_pieces=n_pieces,
            wall_time_s=time.perf_counter() - t_start,
        )  # fmt: skip

    def fail(t_fail, reason):
        raise SimulationError(t_fail, reason, result("failed", reason, t_fail))

    @contextmanager
    def evaluating(t_at):
        """A right-hand side that cannot be evaluated fails the run at ``t_at``."""
        try:
            yield
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            fail(t_at, f"the right-hand side could not be evaluated ({exc})")

    # Ctrl-C anywhere in the loop (the solver, an event, the progress callback) keeps the
    # pieces completed before it.
    try:
        for phase, t_stop in enumerate((tr.t0, tr.t_end)):
            before, mode = mode, mode.copy()
            mode[0] = phase
            if phase:
                events.append(Event(t, f"phase_{PHASES[phase]}", ""))
                with evaluating(t):
                    system.book_jumps(t, x.copy(), before, x, mode, "phase")
            while t < t_stop:
                if n_pieces >= sv.max_events:
                    fail(t, f"more than {sv.max_events} solver events (modes chattering)")
                guards = _guard_events(system, mode)
                with evaluating(t), np.errstate(over="raise", invalid="raise", divide="raise"):
                    sol = solve_ivp(
                        partial(system.rhs, mode=mode),
                        (t, t_stop),
                        x,
                        method=sv.method,
                        rtol=sv.rtol,
                        atol=sv.atol,
                        events=[*guards, *step_ends, runaway, budget],
                        dense_output=True,
                    )
                n_pieces += 1
                nfev = system.nfev
                t_new = float(sol.t[-1])
                if sol.status == -1:
                    rec.add(sol, t, t_new, mode, last=False)
                    fail(t_new, f"solver failed: {sol.message}")
                x_new = sol.y[:, -1].copy()
                if not np.all(np.isfinite(x_new)):
                    fail(t_new, "the state became non-finite")
                rec.add(sol, t, t_new, mode, last=sol.status == 0 and phase == len(PHASES) - 1)
                for g, fired in zip(system.guard_list, sol.t_events, strict=False):
                    if g.mode is None:
                        events.extend(Event(float(te), g.on, names[g.arm]) for te in fired)
                if sol.status == 1:
                    if sol.t_events[-2].size:
                        fail(t_new, f"the state diverged (a velocity exceeded {V_RUNAWAY:g})")
                    if sol.t_events[-1].size:
                        fail(
                            t_new,
                            f"step size collapsed: {sv.max_nfev} right-hand-side evaluations "
                            f"reached only t = {t_new:.6g} s (the gains make the system too "
                            f'stiff for {sv.method}; try solver.method = "Radau" or softer gains)',
                        )
                    with evaluating(t_new):  # the switches' energy jumps need the new rhs
                        mode = _switch(
                            system, sol, guards, mode, x_new, switched_at, engaged, events
                        )
                t, x = t_new, x_new
                if progress is not None:
                    progress(t)
    except KeyboardInterrupt:
        reason = "interrupted by the user"
        raise SimulationInterrupted(t, reason, result("failed", reason, t)) from None
    return result("ok")
