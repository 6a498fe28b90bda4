"""One solve judged in the problem's own scale, independently of the solver and of
``gfobench.verify`` (whose verdict is recorded beside it, for comparison).

The checks (``GraspProblem`` x, wrench f_o, grasp map G):

- balance: r = ||G x - f_o|| against JUDGE_BALANCE_TOL ||f_o|| (relative to the wrench); when
  f_o = 0, against JUDGE_BALANCE_TOL ||G|| ||x|| (scaled by the forces).  A round-off floor
  ROUNDOFF ||G|| ||x|| (8 ulp) is always allowed: the residual of x ~ 1 N internal forces
  for a 1e-9 N wrench cannot be computed more accurately (the null-space methods measure
  at ~1 ulp there, the conic solvers at 14 to 1000); rows that pass only thanks to the
  floor have ``balance_floor`` set.
- cones: c = lambda_min(Q(x)) / max |diag Q(x)| (relative to the force scale).  A result
  that claims strictness (``result.strict``) needs c > STRICT_RTOL and a finite phi; a
  non-strict one c >= -CONE_RTOL.
- gap (max-det results only, ``result.maxdet``): |phi(x) - phi*| <= GAP_RTOL max(1, |phi*|)
  + tol, phi* from ``gfobench.reference_optimum``, whose point is itself checked for
  balance (``checked_reference``).

Verdicts: ``verified`` (claims optimal, passes); ``verified feasible`` / ``false
feasible`` (a feasibility method's ``feasible`` point passes / fails balance and cones);
``false optimal`` (claims optimal, fails a check, or the reference says the grasp cannot
hold its wrench and x is not balanced in the cones); ``beats reference`` (claims optimal,
balanced and in the cones, with phi below phi* by more than the tolerance, or a feasible
point where the reference found none: the reference is the suspect); ``unconfirmed``
(optimal, passes balance and cones, no reference); ``false infeasible`` (``infeasible`` on
a grasp with a reference optimum, by a solver with exact cones); ``infeasible``
(otherwise; ``infeasible (own cones)`` for inner approximations of the cones on a grasp
with an optimum); ``other`` (max_iter, time_limit, singular, failed); ``hang`` (killed by
the watchdog); ``crashed`` (its process died); ``exception`` (``gfobench.solve`` raised).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from gfobench.algorithms.base import Deadline, SolveResult, Status
from gfobench.algorithms.claims import (  # the thresholds: kernels/claims.py's table
    CONE_RTOL,
    GAP_RTOL,
    JUDGE_BALANCE_TOL,
    JUDGE_REFERENCE_BALANCE_TOL,
    ROUNDOFF,
    STRICT_RTOL,
)
from gfobench.algorithms.drivers.newton import maxdet_newton
from gfobench.certificate import check_ray
from gfobench.problems.problem import GraspProblem
from gfobench.reliability.reference import Reference, reference_optimum
from gfobench.reliability.verify import verify

HANG_S = 2.0  # a solve longer than this (wall) is a hang
VERDICTS = ("verified", "verified feasible", "false optimal", "false feasible",
            "beats reference", "unconfirmed", "false infeasible", "infeasible",
            "unbounded", "false unbounded",
            "infeasible (own cones)", "other", "hang", "stopped", "crashed", "exception")


@dataclass(frozen=True)
class ReferenceInfo:
    """The reference of one grasp: ``kind`` is "optimum", "infeasible" or "no reference"."""

    kind: str
    reference: Reference | None = None
    message: str = ""
    seconds: float = 0.0

    @property
    def phi(self) -> float:
        return self.reference.phi if self.reference is not None else math.nan


def balance_residual(problem: GraspProblem, x: np.ndarray) -> tuple[float, float, float]:
    """(||G x - f_o||, its scale: ||f_o||, or ||G|| ||x|| when f_o = 0, the round-off
    floor ROUNDOFF ||G|| ||x||)."""
    r = float(np.linalg.norm(problem.G @ x - problem.wrench))
    gx = float(np.linalg.norm(problem.G, 2)) * float(np.linalg.norm(x))
    f_norm = float(np.linalg.norm(problem.wrench))
    return r, (f_norm if f_norm > 0 else gx), ROUNDOFF * gx


def checked_reference(problem: GraspProblem, ref: Reference) -> tuple[Reference | None, str]:
    """The reference itself judged: its x must satisfy the balance to JUDGE_REFERENCE_BALANCE_TOL.

    Otherwise (Clarabel's point kept unpolished can be ~1e-7 off balance, and near the
    edge of the cones that buys a phi well below the true optimum) x is moved onto
    G x = f_o along the range of G^T and polished by Newton steps; None when the moved
    point is not strictly feasible.
    """
    r, scale, floor = balance_residual(problem, ref.x)
    if r <= JUDGE_REFERENCE_BALANCE_TOL * scale + floor:
        return ref, ""
    V, x0 = problem.V, problem.x0
    y = V.T @ (ref.x - x0)
    note = f"reference x off balance by {r / scale:.2g} x |f_o|"
    if problem.min_eig(x0 + V @ y) <= 0:
        return None, note + "; not strictly feasible once balanced"
    out = maxdet_newton(problem.lmi, x0, V, problem.weights, y, tol=1e-15, max_iter=50,
                        deadline=Deadline(None), record=False)
    x = out.x if math.isfinite(problem.objective(out.x)) else x0 + V @ y
    return Reference(problem.objective(x), x, ref.method + "+balanced"), note + "; re-balanced"


def reference_info(problem: GraspProblem) -> ReferenceInfo:
    """``reference_optimum`` of the grasp, checked (``checked_reference``); "no reference"
    when it raises or its point cannot be repaired."""
    t0 = time.perf_counter()
    try:
        ref = reference_optimum(problem)
        note = ""
        if ref is not None:
            checked, note = checked_reference(problem, ref)
            if checked is None:
                return ReferenceInfo("no reference", None, note, time.perf_counter() - t0)
            ref = checked
    except Exception as exc:  # the judge's own failure is recorded, never fatal
        return ReferenceInfo("no reference", None, f"{type(exc).__name__}: {exc}"[:300],
                             time.perf_counter() - t0)
    return ReferenceInfo("infeasible" if ref is None else "optimum", ref, note,
                         time.perf_counter() - t0)


def grasp_fields(index: int, category: str, problem: GraspProblem) -> dict[str, Any]:
    """What identifies a grasp in a row (regenerate it with ``fuzz_grasp(seed, index)``)."""
    return {"index": index, "category": category, "name": problem.name, "k": problem.k,
            "models": ",".join(m.value for m in problem.models),
            "wrench_norm": float(np.linalg.norm(problem.wrench)),
            "size": float(np.abs(problem.positions).max()),
            "mu_min": float(min((c.mu for c in problem.contacts if c.mu > 0), default=math.nan)),
            "rank_G": problem.rank_G, "cond_GGt": _cond(problem.G)}


def _cond(G: np.ndarray) -> float:
    s = np.linalg.svd(G, compute_uv=False)
    return float((s[0] / s[-1]) ** 2) if s[-1] > 0 else math.inf


def _checks(problem: GraspProblem, result: SolveResult, ref: ReferenceInfo) -> dict[str, Any]:
    """Balance, cones and gap of a result with forces."""
    x = np.asarray(result.x, float)
    r, scale, floor = balance_residual(problem, x)
    balance_rel = r / scale if scale > 0 else (0.0 if r == 0 else math.inf)
    balance_ok = r <= JUDGE_BALANCE_TOL * scale + floor
    diag = float(np.abs(np.diagonal(problem.Q(x))).max())
    cone_rel = problem.min_eig(x) / diag if diag > 0 else 0.0  # x = 0: on the boundary
    phi = problem.objective(x)
    if result.strict:
        cone_ok = cone_rel > STRICT_RTOL and math.isfinite(phi)
    else:
        cone_ok = cone_rel >= -CONE_RTOL
    out: dict[str, Any] = {
        "balance_rel": balance_rel, "balance_abs": r, "force_scale": float(np.linalg.norm(x)),
        "balance_floor": bool(balance_ok and r > JUDGE_BALANCE_TOL * scale),
        "cone_rel": cone_rel, "phi": phi, "balance_ok": balance_ok, "cone_ok": cone_ok,
    }
    excess = [balance_rel / JUDGE_BALANCE_TOL if not balance_ok else 0.0]
    if not cone_ok:
        excess.append(math.inf if not math.isfinite(cone_rel) else
                      abs(cone_rel) / (STRICT_RTOL if result.strict else CONE_RTOL))
    if ref.kind == "optimum" and result.maxdet:
        allowed = GAP_RTOL * max(1.0, abs(ref.phi)) + result.tol
        gap = phi - ref.phi
        out |= {"gap": gap, "gap_allowed": allowed, "gap_ok": abs(gap) <= allowed}
        if gap > allowed:
            excess.append(gap / allowed)
    out["excess"] = max(excess)
    return out


def _verdict(problem: GraspProblem, result: SolveResult, ref: ReferenceInfo, c: dict[str, Any]
             ) -> tuple[str, str]:
    """(verdict, failed checks) of a result that returned."""
    if result.status == Status.INFEASIBLE:
        if ref.kind == "optimum":
            return ("false infeasible", "") if result.exact_cones else (
                "infeasible (own cones)", "")
        return "infeasible", ""
    if result.status == Status.FEASIBLE:  # a feasibility method's point: no optimum claimed
        failed = [] if result.x is None else [
            name for name, key in (("balance", "balance_ok"), ("cone", "cone_ok"))
            if not c[key]]
        if result.x is None or failed:
            return "false feasible", ";".join(failed) or "no x"
        return ("verified feasible", "") if ref.kind != "infeasible" else (
            "beats reference", "reference infeasible")
    if result.status == Status.UNBOUNDED:  # a feasible x and a ray d (check_ray)
        failed = [] if result.x is None else [
            name for name, key in (("balance", "balance_ok"), ("cone", "cone_ok"))
            if not c[key]]
        if result.x is None or result.certificate is None or not check_ray(
                problem, result.certificate):
            failed.append("ray")
        if ref.kind in ("optimum", "infeasible"):
            failed.append(f"reference {ref.kind}")
        return ("false unbounded", ";".join(failed)) if failed else ("unbounded", "")
    if result.status != Status.OPTIMAL:
        return "other", ""
    if result.x is None:
        return "false optimal", "no x"
    failed = [name for name, key in (("balance", "balance_ok"), ("cone", "cone_ok"))
              if not c[key]]
    if ref.kind == "optimum" and result.maxdet and not c["gap_ok"] and c["gap"] > 0:
        failed.append("gap")
    if failed:
        return "false optimal", ";".join(failed)
    if ref.kind == "infeasible":
        return "beats reference", "reference infeasible"
    if ref.kind == "optimum" and result.maxdet and not c["gap_ok"]:
        return "beats reference", "phi below phi*"
    if ref.kind == "no reference":
        return "unconfirmed", ""
    return "verified", ""


def judge(problem: GraspProblem, result: SolveResult, ref: ReferenceInfo,
          wall_s: float) -> dict[str, Any]:
    """The row of one solve: the result's claims, the checks and the verdict."""
    row: dict[str, Any] = {
        "status": str(result.status.value), "message": result.message[:300], "wall_s": wall_s,
        "solve_s": result.time_s, "online_s": result.solve_s, "iterations": result.iterations,
        "maxdet": result.maxdet,
        "strict": result.strict, "exact_cones": result.exact_cones, "tol": result.tol,
        "hang": wall_s > HANG_S,
    }
    checks = _checks(problem, result, ref) if result.x is not None else {}
    row |= checks
    row["verdict"], row["failed"] = _verdict(problem, result, ref, checks)
    if row["verdict"] == "false optimal" and result.x is None:
        row["excess"] = math.inf
    try:
        v = verify(problem, result, ref.reference, check_gap=ref.kind != "no reference")
        row["verify_ok"] = bool(v.verified)
    except Exception as exc:  # the project's verifier is under test too
        row["verify_ok"], row["verify_error"] = False, f"{type(exc).__name__}: {exc}"[:200]
    return row


def reference_fields(ref: ReferenceInfo) -> dict[str, Any]:
    return {"reference": ref.kind, "phi_star": ref.phi, "reference_s": ref.seconds,
            "reference_message": ref.message}


def failure_row(status: str, message: str, wall_s: float) -> dict[str, Any]:
    """A solve that never returned a result: hang (killed), stopped (by the worker's alarm
    at 1.2 T + 5 ms), crashed or exception."""
    hang = status == "hang" or (status != "stopped" and wall_s > HANG_S)
    return {"status": status, "message": message[:300], "wall_s": wall_s, "hang": hang,
            "verdict": status, "failed": "", "excess": math.nan}
