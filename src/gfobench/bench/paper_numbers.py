"""The paper's printed numbers beside gfobench's (stored as ``OUT/paper_numbers.json``;
the report adds Table I from the trajectory data).

Example 2 prints no step h: gfobench reports h = 5 (its choice) and the h closest to the
printed y, found by a scan of h over ``H_GRID`` comparing sorted y (the order of y2, y3
depends on which block's eigenvector is taken at the three-way tie of the first step);
neither is "the paper's h".
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from gfobench import algorithms
from gfobench.algorithms.algorithm1 import min_eig_ascent
from gfobench.algorithms.newton import htl_phase1
from gfobench.bench.storage import write_json
from gfobench.problems import paper_printed as pp
from gfobench.problems.generators import generate
from gfobench.problems.grasp import reduced_basis, reduced_full
from gfobench.problems.paper import example1, example1_paper_V, experiment
from gfobench.problems.problem import GraspProblem

PAPER_NUMBERS = "paper_numbers.json"
PROJECT_H = 5.0
H_GRID = np.round(np.arange(1.0, 20.0001, 0.1), 1)
REPEAT = 50
SINGULAR_COUNT = 40  # singular-set grasps checked in both block scalings


def _ms_median(f, repeat: int = REPEAT) -> float:
    f()
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return float(np.median(t)) * 1e3


def singular_xn_scaling(problem: GraspProblem, rtol: float = 1e-9) -> bool:
    """The rank test with every block scaled to x_n on the diagonal (Q_i / mu_i): whether
    the identity is an internal force depends on the blocks' scaling unless all mu agree."""
    V, m = problem.V, problem.V.shape[1]
    cols = []
    for g, Gt in zip(problem.lmi.groups, reduced_basis(problem.lmi, np.zeros(problem.n), V),
                     strict=True):
        mus = np.array([problem.contacts[c].mu if g.s > 1 else 1.0 for c in g.contacts])
        vecs = (Gt[:, 1:] / mus[:, None, None, None]).reshape(len(g.contacts), m, g.s * g.s)
        eye = np.broadcast_to(np.eye(g.s).reshape(1, 1, -1), (len(g.contacts), 1, g.s * g.s))
        cols.append(np.concatenate((vecs, eye), axis=1).transpose(0, 2, 1).reshape(-1, m + 1))
    S = np.linalg.svd(np.vstack(cols), compute_uv=False)
    return int(np.sum(S > rtol * S[0])) < m + 1


def _dist(y: np.ndarray) -> float:
    return float(np.linalg.norm(np.sort(y) - np.sort(pp.EX2_Y)))


def _row(quantity: str, paper: str, ours: str, comparison: str, note: str) -> dict:
    return {"quantity": quantity, "paper": paper, "gfobench": ours, "comparison": comparison,
            "note": note}


