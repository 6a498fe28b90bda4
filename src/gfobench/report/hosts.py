"""Where the timings were measured: hosts and concurrent workers (``host``,
``host_workers``; a distributed run records each host's cores in the run metadata).

Times are comparable within one host at one load.  When the rows come from several hosts,
or from a host running more concurrent workers than it has physical cores, the report's
tables compare unlike clocks: this section says so and compares the algorithms within each
(host, workers) group instead, as ratios to one reference algorithm (machine speed cancels
out of a ratio of two times measured on the same host).  Rows from one host at one load
that fits its cores need no section: it is empty.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from gfobench.report.data import Stored
from gfobench.report.format import fmt_num, md_table

#: the reference of the ratios when every group has it (the paper's reference row)
PREFERRED_REFERENCE = "htl"
UNKNOWN = "unknown host"


def host_cores(data: Stored) -> dict[str, int]:
    """Hostname -> cores usable by the workers (physical cores, at most the CPUs the
    workers may run on), as the runs recorded them (the newest wins)."""
    out: dict[str, int] = {}
    for run in data.runs:
        for host, info in (run.get("hosts") or {}).items():
            if not isinstance(info, dict):
                continue
            known = [v for v in (info.get("physical_cores"), info.get("usable_cpus"))
                     if isinstance(v, int) and v > 0]
            if known:
                out[str(host)] = min(known)
    return out


def _label(host: str) -> str:
    return host or UNKNOWN


def _ratios(d: pd.DataFrame, algs: list[str], ref: str) -> dict[str, tuple[float, int]]:
    """Per algorithm: median over the problems (and settings) both solved of
    time(algorithm) / time(ref), and the number of those problems."""
    med = d.groupby(["set", "problem", "settings", "algorithm"])["time_s"].median()
    table = med.unstack("algorithm")
    out: dict[str, tuple[float, int]] = {}
    if ref not in table:
        return out
    for a in algs:
        if a not in table:
            continue
        r = (table[a] / table[ref]).to_numpy(dtype=float)
        r = r[np.isfinite(r)]
        out[a] = (float(np.median(r)) if r.size else math.nan, int(r.size))
    return out


def hosts_section(data: Stored) -> str:
    """Warnings and within-host ratios when the timings are not from one host at one
    load that fits its cores; "" otherwise."""
    res = data.results
    if res.empty or "host" not in res:
        return ""
    groups = res.groupby(["host", "host_workers"]).size()
    hosts = sorted(set(res["host"]))
    cores = host_cores(data)
    over = [(h, int(n), cores[h], int(rows)) for (h, n), rows in groups.items()
            if h in cores and n > cores[h]]
    if len(groups) == 1 and not over:
        return ""
    lines = ["## Hosts and workers"]
    if len(hosts) > 1:
        per = res.groupby("host").size()
        lines.append(f"> **Warning:** this report's tables pool timings from {len(hosts)} hosts ("
                     + ", ".join(f"{_label(h)}: {int(per[h])} rows" for h in hosts)
                     + "); machines differ in speed, so compare the algorithms within a "
                     "host (below).")
    loads = sorted(int(n) for _, n in groups.index)
    if len(hosts) == 1 and len(loads) > 1:
        lines.append(f"> **Note:** {_label(hosts[0])} measured these rows at different loads ("
                     + ", ".join(map(str, loads)) + " concurrent workers): the ratios below "
                     "compare the algorithms at each load.")
    for h, n, c, rows in over:
        lines.append(f"> **Warning:** {_label(h)} ran {n} concurrent workers on {c} cores "
                     f"({rows} rows): those timings include waiting for a core "
                     "(oversubscribed); run at most one worker per physical core.")
    if len(groups) > 1:
        lines += _ratio_table(data, res, list(groups.index), cores)
    return "\n\n".join(lines)


def _ratio_table(data: Stored, res: pd.DataFrame, keys: list[tuple[str, int]],
                 cores: dict[str, int]) -> list[str]:
    algs = [a for a in data.algorithms() if a in set(res["algorithm"])]
    parts = {k: res[(res["host"] == k[0]) & (res["host_workers"] == k[1])] for k in keys}
    in_all = [a for a in algs if all(a in set(d["algorithm"]) for d in parts.values())]
    if not in_all:
        return ["No algorithm was timed in every (host, workers) group, so no ratio links "
                "them: compare algorithms only within one group."]
    ref = PREFERRED_REFERENCE if PREFERRED_REFERENCE in in_all else in_all[0]
    ratios = {k: _ratios(d, algs, ref) for k, d in parts.items()}
    header = ["Algorithm"] + [
        f"{_label(h)}, {n} worker{'s' if n != 1 else ''}"
        + (f" on {cores[h]} cores" if h in cores else "") for h, n in keys]
    rows = [[f"`{a}`"] + [f"{fmt_num(ratios[k].get(a, (math.nan, 0))[0])} "
                          f"({ratios[k].get(a, (math.nan, 0))[1]})" for k in keys]
            for a in algs]
    rows.append(["rows"] + [str(len(parts[k])) for k in keys])
    return [f"Time per solve relative to `{ref}` on the same host and load: the median over "
            "the problems (and settings) both solved of the ratio of their median times "
            "(in parentheses, how many).  A ratio compares like with like; the absolute "
            "times in the other tables mix these groups.", md_table(header, rows)]
