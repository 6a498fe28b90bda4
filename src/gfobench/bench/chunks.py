"""The grid's jobs cut into tasks for a distributed run (``gfobench.bench.distributed``).

A job is one (problem, algorithm, setting) with the repetitions still to measure: its
warm-up and timed solves stay together on one worker, as in the serial grid.  A chunk
(one dask task) is a run of consecutive jobs, problem-major (every job of a problem before
the next problem), so a problem is drawn and its reference optimum computed once per
chunk, not once per job.

The rule: a chunk holds at least ``chunk_s`` (default 0.5 s) of estimated work, so dask's
~1 ms per task stays <= 0.2 % of it; on a large grid ``total / (16 x workers)`` (about 16
chunks per worker keep every worker busy to the end), but at most ``MAX_CHUNK_S`` (a killed
worker or client loses at most one chunk per worker, measured again on resume).  The
estimate comes from a probe on the client before the run: per algorithm, the wall time of
one checked solve of a mid-sized problem of the grid (after a warm-up), scaled linearly
with the number of contacts, plus one reference optimum per problem.  It errs low for
algorithms whose cost grows faster than linearly, which only makes their chunks longer.

Problems travel as ``CaseRef``: (seed, set, index, the set's generator arguments) and a
digest of the problem the client built; the worker draws the problem again and checks the
digest.  The user's problem files (``--problems``) travel as their dicts.
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

from gfobench import algorithms
from gfobench.algorithms.base import Solver
from gfobench.bench.config import USER_SET, RunConfig
from gfobench.bench.grid import Case, Task, runs_on, set_generation, task_rows
from gfobench.bench.measure import ReferenceCache
from gfobench.bench.settings import Setting
from gfobench.errors import GfobenchError
from gfobench.problems.generators import INDEXED_SETS, generate, generate_one
from gfobench.problems.problem import GraspProblem

#: a chunk holds at most this much estimated work [s] (unless one job alone is longer)
MAX_CHUNK_S = 20.0
#: chunks per worker aimed at on a large grid (load balance at the end)
CHUNKS_PER_WORKER = 16


@dataclass(frozen=True)
class CaseRef:
    """A problem of the grid as it travels to a worker: how to draw it again."""

    set: str
    name: str  # the case name (unique within its set)
    index: int  # position in its set (the user's: in the files' order)
    seed: int
    count: int | None  # the set's generate() arguments
    fingers: tuple[int, ...]
    digest: str  # of the problem the client built
    data: dict | None = field(default=None, hash=False)  # a user problem: its dict


@dataclass(frozen=True)
class Job:
    case: int  # index into Chunk.cases
    algorithm: str
    setting: Setting
    reps: tuple[int, ...]


@dataclass(frozen=True)
class Chunk:
    cases: tuple[CaseRef, ...]
    jobs: tuple[Job, ...]
    estimate_s: float

    @property
    def solves(self) -> int:
        return sum(len(j.reps) for j in self.jobs)


def problem_digest(problem: GraspProblem) -> str:
    return hashlib.sha256(json.dumps(problem.to_dict(), sort_keys=True).encode()
                          ).hexdigest()[:16]


def case_refs(config: RunConfig, cases: Sequence[Case]) -> dict[tuple[str, str], CaseRef]:
    """(set, name) -> CaseRef for every case (``cases`` as ``grid.build_cases`` made them)."""
    out: dict[tuple[str, str], CaseRef] = {}
    position: dict[str, int] = defaultdict(int)
    for c in cases:
        i = position[c.set]
        position[c.set] += 1
        count: int | None = None
        fingers: tuple[int, ...] = ()
        data: dict | None = None
        if c.set == USER_SET:
            data = c.problem.to_dict()
        else:
            spec = set_generation(config, c.set)
            if spec is None:
                raise GfobenchError(f"{c.set}: not a set of the grid")
            count, fingers = spec
        out[(c.set, c.name)] = CaseRef(c.set, c.name, i, c.seed, count, fingers,
                                       problem_digest(c.problem), data)
    return out


@functools.lru_cache(maxsize=8)
def _whole_set(set_name: str, count: int | None, seed: int, fingers: tuple[int, ...]
               ) -> tuple[GraspProblem, ...]:
    return tuple(generate(set_name, count, seed, **({"fingers": fingers} if fingers else {})))


def draw(ref: CaseRef) -> Case:
    """The case ``ref`` names, built again (on a worker); GfobenchError if it is not the
    client's problem (another gfobench or environment on the worker)."""
    if ref.data is not None:
        problem = GraspProblem.from_dict(ref.data)
    elif ref.set in INDEXED_SETS:
        problem = generate_one(ref.set, ref.index, ref.seed, ref.fingers)
    else:  # the small sets that are not drawn one by one: paper, near-singular
        problem = _whole_set(ref.set, ref.count, ref.seed, ref.fingers)[ref.index]
    if problem_digest(problem) != ref.digest:
        raise GfobenchError(f"{ref.set}/{ref.name}: the worker drew another problem than the "
                            "client (another gfobench version or environment on the worker?)")
    return Case(ref.set, ref.name, problem, ref.seed)


