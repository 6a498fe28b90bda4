"""The public calls on the user's clock: wall clock of ``gfobench.solve``,
``Solver.solve``, ``GraspController.step`` and ``solve_batch`` beside their kernels
(``OUT/public_calls.json``, measured by ``gfobench.bench.public_calls``), rendered once
here: the report's section (``public_calls_section``) and the summary of ``OUT/README.md``
(``summary_lines``, report/provenance.py)."""

from __future__ import annotations

from pathlib import Path

from gfobench.report.format import md_table, read_json

PUBLIC_CALLS = "public_calls.json"
SOLVES = ("3 PCWF solve", "6 SFCE solve")
STEPS = ("3 PCWF step", "6 SFCE step")
#: the solves' two conditions: (label, key in a solve's table; None: its top level)
CONDITIONS = (("back-to-back", "back-to-back"), ("after other calls", None))


def load(out: Path | None) -> dict | None:
    """The stored ``public_calls.json`` of ``out``, or None (absent or unreadable)."""
    return None if out is None else read_json(Path(out) / PUBLIC_CALLS)


def _us(v: float) -> str:
    return f"{v:.1f}"


def _ratio(r: list[float]) -> str:
    return f"{r[0]:.2f} [{r[1]:.2f}, {r[2]:.2f}]"


def _big(r: list[float]) -> str:
    return f"{r[0]:.0f} [{r[1]:.0f}, {r[2]:.0f}]"


def _solve_rows(t: dict) -> list[tuple[str, str, dict]]:
    """(grasp, condition, table) of every stored solve table (a run from before the
    back-to-back timing has only the other)."""
    rows = []
    for name in SOLVES:
        for label, key in CONDITIONS:
            r = t[name] if key is None else t[name].get(key)
            if r:
                rows.append((name.removesuffix(" solve"), label, r))
    return rows


def ceiling(b: dict) -> str:
    """The host's two-process ceiling beside the batch's speed-up (runs that measured it)."""
    if "two-process ceiling" not in b:
        return ""
    c, e = b["two-process ceiling"], b["parallel / ceiling"]
    return (f"; two processes at once: {_ratio(c)}x (the host's ceiling then), "
            f"parallel / ceiling {_ratio(e)}")


