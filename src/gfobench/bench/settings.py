"""Tolerance settings of the benchmark: one named accuracy target passed to every solver.

``tol`` is the target accuracy in phi (absolute suboptimality, conventions.md section 4);
each algorithm maps it onto its own stopping parameters and declares the mapping
(``Solver.stopping``).  ``max_iter=None`` keeps each
algorithm's own iteration cap (a Newton step and a gradient-flow step are not comparable).
"""

from __future__ import annotations

from dataclasses import replace

from gfobench.algorithms.arguments import Setting  # one tolerance setting of the grid
from gfobench.errors import GfobenchError

SETTINGS: dict[str, Setting] = {
    s.name: s
    for s in (
        Setting("low", 1e-4, None, 1.0, "control-loop accuracy: phi within 1e-4"),
        Setting("mid", 1e-6, None, 1.0, "the default: phi within 1e-6"),
        Setting("high", 1e-9, None, 1.0, "reference-like accuracy: phi within 1e-9"),
    )
}
DEFAULT_SETTINGS: tuple[str, ...] = tuple(SETTINGS)


def effective(name: str, time_limit_cap: float | None = None) -> Setting:
    """The setting ``name`` with its time limit capped (``--quick`` caps it)."""
    s = get(name)
    if time_limit_cap is not None and time_limit_cap < s.time_limit:
        s = replace(s, time_limit=time_limit_cap)
    return s


def get(name: str) -> Setting:
    """The setting called ``name``; GfobenchError naming the choices otherwise."""
    try:
        return SETTINGS[name]
    except KeyError:
        raise GfobenchError(
            f"unknown settings {name!r}; choose from {', '.join(SETTINGS)}"
        ) from None
