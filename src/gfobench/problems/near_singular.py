"""Grasps at a controlled distance from a singular configuration (HTL phase I singular).

From a singular grasp of the ``singular`` set, the friction coefficient of contact 0 is
scaled by (1 + d): a sphere grasp with sum n_i / mu_i = 0 (or an antipodal pair with one
mu) then holds the identity as an internal force only up to O(d), so the rank test passes
and phase I runs, on a Newton system whose conditioning degrades as d -> 0.  The distances
are ``DISTANCES``; the rolling trajectory's last second adds steps at ``TIME_TO_END`` s
before its (singular, symmetric) end.
"""

from __future__ import annotations

import re
from dataclasses import replace

from gfobench.problems.problem import GraspProblem
from gfobench.problems.trajectory import trajectory

DISTANCES = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
TIME_TO_END = (1.0, 1e-1, 1e-2, 1e-3)  # s before the trajectory's end (1 kHz steps)
_NAME = re.compile(r"-(d|dt)([0-9.e+-]+)(?:-|$)")


def perturbed(base: GraspProblem, d: float, name: str) -> GraspProblem:
    """``base`` with mu of contact 0 scaled by (1 + d)."""
    c0 = base.contacts[0]
    contacts = (replace(c0, mu=c0.mu * (1.0 + d)), *base.contacts[1:])
    return GraspProblem(contacts, base.wrench, base.e0, name)


def near_singular_set(bases: list[GraspProblem]) -> list[GraspProblem]:
    """Every base grasp at every distance, then the trajectory's last second."""
    out = []
    for b in bases:
        stem = b.name.replace("singular-", "near-singular-")
        out += [perturbed(b, d, f"{stem}-d{d:.0e}") for d in DISTANCES]
    traj = trajectory()
    last = len(traj) - 1
    for dt in TIME_TO_END:
        step = last - int(round(dt * traj.rate))
        out.append(replace(traj.problem(step), name=f"near-singular-trajectory-dt{dt:.0e}"))
    return out


def distance_of(name: str) -> tuple[str, float] | None:
    """("d", distance) or ("dt", seconds to the end) read back from a problem's name."""
    m = _NAME.search(name)
    return (m.group(1), float(m.group(2))) if m else None
