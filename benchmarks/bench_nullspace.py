"""Old (numpy) vs new (numba kernels) timings of the null-space algorithms.

    PYTHONPATH=src python benchmarks/bench_nullspace.py [--profile] [--compile]

Per call, after the first (compiling or cache-loading) call: the minimum over repeats per
problem, then the median over the problems of each finger count.  The whole-solve rows wire
the drivers into liu-li / htl for this process only (monkeypatching; no module is edited)
and report the harness's own clock (SolveResult.solve_s) and the wall time of solve().
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import subprocess
import sys
import tempfile
import timeit
from collections import defaultdict

from gfobench import algorithms
from gfobench.algorithms import gradient, htl, initial, maxdet_solver
from gfobench.algorithms import newton as old
from gfobench.algorithms.base import Deadline
from gfobench.kernels import drivers as new
from gfobench.problems.generators import generate
from gfobench.problems.grasp import is_singular, singular_direction


def per_call(f, budget=0.02, repeat=7):
    f()
    number = max(1, int(budget / max(timeit.timeit(f, number=1), 1e-7)))
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def table(title, rows):
    print(f"\n{title}")
    print(f"{'fingers':>7} {'count':>5} {'old us':>10} {'new us':>10} {'speed-up':>8}")
    for k in sorted(rows):
        o = statistics.median(a for a, _ in rows[k]) * 1e6
        n = statistics.median(b for _, b in rows[k]) * 1e6
        print(f"{k:>7} {len(rows[k]):>5} {o:>10.1f} {n:>10.2f} {o / n:>8.1f}")


def functions(problems, singular):
    ph1, nwt, asc = defaultdict(list), defaultdict(list), defaultdict(list)
    kw = dict(tol=1e-12, max_iter=100)
    for p in problems:
        y = old.htl_phase1(p.lmi, p.x0, p.V).y
        ph1[p.k].append((per_call(lambda p=p: old.htl_phase1(p.lmi, p.x0, p.V)),
                         per_call(lambda p=p: new.htl_phase1(p.lmi, p.x0, p.V, record=False))))
        nwt[p.k].append((
            per_call(lambda p=p, y=y: old.maxdet_newton(p.lmi, p.x0, p.V, p.weights, y,
                                                        deadline=Deadline(None), **kw)),
            per_call(lambda p=p, y=y: new.maxdet_newton(p.lmi, p.x0, p.V, p.weights, y,
                                                        deadline=Deadline(None),
                                                        record=False, **kw))))
    for p in singular:  # Algorithm 1 where it is used: singular grasps, from y(0) = 0
        asc[p.k].append((per_call(lambda p=p: old.min_eig_ascent(p.lmi, p.x0, p.V)),
                         per_call(lambda p=p: new.min_eig_ascent(p.lmi, p.x0, p.V,
                                                                 record=False))))
    table("htl_phase1 (random grasps)", ph1)
    table("maxdet_newton from the phase-I point (random grasps)", nwt)
    table("min_eig_ascent, h=None, y(0) = 0 (singular grasps)", asc)
    iters = [old.min_eig_ascent(p.lmi, p.x0, p.V).iterations for p in singular]
    print(f"  (Algorithm 1 steps: median {statistics.median(iters)}, max {max(iters)})")


def _is_singular(lmi, V):
    return new.singular_direction(lmi, V) is not None


def wire():
    """Swap the drivers into the solvers of this process."""
    initial.htl_phase1 = htl.htl_phase1 = gradient.htl_phase1 = new.htl_phase1
    initial.min_eig_ascent = gradient.min_eig_ascent = new.min_eig_ascent
    initial.singular_direction = new.singular_direction
    htl.is_singular = gradient.is_singular = _is_singular
    maxdet_solver.maxdet_newton = new.maxdet_newton


def unwire():
    initial.htl_phase1 = htl.htl_phase1 = gradient.htl_phase1 = old.htl_phase1
    initial.min_eig_ascent = gradient.min_eig_ascent = old.min_eig_ascent
    initial.singular_direction = singular_direction
    htl.is_singular = gradient.is_singular = is_singular
    maxdet_solver.maxdet_newton = old.maxdet_newton


def solves(problems, name):
    solver = algorithms.get(name, record=False)
    clock, wall = defaultdict(list), defaultdict(list)
    for p in problems:
        res = []
        for setup in (unwire, wire):
            setup()
            solver.solve(p)
            res.append((min(solver.solve(p).solve_s for _ in range(50)),
                        per_call(lambda p=p: solver.solve(p))))
        unwire()
        clock[p.k].append((res[0][0], res[1][0]))
        wall[p.k].append((res[0][1], res[1][1]))
    table(f"{name} solve: harness clock solve_s (initial point + Newton)", clock)
    table(f"{name} solve: wall time of Solver.solve (adds phi and history, off the clock)",
          wall)


def profile(problems):
    wire()
    solver = algorithms.get("liu-li", record=False)
    three = [p for p in problems if p.k == 3]
    pr = cProfile.Profile()
    pr.enable()
    for _ in range(300):
        for p in three:
            solver.run(p, None, start=None, tol=1e-12, max_iter=100, deadline=Deadline(None))
    pr.disable()
    unwire()
    print("\nprofile of liu-li run() on 3 fingers (kernels wired):")
    pstats.Stats(pr).sort_stats("tottime").print_stats(12)


def compile_times():
    code = ("import time; t = time.perf_counter(); import gfobench.kernels.drivers; "
            "print(time.perf_counter() - t)")
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        base = ("import time; t = time.perf_counter(); import numba, gfobench.algorithms.newton;"
                " print(time.perf_counter() - t)")
        run = [sys.executable, "-c"]
        t_base = float(subprocess.check_output(run + [base], env=env))
        t_cold = float(subprocess.check_output(run + [code], env=env))
        t_warm = float(subprocess.check_output(run + [code], env=env))
    print(f"\nimport of the drivers in a fresh process: empty cache {t_cold:.2f} s, cached "
          f"{t_warm:.2f} s (numba + gfobench.algorithms alone: {t_base:.2f} s)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--compile", action="store_true")
    args = ap.parse_args()
    problems = [p.prepare() for p in generate("random", count=30, seed=1)]
    singular = [p.prepare() for p in generate("singular", count=20, seed=1)]
    for p in problems + singular:
        _ = p.singular
    functions(problems, singular)
    for name in ("liu-li", "htl"):
        solves(problems, name)
    solves(singular, "liu-li")
    if args.profile:
        profile(problems)
    if args.compile:
        compile_times()


if __name__ == "__main__":
    main()
