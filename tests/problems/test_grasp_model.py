"""The grasp model against the paper's Example 1, and its frame invariance.

References: the matrices printed in Example 1 (G, x0, D0, D1, D2, lambda_min = -3.33,
G~1 + G~2 + G~3 = 0.15 I), and an independent second-order-cone formulation of the
force-closure margin (cvxpy + Clarabel, SOC constraints, no LMI).
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from gfobench.problems.analysis import inspect_problem
from gfobench.problems.closure import closure_margin, force_closure
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.generators import generate
from gfobench.problems.grasp import is_singular, reduced_full
from gfobench.problems.paper import example1, example1_paper_V, experiment
from gfobench.problems.problem import GraspProblem
from paper_numbers import G_PRINTED, S3

a = S3 / 20  # the printed 0.0866
D0 = np.array([[0.075, 0, 0], [0, 0.075, a], [0, a, 0.075]])
D1 = np.array([[0.075, 0, 0], [0, 0.075, -a], [0, -a, 0.075]])
D2 = np.array([[0, 0, -10 / 3], [0, 0, 0], [-10 / 3, 0, 0]])
Z = np.zeros((3, 3))


def blockdiag(*blocks):
    out = np.zeros((9, 9))
    for i, b in enumerate(blocks):
        out[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = b
    return out


def soc_margin(p: GraspProblem) -> float:
    """max s with mu_i (x_n - ||x_t||_s) >= s, G x = 0, x_n <= 1: SOC form, no LMI."""
    x, s = cp.Variable(p.n), cp.Variable()
    cons = [p.G @ x == 0, x[p.normal_index] <= 1]
    for m, o, mu, mt in zip(p.models, p.lmi.offsets, p.mu, p.mu_t, strict=True):
        if m is ContactModel.FPC:
            cons.append(x[o] >= s)
        elif m is ContactModel.PCWF:
            cons.append(cp.SOC(mu * x[o + 2] - s, x[o : o + 2]))
        else:
            cons.append(cp.SOC(mu * x[o + 2] - s, cp.hstack([x[o], x[o + 1],
                                                             mu / mt * x[o + 3]])))
    prob = cp.Problem(cp.Maximize(s), cons)
    prob.solve(solver=cp.CLARABEL)
    return float(s.value)


# -- Example 1 --------------------------------------------------------------------------
def test_example1_grasp_map_is_the_printed_matrix_entrywise():
    np.testing.assert_allclose(example1().G, G_PRINTED, rtol=0, atol=1e-15)


def test_example1_x0_and_lambda_min_of_G0():
    p = example1()
    np.testing.assert_allclose(p.x0, [-10 / 3, 0, 0] * 3, atol=1e-12)
    np.testing.assert_allclose(p.G @ p.x0, [0, 0, -10, 0, 0, 0], atol=1e-12)
    assert p.min_eig(p.x0) == pytest.approx(-3.33, abs=5e-3)
    assert p.min_eig(p.x0) == pytest.approx(-10 / 3, abs=1e-12)
    np.testing.assert_allclose(p.Q(p.x0), blockdiag(D2, D2, D2), atol=1e-12)


def test_example1_paper_V_gives_the_printed_D_matrices():
    p = example1()
    V = example1_paper_V()
    np.testing.assert_allclose(p.G @ V, 0, atol=1e-15)  # V spans null(G)
    assert np.linalg.matrix_rank(V) == 3 == p.n - p.rank_G
    Gt = reduced_full(p.lmi, p.x0, V)
    np.testing.assert_allclose(Gt[0], blockdiag(D2, D2, D2), atol=1e-12)
    np.testing.assert_allclose(Gt[1], blockdiag(D0, D1, Z), atol=1e-15)
    np.testing.assert_allclose(Gt[2], blockdiag(D1, Z, D0), atol=1e-15)
    np.testing.assert_allclose(Gt[3], blockdiag(Z, D0, D1), atol=1e-15)
    np.testing.assert_allclose(Gt[1] + Gt[2] + Gt[3], 0.15 * np.eye(9), atol=1e-15)


def test_example1_is_singular_with_either_basis_and_force_closure():
    p = example1()
    assert p.singular
    assert is_singular(p.lmi, example1_paper_V())
    assert p.rank_G == 6
    assert force_closure(p)
    # an internal force with Q = c I exists (x_n equal, x_t = 0): margin mu = 0.5 at x_n = 1
    assert closure_margin(p) == pytest.approx(0.5, abs=1e-6)


def test_experiment_grasp_is_force_closure_and_not_singular():
    p = experiment()
    assert p.rank_G == 6 and force_closure(p) and not p.singular
    np.testing.assert_allclose(p.wrench, [0, 0, -0.6 * 9.81, 0, 0, 0])


# -- force closure, against an independent SOC formulation -----------------------------
def _some_grasps():
    return [example1(), experiment(), *generate("random", 10, seed=3),
            *generate("singular", 4, seed=3), *generate("infeasible", 5, seed=3)]


def test_closure_margin_equals_the_soc_margin():
    for p in _some_grasps():
        if p.rank_G < 6:
            assert closure_margin(p) == 0.0 and not force_closure(p)
            continue
        assert closure_margin(p) == pytest.approx(soc_margin(p), abs=1e-6), p.name


def _sphere(normals, model="PCWF", mu=0.5, mu_t=None, radius=0.1):
    contacts = [Contact.create(-radius * np.asarray(n, float), n, model, mu, mu_t, index=i)
                for i, n in enumerate(normals)]
    return GraspProblem(tuple(contacts), np.zeros(6))


def test_grasps_that_are_not_force_closure():
    z = [0, 0, 1]
    # two hard fingers on a diameter: the rotation about it is free (rank G = 5)
    assert _sphere([z, [0, 0, -1]]).rank_G == 5
    assert not force_closure(_sphere([z, [0, 0, -1]]))
    # the same with soft fingers is force closure
    assert force_closure(_sphere([z, [0, 0, -1]], "SFCE", mu_t=0.01))
    # frictionless contacts on a sphere: no torque at all
    tetra = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / S3
    assert not force_closure(_sphere(tetra, "FPC"))
    assert force_closure(_sphere(tetra, "PCWF"))
    # three contacts all pushing up from below: nothing can push down
    below = [[0.3, 0, 1], [-0.2, 0.3, 1], [-0.2, -0.3, 1]]
    assert not force_closure(_sphere(below, "PCWF", mu=1.0))


# -- frame invariance -------------------------------------------------------------------
def _rotate_tangents(p: GraspProblem, angles: np.ndarray) -> tuple[GraspProblem, np.ndarray]:
    """The same grasp with t1 rotated about n by angles[i]; T maps x to x' (x' = T x)."""
    contacts, T = [], np.eye(p.n)
    for i, (c, o, ang) in enumerate(zip(p.contacts, p.lmi.offsets, angles, strict=True)):
        R = c.frame
        t1 = np.cos(ang) * R[:, 0] + np.sin(ang) * R[:, 1]
        contacts.append(Contact.create(c.position, c.normal, c.model.value,
                                       c.mu if c.model is not ContactModel.FPC else None,
                                       c.mu_torsion, t1, index=i))
        if c.model is not ContactModel.FPC:  # x_t' = Rot(-ang) x_t
            T[o : o + 2, o : o + 2] = [[np.cos(ang), np.sin(ang)], [-np.sin(ang), np.cos(ang)]]
    return GraspProblem(tuple(contacts), p.wrench, p.e0, p.name), T


@pytest.mark.parametrize("p", [example1(), experiment(), *generate("random", 5, seed=8),
                               *generate("singular", 3, seed=8)], ids=lambda p: p.name)
def test_rotating_tangents_about_normals_changes_no_reported_quantity(p):
    rng = np.random.default_rng(0)
    q, T = _rotate_tangents(p, rng.uniform(-np.pi, np.pi, size=p.k))
    np.testing.assert_allclose(q.G @ T, p.G, atol=1e-12)
    np.testing.assert_allclose(q.x0, T @ p.x0, atol=1e-9)
    x = p.x0 + p.V @ rng.normal(size=p.V.shape[1])  # a point that balances the wrench
    assert q.objective(T @ x) == pytest.approx(p.objective(x), rel=1e-9, abs=1e-9)
    assert q.min_eig(T @ x) == pytest.approx(p.min_eig(x), abs=1e-9)
    a, b = inspect_problem(p), inspect_problem(q)
    for key in ("contacts", "models", "n", "rank_G", "internal_dim", "force_closure",
                "singular", "balance_feasible"):
        assert a[key] == b[key], key
    assert a["lambda_min_G0"] == pytest.approx(b["lambda_min_G0"], abs=1e-9)
    assert a["closure_margin"] == pytest.approx(b["closure_margin"], abs=1e-6)
