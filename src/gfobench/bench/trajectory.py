"""The trajectory experiment (the paper's real-time claim, Section V and Table I).

Along the ``trajectory`` set (the rolling experiment: 8 s at 1 kHz), each algorithm rebuilds
the grasp data of every control step (``traj.problem(step)``: the kinematics, timed, part of
the per-step latency) and solves it warm-started from the previous step's forces, so the
initial-point method runs only at the first step.  Latency = kinematics + setup + solve.

Control rate: every algorithm gets the same wall-clock budget per pass
(``RunConfig.trajectory_budget_s``).  A probe of a few warm-started steps estimates the
cost of one step; the pass then runs at the highest rate 1000 / s Hz, s in ``STRIDES``,
whose steps fit the budget (fast algorithms: the full 8000 steps at 1 kHz; slow ones: a
lower rate, i.e. every s-th step, each warm-started from the previous *computed* step).
The rate is stored per row (``rate_hz``).  Every ``REFERENCE_STRIDE``-th step (100 steps at
1 kHz) is on every rate's grid; only there is a reference optimum computed (once, shared by
all algorithms) and a gap measured.  One tolerance setting is used: ``mid`` if the run has
it, else its first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gfobench.algorithms.base import Solver
from gfobench.bench import storage
from gfobench.bench.measure import Check, ReferenceCache, check, gc_paused, measure
from gfobench.bench.schema import TRAJECTORY
from gfobench.bench.settings import Setting
from gfobench.problems.trajectory import Trajectory, trajectory

STRIDES: tuple[int, ...] = (1, 2, 4, 5, 8, 10, 16, 20, 40, 80, 160, 400, 800)
REFERENCE_STRIDE = 80  # every stride divides it or is a multiple of it
QUICK_REFERENCE_STRIDE = 400
DEADLINE_S = 1e-3  # the 1 kHz control loop's deadline
PROBE_STEPS = 3
PROBE_AT = (0.1, 0.3, 0.5, 0.7, 0.9)  # where along the trajectory the probe samples
PROBE_TRIM = 2  # largest probe samples left out of the mean
SAFETY = 1.3  # margin on the probe's estimate
PASS_CAP = 2.0  # a pass that runs past PASS_CAP budgets stops (a later run resumes it)
PROGRESS_EVERY = 50  # steps per progress-bar update


@dataclass
class Pass:
    """One algorithm along the trajectory at one control rate."""

    algorithm: str
    stride: int = 1
    done: bool = False
    step_cost_s: float = math.nan  # probe estimate of one step's wall time
    probed: bool = False  # the stride is decided (probed, or kept from a partial pass)
    resume_at: int = 0  # index into the pass's steps where measuring (re)starts
    x_prev: np.ndarray | None = None  # warm start of the step at resume_at


@dataclass
class TrajectoryPlan:
    traj: Trajectory
    setting: Setting
    table: storage.Table
    passes: list[Pass]
    full_rate_hz: float
    budget_s: float
    rerun: bool
    reference_stride: int = REFERENCE_STRIDE

    @property
    def pending_steps(self) -> int:
        return sum(len(self.steps(p)) - p.resume_at for p in self.passes if not p.done)

    def steps(self, p: Pass) -> range:
        return range(0, len(self.traj), p.stride)


def reference_stride(config) -> int:
    return QUICK_REFERENCE_STRIDE if config.quick else REFERENCE_STRIDE


def trajectory_setting(config) -> Setting:
    """The run's ``mid`` setting if it has one, else its first."""
    return config.setting("mid" if "mid" in config.settings else config.settings[0])


def load_trajectory(rate_hz: float = 1000.0) -> Trajectory:
    """The rolling experiment of the ``trajectory`` set (three fingers, 8 s)."""
    return trajectory(rate=rate_hz)


