"""``gfobench inspect FILE [--json]``: the grasp analysis of a problem file."""

from __future__ import annotations

import json
import sys


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "inspect", help="grasp analysis of a problem file (JSON)",
        description="Contacts, models, n, rank of G, internal forces, force closure and "
                    "singularity of every problem in a file.")
    p.add_argument("file", help="problem file (one problem or a problem set)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (a list for a problem set)")
    p.set_defaults(func=handle)


MAX_G_COLUMNS = 24  # wider G only with --json


def _fmt(values: list, digits: int = 6) -> list[str]:
    """Numbers to text, round-off below 1e-12 of the largest shown as 0."""
    big = max((abs(v) for v in values), default=0.0)
    return [f"{(0.0 if abs(v) <= 1e-12 * big else v):.{digits}g}" for v in values]


def _print_human(rep: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(file=sys.stdout, markup=False, highlight=False)
    yes = {True: "yes", False: "no"}
    t = Table(title=rep["name"], show_header=False, title_justify="left")
    t.add_column("quantity", style="bold")
    t.add_column("value")
    models = ", ".join(rep["models"])
    t.add_row("contacts", f"{rep['contacts']} ({models})")
    t.add_row("n (force components)", str(rep["n"]))
    t.add_row("rank G", str(rep["rank_G"]))
    t.add_row("internal forces (dim)", str(rep["internal_dim"]))
    t.add_row("force closure", f"{yes[rep['force_closure']]} "
                               f"(margin {rep['closure_margin']:.4g})")
    t.add_row("singular (HTL phase I)", yes[rep["singular"]])
    t.add_row("G x = f_o solvable", f"{yes[rep['balance_feasible']]} "
                                    f"(residual {rep['balance_residual']:.2e})")
    t.add_row("lambda_min(G~0)", f"{rep['lambda_min_G0']:.6g}")
    t.add_row("wrench f_o", "  ".join(_fmt(rep["wrench"])))
    t.add_row("x0", "  ".join(_fmt(rep["x0"])))
    console.print(t)
    if rep["n"] > MAX_G_COLUMNS:
        console.print(f"G is 6 x {rep['n']}: see --json")
        return
    g = Table(title="G (6 x n)", show_header=False, title_justify="left")
    for _ in range(rep["n"]):
        g.add_column(justify="right")
    flat = [v for row in rep["G"] for v in row]
    text = _fmt(flat, 4)
    for r in range(6):
        g.add_row(*text[r * rep["n"] : (r + 1) * rep["n"]])
    console.print(g)

def handle(args) -> int:
    from gfobench.problems.analysis import inspect_problem
    from gfobench.problems.io import is_problem_set, problems_from_json, read_json

    data = read_json(args.file)
    reports = [inspect_problem(p) for p in problems_from_json(data, str(args.file))]
    if args.json:
        out = reports if is_problem_set(data) else reports[0]
        json.dump(out, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        for rep in reports:
            _print_human(rep)
    return 0
