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
    reference_steps,
    traj_stats,
)
from gfobench.report.format import fmt_gap, fmt_ms, fmt_num, fmt_pct, md_table
from gfobench.report.metrics import normalized_sgm

#: shift of the shifted geometric mean of solve times [s]: about the cost of a few small
#: dense factorizations, so differences below it do not dominate the mean
SGM_SHIFT_S = 1e-4
#: the paper's Table I: (algorithm, row label, time on the Motorola 68040 [ms], bound)
TABLE_I_PAPER = (
    ("bhm", "BHM without Li-Qin's refinement", 200.0, ">="),
    ("bhm-liqin", "BHM with Li-Qin's refinement", 80.0, "<="),
    ("htl", "LMI (HTL max-det)", 70.0, "<="),
)
LMI = "htl"  # the paper's reference row


def table_i(data: Stored) -> str:
    stats = traj_stats(data)
    algs = data.algorithms()
    setting = data.trajectory["settings"].iloc[0] if len(data.trajectory) else "–"
    lmi = stats.get(LMI, {}).get("median", math.nan)
    rows = []
    paper = {a: (label, ms, bound) for a, label, ms, bound in TABLE_I_PAPER}
    order = [a for a, *_ in TABLE_I_PAPER] + ["liu-li"] + [
        a for a in algs if a not in paper and a != "liu-li"]
    for a in order:
        if a not in paper and a not in stats:
            continue
        label, ms, bound = paper.get(a, (f"`{a}`", None, ""))
        s = stats.get(a)
        paper_cell = f"{'≥' if bound == '>=' else '≤'} {ms:g} ms" if ms else "–"
        if ms and a != LMI:
            paper_ratio = f"{'≥' if bound == '>=' else '≈'} {ms / 70.0:.2g}"
        else:
            paper_ratio = "1" if a == LMI else "–"
        if s is None:
            rows.append([label, paper_cell, "not run", "–", paper_ratio, "–", "–", "–"])
            continue
        ratio = s["median"] / lmi if math.isfinite(lmi) and lmi > 0 else math.nan
        rows.append([label, paper_cell, fmt_ms(s["median"]), fmt_ms(s["p95"]), paper_ratio,
                     fmt_num(ratio, ".3g"), fmt_num(s["iterations"], "g"), fmt_gap(s["gap"])])
    header = ["Algorithm", "Paper (Motorola 68040)", "This run: median [ms]", "p95 [ms]",
              "Ratio to LMI (paper)", "Ratio to LMI (this run)", "Median iterations",
              "Median gap"]
    return "\n".join([
        "## Table I: computation time per control step",
        "",
        "Per-step time along the 3-finger rolling trajectory (the paper's experiment), "
        "including the kinematics of the step (building its grasp data), warm-started from "
        f"the previous step's forces; tolerance setting `{setting}`.  The paper's times "
        "(Table I) are per control step on a Motorola 68040 and include kinematics and "
        "trajectory generation.  Median gap: phi(x) - phi* at the steps with a reference "
        "optimum (non-max-det baselines solve another problem, so their gap is large by "
        "design).",
        "",
        md_table(header, rows),
    ])


def trajectory_section(data: Stored) -> str:
    stats = traj_stats(data)
    if not stats:
        return ""
    deadline = data.deadline_s
    info = data.last_run.get("trajectory") or {}
    n_full, full_rate = info.get("steps"), info.get("rate_hz")

    def steps_cell(s: dict) -> str:
        if not (n_full and full_rate):
            return str(s["steps"])
        expected = len(range(0, int(n_full), max(1, round(full_rate / s["rate"]))))
        return str(s["steps"]) if s["steps"] >= expected else f"{s['steps']} of {expected} (cut)"

    rows = [[f"`{a}`", f"{s['rate']:g}", steps_cell(s), fmt_ms(s["median"]), fmt_ms(s["p99"]),
             fmt_ms(s["max"]), fmt_pct(s["over"]), fmt_ms(s["kin"]), fmt_ms(s["first"]),
             fmt_pct(s["optimal"]), fmt_pct(s["verified_ref"]), fmt_gap(s["gap"]),
             fmt_num(s["iterations"], "g")] for a, s in stats.items()]
    budget = info.get("budget_s")
    return "\n".join([
        "## Trajectory experiment",
        "",
        "The paper's rolling run: the object moves 100 mm along z in 8 s while the three "
        "contacts roll along u = 0 toward symmetric points; the control loop runs at 1 kHz. "
        "Every step rebuilds the grasp (kinematics, timed) and is solved warm-started from the "
        "previous computed step's forces (the initial-point method only at the first step). "
        "Latency = kinematics + setup + solve.  "
        + (f"Each algorithm had a budget of {budget:g} s of wall time per pass: a probe of "
           "a few steps picked the highest rate whose steps fit (slow algorithms run every "
           "s-th step, warm-started from the previous computed one); a pass that runs past "
           f"{info.get('pass_cap', 2):g} budgets is cut (marked; `gfobench run` again "
           "completes it). " if budget else "")
        + "A reference optimum was computed at "
        f"{len(reference_steps(data.trajectory))} steps (shared by all algorithms); "
        f"*verified* and *gap* refer to those.  Deadline: {deadline * 1e3:g} ms.",
        "",
        md_table(["Algorithm", "Rate [Hz]", "Steps", "Median [ms]", "p99 [ms]", "Max [ms]",
                f"> {deadline * 1e3:g} ms", "Kinematics [ms]", "First step [ms]",
                "Optimal", "Verified (ref. steps)", "Median gap", "Median iterations"], rows),
    ])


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
