"""The trajectory's request, served in a worker (algorithms/worker/; the grid's is
``solves.GridTask`` there): a pass from a step, each step measured and sent (``Step``),
then wait for ``Next`` (``Stop``: the pass ends there).
"""

from __future__ import annotations

from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from gfobench.algorithms.base import Solver
from gfobench.algorithms.worker.messages import Error, Next, Step
from gfobench.algorithms.worker.solves import only
from gfobench.bench.settings import Setting
from gfobench.bench.trajectory import local_steps
from gfobench.problems.trajectory import Trajectory


@dataclass(frozen=True)
class StepsTask:
    """A trajectory pass from ``start`` (warm from ``x_prev`` in the warm mode)."""

    setting: Setting
    traj: Trajectory
    mode: str
    start: int
    x_prev: Any

    def serve(self, conn: Connection, solvers: dict[str, Solver]) -> None:
        solver = only(solvers)
        solver._offline_cache.clear()  # as a fresh worker: none of the grid's history
        try:
            for out in local_steps(solver, self.setting, self.traj, self.mode, self.start,
                                   self.x_prev):
                conn.send(Step(out))
                if not isinstance(conn.recv(), Next):
                    break
        except Exception as exc:  # the harness's fault, not a hang: said, not fatal
            conn.send(Error(f"{type(exc).__name__}: {exc}"))
