"""gfobench: grasping-force optimization algorithms and their benchmark.

The public API::

    import gfobench
    result = gfobench.solve(problem)   # maxdet-kkt; a SolveResult; never raises on a grasp
    check = gfobench.verify(problem, result, gfobench.reference_optimum(problem))
"""

from __future__ import annotations

from collections import OrderedDict
from typing import TYPE_CHECKING, Any

import numpy as np

from gfobench.algorithms import available
from gfobench.algorithms import get as get_solver
from gfobench.algorithms.base import Solver, SolveResult, Status
from gfobench.errors import (
    GfobenchError,
    InvalidOption,
    InvalidProblem,
    ReferenceFailed,
    UnknownAlgorithm,
)
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.io import load_problem, load_problems
from gfobench.problems.problem import GraspProblem
from gfobench.version import __version__

#: imported on first use, so that ``import gfobench`` compiles no kernel: each algorithm's
#: kernels compile (or load from numba's cache) when it is first used
_LAZY = {"BatchResult": "gfobench.realtime.batch", "solve_batch": "gfobench.realtime.batch",
         "ControlStep": "gfobench.realtime.controller",
         "GraspController": "gfobench.realtime.controller",
         "Reference": "gfobench.reliability.reference",
         "reference_optimum": "gfobench.reliability.reference",
         "Verification": "gfobench.reliability.verify", "verify": "gfobench.reliability.verify"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from importlib import import_module

        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'gfobench' has no attribute {name!r}")


if TYPE_CHECKING:
    from gfobench.realtime.batch import BatchResult, solve_batch
    from gfobench.realtime.controller import ControlStep, GraspController
    from gfobench.reliability.reference import Reference, reference_optimum
    from gfobench.reliability.verify import Verification, verify

#: solver instances kept by ``solve`` (their off-line caches survive across calls)
SOLVER_CACHE_SIZE = 32
_solvers: OrderedDict[object, Solver] = OrderedDict()  # key: the name alone, or with options


def _option_key(options: dict[str, Any]) -> tuple | None:
    """A hashable key of constructor options, or None when one is not hashable."""
    items = []
    for k, v in sorted(options.items()):
        if isinstance(v, np.ndarray):
            v = (v.shape, v.tobytes())
        try:
            hash(v)
        except TypeError:
            return None
        items.append((k, v))
    return tuple(items)


def _solver(algorithm: str, options: dict[str, Any]) -> Solver:
    if options:
        okey = _option_key(options)
        if okey is None:
            return get_solver(algorithm, **options)
        key: object = (algorithm, okey)
    else:  # the common case: the name is the key
        key = algorithm
    solver = _solvers.get(key)
    if solver is None:
        solver = get_solver(algorithm, **options)
        _solvers[key] = solver
        if len(_solvers) > SOLVER_CACHE_SIZE:
            _solvers.popitem(last=False)
    else:
        _solvers.move_to_end(key)
    return solver


def solve(
    problem: GraspProblem,
    algorithm: str = "maxdet-kkt",
    *,
    start: np.ndarray | None = None,
    tol: float | None = None,
    max_iter: int | None = None,
    time_limit: float | None = None,
    isolate: bool = False,
    **options: Any,
) -> SolveResult:
    """Solve ``problem`` with ``algorithm`` (default ``maxdet-kkt``, the most reliable and
    fastest in the fuzz and the benchmark; ``gfobench.available()`` lists them).

    ``start``: a previous solution's forces (warm start; what a solver does with it is its
    ``warm_start`` contract), ``tol``: target accuracy in phi, ``max_iter``, ``time_limit``
    [s].  Other keywords are the solver's declared options (``gfobench list``); an unknown
    or mistyped one raises InvalidOption.  Solver instances are reused across calls with
    the same options, so their off-line data (per list of contact models) is built once.

    ``time_limit`` T: every algorithm returns within ``1.2 T + 5 ms`` of the on-line solve
    (docs/time_limits.md: measured, and the exceptions: bhm's first factorization panel on
    its largest grasps).  ``isolate=True``: the solve runs in a worker process (kept for the
    next calls) under the alarm of ``gfobench run``'s workers, so even a foreign call that
    cannot be stopped from inside returns ``time_limit`` at ``1.2 T + 5 ms`` of the
    worker's clock; costs a pipe round trip per call and seconds for a worker's start;
    needs a time_limit, takes no ``start``.
    """
    if not isinstance(problem, GraspProblem):
        raise InvalidProblem(f"solve needs a GraspProblem, got {type(problem).__name__} "
                             "(gfobench.load_problem reads a problem file)")
    if isolate:
        from gfobench.algorithms.worker.isolated import isolated_solve

        return isolated_solve(problem, algorithm, start=start, tol=tol, max_iter=max_iter,
                              time_limit=time_limit, options=options)
    solver = _solver(algorithm, options)
    return solver.solve(problem, start=start, tol=tol, max_iter=max_iter,
                        time_limit=time_limit)


__all__ = [
    "BatchResult", "ControlStep", "GraspController", "solve_batch",
    "Contact", "ContactModel", "GfobenchError", "GraspProblem", "InvalidOption",
    "InvalidProblem", "Reference", "ReferenceFailed", "SolveResult", "Solver", "Status",
    "UnknownAlgorithm", "Verification", "__version__", "available", "load_problem",
    "load_problems", "reference_optimum", "solve", "verify",
]
