"""Independent check of an infeasibility certificate and of an unbounded phi's ray (no
code shared with the solvers' own certificate search, kernels/farkas.py and dual_start.py).

w (a wrench-space vector) certifies that no x in the closed friction cones K balances f_o
when G^T w is in the dual cone K* (per contact) and w.f_o < 0: every x in K has
(G^T w).x >= 0, so w.(G x) = w.f_o < 0 is impossible.  Dual cones (conventions.md
section 2): FPC y_n >= 0; PCWF mu |y_t| <= y_n; SFCE sqrt(mu^2 |y_t|^2 + mu_t^2 y_tau^2) <= y_n.
"""

from __future__ import annotations

import numpy as np

from gfobench.kernels.claims import CERT_ROUND, CERT_RTOL, certificate_holds
from gfobench.problems.contact import ContactModel
from gfobench.problems.problem import GraspProblem

RTOL = CERT_RTOL  # the dual-cone slack of G^T w relative to its scale (kernels.claims)
ROUND = CERT_ROUND  # rounding of G^T w: entries of G that are 0 up to rounding


def _dual_norm(v: np.ndarray, model: ContactModel, mu: float, mu_t: float) -> float:
    """||v_t||_*: 0 (FPC), mu |v_t| (PCWF), sqrt(mu^2 |v_t|^2 + mu_t^2 v_tau^2) (SFCE)."""
    if model is ContactModel.FPC:
        return 0.0
    t2 = mu * mu * (v[0] ** 2 + v[1] ** 2)
    if model is ContactModel.SFCE:
        t2 += (mu_t * v[3]) ** 2
    return float(np.sqrt(t2))


def dual_slacks(problem: GraspProblem, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per contact y_n - ||y_t||_* for y = G_i^T w, and its scale (the same dual norm of
    |G_i|^T |w|, plus its normal part): slack >= -rtol * scale is "in K* up to rtol"."""
    w = np.asarray(w, float)
    y, a = problem.G.T @ w, np.abs(problem.G.T) @ np.abs(w)
    slack, scale = np.empty(problem.k), np.empty(problem.k)
    for i, (m, o) in enumerate(zip(problem.models, problem.lmi.offsets, strict=True)):
        yi, ai = y[o : o + m.size], a[o : o + m.size]
        s = m.normal_slot
        slack[i] = yi[s] - _dual_norm(yi, m, problem.mu[i], problem.mu_t[i])
        scale[i] = ai[s] + _dual_norm(ai, m, problem.mu[i], problem.mu_t[i])
    return slack, scale


def check_certificate(problem: GraspProblem, w: np.ndarray, rtol: float = RTOL) -> bool:
    """True when w proves that G x = f_o has no solution x in the (closed) cones: G^T w in
    K* per contact up to rtol (relative to |G_i|^T |w|) and w.f_o < -rtol |w| |f_o|; where
    G_i^T w vanishes (e.g. a torque against frictionless contacts), up to its rounding.
    One compiled pass (kernels.claims.certificate_holds: ``dual_slacks``' measures)."""
    w = np.asarray(w, dtype=float)
    if w.shape != (6,):
        return False
    fl = problem.flat
    return bool(certificate_holds(problem.G, problem.wrench, fl.model, fl.mu, fl.c, fl.off,
                                  w, rtol, ROUND))


def check_ray(problem: GraspProblem, d: np.ndarray, rtol: float = RTOL) -> bool:
    """True when d proves that phi is unbounded below on the feasible set (if that is not
    empty): an internal force (G d = 0 up to rtol |G| |d|) in the closed cones (per
    contact mu d_n >= ||d_t|| up to rtol, conventions.md section 2) with e0.d <= rtol
    |e0| |d|.  Then x + t d is feasible for t >= 0, Q(x + t d) >= Q(x) grows (d != 0) and
    e0.(x + t d) does not: phi -> -inf."""
    d = np.asarray(d, dtype=float)
    if d.shape != (problem.n,) or not np.all(np.isfinite(d)):
        return False
    nd = float(np.linalg.norm(d))
    if not nd > 0.0:
        return False
    e0, G = problem.weights, problem.G
    if not float(e0 @ d) <= rtol * float(np.linalg.norm(e0)) * nd:
        return False
    floor = ROUND * float(np.abs(G).max()) * nd
    if not np.all(np.abs(G @ d) <= rtol * (np.abs(G) @ np.abs(d)) + floor):
        return False
    for i, (m, o) in enumerate(zip(problem.models, problem.lmi.offsets, strict=True)):
        di = d[o : o + m.size]
        s = m.normal_slot
        if m is ContactModel.FPC:
            a, t = float(di[0]), 0.0
        else:
            t2 = di[0] ** 2 + di[1] ** 2
            if m is ContactModel.SFCE:
                t2 += (problem.mu[i] / problem.mu_t[i] * di[3]) ** 2
            a, t = float(problem.mu[i] * di[s]), float(np.sqrt(t2))
        if not a - t >= -rtol * (abs(a) + t + nd):
            return False
    return True


X_CLAIMS = ("optimal", "feasible", "unbounded")  # the statuses whose x the harness checks
W_REFUTED = "its certificate w fails the check (gfobench.certificate)"  # an infeasible's why


def certificate_refuted(problem: GraspProblem, status: str, x: np.ndarray | None,
                        certificate: np.ndarray | None) -> str | None:
    """Why a status's certificate fails, or None: ``infeasible`` with a w that fails
    ``check_certificate``; ``unbounded`` without x or with a d that fails ``check_ray``."""
    if status == "infeasible" and certificate is not None and not check_certificate(
            problem, certificate):
        return W_REFUTED
    if status == "unbounded" and (x is None or certificate is None
                                  or not check_ray(problem, certificate)):
        return "no feasible x with a ray d that passes gfobench.certificate.check_ray"
    return None
