"""The harness's cheap check of a solver's claim, in the problem's own scale, before the
claim leaves ``Solver.solve``: a result that says ``optimal`` (or ``feasible``) must
balance the wrench and lie in the cones; otherwise it is downgraded to ``failed``.

Both tests are relative, so units do not change the answer: the balance residual is
||G x - f_o|| / (||f_o|| + ||G||_F ||x||) (the size of the terms summed: round-off is
~1e-16 of it), with moments divided by the grasp's size L = max ||p_i|| (the moment rows
of G and f_o, and the torsions x_tau), so that neither the force nor the length unit
changes it; the cone margin is lambda_min(Q(x)) (> 0 for strict solvers, >= -CONE_RTOL
max|x_n| for boundary solvers).  ``gfobench.verify`` applies the same measures.
"""

from __future__ import annotations

import math

import numpy as np

from gfobench.kernels import claims as kclaims
from gfobench.kernels.blocks import contact_arrays
from gfobench.problems.problem import GraspProblem

BALANCE_RTOL = 1e-7  # a claim off balance by more than this (relative) is refused
CONE_RTOL = 1e-7  # boundary solvers: lambda_min(Q(x)) >= -CONE_RTOL max |x_n|


def _scales(problem: GraspProblem) -> tuple[np.ndarray, np.ndarray]:
    """Row (moments / L) and column (x_tau / L) scalings, L = max ||p_i|| (cached)."""
    cached = problem.__dict__.get("_claim_scales")
    if cached is None:
        L = float(np.max(np.linalg.norm(problem.positions, axis=1)))
        L = L if L > 0 else 1.0
        cols = np.ones(problem.n)
        cols[problem.torsion_index] = L  # x_tau = L * (a force)
        cached = (np.array([1.0, 1.0, 1.0, 1 / L, 1 / L, 1 / L]), cols)
        problem.__dict__["_claim_scales"] = cached  # frozen dataclass: a derived cache
    return cached


def evaluate(problem: GraspProblem, x: np.ndarray) -> tuple[float, float, float]:
    """(phi(x), lambda_min(Q(x)), relative balance residual) in one compiled call."""
    blk, par = contact_arrays(problem.lmi)
    rows, cols = _scales(problem)
    out = np.empty(3)
    kclaims.evaluate(blk, par, problem.weights, problem.G, problem.wrench, rows, cols,
                     np.ascontiguousarray(x, dtype=float), out)
    return float(out[0]), float(out[1]), float(out[2])


def relative_balance(problem: GraspProblem, x: np.ndarray) -> float:
    """||G x - f_o|| / (||f_o|| + ||G||_F ||x||) in length-normalized units (moments / L);
    0 for x = 0 and f_o = 0."""
    return evaluate(problem, x)[2]


def refuted(problem: GraspProblem, x: np.ndarray, strict: bool,
            values: tuple[float, float, float] | None = None) -> str | None:
    """Why the claim that ``x`` solves ``problem`` fails, or None when it holds (``values``:
    ``evaluate(problem, x)`` if already known)."""
    _, lam, bal = values if values is not None else evaluate(problem, x)
    scale = float(np.max(np.abs(x[problem.normal_index]))) if x.size else 0.0
    return refuted_by(lam, bal, strict, scale)


def refuted_by(lam: float, bal: float, strict: bool, force_scale: float) -> str | None:
    """``refuted`` from the measured lambda_min(Q(x)), relative balance and max |x_n|."""
    if not bal <= BALANCE_RTOL:
        return f"relative balance residual {bal:.1e} > {BALANCE_RTOL:g}"
    if strict and not lam > 0:
        return f"not strictly inside the cones (lambda_min(Q(x)) = {lam:.2e})"
    if not strict and not lam >= -CONE_RTOL * max(force_scale, math.ulp(1.0)):
        return f"outside the cones (lambda_min(Q(x)) = {lam:.2e})"
    return None


def strict_claims_hold(lam: np.ndarray, bal: np.ndarray) -> np.ndarray:
    """``refuted_by(..., strict=True) is None``, elementwise (for batches)."""
    return (bal <= BALANCE_RTOL) & (lam > 0)
