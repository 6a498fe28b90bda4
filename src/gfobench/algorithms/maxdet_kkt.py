"""maxdet-kkt: compiled max-det Newton on the KKT system in x (kernels/kkt.py).

No initial-point method: every iterate is strictly inside the cones and G x = f_o holds
from the last step on, so singular configurations are no special case.  Weights e0
outside the dual cones get a dual phase I (kernels/dual_start.py); where it proves phi
unbounded below, the status is ``unbounded`` with a ray d (gfobench.certificate.check_ray)
and a strictly feasible x.  Infeasibility is
reported only with a certificate w (G^T w in K*, w.f_o < 0; gfobench.certificate).  The
problem is solved nondimensionalized (kernels/units.py): the forces found do not depend
on the units, and phi shifts by -n log w when forces are scaled by w (e0 by 1 / w).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from gfobench.algorithms import alarm
from gfobench.algorithms.arguments import solve_limits
from gfobench.algorithms.base import Option, RunOutput, Solver, SolveResult, Status, WarmStart
from gfobench.algorithms.claims import refuted
from gfobench.certificate import W_REFUTED, certificate_refuted
from gfobench.kernels import kkt, units
from gfobench.kernels.claims import HOLDS, I_VERDICT
from gfobench.kernels.control import PACKED_EXTRA, packed_views, solve_packed
from gfobench.problems.flat import Flat
from gfobench.problems.problem import GraspProblem

KKT_MESSAGES = {
    kkt.OPTIMAL: "Newton decrement^2/2 = {dec:.1e} ({it} steps)",
    kkt.INFEASIBLE_RANGE: "f_o is outside range(G) (rank {rank}): certificate w in null(G^T)",
    kkt.INFEASIBLE_CONE: "certificate w after {it} steps: G^T w in the dual cones, w.f_o < 0",
    kkt.MAX_ITER: "no convergence in {it} steps and no certificate (decrement^2/2 = {dec:.1e})",
    kkt.STALLED: "stalled after {it} steps without a certificate (decrement^2/2 = {dec:.1e}, "
                 "|G x - f_o| = {res:.1e} scaled)",
    kkt.NOT_PD: "Newton system not positive definite after {it} steps",
    kkt.E0_OUTSIDE: "no nu puts e0 + G^T nu inside the dual cones and no ray was found "
                    "(dual phase I undecided)",
    kkt.UNBOUNDED: "phi is unbounded below: an internal force d in the cones with e0.d <= 0 "
                   "(certificate); x is a strictly feasible point ({it} steps)",
    kkt.TIME_LIMIT: "time limit reached after {it} steps (decrement^2/2 = {dec:.1e})",
}
KKT_STATUS = {kkt.OPTIMAL: "optimal", kkt.INFEASIBLE_RANGE: "infeasible",
           kkt.INFEASIBLE_CONE: "infeasible", kkt.MAX_ITER: "max_iter", kkt.STALLED: "failed",
           kkt.NOT_PD: "failed", kkt.E0_OUTSIDE: "failed", kkt.UNBOUNDED: "unbounded",
           kkt.TIME_LIMIT: "time_limit"}
#: the kernel's status codes as Status members (looked up, not converted, per call)
KKT_STATUS_OF = {code: Status(s) for code, s in KKT_STATUS.items()}
_OPTIMAL, _INFEASIBLE_RANGE, _INFEASIBLE_CONE, _UNBOUNDED = (
    kkt.OPTIMAL, kkt.INFEASIBLE_RANGE, kkt.INFEASIBLE_CONE, kkt.UNBOUNDED)


def kkt_message(info: np.ndarray, start: bool = False) -> str:
    """The message of a kernel's info[] (kkt.I_* slots); ``start``: a start was given."""
    dec, res, code, it, rank, warm = info[[kkt.I_DEC, kkt.I_RES, kkt.I_STATUS, kkt.I_ITER,
                                           kkt.I_RANK, kkt.I_WARM]].tolist()
    msg = KKT_MESSAGES[int(code)].format(dec=dec, res=res, it=int(it), rank=int(rank))
    if start:
        msg += "; warm start" if warm else "; start ignored (not strictly inside)"
    return msg


_NO_RECORD = np.empty((0, 0))


def unbounded_ray(problem: GraspProblem) -> np.ndarray | None:
    """The certificate of kkt.UNBOUNDED: dual phase I's ray d (units.ray), or None."""
    fl, ray = problem.flat, np.empty(problem.n)
    ok = units.ray(problem.G, problem.wrench, problem.weights, problem.positions, fl.model,
                   fl.mu, fl.c, fl.off, fl.tau, ray)
    return ray if ok else None


