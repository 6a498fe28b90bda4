"""The benchmark grid: problem sets x algorithms x tolerance settings x repetitions.

One row per solve in ``OUT/results.parquet`` (schema ``gfobench.schema.RESULTS``).  Per
(problem, algorithm, settings): one warm-up solve that is not recorded (it fills the solver's
off-line cache and the problem's lazily computed grasp data), then ``repeat`` timed solves
(one when the warm-up took longer than ``SLOW_S``).
The clock is the solver harness's (``SolveResult.setup_s + solve_s``): building the problem
and verifying the result are outside it.  The reference optimum is computed once per problem.
A solve that fails or raises is a row with its status; the run goes on.
"""

from __future__ import annotations

import gc
import math
import time
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from gfobench import algorithms, storage
from gfobench.errors import GfobenchError
from gfobench.problems.problem import GraspProblem
from gfobench.schema import CONVERGENCE, GRADIENT_PATH, RESULTS
from gfobench.settings import DEFAULT_SETTINGS, Setting
from gfobench.settings import effective as effective_setting

GRID_SETS: tuple[str, ...] = ("paper", "random", "singular", "infeasible")
ALL_SETS: tuple[str, ...] = GRID_SETS + ("trajectory",)
#: algorithms whose per-iteration forces make the convergence plots (paper Figs. 7-8)
CONVERGENCE_ALGORITHMS: tuple[str, ...] = ("htl", "liu-li")
#: a solve whose warm-up takes longer than this [s] is timed once, not ``repeat`` times:
#: its run-to-run noise is small against its length, and the run must fit its budget
SLOW_S = 0.2


@dataclass(frozen=True)
class RunConfig:
    """Everything that decides what a run measures (stored in the run metadata)."""

    sets: tuple[str, ...] = ALL_SETS
    algorithms: tuple[str, ...] = ()  # empty: every algorithm whose module imports
    fingers: tuple[int, ...] = (2, 3, 4, 5, 6)
    count: int = 10  # problems per set and number of fingers
    repeat: int = 5
    settings: tuple[str, ...] = DEFAULT_SETTINGS
    seed: int = 0
    out: str = "results"
    rerun: bool = False
    warmup: int = 1
    #: trajectory experiment: wall-clock budget per algorithm pass (sets its control rate)
    trajectory_budget_s: float = 12.0
    time_limit_cap: float | None = None  # caps every setting's time limit (--quick)
    quick: bool = False

    def setting(self, name: str) -> Setting:
        """The tolerance setting as this run uses it."""
        return effective_setting(name, self.time_limit_cap)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class Case:
    """One problem of the grid, with its reference optimum (computed once, lazily)."""

    set: str
    name: str
    problem: GraspProblem
    seed: int
    reference: object = None
    reference_done: bool = False
    reference_error: str = ""


@dataclass
class RunSummary:
    rows: int = 0  # rows measured by this run
    skipped: int = 0  # rows already stored and not rerun
    trajectory_rows: int = 0
    statuses: dict[str, Counter] = field(default_factory=dict)  # algorithm -> status counts
    elapsed_s: float = 0.0


# -- algorithms -----------------------------------------------------------------------
def importable(name: str) -> bool:
    """True when the algorithm's module is there (others may still be written)."""
    try:
        algorithms.solver_class(name)
    except (ImportError, AttributeError):
        return False
    return True


def resolve_algorithms(names: Sequence[str]) -> list[str]:
    """The grid's algorithms: ``names`` (checked), or every importable registered one."""
    if not names:
        return [a for a in algorithms.available() if importable(a)]
    out = []
    for a in names:
        if a not in algorithms.available():
            raise GfobenchError(
                f"unknown algorithm {a!r}; available: {', '.join(algorithms.available())}")
        if not importable(a):
            raise GfobenchError(f"algorithm {a!r} is registered but not implemented yet")
        if a not in out:
            out.append(a)
    return out


def algorithm_info(name: str) -> dict:
    """What the report says about an algorithm (stored with the run)."""
    from gfobench.settings import stopping_doc

    cls = algorithms.solver_class(name)
    return {"description": cls.description, "stopping": stopping_doc(cls),
            "maxdet": bool(cls.maxdet), "strict": bool(cls.strict),
            "default_max_iter": int(cls.default_max_iter)}


