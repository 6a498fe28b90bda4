"""The stored tables and a per-algorithm summary as CSV files (``gfobench report --csv``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from gfobench.report.data import Stored


def summary_frame(data: Stored) -> pd.DataFrame:
    """Per (set, fingers, algorithm, setting): solves, verified share and time percentiles."""
    res = data.results
    if res.empty:
        return pd.DataFrame()
    g = res.groupby(["set", "fingers", "algorithm", "settings"], sort=True)
    out = g.agg(solves=("time_s", "size"), verified=("verified", "mean"),
                median_s=("time_s", "median"),
                p95_s=("time_s", lambda v: float(np.percentile(v, 95))),
                p99_s=("time_s", lambda v: float(np.percentile(v, 99))),
                median_iterations=("iterations", "median"))
    return out.reset_index()


def write_csv(data: Stored, out: Path) -> list[Path]:
    """results.csv, trajectory.csv and summary.csv in ``out``; the paths written."""
    written = []
    for name, df in (("results", data.results), ("trajectory", data.trajectory),
                     ("summary", summary_frame(data))):
        if df.empty:
            continue
        path = Path(out) / f"{name}.csv"
        df.to_csv(path, index=False)
        written.append(path)
    return written