def judged(code: int, chk: Sequence[float] | np.ndarray, x: np.ndarray, tol: float,
           problem: Callable[[], GraspProblem]) -> tuple[Status, str | None]:
    """The status a compiled maxdet-kkt call earns (the harness's rule, for the calls that
    do not go through ``Solver.solve``'s judge: GraspController.step, solve_batch): the
    claimed status of the kernel's code, or FAILED with why when the claim is refuted.
    ``chk``: kernels.claims.check's (its verdict settles an optimal claim unless the
    multipliers' bound is too loose, then ``refuted``'s rank-aware bound decides; an
    infeasible one's w was checked in the kernel); an unbounded claim is checked by its
    ray.  ``problem()`` builds the GraspProblem only where a check needs it."""
    status = KKT_STATUS_OF[code]
    if code == _OPTIMAL or code == _INFEASIBLE_RANGE or code == _INFEASIBLE_CONE:
        if chk[I_VERDICT] == HOLDS:
            return status, None  # (the common case first: this runs every control step)
        why = (refuted(problem, x, True, chk, maxdet=True, tol=tol) if code == _OPTIMAL
               else W_REFUTED)
    elif code == _UNBOUNDED:  # a ray that passes, or failed (no forces either way)
        p = problem()
        why = certificate_refuted(p, "unbounded", x, unbounded_ray(p))
    else:
        return status, None
    return (status if why is None else Status.FAILED), why


