"""The nondimensional twin of a GraspProblem: forces divided by F, lengths by L.

x = d x_s with d = F (x_tau: F L); f_o = r b_s with r = F on the force rows, F L on the
moment rows; positions and mu_torsion / L; e0_s = e0 d (given explicitly).  Then
G_s = r^-1 G d, Q(x) = F Q_s(x_s) and phi(x) = phi_s(x_s) - n log F: the same optimum,
in units where it is O(1).  F = n / |e0|_1 (e0_tau weighted by L), the scale e0 sets (with
f_o = 0 the optimum has e0.x = n; the barrier's eigenvalues live there, which is what the
interior-point solvers' absolute tolerances see), else (e0 = 0) (|f| + |m| / L) / k, the
one f_o sets; L = max |p_i| (else max mu_t, else 1).  Both are rounded to the nearest
power of two, so the scaling is exact in floating point, a problem at unit scale is its own
twin (bit for bit) and grasps of one size share their scaled contact models (``model_key``).
maxdet-kkt scales itself instead (``kernels/units.py``, inside its compiled call): its F is
the sum of both scales, unrounded, because its first weight stage is their ratio (F_e / F);
the forces found do not depend on either choice of units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, TypeVar

import numpy as np

from gfobench.problems.contact import Contact


class Grasp(Protocol):
    """What a twin is made of: a GraspProblem (problem.py imports this module, not back)."""

    @property
    def contacts(self) -> tuple[Contact, ...]: ...
    @property
    def wrench(self) -> np.ndarray: ...
    @property
    def name(self) -> str: ...
    @property
    def k(self) -> int: ...
    @property
    def n(self) -> int: ...
    @property
    def positions(self) -> np.ndarray: ...
    @property
    def weights(self) -> np.ndarray: ...
    @property
    def torsion_index(self) -> np.ndarray: ...
    @property
    def frames(self) -> np.ndarray: ...
    @property
    def G(self) -> np.ndarray: ...


P = TypeVar("P", bound=Grasp)


@dataclass(frozen=True)
class Units:
    """The force and length units of a nondimensional twin (powers of two)."""

    F: float  # force unit
    L: float  # length unit
    d: np.ndarray  # x = d x_s (F; F L on x_tau)
    rows: np.ndarray  # f_o = rows b_s (F on forces, F L on moments)

    @property
    def identity(self) -> bool:
        return self.F == 1.0 and self.L == 1.0

    def to_twin(self, start: np.ndarray | None) -> np.ndarray | None:
        """A start point in the twin's units (as given when it is not an n-vector)."""
        if start is None or self.identity:
            return start
        s = np.asarray(start, dtype=float)
        return s / self.d if s.shape == self.d.shape else start

    def certificate_back(self, w_s: np.ndarray) -> np.ndarray:
        """The twin's certificate in the problem's units, unit norm: w = r^-1 w_s, so
        G^T w = d^-1 G_s^T w_s stays in the dual cones and w.f_o = w_s.b_s < 0."""
        w = np.asarray(w_s, float) / self.rows
        norm = float(np.linalg.norm(w))
        return w / norm if norm > 0 else w

    def phi_shift(self, n: int) -> float:
        """phi(x) - phi_s(x_s) = -n log F."""
        return -n * math.log(self.F)


def power_of_two(v: float) -> float:
    """The power of two nearest to v > 0 (in log scale); 1 for v <= 0 or non-finite."""
    if not (v > 0.0 and math.isfinite(v)):
        return 1.0
    m, e = math.frexp(v)  # v = m 2^e, 0.5 <= m < 1
    return math.ldexp(1.0, e if m >= math.sqrt(0.5) else e - 1)


def scales(problem: Grasp) -> tuple[float, float]:
    """(F, L) of ``problem``, unrounded (see the module docstring)."""
    L = float(np.max(np.linalg.norm(problem.positions, axis=1)))
    if not L > 0.0:
        L = max((c.mu_torsion or 0.0 for c in problem.contacts), default=0.0)
    L = L if L > 0.0 else 1.0
    f = problem.wrench
    F_b = (float(np.linalg.norm(f[:3])) + float(np.linalg.norm(f[3:])) / L) / problem.k
    a = np.abs(problem.weights)
    e1 = float(a.sum()) + float(a[problem.torsion_index].sum()) * (L - 1.0)
    F_e = problem.n / e1 if e1 > 0.0 else 0.0
    return (F_e if F_e > 0.0 else F_b), L


def units_of(problem: Grasp) -> Units | None:
    """The Units of a nondimensional twin; None for a problem in its own units."""
    return problem.__dict__.get("_units")


def force_unit(problem: Grasp) -> float:
    """F of a nondimensional twin (1 for a problem in its own units): a solver option given
    in the problem's force units (socp's margin, BHM's Wi) is converted with it."""
    u = units_of(problem)
    return 1.0 if u is None else u.F


def nondimensional(problem: P) -> tuple[P, Units]:
    """The twin of ``problem`` and its Units (built once, cached on the problem)."""
    cached = problem.__dict__.get("_nondimensional")
    if cached is not None:
        return cached
    own = units_of(problem)
    F, L = (1.0, 1.0) if own is not None else (power_of_two(v) for v in scales(problem))
    d = np.full(problem.n, F)
    d[problem.torsion_index] = F * L
    rows = np.array([F, F, F, F * L, F * L, F * L])
    units = Units(F, L, d, rows)
    twin = problem if units.identity else _twin(problem, units)
    problem.__dict__["_nondimensional"] = (twin, units)  # frozen dataclass: a derived cache
    return twin, units


def _twin(problem: P, u: Units) -> P:
    """The scaled problem, built without re-validation: dividing by powers of two keeps a
    valid problem valid (frames, normals and mu unchanged), and G_s = r^-1 G d exactly."""
    contacts = []
    for c in problem.contacts:
        t = Contact.__new__(Contact)
        mut = c.mu_torsion / u.L if c.mu_torsion is not None else None
        fields: dict[str, object] = {"position": c.position / u.L, "normal": c.normal,
                                     "model": c.model, "mu": c.mu, "mu_torsion": mut,
                                     "tangent": c.tangent}
        for name, value in fields.items():
            object.__setattr__(t, name, value)
        contacts.append(t)
    twin = type(problem).__new__(type(problem))
    own: dict[str, object] = {"contacts": tuple(contacts), "wrench": problem.wrench / u.rows,
                              "e0": problem.weights * u.d, "name": problem.name}
    for name, value in own.items():
        object.__setattr__(twin, name, value)
    derived = twin.__dict__
    derived["_units"] = u
    derived["frames"] = problem.frames
    derived["G"] = problem.G * u.d / u.rows[:, None]
    return twin
