"""Contact models, one contact, and its frame (conventions.md section 1)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from gfobench.errors import InvalidProblem, ProblemWarning


class ContactModel(StrEnum):
    """The paper's three contact models: eqs. (2)-(4)."""

    FPC = "FPC"  # frictionless point contact, x_i = (x_n)
    PCWF = "PCWF"  # point contact with friction, x_i = (x_t1, x_t2, x_n)
    SFCE = "SFCE"  # soft finger, elliptic, x_i = (x_t1, x_t2, x_n, x_tau)

    @property
    def size(self) -> int:
        """n_i, the number of force components (also the LMI block size)."""
        return _SIZE[self]  # (a str key: no enum property on this hot path)

    @property
    def normal_slot(self) -> int:
        """Index of x_n inside x_i."""
        return 0 if self is ContactModel.FPC else 2

    @property
    def wrench_basis(self) -> tuple[int, ...]:
        """Columns of the 6 x 6 identity kept by B_i."""
        return {"FPC": (2,), "PCWF": (0, 1, 2), "SFCE": (0, 1, 2, 5)}[self.value]


_SIZE = {"FPC": 1, "PCWF": 3, "SFCE": 4}  # ContactModel.size (members hash as their str)


def parse_model(value: object, where: str) -> ContactModel:
    """A ContactModel from its name, or InvalidProblem naming ``where``."""
    if isinstance(value, ContactModel):
        return value
    if isinstance(value, str) and value.upper() in ContactModel.__members__:
        return ContactModel[value.upper()]
    raise InvalidProblem(f"{where}: model {value!r} is not one of FPC, PCWF, SFCE")


def numeric_array(value: object, field: str) -> np.ndarray:
    """``value`` as a float array, or InvalidProblem naming ``field`` when it holds
    anything but numbers (strings, booleans, objects: numpy would convert "0.1" silently)."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError, OverflowError):  # ragged nesting
        a = np.empty(0, dtype=object)
    if a.dtype.kind not in "iuf":
        raise InvalidProblem(f"{field} must be numbers, got {str(value)[:80]}") from None
    return a.astype(float, copy=False)


def kernel_ready(a: object) -> np.ndarray:
    """``a`` as a float64 array the compiled kernels take as it is: C-contiguous, aligned,
    writeable (a copy where it is not: any other layout is another numba type, and the
    kernel would be compiled anew for it, for half a minute)."""
    return np.require(np.asarray(a, dtype=float), requirements=("C", "A", "W"))


def _not_numbers(value: object) -> bool:
    """Strings and booleans are not numbers, even where numpy would convert them."""
    if isinstance(value, (str, bytes, bool)):
        return True
    return isinstance(value, (list, tuple)) and any(isinstance(e, (str, bytes, bool))
                                                    for e in value)


LIMIT = 1e9  # largest magnitude accepted for a position, mu or mu_torsion (and its inverse)
TINY = 1e-100  # smaller magnitudes are read as 0: they only make the arithmetic subnormal


def flush_tiny(v: np.ndarray) -> np.ndarray:
    """``v`` with entries below TINY in magnitude set to 0 (subnormal arithmetic is ~100x
    slower, and such numbers mean 0 in any physical unit)."""
    v = np.array(v, dtype=float)
    v[np.abs(v) < TINY] = 0.0
    return v


def _vector3(value: object, where: str, field: str, limit: float | None = None) -> np.ndarray:
    if _not_numbers(value):
        raise InvalidProblem(f"{where}: {field} must be 3 numbers, got {value!r}")
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidProblem(f"{where}: {field} must be 3 numbers, got {value!r}") from None
    if v.shape != (3,):
        raise InvalidProblem(f"{where}: {field} must be 3 numbers, got {value!r}")
    if not np.all(np.isfinite(v)):
        raise InvalidProblem(f"{where}: {field} has a non-finite number: {v.tolist()}")
    if limit is not None and np.abs(v).max() > limit:
        raise InvalidProblem(f"{where}: {field} is out of range (|value| > {limit:g})")
    return flush_tiny(v)


def _positive(value: object, where: str, field: str) -> float:
    if isinstance(value, (bool, str, bytes)):
        raise InvalidProblem(f"{where}: {field} must be a number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise InvalidProblem(f"{where}: {field} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise InvalidProblem(f"{where}: {field} is not finite: {v}")
    if v <= 0:
        raise InvalidProblem(f"{where}: {field} must be > 0, got {v}")
    if not 1 / LIMIT <= v <= LIMIT:
        raise InvalidProblem(f"{where}: {field} is out of range ({1 / LIMIT:g} to {LIMIT:g})")
    return v


def _unit(v: np.ndarray) -> tuple[np.ndarray, float]:
    """v / |v| and |v|, without overflow for huge entries (zero vector: (v, 0.0)).

    A vector already of unit length (to 2 ulp) is returned as is, so reading a written
    file gives back the same numbers.
    """
    scale = float(np.max(np.abs(v)))
    if scale == 0.0:
        return v, 0.0
    if scale <= 1.0 and abs(float(v @ v) - 1.0) <= 4.5e-16:
        return v, 1.0
    u = v / scale
    r = float(np.linalg.norm(u))
    return u / r, scale * r


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for (k, 3) arrays (np.cross is slow on small inputs)."""
    return np.stack((a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), axis=1)


