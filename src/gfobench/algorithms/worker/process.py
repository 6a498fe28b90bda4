"""The one worker: a process that solves under a limit, for ``gfobench.solve(...,
isolate=True)``, the grid, the trajectory passes, the fuzz and a dask worker's foreign
algorithms.

The child (``child_main``) builds its solvers (``factory(name)``, pickled by name), limits
every BLAS/OpenMP pool to one thread, warms up, installs the alarm (algorithms/alarm.py),
says ``Ready`` and serves requests until ``Quit``: a request is a dataclass whose
``serve(conn, solvers)`` runs in the child and sends typed replies (messages.py).

The parent (``WorkerProcess``) starts it, waits for ``Ready`` (at most ``STARTUP_S``) and
receives replies through one loop (``receive``): a reply, or ``Lost`` when none came within
the hard limit (the worker is killed: ``time_limit``, "killed after ...") or the worker
died (its alarm: ``time_limit``, stopped at ``1.2 T + 5 ms``; else ``crashed`` with its exit
code).  Workers are forks of a warm fork server (``context``: multiprocessing's
forkserver, which imports gfobench and loads every algorithm's kernels once, preload.py),
so a start costs a fork, not an import and a cache load; ``spawn`` where there is none.
A caller whose requests are defined elsewhere has the server import them too (``preload``).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

from gfobench.algorithms import alarm, get
from gfobench.algorithms.base import Solver, Status
from gfobench.algorithms.worker.messages import Lost, Quit, Ready, Reply
from gfobench.problems.problem import GraspProblem
from gfobench.threads import THREAD_VARS, limit_children, limit_threads

STARTUP_S = 300.0  # s for a fresh worker to import, load numba caches and warm up
#: what the fork server imports once, in order (``preload`` adds to it)
PRELOAD: list[str] = ["gfobench.algorithms.worker.preload"]

Factory = Callable[[str], Solver]


def make_solver(name: str) -> Solver:
    """The default factory: the registered algorithm, without per-iterate history."""
    return get(name, record=False)


def preload(module: str) -> None:
    """Have the warm fork server import ``module`` too (a caller's requests and what they
    run: a child then unpickles them at no import cost); before the server starts."""
    if module not in PRELOAD:
        PRELOAD.append(module)


def context(warm: bool = True) -> Any:
    """The start method of the workers: a fork of the warm fork server (``warm``, where
    the platform has one), else ``spawn`` (a fresh interpreter)."""
    if warm and "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return mp.get_context("spawn")


def start_server() -> None:
    """Start the warm fork server now (it loads every kernel: seconds), e.g. while this
    process computes reference optima, so that the first worker's start does not wait."""
    ctx = context()
    if ctx.get_start_method() == "forkserver":
        limit_children()  # the server's environment, and so its children's
        from multiprocessing import forkserver

        forkserver.ensure_running()


def can_isolate() -> bool:
    """This process may start children (dask's workers: ``distributed.worker.daemon: False``)."""
    return not mp.current_process().daemon


def prepare_worker(names: Sequence[str], factory: Factory,
                   warm_ups: Sequence[GraspProblem], time_limit: float | None,
                   stop_late: bool) -> dict[str, Solver]:
    """``factory(name)`` for every name, each solver solving every warm-up problem once
    (``time_limit``), one thread per pool (again after the warm-up: it loads the conic
    solvers' OpenMP), then the alarm if ``stop_late``; the solvers by name."""
    warnings.simplefilter("ignore")  # the solvers' warnings: their statuses say it
    solvers = {a: factory(a) for a in names}
    limit_threads()
    for warm in warm_ups:
        for s in solvers.values():
            s.solve(warm, time_limit=time_limit)
    limit_threads()
    if stop_late:
        alarm.install()  # from now on a timed solve past 1.2 T + 5 ms ends this process
    return solvers


@dataclass(frozen=True)
class WorkerSpec:
    """What a worker builds before its first request (sent to the child when it starts)."""

    names: tuple[str, ...]
    factory: Factory = make_solver
    warm_ups: tuple[GraspProblem, ...] = ()
    time_limit: float | None = 1.0  # of the warm-up solves
    stop_late: bool = True  # the alarm at 1.2 T + 5 ms
    environ: dict[str, str] = field(default_factory=dict)  # the parent's, at the start


def child_main(conn: Connection, spec: WorkerSpec) -> None:
    """The worker: prepare, say ready, serve requests until ``Quit``."""
    if spec.environ:  # a fork server's child: the parent's environment now, as spawn's
        os.environ.clear()
        os.environ.update(spec.environ)
    solvers = prepare_worker(spec.names, spec.factory, spec.warm_ups, spec.time_limit,
                             spec.stop_late)
    conn.send(Ready(os.getpid()))
    while not isinstance(request := conn.recv(), Quit):
        request.serve(conn, solvers)


