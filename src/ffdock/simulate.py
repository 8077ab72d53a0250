"""Grasp and docking simulation: the hybrid integration of a docking system, piece by piece.

Inside a *piece* the discrete modes are held: the phase (grasp or dock) and
each part's modes (an arm in contact or not, its force control on or off), so
the right-hand side is smooth and DOP853 keeps its order. The parts declare
their guards (:mod:`ffdock.hybrid`): a terminal solver event stops a piece
exactly where a :class:`~ffdock.hybrid.Switch`'s guard crosses zero (by
:data:`~ffdock.hybrid.SWITCH_HYSTERESIS`, so that round-off where a piece starts,
on the zero that began it, cannot switch the mode straight back); the mode
toggles, the switch's resets apply, and the next piece starts there. A switch
already past its zero where a piece starts toggles at that instant, before the piece
(``_settle``: the toggles of one instant together, each mode at most once). Where
a terminal event ends a step early, the events that crossed before it are found too,
even if they crossed back by the step's end (``_step_roots``). A
:class:`~ffdock.hybrid.Watch` only logs where its guard rises through zero. The
phase changes at ``t0``, where the reference velocity jumps and the integration
restarts, and again at ``t_end`` when the run holds the last pose (``trajectory.hold``).
This loop reads nothing else about the parts: the state, the modes,
the guards and the outputs are laid out by :class:`ffdock.system.DockingSystem`
and sampled into a :class:`ffdock.result.Result` by :func:`ffdock.collect.collect`.

A piece is integrated by one of scipy's solvers, stepped here (the guards' values as one
vector at each step's end, a step's dense output built only where a sample or an event
needs it), or by SUNDIALS' CVODE (``CVODE_ADAMS``, ``CVODE_BDF``: the ``sundials``
extra), which steps, interpolates and locates the events in compiled code. The implicit
methods get the compiled Jacobian (:meth:`ffdock.system.DockingSystem.jacobian`).
"""

from __future__ import annotations

import dataclasses
import time
from bisect import bisect_left, bisect_right
from contextlib import contextmanager
from functools import partial

import numpy as np

# Imported with the module, not on first use: every run needs them (the grasp's squeeze and
# the events' roots, the integrators), and so the first run in a process costs what later
# runs do (docs: Benchmarks, "first run").
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, Radau
from scipy.optimize import brentq

from .checks import (
    SingularWatch,
    check_reach,
    note_grasp,
    print_notes,
    run_warnings,
    soft_gripper_before,
)
from .collect import collect, rate_states
from .errors import InputError, SimulationError, SimulationInterrupted
from .hybrid import SWITCH_HYSTERESIS
from .result import Event, Result
from .scenario import Scenario
from .system import PHASES, DockingSystem

__all__ = ["CVODE_METHODS", "V_RUNAWAY", "simulate"]

#: A velocity (m/s or rad/s) above which the run is declared diverged.
V_RUNAWAY = 1e3

#: The methods SUNDIALS' CVODE integrates (scikit-sundae, the ``sundials`` extra), by
#: the name CVODE gives them.
CVODE_METHODS = {"CVODE_ADAMS": "Adams", "CVODE_BDF": "BDF"}

#: scipy's methods that take the right-hand side's Jacobian.
_IMPLICIT = ("Radau", "BDF", "LSODA")

