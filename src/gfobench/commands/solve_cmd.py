"""``gfobench solve FILE``: solve a problem file and print the forces, verified."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from gfobench.errors import UsageError
from gfobench.threads import limit_threads


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("solve", help="solve a problem file (JSON)",
                              description="Solve a problem file and print per-contact forces.")
    p.add_argument("file", help="problem file (one problem or a problem set)")
    p.add_argument("--algorithm", "-a", default="maxdet-kkt",
                   help="algorithm (default maxdet-kkt; see gfobench list)")
    p.add_argument("--tol", type=float, default=None, help="target accuracy in phi")
    p.add_argument("--max-iter", type=int, default=None, help="the algorithm's iteration cap")
    p.add_argument("--time-limit", type=float, default=None, help="seconds per solve")
    p.add_argument("--start", metavar="FILE", default=None,
                   help="warm start: a JSON list of forces x, or the output of solve --json")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="draw the grasp (contacts, friction cones, forces) and the solve's "
                        "convergence (one problem)")
    p.add_argument("--option", "-o", action="append", default=[], metavar="KEY=VALUE",
                   help="a solver option (see gfobench list); VALUE is read as JSON if it "
                        "parses (1e-3, true, [1, 2]), else as a string")
    p.add_argument("--json", action="store_true", help="print one JSON object (a list for a set)")
    p.set_defaults(func=handle)


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def parse_options(items: list[str]) -> dict:
    """``KEY=VALUE`` pairs; VALUE as JSON where it parses, else the plain string."""
    out: dict = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise UsageError(f"--option: expected KEY=VALUE, got {item!r}")
        try:
            value = json.loads(raw)
        except ValueError:
            value = raw
        out[key.strip()] = value
    return out


def read_start(path: str) -> np.ndarray:
    """Forces x from a JSON list, or from the "x" of ``gfobench solve --json`` output."""
    from gfobench.problems.io import read_json

    data = read_json(path)
    if isinstance(data, dict):
        data = data.get("x")
    try:
        x = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        x = np.empty(0)
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)):
        raise UsageError(f"--start {path}: expected a list of finite numbers (or an object "
                         "with \"x\")")
    return x


def solve_one(problem, solver, tol: float | None, max_iter: int | None,
              time_limit: float | None, start: np.ndarray | None = None,
              plot: str | None = None) -> dict:
    """Solve, verify (balance and cone, no reference needed) and report one problem."""
    from gfobench.verify import verify

    algorithm = solver.name
    problem.prepare()  # the grasp data, off the clock
    if start is not None and start.shape != (problem.n,):
        raise UsageError(f"--start: {start.size} numbers, but {problem.name} has "
                         f"n = {problem.n} force components")
    result = solver.solve(problem, start=start, tol=tol, max_iter=max_iter,
                          time_limit=time_limit)
    if plot is not None:
        from gfobench.report.grasp_plot import grasp_figure

        grasp_figure(problem, result, Path(plot))
    check = verify(problem, result, None, check_gap=False)
    x = result.x
    contacts = []
    if x is not None:
        fw = problem.forces_world(x)
        for i, (m, o) in enumerate(zip(problem.models, problem.lmi.offsets, strict=True)):
            xi = x[o : o + m.size]
            normal = float(xi[m.normal_slot])
            tangential = float(math.hypot(xi[0], xi[1])) if m.size > 1 else 0.0
            torsion = float(xi[3]) if m.size == 4 else 0.0
            contacts.append({"contact": i, "model": m.value, "normal": normal,
                             "tangential": tangential, "torsion": torsion,
                             "force_world": fw[i, :3].tolist()})
    return {
        "problem": problem.name,
        "algorithm": algorithm,
        "status": check.status,
        "message": result.message,
        "objective": _finite(result.objective),
        "iterations": result.iterations,
        "x": None if x is None else x.tolist(),
        "forces_world": None if x is None else problem.forces_world(x).tolist(),
        "contacts": contacts,
        "balance_residual": _finite(check.balance_residual),
        "cone_margin": _finite(check.cone_margin),
        "verified": check.verified,
        "time_s": result.time_s,
        "setup_s": result.setup_s,
        "solve_s": result.solve_s,
    }


def _print_human(rep: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(markup=False, highlight=False)  # user text verbatim
    obj = "inf" if rep["objective"] is None else f"{rep['objective']:.6f}"
    console.print(f"{rep['problem']}  algorithm {rep['algorithm']}  status "
                  f"{rep['status']}  iterations {rep['iterations']}  phi {obj}  "
                  f"time {rep['time_s'] * 1e3:.3f} ms")
    if rep["message"]:
        console.print(f"  {rep['message']}")
    if not rep["contacts"]:
        return
    t = Table("contact", "model", "normal [N]", "tangential [N]", "torsion [Nm]",
              "fx", "fy", "fz")
    for c in rep["contacts"]:
        t.add_row(str(c["contact"]), c["model"], f"{c['normal']:.4f}", f"{c['tangential']:.4f}",
                  f"{c['torsion']:.5f}", *(f"{v:.4f}" for v in c["force_world"]))
    console.print(t)
    console.print(f"  balance residual {rep['balance_residual']:.2e}   lambda_min(Q(x)) "
                  f"{rep['cone_margin']:.4e}   verified {rep['verified']}")


def handle(args) -> int:
    from gfobench import algorithms
    from gfobench.problems.io import load_problems

    # unknown name or option: one line, exit 2
    solver = algorithms.get(args.algorithm, **parse_options(args.option))
    limit_threads()  # the solver's libraries are loaded now: reach their pools too
    for flag, v in (("--tol", args.tol), ("--time-limit", args.time_limit)):
        if v is not None and not (v > 0 and math.isfinite(v)):
            raise UsageError(f"{flag} must be a positive number, got {v}")
    if args.max_iter is not None and args.max_iter < 1:
        raise UsageError(f"--max-iter must be >= 1, got {args.max_iter}")
    problems = load_problems(args.file)
    if args.plot is not None and len(problems) != 1:
        raise UsageError(f"--plot draws one problem; {args.file} holds {len(problems)}")
    if args.plot is not None:
        solver = algorithms.get(args.algorithm, **(parse_options(args.option)
                                                    | {"record": True}))
    start = read_start(args.start) if args.start else None
    reports = [solve_one(p, solver, args.tol, args.max_iter, args.time_limit, start, args.plot)
               for p in problems]
    if args.json:
        out = reports[0] if len(reports) == 1 else reports
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for rep in reports:
            _print_human(rep)
    ok = ("optimal", "feasible")
    return 0 if all(r["status"] in ok and r["verified"] for r in reports) else 1
