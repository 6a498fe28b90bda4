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
"""

from __future__ import annotations

import math

import numpy as np

from gfobench.kernels import claims as kclaims
from gfobench.kernels import cones
from gfobench.kernels.blocks import contact_arrays
from gfobench.kernels.claims import BALANCE_RTOL, FLOOR_W, ROUNDOFF  # noqa: F401
from gfobench.problems.problem import GraspProblem

CONE_RTOL = 1e-7  # boundary solvers: lambda_min(Q(x)) >= -CONE_RTOL max |diag Q(x)|
STRICT_RTOL = 1e-12  # strict claims: lambda_min(Q(x)) > STRICT_RTOL max |diag Q(x)|
GAP_RTOL = 1e-6  # max-det claims: the gap bound <= GAP_RTOL max(1, |phi|) + tol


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


def _model_arrays(problem: GraspProblem) -> tuple[np.ndarray, ...]:
    """(model codes, mu, mu / mu_t, offsets) per contact in contact order (cached)."""
    cached = problem.__dict__.get("_claim_models")
    if cached is None:
        model = np.array([cones.MODEL_CODE[m.value] for m in problem.models], dtype=np.int64)
        c = np.array([ct.mu / ct.mu_torsion if ct.mu_torsion else 0.0
                      for ct in problem.contacts])
        off = np.zeros(problem.k + 1, dtype=np.int64)
        off[1:] = np.cumsum([m.size for m in problem.models])
        cached = (model, np.asarray(problem.mu, float), c, off)
        problem.__dict__["_claim_models"] = cached
    return cached


def gap_bound(problem: GraspProblem, x: np.ndarray) -> float:
    """An upper bound on phi(x) - phi* from the Newton decrement lambda of phi on the affine
    set {G x = G x} (phi is self-concordant): -lambda - log(1 - lambda) for lambda < 1,
    plus the first-order move of phi* from G x to f_o, |nu . (G x - f_o)|; inf otherwise or
    outside the open cones.  Unit-free (the decrement is affine
    invariant; moment rows are divided by L for the pseudo-inverse)."""
    rows, _ = _scales(problem)
    model, mu, c, off = _model_arrays(problem)
    S, u, nu = np.empty((6, 6)), np.empty(6), np.zeros(6)
    xc = np.ascontiguousarray(x, dtype=float)
    args = (problem.G, rows, problem.weights, model, mu, c, off, xc, nu, S, u)
    lam2 = kclaims.decrement_terms(*args)  # nu = 0: S and u = R G H^-1 g
    if not math.isfinite(lam2):
        return math.inf
    # S is as ill-conditioned as H^-1 near the edge of the cones (1e-15 is seen): no
    # cut-off of small eigenvalues, only of range(R G)'s complement (rank G < 6)
    U = np.linalg.svd(rows[:, None] * problem.G)[0][:, :problem.rank_G]
    Sr = U.T @ S @ U
    for _ in range(4):  # nu -> the multipliers, refined: each step shrinks nu's error
        try:
            nu += U @ np.linalg.solve(Sr, U.T @ u)
        except np.linalg.LinAlgError:
            return math.inf
        lam2 = kclaims.decrement_terms(*args)
    lam = math.sqrt(lam2)
    if not lam < 1.0:
        return math.inf
    # x balances G x, not f_o: phi* moves by ~ nu . R (G x - f_o) (nu: the multipliers of
    # the R-scaled balance, large near the edge of the holdable set)
    moved = abs(float(nu @ (rows * (problem.G @ xc - problem.wrench))))
    return -lam - math.log1p(-lam) + moved


def q_scale(problem: GraspProblem, x: np.ndarray) -> float:
    """The scale of Q(x): max |diag Q(x)| = max_i |a_i| (a_i = mu_i x_n,i; FPC: x_n,i)."""
    model, mu, _, _ = _model_arrays(problem)
    a = np.abs(x[problem.normal_index]) * np.where(model == cones.FPC, 1.0, mu)
    return float(a.max()) if a.size else 0.0


def relative_balance(problem: GraspProblem, x: np.ndarray) -> float:
    """||G x - f_o|| / (||f_o|| + FLOOR_W ||G||_F ||x||) in length-normalized units
    (moments / L); 0 for x = 0 and f_o = 0."""
    return evaluate(problem, x)[2]


def refuted(problem: GraspProblem, x: np.ndarray, strict: bool,
            values: tuple[float, float, float] | None = None, *, maxdet: bool = False,
            tol: float = 0.0) -> str | None:
    """Why the claim that ``x`` solves ``problem`` fails, or None when it holds (``values``:
    ``evaluate(problem, x)`` if already known).  ``maxdet``: x claims to minimize phi to
    ``tol``, so the Newton decrement must bound the gap by GAP_RTOL max(1, |phi|) + tol."""
    phi, lam, bal = values if values is not None else evaluate(problem, x)
    why = refuted_by(lam, bal, strict, q_scale(problem, x))
    if why is None and maxdet and strict:
        allowed = GAP_RTOL * max(1.0, abs(phi)) + (tol if math.isfinite(tol) else 0.0)
        bound = gap_bound(problem, x)
        if not bound <= allowed:
            why = (f"the Newton decrement bounds phi - phi* by {bound:.1e} > {allowed:.1e} "
                   "(not optimal to the tolerance)")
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


def strict_claims_hold(lam: np.ndarray, bal: np.ndarray) -> np.ndarray:
    """``refuted_by(..., strict=True) is None``, elementwise (for batches)."""
    return (bal <= BALANCE_RTOL) & (lam > 0)
