"""``GraspController``: the forces of a hand at every control step.

Built once from what does not change while the contacts roll (the contact models, mu,
mu_torsion, the weights e0, the algorithm and its tolerance); ``step`` takes the contact
positions and inward normals of the new configuration (object frame O) and the wrench
f_o, rebuilds the grasp data, and solves warm-started from the previous step's forces.

For ``maxdet-kkt`` (the default) the whole step (grasp map, validation, Newton) is one
compiled call; other algorithms go through a GraspProblem and ``Solver.solve``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from gfobench import algorithms
from gfobench.algorithms.arguments import solve_limits
from gfobench.algorithms.base import Solver, SolveResult, Status
from gfobench.algorithms.maxdet_kkt import KKT_STATUS_OF, MaxDetKKT, judged, kkt_message
from gfobench.errors import GfobenchError, InvalidProblem
from gfobench.kernels import claims as kclaims
from gfobench.kernels import grasp as kgrasp
from gfobench.kernels import kkt
from gfobench.kernels.control import (
    BAD_SHAPE,
    BAD_WRENCH,
    only_compiled_steps,
    step_buffers,
    step_packed,
    step_views,
)
from gfobench.problems.contact import (
    Contact,
    ContactModel,
    kernel_ready,
    numeric_array,
    parse_model,
)
from gfobench.problems.flat import of_contacts
from gfobench.problems.problem import GraspProblem, _numbers

_F64 = np.dtype(np.float64)  # (builtin dtypes are singletons: ``a.dtype is _F64``)
_ND, _SIX = np.ndarray, (6,)
#: the ``ndarray.flags.num`` bits of an array the compiled step takes as given: C-contiguous,
#: aligned, writeable (any other layout is another numba type, which step_packed refuses)
_CAW = 0x0001 | 0x0100 | 0x0400
_I_STATUS, _I_ITER, _I_PHI = kkt.I_STATUS, kkt.I_ITER, kclaims.I_PHI
_STATUS_OPTIMAL = Status.OPTIMAL
_OK = kgrasp.OK
_FIELD = {kgrasp.BAD_POSITION: "position (finite, |value| <= 1e9 m)",
          kgrasp.BAD_NORMAL: "normal (finite, nonzero)",
          kgrasp.BAD_TANGENT: "tangent (finite, not along the normal)"}


def _as_given(positions: object, normals: object, wrench: object, tangents: object,
              out: object) -> bool:
    """The arrays go to the compiled step as given: float64 ndarrays, C-contiguous,
    aligned, writeable (their shapes step_packed checks)."""
    return all(type(a) is _ND and a.dtype is _F64 and a.flags.num & _CAW == _CAW
               for a in (positions, normals, wrench, tangents, out) if a is not None)


class ControlStep:
    """The forces of one control step.

    ``x``: per contact (x_t1, x_t2, x_n[, x_tau]) in its frame [t1, t2, n]; ``forces``:
    (k, 4), [fx, fy, fz, torsion] per contact in the object frame O (None, both, without
    forces).  On the compiled path (maxdet-kkt) both are the controller's own arrays,
    overwritten by the next step: copy them to keep them (or pass ``out=`` to ``step``).
    ``message`` and ``result`` (the SolveResult as ``Solver.solve`` returns it: claims,
    timing, multipliers; its x a copy) are built when first read; on the compiled path read
    ``result`` before the next step (later it raises: the forces are gone)."""

    __slots__ = ("x", "forces", "status", "iterations", "objective", "time_s", "_message",
                 "_result", "_lazy")

    def __init__(self, x: np.ndarray | None, forces: np.ndarray | None, status: Status,
                 iterations: int, objective: float, time_s: float, message: str = "",
                 result: SolveResult | None = None, lazy: tuple | None = None) -> None:
        self.x, self.forces, self.status = x, forces, status
        self.iterations, self.objective, self.time_s = iterations, objective, time_s
        self._message, self._result = message, result
        self._lazy = lazy  # (controller, step number, info as a list, why): compiled path

    @property
    def message(self) -> str:
        if self._lazy is not None and not self._message:
            _, _, info, why = self._lazy
            self._message = kkt_message(np.array(info))
            if why is not None:
                claimed = KKT_STATUS_OF[int(info[kkt.I_STATUS])]
                self._message = f"claimed {claimed}, but {why}; {self._message}"
        return self._message

    @property
    def result(self) -> SolveResult | None:
        if self._result is None and self._lazy is not None:
            self._result = self._lazy[0]._result_of(self, self._lazy[1])
        return self._result

    def __repr__(self) -> str:
        return (f"ControlStep(status={self.status!s}, iterations={self.iterations}, "
                f"objective={self.objective:.6g}, time_s={self.time_s:.3g})")


class GraspController:
    """Forces at every control step for one hand (fixed contact models and friction).

    ``models``: per contact a ContactModel or its name; ``mu``: per contact (or one value);
    ``mu_torsion``: per contact [m] (SFCE only; None elsewhere); ``e0``: the weights of phi
    (default 1 on every normal force); ``algorithm`` / ``tol`` / ``max_iter`` /
    ``time_limit`` / ``options`` as for ``gfobench.solve``, or ``solver``: a Solver instance
    to use (and keep warm) instead of ``algorithm``.
    """

    def __init__(self, models: Sequence[ContactModel | str], mu: float | Sequence[float],
                 mu_torsion: Sequence[float | None] | None = None,
                 e0: Sequence[float] | None = None, *, algorithm: str = "maxdet-kkt",
                 tol: float | None = 1e-6, max_iter: int | None = None,
                 time_limit: float | None = None, solver: Solver | None = None,
                 **options: object) -> None:
        self.models = tuple(parse_model(m, f"contact {i}") for i, m in enumerate(models))
        k = len(self.models)
        if k == 0:
            raise InvalidProblem("models: a grasp needs at least one contact")
        mus = [float(mu)] * k if np.isscalar(mu) else list(mu)  # type: ignore[arg-type]
        mts = list(mu_torsion) if mu_torsion is not None else [None] * k
        if len(mus) != k or len(mts) != k:
            raise InvalidProblem(f"mu and mu_torsion need one value per contact ({k})")
        # the contacts' friction validated once, by the rules of problem files
        self._template = tuple(Contact.create([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], m, a, t,
                                              index=i)
                               for i, (m, a, t) in enumerate(zip(self.models, mus, mts,
                                                                 strict=True)))
        self.k = k
        self.n = sum(m.size for m in self.models)
        self.e0 = None if e0 is None else _numbers(e0, self.n, "e0")
        self.solver: Solver = solver if solver is not None else algorithms.get(algorithm,
                                                                                **options)
        self.algorithm = self.solver.name
        self._default_tol, self._default_iter, self.time_limit = solve_limits(
            tol, max_iter, time_limit, self.solver.default_tol, self.solver.default_max_iter)
        self.tol, self.max_iter = tol, max_iter
        fl = of_contacts(self._template)  # the one contact encoding (problems/flat.py)
        # the compiled path (maxdet-kkt): every array of a step allocated once, here, in
        # the two buffers of kernels.control.step_packed (a call of eleven arguments)
        self._fb, self._ib = step_buffers(k, self.n, fl.tau.shape[0])
        (self._e0, self._mu, self._c, self._G, self._frames, self._nu, self._w, self._info,
         self._chk, self._model, self._off, self._tau, self._bad, _) = step_views(
            self._fb, self._ib, k, self.n)
        self._model[:], self._off[:], self._tau[:] = fl.model, fl.off, fl.tau
        self._mu[:], self._c[:] = fl.mu, fl.c
        self._no_tangents = np.full((k, 3), np.nan)
        self.normal_index = self._off[:-1] + np.array([m.normal_slot for m in self.models])
        self.x_prev: np.ndarray | None = None
        self._like: GraspProblem | None = None  # the generic path's template problem
        self.fast = isinstance(self.solver, MaxDetKKT) and not self.solver.options["record"]
        if self.fast:
            only_compiled_steps(self._fb, self._ib, self.n)
        if self.e0 is not None:
            self._e0[:] = self.e0
        else:
            self._e0[self.normal_index] = 1.0
        self._x = np.zeros(self.n)
        self._forces = np.empty((k, 4))
        self._epoch = 0  # steps taken on the compiled path (a result is built before the next)
        #: every step's arrays went to step_packed as given (no check before the call)
        self._as_given = True

    def reset(self) -> None:
        """Forget the previous forces: the next step is solved cold."""
        self.x_prev = None

    def _arrays(self, positions: object, normals: object, tangents: object
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The contact arrays checked (named errors) and ready for the compiled step."""
        out = []
        for name, v in (("positions", positions), ("normals", normals),
                        ("tangents", tangents)):
            if v is None and name == "tangents":
                out.append(self._no_tangents)
                continue
            a = numeric_array(v, name)
            if a.shape != (self.k, 3):
                raise InvalidProblem(f"{name} must be {self.k} x 3 (one row per contact), "
                                     f"got shape {a.shape}")
            out.append(kernel_ready(a))
        return out[0], out[1], out[2]

    def _wrench(self, wrench: object) -> np.ndarray:
        """The wrench as a float64 6-vector, checked, ready for the compiled step."""
        f = numeric_array(wrench, "wrench")
        if f.shape != _SIX:
            raise InvalidProblem(f"wrench must be 6 finite numbers, got {wrench!r:.80}")
        return kernel_ready(f)

    def _judged_step(self, t0: float, code: int, P: object, N: object, T: object,
                     f: object, wrench: object, forces: np.ndarray) -> ControlStep:
        """The compiled step's outcome other than optimal-and-holds: a bad-data error, or
        the claim judged (``maxdet_kkt.judged``)."""
        if code != kgrasp.OK:
            if code == BAD_SHAPE:  # (the arrays of _converted_step are checked: never)
                raise InvalidProblem("the arrays' shapes are not the controller's")
            if code == BAD_WRENCH:
                raise InvalidProblem(f"wrench must be 6 finite numbers, got {wrench!r:.80}")
            raise InvalidProblem(f"contact {int(self._bad[0])}: {_FIELD[code]}")
        x, chk, il = self._x, self._chk, self._info.tolist()
        it = int(il[_I_ITER])
        status, why = judged(int(il[_I_STATUS]), chk, x, self._default_tol,
                             lambda: self.problem(P, N, f, T))
        lazy = (self, self._epoch, il, why)
        t1 = time.perf_counter()
        if status is not Status.OPTIMAL:
            self.x_prev = None
            return ControlStep(None, None, status, it, math.inf, t1 - t0, "", None, lazy)
        self.x_prev = x
        return ControlStep(x, forces, status, it, float(chk[_I_PHI]), t1 - t0, "", None, lazy)

    def _result_of(self, step: ControlStep, epoch: int) -> SolveResult:
        """The SolveResult of a compiled step (built when first read: from the controller's
        x and nu, so before the next step, ``epoch``, overwrites them)."""
        if epoch != self._epoch:
            raise GfobenchError("ControlStep.result of an earlier step read after a later "
                                "step overwrote its forces: read it (or copy x) first")
        x = None if step.x is None else step.x.copy()
        ok = step.status is Status.OPTIMAL
        return self.solver._result(
            step.status, x, self._default_tol, iterations=step.iterations,
            solve_s=step.time_s, objective=step.objective, message=step.message,
            certificate=self._w.copy() if step.status is Status.INFEASIBLE else None,
            multipliers=self._nu.copy() if ok else None)

    def problem(self, positions: object, normals: object, wrench: object,
                tangents: object = None) -> GraspProblem:
        """The GraspProblem of one configuration (validated, with named errors)."""
        P, N, T = self._arrays(positions, normals, tangents)
        contacts = tuple(Contact.create(P[i], N[i], c.model, c.mu, c.mu_torsion,
                                        None if np.isnan(T[i, 0]) else T[i], index=i)
                         for i, c in enumerate(self._template))
        return GraspProblem(contacts, wrench, self.e0, "control-step")  # type: ignore[arg-type]

    def step(self, positions: object, normals: object, wrench: object,
             tangents: object = None, *, out: np.ndarray | None = None) -> ControlStep:
        """Forces for a new configuration, warm-started from the previous step's.
        ``out``: a (k, 4) float array to receive the world-frame forces (else the
        controller's own, overwritten by the next step on the compiled path)."""
        t0 = time.perf_counter()
        if not self.fast:
            P, N, T = self._arrays(positions, normals, tangents)
            self._check_out(out)
            return self._generic_step(t0, P, N, T, wrench, out)
        # the compiled path: one call (kernels.control.step_packed, which checks the shapes)
        # of C-contiguous float64 arrays as given; anything else is copied first
        # (_converted_step), the common outcome (optimal, the claim's compiled check holds)
        # returned here
        x, xp, tl = self._x, self.x_prev, self.time_limit
        if xp is None:
            x[:] = 0.0
        elif xp is not x:  # a start given from outside (x_prev is x: the last step)
            x[:] = xp
        if not self._as_given and not _as_given(positions, normals, wrench, tangents, out):
            return self._converted_step(t0, positions, normals, wrench, tangents, out)
        tg = self._no_tangents if tangents is None else tangents
        forces = self._forces if out is None else out
        try:
            code, it, phi, holds = step_packed(positions, normals, tg, wrench, x,
                                               self._default_tol, self._default_iter,
                                               math.inf if tl is None else t0 + tl,
                                               self._fb, self._ib, forces)
        except TypeError:  # numba's dispatch refused an array, at a cost of 0.5 ms: from now
            self._as_given = False  # on, this controller checks the arrays first (1 us)
            return self._converted_step(t0, positions, normals, wrench, tangents, out)
        if holds:
            self._epoch += 1
            self.x_prev = x
            return ControlStep(x, forces, _STATUS_OPTIMAL, it, phi, time.perf_counter() - t0,
                               "", None, (self, self._epoch, self._info.tolist(), None))
        if code == BAD_SHAPE:  # the named error of the field
            return self._converted_step(t0, positions, normals, wrench, tangents, out)
        if code == _OK:
            self._epoch += 1
        return self._judged_step(t0, code, positions, normals, tg, wrench, wrench, forces)

    def _check_out(self, out: object) -> None:
        if out is not None and not (isinstance(out, _ND) and out.shape == (self.k, 4)
                                    and out.dtype is _F64 and out.flags.num & _CAW == _CAW):
            raise InvalidProblem(f"out must be a C-contiguous, writeable ({self.k}, 4) "
                                 "float64 array")

    def _converted_step(self, t0: float, positions: object, normals: object,
                        wrench: object, tangents: object, out: np.ndarray | None
                        ) -> ControlStep:
        """A compiled step of arrays the kernel does not take as given: checked (the
        field named in the error) and copied as C-contiguous float64 arrays."""
        P, N, T = self._arrays(positions, normals, tangents)
        self._check_out(out)
        f = self._wrench(wrench)
        forces = self._forces if out is None else out  # (step's call, on the copies)
        code, it, phi, holds = step_packed(P, N, T, f, self._x, self._default_tol,
                                           self._default_iter, math.inf if self.time_limit
                                           is None else t0 + self.time_limit, self._fb,
                                           self._ib, forces)
        if code == _OK:
            self._epoch += 1
        return self._judged_step(t0, code, P, N, T, f, wrench, forces)

    def _generic_step(self, t0: float, P: np.ndarray, N: np.ndarray, T: np.ndarray,
                      wrench: object, out: np.ndarray | None) -> ControlStep:
        """A step of any other algorithm: a GraspProblem and ``Solver.solve``."""
        G = np.empty((6, self.n))
        frames = np.empty((self.k, 3, 3))
        bad = np.zeros(1, dtype=np.int64)
        code = kgrasp.grasp_map(P, N, T, self._model, self._off, G, frames, bad)
        if code != kgrasp.OK:
            raise InvalidProblem(f"contact {int(bad[0])}: {_FIELD[code]}")
        if self._like is None:  # the first step: validated as a problem file is
            self._like = self.problem(P, N, wrench, None if T is self._no_tangents else T)
            self._like.prepare()
        problem = self._like.moved(P.copy(), frames, G, wrench, T is not self._no_tangents)
        res = self.solver.solve(problem, start=self.x_prev, tol=self.tol,
                                max_iter=self.max_iter, time_limit=self.time_limit)
        if res.x is not None:
            self.x_prev = res.x
        forces = None
        if res.x is not None:
            forces = np.empty((self.k, 4)) if out is None else out
            kgrasp.world_forces(res.x, self._model, self._off, frames, forces)
        return ControlStep(res.x, forces, res.status, res.iterations,
                           res.objective if res.x is not None else math.inf,
                           time.perf_counter() - t0, res.message, res)
