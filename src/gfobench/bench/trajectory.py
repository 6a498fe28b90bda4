"""The trajectory experiment (the paper's real-time claim, Section V and Table I).

The rolling run (8 s, three fingers) is sampled at fixed control periods: the paper's
(``PAPER_PERIOD_S`` = 70 ms, one step per control cycle of its Motorola 68040 loop; Table I)
and gfobench's 1 kHz real-time loop.  Every algorithm runs at the same period, in two
modes: *warm* (each step from the previous step's forces) and *cold* (every step from
scratch: the algorithm's own initial-point method at every step, as a controller that lost
its state).  A step is one ``GraspController.step``: the contact kinematics (positions,
normals and frames from the trajectory, timed), the grasp data and the solve.  A step whose
latency exceeds the period is a deadline miss: counted, never hidden by a lower rate.

The passes of one period and mode run interleaved: each control step is timed for every
algorithm in turn, in an order that changes per step (``stats.turn_order``), each
algorithm with its own controller (warm state) in its own worker.  A pass whose steps have
taken more than ``config.trajectory_cap_s`` of wall time (the checks not counted) stops
there (its rows are kept and the report marks it cut); a later run resumes it.  Reference
optima (shared by every algorithm) are computed every ``REFERENCE_EVERY_S`` of
trajectory time; only there is a result verified and a gap measured (every other step's
status is the claim the harness checked for balance and cones).  Each pass starts with one
unrecorded warm-up step (compiled code, caches).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gfobench.algorithms import alarm
from gfobench.algorithms.base import Solver, SolveResult
from gfobench.algorithms.worker.solves import gc_paused
from gfobench.bench.measure import Check, ReferenceCache, check
from gfobench.bench.settings import Setting
from gfobench.bench.stats import turn_order
from gfobench.bench.store import storage
from gfobench.bench.store.schema import TRAJECTORY
from gfobench.problems.paper import MU
from gfobench.problems.trajectory import Trajectory
from gfobench.realtime.controller import GraspController

PAPER_PERIOD_S = 0.070  # the paper's control loop (Table I: <= 70 ms per step for HTL)
REALTIME_PERIOD_S = 0.001  # gfobench's choice: a 1 kHz loop
MODES = ("warm", "cold")
REFERENCE_EVERY_S = 0.07  # at 1 kHz every 70th step, at the paper's period every step
PROGRESS_EVERY = 50  # steps per progress update


@dataclass
class Pass:
    """One algorithm along the trajectory at one period, in one mode."""

    algorithm: str
    period_s: float
    mode: str
    done: bool = False
    resume_at: int = 0  # index of the first step still to measure
    x_prev: np.ndarray | None = None  # warm start of the step at resume_at


@dataclass
class TrajectoryPlan:
    setting: Setting
    table: storage.Table
    passes: list[Pass]
    cap_s: float
    trajectories: dict[float, Trajectory] = field(default_factory=dict)

    def trajectory(self, period_s: float) -> Trajectory:
        if period_s not in self.trajectories:
            self.trajectories[period_s] = Trajectory(rate=1.0 / period_s)
        return self.trajectories[period_s]

    @property
    def pending_steps(self) -> int:
        return sum(len(self.trajectory(p.period_s)) - p.resume_at for p in self.passes
                   if not p.done)


def trajectory_setting(config) -> Setting:
    """The run's ``mid`` setting if it has one, else its first."""
    return config.setting("mid" if "mid" in config.settings else config.settings[0])


def periods(config) -> tuple[float, ...]:
    """Table I's period first (``config.control_period_s``), then the 1 kHz loop."""
    return tuple(dict.fromkeys((config.control_period_s, REALTIME_PERIOD_S)))


def info(config) -> dict:
    """What the report needs to know about the trajectory experiment (stored metadata)."""
    return {"periods_s": list(periods(config)), "table_i_period_s": config.control_period_s,
            "modes": list(MODES), "cap_s": config.trajectory_cap_s,
            "steps": {str(p): len(Trajectory(rate=1.0 / p)) for p in periods(config)},
            "reference_every_s": REFERENCE_EVERY_S, "deadline_s": REALTIME_PERIOD_S,
            "setting": trajectory_setting(config).name}