#: Machine epsilon, the events' location tolerance (4 eps, as ``solve_ivp``'s).
EPS = float(np.finfo(float).eps)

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
    both about 1e-9 of a power of the paper's run; a sample within ``RATE_STEP`` of a step's
    end differences that step's interpolant a microsecond past it. CVODE's samples take the
    right-hand side's rate instead (see _cvode_piece).

    ``rates``: the states whose rates are kept (``None``: all; the others' are NaN): those
    whose rates the energy books read (:func:`ffdock.collect.rate_states`, 16 of the paper's
    56 states), or in a summary-only run those the summary reads. The dense output is still
    evaluated for the whole state, in one call: the cost of that call is its count of numpy
    operations, not its size, and a second call for the rates' states alone cost more than it
    saved (measured: 85.4 ms a paper run against 84.0 ms, 206 ms against 194 ms for
    ``stiff_grasp``). The samples are written into arrays of the grid's size as they come.
    """

    def __init__(self, grid: np.ndarray, size: int, n_modes: int, rates=None) -> None:
        self.grid, self.next_index, n = grid, 0, grid.size
        self._times = grid.tolist()  # bisect on a list: a tenth of np.searchsorted's call
        self.rates = np.arange(size) if rates is None else np.asarray(rates, dtype=int)
        self.t, self.x = np.empty(n), np.empty((n, size))
        self.dx = np.empty((n, self.rates.size))  # the rates of the states ``rates``
        self.modes = np.empty((n, n_modes), dtype=np.intc)

    def pending(self, t_b: float, last: bool) -> np.ndarray:
        """The samples not yet recorded before ``t_b`` (at it too if ``last``)."""
        k = (bisect_right if last else bisect_left)(self._times, t_b)
        return self.grid[self.next_index : k]

    def add(self, ts: np.ndarray, X: np.ndarray, dX: np.ndarray, mode: np.ndarray) -> None:
        """Record the first ``len(ts)`` pending samples, the states ``X`` at ``ts`` and their
        rates ``dX`` (of every state)."""
        i, n = self.next_index, ts.size
        if n:
            self.t[i : i + n], self.x[i : i + n] = ts, X
            self.dx[i : i + n] = dX[:, self.rates]
            self.modes[i : i + n] = mode
            self.next_index = i + n

    def add_dense(self, ts: np.ndarray, dense, mode: np.ndarray) -> None:
        """Record the samples ``ts`` from a step's dense output ``dense``, rates included
        (of the states ``rates`` only: the same numbers as :meth:`add`'s, fewer operations)."""
        i, n, r = self.next_index, ts.size, self.rates
        y = dense(np.concatenate([ts, ts - RATE_STEP, ts + RATE_STEP])).T  # (3 n, size)
        self.t[i : i + n], self.x[i : i + n] = ts, y[:n]
        self.dx[i : i + n] = (y[2 * n :, r] - y[n : 2 * n, r]) / (2.0 * RATE_STEP)
        self.modes[i : i + n] = mode
        self.next_index = i + n

    def mark(self) -> int:
        """Where the samples stand, for :meth:`rollback`."""
        return self.next_index

    def rollback(self, mark: int) -> None:
        """Drop the samples recorded since ``mark``."""
        self.next_index = mark

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The sample times (N,), states (N, size), their rates (N, size; NaN but for the
        states ``rates``) and modes (N, n_modes)."""
        n = self.next_index
        dx = np.full(self.x[:n].shape, np.nan)
        dx[:, self.rates] = self.dx[:n]
        return self.t[:n], self.x[:n], dx, self.modes[:n]


class _Guards:
    """The guards of a piece in ``mode`` as one vector of event values, zero where each fires.

    A switch's guard ends its mode where it has passed zero by SWITCH_HYSTERESIS
    (falling, direction -1, while the mode is on; rising while it is off); a
    watch's guard is logged where it rises through zero. One call gives every
    event's value (:meth:`ffdock.system.DockingSystem.guard_values`, which reads
    the values the right-hand side at a step's end left).
    """

    def __init__(self, system: DockingSystem, mode: np.ndarray) -> None:
        guards = system.guard_list
        self.system, self.mode = system, mode
        self.index = np.array([g.index for g in guards], dtype=np.intp)
        self.terminal = np.array([g.mode is not None for g in guards])
        self.direction = np.array(
            [1.0 if g.mode is None else (-1.0 if mode[g.mode] else 1.0) for g in guards]
        )
        self.shift = np.where(self.terminal, self.direction * SWITCH_HYSTERESIS, 0.0)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(x)
        return self.system.guard_values(t, x, self.mode)[self.index] - self.shift

    def crossings(self, t: float, x: np.ndarray, g: np.ndarray) -> list[int]:
        """The events that crossed zero, in their directions, between the previous step end
        (their signed values ``g``, ``direction`` times :meth:`__call__`) and ``(t, x)``; ``g``
        takes the values at ``(t, x)``. Compiled where the right-hand side at ``(t, x)`` left
        them (:meth:`ffdock._kernel.DockingKernel.crossings`), the same numbers otherwise."""
        kernel = self.system.kernel
        found = kernel.crossings(t, x, self.mode, self.index, self.direction, self.shift, g)
        if found is None:
            g_new = self.direction * self(t, x)
            found = np.flatnonzero((g <= 0) & (g_new >= 0)).tolist()
            g[:] = g_new
        return found


class _Piece:
    """Where one piece of integration stopped, and why.

    ``status``: ``"end"`` (it reached its stop time), ``"switch"`` (a switch's guard
    crossed zero), ``"budget"`` (``solver.max_nfev`` ran out), ``"runaway"`` (a velocity
    passed :data:`V_RUNAWAY`), ``"singular"`` (an arm reached its singularity margin,
    :class:`ffdock.checks.SingularWatch`) or ``"failed"`` (the solver's ``message``).
    ``fired``: per guard, the times its event fired in the piece.
    """

    __slots__ = ("fired", "h_next", "message", "status", "t", "x")

    def __init__(self, t, x, status, fired, message="", h_next=None):
        self.t, self.x, self.status, self.fired, self.message = t, x, status, fired, message
        self.h_next = h_next  # the step the solver would have taken next (s), None: unknown


def _root(guards, dense, i, t_a, t_b) -> float:
    """Where event ``i`` crosses zero in ``[t_a, t_b]`` on the dense output ``dense``."""
    return brentq(lambda s: guards(s, dense(s))[i], t_a, t_b, xtol=4 * EPS, rtol=4 * EPS)


def _step_roots(guards, dense, crossed, g_old, t_a, t_b) -> list[tuple[float, int]]:
    """The events of a step ``[t_a, t_b]`` whose ``crossed`` changed sign there, as
    ``(root, event)`` in time order, up to the first terminal one.

    A terminal event ends the step at its root, so an event whose value was at most zero at
    ``t_a`` (``g_old``, signed) and is at least zero at that root crossed before it, even if it
    crossed back by ``t_b`` (two zeros in the step, invisible in the signs at its ends): it is
    located in ``[t_a, root]`` too, and the earliest terminal root of all ends the step. CVODE
    does the same, testing every event at each point where it locates a root.
    """
    roots = {i: _root(guards, dense, i, t_a, t_b) for i in crossed}
    while True:
        t_end = min((r for i, r in roots.items() if guards.terminal[i]), default=None)
        if t_end is None:
            break
        value = guards.direction * guards(t_end, dense(t_end))
        late = [i for i in np.flatnonzero((g_old <= 0) & (value >= 0)) if i not in roots]
        if not late:
            break
        roots.update((i, _root(guards, dense, i, t_a, t_end)) for i in late)
    return sorted((r, i) for i, r in roots.items())


def _margin_root(watch, dense, t_a, t_b) -> float:
    """Where the singularity margin ``watch`` reaches zero in ``[t_a, t_b]`` on ``dense``."""
    return brentq(lambda s: watch(dense(s)), t_a, t_b, xtol=4 * EPS, rtol=4 * EPS)


def _scipy_piece(
    system, rhs, guards, t, t_stop, x, sv, rec, last, progress, reached, first_step=None,
    watch=None,
) -> _Piece:  # fmt: skip
    """Integrate one piece with one of scipy's methods, stepping its solver here.

    After every accepted step: the budget and the runaway are checked, the guards'
    events are found by their sign changes between the step's ends (in their
    directions) and located on the step's dense output as ``solve_ivp`` does (Brent's
    method to 4 eps), the samples inside the step are read from the same dense output
    (built only for a step that holds a sample or an event), and ``progress`` is called.
    ``reached[0]`` is the last step's end, where a failure of the next step is reported.
    ``watch``: the arms' singularity margin (:class:`ffdock.checks.SingularWatch`), or
    None; a step that ends with it at or below zero stops the piece where it reaches zero
    (Brent's method on the dense output), status ``"singular"``, unless a switch comes first.
    ``first_step``: the solver's first step (s), the step the previous piece's solver would
    have taken next (see simulate); None: the solver's own choice.
    """
    solvers = {"DOP853": DOP853, "RK45": RK45, "RK23": RK23, "Radau": Radau, "BDF": BDF}
    solvers["LSODA"] = LSODA
    options = {"rtol": sv.rtol, "atol": sv.atol}
    if first_step is not None and sv.method != "LSODA":
        options["first_step"] = min(first_step, t_stop - t)
    if sv.method in _IMPLICIT:
        options["jac"] = partial(system.jacobian, mode=guards.mode)
    solver = solvers[sv.method](rhs, t, x, t_stop, **options)
    if sv.method not in _IMPLICIT:
        # The explicit methods evaluate on arrays they made (C-contiguous), and the rhs returns
        # a new float array: scipy's wrappers around it (its nfev count, ``np.asarray``) and
        # the contiguity check would only add calls to every stage. The same numbers, from
        # a compiled callable (no Python frame between the solver and the kernel).
        solver.fun = system.rhs_in(guards.mode)
    speed = system.kernel.speed  # the robot's largest velocity in a state
    fired = [[] for _ in system.guard_list]
    g = guards.direction * guards(t, x)  # each event's value, signed to fire rising through zero
    g_old = g.copy()  # the values at the step's start
    while True:
        message = solver.step()
        if solver.status == "failed":
            return _Piece(solver.t, solver.y.copy(), "failed", fired, message)
        t_old, t_new, y_new = solver.t_old, solver.t, solver.y
        g_old[:] = g
        crossed = guards.crossings(t_new, y_new, g)  # in each event's direction
        dense, status, t_end = None, "end" if solver.status == "finished" else "", t_new
        if crossed:
            dense = solver.dense_output()
            roots = _step_roots(guards, dense, crossed, g_old, t_old, t_new)
            for root, i in roots:
                if status == "switch" and root > t_end:
                    break
                fired[i].append(root)
                if guards.terminal[i] and status != "switch":
                    status, t_end = "switch", root
        if watch and watch(y_new) <= 0.0:  # where the margin reaches zero, unless a switch is first
            # (it is positive where the piece began: the run ends where it first is not)
            dense = solver.dense_output() if dense is None else dense
            root = _margin_root(watch, dense, t_old, t_new)
            if not (status == "switch" and t_end <= root):
                status, t_end = "singular", root
        ts = rec.pending(t_end, last and status == "end")
        if ts.size:
            dense = solver.dense_output() if dense is None else dense
            rec.add_dense(ts, dense, guards.mode)
        reached[0] = t_end
        if progress is not None:
            progress(t_end)
        if not status and system.nfev > sv.max_nfev:
            status = "budget"
        elif not status and speed(y_new) > V_RUNAWAY:
            status = "runaway"
        if status:
            x_end = dense(t_end) if status in ("switch", "singular") else y_new.copy()
            return _Piece(t_end, x_end, status, fired, h_next=getattr(solver, "h_abs", None))


def _cvode(method: str):
    """scikit-sundae's CVODE class, or the one-line error that says how to install it."""
    try:
        from sksundae.cvode import CVODE
    except ImportError:
        raise InputError(
            "solver.method",
            f"{method!r} needs scikit-sundae, which is not installed",
            "expected `pip install 'ffdock[sundials]'` or one of scipy's methods",
        ) from None
    return CVODE


def _cvode_piece(system, guards, t, t_stop, x, sv, rec, last, progress, watch=None) -> _Piece:
    """Integrate one piece with SUNDIALS' CVODE (scikit-sundae), in one call.

    CVODE steps, interpolates the samples and locates the events in compiled code; it
    calls back for the right-hand side, the Jacobian (Newton's iteration) and, once per
    step and while it locates a root, one vector of event values: the guards', then
    the runaway (``V_RUNAWAY`` less the largest speed), the budget
    (``solver.max_nfev`` less the evaluations so far, plus one half) and the arms'
    singularity margin (``watch``, :class:`ffdock.checks.SingularWatch`; 1 where None). A
    budget that runs out inside a step stops the piece near that step's start, with all
    before it.
    The samples' rates are the right-hand side at them (CVODE gives no dense output to
    difference), one evaluation per sample, not counted in ``nfev``.
    """
    CVODE = _cvode(sv.method)
    mode, n_g = guards.mode, guards.index.size
    speed = system.kernel.speed  # the robot's largest velocity in a state
    reached = [t]

    fun = system.rhs_in(mode)  # compiled, as the explicit methods' (_scipy_piece)

    def rhsfn(s, y, dy):
        dy[:] = fun(s, y)

    def jacfn(s, y, _dy, out):
        out[:, :] = system.jacobian(s, y, mode)

    def eventsfn(s, y, out):
        out[:n_g] = guards(s, y)
        out[n_g] = V_RUNAWAY - speed(y)
        out[n_g + 1] = sv.max_nfev - system.nfev + 0.5
        out[n_g + 2] = watch(y) if watch else 1.0
        if progress is not None and s > reached[0]:
            reached[0] = s
            progress(s)

    eventsfn.terminal = [*(bool(b) for b in guards.terminal), True, True, True]
    eventsfn.direction = [*(int(d) for d in guards.direction), -1, -1, -1]

    def record(times, states):  # CVODE interpolates no rates: the rhs's, not counted
        nfev, states = system.nfev, np.array(states).reshape(len(times), system.size)
        rates = [system.rhs(float(s), y, mode) for s, y in zip(times, states, strict=True)]
        system.nfev = nfev
        rec.add(times, states, np.array(rates).reshape(states.shape), mode)

    ts = rec.pending(t_stop, last)
    if ts.size and ts[0] <= t:
        record(ts[:1], x[None])
        ts = ts[1:]
    inner = ts[ts < t_stop]
    tspan = np.concatenate([[t], inner, [t_stop]])
    solver = CVODE(
        rhsfn, method=CVODE_METHODS[sv.method], rtol=sv.rtol, atol=sv.atol, jacfn=jacfn,
        eventsfn=eventsfn, num_events=n_g + 3, max_num_steps=2**31 - 1,
    )  # fmt: skip
    sol = solver.solve(tspan, x)
    fired = [[] for _ in system.guard_list]
    status, t_end, x_end = "end", float(sol.t[-1]), np.array(sol.y[-1])
    if sol.t_events is not None:
        for row, te in zip(sol.i_events, sol.t_events, strict=True):
            for i in np.flatnonzero(row[:n_g]):
                fired[i].append(float(te))
    if sol.status < 0:
        status = "failed"
    elif sol.status == 2:  # CV_ROOT_RETURN: a terminal event stopped it at sol.t[-1]
        row = sol.i_events[-1]
        status = (
            "budget" if row[n_g + 1] else "runaway" if row[n_g] else
            "singular" if row[n_g + 2] else "switch"
        )  # fmt: skip
    n_out = sol.t.size - 1 - (status != "end")  # rows that are samples, after the start
    samples = sol.y[1 : 1 + n_out]
    at_stop = status == "end" and last and ts.size and ts[-1] >= t_stop  # a sample at t_stop
    if not inner.size:  # over a span of two times CVODE returns its own steps: none a sample
        samples = sol.y[-1:] if at_stop else sol.y[:0]
    elif status == "end" and not at_stop:
        samples = samples[: inner.size]
    record(tspan[1 : 1 + len(samples)], samples)
    if progress is not None:
        progress(t_end)
    return _Piece(t_end, x_end, status, fired, sol.message)


def _contiguous_rhs(rhs, t, x, mode):
    """``rhs(t, x, mode)`` on a C-contiguous ``x``: scipy's implicit methods pass views."""
    return rhs(t, np.ascontiguousarray(x), mode)


def _switch(system, piece, guards, mode, x_new, switched_at, engaged, events) -> np.ndarray:
    """The modes after a piece that a switch stopped; applies the switches' resets to ``x_new``.

    A switch fires where the piece stopped if the solver found it there, or if its
    guard is past zero there to round-off (it crosses with the event that stopped the
    piece, e.g. both arms reaching F_lim together: the solver reports events only up to
    the first terminal one). They toggle together (:func:`_toggle`).
    """
    t_new = piece.t
    values = system.guard_values(t_new, x_new, mode)
    due = [
        i
        for i, g in enumerate(system.guard_list)
        if g.mode is not None
        and (
            (piece.fired[i] and piece.fired[i][-1] == t_new)
            or (values[g.index] - guards.direction[i] * SWITCH_HYSTERESIS) * guards.direction[i]
            > -_SIMULTANEOUS
        )
    ]
    return _toggle(system, t_new, due, mode, x_new, switched_at, engaged, events)


def _toggle(system, t_new, due, mode, x_new, switched_at, engaged, events) -> np.ndarray:
    """The modes after the switches ``due`` (indices in ``system.guard_list``) toggle together
    at ``t_new``; applies their resets to ``x_new`` and logs their events.

    A mode switched at that instant already (by a switch before it, or cleared by one) does not
    switch back. The jumps of stored energy the switches make are booked in ``x_new``.
    """
    names = system.robot.tips
    before, x_before, mode = mode, x_new.copy(), mode.copy()
    for i in due:
        g = system.guard_list[i]
        if switched_at.get(g.mode) == t_new:
            continue
        switched_at[g.mode] = t_new
        mode[g.mode] = on = 1 - mode[g.mode]
        if g.engages and on:
            engaged[g.arm] = True
        if not on:
            x_new[list(g.reset)] = 0.0
        made = g.arm is not None and engaged[g.arm]
        kind = g.on if on else (g.off_engaged or g.off if made else g.off)
        v_n = system.normal_velocity(t_new, x_before, before, g)
        events.append(Event(t_new, kind, "" if g.arm is None else names[g.arm], v_n))
        _clear_and_set(system, g, on, t_new, x_before, before, x_new, mode, switched_at, events)
    if not np.array_equal(mode, before):
        system.book_jumps(t_new, x_before, before, x_new, mode, "switch")
    return mode


def _clear_and_set(system, g, on, t, x_before, before, x_new, mode, switched_at, events):
    """What a switch does besides its own mode: turning off, the modes it clears (their
    ``off`` events, if they were on) and the states it releases; turning on, the states it
    sets (:meth:`ffdock.system.DockingSystem.assign`)."""
    if not on:
        for m in g.clears:
            switched_at[m] = t
            if mode[m]:
                mode[m] = 0
                off = [h.off for h in system.guard_list if h.mode == m]
                events.append(Event(t, off[0], system.robot.tips[g.arm]))
    system.assign(t, x_before, before, x_new, g, on=on)


def _settle(system, t, x, mode, switched_at, engaged, events) -> tuple[np.ndarray, str]:
    """The modes a piece starts in at ``t``, and ``""``; or the chattering that leaves none.

    The guards are evaluated at ``(t, x)`` in ``mode``; every switch already past its zero
    there, by more than :data:`~ffdock.hybrid.SWITCH_HYSTERESIS` in the direction that
    toggles its mode, toggles at ``t``, all of them together (:func:`_toggle`, its event
    logged at ``t``, its resets applied to ``x``); then the guards are evaluated again in the
    new modes, until none is past. A mode toggles at most once at one instant. A switch whose
    mode has toggled at ``t`` already and whose guard is past its zero by round-off
    (``_SIMULTANEOUS``) sits on that zero (a guard that changes with its mode, e.g. the
    wheel's, starts the new mode on the threshold it crossed), and waits for the solver; past
    by more, it would undo that toggle, its guard past its zero in both modes: the instant
    does not settle and the second value is the reason (the run fails there). Each round
    toggles a mode not yet toggled at ``t``, so an instant settles, or is found not to,
    within one round more than there are modes.
    """
    while True:
        values = system.guard_values(t, np.array(x), mode)  # a copy: evaluated afresh
        past = []
        for i, g in enumerate(system.guard_list):
            if g.mode is None:
                continue
            beyond = (-1.0 if mode[g.mode] else 1.0) * values[g.index] - SWITCH_HYSTERESIS
            if switched_at.get(g.mode) != t and beyond > 0.0:
                past.append(i)
            elif beyond > _SIMULTANEOUS:
                kind = g.off if mode[g.mode] else g.on
                part = "" if g.arm is None else f" on {system.robot.tips[g.arm]}"
                return mode, (
                    f"the modes chatter: {kind}{part} would undo a switch made at that "
                    "instant (its guard is past its zero in both modes)"
                )
        if not past:
            return mode, ""
        mode = _toggle(system, t, past, mode, x, switched_at, engaged, events)


def simulate(scenario: Scenario, *, progress=None, summary_only: bool = False, parts=()) -> Result:
    """Run the grasp and docking manoeuvre of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    progress : callable, optional
        Called as ``progress(t)`` with the simulated time reached (s) at the end of every
        solver step and of every piece.
    summary_only : bool
        Keep only what :meth:`Result.summary <ffdock.result.Result.summary>` reads (a
        sweep's runs): of the powers that are the rates of integrated books, only those
        :data:`ffdock.columns.SUMMARY_POWERS` names (the actuators', for the summary's peak
        power); the others are left out of :attr:`Result.power
        <ffdock.result.Result.power>`. The states, the series, the energy books and so the
        summary are the same numbers as a full run's. Everything else a run computes, the
        summary reads too (every sample's forces, tips, momentum and stored energies), so
        today such a run costs what a full one does, to within noise.
    parts : sequence of ffdock.parts.PythonPart, optional
        Parts of the user's own, assembled with the scenario's
        (:class:`~ffdock.system.DockingSystem`).

    Returns
    -------
    Result
        Sampled every ``scenario.solver.sample_dt`` from 0 to ``t_end + hold``.

    Raises
    ------
    InputError
        A reference lies beyond an arm's reach (:func:`ffdock.checks.check_reach`), or an
        arm starts within its singularity margin; nothing has run.
    SimulationError
        The solver failed, the step size collapsed (``solver.max_nfev``), the
        state diverged, an arm came within its singularity margin
        (:data:`ffdock.checks.SINGULAR_MARGIN_DEG`), or the modes chattered. Its ``partial`` attribute is the
        :class:`~ffdock.result.Result` computed up to ``t`` (``status == "failed"``).
    SimulationInterrupted
        Ctrl-C (KeyboardInterrupt) during the integration; ``partial`` holds the
        pieces completed before it.
    """
    t_start = time.perf_counter()
    sv, tr = scenario.solver, scenario.trajectory
    if sv.method in CVODE_METHODS:
        _cvode(sv.method)  # before anything runs
    system = DockingSystem(scenario, parts=parts)
    check_reach(system)
    note_grasp(system)
    noted = soft_gripper_before(system)
    print_notes(noted)
    watch = SingularWatch(system)
    n_samples = int(round(tr.t_final / sv.sample_dt))
    grid = np.linspace(0.0, n_samples * sv.sample_dt, n_samples + 1)
    for t_b in tr.phase_ends:  # a sample a rounding off a phase's end is taken at that end
        grid[np.abs(grid - t_b) <= 1e-12] = t_b
    rates = rate_states(system, summary_only)
    rec = _Recorder(grid[grid <= tr.t_final + 1e-12], system.size, system.n_modes, rates)
    x = system.initial_state()
    watch.check_initial(x)
    mode = system.initial_mode(x)
    t = 0.0
    events: list[Event] = []
    engaged = [False] * system.n_arms
    switched_at: dict[int, float] = {}  # when each mode last switched
    nfev = n_pieces = 0
    names = system.robot.tips
    h_next = None  # each piece's first step: where the previous piece's solver stood

    def result(status, message="", t_fail=None):
        t_s, X, dX, modes = rec.samples()
        samples = system.samples(t_s, X, modes)
        out = collect(
            system, t_s, X, dX, modes, rates=rates, events=tuple(sorted(events, key=lambda e: e.t)),
            status=status, message=message, t_fail=t_fail, nfev=nfev, n_pieces=n_pieces,
            wall_time_s=time.perf_counter() - t_start, samples=samples,
        )  # fmt: skip
        seen = run_warnings(system, out, samples["joints"])
        print_notes(seen)
        return dataclasses.replace(out, warnings=(*noted, *seen))

    def fail(t_fail, reason):
        # A law written in Python (ffdock.pycontact) that raised stopped the run: say so.
        laws = (getattr(block, "law", None) for block in system.blocks)
        cause = next((e for e in (getattr(law, "error", None) for law in laws) if e), None)
        if cause is not None:
            reason = f"the contact law raised {type(cause).__name__}: {cause}"
        raise SimulationError(t_fail, reason, result("failed", reason, t_fail)) from cause

    @contextmanager
    def evaluating(t_at, reached=None):
        """A right-hand side that cannot be evaluated fails the run at ``t_at``, or at the
        last step end a piece recorded in ``reached[0]`` (its samples are kept)."""
        try:
            yield
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            t_fail = t_at if reached is None else reached[0]
            fail(t_fail, f"the right-hand side could not be evaluated ({exc})")

    # Ctrl-C anywhere in the loop (the solver, an event, the progress callback) keeps the
    # pieces completed before it.
    mark = rec.mark()
    try:
        ends = tr.phase_ends
        for phase, t_stop in enumerate(ends):
            before, mode = mode, mode.copy()
            mode[0] = phase
            if phase:
                h_next = None  # the reference jumps: the solver chooses its first step afresh
                events.append(Event(t, f"phase_{PHASES[phase]}", ""))
                if phase == 1:
                    system.enter_phase(x)
                with evaluating(t):
                    system.book_jumps(t, x.copy(), before, x, mode, "phase")
            breaks = [b for b in getattr(scenario.path, "breaks", ()) if b < t_stop]
            while t < t_stop:
                t_piece = min((b for b in breaks if b > t), default=t_stop)
                if t in breaks:
                    h_next = None  # the reference's acceleration jumps: a first step afresh
                if n_pieces >= sv.max_events:
                    fail(t, f"more than {sv.max_events} solver events (modes chattering)")
                reached, mark = [t], rec.mark()
                x = system.recentred(x)
                with evaluating(t):  # a switch past its zero here toggles before the piece
                    mode, chatter = _settle(system, t, x, mode, switched_at, engaged, events)
                if chatter:
                    fail(t, chatter)
                guards = _Guards(system, mode)
                # the sample at t0 is the docking phase's; the one at t_end too, with or
                # without a hold after it (a hold leaves the docking phase's samples as they were)
                last = phase >= 1
                with (
                    evaluating(t, reached),
                    np.errstate(over="raise", invalid="raise", divide="raise"),
                ):
                    if sv.method in CVODE_METHODS:
                        piece = _cvode_piece(
                            system, guards, t, t_piece, x, sv, rec, last, progress, watch
                        )
                    else:
                        rhs = partial(_contiguous_rhs, system.rhs, mode=mode)
                        piece = _scipy_piece(
                            system, rhs, guards, t, t_piece, x, sv, rec, last, progress, reached,
                            first_step=h_next, watch=watch,
                        )  # fmt: skip
                        h_next = piece.h_next
                n_pieces += 1
                nfev = system.nfev
                t_new, x_new = piece.t, piece.x
                if piece.status == "failed":
                    fail(t_new, f"solver failed: {piece.message}")
                if not np.all(np.isfinite(x_new)):
                    fail(t_new, "the state became non-finite")
                for g, fired in zip(system.guard_list, piece.fired, strict=True):
                    if g.mode is None:
                        arm = "" if g.arm is None else names[g.arm]
                        events.extend(Event(te, g.on, arm) for te in fired)
                if piece.status == "singular":
                    fail(t_new, watch.reason(x_new))
                if piece.status == "runaway":
                    fail(t_new, f"the state diverged (a velocity exceeded {V_RUNAWAY:g})")
                if piece.status == "budget":
                    fail(
                        t_new,
                        f"step size collapsed: {sv.max_nfev} right-hand-side evaluations "
                        f"reached only t = {t_new:.6g} s (the gains make the system too "
                        f'stiff for {sv.method}; try solver.method = "Radau" or softer gains)',
                    )
                if piece.status == "switch":
                    with evaluating(t_new):  # the switches' energy jumps need the new rhs
                        mode = _switch(
                            system, piece, guards, mode, x_new, switched_at, engaged, events
                        )
                t, x = t_new, x_new
    except KeyboardInterrupt:  # the run ends where the piece under way began
        rec.rollback(mark)
        reason = "interrupted by the user"
        raise SimulationInterrupted(t, reason, result("failed", reason, t)) from None
    return result("ok")
