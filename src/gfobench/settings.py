"""Tolerance settings of the benchmark: one named accuracy target passed to every solver.

``tol`` is the target accuracy in phi (absolute suboptimality, conventions.md section 4);
each algorithm maps it onto its own stopping parameters and documents the mapping in its
module (``Solver.stopping`` or the module docstring).  ``max_iter=None`` keeps each
algorithm's own iteration cap (a Newton step and a gradient-flow step are not comparable).
"""

from __future__ import annotations

from dataclasses import dataclass

from gfobench.errors import GfobenchError


@dataclass(frozen=True)
class Setting:
    """One tolerance setting of the grid."""

    name: str
    tol: float  # target accuracy in phi, passed as ``tol`` to Solver.solve
    max_iter: int | None  # None: the algorithm's own ``default_max_iter``
    time_limit: float  # seconds per solve, passed as ``time_limit``
    verify_tol: float  # gap allowed by gfobench.verify before "optimal" becomes "wrong"
    description: str


SETTINGS: dict[str, Setting] = {
    s.name: s
    for s in (
        Setting("low", 1e-4, None, 2.0, 1e-3, "control-loop accuracy: phi within 1e-4"),
        Setting("mid", 1e-6, None, 2.0, 1e-5, "default: phi within 1e-6"),
        Setting("high", 1e-9, None, 5.0, 1e-7, "reference-like accuracy: phi within 1e-9"),
    )
}
DEFAULT_SETTINGS: tuple[str, ...] = ("mid",)


def get(name: str) -> Setting:
    """The setting called ``name``; GfobenchError naming the choices otherwise."""
    try:
        return SETTINGS[name]
    except KeyError:
        raise GfobenchError(
            f"unknown settings {name!r}; choose from {', '.join(SETTINGS)}"
        ) from None
