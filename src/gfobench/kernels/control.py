"""maxdet-kkt's on-line calls as single compiled calls, each followed by the harness's
check of the claim (kernels.claims.check, from the multipliers the Newton hands back): a
solve of given grasp data (``Solver.solve``), a control step from raw contact arrays
(grasp map first, kernels.grasp), and a batch of grasps; no Python object per contact or
per grasp."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from gfobench.kernels import kkt, units
from gfobench.kernels.claims import (
    CERT_REFUTED,
    CERT_ROUND,
    CERT_RTOL,
    CHECK_SIZE,
    HOLDS,
    I_PHI,
    I_VERDICT,
    certificate_holds,
    check,
)
from gfobench.kernels.grasp import OK, grasp_map, world_forces

BAD_WRENCH = 4  # control_step: f_o has a non-finite entry (after grasp's codes 0-3)
BAD_SHAPE = 5  # step_packed: an array's shape is not the one its buffers were made for


@njit(cache=True)
def solve_checked(G, f_o, e0, P, model, mu, c, off, tau, x, tol, max_iter, t_end, rec, nu,
                  w, info, chk):
    """units.solve, then ``check`` of x with its multipliers nu into chk (CHECK_SIZE); for
    an infeasible claim chk[I_VERDICT] is HOLDS or CERT_REFUTED (``certificate_holds``)."""
    units.solve(G, f_o, e0, P, model, mu, c, off, tau, x, tol, max_iter, rec, nu, w, info,
                t_end)
    check(G, f_o, P, e0, model, mu, c, off, x, nu, tol, chk)
    code = info[kkt.I_STATUS]
    if code == kkt.INFEASIBLE_RANGE or code == kkt.INFEASIBLE_CONE:
        ok = certificate_holds(G, f_o, model, mu, c, off, w, CERT_RTOL, CERT_ROUND)
        chk[I_VERDICT] = HOLDS if ok else CERT_REFUTED


#: out's length beyond x in ``solve_packed``: nu, w, info and chk
PACKED_EXTRA = 12 + kkt.INFO_SIZE + CHECK_SIZE


@njit(cache=True)
def packed_views(out, n):
    """(x, nu, w, info, chk): the views of ``solve_packed``'s out (n + PACKED_EXTRA)."""
    o = n + 12 + kkt.INFO_SIZE
    return out[:n], out[n:n + 6], out[n + 6:n + 12], out[n + 12:o], out[o:o + CHECK_SIZE]


@njit(cache=True)
def solve_packed(G, f_o, e0, P, floats, ints, warm, tol, max_iter, t_end, rec, out):
    """``solve_checked`` with the contact models packed (Flat.floats: mu, c; Flat.ints:
    model, off, tau) and every output in one array ``out`` (``packed_views``): twelve
    arguments instead of 18, one allocation, for the dispatch of ``Solver.solve``.  x =
    out[:n] is the start when ``warm`` and it is finite (else 0).  Returns (status code,
    Newton steps, phi(x), the compiled check holds: chk's verdict, for an optimal claim its
    gap bound, for an infeasible one its certificate w)."""
    k, n = P.shape[0], G.shape[1]
    x, nu, w, info, chk = packed_views(out, n)
    for q in range(n):
        warm = warm and math.isfinite(x[q])
    if not warm:
        x[:] = 0.0
    solve_checked(G, f_o, e0, P, ints[:k], floats[:k], floats[k:2 * k], ints[k:2 * k + 1],
                  ints[2 * k + 1:], x, tol, max_iter, t_end, rec, nu, w, info, chk)
    return int(info[kkt.I_STATUS]), int(info[kkt.I_ITER]), chk[I_PHI], chk[I_VERDICT] == HOLDS


@njit(cache=True)
def control_step(P, N, T, f_o, e0, model, mu, c, off, tau, x, tol, max_iter, t_end, G,
                 frames, bad, rec, nu, w, info, chk, forces):
    """Grasp data, forces and their check for one configuration; x holds the warm start in
    and the forces out, ``forces`` (k, 4) receives them in the object frame
    (grasp.world_forces).  Returns grasp.OK, BAD_WRENCH (f_o not finite) or the grasp
    map's error code (contact in bad[0])."""
    for j in range(6):
        if not math.isfinite(f_o[j]):
            return BAD_WRENCH
    code = grasp_map(P, N, T, model, off, G, frames, bad)
    if code != OK:
        return code
    solve_checked(G, f_o, e0, P, model, mu, c, off, tau, x, tol, max_iter, t_end, rec, nu,
                  w, info, chk)
    world_forces(x, model, off, frames, forces)
    return OK


@njit(cache=True)
def step_views(FB, IB, k, n):
    """The arrays of ``control_step`` packed in one float array FB (e0, mu, c, G, frames,
    nu, w, info, chk) and one int array IB (model, off, tau, bad, and k itself): views, the
    one layout of ``step_packed`` and of the controller that allocates them
    (``step_buffers``)."""
    e0, mu, c = FB[:n], FB[n:n + k], FB[n + k:n + 2 * k]
    o = n + 2 * k
    G = FB[o:o + 6 * n].reshape((6, n))
    o += 6 * n
    frames = FB[o:o + 9 * k].reshape((k, 3, 3))
    o += 9 * k
    nu, w, info = FB[o:o + 6], FB[o + 6:o + 12], FB[o + 12:o + 12 + kkt.INFO_SIZE]
    o += 12 + kkt.INFO_SIZE
    chk = FB[o:o + CHECK_SIZE]
    model, off = IB[:k], IB[k:2 * k + 1]
    m = IB.shape[0]
    tau, bad, ks = IB[2 * k + 1:m - 2], IB[m - 2:m - 1], IB[m - 1:]
    return e0, mu, c, G, frames, nu, w, info, chk, model, off, tau, bad, ks