def info(config) -> dict:
    """What the report needs to know about the trajectory experiment (stored metadata)."""
    traj = load_trajectory()
    return {"budget_s": config.trajectory_budget_s, "strides": list(STRIDES),
            "steps": len(traj), "rate_hz": rate_of(traj), "pass_cap": PASS_CAP,
            "reference_stride": reference_stride(config), "deadline_s": DEADLINE_S,
            "setting": trajectory_setting(config).name}


def rate_of(traj) -> float:
    t = np.asarray(traj.times, float)
    return float(1.0 / np.median(np.diff(t))) if t.size > 1 else 1.0


def plan_trajectory(config, algs: Sequence[str], out: Path) -> TrajectoryPlan:
    """Which passes are still to run.  A complete stored pass is kept; a partial one (a run
    killed mid-pass) resumes after its last stored step, warm-started from its stored x."""
    traj = load_trajectory()
    setting = trajectory_setting(config)
    table = storage.Table(out, TRAJECTORY)
    plan = TrajectoryPlan(traj, setting, table, [], rate_of(traj), config.trajectory_budget_s,
                          config.rerun, reference_stride(config))
    stored: dict[str, dict[int, dict]] = {}
    for row in table.rows():
        if row["settings"] == setting.name:
            stored.setdefault(row["algorithm"], {})[row["step"]] = row
    n = len(traj)
    for a in algs:
        p = Pass(a)
        rows = stored.get(a, {})
        if rows and not config.rerun:
            stride = max(1, round(plan.full_rate_hz / next(iter(rows.values()))["rate_hz"]))
            grid = list(range(0, n, stride))
            if sorted(rows) == grid[: len(rows)]:  # a prefix of the pass: keep it
                p.stride, p.done = stride, len(rows) == len(grid)
                p.resume_at = len(rows)
                p.probed = True
                last = rows[grid[len(rows) - 1]]["x"]
                p.x_prev = np.asarray(last, float) if last else None
        if p.resume_at == 0:
            table.discard([(a, setting.name, s) for s in rows])
        plan.passes.append(p)
    return plan


def _probe_cost(plan: TrajectoryPlan, solver, stride: int) -> float:
    """Mean wall time of a warm-started step ``stride`` after a solved one, sampled along
    the trajectory (the contacts move fastest mid-way), verification included."""
    n, costs = len(plan.traj), []
    for where in PROBE_AT:
        a = min(int(where * (n - 1)), n - 1 - PROBE_STEPS * stride)
        x_prev = measure(solver, plan.traj.problem(max(a, 0)), plan.setting).x
        for i in range(1, PROBE_STEPS + 1):
            step = min(max(a, 0) + i * stride, n - 1)
            t0 = time.perf_counter()
            problem = plan.traj.problem(step)
            res = measure(solver, problem, plan.setting, start=x_prev)
            check(problem, res, None, plan.setting.tol)
            costs.append(time.perf_counter() - t0)
            if res.x is not None:
                x_prev = res.x
    # the budget is about the total, so a mean; trimmed of the largest samples, which on a
    # busy machine are scheduler hiccups rather than the algorithm
    kept = np.sort(costs)[: max(1, len(costs) - PROBE_TRIM)]
    return float(np.mean(kept))


def _probe(plan: TrajectoryPlan, p: Pass, solver) -> None:
    """Pick the highest control rate whose steps fit the budget: probe at stride 1, jump to
    the stride that estimate asks for, and probe again there (warm starts farther apart
    cost more iterations) until the estimate fits."""
    measure(solver, plan.traj.problem(0), plan.setting)  # warm-up: caches, imports
    n = len(plan.traj)

    def fits(stride: int, cost: float) -> bool:
        return math.ceil(n / stride) * cost * SAFETY <= plan.budget_s

    i, cost = 0, _probe_cost(plan, solver, STRIDES[0])
    while True:
        if fits(STRIDES[i], cost) or i == len(STRIDES) - 1:
            break
        i = next((j for j in range(i + 1, len(STRIDES)) if fits(STRIDES[j], cost)),
                 len(STRIDES) - 1)
        cost = _probe_cost(plan, solver, STRIDES[i])
    p.stride, p.step_cost_s, p.probed = STRIDES[i], cost, True


