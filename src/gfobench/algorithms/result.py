"""What a solve returns: ``Status``, the ``WarmStart`` contracts, ``RunOutput`` (an
algorithm's ``run``) and ``SolveResult`` (the harness's result, with the claims it is
judged by).  ``algorithms.base`` re-exports them."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, fields
from enum import StrEnum
from typing import Any

import numpy as np

#: a message, or a function that makes it (called when the message is first read)
Text = str | Callable[[], str]


def text(value: Text) -> str:
    """The message ``value`` stands for."""
    return value if isinstance(value, str) else value()


class _LazyText:
    """A dataclass field that reads as ``str`` and may be given as a ``Text`` function: a
    real-time call formats its message only if somebody reads it."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.slot = "_" + name

    def __get__(self, obj: Any, owner: type | None = None) -> str:
        if obj is None:
            return ""  # the field's default
        value = obj.__dict__[self.slot]
        if not isinstance(value, str):
            value = obj.__dict__[self.slot] = value()
        return value

    def __set__(self, obj: Any, value: Text) -> None:
        obj.__dict__[self.slot] = value


class Status(StrEnum):
    """The status of a solve (a ``str``: ``Status.OPTIMAL == "optimal"``)."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"  # a strictly feasible point (feasibility-only methods: no optimum)
    INFEASIBLE = "infeasible"  # the grasp cannot hold its wrench
    UNBOUNDED = "unbounded"  # phi unbounded below on the feasible set (x: a feasible point)
    SINGULAR = "singular"  # HTL phase I is singular here (rank test)
    MAX_ITER = "max_iter"
    TIME_LIMIT = "time_limit"
    FAILED = "failed"
    CRASHED = "crashed"  # set only by the benchmark: the solve's worker process died
    WRONG = "wrong"  # set only by gfobench.verify: a claim that failed verification


STATUSES: tuple[str, ...] = tuple(s.value for s in Status if s is not Status.WRONG)


class WarmStart(StrEnum):
    """What a solver does with ``start`` (its warm-start contract)."""

    PROJECTED = "projected"  # moved onto G x = f_o, used when strictly inside the cones
    GUESS = "guess"  # handed to the method as its initial iterate
    IGNORED = "ignored"  # every solve is cold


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
    message: Text = ""  # a str, or a function making it (formatted only when read)
    iterations: int = 0
    own_objective: float | None = None  # the algorithm's own objective, where it differs
    iterates: list[tuple[float, np.ndarray]] = field(default_factory=list)  # (elapsed, x_k)
    certificate: np.ndarray | None = None  # infeasible: w, unbounded: d (gfobench.certificate)
    #: optimality: nu with e0 - grad log det Q(x) + G^T nu = 0 (the harness bounds the gap
    #: from it in one pass: algorithms.claims.checked), in the units of the problem ``run`` got
    multipliers: np.ndarray | None = None
    #: ``claims.checked(problem, x, multipliers)`` computed inside the solver's own compiled
    #: call (solvers that scale themselves only: it must be in the problem's units)
    checked: np.ndarray | None = None


@dataclass
class SolveResult:
    """One solve: forces, status and timings; phi is computed by the harness, off the clock.

    ``x``: the forces (None when the solve gives none), stacked per contact in its frame
    (see GraspProblem; ``problem.forces_world(x)`` in the object frame); ``status``: a
    Status; ``objective``: phi(x) (inf outside the open cones); ``iterations``: the
    algorithm's own count; ``setup_s`` / ``solve_s``: off-line / on-line seconds;
    ``history``: per-iterate phi and lambda_min (solvers built with ``record=True``);
    ``certificate``: infeasible: w, G^T w in K*, w . f_o < 0; unbounded: d, G d = 0, d in
    K, e0 . d <= 0 (gfobench.certificate); ``multipliers``: for ``optimal`` from a solver
    that hands them, nu with e0 - grad log det Q(x) + G^T nu = 0 (the certificate of
    optimality the harness's gap bound used); ``y``: x = x0 + V y from solvers in y on a
    problem in its own units (else None: ``problem.V.T @ (x - problem.x0)``).

    The result also carries what its solver claims about it, so that ``gfobench.verify``
    judges it by those claims: ``maxdet`` (x minimizes phi), ``strict`` (x strictly inside
    the cones), ``exact_cones`` (``infeasible`` is about the true cones), the ``tol`` it
    was asked for and the solver's ``warm_start`` contract.
    """

    algorithm: str
    status: Status
    x: np.ndarray | None
    y: np.ndarray | None = None
    message: str = _LazyText()  # type: ignore[assignment]  # given as str or Text
    iterations: int = 0
    objective: float = math.inf  # phi(x) = e0^T x - log det Q(x); inf outside the open cone
    own_objective: float | None = None
    history: list[HistoryEntry] = field(default_factory=list)
    setup_s: float = 0.0  # off-line part (0 when reused from the cache)
    solve_s: float = 0.0  # on-line part
    maxdet: bool = True
    strict: bool = True
    exact_cones: bool = True
    tol: float = math.nan
    warm_start: WarmStart = WarmStart.IGNORED
    certificate: np.ndarray | None = None
    multipliers: np.ndarray | None = None

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> SolveResult:
        """The result whose instance dictionary is ``fields``: the fields by name (the
        message as ``_message``, a str or Text; a field left out reads its class default,
        which ``template`` leaves out), e.g. a template with the per-solve fields added.
        The real-time paths' constructor: no per-field defaults to fill in, a fifth of
        ``__init__``'s cost."""
        r = cls.__new__(cls)
        r.__dict__ = fields
        return r

    def template(self, *per_solve: str) -> dict[str, Any]:
        """This result's instance fields but those equal to their class default, and the
        ``per_solve`` fields whatever their value (a ``from_fields`` template: a copy of it
        takes each solve's fields without growing, and copies fewer entries)."""
        return {k: v for k, v in self.__dict__.items() if k in per_solve
                or not (k in _CLASS_DEFAULTS and _same(_CLASS_DEFAULTS[k], v))}

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_message"] = self.message  # made now: a function does not pickle
        return state

    @property
    def time_s(self) -> float:
        return self.setup_s + self.solve_s

    @property
    def ok(self) -> bool:
        """The solve did what it claims: optimal forces, or a feasible point from a
        feasibility-only method."""
        return self.status in (Status.OPTIMAL, Status.FEASIBLE)


#: the fields whose default is a class attribute (what an instance without them reads)
_CLASS_DEFAULTS = {f.name: f.default for f in fields(SolveResult)
                   if f.default is not MISSING and f.name != "message"}


def _same(a: Any, b: Any) -> bool:
    return a is b or (type(a) is type(b) and not isinstance(a, float) and a == b)