def plan_trajectory(config, algs: Sequence[str], out: Path) -> TrajectoryPlan:
    """Which passes are still to run.  A complete stored pass is kept; a partial one (a run
    killed or cut mid-pass) resumes after its last stored step, from its stored x."""
    setting = trajectory_setting(config)
    plan = TrajectoryPlan(setting, storage.Table(out, TRAJECTORY), [], config.trajectory_cap_s)
    stored: dict[tuple, dict[int, dict]] = {}
    for row in plan.table.rows():
        if row["settings"] == setting.name:
            key = (row["algorithm"], round(1.0 / row["rate_hz"], 9), row["mode"])
            stored.setdefault(key, {})[row["step"]] = row
    for period in periods(config):
        n = len(plan.trajectory(period))
        for mode in MODES:
            for a in algs:
                p = Pass(a, period, mode)
                rows = stored.get((a, round(period, 9), mode), {})
                if rows and not config.rerun and sorted(rows) == list(range(len(rows))):
                    p.resume_at, p.done = len(rows), len(rows) == n
                    last = rows[len(rows) - 1]["x"]
                    p.x_prev = np.asarray(last, float) if last else None
                elif rows:
                    plan.table.discard([(a, setting.name, 1.0 / period, mode, s) for s in rows])
                plan.passes.append(p)
    return plan


def controller_for(solver: Solver, setting: Setting, k: int) -> GraspController:
    """The experiment's hand: three PCWF fingers with the paper's mu."""
    return GraspController(["PCWF"] * k, MU, solver=solver, tol=setting.tol,
                           max_iter=setting.max_iter, time_limit=setting.time_limit)


def reference_key(traj: Trajectory, step: int) -> tuple:
    """A step's reference is the reference of this trajectory's step (the motion depends on
    the rate: a 70 ms sampling ends its 8 s at its last step)."""
    return ("trajectory", round(1.0 / traj.rate, 9), step)


def _check(refs: ReferenceCache, traj: Trajectory, step: int, result, setting: Setting,
           with_reference: bool) -> Check:
    """At a reference step: verified against the step's reference optimum.  Elsewhere the
    status is the harness-checked claim (balance and cones in ``Solver.solve``), not
    verified: the independent check costs more than a fast step and would cut the pass."""
    if not with_reference:
        return Check(str(result.status), False, math.nan, math.nan, math.nan)
    problem = traj.problem(step)
    return check(problem, result, refs.get(reference_key(traj, step), problem), setting.tol)


def reference_step(traj: Trajectory, step: int) -> bool:
    every = max(1, round(REFERENCE_EVERY_S * traj.rate))
    return step % every == 0 or step == len(traj) - 1


@dataclass
class StepOut:
    """One measured control step, as the pass records it."""

    step: int
    warm: bool  # started from the previous step's forces
    kinematics_s: float  # the contact kinematics (positions, normals, frames)
    step_s: float  # GraspController.step: grasp data and solve
    result: SolveResult  # forces, status, iterations, phi (inf without forces)


def local_steps(solver: Solver, setting: Setting, traj: Trajectory, mode: str, start: int,
                x_prev: np.ndarray | None) -> Iterator[StepOut]:
    """The pass's steps from ``start`` on, measured in this process (one at a time: the
    consumer checks and stores a step before the next one runs)."""
    ctl = controller_for(solver, setting, traj.start.shape[0])
    P0, N0, T0 = traj.contact_arrays(start)
    with alarm.paused():  # in a worker: a warm-up is bounded by the hard limit only
        ctl.step(P0, N0, traj.wrench, T0)  # warm-up, not recorded: compiled code, caches
    ctl.x_prev = x_prev if mode == "warm" else None
    wrench = traj.wrench
    for step in range(start, len(traj)):
        if mode == "cold":
            ctl.reset()
        warm = ctl.x_prev is not None
        with gc_paused():  # one control step, timed as a whole
            t0 = time.perf_counter()
            P, N, T = traj.contact_arrays(step)
            t1 = time.perf_counter()
            out = ctl.step(P, N, wrench, T)
            t2 = time.perf_counter()
        assert out.result is not None
        yield StepOut(step, warm, t1 - t0, t2 - t1, out.result)


#: runs a pass's steps: (algorithm, setting, trajectory, mode, start, x_prev) -> StepOuts
Stepper = Callable[[str, Setting, Trajectory, str, int, "np.ndarray | None"],
                   Iterator[StepOut]]


def in_process(solvers: dict[str, Solver]) -> Stepper:
    """A Stepper measuring in this process with ``solvers``."""
    def steps(name, setting, traj, mode, start, x_prev):
        return local_steps(solvers[name], setting, traj, mode, start, x_prev)
    return steps