def step_buffers(k: int, n: int, ntau: int) -> tuple[np.ndarray, np.ndarray]:
    """(FB, IB) of ``step_views`` for k contacts, n forces and ntau x_tau, zeroed but IB's
    last slot: k."""
    IB = np.zeros(2 * k + 3 + ntau, dtype=np.int64)
    IB[-1] = k
    return np.zeros(fb_size(k, n)), IB


@njit(cache=True)
def fb_size(k, n):
    """The length of ``step_views``'s FB for k contacts and n forces."""
    return 7 * n + 11 * k + 12 + kkt.INFO_SIZE + CHECK_SIZE


@njit(cache=True)
def step_packed(P, N, T, f_o, x, tol, max_iter, t_end, FB, IB, forces):
    """``control_step`` with its fixed and work arrays packed (``step_views``): eleven
    arguments instead of 23, for the dispatch of a call per control step.  Returns
    (control_step's code, or BAD_SHAPE where an array's shape (x's and FB's included) is
    not the one of the buffers, Newton steps, phi(x), the claim is optimal and its compiled
    check holds)."""
    k, n = IB[IB.shape[0] - 1], x.shape[0]
    if not (P.shape == (k, 3) and N.shape == (k, 3) and T.shape == (k, 3)
            and f_o.shape[0] == 6 and forces.shape == (k, 4) and n == IB[2 * k]
            and FB.shape[0] == fb_size(k, n)):
        return BAD_SHAPE, 0, np.inf, False
    e0, mu, c, G, frames, nu, w, info, chk, model, off, tau, bad, _ = step_views(FB, IB, k, n)
    code = control_step(P, N, T, f_o, e0, model, mu, c, off, tau, x, tol, max_iter, t_end,
                        G, frames, bad, np.empty((0, n)), nu, w, info, chk, forces)
    holds = code == OK and info[kkt.I_STATUS] == kkt.OPTIMAL and chk[I_VERDICT] == HOLDS
    return code, int(info[kkt.I_ITER]), chk[I_PHI], holds


def only_compiled_steps(FB: np.ndarray, IB: np.ndarray, n: int) -> None:
    """Compile (or load) ``step_packed`` for C-contiguous float64 arrays, then let it
    compile no other signature: a call with other arrays (a list, float32, Fortran order,
    read-only, strided) raises TypeError at once, and the controller copies them, instead
    of compiling step_packed anew for half a minute in the middle of a control loop."""
    k = int(IB[-1])
    z = np.zeros((k, 3))  # (zero normals: step_packed returns BAD_NORMAL at once)
    step_packed.disable_compile(False)
    step_packed(z, z, z, np.zeros(6), np.zeros(n), 1.0, 1, math.inf, FB.copy(), IB.copy(),
                np.empty((k, 4)))
    step_packed.disable_compile()


@njit(cache=True)
def _one(b, P, N, T, F, E0, MODEL, MU, C, OFF, TAU, NTAU, K, X, tol, max_iter, INFO, W, NU,
         BAD, CHK):
    """Grasp b of a batch: its k = K[b] contacts (rows b of the padded arrays), n =
    OFF[b, k] forces in X[b, :n], its x_tau indices TAU[b, :NTAU[b]]."""
    k = K[b]
    model, off, n = MODEL[b, :k], OFF[b, : k + 1], OFF[b, k]
    G = np.empty((6, n))
    frames = np.empty((k, 3, 3))
    bad = np.zeros(1, np.int64)
    rec = np.empty((0, n))
    x = X[b, :n]
    x[:] = 0.0
    CHK[b, :] = np.inf
    code = grasp_map(P[b, :k], N[b, :k], T[b, :k], model, off, G, frames, bad)
    if code != OK:
        BAD[b, 0], BAD[b, 1] = code, bad[0]
        return
    solve_checked(G, F[b], E0[b, :n], P[b, :k], model, MU[b, :k], C[b, :k], off,
                  TAU[b, : NTAU[b]], x, tol, max_iter, np.inf, rec, NU[b], W[b], INFO[b],
                  CHK[b])


@njit(cache=True)
def solve_many(P, N, T, F, E0, MODEL, MU, C, OFF, TAU, NTAU, K, X, tol, max_iter, INFO, W,
               NU, BAD, CHK):
    """maxdet-kkt on B grasps, each with its own contacts (K[b] of them, models MODEL[b],
    friction MU[b] and C[b] = mu / mu_t, offsets OFF[b]; arrays padded to the largest k
    and n), weights E0[b], wrench F[b] and geometry, one after another; CHK[b] is
    ``check``'s (CHECK_SIZE) of grasp b (inf where its data is bad)."""
    for b in range(P.shape[0]):
        _one(b, P, N, T, F, E0, MODEL, MU, C, OFF, TAU, NTAU, K, X, tol, max_iter, INFO, W,
             NU, BAD, CHK)


@njit(cache=True, parallel=True)
def solve_many_parallel(P, N, T, F, E0, MODEL, MU, C, OFF, TAU, NTAU, K, X, tol, max_iter,
                        INFO, W, NU, BAD, CHK):
    """solve_many on every core (numba prange)."""
    for b in prange(P.shape[0]):
        _one(b, P, N, T, F, E0, MODEL, MU, C, OFF, TAU, NTAU, K, X, tol, max_iter, INFO, W,
             NU, BAD, CHK)
