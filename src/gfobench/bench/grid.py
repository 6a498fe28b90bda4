"""The benchmark grid: problem sets x algorithms x tolerance settings x repetitions.

One row per solve in ``OUT/results.parquet`` (schema ``gfobench.bench.store.schema.RESULTS``).
Per (problem, algorithm, settings): one warm-up solve that is not recorded (it fills the
solver's off-line cache and the problem's lazily computed grasp data), then ``repeat``
timed solves: the rows a grid produces are fixed by the grid.  The serial grid is
*interleaved*: per problem, setting and repetition every algorithm is timed in turn, in an
order that changes from one round to the next (``stats.turn_order``), so a drift of the machine
lands on every algorithm alike (the A/A control, ``config.with_aa``, measures what is left).
The clock is the solver harness's (``SolveResult.setup_s + solve_s``): building the problem
and verifying the result are outside it.  The reference optimum is computed once per
problem.  A solve that fails or raises is a row with its status; the run goes on.
"""

from __future__ import annotations

import hashlib
import math
import socket
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gfobench import algorithms
from gfobench.algorithms import alarm
from gfobench.algorithms.base import Solver, SolveResult, Status
from gfobench.algorithms.worker.solves import measure
from gfobench.bench.config import USER_SET, RunConfig, base_algorithm
from gfobench.bench.measure import ReferenceCache, check
from gfobench.bench.settings import Setting
from gfobench.bench.stats import turn_order
from gfobench.bench.store import storage
from gfobench.errors import InvalidProblem
from gfobench.problems.generators import SCALING_CONTACTS, generate
from gfobench.problems.io import load_problems
from gfobench.problems.problem import GraspProblem

#: the machine a row was measured on
HOST = socket.gethostname()
#: (description, units of work done since the last call)
Progress = Callable[[str, int], None]
#: a row source: (algorithm, problem, setting, warm-up solves, repetitions) -> (repetition,
#: result) for every repetition, whatever happens to the solver (e.g. a worker process
#: per algorithm, ``bench.workers.isolation.Isolation.results``)
Results = Callable[[str, GraspProblem, Setting, int, Sequence[int]],
                   Iterator[tuple[int, SolveResult]]]


@dataclass
class Case:
    """One problem of the grid."""

    set: str
    name: str
    problem: GraspProblem
    seed: int


@dataclass
class RunSummary:
    rows: int = 0  # rows measured by this run
    skipped: int = 0  # rows already stored and not rerun
    trajectory_rows: int = 0
    statuses: dict[str, Counter] = field(default_factory=dict)  # algorithm -> status counts
    elapsed_s: float = 0.0


def set_fingers(set_name: str, fingers: Sequence[int]) -> tuple[int, ...]:
    """The finger counts a set is generated with (singular grasps need 3 or more)."""
    low = 3 if set_name == "singular" else 2
    return tuple(k for k in fingers if k >= low)


def problem_files(paths: Sequence[str]) -> list[Path]:
    """The problem files named by ``--problems``: files as given, directories' *.json
    sorted by name."""
    files: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = sorted(p.glob("*.json"))
            if not found:
                raise InvalidProblem(f"{p}: no *.json problem files in this directory")
            files += found
        elif p.exists():
            files.append(p)
        else:
            raise InvalidProblem(f"{p}: no such problem file or directory")
    return files


def files_digest(paths: Sequence[str]) -> str | None:
    """sha256 of the problem files' names and contents (part of the run key)."""
    if not paths:
        return None
    h = hashlib.sha256()
    for f in problem_files(paths):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _user_cases(config: RunConfig) -> list[Case]:
    cases: list[Case] = []
    seen: Counter = Counter()
    for f in problem_files(config.problems):
        for p in load_problems(f):
            name = p.name if not seen[p.name] else f"{p.name}#{seen[p.name]}"
            seen[p.name] += 1
            cases.append(Case(USER_SET, name, p, config.seed))
    return cases


def set_generation(config: RunConfig, set_name: str
                   ) -> tuple[int | None, tuple[int, ...]] | None:
    """The ``generate`` arguments (count, fingers) of a set of the grid; None: no problems."""
    if set_name == "paper":
        return None, ()
    if set_name == "scaling":
        return config.scaling_count * len(SCALING_CONTACTS), SCALING_CONTACTS
    if set_name == "near-singular":
        return config.near_singular_count, ()
    fingers = set_fingers(set_name, config.fingers)
    return (config.count * len(fingers), fingers) if fingers else None


