"""kkt_step's Newton system: the unrolled loops of r = 6 give the bits of the general
loops, and both are the matrices numpy forms; dense.col_dot likewise."""

from __future__ import annotations

import numpy as np
import pytest

from gfobench.kernels import kkt_step
from gfobench.kernels.dense import col_dot


def _system_data(seed: int, sizes: tuple[int, ...], r: int = 6):
    rng = np.random.default_rng(seed)
    off = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    n, k = int(off[-1]), len(sizes)
    Hb = np.zeros((k, 4, 4))
    for i, s in enumerate(sizes):  # symmetric positive definite blocks, mixed magnitudes
        M = rng.standard_normal((s, s)) * 10.0 ** rng.uniform(-3, 3)
        Hb[i, :s, :s] = M @ M.T + 1e-3 * np.eye(s)
    At = rng.standard_normal((n, r)) * 10.0 ** rng.uniform(-2, 2, (n, 1))
    return off, Hb, At, rng.standard_normal(n), rng.standard_normal(r)


@pytest.mark.parametrize("sizes", [(3, 3, 3), (4,) * 6, (1, 3, 4, 3), (4, 4), (3,) * 9])
def test_the_unrolled_system_of_six_rows_is_the_general_one_bit_for_bit(sizes):
    for seed in range(20):
        off, Hb, At, x, beta = _system_data(seed, sizes)
        n = At.shape[0]
        outs = []
        for system in (kkt_step._system, kkt_step._system6):
            Z, S, rp = np.full((n, 6), np.nan), np.full((6, 6), np.nan), np.empty(6)
            system(off, Hb, At, x, beta, Z, S, rp)
            outs.append((Z, np.tril(S), rp))
        for a, b in zip(*outs, strict=True):
            assert a.tobytes() == b.tobytes()
        Hinv = np.zeros((n, n))
        for i in range(len(sizes)):
            o, o1 = off[i], off[i + 1]
            Hinv[o:o1, o:o1] = Hb[i, :o1 - o, :o1 - o]
        Z, S, rp = outs[0]
        assert np.allclose(Z, Hinv @ At, rtol=1e-12, atol=1e-12 * np.abs(Hinv @ At).max())
        SA = At.T @ Hinv @ At
        assert np.allclose(S, np.tril(SA), rtol=1e-10, atol=1e-12 * np.abs(SA).max())
        assert np.allclose(rp, At.T @ x - beta, rtol=1e-12, atol=1e-12)


def test_schur_takes_the_general_loops_below_full_rank():
    off, Hb, At, x, beta = _system_data(3, (3, 3, 3), r=4)
    Z, S, rp = np.empty((9, 4)), np.empty((4, 4)), np.empty(4)
    rpn, xn = kkt_step.schur(off, Hb, At, x, beta, Z, S, rp)
    assert np.allclose(np.tril(S), np.tril(At.T @ Z), rtol=1e-12, atol=1e-12)
    assert rpn == pytest.approx(np.linalg.norm(At.T @ x - beta)) and xn == pytest.approx(x @ x)


@pytest.mark.parametrize("r", [6, 5, 1, 0])
def test_col_dot_sums_in_row_order(r):
    rng = np.random.default_rng(r)
    A, v = rng.standard_normal((r, 7)) * 1e3, rng.standard_normal(r)
    for q in range(7):
        s = 0.25
        for j in range(r):  # the same sums, in the same order, in Python's doubles
            s += A[j, q] * v[j]
        assert col_dot(A, v, q, 0.25) == s
