"""GraspProblem: contacts, wrench and weights, with the derived grasp data computed once."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from gfobench.errors import InvalidProblem
from gfobench.problems.contact import (
    LIMIT,
    Contact,
    ContactModel,
    contact_frames,
    flush_tiny,
    model_key_of,
)
from gfobench.problems.flat import Flat, flat_of_key
from gfobench.problems.grasp import (
    BlockLMI,
    Reduction,
    block_lmi,
    grasp_map,
    is_singular,
    reduce,
    soc_slack,
)
from gfobench.problems.scaled import nondimensional


def _numbers(value: object, length: int | None, field: str) -> np.ndarray:
    try:
        if isinstance(value, (str, bytes, Mapping)) or (
            isinstance(value, (list, tuple))
            and any(isinstance(e, (str, bytes, bool)) for e in value)
        ):
            raise TypeError
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidProblem(f"{field} must be a list of numbers, got {value!r}") from None
    if v.ndim != 1 or (length is not None and v.shape[0] != length):
        want = f"{length} numbers" if length is not None else "a list of numbers"
        raise InvalidProblem(f"{field} must be {want}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidProblem(f"{field} has a non-finite number: {v.tolist()}")
    if v.size and np.abs(v).max() > LIMIT:
        raise InvalidProblem(f"{field} is out of range (|value| > {LIMIT:g})")
    return flush_tiny(v)


MAX_NAME = 256  # characters of a problem's name
MAX_FILE_CONTACTS = 256  # contacts per problem in a file (the paper's algorithms are dense)


@dataclass(frozen=True, eq=False)
class GraspProblem:
    """One GFO problem: find x with G x = f_o and Q(x) > 0 minimizing phi(x).

    - ``contacts``: the Contacts (positions [m] and inward normals in the object frame O,
      models, friction), validated at construction.
    - ``wrench``: f_o = (force [N], moment [N m]) that the fingers apply to the object,
      in O, with G x = f_o.  To hold a body of mass m against gravity g (a vector in O),
      f_o = (-m g, 0): e.g. (0, 0, +4.905, 0, 0, 0) holds 0.5 kg with gravity along -z.
    - ``e0``: the weights of phi (default 1 on every normal component, 0 elsewhere).
    - ``name``: a label (at most 256 characters).

    The forces x are stacked per contact in its frame [t1, t2, n]: (x_t1, x_t2, x_n) for
    PCWF, (x_t1, x_t2, x_n, x_tau) for SFCE (x_tau a moment about n [N m]), (x_n) for FPC;
    ``forces_world(x)`` gives them in O.  Derived data (G, x0, V, the LMI basis) is computed
    once, on first use.
    """

    contacts: tuple[Contact, ...]
    wrench: np.ndarray  # f_o, the wrench the fingers apply to the object (G x = f_o)
    e0: np.ndarray | None = None  # weights of phi; default 1 on every normal component
    name: str = "grasp"

    def __post_init__(self) -> None:
        contacts = tuple(self.contacts)
        if not contacts:
            raise InvalidProblem("contacts: a grasp needs at least one contact")
        for i, c in enumerate(contacts):
            if not isinstance(c, Contact):
                raise InvalidProblem(f"contact {i}: not a Contact ({type(c).__name__})")
        object.__setattr__(self, "contacts", contacts)
        object.__setattr__(self, "wrench", _numbers(self.wrench, 6, "wrench"))
        if self.e0 is not None:
            n = sum(c.model.size for c in contacts)
            object.__setattr__(self, "e0", _numbers(self.e0, n, "e0"))
        if not isinstance(self.name, str) or not self.name:
            raise InvalidProblem(f"name must be a non-empty string, got {self.name!r:.80}")
        if len(self.name) > MAX_NAME:
            raise InvalidProblem(f"name is {len(self.name)} characters long; at most "
                                 f"{MAX_NAME} are allowed")

    # -- construction ----------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: object, *, name: str | None = None) -> GraspProblem:
        """Build from the problem-file form (see gfobench.problems.io)."""
        if not isinstance(data, Mapping):
            raise InvalidProblem(f"a problem must be a JSON object, got {type(data).__name__}")
        unknown = set(data) - {"name", "contacts", "wrench", "e0"}
        if unknown:
            raise InvalidProblem(f"unknown field(s): {', '.join(sorted(map(repr, unknown)))}")
        raw = data.get("contacts")
        if not isinstance(raw, list) or not raw:
            raise InvalidProblem("contacts: must be a non-empty list")
        if len(raw) > MAX_FILE_CONTACTS:
            raise InvalidProblem(f"contacts: {len(raw)} contacts; a problem file holds at most "
                                 f"{MAX_FILE_CONTACTS}")
        contacts = []
        for i, c in enumerate(raw):
            if not isinstance(c, Mapping):
                raise InvalidProblem(f"contact {i}: must be an object, got {c!r}")
            extra = set(c) - {"position", "normal", "tangent", "model", "mu", "mu_torsion"}
            if extra:
                raise InvalidProblem(f"contact {i}: unknown field(s) "
                                     f"{', '.join(sorted(map(repr, extra)))}")
            for field in ("position", "normal"):
                if field not in c:
                    raise InvalidProblem(f"contact {i}: {field} is missing")
            contacts.append(
                Contact.create(
                    c["position"], c["normal"], c.get("model", "PCWF"), c.get("mu"),
                    c.get("mu_torsion"), c.get("tangent"), index=i,
                )
            )
        if "wrench" not in data:
            raise InvalidProblem("wrench is missing")
        nm = name if name is not None else data.get("name", "grasp")
        return cls(tuple(contacts), data["wrench"], data.get("e0"), str(nm))

    def to_dict(self) -> dict:
        d: dict = {
            "name": self.name,
            "contacts": [c.to_dict() for c in self.contacts],
            "wrench": self.wrench.tolist(),
        }
        if self.e0 is not None:
            d["e0"] = self.e0.tolist()
        return d

    #: derived data that depends only on the contact models and e0 (``moved``)
    _MODEL_DATA = ("models", "mu", "mu_t", "model_key", "lmi", "normal_index",
                   "torsion_index", "weights", "n", "flat")

    def moved(self, positions: np.ndarray, frames: np.ndarray, G: np.ndarray,
              wrench: object, tangents: bool = False) -> GraspProblem:
        """This hand in a new configuration from grasp data the caller computed and
        validated (``kernels.grasp.grasp_map``: positions (k, 3), frames R_i (k, 3, 3), G;
        ``tangents``: the frames were built from given tangents): the same contact
        models, friction and e0, no per-contact validation; the wrench is checked.  For
        control loops (``GraspController``)."""
        contacts = []
        for i, c in enumerate(self.contacts):
            t = Contact.__new__(Contact)
            fields = {"position": positions[i], "normal": frames[i, :, 2], "model": c.model,
                      "mu": c.mu, "mu_torsion": c.mu_torsion,
                      "tangent": frames[i, :, 0] if tangents else None}
            for name, value in fields.items():
                object.__setattr__(t, name, value)
            contacts.append(t)
        p = type(self).__new__(type(self))
        for name, value in {"contacts": tuple(contacts), "e0": self.e0, "name": self.name,
                            "wrench": _numbers(wrench, 6, "wrench")}.items():
            object.__setattr__(p, name, value)
        derived = p.__dict__
        for name in self._MODEL_DATA:
            if name in self.__dict__:
                derived[name] = self.__dict__[name]
        derived["positions"], derived["frames"], derived["G"] = positions, frames, G
        return p

    # -- derived grasp data (computed once) -------------------------------------------
    @cached_property
    def models(self) -> tuple[ContactModel, ...]:
        return tuple(c.model for c in self.contacts)

    @property
    def k(self) -> int:
        return len(self.contacts)

    @cached_property
    def mu(self) -> np.ndarray:
        return np.array([c.mu for c in self.contacts])

    @cached_property
    def mu_t(self) -> np.ndarray:
        return np.array([c.mu_torsion or math.nan for c in self.contacts])

    @cached_property
    def model_key(self) -> tuple:
        """What the off-line data (LMI basis, Li-Qin's B1) depends on."""
        return model_key_of(self.contacts)

    @cached_property
    def lmi(self) -> BlockLMI:
        return block_lmi(*self.model_key)

    @cached_property
    def n(self) -> int:
        """Forces: the sum of the contacts' sizes (1, 3, 4); no LMI structure built."""
        return sum(c.model.size for c in self.contacts)

    @cached_property
    def flat(self) -> Flat:
        """The contact models as the kernels' flat arrays (shared by equal model lists)."""
        return flat_of_key(self.model_key)

    @cached_property
    def normal_index(self) -> np.ndarray:
        """Index of x_n of every contact in x."""
        return np.array([o + m.normal_slot for o, m in zip(self.lmi.offsets, self.models,
                                                           strict=True)])

    @cached_property
    def torsion_index(self) -> np.ndarray:
        """Index of x_tau of every SFCE contact in x."""
        return np.array([o + 3 for o, m in zip(self.lmi.offsets, self.models, strict=True)
                         if m is ContactModel.SFCE], dtype=int)

    @cached_property
    def frames(self) -> np.ndarray:
        """R_i per contact, (k, 3, 3)."""
        normals = np.stack([c.normal for c in self.contacts])
        tangents = np.stack([np.full(3, np.nan) if c.tangent is None else c.tangent
                             for c in self.contacts])
        return contact_frames(normals, tangents)

    @cached_property
    def positions(self) -> np.ndarray:
        return np.stack([c.position for c in self.contacts])

    @cached_property
    def G(self) -> np.ndarray:
        return grasp_map(self.positions, self.frames, self.models)

    @cached_property
    def weights(self) -> np.ndarray:
        """e0: the given weights, or 1 on every normal component."""
        if self.e0 is not None:
            return self.e0
        w = np.zeros(self.n)
        w[self.normal_index] = 1.0
        return w

    @cached_property
    def reduction(self) -> Reduction:
        return reduce(self.G, self.wrench)

    @property
    def x0(self) -> np.ndarray:
        return self.reduction.x0

    @property
    def V(self) -> np.ndarray:
        return self.reduction.V

    @property
    def rank_G(self) -> int:
        return self.reduction.rank_G

    @property
    def e(self) -> np.ndarray:
        """e = V^T e0 (the y-form weights of eq. (15))."""
        return self.V.T @ self.weights

    @cached_property
    def singular(self) -> bool:
        """HTL phase I is singular here (rank test of Section III.A)."""
        return is_singular(self.lmi, self.V)

    @property
    def balance_feasible(self) -> bool:
        """G x = f_o has a solution."""
        return self.reduction.balance_residual <= 1e-9

    def prepare(self) -> GraspProblem:
        """Compute the grasp data (G, x0, V, the LMI basis) now, e.g. before a timed solve,
        also for the nondimensional twin the solvers see (``problems/scaled.py``)."""
        _ = self.G, self.reduction, self.lmi, self.weights, self.normal_index
        twin = nondimensional(self)[0]
        if twin is not self:
            twin.prepare()
        return self

    # -- evaluation --------------------------------------------------------------------
    def Q(self, x: np.ndarray) -> np.ndarray:
        """Q(x) as a dense block-diagonal matrix (eq. (7))."""
        return self.lmi.full(np.asarray(x, float))

    def objective(self, x: np.ndarray) -> float:
        """phi(x) = e0^T x - log det Q(x), inf outside the open cone (section 4)."""
        x = np.asarray(x, float)
        if x.shape != (self.n,) or not np.all(np.isfinite(x)):
            return math.inf
        total = float(self.weights @ x)
        for Qg in self.lmi.blocks(x):
            try:
                L = np.linalg.cholesky(Qg)
            except np.linalg.LinAlgError:
                return math.inf
            total -= 2.0 * float(np.log(np.diagonal(L, axis1=1, axis2=2)).sum())
        return total

    def min_eig(self, x: np.ndarray) -> float:
        """lambda_min(Q(x)): > 0 iff x is strictly inside every friction cone."""
        return self.lmi.min_eig(np.asarray(x, float))

    def soc_slack(self, x: np.ndarray) -> np.ndarray:
        """Per contact x_n - ||x_t||_s (eq. (5))."""
        return soc_slack(np.asarray(x, float), self.models, self.mu, self.mu_t,
                         self.lmi.offsets)

    def forces_world(self, x: np.ndarray) -> np.ndarray:
        """Per contact [fx, fy, fz, torsion] in the object frame O."""
        out = np.zeros((self.k, 4))
        for i, (m, o) in enumerate(zip(self.models, self.lmi.offsets, strict=True)):
            xi = x[o : o + m.size]
            local = np.zeros(3)
            if m is ContactModel.FPC:
                local[2] = xi[0]
            else:
                local[:] = xi[:3]
                if m is ContactModel.SFCE:
                    out[i, 3] = xi[3]
            out[i, :3] = self.frames[i] @ local
        return out