def contact_frames(normals: np.ndarray, tangents: np.ndarray) -> np.ndarray:
    """R_i = [t1, t2, n] with t2 = n x t1 (right-handed), for (k, 3) unit normals.

    A row of ``tangents`` that is NaN means "no tangent given": t1 is then built from the
    coordinate axis least aligned with n.
    """
    n = normals
    t = np.array(tangents, dtype=float)
    missing = np.isnan(t[:, 0])
    if missing.any():
        t[missing] = 0.0
        t[missing, np.argmin(np.abs(n[missing]), axis=1)] = 1.0
    t1 = t - np.einsum("ki,ki->k", t, n)[:, None] * n
    t1 /= np.sqrt(np.einsum("ki,ki->k", t1, t1))[:, None]
    return np.stack((t1, _cross(n, t1), n), axis=2)


def contact_frame(normal: np.ndarray, tangent: np.ndarray | None = None) -> np.ndarray:
    """R_i = [t1, t2, n] of one contact; ``normal`` must be unit length."""
    t = np.full((1, 3), np.nan) if tangent is None else np.asarray(tangent, float)[None]
    return contact_frames(np.asarray(normal, float)[None], t)[0]


def _validated(position: object, normal: object, model: object, mu: object,
               mu_torsion: object, tangent: object, where: str) -> dict:
    """The checked, normalized fields of a contact; InvalidProblem naming ``where`` and the
    field otherwise (the same rules for problem files and the Python API)."""
    m = parse_model(model, where)
    p = _vector3(position, where, "position", LIMIT)
    n, norm = _unit(_vector3(normal, where, "normal"))
    if norm < 1e-12:
        raise InvalidProblem(f"{where}: normal is zero")
    t = None
    if tangent is not None:
        t, tn = _unit(_vector3(tangent, where, "tangent"))
        if tn < 1e-12 or np.linalg.norm(t - (t @ n) * n) < 1e-9:
            raise InvalidProblem(f"{where}: tangent is zero or parallel to the normal")
    if mu_torsion is not None and m is not ContactModel.SFCE:
        warnings.warn(f"{where}: mu_torsion is ignored by the {m.value} model (only SFCE "
                      "has torsional friction)", ProblemWarning, stacklevel=3)
    if m is ContactModel.FPC:
        mu_v = 0.0  # a frictionless contact has no mu; any value given is ignored
        mut_v = None
    else:
        if mu is None:
            raise InvalidProblem(f"{where}: mu is missing (required for {m.value})")
        mu_v = _positive(mu, where, "mu")
        mut_v = None
        if m is ContactModel.SFCE:
            if mu_torsion is None:
                raise InvalidProblem(f"{where}: mu_torsion is missing (required for SFCE; "
                                     "a length in m)")
            mut_v = _positive(mu_torsion, where, "mu_torsion")
            if not math.isfinite(mu_v / mut_v):  # the LMI block holds mu / mu_torsion
                raise InvalidProblem(f"{where}: mu / mu_torsion is not finite "
                                     f"(mu_torsion = {mut_v} too small)")
    return {"position": p, "normal": n, "model": m, "mu": mu_v, "mu_torsion": mut_v,
            "tangent": t}


@dataclass(frozen=True, eq=False)
class Contact:
    """One contact in the object frame O (conventions.md section 1).

    - ``position``: p_i [m], 3 numbers.
    - ``normal``: the inward normal n_i (pointing into the object, the direction a finger
      pushes); normalized here.
    - ``model``: ``ContactModel`` or its name (``"FPC"``, ``"PCWF"``, ``"SFCE"``).
    - ``mu``: Coulomb friction coefficient (> 0; ignored for FPC).
    - ``mu_torsion``: SFCE only, the torsional coefficient, a length [m]:
      |x_tau| <= mu_torsion x_n for a pure torsion.
    - ``tangent``: optional t1 of the contact frame (any direction not along n; the
      component along n is removed).  Forces x_i are in the frame [t1, t2, n].

    Every field is validated at construction: InvalidProblem names the field.
    """

    position: np.ndarray
    normal: np.ndarray
    model: ContactModel = ContactModel.PCWF
    mu: float = 0.5
    mu_torsion: float | None = None
    tangent: np.ndarray | None = None

    def __post_init__(self) -> None:
        fields = _validated(self.position, self.normal, self.model, self.mu,
                            self.mu_torsion, self.tangent, "contact")
        for k, v in fields.items():
            object.__setattr__(self, k, v)

    @classmethod
    def create(
        cls,
        position: object,
        normal: object,
        model: object = "PCWF",
        mu: object = 0.5,
        mu_torsion: object = None,
        tangent: object = None,
        *,
        index: int | None = None,
    ) -> Contact:
        """Validate raw values; every error names the contact ``index`` and the field."""
        where = f"contact {index}" if index is not None else "contact"
        fields = _validated(position, normal, model, mu, mu_torsion, tangent, where)
        c = cls.__new__(cls)  # validated once, not again in __post_init__
        for k, v in fields.items():
            object.__setattr__(c, k, v)
        return c

    @property
    def frame(self) -> np.ndarray:
        """The contact frame R_i (3 x 3, columns t1, t2, n)."""
        return contact_frame(self.normal, self.tangent)

    def to_dict(self) -> dict:
        d: dict = {
            "position": self.position.tolist(),
            "normal": self.normal.tolist(),
            "model": self.model.value,
            "mu": self.mu,
        }
        if self.tangent is not None:
            d["tangent"] = self.tangent.tolist()
        if self.mu_torsion is not None:
            d["mu_torsion"] = self.mu_torsion
        return d


def model_key_of(contacts: Sequence[Contact]) -> tuple:
    """What a contact list's off-line data depends on: (models, mu, mu_torsion) per contact
    (``GraspProblem.model_key``; the key of problems/flat.py's cached kernel arrays)."""
    return (tuple(c.model for c in contacts), tuple(float(c.mu) for c in contacts),
            tuple(c.mu_torsion for c in contacts))
