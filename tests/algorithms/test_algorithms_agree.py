"""Every max-det algorithm reaches the same optimum as an independent reference.

The reference for our algorithms is cvxpy/Clarabel (its own formulation, tight tolerances);
the reference for cvxpy-clarabel is liu-li.  phi must agree to 1e-6 relative and the forces
to 1e-5 relative (cvxpy at its own accuracy).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfobench import algorithms
from gfobench.problems.generators import generate
from gfobench.problems.paper import paper_set

N_PER_FINGERS = 40  # 2..6 fingers -> 200 grasps


@pytest.fixture(scope="module")
def grasps():
    probs = list(paper_set())
    for k in range(2, 7):
        probs += generate("random", N_PER_FINGERS, seed=2026, fingers=(k,))
    return probs


@pytest.fixture(scope="module")
def clarabel(grasps):
    solver = algorithms.get("cvxpy-clarabel")
    return [solver.solve(p, tol=1e-10) for p in grasps]


def _x_close(x, ref, rtol):
    return np.linalg.norm(x - ref) <= rtol * max(1.0, np.linalg.norm(ref))


def test_the_set_covers_every_contact_model_and_finger_count(grasps):
    models = {m.value for p in grasps for m in p.models}
    assert models == {"FPC", "PCWF", "SFCE"}
    assert {p.k for p in grasps} >= {2, 3, 4, 5, 6}
    assert len(grasps) >= 200


@pytest.mark.parametrize("algorithm", ["liu-li", "htl", "bhm", "bhm-liqin"])
def test_maxdet_algorithm_agrees_with_clarabel(algorithm, grasps, clarabel):
    solver = algorithms.get(algorithm)
    bad = []
    for p, ref in zip(grasps, clarabel, strict=True):
        assert ref.status == "optimal", p.name
        r = solver.solve(p)
        if algorithm == "htl" and p.singular:
            assert r.status == "singular", p.name
            continue
        ok = (r.status == "optimal" and math.isfinite(r.objective)
              and abs(r.objective - ref.objective) <= 1e-6 * max(1.0, abs(ref.objective))
              and _x_close(r.x, ref.x, 1e-5))
        if not ok:
            bad.append((p.name, r.status, r.objective, ref.objective, r.message))
    assert not bad, bad[:5]


def test_clarabel_agrees_with_liu_li(grasps, clarabel):
    liu = algorithms.get("liu-li")
    for p, ref in zip(grasps, clarabel, strict=True):
        r = liu.solve(p)
        # Clarabel's x violates G x = f_o by ~1e-8, which can lower its phi by as much
        assert r.objective <= ref.objective + 1e-7 * max(1.0, abs(ref.objective)), p.name
        assert abs(r.objective - ref.objective) <= 1e-6 * max(1.0, abs(r.objective)), p.name
