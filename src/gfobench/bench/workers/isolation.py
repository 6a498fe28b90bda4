"""The grid's solves and the trajectory's steps in a worker process per algorithm, under a
hard limit.

A foreign solver can block inside one call, ignoring its time limit, or bring the process
down; ``gfobench run`` therefore solves in a worker (algorithms/worker/) per algorithm, all
alive for the run: the interleaved grid sends one repetition at a time to each
algorithm's worker in turn (``SolveWorker.results``, algorithms/worker/solves.py: the
alarm, the hard limit, the kill), the trajectory one step (``Worker.steps``, the request
of serve.py).  Timing stays in the worker (the harness's clock); the parent keeps
references and checks.  Every repetition and every step gets its row.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from gfobench.algorithms.base import SolveResult, Status
from gfobench.algorithms.worker.messages import Error, Lost, Next, Stop
from gfobench.algorithms.worker.process import Factory, make_solver
from gfobench.algorithms.worker.solves import HardLimits, SolveWorker, aborted
from gfobench.bench.config import base_algorithm
from gfobench.bench.settings import Setting
from gfobench.bench.trajectory import StepOut
from gfobench.bench.workers.serve import StepsTask
from gfobench.problems.problem import GraspProblem
from gfobench.problems.trajectory import Trajectory


def grid_solver(name: str) -> Any:
    """The grid's default factory: ``make_solver`` of the registered algorithm behind a
    grid name (``htl (A/A)`` -> ``htl``)."""
    return make_solver(base_algorithm(name))


@dataclass(frozen=True)
class IsolationSetup:
    """How a process (a dask worker) builds its solvers (``configure_isolation``)."""

    factory: Factory = grid_solver
    limits: HardLimits = field(default_factory=HardLimits)


_setup = IsolationSetup()


def configure_isolation(factory: Factory, limits: HardLimits) -> None:
    """Set this process's IsolationSetup (e.g. ``client.run(configure_isolation, ...)``)."""
    global _setup
    _setup = IsolationSetup(factory, limits)


def isolation_setup() -> IsolationSetup:
    return _setup


def _lost_step(name: str, step: int, result: SolveResult) -> StepOut:
    """The row of a trajectory step that did not come back from its worker."""
    return StepOut(step, False, 0.0, result.solve_s, result)


class Worker(SolveWorker):
    """One algorithm's worker process (a grid name: ``htl (A/A)`` runs ``htl``), for the
    grid's repetitions (``results``) and the trajectory's passes (``steps``)."""

    def __init__(self, name: str, factory: Factory = grid_solver,
                 limits: HardLimits | None = None, warm: bool = True) -> None:
        super().__init__(name, factory, limits, warm, base_algorithm(name))

    def steps(self, setting: Setting, traj: Trajectory, mode: str, start: int,
              x_prev: Any) -> Iterator[StepOut]:
        """A trajectory pass from ``start`` (a ``trajectory.Stepper``): each step measured in
        the worker, checked and stored by the consumer before the next one runs.  A step
        stopped by the alarm or past the hard limit is a ``time_limit`` step, a death a
        ``crashed`` one; the pass goes on from the next step with a fresh worker, cold."""
        while start < len(traj):
            why = self.proc.ensure_ready()
            if why:
                yield _lost_step(self.name, start, aborted(
                    self.name, Status.CRASHED, f"not run: {why}", 0.0))
                return
            self.proc.send(StepsTask(setting, traj, mode, start, x_prev))
            self.proc.busy, limit = True, self.limits.first(setting, 1)
            while start < len(traj):
                t0 = time.monotonic()
                reply = self.proc.receive(limit, setting.time_limit)
                if isinstance(reply, Lost):
                    yield _lost_step(self.name, start,
                                     reply.result(self.name, f" during step {start}"))
                    break
                if isinstance(reply, Error):  # the worker is alive: the next step there
                    self.proc.busy = False
                    yield _lost_step(self.name, start, aborted(
                        self.name, Status.FAILED, f"harness error in the worker: "
                        f"{reply.message}", time.monotonic() - t0))
                    break
                out: StepOut = reply.out  # type: ignore[union-attr]
                try:
                    yield out
                except GeneratorExit:  # the consumer stops the pass (its time cap)
                    self.proc.send(Stop())
                    self.proc.busy = False
                    raise
                start = out.step + 1
                self.proc.send(Next())  # a worker dead by now shows at the next receive
                limit = self.limits.hard(setting)
            else:
                self.proc.busy = False
                return
            start, x_prev = start + 1, None  # after a kill or a death: the next step, cold

class Isolation:
    """The run's workers: one per algorithm, all alive, asked one request at a time."""

    def __init__(self, factory: Factory = grid_solver, limits: HardLimits | None = None
                 ) -> None:
        self.factory, self.limits = factory, limits or HardLimits()
        self.workers: dict[str, Worker] = {}

    def worker(self, name: str) -> Worker:
        if name not in self.workers:  # started at its first request
            self.workers[name] = Worker(name, self.factory, self.limits)
        return self.workers[name]

    def results(self, name: str, problem: GraspProblem, setting: Setting, warmup: int,
                reps: Sequence[int]) -> Iterator[tuple[int, SolveResult]]:
        """A grid task in ``name``'s worker (a ``grid.Results`` row source)."""
        yield from self.worker(name).results(problem, setting, warmup, reps)

    def steps(self, name: str, setting: Setting, traj: Trajectory, mode: str, start: int,
              x_prev: Any) -> Iterator[StepOut]:
        """A trajectory pass in ``name``'s worker (a ``trajectory.Stepper``)."""
        yield from self.worker(name).steps(setting, traj, mode, start, x_prev)

    def close(self) -> None:
        while self.workers:
            self.workers.popitem()[1].stop()

    def __enter__(self) -> Isolation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
