"""The whole run: the grid, the trajectory experiment and the plot data, stored in
``config.out``; progress goes to a callback (the CLI draws it).  The report is built
separately (``gfobench.report.build``)."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import asdict
from pathlib import Path
from typing import Protocol

from gfobench import algorithms
from gfobench.algorithms.base import Solver
from gfobench.algorithms.worker.process import start_server
from gfobench.bench.calibration import Calibration, pinned, released
from gfobench.bench.config import ALL_SETS, RunConfig, base_algorithm, with_aa
from gfobench.bench.convergence import collect_convergence
from gfobench.bench.grid import (
    RunSummary,
    build_cases,
    count_grid_solves,
    files_digest,
    run_grid,
)
from gfobench.bench.liqin import collect as collect_liqin
from gfobench.bench.measure import ReferenceCache
from gfobench.bench.paper_numbers import collect as collect_paper_numbers
from gfobench.bench.public_calls import collect as collect_public_calls
from gfobench.bench.store import storage
from gfobench.bench.store.metadata import _git_commit as git_commit
from gfobench.bench.store.metadata import (
    append_metadata,
    run_metadata,
    set_aside_damaged_metadata,
    update_last_run,
)
from gfobench.bench.store.rundir import RunLock, check_resumable, run_key
from gfobench.bench.store.schema import RESULTS
from gfobench.bench.trajectory import (
    TrajectoryPlan,
    in_process,
    plan_trajectory,
    prepare_references,
    run_trajectory,
)
from gfobench.bench.trajectory import info as trajectory_info
from gfobench.bench.workers import distributed
from gfobench.bench.workers.isolation import Isolation, grid_solver
from gfobench.errors import GfobenchError, UnknownAlgorithm
from gfobench.threads import limit_threads
from gfobench.version import __version__


class ProgressSink(Protocol):
    """Where a run reports progress: ``start(total)`` once the work is known, then
    ``update(description, advance)`` as it is done."""

    def start(self, total: int) -> None: ...

    def update(self, description: str, advance: int = 0) -> None: ...


class NoProgress:
    def start(self, total: int) -> None:
        pass

    def update(self, description: str, advance: int = 0) -> None:
        pass


def resolve_algorithms(names: Sequence[str]) -> list[str]:
    """The grid's algorithms: ``names`` (checked, deduplicated), or every registered one
    with the A/A copy of the reference algorithm (``config.with_aa``: the default run's
    noise floor; a run of chosen algorithms has none)."""
    if not names:
        return with_aa(algorithms.available())
    out: list[str] = []
    for a in names:
        if a not in algorithms.available():
            raise UnknownAlgorithm(
                f"unknown algorithm {a!r}; available: {', '.join(algorithms.available())}")
        if a not in out:
            out.append(a)
    return out


def algorithm_info(name: str) -> dict:
    """What the report says about an algorithm (stored with the run)."""
    cls = algorithms.solver_class(base_algorithm(name))
    solver = cls()
    return {"description": cls.description, "stopping": cls.stopping, "variant": cls.variant,
            "maxdet": bool(solver.maxdet), "strict": bool(solver.strict),
            "exact_cones": bool(solver.exact_cones), "warm_start": str(cls.warm_start),
            "default_max_iter": int(cls.default_max_iter),
            "max_contacts": cls.max_contacts, "max_repeat": cls.max_repeat}


def run(config: RunConfig, *, argv: Sequence[str] | None = None,
        progress: ProgressSink | None = None,
        starting: Callable[[Path], None] | None = None) -> RunSummary:
    """Measure everything ``config`` asks for that ``config.out`` does not hold yet;
    ``starting(out)`` is called once ``out`` is known to accept this run, before anything
    is written there."""
    for s in config.sets:
        if s not in ALL_SETS:
            raise GfobenchError(f"unknown problem set {s!r}; choose from {', '.join(ALL_SETS)}")
    for s in config.settings:
        config.setting(s)
    if config.distributed:
        distributed.require()  # before anything is written
    algs = resolve_algorithms(config.algorithms)
    out = Path(config.out)
    key = run_key(config.to_dict() | {"problem_files": files_digest(config.problems)},
                  __version__, git_commit())
    check_resumable(out, key)  # refused before anything is written (or compiled)
    if starting is not None:
        starting(out)
    # every solver library loaded now (warmed only where this process solves: in the
    # default run each algorithm's worker process warms its own) ...
    solvers = {a: grid_solver(a) if config.in_process or config.distributed
               else algorithms.solver_class(base_algorithm(a))(record=False) for a in algs}
    limit_threads()  # ... so that the limit reaches all their BLAS and OpenMP pools
    meta = run_metadata(argv, config.to_dict())
    with RunLock(out):
        check_resumable(out, key)  # again, under the lock
        set_aside_damaged_metadata(out)
        # worker processes: this process, their fork server and every worker on the least
        # busy CPU for the whole run (calibration.pinned): a process's CPU sets its speed
        isolated = not (config.distributed or config.in_process)
        with pinned() if isolated else nullcontext():
            summary, finished = _run(config, solvers, out, meta | {"key": key},
                                     progress or NoProgress())
        if finished:
            storage.fold_journals(out)
        return summary


def _run(config: RunConfig, solvers: dict[str, Solver], out: Path, meta: dict,
         progress: ProgressSink) -> tuple[RunSummary, bool]:
    algs = list(solvers)
    t_start = time.perf_counter()
    append_metadata(out, meta | {
        "algorithms": {a: algorithm_info(a) for a in algs},
        "settings": {s: asdict(config.setting(s)) for s in config.settings},
        "trajectory": trajectory_info(config) if "trajectory" in config.sets else None})
    cases = build_cases(config)
    refs = ReferenceCache()
    table = storage.Table(out, RESULTS)
    summary = RunSummary()
    plan: TrajectoryPlan | None = None
    finished = False
    calibration = Calibration(save=lambda records: update_last_run(out, calibration=records))
    calibration.take()  # the machine at the run's start (and every few minutes, and at its end)
    try:
        if not (config.distributed or config.in_process):
            start_server()  # the workers' warm fork server loads while references are computed
        if "trajectory" in config.sets:
            progress.update("trajectory: reference optima")
            plan = plan_trajectory(config, algs, out)
            prepare_references(plan, refs)
        total = count_grid_solves(config, cases, algs, table) + (
            plan.pending_steps if plan else 0)
        progress.start(max(total, 1))
        if config.distributed:  # in-process on every dask worker
            distributed.run_grid(config, table, cases, algs, solvers, refs,
                                 progress=progress.update, summary=summary)
        elif config.in_process:
            run_grid(config, table, cases, algs, solvers, refs, progress=progress.update,
                     summary=summary, between=calibration.maybe)
        if config.distributed or config.in_process:
            table.flush()
            if plan is not None:
                summary.trajectory_rows = run_trajectory(plan, in_process(solvers), refs,
                                                         progress=progress.update,
                                                         between=calibration.maybe)
        else:  # a worker process per algorithm (bench/workers/isolation.py), all alive:
            # the grid, then the trajectory passes, each interleaved across the algorithms
            with Isolation() as isolation:
                run_grid(config, table, cases, algs, solvers, refs, progress=progress.update,
                         summary=summary, results=isolation.results,
                         between=calibration.maybe)
                table.flush()
                if plan is not None:
                    summary.trajectory_rows += run_trajectory(
                        plan, isolation.steps, refs, progress=progress.update,
                        between=calibration.maybe)
        progress.update("convergence data, the paper's numbers")
        collect_convergence(out, algs, config.rerun)
        if "paper" in config.sets:
            collect_paper_numbers(out, config.rerun)
            progress.update("Li-Qin against the number of fingers")
            collect_liqin(out, config.rerun, algs, repeat=config.liqin_repeat)
        if "maxdet-kkt" in algs:
            progress.update("the public calls on the user's clock")
            with released():  # on every core: solve_batch(parallel=True) is one of them
                collect_public_calls(out, config.rerun, rounds=config.public_rounds)
        calibration.take()
        progress.update("done")
        finished = True
    finally:
        table.close()
        if plan is not None:
            plan.table.close()
        summary.elapsed_s = time.perf_counter() - t_start
        update_last_run(out, finished=finished, elapsed_s=round(summary.elapsed_s, 1),
                        rows=summary.rows, trajectory_rows=summary.trajectory_rows)
    return summary, finished
