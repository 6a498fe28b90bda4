"""maxdet-kkt on weights e0 outside the dual cones: the dual phase I (kernels/dual_start.py)
and the status ``unbounded`` with its ray certificate (gfobench.certificate.check_ray)."""

from __future__ import annotations

import numpy as np
import pytest

import gfobench
from gfobench.algorithms.base import RunOutput, Solver, Status
from gfobench.certificate import check_certificate, check_ray
from gfobench.kernels import dual_start, units
from gfobench.problems.contact import Contact
from gfobench.problems.generators import generate
from gfobench.problems.problem import GraspProblem
from gfobench.reliability.judge import judge, reference_info
from gfobench.reliability.reference import reference_optimum
from gfobench.reliability.verify import verify

WRENCH = np.array([0.0, 0.0, 4.9, 0.0, 0.0, 0.0])


def pinch(e0, model="PCWF") -> GraspProblem:
    """Two opposed fingers on x: the one internal force is the squeeze (x_n1 = x_n2)."""
    cs = (Contact.create([-0.05, 0, 0], [1, 0, 0], model, 0.5,
                         0.01 if model == "SFCE" else None),
          Contact.create([0.05, 0, 0], [-1, 0, 0], model, 0.5,
                         0.01 if model == "SFCE" else None))
    return GraspProblem(cs, WRENCH, None if e0 is None else np.asarray(e0, float))


def squeeze_weight(p: GraspProblem) -> float:
    """e0 on the squeeze d (1 on both x_n): positive iff phi is bounded below."""
    return float(p.weights[p.normal_index].sum())


@pytest.mark.parametrize("model", ["PCWF", "SFCE"])
@pytest.mark.parametrize("en1", [-0.5, -0.9, 0.0])
def test_bounded_with_e0_outside_the_dual_cones(model, en1):
    p = pinch(None, model)
    e0 = np.zeros(p.n)
    e0[p.normal_index] = (en1, 1.0)
    q = pinch(e0, model)
    assert squeeze_weight(q) > 0  # bounded, though e0_n1 <= 0 is outside K_1*
    r = gfobench.solve(q, "maxdet-kkt")
    ref = reference_optimum(q)  # Clarabel, independent
    assert r.status == "optimal", r.message
    assert verify(q, r, ref, tol=1e-9).verified
    assert r.objective == pytest.approx(ref.phi, abs=1e-7 * max(1, abs(ref.phi)))
    other = gfobench.solve(q, "liu-li")
    if other.status == "optimal":
        assert r.objective == pytest.approx(other.objective, abs=1e-7 * max(1, abs(ref.phi)))


@pytest.mark.parametrize("model", ["PCWF", "SFCE"])
def test_unbounded_with_a_ray_certificate(model):
    q0 = pinch(None, model)
    n = q0.n
    e0 = np.zeros(n)
    e0[q0.normal_index] = (-2.0, 1.0)  # e0 . squeeze < 0: phi -> -inf along the squeeze
    q = pinch(e0, model)
    r = gfobench.solve(q, "maxdet-kkt")
    assert r.status == "unbounded", r.message
    d = r.certificate
    assert check_ray(q, d)
    sq = np.zeros(n)
    sq[q.normal_index] = 1.0  # the closed form of the ray: the squeeze
    np.testing.assert_allclose(d, sq / np.linalg.norm(sq), atol=1e-6)
    assert q.min_eig(r.x) > 0  # x strictly feasible and balanced
    np.testing.assert_allclose(q.G @ r.x, q.wrench, atol=1e-9)
    # independent: phi along x + t d goes to -inf; Clarabel finds no optimum
    assert q.objective(r.x + 1e6 * d) < q.objective(r.x) - 1e5
    assert gfobench.solve(q, "cvxpy-clarabel").status != "optimal"
    assert verify(q, r, None, tol=1e-9, check_gap=False).verified
    assert judge(q, r, reference_info(q), 0.0)["verdict"] == "unbounded"


def test_check_ray_rejects_what_is_no_ray():
    e0 = np.zeros(6)
    e0[[2, 5]] = (-2.0, 1.0)
    q = pinch(e0)
    sq = np.zeros(6)
    sq[[2, 5]] = 1.0
    assert check_ray(q, sq)
    assert not check_ray(pinch(np.array([0, 0, 1.0, 0, 0, 1.0])), sq)  # e0 . d > 0
    assert not check_ray(q, -sq)  # outside the cones
    tilt = sq.copy()
    tilt[5] = 0.5
    assert not check_ray(q, tilt)  # G d != 0
    slip = sq.copy()
    slip[0] = 0.6  # |x_t| > mu x_n at contact 1
    assert not check_ray(q, slip)
    assert not check_ray(q, np.zeros(6)) and not check_ray(q, sq[:5])


