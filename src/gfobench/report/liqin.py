"""The report's Li-Qin table and plot: the on-line saving against the number of fingers."""

from __future__ import annotations

import json
from pathlib import Path

from gfobench.report import plots
from gfobench.report.format import fmt_ms, fmt_num, md_table

LIQIN = "liqin.json"


def _rows(out: Path) -> list[dict]:
    path = Path(out) / LIQIN
    try:
        return json.loads(path.read_text()).get("rows", []) if path.exists() else []
    except (OSError, ValueError):
        return []


def liqin_section(out: Path | None) -> str:
    rows = _rows(out) if out is not None else []
    if not rows:
        return ""
    table = [[r["model"], str(r["fingers"]), str(r["l"]), fmt_ms(r["projection_full_s"]),
              fmt_ms(r["projection_liqin_s"]),
              fmt_num(r["projection_full_s"] / r["projection_liqin_s"]),
              fmt_ms(r["solve_full_s"]), fmt_ms(r["solve_liqin_s"]),
              fmt_num(r["solve_full_s"] / r["solve_liqin_s"])] for r in rows]
    return "\n".join([
        "## Li-Qin's block inverse against the number of fingers", "",
        "Sphere grasps (110 mm, fingers alternating 0.3 rad above and below the equator, "
        "mu = 0.5, mu_torsion = 10 mm), all PCWF or all SFCE.  On-line cost [ms, median] of "
        "the projection P = I - B^T (B B^T)^-1 B for a new contact configuration, formed in "
        "full (B B^T factored) or by Li-Qin (only the 6 x 6 Delta), and of the whole BHM "
        "solve (`bhm` vs `bhm-liqin`, log-det barrier, tol 1e-6).  l = l0^2 is the length "
        "of vec(Q).  The paper: the saving grows with the fingers.", "",
        md_table(["Model", "Fingers", "l", "Projection full", "Projection Li-Qin", "Ratio",
                  "Solve full", "Solve Li-Qin", "Ratio"], table),
    ])


def liqin_figure(out: Path) -> bool:
    rows = _rows(out)
    return bool(rows) and plots.liqin(rows, out / "liqin.png")
