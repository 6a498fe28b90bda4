"""The report's result sections: Table I, the trajectory experiment, the per-finger
tables and the status tables of the special sets."""

from __future__ import annotations

import math

from gfobench.report.data import (
    FINGER_SETS,
    Stored,
    finite_median,
    median,
    pctl,
    primary_setting,
    problem_medians,
)
from gfobench.report.format import fmt_gap, fmt_ms, fmt_num, fmt_pct, md_table
from gfobench.report.metrics import normalized_sgm

#: shift of the shifted geometric mean of solve times [s]: about the cost of a few small
#: dense factorizations, so differences below it do not dominate the mean
SGM_SHIFT_S = 1e-4


def finger_tables(data: Stored) -> str:
    res = data.results
    res = res[res["set"].isin(FINGER_SETS)]
    if res.empty:
        return ""
    algs = data.algorithms()
    sinfo = data.settings_info()
    maxdet = data.maxdet()
    parts = [
        "## Per number of fingers",
        "",
        f"Random force-closure grasps (set {', '.join(FINGER_SETS)}), per tolerance setting "
        "and number of fingers.  Success: share of solves verified optimal.  SGM: shifted "
        f"geometric mean of the per-problem median time (shift {SGM_SHIFT_S * 1e3:g} ms; a "
        "problem the algorithm did not solve counts as the setting's time limit), divided "
        "by the best max-det algorithm's (1 = the fastest of those that minimize the same "
        "objective phi; the baselines that solve another problem are set against it too, "
        "so a value < 1 means faster than the best max-det algorithm).  Times over every "
        "solve.",
    ]
    for setting in sorted(res["settings"].unique(),
                          key=lambda s: list(sinfo).index(s) if s in sinfo else 99):
        tl = float(sinfo.get(setting, {}).get("time_limit", 1.0))
        ds = res[res["settings"] == setting]
        for k in sorted(ds["fingers"].unique()):
            d = ds[ds["fingers"] == k]
            medians = problem_medians(d, tl)
            sgm = normalized_sgm(medians, SGM_SHIFT_S, among=maxdet) if medians else {}
            rows = []
            for a in algs:
                g = d[d["algorithm"] == a]
                if g.empty:
                    continue
                rows.append([f"`{a}`", str(g["problem"].nunique()),
                             fmt_pct(float(g["verified"].mean())), fmt_num(sgm.get(a, math.nan)),
                             fmt_ms(median(g["time_s"])), fmt_ms(pctl(g["time_s"], 95)),
                             fmt_num(median(g["iterations"]), "g"),
                             fmt_gap(finite_median(g["gap"]))])
            parts += ["", f"### {k} fingers, setting `{setting}`", "",
                      md_table(["Algorithm", "Problems", "Success", "SGM time (1 = best)",
                              "Median [ms]", "p95 [ms]", "Median iterations", "Median gap"],
                             rows)]
    return "\n".join(parts)


def status_tables(data: Stored) -> str:
    res = data.results
    parts = []
    titles = {
        "paper": ("The paper's grasps", "Example 1 (singular: HTL phase I fails there) and "
                  "the Section V experiment grasp."),
        "singular": ("Singular set", "Force-closure grasps on which HTL phase I is singular: "
                     "`singular` is the expected answer of `htl` and `htl-phase1`, every "
                     "other algorithm should reach `optimal`."),
        "infeasible": ("Infeasible set", "Grasps that cannot hold their wrench: `infeasible`"
                       " is the only right answer."),
        "user": ("Your problems", "The problem files given with `--problems`; `verified` "
                 "compares with the reference optimum (or, where none exists, the "
                 "`infeasible` answer)."),
    }
    setting = primary_setting(data)
    res = res[res["settings"] == setting]
    for set_name, (title, text) in titles.items():
        d = res[res["set"] == set_name]
        if d.empty:
            continue
        first = d[d["repetition"] == d["repetition"].min()]
        statuses = sorted(first["status"].unique())
        rows = []
        for a in data.algorithms():
            g = d[d["algorithm"] == a]
            if g.empty:
                continue
            counts = first[first["algorithm"] == a]["status"].value_counts()
            rows.append([f"`{a}`"] + [str(int(counts.get(s, 0))) for s in statuses]
                        + [fmt_pct(float(g["verified"].mean())), fmt_ms(median(g["time_s"])),
                           fmt_gap(finite_median(g["gap"]))])
        parts += ["", f"## {title}", "",
                  f"{text}  Setting `{setting}`; status counts over the "
                  f"{first['problem'].nunique()} problems (first repetition); verified share "
                  "and median time over every solve.",
                  "", md_table(["Algorithm"] + [f"`{s}`" for s in statuses]
                             + ["Verified", "Median [ms]", "Median gap"], rows)]
    return "\n".join(parts).lstrip("\n")
