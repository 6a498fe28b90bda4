"""maxdet-kkt against the reference optimum, the paper's numbers, its certificates and units."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gfobench
from gfobench.algorithms.maxdet_kkt import MaxDetKKT
from gfobench.certificate import check_certificate
from gfobench.problems.contact import Contact
from gfobench.problems.generators import generate
from gfobench.problems.paper import example1, experiment
from gfobench.problems.problem import GraspProblem
from gfobench.reliability.reference import reference_optimum
from gfobench.reliability.verify import verify
from oracles.numpy_nullspace import logdet_derivs
from oracles.units import rescaled

TOL = 1e-9


def kkt_residual(p: GraspProblem, x: np.ndarray) -> float:
    """|V^T (e0 - grad log det Q(x))|: zero at the optimum, whatever the reference says."""
    g, _, _ = logdet_derivs(p.lmi, x)
    return float(np.linalg.norm(p.V.T @ (p.weights + g)))


def assert_optimal(p: GraspProblem, r, ref=None) -> None:
    assert r.status == "optimal", (p.name, r.message)
    assert p.min_eig(r.x) > 0
    np.testing.assert_allclose(p.G @ r.x, p.wrench, atol=1e-9 * max(1.0, np.abs(p.wrench).max()))
    assert kkt_residual(p, r.x) < 1e-5 * max(1.0, np.abs(p.weights).max()), p.name
    ref = reference_optimum(p) if ref is None else ref
    v = verify(p, r, ref, tol=TOL)
    assert v.verified, (p.name, r.message, v)


@pytest.fixture(scope="module")
def solver():
    return MaxDetKKT()


def test_example1_reproduces_the_derived_optimum(solver):
    r = solver.solve(example1())
    assert r.status == "optimal"
    xs = r.x.reshape(3, 3)
    np.testing.assert_allclose(xs[:, 2], 7.909, atol=5e-4)  # derived, not printed
    np.testing.assert_allclose(xs[:, 0], -10 / 3, atol=1e-9)  # along t1 (world z)
    np.testing.assert_allclose(xs[:, 1], 0.0, atol=1e-9)
    assert r.objective == pytest.approx(15.072286, abs=1e-6)
    assert_optimal(example1(), r)


def test_experiment_grasp(solver):
    p = experiment()
    r = solver.solve(p)
    assert_optimal(p, r)
    assert r.iterations <= 10


@pytest.mark.parametrize("set_name, count", [("random", 30), ("singular", 20),
                                             ("trajectory", 12)])
def test_agrees_with_the_reference_optimum(solver, set_name, count):
    for p in generate(set_name, count, seed=3):
        assert_optimal(p, solver.solve(p))


def test_solves_the_singular_grasps_where_htl_phase1_fails(solver):
    for p in [example1()] + generate("singular", 8, seed=4):
        assert gfobench.solve(p, "htl").status == "singular"
        assert_optimal(p, solver.solve(p))


def test_zero_wrench_optimum_has_e0_x_equal_to_n(solver):
    """With f_o = 0 the optimum comes from e0 alone, and e0.x* = n (KKT: e0.x = n - nu.f_o)."""
    for q in generate("random", 6, seed=5):
        p = GraspProblem(q.contacts, np.zeros(6), None, q.name)
        r = solver.solve(p)
        assert_optimal(p, r)
        assert p.weights @ r.x == pytest.approx(p.n, rel=1e-8)


# -- infeasibility -----------------------------------------------------------------------
def cone_points(p: GraspProblem, rng: np.random.Generator, count: int) -> np.ndarray:
    """Points of the closed cones, many on the boundary."""
    X = np.zeros((count, p.n))
    for m, o, mu, mut in zip(p.models, p.lmi.offsets, p.mu, p.mu_t, strict=True):
        xn = rng.uniform(0, 1, count)
        X[:, o + m.normal_slot] = xn
        if m.size > 1:
            u = rng.normal(size=(count, m.size - 1))
            u *= (rng.uniform(0, 1, count) ** 0.2 / np.linalg.norm(u, axis=1))[:, None]
            X[:, o] = mu * xn * u[:, 0]
            X[:, o + 1] = mu * xn * u[:, 1]
            if m.size == 4:
                X[:, o + 3] = mut * xn * u[:, 2]
    return X


def breaking_perturbation(p: GraspProblem, w: np.ndarray, rng) -> np.ndarray:
    """w + d with (G^T (w + d)).x < 0 for a point x of one contact's cone: not in K*."""
    i = int(rng.integers(p.k))
    x = np.zeros(p.n)
    x[cone_points(p, rng, 1)[0] != 0] = 0.0
    o, m = p.lmi.offsets[i], p.models[i]
    x[o : o + m.size] = cone_points(p, rng, 1)[0][o : o + m.size]
    f = p.G @ x  # the wrench of that contact force
    return w - (2 * (w @ f) + 1e-3 * np.linalg.norm(w) * np.linalg.norm(f)) * f / (f @ f)


