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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gfobench import storage
from gfobench.schema import TRAJECTORY
from gfobench.settings import Setting

STRIDES: tuple[int, ...] = (1, 2, 4, 5, 8, 10, 16, 20, 40, 80, 160, 400, 800)
REFERENCE_STRIDE = 80  # every stride divides it or is a multiple of it
QUICK_REFERENCE_STRIDE = 400
DEADLINE_S = 1e-3  # the 1 kHz control loop's deadline
PROBE_STEPS = 2
PROBE_AT = (0.25, 0.5, 0.75)  # where along the trajectory the probe samples
SAFETY = 1.25  # margin on the probe's estimate
BATCH = 500  # rows per journal write


@dataclass
class Pass:
    """One algorithm along the trajectory at one control rate."""

    algorithm: str
    stride: int = 1
    done: bool = False
    step_cost_s: float = math.nan  # probe estimate of one step's wall time


@dataclass
class TrajectoryPlan:
    traj: object  # gfobench.problems.generators.Trajectory
    setting: Setting
    table: storage.Table
    passes: list[Pass]
    full_rate_hz: float
    budget_s: float
    rerun: bool
    reference_stride: int = REFERENCE_STRIDE
    refs: dict[int, object] = field(default_factory=dict)

    @property
    def pending_steps(self) -> int:
        return sum(len(self.steps(p)) for p in self.passes if not p.done)

    def steps(self, p: Pass) -> range:
        return range(0, len(self.traj), p.stride)


def reference_stride(config) -> int:
    return QUICK_REFERENCE_STRIDE if config.quick else REFERENCE_STRIDE


def trajectory_setting(config) -> Setting:
    """The run's ``mid`` setting if it has one, else its first."""
    return config.setting("mid" if "mid" in config.settings else config.settings[0])


def load_trajectory(rate_hz: float = 1000.0):
    """The rolling experiment of the ``trajectory`` set (three fingers, 8 s)."""
    from gfobench.problems.generators import trajectory

    return trajectory(rate=rate_hz)


def _rate(traj) -> float:
    t = np.asarray(traj.times, float)
    return float(1.0 / np.median(np.diff(t))) if t.size > 1 else 1.0


