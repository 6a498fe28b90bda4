"""``OUT/report.md`` and its figures, rebuilt from the stored tables and metadata alone.

Nothing here runs a solver: the report of a directory depends only on the files in it, so
``gfobench report OUT`` reproduces the report a run wrote, byte for byte.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from gfobench import storage
from gfobench.errors import GfobenchError
from gfobench.metrics import normalized_sgm, percentile
from gfobench.schema import CONVERGENCE, GRADIENT_PATH, RESULTS, SCHEMAS, TRAJECTORY

REPORT = "report.md"
#: shift of the shifted geometric mean of solve times [s]: about the cost of a few small
#: dense factorizations, so differences below it do not dominate the mean
SGM_SHIFT_S = 1e-4
FINGER_SETS = ("random",)  # the per-finger tables use the random force-closure grasps
#: (algorithm, Table I row label, paper's time on the Motorola 68040 [ms], bound)
TABLE_I_PAPER = (
    ("bhm", "BHM without Li-Qin's refinement", 200.0, ">="),
    ("bhm-liqin", "BHM with Li-Qin's refinement", 80.0, "<="),
    ("htl", "LMI (HTL max-det)", 70.0, "<="),
)
LMI = "htl"
BASELINES = ("socp-clarabel", "qp-osqp", "qp-proxsuite")  # other cost functions

COLUMN_DOC = {
    "problem": "problem name (unique within its set)",
    "set": "problem set: paper, random, singular, infeasible",
    "fingers": "number of contacts k",
    "models": "contact models of the contacts (FPC, PCWF, SFCE)",
    "algorithm": "registry name of the algorithm (`gfobench list`)",
    "settings": "tolerance setting (see *Tolerance settings*)",
    "repetition": "index of the timed solve; warm-up solves are not recorded, and a solve "
                  "whose warm-up took over 0.2 s is timed once",
    "status": "the solver's status after verification; `wrong` when it claimed `optimal` "
              "(or `infeasible`) and the independent check disagrees",
    "verified": "gfobench.verify accepted the result: balance residual <= 1e-6, strictly "
                "inside the cones (non-strict solvers: within 1e-7), and for max-det "
                "algorithms gap <= 10 tol + 1e-8 max(1, |phi*|); on infeasible grasps: "
                "status `infeasible`",
    "iterations": "iterations the algorithm reports (Newton steps, flow steps, solver "
                  "iterations: not comparable across algorithms)",
    "time_s": "setup_s + solve_s: the clock covers the algorithm only (not building the "
              "problem, not verification)",
    "setup_s": "off-line part (depends on the contact models only; 0 when cached, which "
               "the warm-up solve ensures)",
    "solve_s": "on-line part",
    "objective": "phi(x) = e0^T x - log det Q(x) of the returned forces (inf outside the "
                 "open cones)",
    "gap": "phi(x) - phi*, phi* from gfobench.verify.reference_optimum (Clarabel at tight "
           "tolerances polished by Newton steps), computed once per problem; inf outside the "
           "open cones; NaN on infeasible grasps and for results without forces",
    "balance_residual": "||G x - f_o|| / max(1, ||f_o||)",
    "cone_margin": "lambda_min(Q(x)) (> 0: strictly inside every friction cone)",
    "seed": "base seed of the problem generators",
    "message": "the solver's own message",
}


@dataclass
class Stored:
    """Everything a report is made of."""

    results: pd.DataFrame
    trajectory: pd.DataFrame
    convergence: pd.DataFrame
    gradient_path: pd.DataFrame
    runs: list[dict] = field(default_factory=list)

    @property
    def last_run(self) -> dict:
        return self.runs[-1] if self.runs else {}

    def algorithm_info(self) -> dict[str, dict]:
        info: dict[str, dict] = {}
        for run in self.runs:
            algs = run.get("algorithms") or {}
            if isinstance(algs, dict):
                info.update(algs)
        return info

    def algorithms(self) -> list[str]:
        """Every algorithm in the data, in registry (run) order."""
        order = list(self.algorithm_info())
        seen = list(dict.fromkeys(list(self.results["algorithm"])
                                  + list(self.trajectory["algorithm"])))
        return [a for a in order if a in seen] + [a for a in seen if a not in order]

    def settings_info(self) -> dict[str, dict]:
        from gfobench.settings import SETTINGS

        info = {k: {"name": s.name, "tol": s.tol, "max_iter": s.max_iter,
                    "time_limit": s.time_limit, "description": s.description}
                for k, s in SETTINGS.items()}
        for run in self.runs:
            info.update(run.get("settings") or {})
        return info


def load(out: Path) -> Stored:
    out = Path(out)
    if not out.is_dir():
        raise GfobenchError(f"{out}: no such results directory")
    data = Stored(*(storage.read_table(out, s) for s in (RESULTS, TRAJECTORY, CONVERGENCE,
                                                         GRADIENT_PATH)),
                  runs=storage.read_metadata(out))
    if data.results.empty and data.trajectory.empty:
        raise GfobenchError(f"{out}: no results (results.parquet / trajectory.parquet) found")
    return data


# -- formatting -----------------------------------------------------------------------
def _ms(v: float) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v * 1e3:.3g}"


def _num(v: float, fmt: str = ".3g") -> str:
    return "–" if v is None or not math.isfinite(v) else format(v, fmt)


def _gap(v: float) -> str:
    if v is None or math.isnan(v):
        return "–"
    return "inf" if math.isinf(v) else f"{v:.1e}"


def _pct(v: float) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{100 * v:.0f}%"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _median(s: pd.Series) -> float:
    v = s.to_numpy(dtype=float)
    return float(np.median(v)) if v.size else math.nan


def _finite_median(s: pd.Series) -> float:
    """Median over the defined values (NaN = no reference); inf counts as a large value."""
    v = s.to_numpy(dtype=float)
    v = v[~np.isnan(v)]
    return percentile(v, 50) if v.size else math.nan


def _p(s: pd.Series, q: float) -> float:
    v = s.to_numpy(dtype=float)
    return percentile(v, q) if v.size else math.nan


# -- sections -------------------------------------------------------------------------
def _traj_stats(data: Stored) -> dict[str, dict]:
    """Per algorithm: latency statistics along the trajectory."""
    from gfobench.trajectory_run import DEADLINE_S

    out: dict[str, dict] = {}
    t = data.trajectory
    refs = _reference_steps(t)
    for a in data.algorithms():
        d = t[t["algorithm"] == a]
        if d.empty:
            continue
        lat = d["latency_s"]
        ref = d[d["step"].isin(refs)]
        out[a] = {
            "rate": float(d["rate_hz"].iloc[0]), "steps": len(d),
            "median": _median(lat), "p95": _p(lat, 95), "p99": _p(lat, 99),
            "max": float(lat.max()), "over": float((lat > DEADLINE_S).mean()),
            "kin": _median(d["kinematics_s"]), "first": float(d.sort_values("step")
                                                             ["latency_s"].iloc[0]),
            "optimal": float((d["status"] == "optimal").mean()),
            "verified_ref": float(ref["verified"].mean()) if len(ref) else math.nan,
            "gap": _finite_median(d["gap"]), "iterations": _median(d["iterations"]),
            "statuses": d["status"].value_counts().to_dict(),
        }
    return out


def _reference_steps(t: pd.DataFrame) -> set[int]:
    """Steps where a reference optimum was computed (the gap is not NaN there)."""
    return set(t.loc[~np.isnan(t["gap"].to_numpy(dtype=float)), "step"].tolist())


def table_i(data: Stored) -> str:
    stats = _traj_stats(data)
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
        rows.append([label, paper_cell, _ms(s["median"]), _ms(s["p95"]), paper_ratio,
                     _num(ratio, ".3g"), _num(s["iterations"], "g"), _gap(s["gap"])])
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
        _table(header, rows),
    ])


def settings_section(data: Stored) -> str:
    sinfo = data.settings_info()
    used = sorted(set(data.results["settings"]) | set(data.trajectory["settings"]),
                  key=lambda s: list(sinfo).index(s) if s in sinfo else 99)
    rows = []
    for name in used:
        s = sinfo.get(name, {})
        mi = s.get("max_iter")
        rows.append([f"`{name}`", _num(s.get("tol", math.nan), "g"),
                     "algorithm's own" if mi is None else str(mi),
                     f"{s.get('time_limit', math.nan):g} s", s.get("description", "")])
    parts = [
        "## Tolerance settings",
        "",
        "`tol` is passed to every solver as the target accuracy in phi (absolute "
        "suboptimality); each algorithm maps it onto its own stopping parameters as "
        "documented in its module (quoted below).  `max_iter` is each algorithm's own "
        "iteration cap (its iterations are not comparable); `time_limit` bounds one solve.",
        "",
        _table(["Setting", "tol", "max_iter", "time limit", "Meaning"], rows),
        "",
        _table(["Algorithm", "Description", "Max-det", "Stopping rule (from its module)"],
               [[f"`{a}`", i.get("description", ""), "yes" if i.get("maxdet") else "no",
                 i.get("stopping", "")]
                for a, i in data.algorithm_info().items() if a in data.algorithms()]),
    ]
    return "\n".join(parts)


def _problem_medians(d: pd.DataFrame, time_limit: float) -> dict[str, list[float]]:
    """Per algorithm, per problem: median time, or the time limit if not verified."""
    out: dict[str, list[float]] = {}
    for (a, _p_name), g in d.groupby(["algorithm", "problem"], sort=True):
        ok = g["verified"].mean() >= 0.5
        out.setdefault(a, []).append(float(g["time_s"].median()) if ok else time_limit)
    return out


def finger_tables(data: Stored) -> str:
    res = data.results
    res = res[res["set"].isin(FINGER_SETS)]
    if res.empty:
        return ""
    algs = data.algorithms()
    sinfo = data.settings_info()
    info = data.algorithm_info()
    maxdet = [a for a in algs if info.get(a, {}).get("maxdet", True)]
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
            medians = _problem_medians(d, tl)
            sgm = normalized_sgm(medians, SGM_SHIFT_S, among=maxdet) if medians else {}
            rows = []
            for a in algs:
                g = d[d["algorithm"] == a]
                if g.empty:
                    continue
                rows.append([f"`{a}`", str(g["problem"].nunique()),
                             _pct(float(g["verified"].mean())), _num(sgm.get(a, math.nan)),
                             _ms(_median(g["time_s"])), _ms(_p(g["time_s"], 95)),
                             _num(_median(g["iterations"]), "g"),
                             _gap(_finite_median(g["gap"]))])
            parts += ["", f"### {k} fingers, setting `{setting}`", "",
                      _table(["Algorithm", "Problems", "Success", "SGM time (1 = best)",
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
    }
    setting = _primary_setting(data)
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
                        + [_pct(float(g["verified"].mean())), _ms(_median(g["time_s"])),
                           _gap(_finite_median(g["gap"]))])
        parts += ["", f"## {title}", "",
                  f"{text}  Setting `{setting}`; status counts over the "
                  f"{first['problem'].nunique()} problems (first repetition); verified share "
                  "and median time over every solve.",
                  "", _table(["Algorithm"] + [f"`{s}`" for s in statuses]
                             + ["Verified", "Median [ms]", "Median gap"], rows)]
    return "\n".join(parts).lstrip("\n")


def trajectory_section(data: Stored) -> str:
    stats = _traj_stats(data)
    if not stats:
        return ""
    from gfobench.trajectory_run import DEADLINE_S

    info = data.last_run.get("trajectory") or {}
    n_full, full_rate = info.get("steps"), info.get("rate_hz")

    def steps_cell(s: dict) -> str:
        if not (n_full and full_rate):
            return str(s["steps"])
        expected = len(range(0, int(n_full), max(1, round(full_rate / s["rate"]))))
        return str(s["steps"]) if s["steps"] >= expected else f"{s['steps']} of {expected} (cut)"

    rows = [[f"`{a}`", f"{s['rate']:g}", steps_cell(s), _ms(s["median"]), _ms(s["p99"]),
             _ms(s["max"]), _pct(s["over"]), _ms(s["kin"]), _ms(s["first"]),
             _pct(s["optimal"]), _pct(s["verified_ref"]), _gap(s["gap"]),
             _num(s["iterations"], "g")] for a, s in stats.items()]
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
        f"{len(_reference_steps(data.trajectory))} steps (shared by all algorithms); "
        f"*verified* and *gap* refer to those.  Deadline: {DEADLINE_S * 1e3:g} ms.",
        "",
        _table(["Algorithm", "Rate [Hz]", "Steps", "Median [ms]", "p99 [ms]", "Max [ms]",
                f"> {DEADLINE_S * 1e3:g} ms", "Kinematics [ms]", "First step [ms]",
                "Optimal", "Verified (ref. steps)", "Median gap", "Median iterations"], rows),
    ])


def metadata_section(data: Stored) -> str:
    run = data.last_run
    if not run:
        return "## Run\n\nNo run metadata (metadata.json) in this directory."
    versions = run.get("versions") or {}
    lines = [
        "## Run",
        "",
        f"- Command: `{run.get('command', '?')}`",
        f"- Date: {run.get('date', '?')}; wall time {run.get('elapsed_s', '?')} s"
        + ("" if run.get("finished", True) else " (interrupted)"),
        f"- Machine: {run.get('cpu', '?')}, {run.get('cpu_count', '?')} logical CPUs, "
        f"{run.get('platform', '?')}",
        f"- gfobench {run.get('gfobench', '?')}, git commit `{run.get('git_commit')}`; "
        f"Python {run.get('python', '?')}",
        "- Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items() if v),
    ]
    if len(data.runs) > 1:
        lines += ["", f"This directory holds {len(data.runs)} runs (resumed or extended); "
                  "rows measured earlier were kept:", ""]
        lines += [f"- {r.get('date', '?')}: `{r.get('command', '?')}` ({r.get('rows', 0)} "
                  f"rows, {r.get('trajectory_rows', 0)} trajectory rows)" for r in data.runs]
    return "\n".join(lines)


def columns_section() -> str:
    return "\n".join([
        "## What the columns mean",
        "",
        "`results.parquet` holds one row per timed solve, `trajectory.parquet` one row per "
        "control step, `convergence.parquet` and `gradient_path.parquet` the per-iteration "
        "data of the convergence figures; `metadata.json` describes every run.",
        "",
        _table(["Column", "Meaning"], [[f"`{c}`", COLUMN_DOC.get(c, "")]
                                       for c in RESULTS.names]),
        "",
        "Per-step table: "
        + ", ".join(f"`{c}`" for c in TRAJECTORY.names)
        + "; `latency_s = kinematics_s + setup_s + solve_s`, `rate_hz` the control rate the "
        "algorithm was run at, `normal_forces` every finger's x_n.  Statistics: median and "
        "percentiles with linear interpolation (numpy); SGM as in qpbenchmark "
        "(exp(mean(log(t + shift))) - shift, divided by the best); performance profile as "
        "in Dolan and More (2002).",
    ])


# -- figures --------------------------------------------------------------------------
def figures(data: Stored, out: Path) -> list[tuple[str, str]]:
    """Draw every figure the data allows; (file name, caption) of each."""
    from gfobench import plots
    from gfobench.trajectory_run import DEADLINE_S

    algs = data.algorithms()
    info = data.algorithm_info()
    res, traj = data.results, data.trajectory
    setting = _primary_setting(data)
    made: list[tuple[str, str]] = []

    def add(name: str, ok: bool, caption: str) -> None:
        if ok:
            made.append((name, caption))

    conv = data.convergence[data.convergence["problem"] == "experiment"]
    add("convergence_forces.png", plots.convergence_forces(conv, out / "convergence_forces.png"),
        "Contact forces per Newton iteration on the experiment grasp (paper Figs. 7-8a); "
        "solid: " + ", dashed: ".join(dict.fromkeys(conv["algorithm"])) + ".")
    add("convergence_cost.png", plots.convergence_cost(conv, out / "convergence_cost.png"),
        "The cost phi per iteration on the experiment grasp and its distance to the optimum "
        "(paper Fig. 8b).")
    gp = data.gradient_path
    add("gradient_y.png", plots.gradient_y(gp, out / "gradient_y.png"),
        "Algorithm 1 (gradient method, h = 5) from y = 0 on Example 1 with the paper's V: "
        "y per step (paper Figs. 3 and 4a).")
    add("gradient_lambda.png", plots.gradient_lambda(gp, out / "gradient_lambda.png"),
        "lambda_min(Q~(y)) along Algorithm 1 on Example 1 (paper Fig. 4b).")
    rs = res[(res["settings"] == setting) & res["set"].isin(FINGER_SETS)]
    add("time_vs_fingers.png", plots.time_vs_fingers(rs, out / "time_vs_fingers.png", algs),
        f"Time per solve against the number of fingers, setting `{setting}`, random grasps: "
        "median over every solve, band p5-p95; log scale.")
    costs, names = _profile_costs(res[res["settings"] == setting], algs)
    dashed = [a for a in names if not info.get(a, {}).get("maxdet", True)]
    add("performance_profile.png",
        plots.profile(costs, names, out / "performance_profile.png", dashed),
        f"Dolan-More performance profile of the solve time over every problem of the grid, "
        f"setting `{setting}`: rho(tau) is the share of problems an algorithm solves "
        "(verified) within tau times the fastest verified algorithm.  Dashed: algorithms "
        "that do not minimize phi (their success means a verified feasible point).")
    add("trajectory_latency.png",
        plots.trajectory_latency(traj, out / "trajectory_latency.png", algs, DEADLINE_S),
        "Distribution of the per-step latency along the trajectory, kinematics included "
        "(empirical CDF; the dotted line is the 1 kHz deadline).")
    maxdet = [a for a in algs if info.get(a, {}).get("maxdet", True)]
    baselines = [a for a in algs if a in BASELINES]
    add("trajectory_forces.png",
        plots.trajectory_forces(traj, out / "trajectory_forces.png", maxdet, baselines),
        "Optimal normal force of each finger along the trajectory (paper Figs. 9-11a): the "
        "max-det algorithms (solid) coincide; dashed: baselines that minimize other costs "
        "(" + ", ".join(baselines) + ").  The feasible points of htl-phase1 and gradient "
        "are not drawn.")
    return made


def _primary_setting(data: Stored) -> str:
    used = list(dict.fromkeys(list(data.results["settings"]) + list(data.trajectory[
        "settings"])))
    return "mid" if "mid" in used else (used[0] if used else "mid")


def _profile_costs(res: pd.DataFrame, algs: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    """costs[problem, algorithm]: median time if verified (most repetitions), else inf."""
    names = [a for a in algs if a in set(res["algorithm"])]
    if res.empty or not names:
        return np.zeros((0, 0)), names
    g = res.groupby(["set", "problem", "algorithm"], sort=True)
    med = g["time_s"].median()
    ok = g["verified"].mean() >= 0.5
    cost = med.where(ok, np.inf).unstack("algorithm").reindex(columns=names)
    cost = cost.fillna(np.inf).to_numpy(dtype=float)
    return np.maximum(cost, 1e-9), names


# -- the report -----------------------------------------------------------------------
def render(data: Stored, figs: Sequence[tuple[str, str]]) -> str:
    res = data.results
    n_prob = res.groupby(["set", "problem"]).ngroups if len(res) else 0
    intro = (
        "Built by `gfobench report` from the stored results in this directory: "
        f"{len(res)} timed solves of {n_prob} problems by {len(data.algorithms())} "
        f"algorithms, and {len(data.trajectory)} trajectory steps.  Every result was checked "
        "independently (balance, friction cones, gap to a reference optimum); a claim that "
        "fails the check is counted as `wrong`, never as a success."
    )
    sections = [
        "# gfobench report", "", intro, "",
        table_i(data) if len(data.trajectory) else "## Table I\n\nNo trajectory in this run.",
        "", trajectory_section(data),
        "", finger_tables(data),
        "", status_tables(data),
        "", "## Figures", "",
        "\n\n".join(f"![{cap}]({name})\n\n*{cap}*" for name, cap in figs) or "No figures.",
        "", settings_section(data),
        "", metadata_section(data),
        "", columns_section(), "",
    ]
    text = "\n".join(sections)
    while "\n\n\n" in text:
        text = text.replace("\n\n\n", "\n\n")
    return text


def build(out: Path) -> Path:
    """Rebuild ``OUT/report.md`` and its PNG figures from the stored data."""
    out = Path(out)
    data = load(out)
    figs = figures(data, out)
    path = out / REPORT
    tmp = out / f".{REPORT}.tmp"
    tmp.write_text(render(data, figs))
    tmp.replace(path)
    return path


__all__ = ["build", "load", "render", "Stored", "SCHEMAS"]