@pytest.mark.parametrize("seed", [1, 7])
def test_every_infeasible_grasp_is_certified(solver, seed):
    rng = np.random.default_rng(seed)
    for p in generate("infeasible", 20, seed=seed):
        r = solver.solve(p)
        assert r.status == "infeasible", (p.name, r.message)
        w = r.certificate
        assert w is not None and check_certificate(p, w), p.name
        assert reference_optimum(p) is None  # the conic solver agrees
        # the Farkas property itself: (G^T w).x >= 0 on the cones, w.f_o < 0
        X = cone_points(p, rng, 2000)
        bound = np.abs(X) @ (np.abs(p.G.T) @ np.abs(w))  # |x|.|G^T w| before cancellation
        assert np.all(X @ (p.G.T @ w) >= -1e-9 * bound - 1e-14 * np.abs(X).sum(axis=1))
        assert w @ p.wrench < 0
        assert not check_certificate(p, -w)
        for _ in range(5):
            assert not check_certificate(p, breaking_perturbation(p, w, rng)), p.name


def test_no_certificate_exists_for_a_feasible_grasp():
    rng = np.random.default_rng(2)
    for p in generate("random", 10, seed=2):
        assert not any(check_certificate(p, w) for w in rng.normal(size=(300, 6)))


def antipodal(model: str, wrench) -> GraspProblem:
    """Two contacts on a diameter: rank G = 5 (PCWF, no torque about the axis)."""
    cs = tuple(Contact.create([0.05 * s, 0, 0], [-s, 0, 0], model, 0.6,
                              0.01 if model == "SFCE" else None) for s in (1, -1))
    return GraspProblem(cs, np.asarray(wrench, float))


def test_rank_deficient_grasp_map(solver):
    p = antipodal("PCWF", [0, 0, -3.0, 0, 0.05, 0])  # gravity across the axis
    assert p.rank_G == 5
    assert_optimal(p, solver.solve(p))
    sphere = [np.array(v) / np.linalg.norm(v) for v in
              ([1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1])]  # 4 FPC: rank 3
    q = GraspProblem(tuple(Contact.create(-0.04 * n, n, "FPC") for n in sphere),
                     np.array([0.5, -1.0, 2.0, 0, 0, 0]))
    assert q.rank_G == 3
    assert_optimal(q, solver.solve(q))


def test_wrench_outside_range_of_g_is_certified_by_null_g_transpose(solver):
    p = antipodal("PCWF", [0, 0, -3.0, 0.02, 0.05, 0])  # a torque about the axis
    r = solver.solve(p)
    assert r.status == "infeasible" and "range(G)" in r.message
    assert check_certificate(p, r.certificate)
    np.testing.assert_allclose(p.G.T @ r.certificate, 0.0, atol=1e-12)
    assert r.certificate @ p.wrench < 0
    # the kernel writes every info slot on that early return too (a NaN-filled info, as
    # an np.empty one may be, comes back finite: its message reads them)
    from gfobench.kernels import kkt, units

    fl, info = p.flat, np.full(kkt.INFO_SIZE, np.nan)
    units.solve(p.G, p.wrench, p.weights, p.positions, fl.model, fl.mu, fl.c, fl.off,
                fl.tau, np.zeros(p.n), 1e-9, 100, np.empty((0, p.n)), np.empty(6),
                np.empty(6), info, np.inf)
    assert info[kkt.I_STATUS] == kkt.INFEASIBLE_RANGE and np.isfinite(info).all()


# -- units -------------------------------------------------------------------------------
def unit_problems():
    sfce = next(p for p in generate("random", 10, seed=6) if any(m.size == 4 for m in p.models))
    return [example1(), sfce, generate("singular", 1, seed=6)[0]]


@pytest.mark.parametrize("s", [1e-3, 0.1, 1.0, 1e2])
@pytest.mark.parametrize("w", [1e-9, 1e-3, 1.0, 1e6])
def test_forces_scale_with_the_units(solver, s, w):
    for p in unit_problems():
        r0 = solver.solve(p)
        q = rescaled(p, s, w)
        r = solver.solve(q)
        assert r.status == "optimal", (p.name, s, w, r.message)
        expect = r0.x * w
        for o, m in zip(p.lmi.offsets, p.models, strict=True):
            if m.size == 4:
                expect[o + 3] *= s
        np.testing.assert_allclose(r.x, expect, rtol=1e-6, atol=1e-6 * np.abs(expect).max())
        assert r.objective == pytest.approx(r0.objective - p.n * math.log(w), abs=1e-6)


