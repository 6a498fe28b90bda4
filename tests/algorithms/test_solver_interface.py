"""The Solver harness: off-line data built once per contact-model list, bounded cache."""

from gfobench import algorithms
from gfobench.problems.generators import generate
from gfobench.problems.paper import example1, experiment


def test_offline_data_is_shared_by_grasps_with_the_same_contact_models():
    solver = algorithms.get("socp-clarabel")
    a, b = example1(), experiment()  # both 3 x PCWF with mu = 0.5: one model_key
    assert a.model_key == b.model_key
    assert solver.setup(a) is solver.setup(b)
    r1, r2 = solver.solve(a), solver.solve(b)
    assert r1.status == r2.status == "optimal"


def test_offline_cache_keeps_at_most_its_size():
    solver = algorithms.get("qp-proxsuite")
    solver.offline_cache_size = 3
    problems = generate("random", 6, seed=3, fingers=(3,))
    assert len({p.model_key for p in problems}) == 6  # random mu: all different
    first = solver.setup(problems[0])
    for p in problems[1:]:
        solver.setup(p)
    assert len(solver.__dict__["_offline_cache"]) == 3
    assert solver.setup(problems[0]) is not first  # evicted, rebuilt
