"""gfobench: grasping-force optimization algorithms and their benchmark."""

from __future__ import annotations

from gfobench.errors import GfobenchError, InvalidProblem
from gfobench.problems.problem import GraspProblem

__version__ = "0.1.0"


def solve(problem: GraspProblem, algorithm: str = "liu-li", **options):
    """Solve ``problem`` with ``algorithm``; ``options`` go to ``Solver.solve``
    (start, tol, max_iter, time_limit) or, if unknown there, to the solver's constructor."""
    from gfobench import algorithms

    solve_keys = {"start", "tol", "max_iter", "time_limit"}
    solver = algorithms.get(algorithm, **{k: v for k, v in options.items()
                                          if k not in solve_keys})
    return solver.solve(problem, **{k: v for k, v in options.items() if k in solve_keys})


__all__ = ["GraspProblem", "GfobenchError", "InvalidProblem", "solve", "__version__"]
