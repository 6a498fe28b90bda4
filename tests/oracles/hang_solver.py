"""A solver that hangs inside one call (as proxsuite has been seen to), for the watchdog
tests: ``factory("hang")`` sleeps far past any time limit, other names are the registered
algorithms.  Module level, so a spawned worker can unpickle ``factory`` by name."""

from __future__ import annotations

import time
from typing import Any

from gfobench.algorithms.base import RunOutput, Solver, Status
from gfobench.reliability.pool import make_solver

HANG_S = 3600.0


class HangSolver(Solver):
    name = "hang"
    description = "sleeps inside run, ignoring its deadline (only on real grasps)"

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        if not problem.name.startswith("example"):  # the worker's warm-up returns
            time.sleep(HANG_S)
        return RunOutput(Status.FAILED, message="woke up")


def factory(name: str) -> Any:
    return HangSolver(record=False) if name == "hang" else make_solver(name)
