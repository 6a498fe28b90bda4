"""BHM and BHM-Li-Qin solvers on the compiled kernels (not registered: main swaps them in).

Same off-line part, initial point and on-line order as algorithms.bhm.BHM.run; only the
projection build and the flow are the compiled ones.  ``step`` = "bb" | "fixed".
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp

from gfobench.algorithms.base import Deadline, RunOutput
from gfobench.algorithms.bhm import BHM
from gfobench.algorithms.bhm_liqin import BHMLiQin
from gfobench.algorithms.bhm_structure import balance_matrix, balance_rows
from gfobench.errors import GfobenchError
from gfobench.kernels.bhm_drivers import (
    STEPS,
    DeadlinePassed,
    KernelProjection,
    bhm_flow,
    full_projection,
    liqin_projection,
    newton_gap,
)
from gfobench.problems.problem import GraspProblem


class BHMKernel(BHM):
    name = "bhm-numba"
    description = "BHM gradient flow (12), full projection formed on-line (numba kernels)"

    def __init__(self, barrier: str = "logdet", Wi: Any = None, step: str = "bb",
                 **options: Any) -> None:
        if step not in STEPS:
            raise GfobenchError(f"{self.name}: step must be one of {', '.join(STEPS)}, "
                                f"got {step!r}")
        super().__init__(barrier=barrier, Wi=Wi, step=step, **options)
        self.step = step

    def projection(self, problem: GraspProblem, offline: Any, B2: sp.csr_matrix,
                   deadline: Deadline | None = None) -> KernelProjection:
        return full_projection(self.structure_of(offline).B1, B2, deadline)

    def run(self, problem: GraspProblem, offline: Any, *, start: np.ndarray | None,
            tol: float, max_iter: int, deadline: Deadline) -> RunOutput:
        from gfobench.algorithms.initial import initial_point

        t_start = time.perf_counter()
        st = self.structure_of(offline)
        init = initial_point(problem, start=start, deadline=deadline)
        if init.status != "optimal":
            return RunOutput(init.status, message=f"initial point ({init.method}): "
                             f"{init.message}", iterations=init.iterations)
        Wi = None
        if self.barrier == "inverse":
            Wi = np.eye(st.l0) if self.Wi is None else self.Wi
            if Wi.shape != (st.l0, st.l0):
                raise ValueError(f"Wi must be {st.l0} x {st.l0}, got {Wi.shape}")
        if deadline.passed():
            return RunOutput("time_limit", message=f"deadline passed; start: {init.method}")
        G, _ = balance_rows(problem)
        try:
            project = self.projection(problem, offline, balance_matrix(st, G), deadline)
        except DeadlinePassed as exc:
            return RunOutput("time_limit", message=f"{exc}; start: {init.method}")
        res = bhm_flow(st.vec_Q(init.x), st.wp(problem.weights), project, l0=st.l0,
                       read_x=st.read_x, Wi=Wi, tol=tol, max_iter=max_iter,
                       deadline=deadline, t_start=t_start,
                       certify=newton_gap(st, problem.V, problem.weights, Wi), step=self.step)
        x = st.read_x(res.q)
        return RunOutput(
            status=res.status,  # type: ignore[arg-type]
            x=x,
            y=problem.V.T @ (x - problem.x0),
            message=f"{res.message}; start: {init.method}",
            iterations=res.iterations,
            own_objective=res.value,
            iterates=res.iterates,
        )


class BHMLiQinKernel(BHMKernel):
    name = "bhm-liqin-numba"
    description = "BHM gradient flow with Li-Qin's off-line/on-line block inverse (numba)"
    setup = BHMLiQin.setup
    structure_of = BHMLiQin.structure_of

    def projection(self, problem: GraspProblem, offline: Any, B2: sp.csr_matrix,
                   deadline: Deadline | None = None) -> KernelProjection:
        return liqin_projection(offline, B2)  # microseconds: no deadline needed
