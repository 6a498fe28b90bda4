"""Singular and infeasible grasps: statuses, never exceptions or NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfobench import algorithms
from gfobench.problems.generators import generate
from gfobench.problems.paper import example1


@pytest.fixture(scope="module")
def singular():
    return [example1()] + generate("singular", 20, seed=7)


@pytest.fixture(scope="module")
def infeasible():
    return generate("infeasible", 12, seed=7)


def test_htl_phase1_says_singular_and_liu_li_solves_every_singular_grasp(singular):
    phase1, liu, ref = (algorithms.get(a) for a in ("htl-phase1", "liu-li", "cvxpy-clarabel"))
    for p in singular:
        assert phase1.solve(p).status == "singular", p.name
        r = liu.solve(p)
        assert r.status == "optimal", (p.name, r.message)
        assert "gradient" in r.message  # the initial point came from Algorithm 1
        assert p.min_eig(r.x) > 0
        np.testing.assert_allclose(p.G @ r.x, p.wrench, atol=1e-8)
        c = ref.solve(p, tol=1e-10)
        assert r.objective == pytest.approx(c.objective, rel=1e-6, abs=1e-6), p.name


@pytest.mark.parametrize("algorithm", algorithms.available())
def test_every_algorithm_says_infeasible_on_the_infeasible_set(algorithm, infeasible):
    solver = algorithms.get(algorithm)
    for p in infeasible:
        r = solver.solve(p)
        assert r.status == "infeasible", (p.name, r.status, r.message)
        assert r.x is None or np.all(np.isfinite(r.x))
        assert not math.isnan(r.objective)


def test_singular_configuration_means_identity_is_an_internal_force(singular):
    from gfobench.problems.grasp import singular_direction

    for p in singular:
        y_I = singular_direction(p.lmi, p.V)
        assert y_I is not None, p.name
        np.testing.assert_allclose(p.Q(p.V @ y_I), np.eye(p.n), atol=1e-8)
        np.testing.assert_allclose(p.G @ (p.V @ y_I), 0.0, atol=1e-10)


def test_gradient_method_from_zero_reaches_a_feasible_point_on_singular_grasps(singular):
    """Algorithm 1 from y(0) = 0 with the Polyak step (the paper's own start)."""
    solved = 0
    for p in singular:
        r = algorithms.get("gradient").solve(p, max_iter=5000)
        assert r.status in ("feasible", "max_iter"), (p.name, r.status)
        if r.status == "feasible":
            solved += 1
            assert p.min_eig(r.x) > 0
    assert solved >= len(singular) // 2
