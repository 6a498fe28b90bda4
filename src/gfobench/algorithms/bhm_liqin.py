"""BHM with Li and Qin's block inverse: the flow of ``bhm`` with (B B^T)^-1 split into an
off-line part (B1, B11^-1 = (B1 B1^T)^-1, once per list of contact models) and an on-line
part (B12 = B1 B2^T, B22 = B2 B2^T, E = B11^-1 B12 and the 6 x 6
Delta = B22 - B12^T B11^-1 B12, conventions.md section 5; note the minus).

P v = v - B1^T u1 - B2^T u2 with u2 = Delta^-1 (B2 v - E^T B1 v), u1 = B11^-1 B1 v - E u2,
the blockwise product with (B B^T)^-1 = [[B11^-1 + E Delta^-1 E^T, -E Delta^-1],
[-Delta^-1 E^T, Delta^-1]]; the big inverse is never formed.  Stopping and ``tol`` as in
``bhm``.  When rank G < 6 the dependent balance rows are dropped (``balance_rows``), so Delta
stays invertible; f_o outside range(G) gives ``infeasible``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from gfobench.algorithms.bhm import BHM, Projection
from gfobench.algorithms.bhm_structure import VecStructure, b11_inverse, vec_structure
from gfobench.problems.problem import GraspProblem


@dataclass(frozen=True, eq=False)
class LiQinOffline:
    """What Li-Qin computes once per list of contact models."""

    structure: VecStructure
    B1: sp.csr_matrix
    B1T: sp.csr_matrix
    B11_inv: sp.csr_matrix  # block diagonal, tiny blocks: sparse

    @property
    def B11(self) -> sp.csr_matrix:
        return (self.B1 @ self.B1T).tocsr()


def liqin_offline(problem: GraspProblem) -> LiQinOffline:
    """B1 and B11^-1 for the problem's contact models (off-line)."""
    st = vec_structure(problem.lmi)
    return LiQinOffline(st, st.B1, st.B1.T.tocsr(), b11_inverse(st))


def liqin_projection(off: LiQinOffline, B2: sp.csr_matrix) -> Projection:
    """v -> P v by Li-Qin's block inverse; only the 6 x 6 Delta is inverted here.

    B2 has 6 rows: its dense copy makes the on-line products cheaper than sparse ones.
    """
    B1, B1T, B11_inv = off.B1, off.B1T, off.B11_inv
    B2d = B2.toarray()
    B2dT = np.ascontiguousarray(B2d.T)
    B12 = B1 @ B2dT  # (l - n) x 6, nonzero on the tie rows only
    B22 = B2d @ B2dT
    E = B11_inv @ B12
    Delta = B22 - B12.T @ E
    Delta_inv = np.linalg.inv(Delta)
    ET = np.ascontiguousarray(E.T)

    def project(v: np.ndarray) -> np.ndarray:
        a = B1 @ v
        u2 = Delta_inv @ (B2d @ v - ET @ a)
        u1 = B11_inv @ a - E @ u2
        return v - B1T @ u1 - B2dT @ u2

    return project


class BHMLiQin(BHM):
    name = "bhm-liqin"
    description = "BHM gradient flow with Li-Qin's off-line/on-line block inverse"
    variant = ("log-det barrier; flow (12), BB step with nonmonotone search (gfobench's); "
               "Li-Qin projection (B11^-1 off-line, 6 x 6 Delta on-line); start: Liu-Li "
               "initial point; stop: duality gap <= tol")

    def setup(self, problem: GraspProblem) -> Any:
        return self.cached_offline(problem, liqin_offline)

    def structure_of(self, offline: Any) -> VecStructure:
        return offline.structure

    def projection(self, problem: GraspProblem, offline: Any, B2: sp.csr_matrix) -> Projection:
        return liqin_projection(offline, B2)
