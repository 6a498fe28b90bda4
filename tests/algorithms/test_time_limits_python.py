"""Time limits from Python (issue 20, item 4): qp-proxsuite sliced by its measured cost
per iteration on the fuzz grasps where one call ran for minutes, and
``gfobench.solve(..., isolate=True)`` (a worker under the alarm) with a test double that
holds the GIL inside one call.  Wall times are measured by scripts/time_limits.py
(docs/time_limits.md), not asserted here: these tests check the logic."""

from __future__ import annotations

import numpy as np
import pytest

import gfobench
import gfobench.algorithms.drivers.budget as budget
from gfobench.algorithms import alarm
from gfobench.algorithms.worker.isolated import close_workers, isolated_solve
from gfobench.problems.fuzz import fuzz_grasp
from gfobench.problems.paper import example1
from gfobench.reliability import judge, reference_info
from oracles import hang_solver

HANG_GRASPS = (687, 1655)  # classic fuzz, seed 0: qp-proxsuite ran past 20 s at T = 1 s


@pytest.mark.parametrize("index", HANG_GRASPS)
def test_proxsuite_on_a_grasp_that_hung_plans_every_slice_within_the_time_left(
        index, monkeypatch):
    plans = []
    real = budget.SliceCost.plan

    def plan(self, remaining, outer_left, max_inner, last_units=0):
        out = real(self, remaining, outer_left, max_inner, last_units)
        plans.append((remaining, out, self.unit_s, self.overhead_s, last_units))
        return out

    monkeypatch.setattr(budget.SliceCost, "plan", plan)
    _, p = fuzz_grasp(0, index)
    r = gfobench.solve(p, "qp-proxsuite", time_limit=0.2)
    assert r.status in ("optimal", "time_limit"), r.message
    assert len(plans) > 2  # sliced: a probe, then growing slices
    assert plans[0][1] == (1, budget.PROBE_INNER)
    for remaining, out, unit, overhead, last in plans[1:]:
        if out is not None and last > 0:
            k, m = out
            assert overhead + k * (m + 1) * unit <= budget.SLICE_SHARE * remaining + 1e-9
            assert k * (m + 1) <= max(2, budget.GROWTH * last)
    ref = reference_info(p)
    assert judge(p, r, ref, 0.0)["verdict"] not in ("false optimal", "false feasible")


def test_proxsuite_without_a_deadline_is_one_call_as_before():
    p = example1()
    r = gfobench.solve(p, "qp-proxsuite")
    assert r.status == "optimal" and "calls" not in r.message
    sliced = gfobench.solve(p, "qp-proxsuite", time_limit=1.0)
    assert sliced.status == "optimal"
    assert np.allclose(sliced.x, r.x, rtol=1e-5, atol=1e-6 * np.abs(r.x).max())


@pytest.fixture
def workers():
    yield
    close_workers()


def test_isolate_gives_the_in_process_result(workers):
    p = example1()
    here = gfobench.solve(p, "liu-li", time_limit=1.0)
    there = gfobench.solve(p, "liu-li", time_limit=1.0, isolate=True)
    assert there.status == here.status == "optimal"
    assert np.allclose(there.x, here.x, rtol=1e-10, atol=0)


@pytest.mark.skipif(not alarm.AVAILABLE, reason="no interval timer")
def test_isolate_stops_a_call_that_holds_the_gil_at_the_contract(workers):
    """The "spin" double computes in one C call holding the GIL: in-process nothing can
    stop it; isolated, the worker's alarm ends it at 1.2 T + 5 ms."""
    _, p = fuzz_grasp(0, 5)
    r = isolated_solve(p, "spin", start=None, tol=None, max_iter=None, time_limit=0.5,
                       options={}, factory=hang_solver.factory)
    assert r.status == "time_limit"
    assert r.message.startswith("stopped by the worker's alarm at 605 ms")
    again = isolated_solve(example1(), "spin", start=None, tol=None, max_iter=None,
                           time_limit=0.5, options={}, factory=hang_solver.factory)
    assert again.status == "failed" and again.message == "done spinning"  # a fresh worker


def test_isolate_needs_a_time_limit_and_takes_no_start():
    p = example1()
    with pytest.raises(gfobench.InvalidOption, match="time_limit"):
        gfobench.solve(p, "liu-li", isolate=True)
    with pytest.raises(gfobench.InvalidOption, match="start"):
        gfobench.solve(p, "liu-li", isolate=True, time_limit=1.0, start=np.ones(p.n))
    with pytest.raises(gfobench.InvalidOption):
        gfobench.solve(p, "liu-li", isolate=True, time_limit=1.0, no_such_option=1)
