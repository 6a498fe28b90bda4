"""The contact blocks of a BlockLMI as the kernels' flat arrays, and the on-line rank test
and lambda_min on them.

``blk`` rows are (model code, offset, n_i), ``par`` rows (mu, mu / mu_t), in the BlockLMI's
group order.  Cached per BlockLMI: ``problems.grasp.block_lmi`` builds one per value of the
contact-model list, so this cache is keyed by that value.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from gfobench.kernels import cones, rank
from gfobench.problems.contact import ContactModel
from gfobench.problems.grasp import BlockLMI

#: block size -> model code, from the one table (kernels.cones.MODEL_CODE)
CODE = {m.size: cones.MODEL_CODE[m.value] for m in ContactModel}


def f64(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


@lru_cache(maxsize=256)
def contact_arrays(lmi: BlockLMI) -> tuple[np.ndarray, np.ndarray]:
    """(blk, par): rows (model code, offset, n_i) and (mu, mu / mu_t) in group order."""
    blk, par = [], []
    for g in lmi.groups:
        for c, E in zip(g.contacts, g.E, strict=True):
            mu = float(E[2, 0, 0]) if g.s > 1 else 1.0  # E_n = mu I
            cpl = float(E[3, 2, 3]) if g.s == 4 else 0.0  # x_tau enters as (mu / mu_t) x_tau
            blk.append((CODE[g.s], lmi.offsets[c], g.s))
            par.append((mu, cpl))
    b = np.array(blk, dtype=np.int64).reshape(-1, 3)
    p = np.array(par, dtype=np.float64).reshape(-1, 2)
    b.setflags(write=False)
    p.setflags(write=False)
    return b, p



def singular_direction(lmi: BlockLMI, V: np.ndarray, rtol: float = 1e-9) -> np.ndarray | None:
    """The rank test (grasp.singular_direction): None if phase I is nonsingular, else y_I
    with Q(V y_I) = I."""
    blk, par = contact_arrays(lmi)
    V = f64(V)
    y_I = np.empty(V.shape[1])
    return y_I if rank.singular_direction(blk, par, V, float(rtol), y_I) else None


def min_eig(lmi: BlockLMI, x: np.ndarray) -> float:
    """lambda_min(Q(x)) (BlockLMI.min_eig)."""
    blk, par = contact_arrays(lmi)
    return float(rank.lambda_min(blk, par, f64(x)))
