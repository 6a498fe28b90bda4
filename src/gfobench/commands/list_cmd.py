"""``gfobench list``: algorithms, problem sets and tolerance settings."""

from __future__ import annotations

SET_DOC = {
    "paper": "the paper's grasps: Example 1 (singular) and the Section V experiment",
    "random": "force-closure grasps of 2-6 fingers on random objects, mixed contact models",
    "singular": "force-closure grasps of 3-6 fingers where HTL phase I is singular",
    "infeasible": "grasps that cannot hold their wrench",
    "trajectory": "the rolling experiment: 8 s at 1 kHz, 3 fingers (per-step latency)",
    "scaling": "force-closure grasps of 3, 4, 6, 8, 12, 16, 24, 30 contacts",
    "near-singular": "singular grasps perturbed by 1e-1 ... 1e-6, the trajectory's last second",
}


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("list", help="list algorithms, problem sets and settings",
                              description="List algorithms, problem sets and settings.")
    p.set_defaults(func=handle)


def handle(args) -> int:
    from gfobench import algorithms
    from gfobench.bench.settings import SETTINGS

    print("algorithms:")
    for a in algorithms.available():
        cls = algorithms.solver_class(a)
        print(f"  {a:<16} {cls.description}")
        print(f"  {'':<16}   warm start: {cls.warm_start}; stopping: {cls.stopping}")
        for o in cls.declared_options():
            print(f"  {'':<16}   option {o.describe()}")
    print("problem sets:")
    for s, doc in SET_DOC.items():
        print(f"  {s:<16} {doc}")
    print("settings:")
    for st in SETTINGS.values():
        limit = "own max_iter" if st.max_iter is None else f"max_iter {st.max_iter}"
        print(f"  {st.name:<16} tol {st.tol:g}, {limit}, time limit {st.time_limit:g} s: "
              f"{st.description}")
    return 0
