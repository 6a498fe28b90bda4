"""Benchmark metrics: pure functions over arrays that validate their inputs.

- Shifted geometric mean (Achterberg, *Constraint Integer Programming*, PhD thesis, TU Berlin
  2007, sec. A.3; Mittelmann's benchmarks; qpbenchmark ``shgeom``):
  ``sgm(v, sh) = exp(mean(log(v + sh))) - sh``, then divided by the best algorithm's value.
- Percentiles: numpy's default linear interpolation (Hyndman and Fan 1996, definition 7).
- Performance profiles (Dolan and More, "Benchmarking optimization software with
  performance profiles", Math. Program. 91:201-213, 2002): with t[p, s] the cost of solver s
  on problem p (inf when it failed) and r[p, s] = t[p, s] / min_s t[p, s], the profile of s is
  rho_s(tau) = |{p : r[p, s] <= tau}| / |P|.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np


def _values(values: Sequence[float] | np.ndarray, name: str = "values") -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-d sequence, got shape {v.shape}")
    if np.isnan(v).any():
        raise ValueError(f"{name} contains NaN")
    return v


def shifted_geometric_mean(values: Sequence[float] | np.ndarray, shift: float) -> float:
    """exp(mean(log(v + shift))) - shift, for finite v >= 0 and shift >= 0 (v > 0 if 0)."""
    v = _values(values)
    if not np.isfinite(shift) or shift < 0:
        raise ValueError(f"shift must be finite and >= 0, got {shift}")
    if not np.all(np.isfinite(v)) or (v < 0).any():
        raise ValueError("values must be finite and >= 0")
    if shift == 0 and (v == 0).any():
        raise ValueError("values must be > 0 when shift is 0")
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def normalized_sgm(groups: Mapping[str, Sequence[float]], shift: float,
                   among: Sequence[str] | None = None) -> dict[str, float]:
    """The shifted geometric mean of each group divided by the smallest one (best = 1);
    with ``among``, by the smallest of those groups only (when any of them is present)."""
    if not groups:
        raise ValueError("groups must not be empty")
    sgm = {k: shifted_geometric_mean(v, shift) for k, v in groups.items()}
    pool = [sgm[k] for k in (among or ()) if k in sgm] or list(sgm.values())
    best = min(pool)
    if best <= 0:
        raise ValueError("the best shifted geometric mean is 0: use a positive shift")
    return {k: s / best for k, s in sgm.items()}


def percentile(values: Sequence[float] | np.ndarray, q: float) -> float:
    """The q-th percentile (0 <= q <= 100), linear interpolation; inf values allowed."""
    v = _values(values)
    if not 0 <= q <= 100:
        raise ValueError(f"q must be in [0, 100], got {q}")
    if np.isinf(v).any():  # np.percentile turns inf - inf into nan; sort-based instead
        v = np.sort(v)
        pos = q / 100 * (v.size - 1)
        lo, hi = int(np.floor(pos)), int(np.ceil(pos))
        if lo == hi or v[lo] == v[hi]:
            return float(v[lo])
        return float(v[lo] + (pos - lo) * (v[hi] - v[lo]))
    return float(np.percentile(v, q))


@dataclass(frozen=True)
class PerformanceProfile:
    """Dolan-More profile data: ``ratios[p, s]`` and the step function of each solver."""

    solvers: tuple[str, ...]
    ratios: np.ndarray  # (problems, solvers), inf where the solver failed

    def rho(self, tau: float | np.ndarray) -> np.ndarray:
        """rho_s(tau) for every solver: shape (solvers,) or (len(tau), solvers)."""
        t = np.asarray(tau, dtype=float)
        r = self.ratios
        if r.shape[0] == 0:
            out = np.zeros((t.size, r.shape[1]))
            return out[0] if t.ndim == 0 else out
        out = (r[None, :, :] <= t.reshape(-1, 1, 1)).mean(axis=1)
        return out[0] if t.ndim == 0 else out

    def steps(self, solver: str) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoints (tau, rho_s(tau)) of one solver's step function, tau ascending from 1."""
        j = self.solvers.index(solver)
        r = np.sort(self.ratios[:, j])
        n = r.size
        taus = np.unique(np.concatenate(([1.0], r[np.isfinite(r)])))
        if n == 0:
            return taus, np.zeros_like(taus)
        return taus, np.searchsorted(r, taus, side="right") / n


def performance_profile(costs: np.ndarray, solvers: Sequence[str]) -> PerformanceProfile:
    """Profile data from ``costs[p, s]`` (> 0, inf = failed); problems no solver solved
    are dropped (their ratio is undefined)."""
    t = np.asarray(costs, dtype=float)
    if t.ndim != 2 or t.shape[1] != len(solvers) or t.shape[0] == 0:
        raise ValueError(f"costs must be (problems, {len(solvers)}), got shape {t.shape}")
    if np.isnan(t).any() or (t <= 0).any():
        raise ValueError("costs must be > 0 (inf for a failure), without NaN")
    best = t.min(axis=1)
    keep = np.isfinite(best)
    t, best = t[keep], best[keep]
    ratios = t / best[:, None] if t.size else np.zeros((0, len(solvers)))
    return PerformanceProfile(tuple(solvers), ratios)
