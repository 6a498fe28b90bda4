"""What travels between a worker and its parent (process.py): typed, never positional.

Requests are dataclasses with a ``serve(conn, solvers)`` run in the child (solves.py: a
grid task; bench/workers/serve.py: a trajectory pass; bench/workers/fuzz.py: a fuzz
grasp); the control messages and the replies are defined here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from gfobench.algorithms.base import SolveResult, Status


# -- control: parent -> child ---------------------------------------------------------------
@dataclass(frozen=True)
class Next:
    """The parent has checked the last reply: the child may time the next solve."""


@dataclass(frozen=True)
class Stop:
    """The parent stops a trajectory pass (its time cap)."""


@dataclass(frozen=True)
class Quit:
    """The worker ends."""


# -- replies: child -> parent ---------------------------------------------------------------
@dataclass(frozen=True)
class Ready:
    """The worker is built and warm."""

    pid: int


@dataclass(frozen=True)
class Result:
    """One timed solve of a grid task."""

    repetition: int
    result: SolveResult


@dataclass(frozen=True)
class Step:
    """One measured trajectory step (a ``trajectory.StepOut``)."""

    out: Any


@dataclass(frozen=True)
class Error:
    """The harness failed in the worker (not a hang): said, and the worker lives on."""

    message: str


@dataclass(frozen=True)
class Begin:
    """A fuzz task's phase starts ("reference" or an algorithm): its watchdog starts."""

    phase: str


@dataclass(frozen=True)
class Reference:
    """A fuzz grasp's reference (a ``reliability.judge.ReferenceInfo``)."""

    info: Any


@dataclass(frozen=True)
class Row:
    """A fuzz solve, judged: its row."""

    row: dict[str, Any]


@dataclass(frozen=True)
class Done:
    """A fuzz task is finished."""


@dataclass(frozen=True)
class Elapsed:
    """A timed call's seconds (bench/public_calls.py: the twin's serial batch)."""

    seconds: float


Reply = Ready | Result | Step | Error | Begin | Reference | Row | Done | Elapsed


@dataclass(frozen=True)
class Lost:
    """A reply that never came (``WorkerProcess.receive``): the worker was killed at the
    hard limit (``killed``), stopped by its alarm (``stopped``: the contract's time,
    ``time_limit``) or died (``crashed``)."""

    status: Status
    message: str
    waited_s: float
    killed: bool = False
    stopped: bool = False

    def result(self, algorithm: str, suffix: str = "") -> SolveResult:
        """The lost solve as a result (``suffix``: where it died, appended to a crash)."""
        message = self.message + (suffix if self.status is Status.CRASHED else "")
        return SolveResult(algorithm, self.status, None, message=message,
                           solve_s=self.waited_s)
