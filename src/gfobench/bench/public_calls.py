"""The public real-time calls on the user's clock, beside their compiled kernels (stored
by ``gfobench run`` as ``OUT/public_calls.json``; ``benchmarks/measure_public_calls.py``
prints it).

Every time is ``time.perf_counter()`` around one public call after a warm-up, BLAS single
threaded; calls under comparison are interleaved (each round times every call once per
grasp or step, in a fresh random order each time), so a drift of the shared machine hits
them alike.  "kernel" is the compiled Newton alone (``kernels.units.solve`` on the grasp's
arrays, or ``kernels.control.step_packed`` for a step: grasp map, Newton and the
harness's check); "kernel (A/A)" times the same kernel again under a second name: its
ratio to "kernel" is the run's noise floor.  A ratio is the median over rounds of the
ratio of the per-round medians, with a 95 % bootstrap interval over rounds.  The yardstick
is ``cvxpy-clarabel`` through one reused solver on the same grasps, interleaved with the
rest; the controller's ratios divide the faster of its two solve times (below) by the
step's median and p99.  The solves are timed twice: after other calls (each call
interleaved with the other four: after a cvxpy call, whose milliseconds of Python evict
the caches, a 3-finger kernel takes twice as long, measured) and back-to-back (each call
on the 12 grasps in a row, as a loop of solves or a user's ``perf_counter`` loop runs it;
rounds in a fresh order).

Grasps: 3 PCWF fingers and 6 SFCE fingers on the random set's geometry
(``generate("random", ..., fingers=(k,))``, contact models replaced, mu 0.5, mu_t 0.02 m);
the controller steps along the paper's rolling trajectory (3 PCWF fingers) and a 6-finger
SFCE version of it; the batch: 1,000 three-finger problems given as a list (50 random
grasps with mixed contact models, each 20 times as a fresh GraspProblem: no derived data
cached), against the Newton kernel called grasp by grasp (its dispatch included); its
``parallel=True`` speed-up beside the host's ceiling at that time: two processes running
the serial batch at once do 2 x serial / their time of the work of one (the shared VM's
second core is at times slower, measured: then no threading reaches 2x).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, partial
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numba
import numpy as np
from threadpoolctl import threadpool_limits

import gfobench
from gfobench import GraspController, solve_batch
from gfobench.algorithms import get
from gfobench.algorithms.worker.messages import Elapsed
from gfobench.algorithms.worker.process import WorkerProcess, WorkerSpec
from gfobench.bench.config import PUBLIC_ROUNDS
from gfobench.bench.store.storage import write_json
from gfobench.kernels import kkt, units
from gfobench.kernels.control import step_packed
from gfobench.problems.contact import Contact
from gfobench.problems.generators import generate
from gfobench.problems.problem import GraspProblem
from gfobench.problems.trajectory import Trajectory, trajectory

TOL = 1e-6
TWIN_LIMIT_S = 60.0  # s for the twin's batch (about 25 ms) before it is given up
SIX = np.array([(0.3 * (-1) ** i, v) for i, v in enumerate((0.0, 1.2, 2.0, 3.3, 4.1, 5.3))])


def with_model(p: GraspProblem, model: str) -> GraspProblem:
    contacts = tuple(Contact.create(c.position, c.normal, model, 0.5,
                                    0.02 if model == "SFCE" else None, c.tangent, index=i)
                     for i, c in enumerate(p.contacts))
    return GraspProblem(contacts, p.wrench, None, p.name)


def kernel_of(p: GraspProblem) -> Callable[[], object]:
    fl = p.flat
    args = (p.G, p.wrench, p.weights, p.positions, fl.model, fl.mu, fl.c, fl.off, fl.tau)
    rec, nu, w, info = np.empty((0, 0)), np.empty(6), np.empty(6), np.zeros(kkt.INFO_SIZE)
    x = np.zeros(p.n)

    def call():
        x[:] = 0.0
        units.solve(*args, x, TOL, 100, rec, nu, w, info, np.inf)
    return call


def interleaved(calls: dict[str, list[Callable[[], object]]], rounds: int,
                back_to_back: bool = False) -> dict[str, np.ndarray]:
    """times[name][round, j]: call j of ``name`` in each round, the names in a fresh random
    order for every (round, j): a fixed rotation would put one name always after another
    (its caches warm) and bias an A/A pair.  ``back_to_back``: each round times every name
    on all its j in a row (as a loop of calls runs it), the names in a fresh random order
    for every round."""
    names = list(calls)
    rng = np.random.default_rng(1)
    for fns in calls.values():
        for fn in fns:
            fn()  # warm-up: compiled code, caches
    m = len(next(iter(calls.values())))
    times = {name: np.empty((rounds, m)) for name in names}
    for r in range(rounds):
        order = [(name, j) for name in rng.permutation(names) for j in range(m)] \
            if back_to_back else [(name, j) for j in range(m) for name in rng.permutation(names)]
        for name, j in order:
            fn = calls[name][j]
            t0 = time.perf_counter()
            fn()
            times[name][r, j] = time.perf_counter() - t0
    return times


def ratio(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
    """median over rounds of median(a) / median(b) per round, 95 % bootstrap interval."""
    per = np.median(a, axis=1) / np.median(b, axis=1)
    boot = [np.median(rng.choice(per, per.size)) for _ in range(2000)]
    return float(np.median(per)), float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))


def solves(k: int, model: str, rounds: int, rng) -> dict:
    """The cold solves' table twice: "after other calls" (every call interleaved with the
    other four, cvxpy's 3-8 ms of Python among them: the caches cold) at the top level,
    and "back-to-back" (each call on the 12 grasps in a row, as a loop of solves runs)."""
    ps = [with_model(p, model).prepare() for p in generate("random", 12, 1, fingers=(k,))]
    reused = get("maxdet-kkt")
    cvx = get("cvxpy-clarabel")
    calls: dict[str, list[Callable[[], object]]] = {
        "kernel": [kernel_of(p) for p in ps],
        "kernel (A/A)": [kernel_of(p) for p in ps],
        "gfobench.solve": [partial(gfobench.solve, p, tol=TOL) for p in ps],
        "Solver.solve": [partial(reused.solve, p, tol=TOL) for p in ps],
        "cvxpy-clarabel": [partial(cvx.solve, p, tol=TOL) for p in ps],
    }
    steps = [reused.solve(p, tol=TOL).iterations for p in ps]
    return {**_solve_stats(interleaved(calls, rounds), rng),
            "newton steps (median)": statistics.median(steps),
            "back-to-back": _solve_stats(interleaved(calls, rounds, back_to_back=True), rng)}


def _solve_stats(t: dict[str, np.ndarray], rng) -> dict[str, Any]:
    out: dict[str, Any] = {name: float(np.median(v)) * 1e6 for name, v in t.items()}
    out["A/A"] = ratio(t["kernel (A/A)"], t["kernel"], rng)
    out["wall / kernel"] = ratio(t["gfobench.solve"], t["kernel"], rng)
    out["cvxpy / gfobench.solve"] = ratio(t["cvxpy-clarabel"], t["gfobench.solve"], rng)
    return out


def controller(k: int, rounds: int, rng) -> dict:
    traj = trajectory() if k == 3 else Trajectory(start=SIX, mass=1.2)
    models = ["PCWF"] * 3 if k == 3 else ["SFCE"] * 6
    mu_t = None if k == 3 else [0.02] * 6
    hand = GraspController(models, 0.5, mu_torsion=mu_t, tol=TOL)
    arrays = [traj.contact_arrays(s) for s in range(0, len(traj), 4)]
    f = traj.wrench
    # the kernel with its own warm state (copies of the controller's two buffers)
    kx, kfb, kib = np.zeros(hand.n), hand._fb.copy(), hand._ib.copy()
    kforces = np.empty((hand.k, 4))

    def kernel(P, N, T):
        return step_packed(P, N, T, f, kx, TOL, 100, np.inf, kfb, kib, kforces)

    t = interleaved({"step_packed kernel": [partial(kernel, *a) for a in arrays],
                     "GraspController.step": [partial(hand.step, a[0], a[1], f, a[2])
                                              for a in arrays]}, rounds)
    wall, kern = t["GraspController.step"], t["step_packed kernel"]
    return {"step median": float(np.median(wall)) * 1e6,
            "step p99": float(np.percentile(wall, 99)) * 1e6,
            "kernel median": float(np.median(kern)) * 1e6,
            "wall / kernel": ratio(wall, kern, rng),
            "newton steps (median)": float(np.median([hand.step(a[0], a[1], f, a[2]).iterations
                                                      for a in arrays[:200]]))}


def batch_problems() -> list[GraspProblem]:
    """The batch: 50 random 3-finger grasps, each 20 times as a fresh GraspProblem."""
    base = generate("random", 50, 7, fingers=(3,))
    return [GraspProblem(p.contacts, p.wrench, p.e0, p.name) for p in base * 20]


@dataclass(frozen=True)
class TwinBatch:
    """A worker request (algorithms/worker/): one serial ``solve_batch`` of the batch, its
    seconds replied; the second process of the two-process ceiling."""

    def serve(self, conn: Connection, solvers: dict) -> None:
        ps = _twin_problems()
        t0 = time.perf_counter()
        solve_batch(ps, tol=TOL)
        conn.send(Elapsed(time.perf_counter() - t0))


@cache
def _twin_problems() -> list[GraspProblem]:
    return batch_problems()


def batch(rounds: int, rng) -> dict:
    """The batch against its kernel grasp by grasp, parallel=True against serial, and the
    host's ceiling for the speed-up: this process and a twin worker each running the
    serial batch at once, 2 x serial / that time (left out if the twin does not start or
    a reply of it is lost); all interleaved."""
    ps = batch_problems()
    kernels = [kernel_of(GraspProblem(p.contacts, p.wrench, p.e0, p.name).prepare())
               for p in ps]  # G computed off the clock
    twin = WorkerProcess(WorkerSpec(("maxdet-kkt",), stop_late=False), "twin")

    def kernel_all():
        for fn in kernels:
            fn()

    lost: list[object] = []  # a reply that was not the twin's time: no ceiling

    def two_processes():  # this process and the twin, each one serial batch, at once
        twin.send(TwinBatch())
        solve_batch(ps, tol=TOL)
        reply = twin.receive(TWIN_LIMIT_S, TWIN_LIMIT_S)
        if not isinstance(reply, Elapsed):
            lost.append(reply)

    calls = {"kernel (one core)": [kernel_all],
             "solve_batch": [lambda: solve_batch(ps, tol=TOL)],
             "solve_batch parallel": [lambda: solve_batch(ps, tol=TOL, parallel=True)]}
    try:
        if not twin.ensure_ready():
            twin.send(TwinBatch())  # its warm-up
            if isinstance(twin.receive(TWIN_LIMIT_S, TWIN_LIMIT_S), Elapsed):
                calls["two processes"] = [two_processes]
        t = interleaved(calls, rounds)
    finally:
        twin.stop()
    B = len(ps)
    ceiling = {} if "two processes" not in t or lost else {
        "two-process ceiling": tuple(2.0 * v for v in ratio(t["solve_batch"],
                                                            t["two processes"], rng)),
        "parallel / ceiling": tuple(v / 2.0 for v in ratio(t["two processes"],
                                                           t["solve_batch parallel"], rng))}
    return {"per grasp, kernel us": float(np.median(t["kernel (one core)"])) / B * 1e6,
            "per grasp, solve_batch us": float(np.median(t["solve_batch"])) / B * 1e6,
            "per grasp, parallel us": float(np.median(t["solve_batch parallel"])) / B * 1e6,
            "solve_batch / kernel": ratio(t["solve_batch"], t["kernel (one core)"], rng),
            "parallel speed-up": ratio(t["solve_batch"], t["solve_batch parallel"], rng),
            "threads": numba.get_num_threads(), **ceiling}


PUBLIC_CALLS = "public_calls.json"


def measure(rounds: int = PUBLIC_ROUNDS) -> dict:
    """Every table of the module docstring, single-threaded BLAS, ``rounds`` rounds for
    the solves (a sixth of them for the steps and the batch)."""
    rng = np.random.default_rng(0)
    with threadpool_limits(limits=1):
        res = {"3 PCWF solve": solves(3, "PCWF", rounds, rng),
               "6 SFCE solve": solves(6, "SFCE", rounds, rng),
               "3 PCWF step": controller(3, max(3, rounds // 6), rng),
               "6 SFCE step": controller(6, max(3, rounds // 6), rng),
               "batch 1000 x 3": batch(max(3, rounds // 6), rng)}
    for s, k in (("3 PCWF step", "3 PCWF solve"), ("6 SFCE step", "6 SFCE solve")):
        cvx = min(res[k]["cvxpy-clarabel"],  # the faster of cvxpy's two timings
                  res[k]["back-to-back"]["cvxpy-clarabel"])
        res[s]["cvxpy solve / step median"] = cvx / res[s]["step median"]
        res[s]["cvxpy solve / step p99"] = cvx / res[s]["step p99"]
    return {"rounds": rounds, "tol": TOL, "tables": res}


def collect(out: Path, rerun: bool, rounds: int = PUBLIC_ROUNDS) -> None:
    """``measure`` into ``OUT/public_calls.json`` unless it is there already."""
    path = Path(out) / PUBLIC_CALLS
    if path.exists() and not rerun:
        return
    write_json(measure(rounds), path)
