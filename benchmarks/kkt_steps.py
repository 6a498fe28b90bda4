"""Newton steps and kernel times of maxdet-kkt, per finger count, against an older kernel.

Run: ``python benchmarks/kkt_steps.py [count] [repeats] [rev]``: ``count`` random grasps
per finger count 2-6 (generate("random", seed=1, fingers=(k,))), each kernel call
(units.solve, cold: x = 0) timed ``repeats`` times (median), the kernel of git revision
``rev`` (default HEAD: kernels/kkt.py and units.py at rev, loaded as modules of their own)
and the working tree's, interleaved grasp by grasp in one process.  Prints the step-count
distribution (median, p95, max) and the median kernel time per finger count, old and new.
"""

from __future__ import annotations

import importlib
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from gfobench.kernels import kkt, units
from gfobench.problems.generators import generate

ROOT = Path(__file__).resolve().parents[1]


def old_units(rev: str):
    """units.py (and the kkt.py it calls) of git revision ``rev``, as modules kkt_old and
    units_old in a temporary directory (their compiled code cached there)."""
    tmp = Path(tempfile.mkdtemp(prefix="kkt_old_"))
    for name in ("kkt", "units"):
        src = subprocess.run(["git", "show", f"{rev}:src/gfobench/kernels/{name}.py"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout
        src = src.replace("from gfobench.kernels import cones, kkt\n",
                          "from gfobench.kernels import cones\nimport kkt_old as kkt\n")
        src = src.replace("from gfobench.kernels import cones, dual_start, kkt\n",
                          "from gfobench.kernels import cones, dual_start\n"
                          "import kkt_old as kkt\n")
        (tmp / f"{name}_old.py").write_text(src)
    sys.path.insert(0, str(tmp))
    return importlib.import_module("units_old")


def kernel(mod, p, repeats: int) -> tuple[int, float, int]:
    """(steps, median seconds, status) of mod.solve on p from x = 0."""
    fl = p.flat
    args = (p.G, p.wrench, p.weights, p.positions, fl.model, fl.mu, fl.c, fl.off, fl.tau)
    rec, nu, w, info = np.empty((0, 0)), np.empty(6), np.empty(6), np.zeros(kkt.INFO_SIZE)
    x = np.zeros(p.n)
    times = []
    for _ in range(repeats + 1):
        x[:] = 0.0
        t0 = time.perf_counter()
        mod.solve(*args, x, 1e-9, 100, rec, nu, w, info)
        times.append(time.perf_counter() - t0)
    return int(info[kkt.I_ITER]), statistics.median(times[1:]), int(info[kkt.I_STATUS])


def dist(v: list[int]) -> str:
    a = np.asarray(v)
    return f"{np.median(a):5.1f} {np.percentile(a, 95):5.1f} {a.max():4d}"


def main(count: int = 100, repeats: int = 5, rev: str = "HEAD") -> None:
    old = old_units(rev)
    print(f"{'k':>2} {'grasps':>6} | steps old: median p95 max | new: median p95 max | "
          f"kernel us old    new   new/old | not optimal old new")
    for k in (2, 3, 4, 5, 6):
        ps = [p.prepare() for p in generate("random", count, seed=1, fingers=(k,))]
        so, sn, to, tn, bo, bn = [], [], [], [], 0, 0
        for p in ps:
            s, t, st = kernel(old, p, repeats)
            so.append(s)
            to.append(t)
            bo += st != kkt.OPTIMAL
            s, t, st = kernel(units, p, repeats)
            sn.append(s)
            tn.append(t)
            bn += st != kkt.OPTIMAL
        mo, mn = statistics.median(to) * 1e6, statistics.median(tn) * 1e6
        print(f"{k:>2} {len(ps):>6} | {dist(so):>22} | {dist(sn):>17} | "
              f"{mo:12.1f} {mn:6.1f} {mn / mo:7.2f} | {bo:>11} {bn:>3}")


if __name__ == "__main__":
    with threadpool_limits(limits=1):
        a = sys.argv[1:]
        main(int(a[0]) if a else 100, int(a[1]) if len(a) > 1 else 5,
             a[2] if len(a) > 2 else "HEAD")
