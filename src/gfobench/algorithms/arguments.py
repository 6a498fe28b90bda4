"""The numbers every solve takes (``tol``, ``max_iter``, ``time_limit``), checked before use:
a string, a boolean or NaN is an InvalidOption, never silently converted; a named set of
them (``Setting``: the benchmark's tolerance settings, bench/settings.py)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gfobench.errors import InvalidOption


@dataclass(frozen=True)
class Setting:
    """One named tolerance setting: the numbers passed to every ``Solver.solve``."""

    name: str
    tol: float  # target accuracy in phi, passed as ``tol`` to Solver.solve
    max_iter: int | None  # None: the algorithm's own ``default_max_iter``
    time_limit: float  # seconds per solve, passed as ``time_limit``
    description: str


def _number(name: str, value: Any, integer: bool = False, positive: bool = True) -> Any:
    """``value`` checked as a solve argument: a real (``integer``: an int), > 0 when
    ``positive`` (else any but NaN)."""
    if type(value) is (int if integer else float) and (value > 0 if positive else
                                                       value == value):
        return value  # the common case, checked at the cost of a comparison
    kinds = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, bool | np.bool_) or not isinstance(value, kinds) or not (
            value > 0 if positive else value == value):
        want = ("a positive " if positive else "a ") + ("integer" if integer else "number")
        raise InvalidOption(f"{name} must be {want}, got {type(value).__name__} {value!r:.40}")
    return int(value) if integer else float(value)


def solve_limits(tol: Any, max_iter: Any, time_limit: Any, default_tol: float,
                 default_max_iter: int) -> tuple[float, int, float | None]:
    """(tol, max_iter, time_limit) of a solve, defaults filled in; InvalidOption for a
    string, a bool or NaN, and a max_iter or time_limit <= 0 (a tol <= 0: never converged
    by tol, the solve runs to its iteration or time limit)."""
    return (default_tol if tol is None else _number("tol", tol, positive=False),
            default_max_iter if max_iter is None else _number("max_iter", max_iter, True),
            None if time_limit is None else _number("time_limit", time_limit))
