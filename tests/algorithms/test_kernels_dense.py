"""The small dense kernels against numpy: the rank-revealing QR and the Cholesky solves."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from gfobench.kernels import dense
from gfobench.problems.generators import generate


def grasp_maps():
    gs = [p.G for p in generate("random", 10, seed=1) + generate("infeasible", 10, seed=1)]
    rng = np.random.default_rng(0)
    gs += [rng.normal(size=(6, 3)) @ rng.normal(size=(3, 12)),  # rank 3
           np.zeros((6, 4)), rng.normal(size=(6, 9))]
    return gs


@pytest.mark.parametrize("G", grasp_maps())
def test_range_basis_is_an_orthonormal_basis_of_range_g(G):
    U = np.empty((6, 6))
    r = dense.range_basis(G, U, 1e-10)
    assert r == np.linalg.matrix_rank(G, tol=1e-10 * max(np.linalg.norm(G, 2), 1e-300))
    np.testing.assert_allclose(U.T @ U, np.eye(6), atol=1e-12)
    scale = max(np.abs(G).max(), 1.0)
    np.testing.assert_allclose(U[:, r:].T @ G, 0.0, atol=1e-12 * scale)  # null(G^T)
    if r:
        P = U[:, :r] @ U[:, :r].T
        np.testing.assert_allclose(P @ G, G, atol=1e-12 * scale)


def test_cholesky_solve_and_the_regularized_factor():
    rng = np.random.default_rng(1)
    B = rng.normal(size=(6, 6))
    S = B @ B.T + 0.1 * np.eye(6)
    b = rng.normal(size=6)
    L, out = S.copy(), np.empty(6)
    assert dense.chol(L, 6)
    dense.chol_solve(L, 6, b, out)
    np.testing.assert_allclose(S @ out, b, atol=1e-12)
    # rank 5 and a tiny negative eigenvalue (rounding): the least regularization factors it
    v = rng.normal(size=6)
    P = np.eye(6) - np.outer(v, v) / (v @ v)
    S1 = P @ S @ P - 1e-13 * np.diag(S).max() * np.outer(v, v) / (v @ v)
    L = S1.copy()
    reg = dense.chol_reg(L, np.empty((6, 6)), 6, 1e-6)
    assert 0 < reg <= 1e-6 * np.diag(S1).max()
    np.testing.assert_allclose(np.tril(L) @ np.tril(L).T, S1 + reg * np.eye(6), atol=1e-12)
    assert not dense.chol(-np.eye(3), 3)
    assert dense.chol_reg(-np.eye(3), np.empty((3, 3)), 3, 1e-6) == -1.0


@pytest.mark.parametrize("k, n, r", [(3, 9, 6), (6, 24, 6), (2, 6, 4), (1, 1, 1)])
def test_kkt_work_arrays_tile_one_allocation_without_overlap(k, n, r):
    """kkt.solve's work arrays: zeroed, of the documented shapes, and disjoint (each view
    filled with its own number reads back only that number)."""
    from gfobench.kernels.kkt_work import work_arrays

    views = work_arrays(k, n, r)
    shapes = [(n,)] * 9 + [(n, r)] * 2 + [(k, 4, 4)] * 2 + [(r, r)] * 2 + [(r,)] * 4 + [(6,)]
    assert [v.shape for v in views] == shapes
    assert all(not v.any() for v in views)
    for i, v in enumerate(views):
        v[...] = i + 1
    assert all((v == i + 1).all() for i, v in enumerate(views))
    spans = sorted((v.ctypes.data, v.ctypes.data + v.nbytes) for v in views)
    assert all(a[1] == b[0] for a, b in pairwise(spans))  # adjacent: one block


@pytest.mark.parametrize("seed", range(10))
def test_chol_of_six_with_constant_bounds_is_the_general_loop_bit_for_bit(seed):
    """chol and chol_solve run their loops with n = 6 as a constant (unrolled); the
    general loops (``_chol``, ``_chol_solve`` called with n at run time) give the same
    bits, and both solve the system numpy solves."""
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((6, 6)) * 10.0 ** rng.uniform(-4, 4, 6)
    H = M @ M.T + 1e-8 * np.eye(6)
    b = rng.standard_normal(6)
    L6, Ln = H.copy(), H.copy()
    assert dense.chol(L6, 6) and dense._chol(Ln, 6)
    assert L6.tobytes() == Ln.tobytes()
    x6, xn = np.empty(6), np.empty(6)
    dense.chol_solve(L6, 6, b, x6)
    dense._chol_solve(Ln, 6, b, xn)
    assert x6.tobytes() == xn.tobytes()
    assert np.allclose(H @ x6, b, rtol=1e-6, atol=1e-6 * np.abs(H).max() * np.abs(x6).max())
    bad = H.copy()
    bad[3, 3] = -1.0
    assert not dense.chol(bad, 6)


@pytest.mark.parametrize("G", grasp_maps())
def test_range_basis_of_six_rows_with_constant_bounds_is_the_general_loop(G):
    """range_basis runs G's 6 rows as a constant (unrolled); the general loops
    (``_range_basis`` with m at run time) give the same rank and bits."""
    U6, Um = np.empty((6, 6)), np.empty((6, 6))
    assert dense.range_basis(G, U6, 1e-10) == dense._range_basis(G, Um, 1e-10, 6)
    assert U6.tobytes() == Um.tobytes()
