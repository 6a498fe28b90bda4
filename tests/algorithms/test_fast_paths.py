"""The fast paths check what the slow path checks: the gap bound from a claim's
multipliers (kernels.claims.check) against the true gap and the rank-aware bound, mixed
batches against one solve per grasp, the controller's lazy results and its time limit."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import gfobench
from gfobench import GraspController, InvalidOption, solve_batch
from gfobench.algorithms.claims import GAP_RTOL, checked, gap_bound
from gfobench.kernels import claims as kclaims
from gfobench.kernels import kkt
from gfobench.problems.contact import Contact
from gfobench.problems.fuzz import fuzz_grasps
from gfobench.problems.generators import generate
from gfobench.problems.problem import GraspProblem
from gfobench.problems.trajectory import trajectory


def _kkt(p: GraspProblem, **kw):
    return gfobench.solve(p, "maxdet-kkt", tol=1e-6, **kw)


def _grasps() -> list[GraspProblem]:
    """Random, scaling and fuzz grasps (every fuzz category), as the harness meets them."""
    return (generate("random", 40, 11) + generate("scaling", 6, 11)
            + [p for _, p in fuzz_grasps(240, seed=3)])


@pytest.fixture(scope="module")
def solved():
    out = []
    for p in _grasps():
        r = _kkt(p)
        if r.status == "optimal":
            out.append((p, r))
    assert len(out) > 150
    return out


def _allowed(phi: float, tol: float = 1e-6) -> float:
    return GAP_RTOL * max(1.0, abs(phi)) + tol


def test_every_optimal_hands_multipliers_that_bound_its_gap(solved):
    """The claim's own certificate settles the check (no fallback) on all but a few."""
    settled = 0
    for p, r in solved:
        assert r.multipliers is not None and r.multipliers.shape == (6,)
        bound = checked(p, r.x, r.multipliers)[kclaims.I_BOUND]
        settled += bound <= _allowed(r.objective)
    assert settled >= 0.98 * len(solved)


def test_the_multipliers_bound_accepts_no_claim_the_rank_aware_bound_refutes(solved):
    """On every optimal of the sample and on points moved off it along null(G) (same
    multipliers: a claim that is no longer true), whenever the one-pass bound accepts, the
    harness's rank-aware bound accepts too."""
    rng = np.random.default_rng(0)
    compared = refused = 0
    for p, r in solved:
        V = p.V
        if V.shape[1] == 0:
            continue
        for scale in (0.0, 1e-4, 1e-2, 1e-1):
            d = V @ rng.standard_normal(V.shape[1])
            x = r.x + scale * np.linalg.norm(r.x) * d / np.linalg.norm(d)
            chk = checked(p, x, r.multipliers)
            if chk[kclaims.I_PHI] == math.inf:
                continue
            allowed = _allowed(chk[kclaims.I_PHI])
            cheap, full = chk[kclaims.I_BOUND] <= allowed, gap_bound(p, x) <= allowed
            compared += 1
            refused += not full
            assert not (cheap and not full), (p.name, scale)
    assert compared > 400 and refused > 50  # the moved points include refutable ones


def test_the_multipliers_bound_is_above_the_true_gap():
    """Balanced points between the optimum and another strictly feasible point, with
    multipliers from elsewhere (any nu gives an upper bound): bound >= phi(x) - phi*."""
    rng = np.random.default_rng(1)
    checked_points = 0
    for p in generate("random", 25, 4):
        ref = gfobench.reference_optimum(p)
        other = gfobench.solve(GraspProblem(p.contacts, p.wrench, 3.0 * p.weights), tol=1e-9)
        if ref is None or other.x is None:
            continue
        nu = _kkt(p).multipliers
        for t in (1e-3, 1e-2, 0.1, 0.5):
            x = (1 - t) * ref.x + t * other.x  # G x = f_o, inside the cones (convex)
            for m in (nu, nu * (1 + 0.01 * rng.standard_normal(6)), np.zeros(6)):
                bound = checked(p, x, m)[kclaims.I_BOUND]
                assert bound >= p.objective(x) - ref.phi - 1e-9, (p.name, t)
                checked_points += math.isfinite(bound)
    assert checked_points > 100