@pytest.mark.parametrize("w", [1e-9, 1e6])
def test_optimal_at_any_wrench_magnitude_with_fixed_weights(solver, w):
    """e0 kept at 1 (not converted): another problem, still solved to its own optimum."""
    for p in unit_problems():
        q = GraspProblem(p.contacts, p.wrench * w, None, p.name)
        assert_optimal(q, solver.solve(q))


# -- warm start, options, statuses -----------------------------------------------------------
def test_warm_start_reduces_iterations(solver):
    steps = generate("trajectory", 41)
    cold = warm = 0
    x = None
    for p in steps:
        rc, rw = solver.solve(p), solver.solve(p, start=x)
        assert rw.status == "optimal"
        assert rw.objective == pytest.approx(rc.objective, abs=1e-8)
        if x is not None:
            assert "warm start" in rw.message
            cold, warm = cold + rc.iterations, warm + rw.iterations
        x = rw.x
    assert warm < 0.6 * cold


def test_start_outside_the_cones_is_ignored(solver):
    p = experiment()
    r0 = solver.solve(p)
    r = solver.solve(p, start=-r0.x)
    assert "start ignored" in r.message
    np.testing.assert_allclose(r.x, r0.x, rtol=1e-12, atol=1e-12)


def test_record_gives_the_history():
    p = experiment()
    r = MaxDetKKT(record=True).solve(p)
    assert len(r.history) == r.iterations + 1
    phis = [h.objective for h in r.history]
    assert phis[-1] == pytest.approx(r.objective)
    assert all(h.min_eig > 0 for h in r.history)
    assert not MaxDetKKT().solve(p).history


def test_unknown_option_is_an_error():
    with pytest.raises(gfobench.InvalidOption, match="recrod"):
        gfobench.solve(experiment(), "maxdet-kkt", recrod=True)


def test_max_iter_without_certificate(solver):
    p = next(q for q in generate("random", 20, seed=1) if solver.solve(q).iterations > 8)
    r = solver.solve(p, max_iter=2)
    assert r.status == "max_iter" and r.certificate is None and "2 steps" in r.message


def test_weights_outside_the_dual_cone_are_solved_by_the_dual_phase_one(solver):
    p = experiment()
    e0 = p.weights.copy()
    e0[0] = 10.0  # |e0_t| > e0_n / mu: nu = 0 is no dual-feasible start
    q = GraspProblem(p.contacts, p.wrench, e0)
    r = solver.solve(q)
    assert_optimal(q, r)  # against Clarabel's optimum (reference_optimum)


# -- any grasp ---------------------------------------------------------------------------
unit = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 0.1)
contact = st.builds(
    lambda p, n, m, mu, mut: Contact.create(p, n, m, mu, mut if m == "SFCE" else None),
    st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3), unit,
    st.sampled_from(["FPC", "PCWF", "SFCE"]), st.floats(0.1, 1.5), st.floats(0.002, 0.05))
grasp = st.builds(lambda cs, w: GraspProblem(tuple(cs), w),
                  st.lists(contact, min_size=1, max_size=6),
                  st.lists(st.floats(-20, 20), min_size=6, max_size=6))


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(grasp)
def test_any_grasp_is_solved_or_certified_or_left_open(problem):
    """optimal: verified; infeasible: a checked certificate; never an exception."""
    r = MaxDetKKT().solve(problem)
    assert r.status in ("optimal", "infeasible", "max_iter", "failed"), r.message
    ref = reference_optimum(problem)
    if r.status == "optimal":
        assert verify(problem, r, ref, tol=TOL).verified, r.message
    elif r.status == "infeasible":
        assert check_certificate(problem, r.certificate) and ref is None
    else:  # only where the open cones miss G x = f_o but no strict certificate exists
        assert ref is None, (r.status, r.message)


def test_every_scaling_grasp_reaches_the_reference_optimum():
    from gfobench.problems.generators import SCALING_CONTACTS

    for p in generate("scaling", len(SCALING_CONTACTS), 3):
        r = gfobench.solve(p, "maxdet-kkt", tol=1e-9)
        v = verify(p, r, reference_optimum(p), tol=1e-9)
        assert r.status == "optimal" and v.verified, (p.name, r.message)


def test_a_pickled_problem_solves_through_the_compiled_signature_it_had():
    """A problem pickled after a solve (its Flat kept in it, as a worker process receives
    it) unpickles with read-only Flat arrays: the same numba types, so no new compile of
    solve_packed (tens of seconds inside a timed solve), and the same forces."""
    import pickle

    from gfobench.kernels.control import solve_packed

    p = generate("random", 1, 5, fingers=(4,))[0]
    want = gfobench.solve(p)
    q = pickle.loads(pickle.dumps(p))
    assert "flat" in q.__dict__
    assert not any(a.flags.writeable for a in vars(q.flat).values())
    signatures = len(solve_packed.signatures)
    got = gfobench.solve(q)
    assert len(solve_packed.signatures) == signatures
    np.testing.assert_array_equal(got.x, want.x)