def plan_trajectory(config, algs: Sequence[str], out: Path) -> TrajectoryPlan:
    """Which passes are still to run (resume), with their control rate decided."""
    traj = load_trajectory()
    setting = trajectory_setting(config)
    table = storage.Table(out, TRAJECTORY)
    plan = TrajectoryPlan(traj, setting, table, [], _rate(traj), config.trajectory_budget_s,
                          config.rerun, reference_stride(config))
    stored: dict[str, list[tuple]] = {}
    rates: dict[str, float] = {}
    for row in table.rows():
        if row["settings"] == setting.name:
            stored.setdefault(row["algorithm"], []).append(row["step"])
            rates[row["algorithm"]] = row["rate_hz"]
    n = len(traj)
    for a in algs:
        p = Pass(a)
        if a in stored and not config.rerun:
            p.stride = max(1, round(plan.full_rate_hz / rates[a]))
            last = ((n - 1) // p.stride) * p.stride
            p.done = max(stored[a]) == last and len(stored[a]) == len(range(0, n, p.stride))
        if not p.done:
            table.discard([(a, setting.name, s) for s in stored.get(a, [])])
        plan.passes.append(p)
    return plan


def _probe_cost(plan: TrajectoryPlan, solver, stride: int) -> float:
    """Median wall time of a warm-started step ``stride`` after a solved one, sampled along
    the trajectory (the contacts move fastest mid-way), verification included."""
    from gfobench.runner import measure

    n, costs = len(plan.traj), []
    for where in PROBE_AT:
        a = min(int(where * (n - 1)), n - 1 - PROBE_STEPS * stride)
        x_prev = measure(solver, plan.traj.problem(max(a, 0)), plan.setting).x
        for i in range(1, PROBE_STEPS + 1):
            step = min(max(a, 0) + i * stride, n - 1)
            t0 = time.perf_counter()
            problem = plan.traj.problem(step)
            res = measure(solver, problem, plan.setting, start=x_prev)
            _verify(plan, problem, res, step, reference=False)
            costs.append(time.perf_counter() - t0)
            if res.x is not None:
                x_prev = res.x
    return float(np.median(costs))


def _probe(plan: TrajectoryPlan, p: Pass, solver) -> None:
    """Pick the highest control rate whose steps fit the budget: probe at stride 1, jump to
    the stride that estimate asks for, and probe again there (warm starts farther apart
    cost more iterations) until the estimate fits."""
    from gfobench.runner import measure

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
    p.stride, p.step_cost_s = STRIDES[i], cost


def _verify(plan: TrajectoryPlan, problem, res, step: int, *, reference: bool):
    from gfobench.runner import checked

    if reference:
        ref = _reference(plan, problem, step)
        if ref is not _NO_REFERENCE:
            return checked(problem, res, ref, plan.setting)
    status, _, gap, balance, cone = checked(problem, res, None, plan.setting,
                                            reference_known=False)
    return status, False, gap, balance, cone


_NO_REFERENCE = object()


def _reference(plan: TrajectoryPlan, problem, step: int):
    """The step's reference optimum, computed once and shared by every algorithm."""
    if step not in plan.refs:
        from gfobench.verify import reference_optimum

        try:
            plan.refs[step] = reference_optimum(problem)
        except Exception:
            plan.refs[step] = _NO_REFERENCE
    return plan.refs[step]


def run_pass(plan: TrajectoryPlan, p: Pass, solver,
             progress: Callable[[str, int], None] | None = None) -> int:
    """Run one algorithm along the trajectory; rows go to the plan's table."""
    from gfobench.runner import measure

    s, traj = plan.setting, plan.traj
    rate = plan.full_rate_hz / p.stride
    x_prev = None
    rows: list[dict] = []
    times = np.asarray(traj.times, float)
    count = 0
    for step in plan.steps(p):
        t0 = time.perf_counter()
        problem = traj.problem(step)
        kin = time.perf_counter() - t0
        res = measure(solver, problem, s, start=x_prev)
        status, verified, gap, _, _ = _verify(plan, problem, res, step,
                                              reference=step % plan.reference_stride == 0)
        normals = (res.x[problem.normal_index] if res.x is not None
                   else np.full(problem.k, math.nan))
        rows.append({
            "algorithm": p.algorithm, "settings": s.name, "rate_hz": float(rate),
            "step": int(step), "t": float(times[step]), "kinematics_s": float(kin),
            "setup_s": float(res.setup_s), "solve_s": float(res.solve_s),
            "latency_s": float(kin + res.setup_s + res.solve_s), "status": status,
            "verified": bool(verified), "iterations": int(res.iterations),
            "objective": float(res.objective), "gap": float(gap), "warm": x_prev is not None,
            "normal_forces": [float(v) for v in normals],
        })
        if res.x is not None:
            x_prev = res.x
        if len(rows) >= BATCH:
            plan.table.add(rows)
            count += len(rows)
            if progress:
                progress(f"trajectory: {p.algorithm} @ {rate:g} Hz", len(rows))
            rows = []
    plan.table.add(rows)
    count += len(rows)
    if progress and rows:
        progress(f"trajectory: {p.algorithm} @ {rate:g} Hz", len(rows))
    plan.table.flush()
    p.done = True
    return count


def run_trajectory(plan: TrajectoryPlan, solvers: dict,
                   progress: Callable[[str, int], None] | None = None) -> int:
    """Every pending pass of the plan; returns the number of rows measured."""
    count = 0
    try:
        for p in plan.passes:
            if not p.done:
                count += run_pass(plan, p, solvers[p.algorithm], progress)
    finally:
        plan.table.close()
    return count


def probe_all(plan: TrajectoryPlan, solvers: dict) -> None:
    """Decide the control rate of every pending pass, and compute the reference optima
    (outside every pass's budget)."""
    pending = [p for p in plan.passes if not p.done]
    for p in pending:
        _probe(plan, p, solvers[p.algorithm])
    if pending:
        for step in range(0, len(plan.traj), plan.reference_stride):
            _reference(plan, plan.traj.problem(step), step)