class _Liar(Solver):
    """Claims unbounded with a given (x, d)."""

    name = "liar"
    description = stopping = variant = "test"
    scales_itself = True

    def __init__(self, x, d):
        super().__init__()
        self._x, self._d = x, d

    def setup(self, problem):
        return None

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        return RunOutput(Status.UNBOUNDED, self._x, certificate=self._d)


def test_the_harness_refutes_an_unbounded_claim_without_a_valid_ray():
    e0 = np.array([0, 0, -2.0, 0, 0, 1.0])
    q = pinch(e0)
    good = gfobench.solve(q, "maxdet-kkt")
    assert _Liar(good.x, good.certificate).solve(q).status == "unbounded"
    bounded = pinch(np.array([0, 0, 1.0, 0, 0, 1.0]))
    x_b = gfobench.solve(bounded, "maxdet-kkt").x
    r = _Liar(x_b, good.certificate).solve(bounded)  # a bounded problem: e0 . d > 0
    assert r.status == "failed" and "check_ray" in r.message
    assert _Liar(None, good.certificate).solve(q).status == "failed"
    assert _Liar(good.x, None).solve(q).status == "failed"
    assert _Liar(good.x + 1.0, good.certificate).solve(q).status == "failed"  # off balance


def test_infeasible_with_e0_outside_is_certified():
    for p in generate("infeasible", 6, seed=3):
        e0 = p.weights.copy()
        e0[p.normal_index[0]] = -1.0
        q = GraspProblem(p.contacts, p.wrench, e0)
        r = gfobench.solve(q, "maxdet-kkt")
        assert r.status in ("infeasible", "failed"), r.message  # never a false claim
        if r.status == "infeasible" and r.certificate is not None:
            assert check_certificate(q, r.certificate)


def random_e0(p: GraspProblem, rng) -> np.ndarray:
    """The default weights, perturbed: often outside the dual cones."""
    return p.weights * rng.uniform(0.5, 2.0, p.n) + rng.normal(scale=1.0, size=p.n)


def outside_dual_cones(p: GraspProblem) -> bool:
    """Some contact's e0_i is not strictly inside K_i* (conventions.md section 2)."""
    for i, (m, o) in enumerate(zip(p.models, p.lmi.offsets, strict=True)):
        e = p.weights[o : o + m.size]
        t = 0.0 if m.size == 1 else p.mu[i] ** 2 * (e[0] ** 2 + e[1] ** 2) + (
            (p.mu_t[i] * e[3]) ** 2 if m.size == 4 else 0.0)
        if not e[m.normal_slot] > np.sqrt(t):
            return True
    return False


def test_random_e0_against_clarabel():
    """Every grasp with a reference optimum is solved and verified; every other claim is
    certified (unbounded: check_ray; infeasible: check_certificate)."""
    rng = np.random.default_rng(7)
    solved = outside = 0
    for p in generate("random", 30, seed=5):
        q = GraspProblem(p.contacts, p.wrench, random_e0(p, rng))
        r = gfobench.solve(q, "maxdet-kkt")
        ref = reference_info(q)
        row = judge(q, r, ref, 0.0)
        outside += outside_dual_cones(q)
        if ref.kind == "optimum":
            assert row["verdict"] == "verified", (q.name, r.message)
            solved += 1
        else:
            assert row["verdict"] in ("unbounded", "infeasible"), (q.name, r.message, ref)
    assert solved >= 10 and outside >= 10


def test_dual_start_kernel_finds_a_strict_start_or_a_ray():
    """dual_start.find on (G, e0) directly: FOUND gives e0 + G^T nu strictly inside the
    dual cones (checked in numpy), RAY an internal force that passes check_ray; bounded
    grasps (a reference optimum) get FOUND, the pinch with e0 . squeeze < 0 gets RAY."""
    rng = np.random.default_rng(11)
    cases = [GraspProblem(p.contacts, p.wrench, random_e0(p, rng))
             for p in generate("random", 12, seed=9)]
    cases.append(pinch(np.array([0, 0, -2.0, 0, 0, 1.0])))
    found = 0
    for q in cases:
        fl = q.flat
        A = units.reduced(q.G)
        nu, d = np.zeros(6), np.zeros(q.n)
        code = dual_start.find(A, q.weights.copy(), fl.model, fl.mu, fl.c, fl.off, nu, d)
        if code == dual_start.FOUND:
            z = q.weights + A.T @ nu[: A.shape[0]]
            assert not outside_dual_cones(GraspProblem(q.contacts, q.wrench, z))
            found += 1
        else:
            assert code == dual_start.RAY and check_ray(q, d), q.name
            assert reference_info(q).kind != "optimum"
    assert found >= 10
