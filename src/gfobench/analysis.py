"""Grasp analysis of one problem: what ``gfobench inspect`` reports."""

from __future__ import annotations

import math

import numpy as np

from gfobench.problems.closure import TOL, closure_margin
from gfobench.problems.problem import GraspProblem


def _floats(a: np.ndarray) -> list:
    """A JSON-safe nested list (signed zeros cleared)."""
    return (np.asarray(a, float) + 0.0).tolist()


def inspect_problem(problem: GraspProblem) -> dict:
    """Contacts, models, n, rank G, internal forces, force closure, singularity, G, x0.

    ``lambda_min_G0`` is lambda_min(G~0) = lambda_min(Q(x0)) (Example 1: -3.33);
    ``closure_margin`` is max lambda_min(Q(x)) over internal forces with x_n <= 1
    (force closure iff rank G = 6 and it is > 0, Remark 1).
    """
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
