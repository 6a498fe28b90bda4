"""The harness's cheap check of a solver's claim, in the problem's own scale, before the
claim leaves ``Solver.solve``: a result that says ``optimal`` (or ``feasible``) must
balance the wrench and lie in the cones; otherwise it is downgraded to ``failed``.

Both tests are relative, so units do not change the answer: the balance residual is
||G x - f_o|| / (||f_o|| + w ||G||_F ||x||), w = FLOOR_W = 7.3e-9 (so a claim needs
||G x - f_o|| <= 1e-7 ||f_o|| + 8 ulp ||G|| ||x||: the wrench to 1e-7, and forces far
larger than a tiny wrench to the round-off of G x), with moments divided by the grasp's
size L = max ||p_i|| (the moment rows of G and f_o, and the torsions x_tau), so that
neither the force nor the length unit
changes it; the cone margin is lambda_min(Q(x)) relative to max |diag Q(x)| (> 1e-12 for
strict solvers, >= -CONE_RTOL for boundary solvers).  ``gfobench.verify`` applies the same measures.

A max-det ``optimal`` must also bound its gap: from the multipliers the solver hands with
the claim (a certificate of optimality, as w is one of infeasibility), in one O(contacts)
pass; only where that bound is too loose (or there are no multipliers) from the
rank-aware ``gap_bound``, which refines its own from zero.  Both bound the decrement
from above (it is the least r^T H^-1 r over all multipliers), so they differ only by how
close their multipliers are to the best ones; tests/algorithms/test_claims.py checks that
the first accepts no claim the second refutes, on the fuzz and scaling grasps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from gfobench.kernels import claims as kclaims
from gfobench.kernels.claims import (  # noqa: F401  (the one table of tolerances)
    BALANCE_RTOL,
    CONE_RTOL,
    FLOOR_W,
    GAP_RTOL,
    JUDGE_BALANCE_TOL,
    JUDGE_REFERENCE_BALANCE_TOL,
    RANK_RTOL,
    ROUNDOFF,
    STRICT_RTOL,
    VERIFY_BALANCE_TOL,
    VERIFY_GAP_RTOL,
    VERIFY_GAP_TOL,
)
from gfobench.problems.problem import GraspProblem

REFINEMENTS = 4  # refinements of the multipliers nu in the gap bound (each shrinks nu's error)


def _rows(problem: GraspProblem) -> np.ndarray:
    """Row scaling of the balance: moments / L, L = max ||p_i|| (cached)."""
    cached = problem.__dict__.get("_claim_rows")
    if cached is None:
        L = float(np.max(np.linalg.norm(problem.positions, axis=1)))
        L = L if L > 0 else 1.0
        cached = np.array([1.0, 1.0, 1.0, 1 / L, 1 / L, 1 / L])
        problem.__dict__["_claim_rows"] = cached  # frozen dataclass: a derived cache
    return cached


def measures(problem: GraspProblem, x: np.ndarray) -> tuple[float, float, float, float]:
    """(phi(x), lambda_min(Q(x)), relative balance residual, max |diag Q(x)|) in one
    compiled call (``kernels.claims.measure``, the kernel the compiled paths call too)."""
    fl = problem.flat
    out = np.empty(4)
    kclaims.measure(problem.G, problem.wrench, problem.positions, problem.weights, fl.model,
                    fl.mu, fl.c, fl.off, np.ascontiguousarray(x, dtype=float), out)
    return float(out[0]), float(out[1]), float(out[2]), float(out[3])


def checked(problem: GraspProblem, x: np.ndarray, nu: np.ndarray, tol: float = 0.0
            ) -> np.ndarray:
    """``measures``, the gap bound from the multipliers nu of the claim and the verdict of a
    strict max-det claim at ``tol`` (slots ``kernels.claims.I_*``):
    ``kernels.claims.check``, one O(contacts) pass."""
    fl = problem.flat
    out = np.empty(kclaims.CHECK_SIZE)
    kclaims.check(problem.G, problem.wrench, problem.positions, problem.weights, fl.model,
                  fl.mu, fl.c, fl.off, np.ascontiguousarray(x, dtype=float),
                  np.ascontiguousarray(nu, dtype=float), float(tol), out)
    return out


def evaluate(problem: GraspProblem, x: np.ndarray) -> tuple[float, float, float]:
    """(phi(x), lambda_min(Q(x)), relative balance residual)."""
    return measures(problem, x)[:3]


def gap_bound(problem: GraspProblem, x: np.ndarray) -> float:
    """An upper bound on phi(x) - phi* from the Newton decrement lambda of phi on the affine
    set {G x = G x} (phi is self-concordant): -lambda - log(1 - lambda) for lambda < 1,
    plus the first-order move of phi* from G x to f_o, |nu . (G x - f_o)|; inf otherwise or
    outside the open cones.  Unit-free (the decrement is affine
    invariant; moment rows are divided by L for the pseudo-inverse, whose range(R G) is
    taken from R G's own singular values above RANK_RTOL).  Needs no multipliers: the
    fallback of ``gap_refuted`` when the claim's own multipliers do not bound the gap."""
    fl = problem.flat
    try:
        return float(kclaims.gap_bound(problem.G, _rows(problem), problem.wrench,
                                       problem.weights, fl.model, fl.mu, fl.c, fl.off,
                                       np.ascontiguousarray(x, dtype=float), RANK_RTOL,
                                       REFINEMENTS))
    except np.linalg.LinAlgError:
        return math.inf


def gap_refuted(problem: GraspProblem | Callable[[], GraspProblem], x: np.ndarray,
                phi: float, tol: float, bound: float = math.inf) -> str | None:
    """Why x is not optimal to ``tol`` (the gap bound exceeds GAP_RTOL max(1, |phi|) +
    tol), or None.  ``bound``: the bound from the claim's multipliers (``checked``), which
    settles it when small enough; otherwise ``gap_bound`` decides (``problem`` may be a
    function that builds the problem, called only then)."""
    allowed = GAP_RTOL * max(1.0, abs(phi)) + (tol if math.isfinite(tol) else 0.0)
    if bound <= allowed:
        return None
    full = gap_bound(problem if isinstance(problem, GraspProblem) else problem(), x)
    if full <= allowed:
        return None
    return (f"the Newton decrement bounds phi - phi* by {full:.1e} > {allowed:.1e} "
            "(not optimal to the tolerance)")


def q_scale(problem: GraspProblem, x: np.ndarray) -> float:
    """The scale of Q(x): max |diag Q(x)| = max_i |a_i| (a_i = mu_i x_n,i; FPC: x_n,i)."""
    return measures(problem, x)[3]


def relative_balance(problem: GraspProblem, x: np.ndarray) -> float:
    """||G x - f_o|| / (||f_o|| + FLOOR_W ||G||_F ||x||) in length-normalized units
    (moments / L); 0 for x = 0 and f_o = 0."""
    return evaluate(problem, x)[2]


def refuted(problem: GraspProblem | Callable[[], GraspProblem], x: np.ndarray, strict: bool,
            values: Sequence[float] | np.ndarray | None = None, *, maxdet: bool = False,
            tol: float = 0.0) -> str | None:
    """Why the claim that ``x`` solves ``problem`` fails, or None when it holds (``values``:
    ``measures(problem, x)`` or ``checked(problem, x, nu)`` if already known; ``problem``
    may then be a function that builds it, called only if ``gap_bound`` must decide).
    ``maxdet``: x claims to minimize phi to ``tol`` (``gap_refuted``, from the bound in
    ``values`` where it has one)."""
    if values is None:
        values = measures(problem if isinstance(problem, GraspProblem) else problem(), x)
    elif maxdet and strict and len(values) > kclaims.I_VERDICT and (
            values[kclaims.I_VERDICT] == kclaims.HOLDS):
        return None  # ``checked``'s compiled verdict of this very rule, at this tol
    phi, lam, bal, scale = values[0], values[1], values[2], values[3]
    why = refuted_by(lam, bal, strict, scale)
    if why is None and maxdet and strict:
        bound = values[kclaims.I_BOUND] if values is not None and len(values) > 4 else math.inf
        why = gap_refuted(problem, x, phi, tol, bound)
    return why


def refuted_by(lam: float, bal: float, strict: bool, force_scale: float) -> str | None:
    """``refuted`` from the measured lambda_min(Q(x)), relative balance and the scale of
    Q(x), max |diag Q(x)| (= max_i mu_i |x_n,i|, FPC: |x_n,i|)."""
    if not bal <= BALANCE_RTOL:
        return f"relative balance residual {bal:.1e} > {BALANCE_RTOL:g}"
    if strict and not lam > STRICT_RTOL * force_scale:
        return (f"not strictly inside the cones (lambda_min(Q(x)) = {lam:.2e}, "
                f"{STRICT_RTOL:g} max |diag Q(x)| needed)")
    if not strict and not lam >= -CONE_RTOL * max(force_scale, math.ulp(1.0)):
        return f"outside the cones (lambda_min(Q(x)) = {lam:.2e})"
    return None


def strict_claims_hold(lam: np.ndarray, bal: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``refuted_by(..., strict=True) is None``, elementwise."""
    return (bal <= BALANCE_RTOL) & (lam > STRICT_RTOL * scale)