def _variant(p: GraspProblem, rng, *, mu=None, mu_t=None, e0=None, wrench=None):
    contacts = tuple(Contact.create(c.position, c.normal, c.model.value,
                                    c.mu if mu is None else mu,
                                    (c.mu_torsion if mu_t is None else mu_t)
                                    if c.model.value == "SFCE" else None, c.tangent, index=i)
                     for i, c in enumerate(p.contacts))
    return GraspProblem(contacts, p.wrench if wrench is None else wrench, e0, p.name)


def test_a_mixed_batch_equals_one_solve_per_grasp():
    """Equal contacts with other e0, mu, mu_torsion and wrenches, duplicated problems,
    several contact-model lists and infeasible grasps in one batch, serial and parallel."""
    rng = np.random.default_rng(5)
    base = [p for p in generate("random", 6, 21) if any(c.model.value == "SFCE"
                                                        for c in p.contacts)][:3]
    ps: list[GraspProblem] = []
    for p in base:
        ps += [p, p, _variant(p, rng, e0=p.weights * rng.uniform(0.5, 3.0, p.n)),
               _variant(p, rng, mu=0.9), _variant(p, rng, mu_t=0.03),
               _variant(p, rng, wrench=p.wrench * 7.0 + 0.1)]
    ps += generate("infeasible", 3, 21) + generate("singular", 3, 21)
    order = rng.permutation(len(ps))
    ps = [ps[i] for i in order]
    for parallel in (False, True):
        b = solve_batch(ps, tol=1e-6, parallel=parallel)
        for i, p in enumerate(ps):
            r = _kkt(p)
            assert b.status[i] == r.status, (i, p.name)
            if r.x is None:
                assert np.isnan(b.x[i]).all() and b.objective[i] == math.inf
                continue
            np.testing.assert_allclose(b.x[i, :p.n], r.x, rtol=1e-8,
                                       atol=1e-8 * np.abs(r.x).max())
            assert b.objective[i] == pytest.approx(r.objective, rel=1e-12, abs=1e-12)


def test_the_batch_judges_every_verdict_as_solver_solve_does(monkeypatch):
    """Synthetic check rows: a verdict that holds stays optimal, an unbalanced or not
    strictly inside claim is failed, an unsettled gap goes to the rank-aware bound (which
    decides), and no other status is touched."""
    import gfobench.algorithms.claims as cl
    import gfobench.realtime.batch as bt

    V = kclaims
    # optimal x 5, max_iter, infeasible (w holds), infeasible (w refuted), failed (bad data)
    verdicts = [V.HOLDS, V.UNBALANCED, V.NOT_STRICT, V.GAP_UNSETTLED, V.GAP_UNSETTLED,
                V.UNBALANCED, V.HOLDS, V.CERT_REFUTED, V.UNBALANCED]
    m = len(verdicts)
    CHK = np.zeros((m, kclaims.CHECK_SIZE))  # phi 0, lambda_min 1, balance 0, scale 1
    CHK[:, kclaims.I_LAM], CHK[:, kclaims.I_SCALE] = 1.0, 1.0
    CHK[:, kclaims.I_BOUND] = math.inf
    CHK[:, kclaims.I_VERDICT] = verdicts
    CHK[1, kclaims.I_BAL], CHK[2, kclaims.I_LAM] = 1.0, 0.0  # unbalanced, not strict
    INFO = np.zeros((m, kkt.INFO_SIZE))
    INFO[:, kkt.I_STATUS] = ([kkt.OPTIMAL] * 5 + [kkt.MAX_ITER, kkt.INFEASIBLE_CONE,
                             kkt.INFEASIBLE_RANGE, kkt.OPTIMAL])
    status = np.array(["optimal"] * 5 + ["max_iter", "infeasible", "infeasible", "failed"],
                      dtype=object)
    asked = []

    def full(problem, x, phi, tol, bound=math.inf):
        asked.append(problem if isinstance(problem, int) else problem())
        return "refuted (test)" if asked[-1] == 4 else None

    monkeypatch.setattr(cl, "gap_refuted", full)
    bt._judge(status, CHK, np.zeros((m, 3)), INFO, 1e-6, lambda b: b)
    assert asked == [3, 4]
    assert list(status) == ["optimal", "failed", "failed", "optimal", "failed", "max_iter",
                            "infeasible", "failed", "failed"]


