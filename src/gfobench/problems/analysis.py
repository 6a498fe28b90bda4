"""Grasp analysis of one problem: what ``gfobench inspect`` reports."""

from __future__ import annotations

import math

import numpy as np

from gfobench.errors import InvalidProblem
from gfobench.problems.closure import TOL, closure_margin
from gfobench.problems.problem import GraspProblem


def _floats(a: np.ndarray) -> list:
    """A JSON-safe nested list (signed zeros cleared)."""
    return (np.asarray(a, float) + 0.0).tolist()


def inspect_problem(problem: GraspProblem) -> dict:
    """Contacts, models, n, rank G, internal forces, force closure, singularity, G, x0.

    ``lambda_min_G0`` is lambda_min(G~0) = lambda_min(Q(x0)) (Example 1: -3.33);
    ``closure_margin`` is max lambda_min(Q(x)) over internal forces with x_n <= 1
    (force closure iff rank G = 6 and it is > 0, Remark 1).  Numbers so large that the
    grasp data overflows raise InvalidProblem.
    """
    try:
        rep = _inspect(problem)
    except InvalidProblem:
        raise
    except (np.linalg.LinAlgError, ArithmeticError, ValueError) as exc:
        raise InvalidProblem(f"{problem.name}: numbers too large to analyse ({exc})") from None
    bad = [key for key, v in rep.items() if not _finite(v)]
    if bad:
        raise InvalidProblem(f"{problem.name}: {', '.join(bad)} not finite (numbers too large)")
    return rep


def _finite(value: object) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, list):
        return all(map(_finite, value))
    return True


def _check_finite(problem: GraspProblem) -> None:
    """LAPACK may never return on non-finite input: check G, then x0 and V, first."""
    checks = (("G", lambda: [problem.G]), ("x0", lambda: [problem.x0]),
              ("V", lambda: [problem.V]),
              ("LMI basis", lambda: [g.E for g in problem.lmi.groups]))
    for what, arrays in checks:
        if not all(np.all(np.isfinite(a)) for a in arrays()):
            raise InvalidProblem(f"{problem.name}: {what} not finite (numbers too large)")


def _inspect(problem: GraspProblem) -> dict:
    _check_finite(problem)
    margin = closure_margin(problem)
    rank = problem.rank_G
    return {
        "name": problem.name,
        "contacts": problem.k,
        "models": [m.value for m in problem.models],
        "mu": _floats(problem.mu),
        "mu_torsion": [None if math.isnan(v) else float(v) for v in problem.mu_t],
        "n": problem.n,
        "rank_G": rank,
        "internal_dim": problem.n - rank,
        "force_closure": bool(rank == 6 and margin > TOL),
        "closure_margin": margin,
        "singular": bool(problem.singular),
        "balance_feasible": bool(problem.balance_feasible),
        "balance_residual": problem.reduction.balance_residual,
        "wrench": _floats(problem.wrench),
        "e0": _floats(problem.weights),
        "G": _floats(problem.G),
        "x0": _floats(problem.x0),
        "lambda_min_G0": problem.min_eig(problem.x0),
    }
