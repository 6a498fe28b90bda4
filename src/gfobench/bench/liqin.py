"""Li-Qin's saving against the number of fingers (the paper's claim: it grows with the
fingers and with time-varying contacts): for 3, 4, 6, 8, 10 fingers, all PCWF and all SFCE,
the on-line cost of the projection formed in full vs by Li-Qin's block inverse, and of the
whole BHM solve.  Stored as ``OUT/liqin.json``."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from gfobench import algorithms
from gfobench.algorithms.base import Deadline
from gfobench.algorithms.drivers.bhm_flow import full_projection, liqin_projection
from gfobench.algorithms.drivers.bhm_structure import balance_matrix, balance_rows, liqin_offline
from gfobench.bench.config import LIQIN_REPEAT
from gfobench.bench.stats import rotation
from gfobench.bench.store.storage import write_json
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.paper import experiment_wrench
from gfobench.problems.problem import GraspProblem
from gfobench.problems.surfaces import Sphere

LIQIN = "liqin.json"
FINGERS = (3, 4, 6, 8, 10)
MODELS = ("PCWF", "SFCE")
REPEAT = LIQIN_REPEAT
#: the paper's reference [39]: two soft fingers rolling, Li-Qin's projection 3 s -> 0.08 s
REF39_MODEL, REF39_FINGERS = "SFCE", 2
REF39 = {"model": REF39_MODEL, "fingers": REF39_FINGERS, "full_s": 3.0, "liqin_s": 0.08}


def sphere_hand(k: int, model: str) -> GraspProblem:
    """k fingers around a 110 mm sphere, alternating above and below the equator."""
    s = Sphere(0.110)
    contacts = []
    for i in range(k):
        sp = s.point(0.3 * (-1) ** i, 2 * np.pi * i / k)
        contacts.append(Contact(sp.position, sp.normal, ContactModel(model), 0.5,
                                0.01 if model == "SFCE" else None, sp.tangent))
    return GraspProblem(tuple(contacts), experiment_wrench(), name=f"{model}-{k}f")


def interleaved(fs: dict[str, Callable[[], object]], repeat: int = REPEAT
                ) -> dict[str, list[float]]:
    """Each callable timed ``repeat`` times, in turn, the order rotated per repetition
    (after one untimed call each)."""
    for f in fs.values():
        f()
    names = list(fs)
    out: dict[str, list[float]] = {n: [] for n in names}
    for r in range(repeat):
        for n in rotation(names, r):
            t0 = time.perf_counter()
            fs[n]()
            out[n].append(time.perf_counter() - t0)
    return out


def _one(model: str, k: int, full_solver, lq_solver, repeat: int) -> dict:
    p = sphere_hand(k, model).prepare()
    off = liqin_offline(p)
    st = off.structure
    G, _ = balance_rows(p)
    B2 = balance_matrix(st, G)
    proj = interleaved({"full": lambda: full_projection(st.B1, B2, Deadline(None)),
                        "liqin": lambda: liqin_projection(off, B2)}, repeat)
    solve = interleaved({"full": lambda: full_solver.solve(p, tol=1e-6),
                         "liqin": lambda: lq_solver.solve(p, tol=1e-6)}, repeat)
    statuses = {str(full_solver.solve(p, tol=1e-6).status),
                str(lq_solver.solve(p, tol=1e-6).status)}
    return {"model": model, "fingers": k, "l": st.l0 ** 2,
            "projection_full_s": float(np.median(proj["full"])),
            "projection_liqin_s": float(np.median(proj["liqin"])),
            "solve_full_s": float(np.median(solve["full"])),
            "solve_liqin_s": float(np.median(solve["liqin"])),
            "solve_status": ",".join(sorted(statuses)),
            "samples": {"projection_full_s": proj["full"], "projection_liqin_s": proj["liqin"],
                        "solve_full_s": solve["full"], "solve_liqin_s": solve["liqin"]}}


def measure(repeat: int = REPEAT) -> list[dict]:
    """Every row, each time the median of ``repeat`` interleaved calls."""
    full_solver, lq_solver = algorithms.get("bhm"), algorithms.get("bhm-liqin")
    rows = [_one(REF39_MODEL, REF39_FINGERS, full_solver, lq_solver, repeat)
            | {"ref39": REF39}]
    return rows + [_one(model, k, full_solver, lq_solver, repeat) for model in MODELS
                   for k in FINGERS]


def collect(out: Path, rerun: bool, algs: list[str], repeat: int = REPEAT) -> None:
    path = Path(out) / LIQIN
    if {"bhm", "bhm-liqin"} <= set(algs) and (rerun or not path.exists()):
        write_json({"rows": measure(repeat), "repeat": repeat}, path)