class MaxDetKKT(Solver):
    """Options: ``record`` (keyword only, default False): keep the iterates for the history
    (their elapsed times are interpolated: the kernel has no clock).  Stopping: Newton
    decrement^2/2 <= tol (the phi accuracy), then one balancing step with
    |G x - f_o| <= 1e-10 (|f_o| + |x|) in the scaled units.  ``time_limit``: the kernel
    polls the deadline before every line search (kernels.clock).  A ``start`` is used when
    strictly inside the cones (its multipliers, by least squares, then start the dual).
    The result hands its multipliers nu with the claim; the harness's check of it runs in
    the same compiled call (kernels.control.solve_packed)."""

    name = "maxdet-kkt"
    description = ("compiled max-det Newton on the KKT system (6 x 6 Schur complement per "
                   "step, a dual phase I only for e0 outside the dual cones); infeasible and "
                   "unbounded only with a certificate")
    stopping = ("Newton decrement^2/2 <= tol (the phi accuracy), then a balancing step to "
                "|G x - f_o| <= 1e-10 (|f_o| + |x|) in the nondimensional units; max_iter "
                "Newton steps; the deadline polled per step; infeasible and unbounded only "
                "with a certificate.")
    variant = ("max-det (15) in x (Boyd & Wegbreit's KKT form, gfobench's): Newton with the "
               "block-diagonal Hessian eliminated per contact and a 6 x 6 Schur complement, "
               "from inside every cone (no initial-point method); stop: Newton decrement")
    warm_start = WarmStart.GUESS
    scales_itself = True  # the kernel nondimensionalizes (kernels/units.py)
    default_tol = 1e-9  # Newton decrement^2/2: the phi accuracy
    default_max_iter = 100
    OPTIONS = (Option("record", bool, False, "keep every iterate's forces (the result's "
                      "history; times interpolated: the kernel has no clock)"),)

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        #: an ``optimal`` result's fields that differ from their defaults, and the per-solve
        #: ones as placeholders (``solve``'s template)
        self._optimal = self._result(Status.OPTIMAL, None, self.default_tol).template(
            "x", "tol", "iterations", "objective", "setup_s", "solve_s", "multipliers",
            "history", "_message")

    def setup(self, problem: GraspProblem) -> Flat:
        """The contact models' kernel arrays: ``problem.flat``, kept on the problem and
        shared by equal model lists (no per-instance cache, no hash of the model key)."""
        return problem.flat

    def _kernel(self, problem: GraspProblem, fl: Flat, start: np.ndarray | None, tol: float,
                max_iter: int, t_end: float, rec: np.ndarray = _NO_RECORD
                ) -> tuple[np.ndarray, tuple[int, int, float, bool]]:
        """One compiled solve and its check (solve_packed): its out array (x, nu, w, info,
        chk: ``packed_views``) and (status code, Newton steps, phi, the check holds)."""
        n = problem.n
        out = np.empty(n + PACKED_EXTRA)
        warm = start is not None
        if warm:
            x0 = np.asarray(start, dtype=float)
            warm = x0.shape == (n,)  # used if finite and strictly inside (the kernel)
            if warm:
                out[:n] = x0
        got = solve_packed(problem.G, problem.wrench, problem.weights, problem.positions,
                           fl.floats, fl.ints, warm, tol, max_iter, t_end, rec, out)
        return out, got

    def solve(self, problem: GraspProblem, *, start: np.ndarray | None = None,
              tol: float | None = None, max_iter: int | None = None,
              time_limit: float | None = None) -> SolveResult:
        """``Solver.solve`` in one compiled call: where the kernel's own check of the claim
        (kernels.claims.verdict, the rule of ``algorithms.claims.refuted``) says it holds,
        the result is built at once; anything else goes through ``Solver.solve``'s judge."""
        if time_limit is not None and alarm.armed(time_limit) or self.options["record"]:
            return super().solve(problem, start=start, tol=tol, max_iter=max_iter,
                                 time_limit=time_limit)
        tol, max_iter, time_limit = solve_limits(tol, max_iter, time_limit, self.default_tol,
                                                 self.default_max_iter)
        t0 = time.perf_counter()
        try:
            fl = self.setup(problem)
            t1 = time.perf_counter()
            t_end = math.inf if time_limit is None else t1 + time_limit
            out, (code, it, phi, holds) = self._kernel(problem, fl, start, tol, max_iter,
                                                       t_end)
            t2 = time.perf_counter()
        except Exception as exc:  # numerical trouble is a status, not a crash
            return self._result(Status.FAILED, None, tol,
                                message=f"{type(exc).__name__}: {exc}",
                                solve_s=time.perf_counter() - t0)
        n, given = problem.n, start is not None
        if code == _OPTIMAL and holds:  # the template's copy takes this solve's fields
            r = self._optimal.copy()
            r["x"] = out[:n]  # (x and nu: views of out)
            r["multipliers"] = out[n:n + 6]
            r["tol"] = tol
            r["iterations"] = it
            r["objective"] = phi
            r["setup_s"] = t1 - t0
            r["solve_s"] = t2 - t1
            r["history"] = []
            r["_message"] = lambda: kkt_message(packed_views(out, n)[3], given)
            return SolveResult.from_fields(r)
        x, nu, w, info, chk = packed_views(out, n)
        if (code == _INFEASIBLE_RANGE or code == _INFEASIBLE_CONE) and holds:
            return self._result(Status.INFEASIBLE, None, tol, iterations=it,
                                message=lambda: kkt_message(info, given), certificate=w,
                                setup_s=t1 - t0, solve_s=t2 - t1)  # w checked in the kernel
        run = self._output(problem, x, nu, w, info, chk, given, t1)
        return self._finish(problem, run, tol, t1 - t0, t2 - t1)

    def run(self, problem, offline: Flat, *, start, tol, max_iter, deadline) -> RunOutput:
        t0 = time.perf_counter()
        rec = (np.zeros((max_iter + 1, problem.n)) if self.options["record"]
               else _NO_RECORD)
        out, _ = self._kernel(problem, offline, start, tol, max_iter, deadline.t_end, rec)
        x, nu, w, info, chk = packed_views(out, problem.n)
        return self._output(problem, x, nu, w, info, chk, start is not None, t0, rec)

    def _output(self, problem: GraspProblem, x: np.ndarray, nu: np.ndarray, w: np.ndarray,
                info: np.ndarray, chk: np.ndarray, given: bool, t0: float,
                rec: np.ndarray = _NO_RECORD) -> RunOutput:
        """The RunOutput of a kernel's (x, nu, w, info, chk); ``t0``: the on-line start."""
        code, it = int(info[kkt.I_STATUS]), int(info[kkt.I_ITER])

        def msg() -> str:  # formatted only if read
            return kkt_message(info, given)

        if code in (kkt.INFEASIBLE_RANGE, kkt.INFEASIBLE_CONE):
            return RunOutput(Status.INFEASIBLE, None, message=msg, iterations=it, certificate=w)
        ray = unbounded_ray(problem) if code == kkt.UNBOUNDED else None
        iterates = []
        if rec.shape[0]:  # the kernel has no clock: elapsed times interpolated per step
            el, m = time.perf_counter() - t0, min(it + 1, rec.shape[0])
            iterates = [(el * (j + 1) / m, rec[j]) for j in range(m)]
        return RunOutput(KKT_STATUS_OF[code], x, None, msg, it, iterates=iterates,
                         certificate=ray, multipliers=nu, checked=chk)