def trajectory_info(config: RunConfig) -> dict:
    from gfobench import trajectory_run as tr

    traj = tr.load_trajectory()
    return {"budget_s": config.trajectory_budget_s, "strides": list(tr.STRIDES),
            "steps": len(traj), "rate_hz": tr.rate_of(traj), "pass_cap": tr.PASS_CAP,
            "reference_stride": tr.reference_stride(config), "deadline_s": tr.DEADLINE_S,
            "setting": tr.trajectory_setting(config).name}


def make_solver(name: str):
    """A solver that does not record per-iterate forces (history is not needed here)."""
    try:
        return algorithms.get(name, record=False)
    except (TypeError, ValueError, GfobenchError):
        return algorithms.get(name)


# -- problems -------------------------------------------------------------------------
def set_fingers(set_name: str, fingers: Sequence[int]) -> tuple[int, ...]:
    """The finger counts a set is generated with (singular grasps need 3 or more)."""
    low = 3 if set_name == "singular" else 2
    return tuple(k for k in fingers if k >= low)


def build_cases(config: RunConfig) -> list[Case]:
    """The grid's problems: ``count`` per set and number of fingers (the paper set: both
    of the paper's grasps)."""
    from gfobench.problems.generators import generate

    cases: list[Case] = []
    for s in config.sets:
        if s == "trajectory":
            continue
        if s == "paper":
            problems = generate("paper", None, config.seed)
        else:
            fingers = set_fingers(s, config.fingers)
            if not fingers:
                continue
            problems = generate(s, config.count * len(fingers), config.seed, fingers=fingers)
        seen: Counter = Counter()
        for p in problems:
            name = p.name if not seen[p.name] else f"{p.name}#{seen[p.name]}"
            seen[p.name] += 1
            cases.append(Case(s, name, p, config.seed))
    return cases


def ensure_reference(case: Case) -> None:
    """phi* of the case's problem, computed once (off every clock)."""
    if case.reference_done:
        return
    from gfobench.verify import reference_optimum

    try:
        case.reference = reference_optimum(case.problem)
    except Exception as exc:  # a reference that fails: rows say so, the run goes on
        case.reference_error = f"{type(exc).__name__}: {exc}"
        case.reference = None
    case.reference_done = True


