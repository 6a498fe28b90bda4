"""The closed-form cone kernels against numpy on the dense blocks of GraspProblem.lmi."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfobench.kernels import cones
from gfobench.problems.contact import Contact
from gfobench.problems.problem import GraspProblem
from oracles.numpy_nullspace import logdet_derivs

MODELS = ("FPC", "PCWF", "SFCE")


def one_contact(model: str, mu: float = 0.7, mu_t: float = 0.02) -> GraspProblem:
    c = Contact.create([0.05, 0.0, 0.01], [-1.0, 0.0, 0.0], model, mu,
                       mu_t if model == "SFCE" else None)
    return GraspProblem((c,), np.zeros(6))


def args(p: GraspProblem) -> tuple[int, float, float]:
    c = p.contacts[0]
    return (cones.MODEL_CODE[c.model.value], c.mu,
            c.mu / c.mu_torsion if c.mu_torsion else 0.0)


def points(p: GraspProblem, rng: np.random.Generator, margin: float) -> np.ndarray:
    """Points of the open cone with lambda_min(Q) = margin * a (margin -> 0: the boundary)."""
    out = []
    m, mu, c = args(p)
    for _ in range(20):
        x = rng.normal(size=p.n)
        if m == cones.FPC:
            x[0] = abs(x[0]) * margin + 1e-300
        else:
            wsc = np.ones(p.n)
            if m == cones.SFCE:
                wsc[3] = c
            nw = np.linalg.norm((x * wsc)[[0, 1, 3][: p.n - 1]])
            x[2] = nw / (mu * (1.0 - margin))  # a - |w| = margin * a
        out.append(x)
    return np.array(out)


@pytest.fixture(params=MODELS)
def contact(request):
    return one_contact(request.param)


@pytest.mark.parametrize("margin", [0.5, 1e-3, 1e-8])
def test_logdet_gradient_hessian_match_numpy(contact, margin):
    rng = np.random.default_rng(1)
    m, mu, c = args(contact)
    for x in points(contact, rng, margin):
        g, H = np.full(contact.n, np.nan), np.full((contact.n, contact.n), np.nan)
        ld = cones.neg_logdet_derivs(m, mu, c, x, g, H)
        # log det of a block at margin m is conditioned ~ eps / m (both ways of computing it)
        ref = np.linalg.slogdet(contact.Q(x))[1]
        assert ld == pytest.approx(ref, rel=1e-12, abs=1e-14 / margin)
        assert cones.logdet(m, mu, c, x) == ld
        g_ref, H_ref, _ = logdet_derivs(contact.lmi, x)
        np.testing.assert_allclose(g, g_ref, rtol=1e-6 if margin < 1e-6 else 1e-10,
                                   atol=1e-12 * np.abs(g_ref).max())
        np.testing.assert_allclose(H, H_ref, rtol=1e-5 if margin < 1e-6 else 1e-10,
                                   atol=1e-12 * np.abs(H_ref).max())
        np.testing.assert_array_equal(H, H.T)


def test_logdet_is_minus_inf_outside_the_open_cone(contact):
    m, mu, c = args(contact)
    rng = np.random.default_rng(2)
    for x in points(contact, rng, 1e-3):
        x = x.copy()
        x[0 if m == cones.FPC else 2] *= -1.0 if m == cones.FPC else 0.99
        assert contact.min_eig(x) <= 0
        g, H = np.zeros(contact.n), np.zeros((contact.n, contact.n))
        assert cones.logdet(m, mu, c, x) == -math.inf
        assert cones.neg_logdet_derivs(m, mu, c, x, g, H) == -math.inf
        assert not g.any() and not H.any()
        assert cones.logdet(m, mu, c, np.zeros(contact.n)) == -math.inf


@pytest.mark.parametrize("margin", [0.5, 1e-8])
def test_block_inverse_and_min_eig_match_numpy(contact, margin):
    m, mu, c = args(contact)
    s = contact.n
    rng = np.random.default_rng(3)
    for x in np.vstack((points(contact, rng, margin), rng.normal(size=(5, s)))):
        Q_ref = contact.Q(x)
        Q = np.empty((s, s))
        cones.block(m, mu, c, x, Q)
        np.testing.assert_array_equal(Q, Q_ref)
        v = np.empty(s)
        lam = cones.min_eig(m, mu, c, x, v)
        ev = np.linalg.eigvalsh(Q_ref)
        assert lam == pytest.approx(ev[0], abs=1e-12 * np.abs(ev).max())
        assert np.linalg.norm(v) == pytest.approx(1.0)
        np.testing.assert_allclose(Q_ref @ v, lam * v, atol=1e-12 * np.abs(ev).max())
        Qi = np.empty((s, s))
        det = cones.inverse(m, mu, c, x, Qi)
        assert det == pytest.approx(np.linalg.det(Q_ref), rel=1e-6)
        np.testing.assert_allclose(Qi @ Q_ref, np.eye(s), atol=1e-6 if margin < 1e-6 else 1e-10)


def test_min_eig_of_a_multiple_of_the_identity(contact):
    m, mu, c = args(contact)
    x = np.zeros(contact.n)
    x[0 if m == cones.FPC else 2] = 2.0
    v = np.empty(contact.n)
    assert cones.min_eig(m, mu, c, x, v) == pytest.approx(2.0 * (1 if m == cones.FPC else mu))
    assert np.linalg.norm(v) == 1.0


def test_max_step_lands_on_the_boundary(contact):
    m, mu, c = args(contact)
    rng = np.random.default_rng(4)
    hits = 0
    for x in points(contact, rng, 0.3):
        for _ in range(10):
            dx = rng.normal(size=contact.n)
            t = cones.max_step(m, mu, c, x, dx)
            if math.isinf(t):  # the ray stays inside: far along it still inside
                assert contact.min_eig(x + 1e6 * dx) > 0
                continue
            hits += 1
            assert t > 0
            scale = np.abs(np.linalg.eigvalsh(contact.Q(x))).max() + t * np.abs(
                np.linalg.eigvalsh(contact.Q(dx))).max()
            assert abs(contact.min_eig(x + t * dx)) <= 1e-10 * scale
            assert contact.min_eig(x + 0.999 * t * dx) > 0
            assert contact.min_eig(x + 1.001 * t * dx) < 0
    assert hits > 50
    x = points(contact, rng, 0.3)[0]
    assert math.isinf(cones.max_step(m, mu, c, x, x))  # along the ray itself


def test_dual_cone_is_the_dual_of_the_lmi_cone(contact):
    """y in K* (closed form) iff y.x >= 0 on K = {Q(x) >= 0}: interior duals are positive
    on sampled cone points, exterior ones are negative on their own separating point."""
    m, mu, c = args(contact)
    s = contact.n
    rng = np.random.default_rng(5)
    X = rng.normal(size=(4000, s))
    X = X[[contact.min_eig(x) >= 0 for x in X]]
    X = np.vstack((X, np.vstack([points(contact, rng, 1e-9) for _ in range(20)])))
    assert len(X) > 300
    for _ in range(200):
        y = rng.normal(size=s)
        slack = cones.dual_slack(m, mu, c, y)
        if slack >= 0:
            assert np.all(X @ y >= -1e-12 * np.abs(X).max(axis=1) * np.abs(y).max())
            assert cones.in_dual(m, mu, c, y, 0.0)
        else:
            # the cone point that y separates: x_n = 1, x_t along -mu^2 y_t (scaled onto K)
            x = np.zeros(s)  # x_n = 1, (x_t, x_tau) = -(mu^2 y_t, mu_t^2 y_tau) / norm
            x[0 if m == cones.FPC else 2] = 1.0
            if m != cones.FPC:
                mu_t = mu / c if m == cones.SFCE else 0.0
                u = np.array([mu * y[0], mu * y[1], mu_t * y[3] if s == 4 else 0.0])
                u /= np.linalg.norm(u)
                x[0], x[1] = -mu * u[0], -mu * u[1]
                if s == 4:
                    x[3] = -mu_t * u[2]
            assert contact.min_eig(x) >= -1e-12
            assert x @ y == pytest.approx(slack)
            assert not cones.in_dual(m, mu, c, y, 0.0)
            assert cones.in_dual(m, mu, c, y, -slack + 1e-12)


def dual_points(contact, rng, margin):
    """Points of the open dual cone with dual slack = margin * y_n."""
    m, mu, c = args(contact)
    out = []
    for _ in range(20):
        y = rng.normal(size=contact.n)
        if m == cones.FPC:
            y[0] = abs(y[0]) + margin
        else:
            y[2] = 0.0
            y[2] = mu * np.sqrt(y[0] ** 2 + y[1] ** 2 + (y[3] / c) ** 2 * (m == cones.SFCE)
                                if m == cones.SFCE else y[0] ** 2 + y[1] ** 2) / (1 - margin)
        out.append(y)
    return out


@pytest.mark.parametrize("margin", [0.5, 1e-3, 1e-7])
def test_x_of_z_inverts_the_gradient_of_log_det(contact, margin):
    m, mu, c = args(contact)
    s = contact.n
    rng = np.random.default_rng(6)
    for z in dual_points(contact, rng, margin):
        x = np.full(s, np.nan)
        ld = cones.x_of_z(m, mu, c, z, x)
        assert contact.min_eig(x) > 0
        g, H = np.empty(s), np.empty((s, s))
        # x is as close to the primal boundary as z to the dual one: conditioned ~ eps / margin
        assert ld == pytest.approx(cones.neg_logdet_derivs(m, mu, c, x, g, H),
                                   abs=1e-14 / margin)
        np.testing.assert_allclose(-g, z, rtol=1e-7, atol=1e-9 * np.abs(z).max())
        assert z @ x == pytest.approx(s)
        # the contact at offset 2 of longer vectors, its block the second of a stack
        zz, x2 = np.r_[9.0, -9.0, z], np.full(s + 2, 7.0)
        H, Hi_x = np.zeros((2, 4, 4)), np.empty((s, s))
        assert cones.x_of_z_hess_inv(m, mu, c, zz, x2, 2, H, 1) == ld
        np.testing.assert_array_equal(x2[2:], x)
        assert x2[0] == x2[1] == 7.0 and not H[0].any()
        Hi = H[1, :s, :s]
        assert cones.neg_logdet_hess_inv(m, mu, c, x, Hi_x)
        view = np.full((6, 6), 5.0)  # a non-contiguous view: the same block, the rest left
        assert cones.neg_logdet_hess_inv(m, mu, c, x, view[1:1 + s, 2:2 + s])
        np.testing.assert_array_equal(view[1:1 + s, 2:2 + s], Hi_x)
        assert (view[0] == 5.0).all() and (view[:, :2] == 5.0).all()
        tol = 1e-9 if margin > 1e-4 else 1e-3  # from x: cancellation in a^2 - |w|^2
        np.testing.assert_allclose(Hi, Hi_x, rtol=tol, atol=tol * np.abs(Hi).max())
    z = dual_points(contact, rng, 0.5)[0]
    z[0 if m == cones.FPC else 2] *= -1.0
    x = np.full(s, np.nan)
    assert cones.x_of_z(m, mu, c, z, x) == -math.inf and np.all(np.isnan(x))


def test_dual_max_step_lands_on_the_dual_boundary(contact):
    m, mu, c = args(contact)
    rng = np.random.default_rng(7)
    hits = 0
    for y in dual_points(contact, rng, 0.3):
        for _ in range(10):
            dy = rng.normal(size=contact.n)
            t = cones.dual_max_step(m, mu, c, y, dy)
            if math.isinf(t):
                assert cones.dual_slack(m, mu, c, y + 1e6 * dy) >= 0
                continue
            hits += 1
            assert cones.dual_slack(m, mu, c, y + 0.999 * t * dy) > 0
            assert cones.dual_slack(m, mu, c, y + 1.001 * t * dy) < 0
    assert hits > 50


@pytest.mark.parametrize("margin", [0.5, 1e-3, 1e-8])
def test_inverse_hessian_in_closed_form(contact, margin):
    m, mu, c = args(contact)
    s = contact.n
    rng = np.random.default_rng(8)
    for x in points(contact, rng, margin):
        g, H, Hi = np.empty(s), np.empty((s, s)), np.full((s, s), np.nan)
        cones.neg_logdet_derivs(m, mu, c, x, g, H)
        assert cones.neg_logdet_hess_inv(m, mu, c, x, Hi)
        np.testing.assert_array_equal(Hi, Hi.T)
        for v in rng.normal(size=(5, s)):  # H (H^-1 v) = v, up to the rounding of H
            u = Hi @ v
            assert np.linalg.norm(H @ u - v) <= 1e-12 * np.linalg.norm(H) * np.linalg.norm(u)
        # H^-1 of a log-homogeneous barrier maps the gradient back to -x (H x = -g)
        np.testing.assert_allclose(Hi @ g, -x, rtol=1e-14 / margin,
                                   atol=1e-14 / margin * np.abs(x).max())
    x = points(contact, rng, 0.5)[0]
    x[0 if m == cones.FPC else 2] *= -1.0
    assert not cones.neg_logdet_hess_inv(m, mu, c, x, np.empty((s, s)))


@pytest.mark.parametrize("model", [cones.PCWF, cones.SFCE])
def test_the_inverse_hessian_with_the_model_constant_is_the_general_one(model):
    """``_hess_inv`` runs ``_hess_inv_of`` with the model a constant (its loops unrolled);
    called with the model at run time it gives the same bits."""
    rng = np.random.default_rng(model)
    for _ in range(50):
        a, w0, w1, w2 = 3.0 + rng.random(), *rng.standard_normal(3)
        hg = 0.5 * (a * a - w0 * w0 - w1 * w1 - w2 * w2)
        H1, H2 = np.zeros((2, 4, 4)), np.zeros((2, 4, 4))
        cones._hess_inv(model, 0.7, 2.0, a, w0, w1, w2, hg, H1, 1)
        cones._hess_inv_of(model, 0.7, 2.0, a, w0, w1, w2, hg, H2, 1)
        assert H1.tobytes() == H2.tobytes() and np.abs(H1[1]).max() > 0.0


@pytest.mark.parametrize("model", [cones.FPC, cones.PCWF, cones.SFCE])
def test_the_gradient_alone_is_the_gradient_of_the_derivatives(model):
    """neg_logdet_grad (warm_nu's and the claim check's) writes the bits neg_logdet_derivs
    writes for g, and refuses the points outside the open cone that it refuses."""
    rng = np.random.default_rng(10 + model)
    n = cones.size(model)
    for _ in range(200):
        x = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3)
        if rng.random() < 0.7:
            x[2 if n > 1 else 0] = abs(x[2 if n > 1 else 0]) * 5.0
        g1, g2, H = np.full(4, np.nan), np.full(4, np.nan), np.empty((4, 4))
        inside = cones.neg_logdet_derivs(model, 0.6, 1.5, x, g1, H) > -math.inf
        assert cones.neg_logdet_grad(model, 0.6, 1.5, x, g2) == inside
        assert g1.tobytes() == g2.tobytes()
