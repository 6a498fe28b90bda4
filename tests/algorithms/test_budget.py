"""The learned cost of a foreign call: what it lets a deadline start, and with what."""

from __future__ import annotations

from gfobench.algorithms.budget import CallCost


def test_nothing_is_refused_before_a_call_was_seen():
    c = CallCost()
    assert not c.hopeless(1e-6) and not c.hopeless(None)
    assert c.solver_limit(0.01) == 0.01 and c.iterations(0.01, 50) == 50


def test_a_deadline_shorter_than_the_fastest_call_is_not_started():
    c = CallCost()
    c.observe(0.030, inside=0.010, units=10)
    assert c.hopeless(0.020) and not c.hopeless(0.050) and not c.hopeless(None)
    assert abs(c.solver_limit(0.050) - 0.030) < 1e-12  # the overhead paid first
    assert c.solver_limit(0.0201) > 0


def test_iterations_are_capped_by_the_cost_per_iteration():
    c = CallCost()
    c.observe(0.010, units=1)  # the fastest call
    c.observe(0.110, units=10)  # 10 ms per iteration beyond it
    assert c.iterations(0.0605, 1000) == 5
    assert c.iterations(0.011, 1000) == 1 and c.iterations(10.0, 50) == 50
    assert c.iterations(None, 50) == 50


def test_a_slow_outlier_is_forgotten():
    c = CallCost()
    c.observe(1.0, inside=0.0)
    for _ in range(200):
        c.observe(0.002, inside=0.001)
    assert c.overhead_s < 0.002
