"""The report's statistics: shifted geometric mean, percentiles, performance profiles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gfobench.report import metrics
from gfobench.report.metrics import normalized_sgm


def test_shifted_geometric_mean_against_a_hand_computation():
    # exp(mean(log([2, 3, 5]))) - 1 = 30 ** (1/3) - 1
    assert metrics.shifted_geometric_mean([1, 2, 4], 1.0) == pytest.approx(30 ** (1 / 3) - 1)
    assert metrics.shifted_geometric_mean([2, 8], 0.0) == pytest.approx(4.0)
    norm = metrics.normalized_sgm({"a": [2, 8], "b": [4, 16]}, 0.0)
    assert norm == pytest.approx({"a": 1.0, "b": 2.0})
    for bad in ([], [1, -1], [1, math.nan], [1, math.inf]):
        with pytest.raises(ValueError):
            metrics.shifted_geometric_mean(bad, 1.0)
    with pytest.raises(ValueError):
        metrics.shifted_geometric_mean([0, 1], 0.0)
    with pytest.raises(ValueError):
        metrics.shifted_geometric_mean([1], -1.0)


def test_percentile_matches_numpy_and_handles_inf():
    v = [3.0, 1.0, 2.0, 10.0]
    for q in (0, 50, 95, 100):
        assert metrics.percentile(v, q) == pytest.approx(np.percentile(v, q))
    assert metrics.percentile([1.0, math.inf], 100) == math.inf
    assert metrics.percentile([1.0, 2.0, math.inf], 50) == 2.0
    with pytest.raises(ValueError):
        metrics.percentile(v, 101)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.one_of(st.floats(1e-3, 1e3), st.just(math.inf)),
                         min_size=3, max_size=3), min_size=1, max_size=12))
def test_performance_profile_properties(costs):
    prof = metrics.performance_profile(np.array(costs), ["a", "b", "c"])
    r = prof.ratios
    assert (r >= 1).all()
    solved_by_some = np.isfinite(np.array(costs)).any(axis=1)
    assert r.shape[0] == solved_by_some.sum()  # problems nobody solved are dropped
    if r.shape[0] == 0:
        return
    taus = np.array([1.0, 1.5, 3.0, 10.0, 1e7])
    rho = prof.rho(taus)
    assert ((rho >= 0) & (rho <= 1)).all()
    assert (np.diff(rho, axis=0) >= 0).all()  # nondecreasing in tau
    assert rho[0].sum() >= 1 - 1e-12  # every problem has a best solver
    assert rho[-1] == pytest.approx(np.isfinite(r).mean(axis=0))  # limit: share solved
    for j, name in enumerate("abc"):
        t, rh = prof.steps(name)
        assert t[0] == 1.0 and (np.diff(t) >= 0).all() and (np.diff(rh) >= 0).all()
        assert rh[-1] == pytest.approx(rho[-1, j])


def test_performance_profile_validates_input():
    with pytest.raises(ValueError):
        metrics.performance_profile(np.array([[1.0, 0.0]]), ["a", "b"])
    with pytest.raises(ValueError):
        metrics.performance_profile(np.array([[1.0, math.nan]]), ["a", "b"])
    with pytest.raises(ValueError):
        metrics.performance_profile(np.array([[1.0, 2.0]]), ["a"])




def test_normalized_sgm_among_a_subset_uses_its_best():
    groups = {"fast-baseline": [1.0, 1.0], "maxdet-a": [2.0, 2.0], "maxdet-b": [4.0, 4.0]}
    out = normalized_sgm(groups, 0.0, among=["maxdet-a", "maxdet-b"])
    assert out == {"fast-baseline": 0.5, "maxdet-a": 1.0, "maxdet-b": 2.0}
    assert normalized_sgm(groups, 0.0)["fast-baseline"] == 1.0
