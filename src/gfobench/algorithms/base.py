"""The one solver interface: every algorithm is a Solver returning a SolveResult.

The harness (``Solver.solve``) owns timing, the common objective and error handling, so an
algorithm module only implements ``setup`` (off-line, reusable across problems with the same
contact models) and ``run`` (on-line).  Only ``setup`` and ``run`` are on the clock.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from gfobench.problems.problem import GraspProblem

Status = Literal["optimal", "infeasible", "singular", "max_iter", "time_limit", "failed"]
STATUSES: tuple[str, ...] = ("optimal", "infeasible", "singular", "max_iter", "time_limit",
                             "failed")


@dataclass(frozen=True)
class HistoryEntry:
    """One iterate: the common objective phi, seconds since the on-line start, lambda_min(Q)."""

    objective: float
    elapsed: float
    min_eig: float


@dataclass
class RunOutput:
    """What an algorithm's ``run`` returns; the harness turns it into a SolveResult."""

    status: Status
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    message: str = ""
    iterations: int = 0
    own_objective: float | None = None  # the algorithm's own objective, where it differs
    iterates: list[tuple[float, np.ndarray]] = field(default_factory=list)  # (elapsed, x_k)
    certificate: np.ndarray | None = None  # w: G^T w in K*, w.f_o < 0 (status infeasible)


@dataclass
class SolveResult:
    """One solve: forces, status and timings; phi is computed by the harness, off the clock."""

    algorithm: str
    status: Status
    x: np.ndarray | None
    y: np.ndarray | None = None
    message: str = ""
    iterations: int = 0
    objective: float = math.inf  # phi(x) = e0^T x - log det Q(x); inf outside the open cone
    own_objective: float | None = None
    history: list[HistoryEntry] = field(default_factory=list)
    setup_s: float = 0.0  # off-line part (0 when reused from the cache)
    solve_s: float = 0.0  # on-line part
    certificate: np.ndarray | None = None  # w: G^T w in K*, w.f_o < 0 (status infeasible)

    @property
    def time_s(self) -> float:
        return self.setup_s + self.solve_s

    @property
    def ok(self) -> bool:
        return self.status == "optimal"


class Deadline:
    """A wall-clock limit an iterative algorithm polls between iterations."""

    __slots__ = ("t_end",)

    def __init__(self, time_limit: float | None) -> None:
        self.t_end = math.inf if time_limit is None else time.perf_counter() + time_limit

    def passed(self) -> bool:
        return self.t_end != math.inf and time.perf_counter() > self.t_end


class Solver(ABC):
    """An algorithm for the GFO problem.  Subclasses set ``name``, ``description`` and
    implement ``run`` (and ``setup`` if they have an off-line part)."""

    name: ClassVar[str]
    description: ClassVar[str]
    #: True when the algorithm minimizes the common max-det objective phi; its result is then
    #: checked against the reference optimum.  Baselines with another objective set False.
    maxdet: ClassVar[bool] = True
    #: True when the result must lie strictly inside the cones (phi finite).
    strict: ClassVar[bool] = True
    #: False when the algorithm replaces the friction cones by inner approximations, so its
    #: ``infeasible`` is about its own, smaller problem and is not counted as wrong.
    exact_cones: ClassVar[bool] = True
    default_tol: ClassVar[float] = 1e-9
    default_max_iter: ClassVar[int] = 100

    def __init__(self, **options: Any) -> None:
        self.options = options

    #: off-line entries kept per solver instance (random mu makes many contact-model lists)
    offline_cache_size: ClassVar[int] = 256

    def setup(self, problem: GraspProblem) -> Any:
        """Off-line work that depends only on the contact models (cache it by
        ``problem.model_key``, e.g. with ``cached_offline``).  Default: nothing."""
        return None

    def cached_offline(self, problem: GraspProblem, build: Callable[[GraspProblem], Any]) -> Any:
        """``build(problem)`` once per ``problem.model_key``; the oldest entry goes when full."""
        cache: dict[tuple, Any] = self.__dict__.setdefault("_offline_cache", {})
        entry = cache.get(problem.model_key)
        if entry is None:
            if len(cache) >= self.offline_cache_size:
                cache.pop(next(iter(cache)))
            entry = cache[problem.model_key] = build(problem)
        return entry

    @abstractmethod
    def run(
        self,
        problem: GraspProblem,
        offline: Any,
        *,
        start: np.ndarray | None,
        tol: float,
        max_iter: int,
        deadline: Deadline,
    ) -> RunOutput:
        """The on-line solve."""

    def solve(
        self,
        problem: GraspProblem,
        *,
        start: np.ndarray | None = None,
        tol: float | None = None,
        max_iter: int | None = None,
        time_limit: float | None = None,
    ) -> SolveResult:
        """Solve ``problem``; never raises on a well-formed problem."""
        tol = self.default_tol if tol is None else float(tol)
        max_iter = self.default_max_iter if max_iter is None else int(max_iter)
        t0 = time.perf_counter()
        try:
            offline = self.setup(problem)
            t1 = time.perf_counter()
            out = self.run(problem, offline, start=start, tol=tol, max_iter=max_iter,
                           deadline=Deadline(time_limit))
            t2 = time.perf_counter()
        except Exception as exc:  # numerical trouble is a status, not a crash
            t2 = time.perf_counter()
            return SolveResult(self.name, "failed", None, message=f"{type(exc).__name__}: {exc}",
                               solve_s=t2 - t0)
        x = None if out.x is None else np.asarray(out.x, float)
        if x is not None and (x.shape != (problem.n,) or not np.all(np.isfinite(x))):
            return SolveResult(self.name, "failed", None, message="non-finite or misshapen x",
                               iterations=out.iterations, setup_s=t1 - t0, solve_s=t2 - t1)
        history = [
            HistoryEntry(problem.objective(xk), el, problem.min_eig(xk)) for el, xk in out.iterates
        ]
        return SolveResult(
            algorithm=self.name,
            status=out.status,
            x=x,
            y=out.y,
            message=out.message,
            iterations=out.iterations,
            objective=problem.objective(x) if x is not None else math.inf,
            own_objective=out.own_objective,
            history=history,
            setup_s=t1 - t0,
            solve_s=t2 - t1,
            certificate=out.certificate,
        )
