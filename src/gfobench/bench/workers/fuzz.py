"""The fuzz run: grasps solved in worker processes under a watchdog, every solve judged.

A task is one grasp (seed, index) and a list of algorithms.  Its worker regenerates the
grasp (``fuzz_grasp``, or the wide fuzz's ``wide_grasp``), computes the reference once,
then solves and judges it with every algorithm in turn, telling the parent before each
phase starts.  A phase that overruns its hard limit (``kill_after`` for a solve,
``reference_kill_after`` for the reference) gets its worker killed and restarted: the
solve is recorded as ``hang`` (a died worker: ``crashed``),
the reference as "no reference", and the grasp's remaining algorithms go to the next free
worker.  So a foreign solver hanging inside one call costs at most ``kill_after`` seconds
and never a row.  With ``stop_late`` (the default) each worker also runs its solves under
the alarm of algorithms/alarm.py (the one worker, algorithms/worker/process.py): a solve still
running at ``1.2 T + 5 ms`` ends the worker at once and is recorded as ``stopped`` (the
contract of issue 10: every solve returns in time or is stopped), the watchdog staying
behind it for the rest.

Workers import every solver, limit every BLAS/OpenMP pool to one thread
(``gfobench.threads.limit_threads``, after the solvers and their libraries are loaded) and
warm every solver up (numba caches, cvxpy problems) before they take a task, so a first
solve is not taken for a hang.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np

from gfobench.algorithms import alarm
from gfobench.algorithms.worker.messages import Begin, Done, Ready, Reference, Row
from gfobench.algorithms.worker.process import STARTUP_S, WorkerProcess, WorkerSpec, make_solver
from gfobench.problems.contact import Contact
from gfobench.problems.fuzz_wide import GENERATORS, grasp_of
from gfobench.problems.paper import example1
from gfobench.problems.problem import GraspProblem
from gfobench.reliability.judge import (
    ReferenceInfo,
    failure_row,
    grasp_fields,
    judge,
    reference_fields,
    reference_info,
)

KILL_AFTER = 20.0  # s: a solve still running then is killed (a hang)
REFERENCE_KILL_AFTER = 120.0  # s: the same for the reference
MAX_RESTARTS = 200  # more restarts than this (plus one per 10 grasps) end the run

Task = tuple[int, tuple[str, ...], ReferenceInfo | None]  # index, algorithms, reference


@lru_cache(maxsize=8)
def _grasp(seed: int, index: int, generator: str = "classic") -> tuple[str, GraspProblem]:
    return grasp_of(seed, index, generator)


def solve_and_judge(problem: GraspProblem, solver: Any, ref: ReferenceInfo,
                    time_limit: float | None) -> dict[str, Any]:
    """Solve with ``solver`` (a Solver instance) and judge the result."""
    t0 = time.perf_counter()
    try:
        result = solver.solve(problem, time_limit=time_limit)
    except Exception as exc:  # Solver.solve promises never to raise: that is tested here
        return failure_row("exception", f"{type(exc).__name__}: {exc}",
                           time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    try:
        return judge(problem, result, ref, wall)
    except Exception as exc:  # a fault of the judge, not of the solver
        return {"status": str(result.status.value), "wall_s": wall, "verdict": "judge error",
                "message": f"{type(exc).__name__}: {exc}"[:300], "hang": False}


def warm_up_problems() -> list[GraspProblem]:
    """Example 1 and a one-contact grasp (a finger pushing: n = 1 is a kernel signature
    of its own, compiled on first use), solved once by a worker before its first task."""
    push = GraspProblem((Contact.create([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], "FPC"),),
                        np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), None, "example-push")
    return [example1(), push]


@dataclass(frozen=True)
class FuzzTask:
    """A fuzz grasp (seed, index, generator) to solve and judge with ``algorithms``; its
    reference is computed first unless given (a requeued grasp's)."""

    seed: int
    generator: str
    time_limit: float | None
    index: int
    algorithms: tuple[str, ...]
    ref: ReferenceInfo | None

    def serve(self, conn: Connection, solvers: dict[str, Any]) -> None:
        category, problem = _grasp(self.seed, self.index, self.generator)
        base = grasp_fields(self.index, category, problem) | {
            "seed": self.seed, "time_limit": self.time_limit}
        ref = self.ref
        if ref is None:
            conn.send(Begin("reference"))
            with alarm.paused():  # the reference has its own watchdog limit
                ref = reference_info(problem)
            conn.send(Reference(ref))
        for a in self.algorithms:
            conn.send(Begin(a))
            row = solve_and_judge(problem, solvers[a], ref, self.time_limit)
            conn.send(Row(base | {"algorithm": a} | reference_fields(ref) | row))
        conn.send(Done())


@dataclass
class _Slot:
    """One worker process and the task it runs."""

    proc: WorkerProcess
    task: Task | None = None
    phase: str = ""
    phase_start: float = 0.0
    ref: ReferenceInfo | None = None
    done_algs: list[str] = field(default_factory=list)


class FuzzPool:
    """Worker processes under a watchdog; ``run`` yields the rows of every solve."""

    def __init__(self, seed: int, algorithms: Sequence[str], time_limit: float | None,
                 workers: int, kill_after: float = KILL_AFTER,
                 reference_kill_after: float = REFERENCE_KILL_AFTER,
                 factory: Callable[[str], Any] = make_solver, stop_late: bool = True,
                 generator: str = "classic") -> None:
        """``factory(name)`` builds a solver in a worker (a module-level function: it is
        pickled by name); the default builds the registered algorithm.  ``stop_late``: the
        workers' alarm stops a solve at ``1.2 T + 5 ms`` (module docstring); ``generator``:
        the grasps of ``problems.fuzz_wide.grasp_of`` ("classic" or "wide")."""
        self.seed, self.algorithms, self.time_limit = seed, tuple(algorithms), time_limit
        if generator not in GENERATORS:
            raise ValueError(f"generator: unknown {generator!r} (one of {GENERATORS})")
        self.factory, self.stop_late, self.generator = factory, stop_late, generator
        self.kill_after, self.reference_kill_after = kill_after, reference_kill_after
        spec = WorkerSpec(self.algorithms, factory, tuple(warm_up_problems()), time_limit,
                          stop_late)
        self.slots = [_Slot(WorkerProcess(spec, f"fuzz-{i}"))
                      for i in range(max(1, workers))]
        self.restarts = 0
        self.stops = 0  # restarts after an alarm's stop (not counted towards max_restarts)
        self.completed = 0  # grasps with every algorithm's row
        self.max_restarts = MAX_RESTARTS

    def _start(self, slot: _Slot) -> None:
        slot.proc.start()
        slot.task = None

    def _kill(self, slot: _Slot, counted: bool = True) -> None:
        """Kill (if alive) and restart the slot's worker; ``counted``: a restart towards
        ``max_restarts`` (an alarm's stop is the contract at work, not a dying worker)."""
        slot.proc.kill()
        self.restarts += 1
        self.stops += not counted
        if self.restarts - self.stops > self.max_restarts:
            raise RuntimeError(f"{self.restarts} worker restarts: the workers keep dying")
        self._start(slot)

    def _abort(self, slot: _Slot, status: str, pending: deque) -> list[dict[str, Any]]:
        """The slot's phase never finished: its row (or reference), the rest requeued."""
        assert slot.task is not None
        index, algs, _ = slot.task
        elapsed = time.monotonic() - slot.phase_start
        message = f"{status}: no answer after {elapsed:.1f} s"
        if status == "stopped":
            assert self.time_limit is not None
            message = alarm.stop_message(self.time_limit)
        rows: list[dict[str, Any]] = []
        ref = slot.ref
        rest = [a for a in algs if a not in slot.done_algs]
        phase = slot.phase or ("reference" if ref is None else rest[0])
        if phase == "reference":
            ref = ReferenceInfo("no reference", None, f"reference {status} after "
                                f"{elapsed:.1f} s", elapsed)
        else:
            assert ref is not None  # an algorithm runs only once its reference is known
            category, problem = _grasp(self.seed, index, self.generator)
            rows.append(grasp_fields(index, category, problem)
                        | {"seed": self.seed, "time_limit": self.time_limit,
                           "algorithm": phase} | reference_fields(ref)
                        | failure_row(status, message, elapsed))
            rest = [a for a in rest if a != phase]
        if rest:
            pending.appendleft((index, tuple(rest), ref))
        else:
            self.completed += 1
        self._kill(slot, counted=status != "stopped")
        return rows

    def _receive(self, slot: _Slot, pending: deque) -> list[dict[str, Any]]:
        try:
            msg = slot.proc.conn.recv()  # type: ignore[union-attr]
        except (EOFError, OSError):
            if slot.task is None:
                self._kill(slot)
                return []
            late = (self.time_limit is not None and slot.phase not in ("", "reference")
                    and slot.proc.stopped_by_alarm())
            return self._abort(slot, "stopped" if late else "crashed", pending)
        if isinstance(msg, Ready):
            slot.proc.ready = True
        elif isinstance(msg, Begin):
            slot.phase, slot.phase_start = msg.phase, time.monotonic()
        elif isinstance(msg, Reference):
            slot.ref = msg.info
        elif isinstance(msg, Row):
            slot.done_algs.append(msg.row["algorithm"])
            return [msg.row]
        elif isinstance(msg, Done):
            slot.task = None
            self.completed += 1
        return []

    def _limit(self, slot: _Slot) -> float:
        """The hard limit of the slot's phase: generating the grasp ("") and the reference
        get ``reference_kill_after``, a solve ``kill_after``."""
        return self.reference_kill_after if slot.phase in ("", "reference") else self.kill_after

    def run(self, indices: Sequence[int], on_grasp: Callable[[int], None] | None = None,
            done: Collection[tuple[int, str]] = ()) -> Any:
        """Yield one row per (grasp, algorithm) but the pairs ``done`` (judged already: a
        resumed run); ``on_grasp(done)`` after each grasp."""
        pending: deque[Task] = deque()
        for i in indices:
            algs = tuple(a for a in self.algorithms if (int(i), a) not in done)
            if algs:
                pending.append((int(i), algs, None))
        self.max_restarts = MAX_RESTARTS + len(pending) // 10
        for slot in self.slots:
            self._start(slot)
        try:
            while pending or any(s.task is not None for s in self.slots):
                for slot in self.slots:
                    if slot.proc.ready and slot.task is None and pending:
                        slot.task = pending.popleft()
                        slot.ref, slot.done_algs, slot.phase = slot.task[2], [], ""
                        slot.phase_start = time.monotonic()
                        index, algs, ref = slot.task
                        slot.proc.send(FuzzTask(self.seed, self.generator, self.time_limit,
                                                index, algs, ref))
                conns = [s.proc.conn for s in self.slots if s.proc.conn is not None]
                for conn in wait(conns, timeout=0.2):
                    slot = next(s for s in self.slots if s.proc.conn is conn)
                    before = self.completed
                    yield from self._receive(slot, pending)
                    if on_grasp is not None and self.completed > before:
                        on_grasp(self.completed)
                now = time.monotonic()
                for slot in self.slots:
                    if slot.task is not None and now - slot.phase_start > self._limit(slot):
                        before = self.completed
                        yield from self._abort(slot, "hang", pending)
                        if on_grasp is not None and self.completed > before:
                            on_grasp(self.completed)
                    elif not slot.proc.ready and now - slot.proc.started > STARTUP_S:
                        self._kill(slot)
        finally:
            self.close()

    def close(self) -> None:
        for slot in self.slots:
            slot.proc.stop()