def _check(plan: TrajectoryPlan, refs: ReferenceCache, problem, res, step: int) -> Check:
    """Verified against the step's reference on the reference grid, else balance/cones."""
    entry = refs.get(("trajectory", step), problem) if step % plan.reference_stride == 0 \
        else None
    c = check(problem, res, entry, plan.setting.tol)
    return c if entry is not None else Check(c.status, False, c.gap, c.balance_residual,
                                             c.cone_margin, c.harness_error)


def run_pass(plan: TrajectoryPlan, p: Pass, solver: Solver, refs: ReferenceCache,
             progress: Callable[[str, int], None] | None = None) -> int:
    """Run one algorithm along the trajectory; rows go to the plan's table."""
    s, traj = plan.setting, plan.traj
    rate = plan.full_rate_hz / p.stride
    x_prev = p.x_prev
    rows: list[dict] = []
    times = np.asarray(traj.times, float)
    count = 0
    t_pass = time.perf_counter()
    for step in plan.steps(p)[p.resume_at:]:
        if time.perf_counter() - t_pass > PASS_CAP * plan.budget_s:
            break  # the probe was far off: keep the run's time bounded; resumable
        with gc_paused():  # kinematics and solve: one control step, timed as a whole
            t0 = time.perf_counter()
            problem = traj.problem(step)
            kin = time.perf_counter() - t0
            res = measure(solver, problem, s, start=x_prev)
        c = _check(plan, refs, problem, res, step)
        normals = (res.x[problem.normal_index] if res.x is not None
                   else np.full(problem.k, math.nan))
        rows.append({
            "algorithm": p.algorithm, "settings": s.name, "rate_hz": float(rate),
            "step": int(step), "t": float(times[step]), "kinematics_s": float(kin),
            "setup_s": float(res.setup_s), "solve_s": float(res.solve_s),
            "latency_s": float(kin + res.setup_s + res.solve_s), "status": str(c.status),
            "verified": bool(c.verified), "iterations": int(res.iterations),
            "objective": float(res.objective), "gap": float(c.gap), "warm": x_prev is not None,
            "normal_forces": [float(v) for v in normals],
            "x": [] if res.x is None else [float(v) for v in res.x],
            "harness_error": c.harness_error[:500],
        })
        if res.x is not None:
            x_prev = res.x
        plan.table.add(rows)  # journaled at once: a kill loses no measured step
        count += 1
        rows.clear()
        if progress and count % PROGRESS_EVERY == 0:
            progress(f"trajectory: {p.algorithm} @ {rate:g} Hz", PROGRESS_EVERY)
    if progress and count % PROGRESS_EVERY:
        progress(f"trajectory: {p.algorithm} @ {rate:g} Hz", count % PROGRESS_EVERY)
    plan.table.flush()
    p.done = p.resume_at + count == len(plan.steps(p))
    return count


def run_trajectory(plan: TrajectoryPlan, solvers: dict[str, Solver], refs: ReferenceCache,
                   progress: Callable[[str, int], None] | None = None) -> int:
    """Every pending pass of the plan; returns the number of rows measured."""
    count = 0
    try:
        for p in plan.passes:
            if not p.done:
                count += run_pass(plan, p, solvers[p.algorithm], refs, progress)
    finally:
        plan.table.close()
    return count


def probe_all(plan: TrajectoryPlan, solvers: dict[str, Solver], refs: ReferenceCache) -> None:
    """Decide the control rate of every pending pass, and compute the reference optima
    (outside every pass's budget)."""
    pending = [p for p in plan.passes if not p.done]
    for p in pending:
        if not p.probed:
            _probe(plan, p, solvers[p.algorithm])
    if pending:
        for step in range(0, len(plan.traj), plan.reference_stride):
            refs.get(("trajectory", step), plan.traj.problem(step))
