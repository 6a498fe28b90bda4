"""The workers' alarm: a timed solve still running at ``1.2 T + 5 ms`` ends its process.

A foreign solver can block inside one C call past its time limit (proxsuite has no time
limit; cvxpy and SCS overshoot on a loaded machine).  In a worker process made for it
(algorithms/worker/process.py: the grid's, the trajectory's and the fuzz's workers),
``install()`` puts an alarm around every on-line solve with a time limit T
(``Solver.solve`` asks ``guard(T)``): ``ITIMER_REAL`` armed at ``contract_s(T)`` when
``run`` starts, disarmed when it returns, with SIGALRM at its default action.  The kernel
then ends the process at the contract's time whatever the process is doing (no Python
handler has to run, so a call that holds the GIL is stopped too).  The parent reads the exit
code ``-SIGALRM`` (``stopped``) as "stopped at its time limit": a ``time_limit`` result
saying so, and a fresh worker for the next solve.  So every timed solve in a worker returns
within ``1.2 T + 5 ms`` of its own clock or is stopped there and recorded.

Never installed in a process that is not a dedicated worker (the CLI, a dask worker, a
user's program): SIGALRM would end it.  So not under it: ``--in-process`` runs, the
project's own algorithms on dask (they poll their deadlines) and maxdet-kkt's compiled
control step (no clock: bounded by max_iter).  Warm-up solves run with it paused (they
absorb first-call costs, bounded by the parent's hard limit).  A solve inside a solve (an
algorithm calling another solver) keeps the outer alarm.  Left: an alarm due in the
microseconds between ``run`` returning and the timer's disarming stops a solve that was
in time.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from typing import Any

LATE_FACTOR = 1.2  # a solve with time limit T returns within LATE_FACTOR T + LATE_SLACK_S
LATE_SLACK_S = 0.005
AVAILABLE = hasattr(signal, "setitimer")  # POSIX; elsewhere only the parent's hard limit
MAX_S = 1e8  # s: a longer time limit is no limit (setitimer overflows near 1e10 s)

_installed = False  # this process is a dedicated worker (``install``)
_paused = 0  # depth of ``paused`` blocks


def contract_s(time_limit: float) -> float:
    """The wall time a solve with ``time_limit`` T may take (issue 10): 1.2 T + 5 ms."""
    return LATE_FACTOR * time_limit + LATE_SLACK_S


def armed(time_limit: float | None) -> bool:
    """``guard(time_limit)`` would arm the alarm (an installed worker, not paused, a limit)."""
    return _installed and not _paused and time_limit is not None


def guard(time_limit: float | None) -> AbstractContextManager[Any]:
    """What ``Solver.solve`` puts around ``run``: the alarm in an installed worker (outside
    ``paused``) when there is a time limit, else nothing."""
    if time_limit is None or not armed(time_limit):
        return nullcontext()
    return alarm(time_limit)


@contextmanager
def alarm(time_limit: float) -> Iterator[None]:
    """SIGALRM (default action: terminate) ``contract_s(time_limit)`` seconds from now,
    unless this block ends first or an outer alarm is already armed."""
    at = contract_s(time_limit)
    if not 0.0 < at <= MAX_S or signal.getitimer(signal.ITIMER_REAL)[0] > 0.0:
        yield  # no limit to speak of (inf, 1e10 s), or the outer solve's alarm holds
        return
    signal.setitimer(signal.ITIMER_REAL, at)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)


def install() -> bool:
    """Arm the alarm around every timed solve of this (worker) process; False where the
    platform has no interval timer."""
    global _installed
    if not AVAILABLE:
        return False
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGALRM})  # blocked: no alarm
    _installed = True
    return True


@contextmanager
def paused() -> Iterator[None]:
    """No alarm armed by a solve in this block (a warm-up; a reference computation's own
    solves, which are not under test); an alarm already armed keeps running."""
    global _paused
    _paused += 1
    try:
        yield
    finally:
        _paused -= 1


def stopped(exitcode: int | None) -> bool:
    """A worker's exit code says its alarm stopped a solve."""
    return AVAILABLE and exitcode == -signal.SIGALRM


def stop_message(time_limit: float) -> str:
    return (f"stopped by the worker's alarm at {1e3 * contract_s(time_limit):.0f} ms "
            f"(1.2 T + 5 ms, time limit T = {time_limit:g} s): the solver had not returned")
