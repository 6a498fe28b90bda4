#!/usr/bin/env python
"""Merge fuzz runs of consecutive grasp ranges into one run directory (issue 10: a
10,000-grasp fuzz of the slow algorithms made in pieces, ``scripts/fuzz.py --start``).

Usage::

    PYTHONPATH=src python scripts/fuzz_merge.py --out results/fuzz-10000-slow \\
        results/fuzz-slow results/fuzz-slow-1000 results/fuzz-slow-4000 ...

The parts must share seed, algorithms and time limit and cover consecutive grasp ranges
without overlap; the merged ``run.json`` lists every part (its command, commit, range and
time), ``table.md`` / ``worst.md`` are rebuilt from all rows.  The rows are the parts'
store tables (``fuzz.parquet``, the FUZZ schema), merged into one; parts from before the
fuzz went through the store (``rows.parquet``) merge into a ``rows.parquet``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

SRC = Path(__file__).resolve().parents[1] / "src"
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))

from gfobench.bench.store.schema import FUZZ  # noqa: E402
from gfobench.bench.store.storage import read_fuzz_rows, write_parquet  # noqa: E402
from gfobench.reliability import markdown, summarize, worst  # noqa: E402

SHARED = ("seed", "generator", "algorithms", "time_limit", "kill_after", "stop_late")
DEFAULTS = {"stop_late": False,  # runs from before the alarm: no alarm
            "generator": "classic"}  # runs from before issue 20's wide fuzz


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("parts", nargs="+", type=Path, help="fuzz run directories")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    metas = [json.loads((p / "run.json").read_text()) for p in args.parts]
    for key in SHARED:
        values = {json.dumps(m.get(key, DEFAULTS.get(key))) for m in metas}
        if len(values) > 1:
            print(f"the parts differ in {key}: {', '.join(sorted(values))}", file=sys.stderr)
            return 2
    order = sorted(range(len(metas)), key=lambda i: metas[i]["start"])
    end = metas[order[0]]["start"]
    for i in order:
        if metas[i]["start"] != end:
            print(f"{args.parts[i]}: starts at grasp {metas[i]['start']}, expected {end} "
                  "(gap or overlap)", file=sys.stderr)
            return 2
        end += metas[i]["count"]
    frames = [read_fuzz_rows(args.parts[i]) for i in order]
    if any(f is None for f in frames):
        print("a part has no rows", file=sys.stderr)
        return 2
    df = pd.concat(frames, ignore_index=True)
    first, count = metas[order[0]]["start"], end - metas[order[0]]["start"]
    per_algorithm = df.groupby("algorithm")["index"].nunique()
    if (df["index"].nunique() != count or df["index"].min() != first
            or set(per_algorithm.index) != set(m0_algs := metas[order[0]]["algorithms"])
            or (per_algorithm != count).any() or len(df) != count * len(m0_algs)):
        print("the parts' rows do not cover their grasp ranges (one row per grasp and "
              "algorithm)", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    if all((args.parts[i] / f"{FUZZ.name}.parquet").exists() for i in order):
        write_parquet(df, FUZZ, args.out / f"{FUZZ.name}.parquet")  # the store's table
    else:  # parts from before the fuzz went through the store: their files as they were
        df.to_parquet(args.out / "rows.parquet", index=False)
    m0 = metas[order[0]]
    (args.out / "table.md").write_text(
        f"# Fuzz reliability: {count} grasps (seed {m0['seed']}, from {first}), "
        f"time_limit {m0['time_limit']} s, merged from {len(metas)} runs\n\n"
        f"{markdown(summarize(df))}\n")
    lines = []
    for alg, cases in worst(df).items():
        lines += [f"## {alg}\n", *(f"- {c}" for c in cases), ""]
    (args.out / "worst.md").write_text("# Worst cases per algorithm\n\n" + "\n".join(lines))
    parts = [{k: metas[i].get(k) for k in ("start", "count", "command", "git_commit",
                                           "elapsed_s", "workers", "worker_restarts")}
             for i in order]
    (args.out / "run.json").write_text(json.dumps({
        "count": count, "start": first, **{k: m0.get(k, DEFAULTS.get(k)) for k in SHARED},
        "elapsed_s": sum(m["elapsed_s"] for m in metas), "rows": len(df),
        "worker_restarts": sum(m.get("worker_restarts", 0) for m in metas),
        "command": " ".join(["scripts/fuzz_merge.py", *sys.argv[1:]]) if argv is None
        else "scripts/fuzz_merge.py " + " ".join(argv),
        "parts": parts}, indent=1))
    print(markdown(summarize(df, by_category=False)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
