"""The one worker (algorithms/worker/process.py) on its own: typed replies, and the one loop's
answer when none comes (killed at the hard limit) or the worker dies (its exit code)."""

from __future__ import annotations

import os

from gfobench.algorithms.base import Status
from gfobench.algorithms.worker.messages import Error, Lost
from gfobench.algorithms.worker.process import WorkerProcess, WorkerSpec, start_server
from oracles import hang_solver
from oracles.hang_solver import Behave


def _worker(warm: bool = True) -> WorkerProcess:
    return WorkerProcess(WorkerSpec(("htl",), hang_solver.factory), "test", warm, 300.0)


def test_a_worker_serves_typed_requests_in_its_own_process_with_the_parents_environment(
        monkeypatch):
    start_server()  # the fork server starts before the variable is set: its child sees it
    monkeypatch.setenv("GFOBENCH_TEST_WORKER_ENV", "seen")
    w = _worker()
    try:
        assert w.ensure_ready() == ""
        w.send(Behave("echo"))
        reply = w.receive(60.0, 1.0)
        assert isinstance(reply, Error)
        what, pid, names = reply.message.split(" ", 2)
        assert what == "echo" and int(pid) == w.process.pid != os.getpid()
        assert names == "['htl']"
        w.send(Behave("env"))
        env = w.receive(60.0, 1.0)
        assert isinstance(env, Error) and env.message == "seen"
        assert w.ensure_ready() == "" and w.restarts == 0  # the same worker, still ready
    finally:
        w.stop()
    assert w.process is None


def test_no_answer_within_the_limit_kills_the_worker():
    w = _worker()
    try:
        assert w.ensure_ready() == ""
        pid = w.process.pid
        w.send(Behave("sleep"))
        lost = w.receive(0.5, 0.1)
        assert isinstance(lost, Lost) and lost.killed and not lost.stopped
        assert lost.status is Status.TIME_LIMIT and lost.message.startswith("killed after")
        assert w.process is None and w.restarts == 1
        assert w.ensure_ready() == "" and w.process.pid != pid  # a fresh one
    finally:
        w.stop()


def test_a_dead_worker_is_a_crash_with_its_exit_code():
    w = _worker(warm=False)  # spawn: the same loop without the fork server
    try:
        assert w.ensure_ready() == ""
        w.send(Behave("exit"))
        lost = w.receive(60.0, 1.0)
        assert isinstance(lost, Lost) and not lost.killed and not lost.stopped
        assert lost.status is Status.CRASHED and lost.message == "worker died (exit code 3)"
        assert lost.result("htl", " during repetition 0").message.endswith("repetition 0")
    finally:
        w.stop()
