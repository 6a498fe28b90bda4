"""The contact models as flat kernel arrays (model codes, mu, mu / mu_t, offsets, the x_tau
indices): what the compiled paths and the harness's measure take instead of Contacts."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from gfobench.kernels import cones
from gfobench.problems.contact import model_key_of

if TYPE_CHECKING:
    from collections.abc import Sequence

    from gfobench.problems.contact import Contact


@dataclass(frozen=True, eq=False)
class Flat:
    """The contact models as kernel arrays (off-line: depends only on problem.model_key)."""

    model: np.ndarray  # (k,) int64 codes, cones.FPC / PCWF / SFCE
    mu: np.ndarray  # (k,)
    c: np.ndarray  # (k,) mu / mu_t for SFCE, else 0
    off: np.ndarray  # (k + 1,) int64 offsets of x_i
    tau: np.ndarray  # indices of the x_tau components
    #: (mu, c) and (model, off, tau) end to end: kernels.control.solve_packed's two arrays
    floats: np.ndarray = field(init=False, repr=False)
    ints: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name, parts in (("floats", (self.mu, self.c)),
                            ("ints", (self.model, self.off, self.tau))):
            packed = np.concatenate(parts)
            packed.setflags(write=False)
            object.__setattr__(self, name, packed)

    def __setstate__(self, state: dict[str, np.ndarray]) -> None:
        """Unpickled read-only, as built: a writeable array is another numba type, and a
        worker process would compile the kernels anew for it."""
        for a in state.values():
            a.setflags(write=False)
        self.__dict__.update(state)


@lru_cache(maxsize=256)
def flat_of_key(model_key: tuple) -> Flat:
    """The arrays of a ``model_key`` (GraspProblem.model_key: models, mu, mu_t)."""
    models, mu_k, mut_k = model_key
    model = np.array([cones.MODEL_CODE[m.value] for m in models], dtype=np.int64)
    mu = np.array(mu_k, dtype=float)
    c = np.zeros(len(models))
    sfce = np.flatnonzero(model == cones.SFCE)
    c[sfce] = mu[sfce] / np.array([mut_k[i] for i in sfce], dtype=float)
    off = np.zeros(len(models) + 1, dtype=np.int64)
    off[1:] = np.cumsum([m.size for m in models])
    tau = off[sfce] + 3
    for arr in (model, mu, c, off, tau):
        arr.setflags(write=False)
    return Flat(model, mu, c, off, tau)


def of_contacts(contacts: Sequence[Contact]) -> Flat:
    """The arrays of a contact list: ``problem.flat`` of any problem with these contacts."""
    return flat_of_key(model_key_of(contacts))


def of_models(models: tuple) -> Flat:
    """The arrays of a list of contact models whatever their friction: ``model``, ``off``
    and ``tau`` (``mu`` and ``c`` are placeholders: 0.5, and 0.5 m^-1 for SFCE)."""
    sfce = [m.value == "SFCE" for m in models]
    return flat_of_key((tuple(models), (0.5,) * len(models),
                     tuple(1.0 if s else None for s in sfce)))
