"""The problem generators: reproducible, and each set has the property it promises.

Force closure and holdability are checked with independent second-order-cone problems
(cvxpy + Clarabel, SOC constraints straight from eqs. (2)-(5)), singularity by solving
Q(V y) = I by least squares, never with the generators' own LMI test.
"""

from __future__ import annotations

import hashlib
import re

import cvxpy as cp
import numpy as np
import pytest

from gfobench.problems.contact import ContactModel
from gfobench.problems.generators import SETS, generate
from gfobench.problems.paper import EXPERIMENT_COORDS, example1, experiment
from gfobench.problems.problem import GraspProblem
from gfobench.problems.sampling import MU_RANGE, MU_TORSION_RANGE, rng_for
from gfobench.problems.trajectory import quintic, symmetric_targets, trajectory

FPC, PCWF, SFCE = ContactModel.FPC, ContactModel.PCWF, ContactModel.SFCE


def cone_constraints(p: GraspProblem, x: cp.Variable, s=0.0) -> list:
    """Closed friction cones (5), shrunk by s: mu_i (x_n - ||x_t||_s) >= s."""
    cons = []
    for m, o, mu, mt in zip(p.models, p.lmi.offsets, p.mu, p.mu_t, strict=True):
        if m is FPC:
            cons.append(x[o] >= s)
        elif m is PCWF:
            cons.append(cp.SOC(mu * x[o + 2] - s, x[o : o + 2]))
        else:
            cons.append(cp.SOC(mu * x[o + 2] - s,
                               cp.hstack([x[o], x[o + 1], mu / mt * x[o + 3]])))
    return cons


def soc_closure_margin(p: GraspProblem) -> float:
    x, s = cp.Variable(p.n), cp.Variable()
    prob = cp.Problem(cp.Maximize(s), [p.G @ x == 0, x[p.normal_index] <= 1,
                                       *cone_constraints(p, x, s)])
    prob.solve(solver=cp.CLARABEL)
    return float(s.value)


def soc_holdable(p: GraspProblem) -> str:
    """Status of: find x in the closed cones with G x = f_o."""
    x = cp.Variable(p.n)
    prob = cp.Problem(cp.Minimize(0), [p.G @ x == p.wrench, *cone_constraints(p, x)])
    prob.solve(solver=cp.CLARABEL)
    return prob.status


def identity_residual(p: GraspProblem) -> float:
    """min_y ||Q(V y) - I||_F: 0 iff the identity is an internal force (singular)."""
    Gt = np.stack([p.Q(p.V[:, j]) for j in range(p.V.shape[1])])
    A = Gt.reshape(len(Gt), -1).T
    y, *_ = np.linalg.lstsq(A, np.eye(p.n).ravel(), rcond=None)
    return float(np.linalg.norm(A @ y - np.eye(p.n).ravel()))


def dicts(problems):
    return [p.to_dict() for p in problems]


# -- reproducibility -----------------------------------------------------------------
@pytest.mark.parametrize("name", ["random", "singular", "infeasible"])
def test_same_seed_same_problems_different_seed_different(name):
    a = generate(name, 6, seed=11)
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(123)  # noqa: NPY002  (the global state must not matter)
    b = generate(name, 6, seed=11)
    np.random.set_state(state)  # noqa: NPY002
    assert dicts(a) == dicts(b)
    c = generate(name, 6, seed=12)
    assert all(x != y for x, y in zip(dicts(a), dicts(c), strict=True))
    assert dicts(generate(name, 3, seed=11)) == dicts(a[:3])  # count does not matter


def test_seeds_come_from_sha256_of_seed_set_and_index():
    digest = hashlib.sha256(b"0:random:0").digest()
    expected = np.random.default_rng(int.from_bytes(digest[:16], "little")).random(4)
    assert np.array_equal(rng_for(0, "random", 0).random(4), expected)
    # golden value (PCG64 is the same stream everywhere): a change means other problems
    assert rng_for(0, "random", 0).integers(2**31) == 278741043
    assert rng_for(0, "random", 1).random() != rng_for(0, "singular", 1).random()


