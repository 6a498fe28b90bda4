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
