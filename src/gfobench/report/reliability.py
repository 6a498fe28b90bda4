"""The reliability section: the fuzz runs stored beside the benchmark (``OUT/fuzz*/``,
written by ``scripts/fuzz.py``, bench/fuzz_run.py), one table per run, per algorithm over
all categories."""

from __future__ import annotations

import json
from pathlib import Path

from gfobench.bench.store.storage import read_fuzz_rows
from gfobench.reliability.table import markdown, summarize

#: columns of the report's table (the run's own table.md has every column, per category)
SHOWN = ("grasps", "hard", "hard_solved_%", "solved_%", "verified", "false_opt",
         "false_inf", "infeasible", "other", "killed", "stopped", "crashed", "late")


def _made_by(meta: dict) -> str:
    """Which command (or, for a merged run, which commands) made a fuzz run."""
    def one(m: dict) -> str:
        commit = m.get("git_commit")
        return (f"`{m.get('command', 'scripts/fuzz.py')}`"
                + (f" at commit {commit[:7]}" if commit else ""))
    if not meta.get("parts"):
        return "Made by " + one(meta)
    pieces = "; ".join(f"grasps {p['start']}-{p['start'] + p['count'] - 1}: {one(p)}"
                       for p in meta["parts"])
    return f"Merged by `{meta.get('command', 'scripts/fuzz_merge.py')}` from {pieces}"


def reliability_section(out: Path | None) -> str:
    """Markdown for every ``OUT/fuzz*`` directory with rows; "" when there is none."""
    if out is None:
        return ""
    runs = sorted(p for p in Path(out).glob("fuzz*") if p.is_dir())
    parts: list[str] = []
    for run in runs:
        df = read_fuzz_rows(run)
        if df is None or df.empty:
            continue
        meta = json.loads((run / "run.json").read_text()) if (run / "run.json").exists() else {}
        full = summarize(df, by_category=False)
        false = int(sum(full[c].sum() for c in ("false_opt", "false_inf", "false_unb")
                        if c in full))
        table = full[["algorithm", *SHOWN]]
        grasps = df["index"].nunique()
        parts += [
            f"### {run.name}: {grasps} adversarial grasps",
            "",
            _made_by(meta) + " "
            f"(time limit {meta.get('time_limit', '?')} s per solve, "
            f"{meta.get('elapsed_s', 0.0) / 60:.0f} min, "
            f"{meta.get('worker_restarts', 0)} worker restarts).  Every result judged "
            "independently (`gfobench.reliability.judge`): balance relative to the wrench, "
            "cones relative to the forces, gap to a checked reference optimum.  "
            f"**False claims (optimal, infeasible or unbounded): {false}.**  `hard`: grasps "
            "with an optimum and cond(G G^T) <= 1e8; `killed`: by the watchdog (a hang); "
            "`stopped`: by the worker's alarm at 1.2 x the limit + 5 ms (runs since the "
            "alarm); `late`: wall time > 1.2 x the limit + 5 ms and not stopped there.  "
            f"Per category: [{run.name}/table.md]({run.name}/table.md); worst cases: "
            f"[{run.name}/worst.md]({run.name}/worst.md).",
            "",
            markdown(table),
            "",
        ]
    if not parts:
        return ""
    return "\n".join(["## Reliability on adversarial grasps", "", *parts])
