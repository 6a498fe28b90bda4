"""maxdet-kkt: compiled infeasible-start Newton on the max-det KKT system in x.

No initial-point method: Newton starts strictly inside every cone (x_n = s, tangentials 0)
and reaches G x = f_o on the way (Boyd & Vandenberghe 10.3), so singular configurations
are no special case.  Infeasibility is reported only with a certificate w (G^T w in K*,
w.f_o < 0), see gfobench.certificate.

Units: the problem is solved nondimensionalized, forces divided by F and lengths by L
(x_tau by F L, moments of f_o by L, mu_t by L; e0, of unit 1/force, multiplied by F).  Then
Q(x) = F Q_s(x_s), so phi(x) = phi_s(x_s) - n log F: the forces and phi do not depend on
the units in which a problem is written, as long as e0 is converted with them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from gfobench.algorithms.base import RunOutput, Solver
from gfobench.kernels import cones, kkt
from gfobench.problems.problem import GraspProblem

_MESSAGES = {
    kkt.OPTIMAL: "Newton decrement^2/2 = {dec:.1e} ({it} steps)",
    kkt.INFEASIBLE_RANGE: "f_o is outside range(G) (rank {rank}): certificate w in null(G^T)",
    kkt.INFEASIBLE_CONE: "certificate w after {it} steps: G^T w in the dual cones, w.f_o < 0",
    kkt.MAX_ITER: "no convergence in {it} steps and no certificate (decrement^2/2 = {dec:.1e})",
    kkt.STALLED: "stalled after {it} steps without a certificate (decrement^2/2 = {dec:.1e}, "
                 "|G x - f_o| = {res:.1e} scaled)",
    kkt.NOT_PD: "Newton system not positive definite after {it} steps",
    kkt.E0_OUTSIDE: "the weights e0 are not inside the dual cones: nu = 0 is no dual-feasible "
                    "start (needs e0_n > ||e0_t||_* per contact)",
}
_STATUS = {kkt.OPTIMAL: "optimal", kkt.INFEASIBLE_RANGE: "infeasible",
           kkt.INFEASIBLE_CONE: "infeasible", kkt.MAX_ITER: "max_iter", kkt.STALLED: "failed",
           kkt.NOT_PD: "failed", kkt.E0_OUTSIDE: "failed"}


@dataclass(frozen=True, eq=False)
class Flat:
    """The contact models as kernel arrays (off-line: depends only on problem.model_key)."""

    model: np.ndarray  # (k,) int64 codes, cones.FPC / PCWF / SFCE
    mu: np.ndarray  # (k,)
    c: np.ndarray  # (k,) mu / mu_t for SFCE, else 0
    off: np.ndarray  # (k + 1,) int64 offsets of x_i
    tau: np.ndarray  # indices of the x_tau components
    normal: np.ndarray  # indices of the x_n components
    sfce: np.ndarray  # contacts with an SFCE block


def flatten(problem: GraspProblem) -> Flat:
    model = np.array([cones.MODEL_CODE[m.value] for m in problem.models], dtype=np.int64)
    mu = np.array(problem.mu, dtype=float)
    c = np.zeros(problem.k)
    sfce = np.flatnonzero(model == cones.SFCE)
    c[sfce] = mu[sfce] / problem.mu_t[sfce]
    off = np.zeros(problem.k + 1, dtype=np.int64)
    off[1:] = np.cumsum([m.size for m in problem.models])
    return Flat(model, mu, c, off, off[sfce] + 3, np.asarray(problem.normal_index), sfce)


def scales(problem: GraspProblem, flat: Flat, e0: np.ndarray) -> tuple[float, float, float]:
    """(F, L, tau0): a force scale from f_o and from e0 (the optimum of phi with f_o = 0 has
    e0.x = n), the largest contact distance from the origin of O, and the first weight
    stage of the kernel: 0.1 F_e / F, measured best (fewest Newton steps on the random
    and singular sets, and the only way when f_o outweighs e0 by orders of magnitude)."""
    L = float(np.sqrt(np.max(np.einsum("ij,ij->i", problem.positions, problem.positions))))
    if not L > 0.0:
        L = float(np.max(problem.mu_t[flat.sfce])) if flat.sfce.size else 1.0
    f = problem.wrench
    F_b = (math.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2)
           + math.sqrt(f[3] ** 2 + f[4] ** 2 + f[5] ** 2) / L) / problem.k
    e1 = float(np.abs(e0).sum()) + float(np.abs(e0[flat.tau]).sum()) * (L - 1.0)
    F_e = problem.n / e1 if e1 > 0.0 else 0.0
    F = F_b + F_e
    if not F > 0.0:
        return 1.0, L, 1.0
    return F, L, 0.1 * F_e / F


class MaxDetKKT(Solver):
    name = "maxdet-kkt"
    description = ("compiled infeasible-start Newton on the max-det KKT system (6 x 6 Schur "
                   "complement per step); infeasible only with a certificate")
    default_tol = 1e-9  # Newton decrement^2/2: the phi accuracy
    default_max_iter = 100

    def __init__(self, *, record: bool = False) -> None:
        super().__init__(record=bool(record))

    def setup(self, problem: GraspProblem) -> Flat:
        return self.cached_offline(problem, flatten)

    def run(self, problem, offline: Flat, *, start, tol, max_iter, deadline) -> RunOutput:
        t0 = time.perf_counter()
        fl = offline
        e0 = problem.weights
        F, L, tau0 = scales(problem, fl, e0)
        d = np.ones(problem.n)  # x = F d x_s
        d[fl.tau] = L
        G = problem.G * d
        G[3:] /= L
        b = problem.wrench / F
        b[3:] /= L
        e0s = e0 * (F * d)
        x = np.zeros(problem.n) if start is None else np.array(start, dtype=float) / (F * d)
        if x.shape != (problem.n,) or not np.all(np.isfinite(x)):
            x = np.zeros(problem.n)
        rec = np.empty((max_iter + 1 if self.options["record"] else 0, problem.n))
        nu, w, info = np.empty(6), np.empty(6), np.zeros(kkt.INFO_SIZE)
        kkt.solve(G, b, e0s, fl.model, fl.mu, fl.c * L, fl.off, x, tol, max_iter, tau0, rec, nu,
                  w, info)
        code, it = int(info[kkt.I_STATUS]), int(info[kkt.I_ITER])
        msg = _MESSAGES[code].format(dec=info[kkt.I_DEC], res=info[kkt.I_RES], it=it,
                                     rank=int(info[kkt.I_RANK]))
        if start is not None:
            msg += "; warm start" if info[kkt.I_WARM] else "; start ignored (not strictly inside)"
        cert = None
        if code in (kkt.INFEASIBLE_RANGE, kkt.INFEASIBLE_CONE):
            w[3:] /= L
            cert = w / np.linalg.norm(w)
            return RunOutput("infeasible", None, message=msg, iterations=it, certificate=cert)
        x *= F * d
        iterates = []
        if rec.shape[0]:  # the kernel has no clock: elapsed times interpolated per step
            el = time.perf_counter() - t0
            m = min(it + 1, rec.shape[0])
            iterates = [(el * (j + 1) / m, rec[j] * (F * d)) for j in range(m)]
        return RunOutput(_STATUS[code], x, None, msg, it, iterates=iterates)