def public_calls_section(out: Path | None) -> str:
    data = load(out)
    if not data:
        return ""
    t = data["tables"]
    steps = {k.removesuffix(" solve"): t[k]["newton steps (median)"] for k in SOLVES}
    solves = [[grasp, label, _us(r["gfobench.solve"]), _us(r["Solver.solve"]),
               _us(r["kernel"]), _us(r["gfobench.solve"] - r["kernel"]),
               _ratio(r["wall / kernel"]), f"{r['cvxpy-clarabel'] / 1e3:.2f}",
               _big(r["cvxpy / gfobench.solve"]), f"{steps[grasp]:g}", _ratio(r["A/A"])]
              for grasp, label, r in _solve_rows(t)]
    step_rows = [[name, _us(r["step median"]), _us(r["step p99"]), _us(r["kernel median"]),
              _us(r["step median"] - r["kernel median"]), _ratio(r["wall / kernel"]),
              f"{r['cvxpy solve / step median']:.0f}",
              f"{r['cvxpy solve / step p99']:.0f}"]
             for name, r in ((k, t[k]) for k in STEPS)]
    b = t["batch 1000 x 3"]
    batch = [[_us(b["per grasp, solve_batch us"]), _us(b["per grasp, parallel us"]),
              _us(b["per grasp, kernel us"]), _ratio(b["solve_batch / kernel"]),
              _ratio(b["parallel speed-up"]), str(b["threads"]),
              *((_ratio(b["two-process ceiling"]), _ratio(b["parallel / ceiling"]))
                if "two-process ceiling" in b else ("-", "-"))]]
    both = any("back-to-back" in t[k] for k in SOLVES)  # (older runs: one condition)
    return "\n".join([
        "## Public calls on the user's clock", "",
        "`time.perf_counter()` around each public call after a warm-up (maxdet-kkt, tol "
        f"{data['tol']:g}, BLAS single-threaded), beside its compiled kernel, the calls in "
        f"a fresh random order in each of {data['rounds']} rounds; ratios are medians over "
        "rounds with 95 % bootstrap intervals.  The kernel A/A column (the kernel timed "
        "twice under two names) is the noise floor.  kernel: the compiled Newton alone (a "
        "step: with the grasp map and the claim's check); harness = wall - kernel: "
        "argument checks, the claim's check, the result object and the dispatch.  Times "
        "in us; cvxpy-clarabel through one reused solver on the same grasps, in ms.  "
        + ("The solves twice: back-to-back (each call on the 12 grasps in a row, as a loop "
           "of solves runs) and after other calls (each call interleaved with the other "
           "four, cvxpy's milliseconds of Python among them: the caches cold)." if both else
           "Each solve interleaved with the other four calls."), "",
        md_table(["Solve (cold start)", "timed", "gfobench.solve", "Solver.solve (reused)",
                  "kernel", "harness", "wall / kernel", "cvxpy-clarabel [ms]",
                  "cvxpy / solve", "Newton steps", "A/A"], solves), "",
        "`GraspController.step` along the rolling trajectory (every 4th of its 8,001 "
        "steps, warm), against `kernels.control.step_packed` (the compiled call it makes) "
        "with its own warm state; cvxpy's solve: "
        + ("the faster of its two timings:" if both else "as timed above:"), "",
        md_table(["Step (warm)", "median", "p99", "kernel median", "harness",
                  "wall / kernel",
                  "cvxpy solve / median", "cvxpy solve / p99"], step_rows), "",
        "`solve_batch` of 1,000 random three-finger grasps given as a list (fresh "
        "problems, mixed contact models), against the Newton kernel called grasp by grasp "
        "on one core; the parallel speed-up beside the host's ceiling at that time (two "
        "processes each running the serial batch at once: 2 x serial / their time; this "
        "shared VM's second core is at times slower, and no threading beats it):", "",
        md_table(["per grasp", "parallel=True", "kernel", "batch / kernel",
                  "parallel speed-up", "threads", "two-process ceiling",
                  "parallel / ceiling"], batch),
    ])


def summary_lines(data: dict) -> list[str]:
    """The table of ``OUT/README.md``: one line per public call and condition."""
    t = data["tables"]
    lines = ["| call | wall clock [us] | kernel [us] | harness [us] | wall / kernel [95 %] "
             "| vs cvxpy-clarabel |",
             "|---|---|---|---|---|---|"]
    for grasp, label, r in _solve_rows(t):
        lines.append(f"| `gfobench.solve`, {grasp} (cold start, {label}) | "
                     f"{_us(r['gfobench.solve'])} | {_us(r['kernel'])} | "
                     f"{_us(r['gfobench.solve'] - r['kernel'])} | {_ratio(r['wall / kernel'])} "
                     f"| {_big(r['cvxpy / gfobench.solve'])}x faster |")
    for k in STEPS:
        r = t[k]
        lines.append(f"| `GraspController.step`, {k} (median / p99) | {_us(r['step median'])} "
                     f"/ {_us(r['step p99'])} | {_us(r['kernel median'])} | "
                     f"{_us(r['step median'] - r['kernel median'])} | "
                     f"{_ratio(r['wall / kernel'])} | cvxpy solve / median "
                     f"{r['cvxpy solve / step median']:.0f}, / p99 "
                     f"{r['cvxpy solve / step p99']:.0f} |")
    b = t["batch 1000 x 3"]
    lines.append(f"| `solve_batch`, 1,000 x 3 fingers, per grasp | "
                 f"{_us(b['per grasp, solve_batch us'])} | {_us(b['per grasp, kernel us'])} | "
                 f"{_us(b['per grasp, solve_batch us'] - b['per grasp, kernel us'])} | "
                 f"{_ratio(b['solve_batch / kernel'])} | parallel=True: "
                 f"{_ratio(b['parallel speed-up'])}x on {b['threads']} threads{ceiling(b)} |")
    aa = t["3 PCWF solve"]["A/A"]
    return lines + ["", f"Kernel A/A (noise floor): {aa[0]:.3f} [{aa[1]:.3f}, {aa[2]:.3f}]; "
                    f"{data['rounds']} rounds, the calls in a fresh random order in each."]
