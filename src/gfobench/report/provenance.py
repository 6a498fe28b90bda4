"""``OUT/README.md``: where every figure of a results directory comes from, generated from
the stored metadata alone (the run's ``metadata.json``, the fuzz runs' ``run.json``, the
closed loop's ``sim/summary.json``, ``public_calls.json``): command, commit, date, machine,
duration, and the headline numbers with their intervals."""

from __future__ import annotations

import json
from pathlib import Path

README = "README.md"


def _json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text()) if path.exists() else None
    except (OSError, ValueError):
        return None


def _commit(c: str | None) -> str:
    return (c or "unknown")[:10]


def _command(c: str | None, width: int = 160) -> str:
    c = c or "?"
    return c if len(c) <= width else c[:width] + " ..."


def _run_section(out: Path, noise: str = "") -> list[str]:
    meta = _json(out / "metadata.json") or {}
    runs = meta.get("runs") or []
    if not runs:
        return []
    r = runs[-1]
    mins = r.get("elapsed_s", 0.0) / 60.0
    return ["## The benchmark run", "",
            f"- command: `{r.get('command', '?')}` at commit {_commit(r.get('git_commit'))}, "
            f"{r.get('date', '?')}; {'finished' if r.get('finished') else 'not finished'} "
            f"in {mins:.0f} min",
            f"- machine: {r.get('cpu', '?')}, {r.get('cpu_count', '?')} cores, Python "
            f"{r.get('python', '?')}, BLAS single-threaded",
            f"- {r.get('rows', 0):,} timed solves, {r.get('trajectory_rows', 0):,} trajectory "
            "steps; the report: `report.md` (rebuilt by `gfobench report DIR`)",
            *([noise] if noise else []), ""]


def _ratio(r: list[float]) -> str:
    return f"{r[0]:.0f} [{r[1]:.0f}, {r[2]:.0f}]"


def _public_section(out: Path) -> list[str]:
    data = _json(out / "public_calls.json")
    if not data:
        return []
    t = data["tables"]
    lines = ["## The public calls on the user's clock (from `public_calls.json`)", "",
             "| call | wall clock [us] | kernel [us] | harness [us] | wall / kernel [95 %] "
             "| vs cvxpy-clarabel |",
             "|---|---|---|---|---|---|"]
    for k in ("3 PCWF solve", "6 SFCE solve"):
        r = t[k]
        w = r["wall / kernel"]
        lines.append(f"| `gfobench.solve`, {k} (cold) | {r['gfobench.solve']:.1f} | "
                     f"{r['kernel']:.1f} | {r['gfobench.solve'] - r['kernel']:.1f} | "
                     f"{w[0]:.2f} [{w[1]:.2f}, {w[2]:.2f}] | "
                     f"{_ratio(r['cvxpy / gfobench.solve'])}x faster |")
    for k in ("3 PCWF step", "6 SFCE step"):
        r = t[k]
        w = r["wall / kernel"]
        lines.append(f"| `GraspController.step`, {k} (median / p99) | {r['step median']:.1f} "
                     f"/ {r['step p99']:.1f} | {r['kernel median']:.1f} | "
                     f"{r['step median'] - r['kernel median']:.1f} | {w[0]:.2f} "
                     f"[{w[1]:.2f}, {w[2]:.2f}] | cvxpy solve / median "
                     f"{r['cvxpy solve / step median']:.0f}, / p99 "
                     f"{r['cvxpy solve / step p99']:.0f} |")
    b = t["batch 1000 x 3"]
    w, sp = b["solve_batch / kernel"], b["parallel speed-up"]
    lines += [f"| `solve_batch`, 1,000 x 3 fingers, per grasp | "
              f"{b['per grasp, solve_batch us']:.1f} | {b['per grasp, kernel us']:.1f} | "
              f"{b['per grasp, solve_batch us'] - b['per grasp, kernel us']:.1f} | "
              f"{w[0]:.2f} [{w[1]:.2f}, {w[2]:.2f}] | "
              f"parallel=True: {sp[0]:.2f} [{sp[1]:.2f}, {sp[2]:.2f}]x on {b['threads']} "
              f"threads{_ceiling(b)} |", "",
              f"Kernel A/A (noise floor): {t['3 PCWF solve']['A/A'][0]:.3f} "
              f"[{t['3 PCWF solve']['A/A'][1]:.3f}, {t['3 PCWF solve']['A/A'][2]:.3f}]; "
              f"{data['rounds']} interleaved rounds; stored by the run above, or re-measured "
              "into its directory by `gfobench.bench.public_calls.collect(DIR, rerun=True)` "
              "(the timings below say which; `python benchmarks/measure_public_calls.py` "
              "prints it alone).", ""]
    return lines


