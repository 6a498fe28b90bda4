"""``gfobench.solve(..., isolate=True)``: one solve in a worker process under the alarm
(issue 20, item 4), for the calls a time limit cannot stop from inside the process.

The worker is the grid's (``solves.SolveWorker``, a fresh interpreter: one
algorithm's start, not the fork server's load of every algorithm): built once
per (algorithm, options) and kept (at most ``KEPT``), warmed up on Example 1, its solves
under the alarm of algorithms/alarm.py.  A solve still running at ``1.2 T + 5 ms`` of the
worker's clock ends the worker there and the call returns ``time_limit`` ("stopped by the
worker's alarm ..."); the next call starts a fresh worker.  A crashed worker gives
``crashed``.  The caller's wall time adds the pipe's round trip (the problem and the
result pickled: ~1 ms) and, on a worker's first call, its start (imports, numba caches,
warm-up: seconds).
"""

from __future__ import annotations

import functools
from collections import OrderedDict
from typing import Any

from gfobench import algorithms
from gfobench.algorithms.arguments import Setting
from gfobench.algorithms.base import Solver, SolveResult
from gfobench.algorithms.worker.process import Factory
from gfobench.algorithms.worker.solves import HardLimits, SolveWorker
from gfobench.errors import InvalidOption
from gfobench.problems.problem import GraspProblem

KEPT = 4  # workers kept alive (one per algorithm and options), the oldest stopped
_workers: OrderedDict[tuple, SolveWorker] = OrderedDict()


def _build(options: tuple, name: str) -> Solver:
    """A worker's solver: the registered algorithm with ``options`` (pickled by name)."""
    return algorithms.get(name, record=False, **dict(options))


def _worker(algorithm: str, options: dict[str, Any], limits: HardLimits | None,
            factory: Factory | None) -> SolveWorker:
    key = (algorithm, tuple(sorted(options.items())), factory)
    worker = _workers.get(key)
    if worker is None:
        worker = SolveWorker(algorithm, factory or functools.partial(_build, key[1]), limits,
                             warm=False)
        _workers[key] = worker
        if len(_workers) > KEPT:
            _workers.popitem(last=False)[1].stop()
    _workers.move_to_end(key)
    return worker


def isolated_solve(problem: GraspProblem, algorithm: str, *, start: Any, tol: float | None,
                   max_iter: int | None, time_limit: float | None, options: dict[str, Any],
                   limits: HardLimits | None = None, factory: Factory | None = None
                   ) -> SolveResult:
    """``Solver.solve`` of ``algorithm`` in its worker process (module docstring);
    ``factory`` (tests): how the worker builds its solver, instead of the registry."""
    if time_limit is None:
        raise InvalidOption("isolate=True needs a time_limit (the worker's alarm is set "
                            "from it)")
    if start is not None:
        raise InvalidOption("start: not taken with isolate=True (the worker solves cold)")
    default_tol = Solver.default_tol
    if factory is None:
        cls = algorithms.solver_class(algorithm)
        cls(**options)  # a mistyped option raises here, in the caller's process
        default_tol = cls.default_tol
    setting = Setting("isolate", default_tol if tol is None else tol, max_iter,
                      float(time_limit), "gfobench.solve(isolate=True)")
    worker = _worker(algorithm, options, limits, factory)
    results = list(worker.results(problem, setting, 0, [0]))
    return results[0][1]


def close_workers() -> None:
    """Stop every kept worker (also at interpreter exit: they are daemonic)."""
    while _workers:
        _workers.popitem()[1].stop()
