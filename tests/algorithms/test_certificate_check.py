"""The compiled certificate check (gfobench.certificate.check_certificate) decides like its
numpy oracle on certificates, their perturbations and random vectors, every contact model."""

from __future__ import annotations

import numpy as np
import pytest

import gfobench
from gfobench.certificate import check_certificate
from gfobench.problems.fuzz_wide import wide_grasps
from gfobench.problems.generators import generate
from oracles.certificate import check_certificate_numpy


def candidates(p, rng):
    """Random w, and near a certificate: w, its scalings, small and sign perturbations."""
    out = list(rng.normal(size=(40, 6)))
    r = gfobench.solve(p)
    if r.certificate is not None and r.status == "infeasible":
        w = r.certificate
        out += [w, -w, 1e6 * w, 1e-6 * w]
        out += [w + s * rng.normal(size=6) * np.linalg.norm(w) for s in (1e-12, 1e-9, 1e-6,
                                                                        1e-3)
                for _ in range(5)]
    out += [np.zeros(6), np.full(6, np.nan), np.array([np.inf, 0, 0, 0, 0, 0])]
    return out


def problems(set_name):
    if set_name == "wide fuzz":  # mixed models, clusters, extreme wrenches and mu
        return [p for _, p in wide_grasps(60, seed=5)]
    return generate(set_name, 25, seed=3)


@pytest.mark.parametrize("set_name", ["infeasible", "random", "singular", "wide fuzz"])
def test_compiled_check_agrees_with_numpy(set_name):
    rng = np.random.default_rng(4)
    seen = {True: 0, False: 0}
    for p in problems(set_name):
        for w in candidates(p, rng):
            got = check_certificate(p, w)
            assert got == check_certificate_numpy(p, w), (p.name, w)
            seen[got] += 1
    assert seen[False] > 0
    if set_name == "infeasible":
        assert seen[True] > 25  # each grasp's certificate and its scalings at least


def test_the_compiled_solve_checks_its_own_certificate():
    """kernels.control.solve_checked's verdict of an infeasible claim is the oracle's
    decision on its w: HOLDS where it passes, CERT_REFUTED for the negated w."""
    from gfobench.kernels import kkt
    from gfobench.kernels.claims import (
        CERT_REFUTED,
        CHECK_SIZE,
        HOLDS,
        I_VERDICT,
        certificate_holds,
    )
    from gfobench.kernels.control import solve_checked

    count = 0
    for p in generate("infeasible", 15, seed=11) + [q for _, q in wide_grasps(80, seed=2)]:
        fl = p.flat
        x, nu, w = np.zeros(p.n), np.empty(6), np.empty(6)
        info, chk = np.empty(kkt.INFO_SIZE), np.empty(CHECK_SIZE)
        solve_checked(p.G, p.wrench, p.weights, p.positions, fl.model, fl.mu, fl.c, fl.off,
                      fl.tau, x, 1e-9, 100, np.inf, np.empty((0, 0)), nu, w, info, chk)
        if info[kkt.I_STATUS] not in (kkt.INFEASIBLE_RANGE, kkt.INFEASIBLE_CONE):
            continue
        count += 1
        assert chk[I_VERDICT] == (HOLDS if check_certificate_numpy(p, w) else CERT_REFUTED)
        assert not certificate_holds(p.G, p.wrench, fl.model, fl.mu, fl.c, fl.off, -w,
                                     1e-9, 64 * 2.0**-52)
    assert count >= 15