# -- one measurement ------------------------------------------------------------------
@contextmanager
def gc_paused():
    """The cyclic garbage collector off while a step is timed (as ``timeit`` does): a full
    collection of the run's growing heap costs ~150 ms and would land on a random step."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def measure(solver, problem: GraspProblem, setting: Setting, *, start=None):
    """One timed solve; an exception (which the harness should already catch) becomes a
    ``failed`` SolveResult."""
    from gfobench.algorithms.base import SolveResult

    try:
        with gc_paused():
            return solver.solve(problem, start=start, tol=setting.tol,
                                max_iter=setting.max_iter, time_limit=setting.time_limit)
    except Exception as exc:
        return SolveResult(solver.name, "failed", None, message=f"{type(exc).__name__}: {exc}")


def checked(problem: GraspProblem, result, reference, setting: Setting, *,
            reference_known: bool = True, maxdet: bool | None = None):
    """(status, verified, gap, balance_residual, cone_margin) of one result."""
    from gfobench.verify import verify

    try:
        if not reference_known:  # no reference: balance and cone only, never "verified"
            v = verify(problem, result, None, tol=setting.tol, maxdet=False)
            return result.status, False, math.nan, v.balance_residual, v.cone_margin
        v = verify(problem, result, reference, tol=setting.tol, maxdet=maxdet)
    except Exception as exc:
        result.message = f"verification raised {type(exc).__name__}: {exc}; {result.message}"
        return "failed", False, math.nan, math.inf, -math.inf
    gap = v.gap if reference is not None and result.x is not None else math.nan
    return v.status, bool(v.verified), gap, v.balance_residual, v.cone_margin


def result_row(case: Case, algorithm: str, setting: Setting, repetition: int, result) -> dict:
    status, verified, gap, balance, cone = checked(
        case.problem, result, case.reference, setting,
        reference_known=not case.reference_error)
    message = result.message
    if case.reference_error:
        message = f"no reference ({case.reference_error}); {message}"
    return {
        "problem": case.name,
        "set": case.set,
        "fingers": case.problem.k,
        "models": ",".join(m.value for m in case.problem.models),
        "algorithm": algorithm,
        "settings": setting.name,
        "repetition": repetition,
        "status": status,
        "verified": verified,
        "iterations": int(result.iterations),
        "time_s": float(result.setup_s + result.solve_s),
        "setup_s": float(result.setup_s),
        "solve_s": float(result.solve_s),
        "objective": float(result.objective),
        "gap": float(gap),
        "balance_residual": float(balance),
        "cone_margin": float(cone),
        "seed": int(case.seed),
        "message": str(message)[:500],
    }


# -- the grid ---------------------------------------------------------------------------
Progress = Callable[[str, int], None]  # (description, solves done since last call)


def slow_tasks(table: storage.Table) -> set[tuple]:
    """(problem, set, algorithm, settings) whose stored first repetition was slow: they are
    timed once (see ``SLOW_S``)."""
    return {(r["problem"], r["set"], r["algorithm"], r["settings"]) for r in table.rows()
            if r["repetition"] == 0 and r["time_s"] > SLOW_S}


def grid_tasks(cases: Sequence[Case], algs: Sequence[str], settings: Sequence[Setting],
               repeat: int, done: set[tuple], slow: set[tuple] = frozenset()
               ) -> list[tuple[str, Setting, Case, list[int]]]:
    """(algorithm, setting, case, repetitions still to measure), algorithm-major."""
    tasks = []
    for a in algs:
        for s in settings:
            for c in cases:
                if (c.name, c.set, a, s.name) in slow:
                    continue
                todo = [r for r in range(repeat)
                        if (c.name, c.set, a, s.name, r) not in done]
                if todo:
                    tasks.append((a, s, c, todo))
    return tasks


def run_grid(config: RunConfig, table: storage.Table, cases: Sequence[Case],
             algs: Sequence[str], solvers: dict, *, progress: Progress | None = None,
             summary: RunSummary | None = None) -> RunSummary:
    """Measure every missing row of the grid and add it to ``table``."""
    summary = summary or RunSummary()
    settings = [config.setting(s) for s in config.settings]
    if config.rerun:
        table.discard([(c.name, c.set, a, s.name, r) for a in algs for s in settings
                       for c in cases for r in range(config.repeat)])
    tasks = grid_tasks(cases, algs, settings, config.repeat, table.keys(), slow_tasks(table))
    summary.skipped += len(table.keys() & {
        (c.name, c.set, a, s.name, r) for a in algs for s in settings for c in cases
        for r in range(config.repeat)})
    for a, s, case, reps in tasks:
        solver = solvers[a]
        ensure_reference(case)
        case.problem.prepare()  # grasp data off the clock
        t0 = time.perf_counter()
        for _ in range(config.warmup):
            measure(solver, case.problem, s)
        if config.warmup and time.perf_counter() - t0 > SLOW_S * config.warmup:
            if progress:
                progress(f"{a} [{s.name}] {case.set}", len([r for r in reps if r > 0]))
            reps = [r for r in reps if r == 0]  # a slow solve is timed once
        for r in reps:
            row = result_row(case, a, s, r, measure(solver, case.problem, s))
            table.add([row])  # journaled at once: a kill loses no measured row
            summary.rows += 1
            summary.statuses.setdefault(a, Counter())[row["status"]] += 1
            if progress:
                progress(f"{a} [{s.name}] {case.set}", 1)
    return summary


def count_grid_solves(config: RunConfig, cases, algs, table: storage.Table) -> int:
    settings = [config.setting(s) for s in config.settings]
    done, slow = (set(), set()) if config.rerun else (table.keys(), slow_tasks(table))
    return sum(len(t[3]) for t in grid_tasks(cases, algs, settings, config.repeat, done, slow))


# -- plot data: convergence on the experiment grasp, Algorithm 1 on Example 1 ----------
def collect_convergence(out: Path, algs: Sequence[str], rerun: bool) -> None:
    """Per-iteration forces of htl / liu-li on the experiment grasp (paper Figs. 7-8) and
    Algorithm 1's y and lambda_min path on Example 1 with the paper's V (Figs. 3-4)."""
    from gfobench.algorithms.base import Deadline
    from gfobench.problems.paper import example1, example1_paper_V, experiment

    conv = storage.Table(out, CONVERGENCE)
    present = {(k[0], k[1]) for k in conv.keys()}
    p = experiment()
    for a in CONVERGENCE_ALGORITHMS:
        if a not in algs or ((p.name, a) in present and not rerun):
            continue
        conv.discard([k for k in conv.keys() if k[:2] == (p.name, a)])
        solver = algorithms.get(a)  # records its iterates
        try:
            out_run = solver.run(p, solver.setup(p), start=None, tol=1e-10, max_iter=100,
                                 deadline=Deadline(None))
        except Exception as exc:
            warnings.warn(f"convergence data for {a} failed: {exc}", stacklevel=2)
            continue
        conv.add({"problem": p.name, "algorithm": a, "iteration": k, "elapsed_s": float(el),
                  "objective": p.objective(xk), "min_eig": p.min_eig(xk),
                  "x": np.asarray(xk, float).tolist()}
                 for k, (el, xk) in enumerate(out_run.iterates))
    conv.close()

    path = storage.Table(out, GRADIENT_PATH)
    e1 = example1()
    if "gradient" in algs and (not len(path) or rerun):
        from gfobench.algorithms.newton import min_eig_ascent

        path.discard(path.keys())
        try:  # the paper's fixed step h = 5 (conventions.md section 6)
            gr = min_eig_ascent(e1.lmi, e1.x0, example1_paper_V(), None, h=5.0, N=1000)
            path.add({"problem": e1.name, "step": k, "y": np.asarray(y, float).tolist(),
                      "lambda_min": float(lam)} for k, (y, lam) in enumerate(gr.path))
        except Exception as exc:
            warnings.warn(f"gradient path on Example 1 failed: {exc}", stacklevel=2)
    path.close()


# -- the whole run ----------------------------------------------------------------------
def run(config: RunConfig, *, argv: Sequence[str] | None = None, console=None,
        show_progress: bool = True) -> RunSummary:
    """Run the grid, the trajectory experiment and the plot data; store everything in
    ``config.out``.  The report is built separately (``gfobench.report.build``)."""
    from gfobench.trajectory_run import TrajectoryPlan, plan_trajectory, probe_all, run_trajectory

    t_start = time.perf_counter()
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    for s in config.sets:
        if s not in ALL_SETS:
            raise GfobenchError(f"unknown problem set {s!r}; choose from {', '.join(ALL_SETS)}")
    for s in config.settings:
        config.setting(s)
    algs = resolve_algorithms(config.algorithms)
    if not algs:
        raise GfobenchError("no algorithm is available")
    storage.append_metadata(out, storage.run_metadata(argv, config.to_dict()) | {
        "algorithms": {a: algorithm_info(a) for a in algs},
        "settings": {s: asdict(config.setting(s)) for s in config.settings},
        "trajectory": trajectory_info(config) if "trajectory" in config.sets else None})
    solvers = {a: make_solver(a) for a in algs}
    cases = build_cases(config)
    table = storage.Table(out, RESULTS)
    summary = RunSummary()
    plan: TrajectoryPlan | None = None

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    bar = Progress(TextColumn("{task.description:<44}"), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                   console=console, disable=not show_progress)
    finished = False
    try:
        with bar:
            task = bar.add_task("planning", total=None)
            if "trajectory" in config.sets:
                bar.update(task, description="trajectory: probing control rates")
                plan = plan_trajectory(config, algs, out)
                probe_all(plan, solvers)
            total = count_grid_solves(config, cases, algs, table) + (
                plan.pending_steps if plan else 0)
            bar.update(task, total=max(total, 1), completed=0)

            def advance(description: str, n: int) -> None:
                bar.update(task, description=description, advance=n)

            run_grid(config, table, cases, algs, solvers, progress=advance, summary=summary)
            table.flush()
            if plan is not None:
                summary.trajectory_rows = run_trajectory(plan, solvers, progress=advance)
            bar.update(task, description="convergence data")
            collect_convergence(out, algs, config.rerun)
            bar.update(task, description="done", completed=max(total, 1))
        finished = True
    finally:
        table.close()
        if plan is not None:
            plan.table.close()
        summary.elapsed_s = time.perf_counter() - t_start
        storage.update_last_run(out, finished=finished, elapsed_s=round(summary.elapsed_s, 1),
                                rows=summary.rows, trajectory_rows=summary.trajectory_rows)
    return summary
