"""A solver that hangs inside one call (as proxsuite has been seen to) and one that kills its
process, for the watchdog tests: ``factory("hang")`` sleeps far past any time limit,
``factory("spin")`` computes in one C call holding the GIL (no Python signal handler could
run), ``factory("crash")`` calls ``os._exit(3)``; "late-hang" and "late-spin" do the same
from their second real call in a process on (the first is a warm-up's); other names are
the registered algorithms.
Module level, so a spawned worker can unpickle ``factory`` by name."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

from gfobench.algorithms.base import RunOutput, Solver, Status
from gfobench.algorithms.worker.process import make_solver

HANG_S = 120.0  # far past every hard limit of the tests; a regression fails, not hangs
NOT_HERE = "GFOBENCH_TEST_NO_HANG"  # set in a process's environment: no hang or crash there


def hang_here() -> None:
    """Undo NOT_HERE in this process (e.g. on dask workers: ``client.run(hang_here)``)."""
    os.environ.pop(NOT_HERE, None)


def _real(problem) -> bool:
    """A grasp to hang on: not a worker's warm-up (Example 1), not in a NOT_HERE process."""
    return not problem.name.startswith("example") and not os.environ.get(NOT_HERE)


class HangSolver(Solver):
    name = "hang"
    description = "sleeps inside run, ignoring its deadline (only on real grasps)"
    foreign = True  # as a foreign library that blocks inside one call

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        if _real(problem):  # the worker's warm-up returns
            time.sleep(HANG_S)
        return RunOutput(Status.FAILED, message="woke up")


class SpinSolver(HangSolver):
    name = "spin"
    description = "one long C call holding the GIL (only on real grasps)"

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        if _real(problem):
            sum(range(10**12))  # builtin sum over a range: minutes in C, GIL held
        return RunOutput(Status.FAILED, message="done spinning")


def _spare(solver: Solver, problem) -> bool:
    """True on the first real grasp this process gives ``solver``'s class."""
    cls = type(solver)
    if not _real(problem) or cls.spared:  # type: ignore[attr-defined]
        return False
    cls.spared = 1  # type: ignore[attr-defined]
    return True


class _SparesItsWarmUp:
    """Returns on its first real grasp in a process (a warm-up's), then does its base's."""

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        if _spare(self, problem):  # type: ignore[arg-type]
            return RunOutput(Status.FAILED, message="spared")
        return super().run(problem, offline, start=start,  # type: ignore[misc]
                           tol=tol, max_iter=max_iter, deadline=deadline)


class LateHangSolver(_SparesItsWarmUp, HangSolver):
    name = "late-hang"
    description = "returns on its first real grasp in a process (a warm-up), then sleeps"
    spared = 0


class LateSpinSolver(_SparesItsWarmUp, SpinSolver):
    name = "late-spin"
    description = "returns on its first real grasp in a process (a warm-up), then spins"
    spared = 0


class CrashSolver(HangSolver):
    name = "crash"
    description = "ends its process with exit code 3 (only on real grasps)"

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        if _real(problem):
            os._exit(3)
        return RunOutput(Status.FAILED, message="not crashed")


def factory(name: str) -> Any:
    if name == "hang":
        return HangSolver(record=False)
    if name == "crash":
        return CrashSolver(record=False)
    if name == "spin":
        return SpinSolver(record=False)
    if name == "late-hang":
        return LateHangSolver(record=False)
    if name == "late-spin":
        return LateSpinSolver(record=False)
    return make_solver(name)


@dataclass(frozen=True)
class Behave:
    """A request for the one worker (algorithms/worker/process.py), served in the child: reply
    its pid and solvers (``"echo"``), a variable of its environment (``"env"``), sleep past
    every limit (``"sleep"``) or end the process with exit code 3 (``"exit"``)."""

    what: str

    def serve(self, conn, solvers) -> None:
        from gfobench.algorithms.worker.messages import Error

        if self.what == "sleep":
            time.sleep(HANG_S)
        elif self.what == "exit":
            os._exit(3)
        elif self.what == "env":  # the parent's environment at the worker's start
            conn.send(Error(os.environ.get("GFOBENCH_TEST_WORKER_ENV", "")))
            return
        conn.send(Error(f"{self.what} {os.getpid()} {sorted(solvers)}"))
