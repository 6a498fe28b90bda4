"""Li-Qin's saving against the number of fingers (the paper's claim: it grows with the
fingers and with time-varying contacts): for 3, 4, 6, 8, 10 fingers, all PCWF and all SFCE,
the on-line cost of the projection formed in full vs by Li-Qin's block inverse, and of the
whole BHM solve.  Stored as ``OUT/liqin.json``."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from gfobench import algorithms
from gfobench.algorithms.base import Deadline
from gfobench.algorithms.bhm_flow import full_projection, liqin_projection
from gfobench.algorithms.bhm_structure import balance_matrix, balance_rows, liqin_offline
from gfobench.bench.storage import write_json
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.paper import experiment_wrench
from gfobench.problems.problem import GraspProblem
from gfobench.problems.surfaces import Sphere

LIQIN = "liqin.json"
FINGERS = (3, 4, 6, 8, 10)
MODELS = ("PCWF", "SFCE")
REPEAT = 15


def sphere_hand(k: int, model: str) -> GraspProblem:
    """k fingers around a 110 mm sphere, alternating above and below the equator."""
    s = Sphere(0.110)
    contacts = []
    for i in range(k):
        sp = s.point(0.3 * (-1) ** i, 2 * np.pi * i / k)
        contacts.append(Contact(sp.position, sp.normal, ContactModel(model), 0.5,
                                0.01 if model == "SFCE" else None, sp.tangent))
    return GraspProblem(tuple(contacts), experiment_wrench(), name=f"{model}-{k}f")


def _median(f) -> float:
    f()
    t = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return float(np.median(t))


def _one(model: str, k: int, full_solver, lq_solver) -> dict:
    p = sphere_hand(k, model).prepare()
    off = liqin_offline(p)
    st = off.structure
    G, _ = balance_rows(p)
    B2 = balance_matrix(st, G)
    return {"model": model, "fingers": k, "l": st.l0 ** 2,
            "projection_full_s": _median(lambda: full_projection(st.B1, B2, Deadline(None))),
            "projection_liqin_s": _median(lambda: liqin_projection(off, B2)),
            "solve_full_s": _median(lambda: full_solver.solve(p, tol=1e-6)),
            "solve_liqin_s": _median(lambda: lq_solver.solve(p, tol=1e-6))}


def measure() -> list[dict]:
    full_solver, lq_solver = algorithms.get("bhm"), algorithms.get("bhm-liqin")
    return [_one(model, k, full_solver, lq_solver) for model in MODELS for k in FINGERS]


def collect(out: Path, rerun: bool, algs: list[str]) -> None:
    path = Path(out) / LIQIN
    if {"bhm", "bhm-liqin"} <= set(algs) and (rerun or not path.exists()):
        write_json({"rows": measure()}, path)
