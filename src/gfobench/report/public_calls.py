"""The report's "Public calls on the user's clock": wall clock of ``gfobench.solve``,
``Solver.solve``, ``GraspController.step`` and ``solve_batch`` beside their kernels
(``OUT/public_calls.json``, measured by ``gfobench.bench.public_calls``)."""

from __future__ import annotations

import json
from pathlib import Path

from gfobench.report.format import md_table

PUBLIC_CALLS = "public_calls.json"


def _us(v: float) -> str:
    return f"{v:.1f}"


def _ratio(r: list[float]) -> str:
    return f"{r[0]:.2f} [{r[1]:.2f}, {r[2]:.2f}]"


def _big(r: list[float]) -> str:
    return f"{r[0]:.0f} [{r[1]:.0f}, {r[2]:.0f}]"


def public_calls_section(out: Path | None) -> str:
    path = None if out is None else Path(out) / PUBLIC_CALLS
    try:
        data = json.loads(path.read_text()) if path is not None and path.exists() else None
    except (OSError, ValueError):
        data = None
    if not data:
        return ""
    t = data["tables"]
    solves = [[name, _us(r["gfobench.solve"]), _us(r["Solver.solve"]), _us(r["kernel"]),
               _us(r["gfobench.solve"] - r["kernel"]), _ratio(r["wall / kernel"]),
               f"{r['cvxpy-clarabel'] / 1e3:.2f}",
               _big(r["cvxpy / gfobench.solve"]), f"{r['newton steps (median)']:g}",
               _ratio(r["A/A"])]
              for name, r in ((k, t[k]) for k in ("3 PCWF solve", "6 SFCE solve"))]
    steps = [[name, _us(r["step median"]), _us(r["step p99"]), _us(r["kernel median"]),
              _us(r["step median"] - r["kernel median"]), _ratio(r["wall / kernel"]),
              f"{r['cvxpy solve / step median']:.0f}",
              f"{r['cvxpy solve / step p99']:.0f}"]
             for name, r in ((k, t[k]) for k in ("3 PCWF step", "6 SFCE step"))]
    b = t["batch 1000 x 3"]
    batch = [[_us(b["per grasp, solve_batch us"]), _us(b["per grasp, parallel us"]),
              _us(b["per grasp, kernel us"]), _ratio(b["solve_batch / kernel"]),
              _ratio(b["parallel speed-up"]), str(b["threads"]),
              *((_ratio(b["two-process ceiling"]), _ratio(b["parallel / ceiling"]))
                if "two-process ceiling" in b else ("-", "-"))]]
    return "\n".join([
        "## Public calls on the user's clock", "",
        "`time.perf_counter()` around each public call after a warm-up (maxdet-kkt, tol "
        f"{data['tol']:g}, BLAS single-threaded), interleaved with its compiled kernel in a "
        f"fresh random order ({data['rounds']} rounds); ratios are medians over rounds "
        "with 95 % bootstrap intervals.  The kernel A/A row (the kernel timed twice under "
        "two names) is the noise floor.  kernel: the compiled Newton alone (a step: with the "
        "grasp map and the claim's check); harness = wall - kernel: argument checks, the "
        "claim's check, the result object and the dispatch.  Times in us; cvxpy-clarabel "
        "through one reused solver on the same grasps, in ms.", "",
        md_table(["Solve (cold)", "gfobench.solve", "Solver.solve (reused)", "kernel",
                  "harness", "wall / kernel", "cvxpy-clarabel [ms]", "cvxpy / solve",
                  "Newton steps", "A/A"], solves), "",
        "`GraspController.step` along the rolling trajectory (every 4th of its 8,001 "
        "steps, warm), against `kernels.control.step_packed` (the compiled call it makes) "
        "with its own warm state:", "",
        md_table(["Step (warm)", "median", "p99", "kernel median", "harness",
                  "wall / kernel",
                  "cvxpy solve / median", "cvxpy solve / p99"], steps), "",
        "`solve_batch` of 1,000 random three-finger grasps given as a list (fresh "
        "problems, mixed contact models), against the Newton kernel called grasp by grasp "
        "on one core; the parallel speed-up beside the host's ceiling at that time (two "
        "processes each running the serial batch at once: 2 x serial / their time; this "
        "shared VM's second core is at times slower, and no threading beats it):", "",
        md_table(["per grasp", "parallel=True", "kernel", "batch / kernel",
                  "parallel speed-up", "threads", "two-process ceiling",
                  "parallel / ceiling"], batch),
    ])
