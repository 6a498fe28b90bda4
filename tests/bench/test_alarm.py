"""The workers' alarm in this process: armed only around a timed run, never twice, paused
on request, disarmed after (it is never let fire here: that would end the test run)."""

from __future__ import annotations

import signal

import pytest

from gfobench.algorithms import alarm

pytestmark = pytest.mark.skipif(not alarm.AVAILABLE, reason="no interval timer")


def _armed() -> float:
    return signal.getitimer(signal.ITIMER_REAL)[0]


def test_the_alarm_is_armed_at_the_contract_and_disarmed_after():
    with alarm.alarm(10.0):
        assert 11.0 < _armed() <= alarm.contract_s(10.0)  # 12.005 s, a little run down
    assert _armed() == 0.0


def test_no_alarm_without_a_limit_to_speak_of():
    for limit in (float("inf"), 1e10, -1.0):
        with alarm.alarm(limit):
            assert _armed() == 0.0


def test_an_inner_solve_keeps_the_outer_alarm():
    with alarm.alarm(10.0):
        with alarm.alarm(100.0):
            assert _armed() <= alarm.contract_s(10.0)
        assert _armed() > 11.0  # the inner block did not disarm the outer one
    assert _armed() == 0.0


def test_the_harness_arms_it_around_run_only_when_a_time_limit_is_given(monkeypatch):
    from gfobench import algorithms
    from gfobench.problems.paper import example1

    seen: list[float] = []
    real = alarm.alarm

    def spy(time_limit: float):
        seen.append(time_limit)
        return real(time_limit)

    solver = algorithms.get("liu-li")
    solver.solve(example1(), time_limit=600.0)  # not installed: no alarm
    monkeypatch.setattr(alarm, "alarm", spy)
    monkeypatch.setattr(alarm, "_installed", True)  # as in a worker (SIGALRM is default here)
    assert solver.solve(example1(), time_limit=600.0).ok and _armed() == 0.0
    solver.solve(example1())  # no limit: no alarm
    with alarm.paused():
        solver.solve(example1(), time_limit=3.0)
    assert seen == [600.0]