def _record(plan: TrajectoryPlan, p: Pass, traj: Trajectory, out: StepOut,
            refs: ReferenceCache) -> None:
    """Check one measured step and journal its row at once (a kill loses no step)."""
    s, step, x = plan.setting, out.step, out.result.x
    normal_index = traj.problem(0).normal_index
    c = _check(refs, traj, step, out.result, s, reference_step(traj, step))
    normals = x[normal_index] if x is not None else np.full(len(normal_index), math.nan)
    plan.table.add([{
        "algorithm": p.algorithm, "settings": s.name, "rate_hz": 1.0 / p.period_s,
        "mode": p.mode, "step": int(step), "t": float(traj.times[step]),
        "kinematics_s": float(out.kinematics_s), "setup_s": float(out.result.setup_s),
        "solve_s": float(out.step_s), "latency_s": float(out.kinematics_s + out.step_s),
        "deadline_miss": bool(out.kinematics_s + out.step_s > p.period_s),
        "status": str(c.status), "verified": bool(c.verified),
        "iterations": int(out.result.iterations), "objective": float(out.result.objective),
        "gap": float(c.gap), "warm": out.warm, "normal_forces": [float(v) for v in normals],
        "x": [] if x is None else [float(v) for v in x],
        "harness_error": c.harness_error[:500],
    }])


@dataclass
class _Live:
    """A pass being run: its steps, and the wall time it has used (its cap)."""

    p: Pass
    measured: Iterator[StepOut]
    count: int = 0
    used_s: float = 0.0
    running: bool = True

    def close(self) -> None:
        self.running = False
        close = getattr(self.measured, "close", None)
        if close is not None:
            close()  # an isolated pass tells its worker to stop


def run_passes(plan: TrajectoryPlan, passes: Sequence[Pass], steps: Stepper,
               refs: ReferenceCache, progress: Callable[[str, int], None] | None = None,
               between: Callable[[], None] | None = None) -> int:
    """The passes of one period and mode, interleaved: each round times the next control
    step of every pass in turn, in an order rotated per round, each pass with its own warm
    state (its own controller, in its own worker; the order: ``stats.turn_order``).  A pass
    is cut once its steps' wall time (as measured, with their transport) exceeds the cap;
    the others go on."""
    s = plan.setting
    live = [_Live(p, steps(p.algorithm, s, plan.trajectory(p.period_s), p.mode, p.resume_at,
                           p.x_prev)) for p in passes]
    k = 0
    try:
        while running := [lv for lv in live if lv.running]:
            for lv in turn_order(running, k):
                t0 = time.perf_counter()
                out = next(lv.measured, None)
                if out is None:
                    lv.running = False
                    continue
                # the cap counts the steps as the worker measured them and their transport,
                # not the harness's check and row; the first step's warm-up is not counted
                lv.used_s += (out.kinematics_s + out.step_s if lv.count == 0
                              else time.perf_counter() - t0)
                _record(plan, lv.p, plan.trajectory(lv.p.period_s), out, refs)
                lv.count += 1
                if progress and lv.count % PROGRESS_EVERY == 0:
                    progress(_label(lv.p), PROGRESS_EVERY)
                if lv.used_s > plan.cap_s:
                    lv.close()  # cut: the rows so far are kept, a later run resumes it
            k += 1
            if between is not None:
                between()
    finally:
        for lv in live:
            lv.close()
    plan.table.flush()
    for lv in live:  # a cut pass's steps left for a later run count as done for the bar
        left = len(plan.trajectory(lv.p.period_s)) - lv.p.resume_at - lv.count
        if progress and (lv.count % PROGRESS_EVERY or left):
            progress(_label(lv.p) + (" (cut)" if left else ""), lv.count % PROGRESS_EVERY + left)
        lv.p.done = left == 0
    return sum(lv.count for lv in live)


def run_pass(plan: TrajectoryPlan, p: Pass, steps: Stepper, refs: ReferenceCache,
             progress: Callable[[str, int], None] | None = None) -> int:
    """One pass alone (``run_passes`` of one)."""
    return run_passes(plan, [p], steps, refs, progress)


def _label(p: Pass) -> str:
    return f"trajectory: {p.algorithm} {p.mode} @ {1.0 / p.period_s:g} Hz"


def run_trajectory(plan: TrajectoryPlan, steps: Stepper, refs: ReferenceCache,
                   progress: Callable[[str, int], None] | None = None,
                   algorithm: str | None = None,
                   between: Callable[[], None] | None = None) -> int:
    """Every pending pass of the plan (of ``algorithm`` only, if given), interleaved per
    period and mode (``run_passes``); returns the number of rows measured."""
    count = 0
    groups: dict[tuple[float, str], list[Pass]] = {}
    for p in plan.passes:
        if not p.done and algorithm in (None, p.algorithm):
            groups.setdefault((p.period_s, p.mode), []).append(p)
    for group in groups.values():
        count += run_passes(plan, group, steps, refs, progress, between)
    plan.table.flush()
    return count


def prepare_references(plan: TrajectoryPlan, refs: ReferenceCache) -> None:
    """The reference optima of every pending period, before any pass (off every clock)."""
    for period in {p.period_s for p in plan.passes if not p.done}:
        traj = plan.trajectory(period)
        for step in range(len(traj)):
            if reference_step(traj, step):
                refs.get(reference_key(traj, step), traj.problem(step))
