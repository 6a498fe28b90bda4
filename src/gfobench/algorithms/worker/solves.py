"""Timed solves in one algorithm's worker process, under a hard limit.

A timed solve (``measure``: the garbage collector paused), the grid's request of one
problem at one setting (``GridTask``: ``warmup`` unrecorded solves, then one timed solve
per repetition, each sent as soon as it is measured, ``Result``, the next timed only once
the parent has checked it, ``Next``), and the parent's side (``SolveWorker``): every
repetition gets its result, whatever happens to the worker.

In the worker every timed solve runs under its alarm: a solve still running at
``1.2 T + 5 ms`` (T the setting's time limit) ends the worker at once, and the parent
records a ``time_limit`` result saying it was stopped there.  Behind the alarm, the parent
waits for each result at most ``HardLimits.hard(setting)`` (the first of a request: also
the warm-ups and ``setup_s`` for the off-line setup).  On overrun the worker is killed
(SIGKILL): that repetition is a ``time_limit`` result, the request's remaining ones
``time_limit`` "not run", and the next request starts a fresh worker.  A worker that dies
gives ``crashed`` results with its exit code.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Generator, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from gfobench.algorithms import alarm
from gfobench.algorithms.arguments import Setting
from gfobench.algorithms.base import Solver, SolveResult, Status
from gfobench.algorithms.worker.messages import Lost, Next, Result
from gfobench.algorithms.worker.process import STARTUP_S, Factory, WorkerProcess, WorkerSpec
from gfobench.problems.paper import example1
from gfobench.problems.problem import GraspProblem

HARD_FLOOR_S = 10.0  # s: no solve is killed sooner (a loaded machine, a GC pause)
HARD_FACTOR = 5.0  # the hard limit in units of the setting's time limit, above the floor
SETUP_S = 60.0  # s more for the first result of a request: warm-up and off-line setup


@contextmanager
def gc_paused() -> Iterator[None]:
    """The cyclic garbage collector off while a step is timed (as ``timeit`` does): a full
    collection of the run's growing heap costs ~150 ms and would land on a random step."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def measure(solver: Solver, problem: GraspProblem, setting: Setting, *,
            start=None) -> SolveResult:
    """One timed solve; an exception (which the harness should already catch) becomes a
    ``failed`` SolveResult."""
    try:
        with gc_paused():
            return solver.solve(problem, start=start, tol=setting.tol,
                                max_iter=setting.max_iter, time_limit=setting.time_limit)
    except Exception as exc:
        return SolveResult(solver.name, Status.FAILED, None,
                           message=f"{type(exc).__name__}: {exc}")


def only(solvers: dict[str, Solver]) -> Solver:
    """The solver of an algorithm's worker (it builds one)."""
    (solver,) = solvers.values()
    return solver


@dataclass(frozen=True)
class GridTask:
    """Time ``reps`` solves of ``problem`` at ``setting`` after ``warmup`` unrecorded ones."""

    problem: GraspProblem
    setting: Setting
    warmup: int
    reps: tuple[int, ...]

    def serve(self, conn: Connection, solvers: dict[str, Solver]) -> None:
        solver = only(solvers)
        self.problem.prepare()  # grasp data off the clock
        with alarm.paused():  # a warm-up absorbs first-call costs: the hard limit bounds it
            for _ in range(self.warmup):
                measure(solver, self.problem, self.setting)
        for i, r in enumerate(self.reps):
            if i:
                conn.recv()  # Next: the parent has checked the last result
            conn.send(Result(r, measure(solver, self.problem, self.setting)))


@dataclass(frozen=True)
class HardLimits:
    """When the parent gives up on a worker (module constants; tests pass small ones)."""

    floor_s: float = HARD_FLOOR_S
    factor: float = HARD_FACTOR
    setup_s: float = SETUP_S
    startup_s: float = STARTUP_S
    stop_late: bool = True  # the workers' alarm at 1.2 T + 5 ms (tests of the kill: off)

    def hard(self, setting: Setting) -> float:
        """Seconds one timed solve may take before its worker is killed."""
        return max(self.floor_s, self.factor * setting.time_limit)

    def first(self, setting: Setting, warmup: int) -> float:
        """Seconds the first result of a request may take: warm-up solves and setup too."""
        return self.setup_s + (warmup + 1) * self.hard(setting)


def aborted(name: str, status: Status, message: str, solve_s: float = math.nan
            ) -> SolveResult:
    """The result of a solve that did not run, or did not come back."""
    return SolveResult(name, status, None, message=message, solve_s=solve_s)


class SolveWorker:
    """One algorithm's worker process (``algorithm``, registered; ``name``: its name in the
    rows), warmed up on Example 1, restarted after a kill or a crash."""

    def __init__(self, name: str, factory: Factory, limits: HardLimits | None = None,
                 warm: bool = True, algorithm: str | None = None) -> None:
        self.name, self.limits = name, limits or HardLimits()
        spec = WorkerSpec((algorithm or name,), factory, (example1(),), 1.0,
                          self.limits.stop_late)
        self.proc = WorkerProcess(spec, name, warm, self.limits.startup_s)

    @property
    def process(self) -> Any:
        return self.proc.process

    @property
    def restarts(self) -> int:
        return self.proc.restarts

    def results(self, problem: GraspProblem, setting: Setting, warmup: int,
                reps: Sequence[int]) -> Iterator[tuple[int, SolveResult]]:
        """(repetition, result) for every repetition in ``reps``, in order, whatever
        happens to the worker.  A repetition stopped by the alarm is a ``time_limit``
        result; the next ones run in a fresh worker (warmed up again)."""
        pending = list(reps)
        while pending:
            why = self.proc.ensure_ready()
            if why:
                for r in pending:
                    yield r, aborted(self.name, Status.CRASHED, f"not run: {why}")
                return
            stopped = yield from self._request(problem, setting, warmup, pending)
            pending = pending[pending.index(stopped) + 1:] if stopped is not None else []

    def _request(self, problem: GraspProblem, setting: Setting, warmup: int,
                 reps: list[int]) -> Generator[tuple[int, SolveResult], None, int | None]:
        """One request to a ready worker; returns the repetition its alarm stopped (the
        worker is gone, the rest is still to run), else None (all given, or not run)."""
        self.proc.send(GridTask(problem, setting, warmup, tuple(reps)))
        self.proc.busy = True
        limit = self.limits.first(setting, warmup)
        for i, r in enumerate(reps):
            if i:
                self.proc.send(Next())
            reply = self.proc.receive(limit, setting.time_limit)
            if isinstance(reply, Lost):
                yield r, reply.result(self.name, f" during repetition {r}")
                if reply.stopped:
                    return r
                why = (f"repetition {r} was killed" if reply.killed
                       else f"the worker died in repetition {r}")
                for rest in reps[i + 1:]:
                    yield rest, aborted(self.name, reply.status, f"not run: {why}")
                return None
            if i == len(reps) - 1:
                self.proc.busy = False
            yield r, reply.result  # type: ignore[union-attr]
            limit = self.limits.hard(setting)
        return None

    def stop(self) -> None:
        self.proc.stop()

    def kill(self) -> None:
        self.proc.kill()