def test_names_and_finger_counts():
    ps = generate("random", 10, seed=1)
    assert [p.k for p in ps] == [2, 3, 4, 5, 6] * 2
    assert all(re.fullmatch(rf"random-{p.k}f-{i:03d}", p.name) for i, p in enumerate(ps))
    assert [p.k for p in generate("singular", 4, seed=1)] == [3, 4, 5, 6]
    assert [p.name for p in generate("paper")] == ["example1", "experiment"]
    assert set(SETS) == {"paper", "random", "singular", "infeasible", "trajectory", "scaling",
                         "near-singular"}


# -- random --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def random_set():
    return generate("random", 25, seed=5) + generate("random", 2, seed=5, fingers=(30,))


def test_every_random_grasp_is_force_closure(random_set):
    for p in random_set:
        assert np.linalg.matrix_rank(p.G) == 6, p.name
        assert soc_closure_margin(p) > 1e-3, p.name


def test_random_grasps_draw_from_the_documented_ranges(random_set):
    models = set()
    for p in random_set:
        models |= set(p.models)
        if p.k == 2:
            assert p.models == (SFCE, SFCE)
        for c in p.contacts:
            if c.model is not FPC:
                assert MU_RANGE[0] <= c.mu <= MU_RANGE[1]
            if c.model is SFCE:
                assert MU_TORSION_RANGE[0] <= c.mu_torsion <= MU_TORSION_RANGE[1]
        assert p.balance_feasible and np.linalg.norm(p.wrench[:3]) > 0
    assert models == {FPC, PCWF, SFCE}
    assert {p.k for p in random_set} == {2, 3, 4, 5, 6, 30}


# -- singular ------------------------------------------------------------------------
def test_every_singular_grasp_is_flagged_singular_and_force_closure():
    for p in generate("singular", 16, seed=5):
        assert 3 <= p.k <= 6
        assert p.singular, p.name
        assert identity_residual(p) < 1e-9, p.name
        assert np.linalg.matrix_rank(p.G) == 6
        assert soc_closure_margin(p) > 1e-3, p.name
        # sphere grasps with sum n_i / mu_i = 0 (antipodal pairs included)
        mu = np.where(p.mu > 0, p.mu, 1.0)
        normals = np.stack([c.normal for c in p.contacts])
        np.testing.assert_allclose((normals / mu[:, None]).sum(axis=0), 0, atol=1e-9)


def test_random_grasps_are_rarely_singular_and_the_test_agrees(random_set):
    for p in random_set[:10]:
        assert p.singular == (identity_residual(p) < 1e-9)


# -- infeasible ----------------------------------------------------------------------
def test_every_infeasible_grasp_cannot_hold_its_wrench():
    ps = generate("infeasible", 20, seed=5)
    assert {p.k for p in ps} == {2, 3, 4, 5, 6}
    for p in ps:
        assert soc_holdable(p) in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE), p.name
    for p in generate("random", 5, seed=5):  # the same check says yes on holdable grasps
        assert soc_holdable(p) == cp.OPTIMAL


# -- trajectory ----------------------------------------------------------------------
def test_trajectory_starts_at_the_experiment_and_ends_at_symmetric_points():
    traj = trajectory()
    assert len(traj) == 8001 and traj.times[-1] == pytest.approx(8.0)
    np.testing.assert_allclose(traj.coords(0), EXPERIMENT_COORDS)
    end = traj.coords(len(traj) - 1)
    np.testing.assert_allclose(end[:, 0], 0.0)  # rolling along u = 0
    gaps = np.sort(end[:, 1] % (2 * np.pi))
    np.testing.assert_allclose(np.diff(np.r_[gaps, gaps[0] + 2 * np.pi]), 2 * np.pi / 3,
                               atol=1e-12)
    np.testing.assert_allclose(traj.object_position(0), 0)
    np.testing.assert_allclose(traj.object_position(-1), [0, 0, 0.1])
    np.testing.assert_allclose(traj.problem(0).G, experiment().G, atol=1e-15)
    assert traj.problem(-1).singular  # the symmetric grasp of Example 1's kind