def build_cases(config: RunConfig) -> list[Case]:
    """The grid's problems: ``count`` per set and number of fingers (the paper set: both
    of the paper's grasps), and the user's problem files."""
    cases: list[Case] = _user_cases(config)
    for s in config.sets:
        spec = None if s == "trajectory" else set_generation(config, s)
        if spec is None:
            continue
        count, fingers = spec
        problems = generate(s, count, config.seed, **({"fingers": fingers} if fingers else {}))
        seen: Counter = Counter()
        for p in problems:
            name = p.name if not seen[p.name] else f"{p.name}#{seen[p.name]}"
            seen[p.name] += 1
            cases.append(Case(s, name, p, config.seed))
    return cases


def result_row(case: Case, algorithm: str, setting: Setting, repetition: int,
               result: SolveResult, refs: ReferenceCache) -> dict:
    c = check(case.problem, result, refs.get((case.set, case.name), case.problem), setting.tol)
    return {
        "problem": case.name,
        "set": case.set,
        "fingers": case.problem.k,
        "models": ",".join(m.value for m in case.problem.models),
        "algorithm": algorithm,
        "settings": setting.name,
        "repetition": repetition,
        "status": str(c.status),
        "verified": c.verified,
        "iterations": int(result.iterations),
        "time_s": float(result.setup_s + result.solve_s),
        "setup_s": float(result.setup_s),
        "solve_s": float(result.solve_s),
        "objective": float(result.objective),
        "gap": float(c.gap),
        "balance_residual": float(c.balance_residual),
        "cone_margin": float(c.cone_margin),
        "seed": int(case.seed),
        "message": str(result.message)[:500],
        "harness_error": c.harness_error[:500],
        "force_max": (float(np.max(np.abs(result.x[case.problem.normal_index])))
                      if result.x is not None else math.nan),
        "host": HOST,
        "host_workers": 1,  # a distributed run sets the concurrent workers on its host
    }


Task = tuple[str, Setting, Case, list[int]]


def runs_on(algorithm: str, case: Case) -> bool:
    """False where the algorithm declares the problem too large (``Solver.max_contacts``)."""
    limit = algorithms.solver_class(base_algorithm(algorithm)).max_contacts
    return limit is None or case.problem.k <= limit


def repeats(algorithm: str, repeat: int) -> int:
    """The grid's repetitions for an algorithm (capped by its declared ``max_repeat``)."""
    cap = algorithms.solver_class(base_algorithm(algorithm)).max_repeat
    return repeat if cap is None else min(repeat, cap)


def grid_tasks(cases: Sequence[Case], algs: Sequence[str], settings: Sequence[Setting],
               repeat: int, done: set[tuple]) -> list[Task]:
    """(algorithm, setting, case, repetitions still to measure), algorithm-major."""
    tasks = []
    for a in algs:
        reps = repeats(a, repeat)
        for s in settings:
            for c in cases:
                if not runs_on(a, c):
                    continue
                todo = [r for r in range(reps)
                        if (c.name, c.set, a, s.name, r) not in done]
                if todo:
                    tasks.append((a, s, c, todo))
    return tasks


def grid_keys(config: RunConfig, cases: Sequence[Case], algs: Sequence[str]) -> set[tuple]:
    return {(c.name, c.set, a, s, r) for a in algs for s in config.settings for c in cases
            if runs_on(a, c) for r in range(repeats(a, config.repeat))}


def pending_tasks(config: RunConfig, table: storage.Table, cases: Sequence[Case],
                  algs: Sequence[str], summary: RunSummary) -> list[Task]:
    """The grid's tasks not stored yet (``--rerun``: the grid's rows discarded first)."""
    settings = [config.setting(s) for s in config.settings]
    keys = grid_keys(config, cases, algs)
    if config.rerun:
        table.discard(keys)
    tasks = grid_tasks(cases, algs, settings, config.repeat, table.keys())
    summary.skipped += len(table.keys() & keys)
    return tasks


def task_rows(task: Task, solver: Solver, refs: ReferenceCache, warmup: int
              ) -> Iterator[dict]:
    """The rows of one task, one by one: the reference and the grasp data off every clock,
    ``warmup`` solves not recorded, then one timed solve per repetition."""
    a, s, case, reps = task
    refs.get((case.set, case.name), case.problem)  # off every clock
    case.problem.prepare()  # grasp data off the clock
    for _ in range(warmup):
        measure(solver, case.problem, s)
    for r in reps:
        yield result_row(case, a, s, r, measure(solver, case.problem, s), refs)


def isolated_rows(task: Task, results: Results, refs: ReferenceCache, warmup: int
                  ) -> Iterator[dict]:
    """``task_rows`` with the solves from ``results`` (the algorithm's worker process): a
    solve killed at its hard limit or a dead worker still gives every repetition's row."""
    a, s, case, reps = task
    refs.get((case.set, case.name), case.problem)  # off every clock
    for r, result in results(a, case.problem, s, warmup, reps):
        yield result_row(case, a, s, r, result, refs)


