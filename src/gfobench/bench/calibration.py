"""Machine calibration: a fixed micro-workload timed at a run's start, every few minutes
and at its end (stored in the run's metadata as ``calibration``).

Three probes, each the median of ``REPEAT`` timings of a fixed batch: a Python call loop
(the interpreter), a numba call (``kernels.dense.dot`` on 16 numbers: dispatch and a tiny
compiled loop) and a small dense factorization (numpy's Cholesky of a 48 x 48 matrix:
LAPACK).  The report shows how far each moved during the run (its drift) and flags a run
whose calibration moved by more than the A/A band; two runs on different machines compare
in calibrated units (time / the probe's median) as well as in seconds.

``pin_cpu`` puts the run's process, and the worker processes it starts afterwards (they
inherit the CPU mask), on one CPU.  On a shared machine a process's CPU sets its speed,
and the scheduler keeps a worker on its CPU for minutes: two fresh `htl` workers timed
A/A (80 interleaved pairs a session, 2 CPUs, load ~7) gave per-session medians 0.68
(the two on different CPUs throughout), 0.96, 0.97, 1.12 among 14 sessions; pinned to one
CPU, 0.995-1.029 over 8.  With one worker timed at a time, one CPU costs the serial run
nothing and puts every algorithm under the same load.  It does not remove every
per-process effect: four pinned or unpinned ``--quick`` runs gave A/A medians 0.97-1.05.
Each calibration record carries the CPUs the run was allowed (``cpus``) and its workers'
CPU (``workers_cpu``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from gfobench.kernels.dense import dot

PROBES = ("python_us", "numba_us", "lapack_us")
REPEAT = 15
EVERY_S = 120.0  # between two calibrations during a run
_CALLS = 2000  # Python calls per timing
_NUMBA_CALLS = 500
_LAPACK_N = 48


def _noop(i: int) -> int:
    return i


def _python() -> None:
    f = _noop
    for i in range(_CALLS):
        f(i)


_A = np.linspace(0.0, 1.0, 16)
_M = (lambda r: r @ r.T + _LAPACK_N * np.eye(_LAPACK_N))(
    np.random.default_rng(0).standard_normal((_LAPACK_N, _LAPACK_N)))


def _numba() -> None:
    for _ in range(_NUMBA_CALLS):
        dot(_A, _A, 16)


def _lapack() -> None:
    np.linalg.cholesky(_M)


def _median_us(f: Callable[[], None], repeat: int = REPEAT) -> float:
    f()  # first call: compiled code, caches
    t = np.empty(repeat)
    for i in range(repeat):
        t0 = time.perf_counter()
        f()
        t[i] = time.perf_counter() - t0
    return float(np.median(t)) * 1e6


#: the CPU the last ``pin_cpu`` put this process's workers on (recorded by ``probe``)
_WORKERS_CPU: list[int | None] = [None]
_UNPINNED: list[set[int] | None] = [None]  # inside ``pinned``: the CPUs it found


def allowed_cpus() -> list[int]:
    """The CPUs this process may run on ([] where the OS does not say: macOS, Windows)."""
    get = getattr(os, "sched_getaffinity", None)
    return sorted(get(0)) if get is not None else []


def _busy(cpus: list[int], look_s: float) -> dict[int, float]:
    """Per CPU: the share of ``look_s`` it was busy (from /proc/stat; {} without it)."""
    def ticks() -> dict[int, tuple[int, int]]:
        out = {}
        with open("/proc/stat") as f:
            for line in f:
                name, *vals = line.split()
                if name.startswith("cpu") and name[3:].isdigit():
                    v = [int(x) for x in vals]
                    out[int(name[3:])] = (sum(v), v[3] + (v[4] if len(v) > 4 else 0))
        return out
    try:
        a = ticks()
        time.sleep(look_s)
        b = ticks()
    except (OSError, ValueError):
        return {}
    return {c: 1.0 - (b[c][1] - a[c][1]) / max(b[c][0] - a[c][0], 1)
            for c in cpus if c in a and c in b}


def pin_cpu(look_s: float = 0.3) -> int | None:
    """Pin this process (and the workers it starts later) to the least busy of its CPUs
    over ``look_s``; returns that CPU, or None where affinity is not supported or only one
    CPU is allowed."""
    cpus = allowed_cpus()
    if len(cpus) < 2 or not hasattr(os, "sched_setaffinity"):
        return None
    busy = _busy(cpus, look_s)
    cpu = min(cpus, key=lambda c: (busy.get(c, 0.0), c))
    os.sched_setaffinity(0, {cpu})
    _WORKERS_CPU[0] = cpu  # the workers started from now on stay there
    return cpu


@contextmanager
def pinned(look_s: float = 0.3) -> Iterator[int | None]:
    """``pin_cpu`` for the block; this process's CPUs restored after it (the workers
    started inside keep the one CPU)."""
    before = allowed_cpus()
    cpu = pin_cpu(look_s)
    _UNPINNED[0] = set(before)
    try:
        yield cpu
    finally:
        _UNPINNED[0] = None
        if cpu is not None:
            os.sched_setaffinity(0, before)


@contextmanager
def released() -> Iterator[None]:
    """Inside ``pinned``: this process on every CPU it had before, for the block (what is
    timed in it uses several cores: ``solve_batch(parallel=True)`` among the public calls),
    then back on the pinned one; elsewhere nothing changes."""
    pinned_to, before = allowed_cpus(), _UNPINNED[0]
    if before is None or not hasattr(os, "sched_setaffinity"):
        yield
        return
    os.sched_setaffinity(0, before)
    try:
        yield
    finally:
        os.sched_setaffinity(0, pinned_to)


def probe(elapsed_s: float = 0.0) -> dict:
    """One calibration record: the three probes [us] at ``elapsed_s`` into the run, the
    CPUs this process may use and the one its workers were pinned to (None: not pinned)."""
    return {"at_s": round(float(elapsed_s), 1), "python_us": _median_us(_python),
            "numba_us": _median_us(_numba), "lapack_us": _median_us(_lapack),
            "cpus": allowed_cpus(), "workers_cpu": _WORKERS_CPU[0]}


@dataclass
class Calibration:
    """A run's calibration records; ``maybe()`` takes one once ``every_s`` has passed,
    ``save`` (if given) stores the records after each."""

    every_s: float = EVERY_S
    save: Callable[[list[dict]], None] | None = None
    clock: Callable[[], float] = time.perf_counter
    records: list[dict] = field(default_factory=list)
    _t0: float = field(default=0.0, init=False)
    _last: float = field(default=0.0, init=False)

    def take(self) -> None:
        now = self.clock()
        if not self.records:
            self._t0 = now
        self.records.append(probe(now - self._t0))
        self._last = self.clock()
        if self.save is not None:
            self.save(self.records)

    def maybe(self) -> None:
        if self.records and self.clock() - self._last >= self.every_s:
            self.take()


def drift(records: list[dict]) -> dict[str, float]:
    """Per probe: max / min - 1 over the run's records (0 with fewer than two)."""
    out = {}
    for k in PROBES:
        v = np.array([r[k] for r in records if r.get(k, 0) > 0], float)
        out[k] = float(v.max() / v.min() - 1.0) if v.size >= 2 else 0.0
    return out