class WorkerProcess:
    """One worker process on the parent's side: start, ready, receive, kill."""

    def __init__(self, spec: WorkerSpec, name: str, warm: bool = True,
                 startup_s: float = STARTUP_S) -> None:
        self.spec, self.name, self.startup_s = spec, name, startup_s
        self.ctx = context(warm)
        self.process: Any = None
        self.conn: Connection | None = None
        self.busy = False  # a request's replies are still due (a consumer left early)
        self.ready = False
        self.started = 0.0  # time.monotonic() at the start
        self.restarts = 0  # kills of a live worker

    @property
    def alive(self) -> bool:
        return self.process is not None and self.process.is_alive()

    def start(self) -> None:
        """Start the worker (``Ready`` still to come)."""
        limit_children()
        environ = dict(os.environ)
        spec = WorkerSpec(self.spec.names, self.spec.factory, self.spec.warm_ups,
                          self.spec.time_limit, self.spec.stop_late, environ)
        parent, child = self.ctx.Pipe()
        self.process = self.ctx.Process(target=child_main, args=(child, spec), daemon=True,
                                        name=f"gfobench-{self.name}")
        self.process.start()
        child.close()
        self.conn, self.ready, self.busy = parent, False, False
        self.started = time.monotonic()

    def ensure_ready(self) -> str:
        """Start the worker if needed (a busy one is killed first); "" when it is ready,
        else why it is not."""
        if self.alive and self.ready and not self.busy:
            return ""
        if self.busy:
            self.kill()
        else:
            self.stop()
        self.start()
        try:
            reply = self.conn.recv() if self.conn.poll(self.startup_s) else None  # type: ignore[union-attr]
        except (EOFError, OSError):
            return f"worker died while starting ({self.exit_code()})"
        if not isinstance(reply, Ready):
            self.stop()
            return f"worker not ready after {self.startup_s:.0f} s (killed)"
        self.ready = True
        return ""

    def send(self, message: Any) -> None:
        """Send a request or a control message; a worker gone shows at the next receive."""
        try:
            self.conn.send(message)  # type: ignore[union-attr]
        except (OSError, AttributeError):
            pass

    def receive(self, limit_s: float, time_limit: float) -> Reply | Lost:
        """The next reply within ``limit_s``, else ``Lost`` (the worker killed, or dead:
        by its alarm for a solve of ``time_limit``, or a crash)."""
        assert self.conn is not None
        t0 = time.monotonic()
        try:
            if self.conn.poll(limit_s):
                return self.conn.recv()
        except (EOFError, OSError):
            return self.lost_by_death(time_limit, time.monotonic() - t0)
        waited = time.monotonic() - t0
        self.kill()
        return Lost(Status.TIME_LIMIT, f"killed after {waited:.1f} s: no answer within the "
                    f"hard limit {limit_s:.1f} s (time limit {time_limit:g} s)", waited,
                    killed=True)

    def lost_by_death(self, time_limit: float | None, waited: float) -> Lost:
        """The worker is gone: stopped by its alarm, or crashed (killed and forgotten)."""
        stopped = self.stopped_by_alarm()
        why = self.exit_code()
        self.kill()
        if stopped and time_limit is not None:
            return Lost(Status.TIME_LIMIT, alarm.stop_message(time_limit),
                        alarm.contract_s(time_limit), stopped=True)
        return Lost(Status.CRASHED, f"worker died ({why})", waited)

    def stopped_by_alarm(self) -> bool:
        if self.process is None or not self.spec.stop_late:
            return False
        self.process.join(5)
        return alarm.stopped(self.process.exitcode)

    def exit_code(self) -> str:
        if self.process is None:
            return "no process"
        self.process.join(5)
        code = self.process.exitcode
        return f"exit code {code}" if code is not None else "exit code unknown"

    def stop(self) -> None:
        """End the worker: asked to when idle, killed otherwise."""
        if self.alive and not self.busy and self.conn is not None:
            try:
                self.conn.send(Quit())
                self.process.join(2)
            except OSError:
                pass
        self.kill()

    def kill(self) -> None:
        """SIGKILL the worker (if alive) and forget it; the next request starts another."""
        if self.process is not None:
            if self.process.is_alive():
                self.process.kill()
                self.restarts += 1
            self.process.join(5)
        if self.conn is not None:
            self.conn.close()
        self.process, self.conn, self.busy, self.ready = None, None, False, False


def thread_env() -> dict[str, str]:
    """One thread per pool, as a worker process's environment starts (``THREAD_VARS``)."""
    return {k: "1" for k in THREAD_VARS}