def test_the_compiled_verdict_is_the_rule_of_refuted():
    """kernels.claims.verdict against algorithms.claims.refuted_by and gap_refuted's
    threshold on values around each threshold."""
    from gfobench.algorithms.claims import refuted_by

    rng = np.random.default_rng(3)
    for _ in range(2000):
        out = np.array([rng.choice([-3.0, 0.5, 40.0]), rng.choice([-1.0, 1e-13, 2e-12, 1.0]),
                        rng.choice([0.0, 0.9e-7, 1.1e-7]), 1.0,
                        rng.choice([0.0, 1e-7, 1.5e-6, 1e-4, math.inf]), -1.0])
        tol = float(rng.choice([0.0, 1e-6]))
        want = refuted_by(out[1], out[2], True, out[3])
        code = kclaims.verdict(out, tol)
        if want is not None:
            assert code in (kclaims.UNBALANCED, kclaims.NOT_STRICT)
        else:
            assert (code == kclaims.HOLDS) == (out[4] <= _allowed(out[0], tol))


def test_controller_steps_are_lazy_but_complete():
    traj = trajectory()
    hand = GraspController(["PCWF"] * 3, 0.5)
    P, N, T = traj.contact_arrays(200)
    a = hand.step(P, N, traj.wrench, T)
    fa, xa = a.forces.copy(), a.x.copy()
    res = a.result  # built now, from this step's forces
    assert res.status == "optimal" and res.multipliers is not None
    np.testing.assert_array_equal(res.x, xa)
    assert "Newton decrement" in a.message and a.message == res.message
    ref = gfobench.solve(traj.problem(200), "maxdet-kkt", tol=1e-6)
    assert res.objective == pytest.approx(ref.objective, abs=1e-9)
    b = hand.step(*traj.contact_arrays(201)[:2], traj.wrench, traj.contact_arrays(201)[2])
    assert b.forces is a.forces  # the controller's array, overwritten (documented)
    assert not np.array_equal(b.forces, fa) and np.array_equal(res.x, xa)
    out = np.empty((3, 4))
    c = hand.step(*traj.contact_arrays(202)[:2], traj.wrench, traj.contact_arrays(202)[2],
                  out=out)
    assert c.forces is out
    np.testing.assert_allclose(out[:, :3].sum(axis=0), traj.wrench[:3], atol=1e-9)
    with pytest.raises(gfobench.InvalidProblem, match="out"):
        hand.step(P, N, traj.wrench, T, out=np.empty((3, 3)))
    d = hand.step(*traj.contact_arrays(203)[:2], traj.wrench, traj.contact_arrays(203)[2])
    e = hand.step(*traj.contact_arrays(204)[:2], traj.wrench, traj.contact_arrays(204)[2])
    assert "Newton decrement" in d.message  # the message is d's own, at any time
    with pytest.raises(gfobench.GfobenchError, match="earlier step"):
        _ = d.result  # its forces are e's now: no silent wrong result
    assert e.result.status == "optimal" and e.result.x is not None



