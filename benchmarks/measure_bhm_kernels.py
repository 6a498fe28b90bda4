"""Old (numpy/scipy) vs new (numba) BHM, full projection vs Li-Qin, per number of fingers.

    python benchmarks/measure_bhm_kernels.py            # the table (markdown) on stdout
    python benchmarks/measure_bhm_kernels.py --compile  # first-call time in this process
    python benchmarks/measure_bhm_kernels.py --deadlines  # wall time against time_limit

Every timing is a timeit loop after a first (compiling) call: the median over REPEAT rounds of
the per-call time, ``number`` calls per round from ``Timer.autorange``; BLAS on one thread (as
the CLI and the benchmark suite).  "step" is the cost of one flow iteration, (t(K) - t(0)) / K
with tol = -1 (no early stop) from the start point; "solve" is ``Solver.solve`` with the
off-line part cached (on-line: initial point, B2, projection build, flow); "BHM on-line" is
the projection build plus the flow from the initial point (what BHM adds to it).
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
import timeit

import numpy as np
from threadpoolctl import threadpool_limits

from gfobench.algorithms import bhm as old
from gfobench.algorithms.base import Deadline
from gfobench.algorithms.bhm import BHM
from gfobench.algorithms.bhm_liqin import BHMLiQin, liqin_offline, liqin_projection
from gfobench.algorithms.bhm_structure import balance_matrix, balance_rows
from gfobench.algorithms.initial import initial_point
from gfobench.kernels import bhm_drivers as kd
from gfobench.kernels.bhm_solvers import BHMKernel, BHMLiQinKernel
from gfobench.problems.contact import Contact
from gfobench.problems.generators import generate
from gfobench.problems.problem import GraspProblem

REPEAT = 5
STEP_K = 20


def sphere_fingers(k: int, model: str, radius: float = 0.1) -> GraspProblem:
    """k contacts of one model on a sphere at Fibonacci points (no symmetry), holding 1 kg."""
    contacts = []
    for i in range(k):
        z = 1.0 - (2.0 * i + 1.0) / k
        r, phi = math.sqrt(1.0 - z * z), math.pi * (3.0 - math.sqrt(5.0)) * i
        p = radius * np.array([r * math.cos(phi), r * math.sin(phi), z])
        contacts.append(Contact.create(p, -p, model, 0.5, 0.01 if model == "SFCE" else None,
                                       index=i))
    return GraspProblem(tuple(contacts), np.array([0, 0, -9.81, 0, 0, 0]), None,
                        f"{model.lower()}-{k}f")


def grasps() -> list[GraspProblem]:
    out = [generate("random", 1, seed=5, fingers=(k,))[0] for k in (3, 4, 6)]
    out += [sphere_fingers(k, m) for m in ("PCWF", "SFCE") for k in (3, 4, 6, 8, 10)]
    return out


def per_call(fn) -> float:
    fn()  # the first (compiling) call
    t = timeit.Timer(fn)
    number, _ = t.autorange()
    return statistics.median(t.repeat(REPEAT, number)) / number


def _flow(flow, P, cert, p, st, x0, K: int, tol: float = -1.0):
    return flow(st.vec_Q(x0), st.wp(p.weights), P, l0=st.l0, read_x=st.read_x, Wi=None,
                tol=tol, max_iter=K, deadline=Deadline(None), t_start=time.perf_counter(),
                certify=cert)


def step_time(flow, P, cert, p, st, x0) -> float:
    it = _flow(flow, P, cert, p, st, x0, STEP_K).iterations
    return (per_call(lambda: _flow(flow, P, cert, p, st, x0, STEP_K))
            - per_call(lambda: _flow(flow, P, cert, p, st, x0, 0))) / max(it, 1)


def measure(p: GraspProblem) -> dict:
    off = liqin_offline(p)
    st = off.structure
    G, _ = balance_rows(p)
    B2 = balance_matrix(st, G)
    x0 = initial_point(p).x
    row = {"grasp": p.name, "k": p.k, "n": p.n, "m": off.B1.shape[0] + B2.shape[0]}
    row["build full old"] = per_call(lambda: old.full_projection(off.B1, B2))
    row["build full new"] = per_call(lambda: kd.full_projection(off.B1, B2))
    row["build lq old"] = per_call(lambda: liqin_projection(off, B2))
    row["build lq new"] = per_call(lambda: kd.liqin_projection(off, B2))
    c_old, c_new = old.newton_gap(st, p.V, p.weights, None), kd.newton_gap(st, p.V, p.weights,
                                                                             None)
    row["step full old"] = step_time(old.bhm_flow, old.full_projection(off.B1, B2), c_old, p,
                                     st, x0)
    row["step full new"] = step_time(kd.bhm_flow, kd.full_projection(off.B1, B2), c_new, p,
                                     st, x0)
    row["step lq old"] = step_time(old.bhm_flow, liqin_projection(off, B2), c_old, p, st, x0)
    row["step lq new"] = step_time(kd.bhm_flow, kd.liqin_projection(off, B2), c_new, p, st, x0)
    flows = {"full old": (old.bhm_flow, lambda: old.full_projection(off.B1, B2), c_old),
             "full new": (kd.bhm_flow, lambda: kd.full_projection(off.B1, B2), c_new),
             "lq old": (old.bhm_flow, lambda: liqin_projection(off, B2), c_old),
             "lq new": (kd.bhm_flow, lambda: kd.liqin_projection(off, B2), c_new)}
    for key, (flow, build, cert) in flows.items():  # the on-line BHM part: build + flow
        row[f"bhm {key}"] = per_call(lambda f=flow, b=build, c=cert: _flow(f, b(), c, p, st, x0,
                                                                            5000, 1e-11))
    for key, solver in (("full old", BHM()), ("full new", BHMKernel()),
                        ("lq old", BHMLiQin()), ("lq new", BHMLiQinKernel())):
        r = solver.solve(p)
        assert r.status == "optimal", (p.name, key, r.message)
        row[f"iters {key}"] = r.iterations
        row[f"solve {key}"] = per_call(lambda s=solver: s.solve(p))
    return row


def _ms(t: float) -> str:
    return f"{t * 1e3:.3g}"


def _pair(r: dict, key: str) -> str:
    return f"{_ms(r[key + ' old'])} / {_ms(r[key + ' new'])}"


def table_old_new(rows: list[dict]) -> str:
    """Old (numpy/scipy) / new (numba), ms per call."""
    lines = ["| grasp | n | m | build full | build LQ | step full | step LQ | BHM full | BHM LQ "
             "| solve full | solve LQ | iters |", "|" + "---|" * 12]
    for r in rows:
        cells = [_pair(r, f"{what} {proj}") for what in ("build", "step", "bhm", "solve")
                 for proj in ("full", "lq")]
        lines.append(f"| {r['grasp']} | {r['n']} | {r['m']} | " + " | ".join(cells)
                     + f" | {r['iters lq old']}/{r['iters lq new']} |")
    return "\n".join(lines)


def table_full_liqin(rows: list[dict]) -> str:
    """Full / Li-Qin, ms, and the ratio (new kernels; the old ratio in brackets)."""
    lines = ["| grasp | k | n | m | build full / LQ | ratio | step full / LQ | ratio "
             "| BHM on-line full / LQ | ratio | solve full / LQ | ratio |", "|" + "---|" * 12]
    for r in rows:
        cells = []
        for what in ("build", "step", "bhm", "solve"):
            f, q = r[f"{what} full new"], r[f"{what} lq new"]
            cells += [f"{_ms(f)} / {_ms(q)}",
                      f"{f / q:.3g}x ({r[f'{what} full old'] / r[f'{what} lq old']:.3g}x)"]
        lines.append(f"| {r['grasp']} | {r['k']} | {r['n']} | {r['m']} | " + " | ".join(cells)
                     + " |")
    return "\n".join(lines)


def first_calls() -> None:
    """Time to the first finished solve of every kernel path (compiles, or loads the cache)."""
    from gfobench.problems.paper import example1

    p = example1()
    t0 = time.perf_counter()
    for solver in (BHMKernel(), BHMLiQinKernel(), BHMLiQinKernel(barrier="inverse"),
                   BHMLiQinKernel(barrier="inverse", step="fixed")):
        assert solver.solve(p, max_iter=100_000).status == "optimal"
    assert BHMKernel().solve(p, time_limit=60.0).status == "optimal"  # panels, chunks
    kd.newton_gap(liqin_offline(p).structure, p.V, p.weights, None)(np.eye(p.n))
    print(f"first solves (all kernel paths): {time.perf_counter() - t0:.2f} s")


def deadlines() -> None:
    """Solver.solve's clock (setup + on-line; not the history it builds off the clock) against
    time_limit; tol < 0, so only the clock stops the flow."""
    from gfobench.problems.paper import example1

    cases = [("example1", example1(), BHMLiQinKernel(barrier="inverse", step="fixed")),
             ("pcwf-10f", sphere_fingers(10, "PCWF"), BHMLiQinKernel(step="fixed")),
             ("sfce-10f full", sphere_fingers(10, "SFCE"), BHMKernel(step="fixed"))]
    print("| grasp | time limit ms | time ms (max of 5) | status | 1.2 x + 5 ms holds |")
    print("|---|---|---|---|---|")
    for name, p, solver in cases:
        solver.solve(p, max_iter=10)  # compile, cache the off-line part
        for limit in (0.002, 0.005, 0.02, 0.1, 0.5):
            walls, statuses = [], set()
            for _ in range(5):
                r = solver.solve(p, tol=-1.0, max_iter=10**9, time_limit=limit)
                walls.append(r.time_s)
                statuses.add(r.status)
            ok = max(walls) <= 1.2 * limit + 0.005
            print(f"| {name} | {limit * 1e3:g} | {max(walls) * 1e3:.2f} | "
                  f"{', '.join(sorted(statuses))} | {'yes' if ok else 'NO'} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--compile", action="store_true")
    ap.add_argument("--deadlines", action="store_true")
    args = ap.parse_args()
    if args.compile:
        first_calls()
        return
    if args.deadlines:
        with threadpool_limits(limits=1):
            deadlines()
        return
    with threadpool_limits(limits=1):
        rows = [measure(p) for p in grasps()]
    print(f"times in ms per call; {platform.processor() or platform.machine()}, "
          f"python {sys.version.split()[0]}, numpy {np.__version__}, 1 BLAS thread\n")
    print("old / new:\n")
    print(table_old_new(rows))
    print("\nfull / Li-Qin:\n")
    print(table_full_liqin(rows))


if __name__ == "__main__":
    main()
