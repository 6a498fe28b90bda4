"""The control-loop API: GraspController (compiled step for maxdet-kkt, named errors, warm
starts, reset) and solve_batch, against Solver.solve and the reference optimum."""

from __future__ import annotations

import numpy as np
import pytest

import gfobench
from gfobench import GraspController, InvalidProblem, solve_batch
from gfobench.kernels import grasp as kgrasp
from gfobench.problems.fuzz import fuzz_grasps
from gfobench.problems.generators import generate
from gfobench.problems.trajectory import Trajectory, trajectory

SIX = np.array([(0.0, v) for v in np.linspace(-2.9, 2.6, 6)])


@pytest.mark.parametrize("start", [None, SIX])
def test_controller_steps_agree_with_the_reference_along_the_trajectory(start):
    traj = trajectory() if start is None else Trajectory(start=start, mass=1.2)
    hand = GraspController(["PCWF"] * traj.start.shape[0], 0.5)
    assert hand.fast
    for step in range(0, 8001, 400):
        P, N, T = traj.contact_arrays(step)
        out = hand.step(P, N, traj.wrench, T)
        p = traj.problem(step)
        ref = gfobench.reference_optimum(p)
        assert out.status == "optimal", out.message
        assert out.objective - ref.phi <= 1e-5 * max(1.0, abs(ref.phi))
        np.testing.assert_allclose(out.forces, p.forces_world(out.x), atol=1e-12)
        assert gfobench.verify(p, out.result, ref, tol=1e-6).verified


def test_controller_warm_start_and_reset():
    traj = trajectory()
    hand = GraspController(["PCWF"] * 3, 0.5)
    P, N, T = traj.contact_arrays(100)
    cold = hand.step(P, N, traj.wrench, T)
    warm = hand.step(*traj.contact_arrays(101)[:2], traj.wrench, traj.contact_arrays(101)[2])
    assert warm.iterations < cold.iterations
    hand.reset()
    again = hand.step(P, N, traj.wrench, T)
    assert again.iterations == cold.iterations


def test_controller_names_the_contact_and_field_of_bad_input():
    traj = trajectory()
    hand = GraspController(["PCWF"] * 3, 0.5)
    P, N, T = traj.contact_arrays(0)
    N[1] = 0.0
    with pytest.raises(InvalidProblem, match="contact 1: normal"):
        hand.step(P, N, traj.wrench, T)
    P[2, 0] = np.nan
    with pytest.raises(InvalidProblem, match="contact 2: position"):
        hand.step(P, traj.contact_arrays(0)[1], traj.wrench, T)
    with pytest.raises(InvalidProblem, match="3 x 3"):
        hand.step(P[:2], N[:2], traj.wrench)
    with pytest.raises(InvalidProblem, match="wrench"):
        hand.step(*traj.contact_arrays(0)[:2], [0, 0, np.inf, 0, 0, 0])
    with pytest.raises(InvalidProblem, match="mu_torsion"):
        GraspController(["SFCE"], 0.5)


