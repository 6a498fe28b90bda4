"""Median solve times of maxdet-kkt against socp-clarabel and cvxpy-clarabel, same run.

Run: ``python benchmarks/measure_maxdet_kkt.py [repeats] [count]``.  Grasps:
generate("random", count, seed=1) (count 20 by default) filtered by finger count.  Each
time is the median over the grasps of the per-grasp median of ``repeats`` calls, after a
first (compiling, caching) call.  "cold": a new solver per call (``MaxDetKKT().solve(p)``,
``gfobench.solve(p, name)``); "reused": one solver instance (off-line cache warm);
"clock": the harness's own time_s (setup + run); "kernel": units.solve on the problem's
arrays.  Grasp data (G) is computed once per problem, off the clock, as in the harness.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

import gfobench
from gfobench import algorithms
from gfobench.algorithms.maxdet_kkt import MaxDetKKT
from gfobench.kernels import kkt, units
from gfobench.problems.generators import generate


def median_time(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def kernel_call(p):
    """units.solve on the problem's arrays: the kernel without the Python layer."""
    fl = p.flat
    args = (p.G, p.wrench, p.weights, p.positions, fl.model, fl.mu, fl.c, fl.off, fl.tau)
    rec, nu, w, info = np.empty((0, 0)), np.empty(6), np.empty(6), np.zeros(kkt.INFO_SIZE)
    x = np.zeros(p.n)

    def call():
        x[:] = 0.0
        units.solve(*args, x, 1e-9, 100, rec, nu, w, info)

    return call


def main(repeats: int = 200, count: int = 20) -> None:
    problems = generate("random", count=count, seed=1)
    reused = {name: algorithms.get(name) for name in ("maxdet-kkt", "socp-clarabel",
                                                      "cvxpy-clarabel")}
    rows = {}
    for k in (3, 6):
        ps = [p.prepare() for p in problems if p.k == k]
        t = {key: [] for key in ("kernel", "kkt cold", "kkt reused", "kkt clock", "socp cold",
                                 "socp reused", "cvxpy cold", "cvxpy reused")}
        for p in ps:
            t["kernel"].append(median_time(kernel_call(p), repeats))
            t["kkt cold"].append(median_time(lambda p=p: MaxDetKKT().solve(p), repeats))
            t["kkt reused"].append(median_time(lambda p=p: reused["maxdet-kkt"].solve(p),
                                               repeats))
            t["kkt clock"].append(statistics.median(  # the harness's own clock (time_s)
                [reused["maxdet-kkt"].solve(p).time_s for _ in range(repeats)]))
            few = max(5, repeats // 20)
            t["socp cold"].append(median_time(lambda p=p: gfobench.solve(p, "socp-clarabel"),
                                              few))
            t["socp reused"].append(median_time(lambda p=p: reused["socp-clarabel"].solve(p),
                                                few))
            t["cvxpy cold"].append(median_time(lambda p=p: gfobench.solve(p, "cvxpy-clarabel"),
                                               few))
            t["cvxpy reused"].append(median_time(lambda p=p: reused["cvxpy-clarabel"].solve(p),
                                                 few))
        rows[k] = {key: statistics.median(v) * 1e6 for key, v in t.items()}
        rows[k]["grasps"] = len(ps)
        rows[k]["steps"] = statistics.median(reused["maxdet-kkt"].solve(p).iterations for p in ps)
    keys = list(rows[3])
    print(f"{'us (median)':>14} " + " ".join(f"{k:>13}" for k in keys))
    for k, row in rows.items():
        print(f"{k:>2} fingers     " + " ".join(f"{row[key]:13.1f}" for key in keys))
    for k, row in rows.items():
        print(f"{k} fingers: cvxpy-clarabel / maxdet-kkt (cold) = "
              f"{row['cvxpy cold'] / row['kkt cold']:.0f}x, socp-clarabel / maxdet-kkt = "
              f"{row['socp cold'] / row['kkt cold']:.0f}x")


if __name__ == "__main__":
    with threadpool_limits(limits=1):
        main(*(int(a) for a in sys.argv[1:3]))
