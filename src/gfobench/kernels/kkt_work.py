"""The work arrays of kkt.solve, zeroed, as views of one allocation (a Newton solve of a
few microseconds paid some twenty allocations for them before)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def work_arrays(k, n, r):
    """kkt.solve's work arrays, zeroed, as views of one allocation: n-vectors z, dz, g, y, a,
    xt, zt, eb, ew; Z and At (n x r); H_i^-1 at x in Hb, at the trial x in Ht (k x 4 x 4);
    S, S0 (r x r); r-vectors rp, nu, dn, nt; col (6)."""
    W = np.zeros(9 * n + 2 * n * r + 32 * k + 2 * r * r + 4 * r + 6)
    o = 9 * n
    Z = W[o:o + n * r].reshape((n, r))
    At = W[o + n * r:o + 2 * n * r].reshape((n, r))
    o += 2 * n * r
    Hb = W[o:o + 16 * k].reshape((k, 4, 4))
    Ht = W[o + 16 * k:o + 32 * k].reshape((k, 4, 4))
    o += 32 * k
    S = W[o:o + r * r].reshape((r, r))
    S0 = W[o + r * r:o + 2 * r * r].reshape((r, r))
    o += 2 * r * r
    return (W[:n], W[n:2 * n], W[2 * n:3 * n], W[3 * n:4 * n], W[4 * n:5 * n],
            W[5 * n:6 * n], W[6 * n:7 * n], W[7 * n:8 * n], W[8 * n:9 * n], Z, At, Hb, Ht,
            S, S0, W[o:o + r], W[o + r:o + 2 * r], W[o + 2 * r:o + 3 * r],
            W[o + 3 * r:o + 4 * r], W[o + 4 * r:o + 4 * r + 6])
