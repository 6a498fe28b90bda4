"""One measurement: a crash of the verifier or the reference is the harness's fault, kept
in its own field; the algorithm's status is never overwritten by it."""

from __future__ import annotations

import math

import gfobench
from gfobench.algorithms.base import Status
from gfobench.bench import measure
from gfobench.bench.measure import ReferenceCache, check
from gfobench.problems.paper import experiment


def test_a_verifier_crash_is_a_harness_error_not_the_algorithms_status(monkeypatch):
    p = experiment()
    r = gfobench.solve(p, "htl")
    entry = ReferenceCache().get("experiment", p)

    def broken(*a, **k):
        raise RuntimeError("verifier bug")

    monkeypatch.setattr(measure, "verify", broken)
    c = check(p, r, entry, 1e-6)
    assert c.status == Status.OPTIMAL and not c.verified
    assert "verifier bug" in c.harness_error and math.isnan(c.gap)


def test_a_reference_crash_is_remembered_and_reported_as_a_harness_error(monkeypatch):
    p = experiment()
    calls = []

    def broken(problem):
        calls.append(problem)
        raise RuntimeError("clarabel exploded")

    monkeypatch.setattr(measure, "reference_optimum", broken)
    refs = ReferenceCache()
    entry = refs.get("k", p)
    assert not entry.known and "clarabel exploded" in entry.error
    refs.get("k", p)
    assert len(calls) == 1  # computed once
    c = check(p, gfobench.solve(p, "htl"), entry, 1e-6)
    assert c.status == Status.OPTIMAL and not c.verified
    assert c.harness_error.startswith("reference: RuntimeError")


def test_a_correct_result_is_verified():
    p = experiment()
    c = check(p, gfobench.solve(p, "htl", tol=1e-9), ReferenceCache().get("e", p), 1e-6)
    assert c.status == Status.OPTIMAL and c.verified and c.harness_error == ""
    assert abs(c.gap) < 1e-6