# -- the cost estimate ---------------------------------------------------------------------
@dataclass(frozen=True)
class Probe:
    """Estimated wall time per checked solve of each algorithm on a problem of ``k``
    contacts, and of its reference optimum."""

    k: int
    solve_s: dict[str, float]
    reference_s: float

    def job_s(self, algorithm: str, k: int, solves: int) -> float:
        return solves * self.solve_s.get(algorithm, 1e-3) * k / self.k

    def problem_s(self, k: int) -> float:
        return self.reference_s * k / self.k


def probe_case(cases: Sequence[Case], algs: Sequence[str]) -> Case:
    """A mid-sized problem every algorithm runs on (else the smallest)."""
    ok = [c for c in cases if all(runs_on(a, c) for a in algs)] or sorted(
        cases, key=lambda c: c.problem.k)[:1]
    ok = sorted(ok, key=lambda c: c.problem.k)
    return ok[len(ok) // 2]


def probe(cases: Sequence[Case], algs: Sequence[str], solvers: dict[str, Solver],
          setting: Setting) -> Probe:
    """Time each algorithm on one problem of the grid, after a warm-up (a few solves)."""
    case = probe_case(cases, algs)
    refs = ReferenceCache()
    t0 = time.perf_counter()
    refs.get((case.set, case.name), case.problem)
    reference_s = time.perf_counter() - t0
    solve_s = {}
    for a in algs:
        solver = solvers.get(a) or algorithms.get(a, record=False)
        list(task_rows((a, setting, case, [0]), solver, refs, 1))  # warm: caches, JIT
        t0 = time.perf_counter()
        list(task_rows((a, setting, case, [0, 1]), solver, refs, 0))
        solve_s[a] = max((time.perf_counter() - t0) / 2, 1e-5)
    return Probe(max(case.problem.k, 1), solve_s, reference_s)


# -- the chunks ----------------------------------------------------------------------------
def chunk_target(total_s: float, workers: int, chunk_s: float) -> float:
    """Estimated seconds of work per chunk (the rule in the module docstring)."""
    return max(chunk_s, min(total_s / (CHUNKS_PER_WORKER * max(workers, 1)), MAX_CHUNK_S))


def make_chunks(tasks: Sequence[Task], refs: dict[tuple[str, str], CaseRef], est: Probe,
                warmup: int, workers: int, chunk_s: float) -> list[Chunk]:
    """The tasks (the serial grid's, algorithm-major) cut into chunks, problem-major."""
    order = {key: i for i, key in enumerate(refs)}
    ts = sorted(tasks, key=lambda t: order[(t[2].set, t[2].name)])  # stable: a, s kept

    def cost(t: Task) -> float:
        return est.job_s(t[0], t[2].problem.k, warmup + len(t[3]))

    total = sum(cost(t) for t in ts) + sum(
        est.problem_s(c.problem.k) for c in {(t[2].set, t[2].name): t[2] for t in ts}.values())
    target = chunk_target(total, workers, chunk_s)
    chunks: list[Chunk] = []
    cases: dict[tuple[str, str], int] = {}
    jobs: list[Job] = []
    spent = 0.0
    for t in ts:
        a, s, case, reps = t
        key = (case.set, case.name)
        if key not in cases:
            cases[key] = len(cases)
            spent += est.problem_s(case.problem.k)
        jobs.append(Job(cases[key], a, s, tuple(reps)))
        spent += cost(t)
        if spent >= target:
            chunks.append(Chunk(tuple(refs[k] for k in cases), tuple(jobs), spent))
            cases, jobs, spent = {}, [], 0.0
    if jobs:
        chunks.append(Chunk(tuple(refs[k] for k in cases), tuple(jobs), spent))
    return chunks