#: one round of the interleaved grid: the setting, the problem, the repetition and the
#: (algorithm, warm-up solves) to time in this order
Round = tuple[Setting, Case, int, list[tuple[str, int]]]


def grid_rounds(cases: Sequence[Case], algs: Sequence[str], settings: Sequence[Setting],
                repeat: int, done: set[tuple], warmup: int) -> list[Round]:
    """The interleaved grid: per setting, problem and repetition a round timing every
    algorithm still to measure once, in ``algs`` rotated by the round's number (over
    len(algs) rounds each algorithm takes every position once).  An algorithm's first
    round on a problem starts with its ``warmup`` unrecorded solves."""
    rounds: list[Round] = []
    k = 0
    for s in settings:
        for c in cases:
            runs = [a for a in algs if runs_on(a, c)]
            warm = dict.fromkeys(runs, warmup)
            for r in range(repeat):
                turn = []
                for a in turn_order(runs, k):
                    if r < repeats(a, repeat) and (c.name, c.set, a, s.name, r) not in done:
                        turn.append((a, warm[a]))
                        warm[a] = 0
                k += 1
                if turn:
                    rounds.append((s, c, r, turn))
    return rounds


def _not_run_after(result: SolveResult, r: int) -> SolveResult | None:
    """After a worker killed at its hard limit or dead, the task's later repetitions are
    not run (as an algorithm-major task's): their result, else None."""
    msg = str(result.message)
    if result.status is Status.TIME_LIMIT and msg.startswith("killed after"):
        return SolveResult(result.algorithm, Status.TIME_LIMIT, None,
                           message=f"not run: repetition {r} was killed")
    if result.status is Status.CRASHED and msg.startswith("worker died"):
        return SolveResult(result.algorithm, Status.CRASHED, None,
                           message=f"not run: the worker died in repetition {r}")
    return None


def _solve_one(a: str, s: Setting, case: Case, r: int, w: int, solvers: dict[str, Solver],
               results: Results | None) -> SolveResult:
    if results is not None:
        return next(iter(results(a, case.problem, s, w, [r])))[1]
    case.problem.prepare()  # grasp data off the clock
    for _ in range(w):
        measure(solvers[a], case.problem, s)
    return measure(solvers[a], case.problem, s)


def run_grid(config: RunConfig, table: storage.Table, cases: Sequence[Case],
             algs: Sequence[str], solvers: dict[str, Solver], refs: ReferenceCache, *,
             progress: Progress | None = None, summary: RunSummary | None = None,
             results: Results | None = None, between: Callable[[], None] | None = None
             ) -> RunSummary:
    """Measure every missing row of the grid, interleaved (``grid_rounds``), and add it to
    ``table``: from ``results`` (each algorithm's worker process), or (None) in this
    process with ``solvers``.  ``between`` runs between rounds (the machine calibration).
    bench.orchestrate pins a run with workers to one CPU (``calibration.pinned``)."""
    summary = summary or RunSummary()
    settings = [config.setting(s) for s in config.settings]
    keys = grid_keys(config, cases, algs)
    if config.rerun:
        table.discard(keys)
    done = table.keys()
    summary.skipped += len(done & keys)
    lost: dict[tuple, SolveResult] = {}  # (algorithm, problem, setting) -> its later reps
    rewarm: set[tuple] = set()
    for s, case, r, turn in grid_rounds(cases, algs, settings, config.repeat, done,
                                        config.warmup):
        refs.get((case.set, case.name), case.problem)  # off every clock
        for a, w in turn:
            task = (a, case.set, case.name, s.name)
            if task in rewarm:  # the alarm ended its worker: the fresh one warms up again
                w = config.warmup
                rewarm.discard(task)
            result = lost.get(task) or _solve_one(a, s, case, r, w, solvers, results)
            after = _not_run_after(result, r)
            if after is not None:
                lost[task] = after
            elif result.message == alarm.stop_message(s.time_limit):
                rewarm.add(task)
            row = result_row(case, a, s, r, result, refs)
            table.add([row])  # journaled at once: a kill loses no measured row
            summary.rows += 1
            summary.statuses.setdefault(a, Counter())[row["status"]] += 1
            if progress:
                progress(f"{a} [{s.name}] {case.set}", 1)
        if between is not None:
            between()
    return summary


def count_grid_solves(config: RunConfig, cases: Sequence[Case], algs: Sequence[str],
                      table: storage.Table) -> int:
    settings = [config.setting(s) for s in config.settings]
    done = set() if config.rerun else table.keys()
    return sum(len(t[3]) for t in grid_tasks(cases, algs, settings, config.repeat, done))