def test_maxdet_kkt_honours_a_time_limit_on_every_path():
    p = generate("scaling", 1, 0, fingers=(30,))[0]
    assert _kkt(p).status == "optimal"
    r = _kkt(p, time_limit=1e-9)
    assert r.status == "time_limit" and r.x is not None and r.iterations <= 1
    hand = GraspController([c.model for c in p.contacts], [c.mu for c in p.contacts],
                           [c.mu_torsion for c in p.contacts], time_limit=1e-9)
    out = hand.step(p.positions, np.stack([c.normal for c in p.contacts]), p.wrench)
    assert out.status == "time_limit" and out.x is None


@pytest.mark.parametrize("bad", [{"tol": "1e-6"}, {"tol": math.nan}, {"max_iter": 2.5},
                                 {"max_iter": 0}, {"time_limit": 0.0},
                                 {"time_limit": "1"}, {"tol": True}])
def test_solve_arguments_of_the_wrong_kind_are_named(bad):
    p = generate("random", 1, 0)[0]
    key = next(iter(bad))
    with pytest.raises(InvalidOption, match=key):
        gfobench.solve(p, **bad)
    with pytest.raises(InvalidOption, match=key):
        GraspController(["PCWF"] * 3, 0.5, **bad)
    if key != "time_limit":
        with pytest.raises(InvalidOption, match=key):
            solve_batch([p], **bad)


def test_the_one_call_solve_returns_what_the_judged_path_returns():
    """MaxDetKKT.solve's early result (the kernel's verdict holds) equals Solver.solve's
    judged one field by field, on every kind of grasp and status, cold and warm."""
    from gfobench.algorithms.base import Solver
    from gfobench.problems.fuzz_wide import wide_grasps

    solver = gfobench.algorithms.get("maxdet-kkt")
    fields = ("status", "iterations", "objective", "maxdet", "strict", "exact_cones", "tol",
              "warm_start", "y", "own_objective", "history", "algorithm")
    seen = set()
    grasps = _grasps()[::3] + [p for _, p in wide_grasps(120, seed=8)]
    for p in grasps:
        for start in (None, "warm"):
            x0 = None
            if start is not None:
                r0 = solver.solve(p)
                if r0.x is None:
                    continue
                x0 = r0.x * 1.01
            a = solver.solve(p, start=x0, tol=1e-7)
            b = Solver.solve(solver, p, start=x0, tol=1e-7)
            c = pickle.loads(pickle.dumps(a))  # (the early result's template: defaults left out)
            seen.add(str(a.status))
            for f in fields:
                assert getattr(a, f) == getattr(b, f) == getattr(c, f), (p.name, f)
            assert a.message == b.message
            for f in ("x", "multipliers", "certificate"):
                va, vb = getattr(a, f), getattr(b, f)
                assert (va is None) == (vb is None), (p.name, f)
                if va is not None:
                    assert np.array_equal(va, vb), (p.name, f)
    assert {"optimal", "infeasible"} <= seen


def test_a_ragged_batch_of_fuzz_grasps_equals_one_solve_per_grasp():
    """One compiled call for grasps of 1 to 8 contacts of every model mix (FPC, PCWF, SFCE),
    duplicated and shuffled, serial and parallel: as Solver.solve grasp by grasp."""
    from gfobench.problems.fuzz import fuzz_grasps

    rng = np.random.default_rng(11)
    ps = [p for _, p in fuzz_grasps(60, seed=13)]
    ps = [ps[i] for i in rng.permutation(len(ps) + 10) % len(ps)]
    assert len({p.k for p in ps}) >= 5 and len({p.model_key[0] for p in ps}) >= 20
    for parallel in (False, True):
        b = solve_batch(ps, tol=1e-6, parallel=parallel)
        for i, p in enumerate(ps):
            r = _kkt(p)
            assert b.status[i] == r.status, (i, p.name)
            assert np.isnan(b.x[i, p.n:]).all()
            if r.x is None:
                assert np.isnan(b.x[i]).all() and b.objective[i] == math.inf
                continue
            # (G from the kernel's grasp map, not numpy's: equal to round-off)
            np.testing.assert_allclose(b.x[i, :p.n], r.x, rtol=1e-8,
                                       atol=1e-8 * np.abs(r.x).max())
