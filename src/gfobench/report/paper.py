"""The report's side-by-side table: each number the paper prints beside gfobench's."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gfobench.report.data import Stored, table_i_period
from gfobench.report.format import md_table

PAPER_NUMBERS = "paper_numbers.json"
#: Table I's rows: (paper's row, the gfobench rows that implement it as printed, paper ms)
TABLE_I = (("BHM without Li-Qin", ("bhm-paper", "bhm"), ">= 200 ms", 200.0),
           ("BHM with Li-Qin", ("bhm-liqin-paper", "bhm-liqin"), "<= 80 ms", 80.0),
           ("LMI (HTL)", ("htl",), "<= 70 ms", 70.0))


def _table_i_rows(data: Stored) -> list[list[str]]:
    t = data.trajectory
    if t.empty:
        return []
    period = table_i_period(data)
    d = t[np.isclose(1.0 / t["rate_hz"], period) & (t["mode"] == "warm")]
    med = {a: float(np.median(g["latency_s"])) * 1e3 for a, g in d.groupby("algorithm")}
    lmi = med.get("htl")
    rows = []
    for label, names, printed, ms in TABLE_I:
        a = next((n for n in names if n in med), None)
        if a is None:
            continue
        ratio = f"{med[a] / lmi:.3g} : 1 here, {ms / 70.0:.3g} : 1 in the paper" if lmi else ""
        rows.append([f"Table I: {label} per control step", printed + " (Motorola 68040)",
                     f"`{a}`: {med[a]:.3g} ms (median, warm, {period * 1e3:g} ms period)",
                     ratio, "kinematics included in both"])
    return rows


def paper_section(data: Stored, out: Path) -> str:
    path = Path(out) / PAPER_NUMBERS
    rows: list[list[str]] = []
    if path.exists():
        try:
            stored = json.loads(path.read_text()).get("rows", [])
        except (OSError, ValueError):
            stored = []
        rows = [[r["quantity"], r["paper"], r["gfobench"], r["comparison"], r["note"]]
                for r in stored]
    rows += _table_i_rows(data)
    if not rows:
        return ""
    return "\n".join([
        "## The paper's numbers beside gfobench's", "",
        "Every number the paper prints, with gfobench's value, their difference or ratio, "
        "and a word on the setting.  Values gfobench derived itself are marked *derived*; "
        "the 1 kHz rate, Example 2's h and the Example 1 optimum are gfobench's, not the "
        "paper's.", "",
        md_table(["Quantity", "Paper", "gfobench", "Comparison", "Note"], rows),
    ])