def compute() -> list[dict]:
    """Every comparison row (a few seconds: Algorithm 1 over the h grid)."""
    e1, ex = example1(), experiment()
    V = example1_paper_V()
    rows = [
        _row("Example 1: G (6 x 9)", "printed exactly", "G of the grasp model",
             f"max |difference| {np.abs(e1.G - pp.G_PRINTED).max():.1e}", ""),
        _row("Example 1: x0 = G^+ f_o", "(-3.333, 0, 0) x 3",
             "(" + ", ".join(f"{v:.3f}" for v in e1.x0[:3]) + ") x 3",
             f"max |difference| {np.abs(e1.x0 - pp.X0_PRINTED).max():.1e}",
             "printed to 4 digits"),
        _row("Example 1: lambda_min(G~0)", f"{pp.LAMBDA_MIN_G0}", f"{e1.min_eig(e1.x0):.4f}",
             f"difference {e1.min_eig(e1.x0) - pp.LAMBDA_MIN_G0:+.4f}", "printed to 3 digits"),
    ]
    Gt = reduced_full(e1.lmi, np.zeros(e1.n), V)[1:]
    rows.append(_row("Example 1: G~1 + G~2 + G~3 (the printed V; D0, D1 blocks)", "0.15 I",
                     "the sum of the three G~j",
                     f"max |sum - 0.15 I| {np.abs(Gt.sum(0) - 0.15 * np.eye(9)).max():.1e}",
                     "singular: HTL phase I fails here"))
    fits = []
    for h in H_GRID:
        g = min_eig_ascent(e1.lmi, e1.x0, V, None, h=float(h), N=1000, record=False)
        if g.status == "optimal":
            fits.append((_dist(g.y), float(h), g))
    ours = min_eig_ascent(e1.lmi, e1.x0, V, None, h=PROJECT_H, N=1000, record=False)
    best = min(fits, key=lambda f: f[0]) if fits else None
    printed_y = "(" + ", ".join(f"{v:g}" for v in pp.EX2_Y) + f"), lambda_9 = {pp.EX2_LAMBDA}"
    rows.append(_row(f"Example 2: Algorithm 1 from y(0) = 0, h = {PROJECT_H:g} (gfobench's "
                     "choice)", printed_y,
                     "(" + ", ".join(f"{v:.2f}" for v in ours.y) + f"), lambda = {ours.lam:.4f}"
                     f" after {ours.iterations} steps",
                     f"|sorted y - printed| {_dist(ours.y):.2f}",
                     "the paper prints no h"))
    if best is not None:
        _, h, g = best
        rows.append(_row("Example 2: the h closest to the printed y (scan of h = 1 ... 20)",
                         printed_y, f"h = {h:g}: (" + ", ".join(f"{v:.3f}" for v in g.y)
                         + f"), lambda = {g.lam:.4f}",
                         f"|sorted y - printed| {best[0]:.3f}",
                         "found by gfobench's scan; not the paper's h"))
    r = algorithms.get("htl").solve(ex, tol=1e-10)
    newton_steps = r.iterations
    rows.append(_row("Experiment: Newton steps to converge (MAXDET)",
                     f"within {pp.EXPERIMENT_NEWTON_STEPS}", f"{newton_steps} (htl, tol 1e-10)",
                     f"{newton_steps - pp.EXPERIMENT_NEWTON_STEPS:+d}",
                     "from the HTL phase-I point"))
    opt = algorithms.get("liu-li").solve(e1, tol=1e-12)
    assert opt.x is not None, opt.message
    rows.append(_row("Example 1: max-det optimum (derived by gfobench, not printed)", "–",
                     f"normal {opt.x[e1.normal_index].mean():.3f} N, phi {opt.objective:.6f}",
                     f"closed form: {pp.DERIVED_EX1_NORMAL} N, {pp.DERIVED_EX1_PHI}",
                     "derived"))
    t_grad = _ms_median(lambda: min_eig_ascent(e1.lmi, e1.x0, V, None, h=PROJECT_H, N=1000,
                                               record=False))
    t_ph1 = _ms_median(lambda: htl_phase1(ex.lmi, ex.x0, ex.V, record=False))
    paper_ratio = pp.INITIAL_POINT_MS["gradient"] / pp.INITIAL_POINT_MS["phase1"]
    rows.append(_row("Initial point: Algorithm 1 on the singular Example 1 vs LMI phase I "
                     "on the nonsingular experiment grasp",
                     f"{pp.INITIAL_POINT_MS['gradient']:g} ms : "
                     f"{pp.INITIAL_POINT_MS['phase1']:g} ms (SUN Ultra60)",
                     f"{t_grad:.3g} ms : {t_ph1:.3g} ms (median of {REPEAT})",
                     f"ratio {t_grad / t_ph1:.2g} vs the paper's {paper_ratio:.2g}",
                     f"Algorithm 1 as in Example 2 (printed V, y(0) = 0, h = {PROJECT_H:g}, "
                     f"{ours.iterations} steps); compiled kernels"))
    sing = generate("singular", SINGULAR_COUNT, 0, fingers=(3, 4, 5, 6))
    n_alt = sum(singular_xn_scaling(p) for p in sing)
    rows.append(_row("HTL singularity and the block scaling (not in the paper)", "–",
                     f"singular-set grasps singular with mu x_n on the diagonal: "
                     f"{sum(p.singular for p in sing)} of {len(sing)}; with x_n on the "
                     f"diagonal: {n_alt} of {len(sing)}; Example 1: "
                     f"{e1.singular} / {singular_xn_scaling(e1)}",
                     "the rank test depends on the scaling unless all mu agree",
                     "derived; conventions.md section 3"))
    return rows


def collect(out: Path, rerun: bool) -> None:
    """Compute and store the rows unless present (or ``rerun``)."""
    path = Path(out) / PAPER_NUMBERS
    if path.exists() and not rerun:
        return
    write_json({"rows": compute()}, path)