def _ceiling(b: dict) -> str:
    """The host's two-process ceiling beside the speed-up (runs that measured it)."""
    if "two-process ceiling" not in b:
        return ""
    c, e = b["two-process ceiling"], b["parallel / ceiling"]
    return (f"; two processes at once: {c[0]:.2f} [{c[1]:.2f}, {c[2]:.2f}]x (the host's "
            f"ceiling then), parallel / ceiling {e[0]:.2f} [{e[1]:.2f}, {e[2]:.2f}]")


def _fuzz_section(out: Path) -> list[str]:
    rows = []
    for d in sorted(out.glob("fuzz*/")):
        run = _json(d / "run.json")
        if not run:
            continue
        algs = ", ".join(run.get("algorithms") or []) or "all"
        rows.append(f"| `{d.name}` | `{_command(run.get('command'))}` | "
                    f"{_commit(run.get('git_commit'))} | {run.get('rows', 0):,} | "
                    f"{run.get('elapsed_s', 0.0) / 60.0:.0f} min | {algs} |")
    if not rows:
        return []
    return ["## The reliability fuzz runs (each directory's `run.json`, tables in "
            "`report.md`)", "", "| directory | command | commit | rows | took | algorithms |",
            "|---|---|---|---|---|---|", *rows, ""]


def _sim_section(out: Path) -> list[str]:
    s = _json(out / "sim" / "summary.json")
    if not s:
        return []
    return ["## The closed loop in MuJoCo (`sim/summary.json`, `sim/README.md`)", "",
            f"- command: `{s.get('command', '?')}` at commit {_commit(s.get('git_commit'))}, "
            f"MuJoCo {s.get('mujoco', '?')}; {len(s.get('runs') or [])} runs", ""]


def _timings_section(out: Path) -> list[str]:
    """``timings.json``: wall times measured outside a run (CI, a quick run, a first use),
    each with its command and commit."""
    data = _json(out / "timings.json")
    if not data:
        return []
    rows = [f"| {t['what']} | `{t['command']}` | {_commit(t.get('git_commit'))} | "
            f"{t['seconds'] / 60.0:.1f} min | {t.get('note', '')} |" for t in data["timings"]]
    return ["## Other wall times (`timings.json`)", "",
            "| what | command | commit | took | note |", "|---|---|---|---|---|", *rows, ""]


def render(out: Path, noise: str = "") -> str:
    """The provenance page; ``noise``: the run's A/A line (``report.noise.aa_summary``)."""
    out = Path(out)
    parts = ["# Where the figures come from", "",
             "Generated by `gfobench report` from the metadata stored beside the data: "
             "every number below, and every table of `report.md`, is regenerated by the "
             "command shown, from the commit shown.", "",
             *_run_section(out, noise), *_public_section(out), *_fuzz_section(out),
             *_sim_section(out), *_timings_section(out)]
    return "\n".join(parts).rstrip() + "\n"


def write(out: Path, noise: str = "") -> Path:
    path = Path(out) / README
    path.write_text(render(out, noise))
    return path
