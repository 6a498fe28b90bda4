"""Independent verification of a SolveResult: balance, cone membership and optimality gap.

Used by the runner, the CLI and the tests.  Nothing a solver says about itself is trusted:
a result that claims ``optimal`` but fails a check gets the status ``wrong``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gfobench.algorithms.base import SolveResult
from gfobench.errors import GfobenchError
from gfobench.problems.problem import GraspProblem


class ReferenceFailed(GfobenchError):
    """No conic solver could compute the reference optimum of a problem."""


BALANCE_TOL = 1e-6  # ||G x - f_o|| / max(1, ||f_o||)
CONE_TOL = 1e-7  # non-strict solvers: lambda_min(Q(x)) >= -CONE_TOL * max(1, max x_n)


@dataclass(frozen=True)
class Reference:
    """phi* and x* of the max-det problem, to high accuracy."""

    phi: float
    x: np.ndarray
    method: str


def reference_optimum(problem: GraspProblem) -> Reference | None:
    """phi* from cvxpy/Clarabel at tight tolerances, polished by Newton steps on phi.

    Clarabel's formulation is independent of the algorithms under test; the polish only
    sharpens its point to machine precision (phi is strictly convex on the affine set).
    ``None`` when the grasp cannot hold its wrench.
    """
    from gfobench import algorithms
    from gfobench.algorithms.base import Deadline
    from gfobench.algorithms.newton import maxdet_newton

    if not problem.balance_feasible:  # G x = f_o has no solution: closed form (lstsq)
        return None
    if problem.V.shape[1] == 0:  # no internal forces: x0 is the only balanced force
        x0 = problem.x0
        return Reference(problem.objective(x0), x0, "unique") if problem.min_eig(x0) > 0 \
            else None
    for name, tol in (("cvxpy-clarabel", 1e-10), ("cvxpy-clarabel", 1e-8), ("cvxpy-scs", 1e-7)):
        res = algorithms.get(name).solve(problem, tol=tol, time_limit=20.0)
        if res.status == "infeasible":
            return None
        if res.x is not None and math.isfinite(res.objective):
            break
    else:
        raise ReferenceFailed(f"reference solve failed on {problem.name}: {res.status} "
                              f"{res.message}")
    y = problem.V.T @ (res.x - problem.x0)
    out = maxdet_newton(problem.lmi, problem.x0, problem.V, problem.weights, y, tol=1e-15,
                        max_iter=50, deadline=Deadline(None), record=False)
    phi = problem.objective(out.x)
    if math.isfinite(phi) and phi <= res.objective:
        return Reference(phi, out.x, "clarabel+newton")
    return Reference(res.objective, res.x, "clarabel")


@dataclass(frozen=True)
class Verification:
    balance_residual: float  # ||G x - f_o|| / max(1, ||f_o||); inf without x
    cone_margin: float  # lambda_min(Q(x)); -inf without x
    soc_margin: float  # smallest x_n - ||x_t||_s over the contacts
    gap: float  # phi(x') - phi*, x' = x moved onto G x = f_o; inf outside the open cone
    verified: bool
    status: str  # the result's status, or "wrong"


def gap_tolerance(tol: float, phi_star: float) -> float:
    """How far above phi* a max-det result may be and still count as optimal."""
    return 10.0 * tol + 1e-8 * max(1.0, abs(phi_star))


def verify(
    problem: GraspProblem,
    result: SolveResult,
    reference: Reference | None,
    *,
    tol: float,
    maxdet: bool | None = None,
    strict: bool | None = None,
) -> Verification:
    """Check ``result`` against the problem and the reference optimum."""
    exact = True
    if maxdet is None or strict is None:
        from gfobench.algorithms import solver_class

        cls = solver_class(result.algorithm)
        maxdet = cls.maxdet if maxdet is None else maxdet
        strict = cls.strict if strict is None else strict
        exact = cls.exact_cones
    x = result.x
    if x is None:
        balance, cone, soc, gap = math.inf, -math.inf, -math.inf, math.inf
        checks = False
    else:
        balance = float(np.linalg.norm(problem.G @ x - problem.wrench)
                        / max(1.0, np.linalg.norm(problem.wrench)))
        cone = problem.min_eig(x)
        soc = float(problem.soc_slack(x).min())
        # the gap of x moved onto G x = f_o: a point that violates the balance by ~1e-8 (a
        # conic solver's tolerance) must not look better than the optimum
        x_bal = x + np.linalg.lstsq(problem.G, problem.wrench - problem.G @ x, rcond=None)[0]
        phi = problem.objective(x_bal)
        gap = phi - reference.phi if reference is not None and math.isfinite(phi) else math.inf
        scale = max(1.0, float(np.max(np.abs(x[problem.normal_index]))))
        inside = cone > 0 and math.isfinite(phi) if strict else cone >= -CONE_TOL * scale
        checks = balance <= BALANCE_TOL and inside
        if maxdet:
            checks = checks and reference is not None and gap <= gap_tolerance(
                tol, reference.phi)
    if result.status == "optimal":
        verified = checks
    elif result.status == "infeasible":
        verified = reference is None
    else:
        verified = False
    wrong = (result.status == "optimal" and not checks) or (
        result.status == "infeasible" and reference is not None and exact)
    return Verification(balance, cone, soc, gap, verified, "wrong" if wrong else result.status)