def test_trajectory_targets_need_the_least_total_travel():
    v = np.array(EXPERIMENT_COORDS)[:, 1]
    target = symmetric_targets(v)
    best = np.abs(target - v).sum()
    order = np.argsort(v % (2 * np.pi))
    slot = np.empty(3, int)
    slot[order] = np.arange(3)
    for theta in np.linspace(-np.pi, np.pi, 20001):  # every rotation of the 3 points
        t = theta + 2 * np.pi * slot / 3
        travel = np.abs((t - v + np.pi) % (2 * np.pi) - np.pi).sum()
        assert best <= travel + 1e-9


def test_trajectory_profile_is_smooth_and_every_step_is_force_closure():
    traj = trajectory(rate=100.0)
    assert len(traj) == 801
    s = quintic(np.linspace(0, 1, 101))
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    dt = 1e-6
    assert quintic(dt) < 1e-15 and 1 - quintic(1 - dt) < 1e-15  # zero velocity at the ends
    v = np.array([traj.coords(i)[:, 1] for i in range(len(traj))])
    assert np.all(np.abs(np.diff(v, axis=0)) < 0.01)
    for step in range(0, len(traj), 100):
        p = traj.problem(step)
        assert p.name == f"trajectory-{step:05d}"
        np.testing.assert_allclose(p.wrench, experiment().wrench)
        assert soc_closure_margin(p) > 1e-3


def test_trajectory_set_samples_the_run_evenly():
    ps = generate("trajectory", 5)
    assert [p.name for p in ps] == [f"trajectory-{s:05d}" for s in (0, 2000, 4000, 6000, 8000)]
    assert generate("paper", 1)[0].name == example1().name


def test_scaling_set_has_force_closure_grasps_of_every_size():
    from gfobench.problems.closure import closure_margin
    from gfobench.problems.generators import SCALING_CONTACTS

    ps = generate("scaling", len(SCALING_CONTACTS), 0)
    assert [p.k for p in ps] == list(SCALING_CONTACTS)
    assert all(p.rank_G == 6 for p in ps)
    assert all(closure_margin(p) > 0 for p in ps[:4])


def test_near_singular_grasps_are_at_their_stated_distance():
    from gfobench.problems.near_singular import DISTANCES, TIME_TO_END, distance_of

    ps = generate("near-singular", 2, 0)
    assert len(ps) == 2 * len(DISTANCES) + len(TIME_TO_END)
    grasps = [p for p in ps if "trajectory" not in p.name]
    for p in grasps:
        kind, d = distance_of(p.name)
        assert kind == "d" and d in DISTANCES
        assert not p.singular  # the rank test passes: phase I runs
    mus = np.array([p.contacts[0].mu for p in ps[:len(DISTANCES)]])
    np.testing.assert_allclose(mus / mus[0], (1 + np.array(DISTANCES)) / (1 + DISTANCES[0]))
    assert all(p.contacts[1].mu == ps[0].contacts[1].mu for p in ps[:len(DISTANCES)])
    traj = [p for p in ps if "trajectory" in p.name]
    assert [distance_of(p.name) for p in traj] == [("dt", t) for t in TIME_TO_END]
    assert not traj[0].singular and traj[-1].singular  # 1 ms before the symmetric end


def test_closure_margin_is_the_lmi_of_its_definition():
    """The SOC(4) form of closure.py against max lambda_min(Q(x)) as a PSD-cone LMI, on
    force-closure, singular, infeasible and fuzz grasps (FPC, PCWF, SFCE, mixed)."""
    from gfobench.problems.closure import closure_margin
    from gfobench.problems.fuzz import fuzz_grasps
    from oracles.closure_lmi import lmi_closure_margin

    ps = (generate("random", 6, seed=4) + generate("singular", 3, seed=4)
          + generate("infeasible", 3, seed=4) + [p for _, p in fuzz_grasps(24, seed=8)])
    margins = [(closure_margin(p), lmi_closure_margin(p)) for p in ps]
    assert sum(m > 1e-3 for m, _ in margins) >= 9  # the test sees force-closure grasps
    assert sum(m < 1e-6 for m, _ in margins) >= 3  # ... and grasps that are not
    for p, (m, ref) in zip(ps, margins, strict=True):
        assert m == pytest.approx(ref, abs=1e-6 * max(1.0, float(np.max(p.mu)))), p.name
