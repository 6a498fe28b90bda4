"""One measurement: a timed solve with the garbage collector paused (``measure``,
algorithms/worker/solves.py), and its check against the independent verifier and the
reference optimum (computed once per problem).

A crash of the verifier or the reference is a harness fault: it is recorded in its own
field (``Check.harness_error``), never as the algorithm's status.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gfobench.algorithms.base import SolveResult
from gfobench.problems.problem import GraspProblem
from gfobench.reliability.reference import Reference, reference_optimum
from gfobench.reliability.verify import verify


@dataclass
class ReferenceEntry:
    """A problem's reference optimum: ``known`` False when computing it crashed."""

    reference: Reference | None
    known: bool
    error: str = ""


class ReferenceCache:
    """Reference optima computed once per key (a problem name, a trajectory step) and shared
    by every algorithm; a crash is remembered as ``known=False`` with its message."""

    def __init__(self) -> None:
        self._entries: dict[object, ReferenceEntry] = {}

    def get(self, key: object, problem: GraspProblem) -> ReferenceEntry:
        entry = self._entries.get(key)
        if entry is None:
            try:
                entry = ReferenceEntry(reference_optimum(problem), True)
            except Exception as exc:  # a reference that fails: rows say so, the run goes on
                entry = ReferenceEntry(None, False, f"{type(exc).__name__}: {exc}")
            self._entries[key] = entry
        return entry

    def __contains__(self, key: object) -> bool:
        return key in self._entries


@dataclass(frozen=True)
class Check:
    """What the benchmark stores about one result."""

    status: str  # the result's status, or "wrong"
    verified: bool
    gap: float  # nan without a reference or without x
    balance_residual: float
    cone_margin: float
    harness_error: str = ""  # a verifier or reference crash (not the algorithm's fault)


def check(problem: GraspProblem, result: SolveResult, entry: ReferenceEntry | None,
          tol: float) -> Check:
    """The verified status of ``result``; ``entry`` None: no reference for this problem
    (balance and cones only, never "verified")."""
    harness = "" if entry is None or entry.known else f"reference: {entry.error}"
    try:
        if entry is None or not entry.known:
            v = verify(problem, result, None, tol=tol, check_gap=False)
            return Check(result.status, False, math.nan, v.balance_residual, v.cone_margin,
                         harness)
        v = verify(problem, result, entry.reference, tol=tol)
    except Exception as exc:
        return Check(result.status, False, math.nan, math.inf, -math.inf,
                     f"verification raised {type(exc).__name__}: {exc}")
    gap = v.gap if entry.reference is not None and result.x is not None else math.nan
    return Check(v.status, bool(v.verified), gap, v.balance_residual, v.cone_margin)
