"""Two runs side by side: per (algorithm, setting) median times over the solves both runs
hold, their ratio, and the statuses that changed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gfobench.report.data import load


def compare_runs(a: str | Path, b: str | Path) -> dict:
    """The comparison of run ``b`` against run ``a`` (plain data, JSON-ready)."""
    da, db = load(Path(a)), load(Path(b))
    ra, rb = da.results, db.results
    key = ["set", "problem", "algorithm", "settings", "repetition"]
    merged = ra.merge(rb, on=key, suffixes=("_a", "_b"))
    rows = []
    for (alg, st), g in merged.groupby(["algorithm", "settings"], sort=False):
        first = g[g["repetition"] == g["repetition"].min()]
        changes = [{"set": s, "problem": p, "a": x, "b": y}
                   for s, p, x, y in zip(first["set"], first["problem"], first["status_a"],
                                         first["status_b"], strict=True) if x != y]
        ma = float(np.median(g["time_s_a"])) * 1e3
        mb = float(np.median(g["time_s_b"])) * 1e3
        rows.append({"algorithm": alg, "settings": st, "common": int(len(g)),
                     "median_a_ms": ma, "median_b_ms": mb,
                     "ratio": mb / ma if ma > 0 else math.nan, "changes": changes})
    return {"machine_a": da.last_run.get("cpu", "?"), "machine_b": db.last_run.get("cpu", "?"),
            "commit_a": da.last_run.get("git_commit"), "commit_b": db.last_run.get("git_commit"),
            "only_a": int(len(ra) - len(merged)), "only_b": int(len(rb) - len(merged)),
            "rows": rows}