def test_controller_with_another_algorithm_uses_the_generic_path():
    traj = trajectory()
    hand = GraspController(["PCWF"] * 3, 0.5, algorithm="htl")
    assert not hand.fast
    out = hand.step(*traj.contact_arrays(10)[:2], traj.wrench, traj.contact_arrays(10)[2])
    fast = GraspController(["PCWF"] * 3, 0.5).step(*traj.contact_arrays(10)[:2],
                                                     traj.wrench, traj.contact_arrays(10)[2])
    np.testing.assert_allclose(out.forces, fast.forces, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("with_tangents", [True, False])
def test_the_generic_path_solves_the_validated_problem_of_each_step(with_tangents):
    """The generic path builds each step's problem from the kernel's grasp data
    (GraspProblem.moved); it must be the problem a file or GraspController.problem gives:
    the same G and frames, the same forces from a cold solve, SFCE and FPC contacts too."""
    rng = np.random.default_rng(3)
    models, mu_t = ["PCWF", "SFCE", "FPC", "PCWF"], [None, 0.01, None, None]
    hand = GraspController(models, [0.5, 0.8, 0.0, 0.3], mu_t, algorithm="liu-li")
    solver = gfobench.algorithms.get("liu-li")
    solved = 0
    for _ in range(8):
        P = rng.normal(size=(4, 3)) * 0.05
        N = -P / np.linalg.norm(P, axis=1)[:, None]  # inward, towards the center
        T = rng.normal(size=(4, 3)) if with_tangents else None
        f = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
        hand.reset()
        out = hand.step(P, N, f, T)
        p = hand.problem(P, N, f, T)  # validated as a problem file is
        G, frames, bad = np.empty((6, p.n)), np.empty((4, 3, 3)), np.zeros(1, np.int64)
        code = kgrasp.grasp_map(P, N, np.full((4, 3), np.nan) if T is None else T,
                                hand._model, hand._off, G, frames, bad)
        assert code == kgrasp.OK  # the same grasp data to round-off
        np.testing.assert_allclose(G, p.G, rtol=0, atol=1e-13)
        np.testing.assert_allclose(frames, p.frames, rtol=0, atol=1e-13)
        moved = hand._like.moved(P.copy(), frames, G, f, T is not None)
        for a, b in zip(moved.contacts, p.contacts, strict=True):  # what a file would say
            assert a.model == b.model and a.mu == b.mu and a.mu_torsion == b.mu_torsion
            np.testing.assert_array_equal(a.position, b.position)
            np.testing.assert_allclose(a.normal, b.normal, rtol=0, atol=1e-15)
        ref = solver.solve(p, tol=hand.tol)  # the controller's tolerance
        assert out.status == ref.status, (out.message, ref.message)
        if ref.status == "optimal":
            solved += 1
            np.testing.assert_allclose(out.x, ref.x, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(out.forces, p.forces_world(ref.x), rtol=1e-9, atol=1e-9)
    assert solved >= 2


def test_solve_batch_equals_one_solve_per_grasp():
    ps = generate("random", 25, 5) + generate("singular", 5, 5) + generate("infeasible", 5, 5)
    b = solve_batch(ps)
    assert len(b) == len(ps)
    for i, p in enumerate(ps):
        r = gfobench.solve(p, "maxdet-kkt", tol=1e-6)
        assert b.status[i] == r.status
        if r.x is not None:
            np.testing.assert_allclose(b.x[i, :p.n], r.x, rtol=1e-9, atol=1e-9)
            assert np.isnan(b.x[i, p.n:]).all()
        else:
            assert np.isnan(b.x[i]).all() and b.objective[i] == np.inf
    other = solve_batch(ps[:4], algorithm="liu-li")
    assert list(other.status) == ["optimal"] * 4


def test_solve_batch_from_stacked_arrays_and_on_every_core():
    traj = trajectory()
    arr = [traj.contact_arrays(s) for s in range(0, 8001, 100)]
    P, N, T = (np.stack([a[j] for a in arr]) for j in range(3))
    F = np.tile(traj.wrench, (len(arr), 1))
    serial = solve_batch(template=traj.problem(0), positions=P, normals=N, wrenches=F,
                         tangents=T)
    par = solve_batch(template=traj.problem(0), positions=P, normals=N, wrenches=F,
                      tangents=T, parallel=True)
    np.testing.assert_array_equal(serial.x, par.x)
    assert (serial.status == "optimal").all()
    p = traj.problem(4000)
    assert serial.objective[40] == pytest.approx(gfobench.reference_optimum(p).phi, abs=1e-5)
    with pytest.raises(InvalidProblem, match="template"):
        solve_batch(positions=P, normals=N, wrenches=F)
    # read-only and Fortran-ordered arrays: the same forces, no new compiled signature
    from gfobench.kernels.control import solve_many

    signatures = len(solve_many.signatures)
    frozen = [a.copy() for a in (P, N, F, T)]
    for a in frozen:
        a.setflags(write=False)
    for args in (frozen, [np.asfortranarray(a) for a in (P, N, F, T)]):
        got = solve_batch(template=traj.problem(0), positions=args[0], normals=args[1],
                          wrenches=args[2], tangents=args[3])
        np.testing.assert_array_equal(got.x, serial.x)
    assert len(solve_many.signatures) == signatures


# -- the harness's claim check on the compiled paths ------------------------------------------
def test_the_claim_measure_is_what_numpy_measures():
    """kernels.claims.measure (harness, controller, batch) against dense numpy: phi,
    lambda_min of the full Q(x), the relative balance and max |diag Q(x)|."""
    from gfobench.algorithms.claims import FLOOR_W, measures

    rng = np.random.default_rng(5)
    fuzzed = [p for _, p in fuzz_grasps(33, seed=4)]  # all models, 1 mm to 10 m
    assert any(m.value == "SFCE" for p in fuzzed for m in p.models)
    for p in [*generate("random", 12, seed=9), *fuzzed]:
        L = float(np.max(np.linalg.norm(p.positions, axis=1)))
        rows = np.array([1, 1, 1, 1 / L, 1 / L, 1 / L])
        cols = np.ones(p.n)
        cols[p.torsion_index] = L
        for x in (rng.normal(size=p.n), np.abs(rng.normal(size=p.n)) * 3.0, p.x0):
            phi, lam, bal, scale = measures(p, x)
            Q = p.lmi.full(x)
            eig = np.linalg.eigvalsh(Q)
            assert lam == pytest.approx(eig[0], rel=1e-10, abs=1e-12)
            assert scale == pytest.approx(np.abs(np.diag(Q)).max(), rel=1e-12)
            want_phi = p.weights @ x - np.log(eig).sum() if eig[0] > 0 else np.inf
            assert phi == pytest.approx(want_phi, rel=1e-10)
            r = np.linalg.norm(rows * (p.G @ x - p.wrench))
            s = (np.linalg.norm(rows * p.wrench) + FLOOR_W
                 * np.linalg.norm(rows[:, None] * p.G * cols) * np.linalg.norm(x / cols))
            assert bal == pytest.approx(r / s if s > 0 else 0.0, rel=1e-10)  # 0/0: x = f_o = 0


def test_controller_fast_path_downgrades_a_refuted_claim(monkeypatch):
    traj = trajectory()
    hand = GraspController(["PCWF"] * 3, 0.5)
    P, N, T = traj.contact_arrays(10)
    assert hand.step(P, N, traj.wrench, T).status == "optimal"
    seen = []

    def refute(problem, x, strict, values, *, maxdet, tol):
        seen.append((values[1], values[2], values[4], maxdet, tol))
        return "refuted for the test"

    import gfobench.algorithms.maxdet_kkt as mk
    import gfobench.realtime.controller as ctl

    monkeypatch.setattr(mk, "HOLDS", -1.0)  # no compiled verdict settles the claim
    real = ctl.step_packed  # (the step's inline common case included: its holds)
    monkeypatch.setattr(ctl, "step_packed", lambda *a: real(*a)[:3] + (False,))
    monkeypatch.setattr(mk, "refuted", refute)
    out = hand.step(P, N, traj.wrench, T)
    assert out.status == "failed" and "refuted for the test" in out.message
    assert out.x is None and hand.x_prev is None
    lam, bal, bound, maxdet, tol = seen[0]
    # the measured values of a right answer reach the check, with the multipliers' bound
    assert lam > 0 and bal < 1e-10 and 0 <= bound < 1e-6 and maxdet and tol == 1e-6


def test_batch_and_harness_judge_claims_alike():
    from gfobench.algorithms.claims import refuted_by, strict_claims_hold

    lam = np.array([1.0, 1e-13, 2e-12, 1.0, -1.0, 0.0])
    bal = np.array([0.0, 0.0, 0.0, 2e-7, 0.0, 0.0])
    scale = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    want = [refuted_by(a, b, True, c) is None for a, b, c in zip(lam, bal, scale, strict=True)]
    assert strict_claims_hold(lam, bal, scale).tolist() == want == [True, False, True, False,
                                                                   False, False]


def test_batch_downgrades_a_refuted_claim(monkeypatch):
    import gfobench.realtime.batch as bt

    problems = generate("random", 4, seed=2, fingers=(3,))
    assert set(solve_batch(problems).status) == {"optimal"}

    def refute_all(status, CHK, X, INFO, tol, problem):
        status[status == "optimal"] = "failed"

    monkeypatch.setattr(bt, "_judge", refute_all)
    out = solve_batch(problems)
    assert set(out.status) == {"failed"} and np.isnan(out.x).all()


def test_packed_step_equals_control_step_and_its_views_tile_the_buffers():
    """step_packed (the controller's call) gives control_step's outputs bit for bit on the
    arrays of the step's GraspProblem (problem.flat, weights: not the controller's views), the
    controller's step reaches the reference optimum, and step_views cuts FB and IB into
    disjoint views that cover them exactly."""
    from gfobench.kernels import kkt
    from gfobench.kernels.claims import CHECK_SIZE, HOLDS, I_PHI, I_VERDICT
    from gfobench.kernels.control import control_step, step_buffers, step_packed, step_views

    models = ["SFCE", "FPC", "PCWF", "SFCE"]
    hand = GraspController(models, [0.4, 0.6, 0.5, 0.7], mu_torsion=[0.02, None, None, 0.01])
    k, n = hand.k, hand.n
    fb, ib = step_buffers(k, n, 2)
    views = step_views(fb, ib, k, n)
    for buf in (fb, ib):
        mine = [v for v in views if np.shares_memory(v, buf)]
        assert sum(v.size for v in mine) == buf.size
        for i, a in enumerate(mine):
            assert all(not np.shares_memory(a, b) for b in mine[i + 1:])
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(20):
        P = rng.normal(size=(k, 3)) * 0.05
        N = -P / np.linalg.norm(P, axis=1, keepdims=True) + 0.1 * rng.normal(size=(k, 3))
        T = np.full((k, 3), np.nan)
        f = rng.normal(size=6)
        x1, x2 = np.zeros(n), np.zeros(n)
        F1, F2 = np.empty((k, 4)), np.empty((k, 4))
        fb2, ib2 = hand._fb.copy(), hand._ib.copy()
        c1, it1, phi1, holds1 = step_packed(P, N, T, f, x1, 1e-6, 100, np.inf, fb2, ib2, F1)
        info, chk = step_views(fb2, ib2, k, n)[7:9]
        p = hand.problem(P, N, f)
        fl = p.flat
        G, frames, bad = np.empty((6, n)), np.empty((k, 3, 3)), np.zeros(1, np.int64)
        nu, w, info2, chk2 = (np.empty(6), np.empty(6), np.zeros(kkt.INFO_SIZE),
                              np.empty(CHECK_SIZE))
        c2 = control_step(P, N, T, f, p.weights, fl.model, fl.mu, fl.c, fl.off, fl.tau, x2,
                          1e-6, 100, np.inf, G, frames, bad, np.empty((0, n)), nu, w, info2,
                          chk2, F2)
        assert c1 == c2
        np.testing.assert_array_equal(x1, x2)
        np.testing.assert_array_equal(info, info2)
        np.testing.assert_array_equal(chk, chk2)
        assert it1 == info2[kkt.I_ITER]
        assert phi1 == chk2[I_PHI] or (np.isnan(phi1) and np.isnan(chk2[I_PHI]))
        assert holds1 == (c2 == 0 and info2[kkt.I_STATUS] == kkt.OPTIMAL
                          and chk2[I_VERDICT] == HOLDS)
        hand.reset()
        out = hand.step(P, N, f)
        seen.add(str(out.status))
        if info[kkt.I_STATUS] == kkt.OPTIMAL:
            np.testing.assert_array_equal(F1, F2)
            ref = gfobench.reference_optimum(p)  # Clarabel, independent
            assert out.status == "optimal"
            assert out.objective == pytest.approx(ref.phi, abs=1e-5 * max(1.0, abs(ref.phi)))
    assert seen == {"optimal", "infeasible"}


def test_a_step_takes_any_array_layout_through_the_one_compiled_signature():
    """Fortran-ordered, read-only and strided arrays, and lists, give the forces of C
    arrays bit for bit, without a new specialization of step_packed (another numba type
    would compile it anew: half a minute in the middle of a control loop); an ``out`` the
    kernel cannot write in place is refused by name."""
    from gfobench.kernels.control import step_packed

    traj = trajectory()
    P, N, T = traj.contact_arrays(10)
    hand = GraspController(["PCWF"] * 3, 0.5)
    want = hand.step(P, N, traj.wrench, T)
    x, forces = want.x.copy(), want.forces.copy()
    signatures = len(step_packed.signatures)

    def read_only(a):
        a = a.copy()
        a.setflags(write=False)
        return a

    layouts = (np.asfortranarray, read_only, lambda a: np.repeat(a, 2, axis=0)[::2],
               lambda a: a.tolist())
    for make in layouts:
        for which in range(4):  # positions, normals, wrench, tangents
            args = [P, N, traj.wrench, T]
            args[which] = make(args[which])
            hand.reset()
            got = hand.step(*args)
            assert got.status == "optimal"
            np.testing.assert_array_equal(got.x, x)
            np.testing.assert_array_equal(got.forces, forces)
    assert len(step_packed.signatures) == signatures
    for bad in (np.asfortranarray(np.empty((3, 4))), read_only(np.empty((3, 4))),
                np.empty((3, 5))):
        with pytest.raises(InvalidProblem, match="out must be a C-contiguous, writeable"):
            hand.step(P, N, traj.wrench, T, out=bad)
    # C float64 arrays of the wrong shape: the kernel's BAD_SHAPE, then the named error
    with pytest.raises(InvalidProblem, match="wrench must be 6"):
        hand.step(P, N, np.ones(7), T)
    with pytest.raises(InvalidProblem, match="normals must be 3 x 3"):
        hand.step(P, np.ones((3, 2)), traj.wrench, T)
    assert len(step_packed.signatures) == signatures
