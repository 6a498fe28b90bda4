"""A grasp in other units: lengths times s, forces times w (the scale-invariance tests)."""

from __future__ import annotations

from gfobench.problems.contact import Contact
from gfobench.problems.problem import GraspProblem


def rescaled(p: GraspProblem, s: float, w: float) -> GraspProblem:
    """p with lengths times s and forces times w; e0 (unit 1/force) converted with them."""
    cs = tuple(Contact.create(c.position * s, c.normal, c.model.value,
                              c.mu if c.mu else None,
                              None if c.mu_torsion is None else c.mu_torsion * s, c.tangent)
               for c in p.contacts)
    e0 = p.weights / w
    e0[p.torsion_index] /= s
    f = p.wrench * w
    f[3:] *= s
    return GraspProblem(cs, f, e0, p.name)
