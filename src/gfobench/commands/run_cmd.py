"""``gfobench run``: the benchmark grid, the trajectory experiment, the report."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from gfobench.errors import UsageError

#: the smoke test: every set, algorithm and experiment at the smallest size that fills every
#: table (one problem per set and number of fingers, two repetitions, trajectory passes cut
#: at 0.1 s); about a minute with the kernels cached (results/README.md)
QUICK = {"count": 1, "scaling_count": 1, "near_singular_count": 1, "repeat": 2,
         "settings": ("mid",), "trajectory_cap_s": 0.1, "time_limit_cap": 0.25,
         "liqin_repeat": 7, "public_rounds": 3}


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="run the benchmark and write results, report and plots",
        description="Run problem sets x algorithms x settings x repetitions, the trajectory "
                    "experiment and the convergence data; write OUT/results.parquet, "
                    "OUT/trajectory.parquet, OUT/report.md and PNG figures.  Resumes a run "
                    "of the same options and code in OUT (rows already there are skipped "
                    "unless --rerun); OUT holding another run's results is refused.")
    p.add_argument("--sets", nargs="+", metavar="SET",
                   help="problem sets (default: paper random singular infeasible trajectory; "
                        "with --problems: none)")
    p.add_argument("--problems", nargs="+", metavar="FILE_OR_DIR",
                   help="your own problem files (or directories of *.json), benchmarked as "
                        "the set 'user' in the same tables and report")
    p.add_argument("--algorithms", nargs="+", metavar="NAME",
                   help="algorithms (default: every available one; see gfobench list)")
    p.add_argument("--fingers", default="2-6", help="numbers of fingers: 2-6 or 3,4 (default 2-6)")
    p.add_argument("--count", type=int, help="problems per set and number of fingers (default 10)")
    p.add_argument("--repeat", type=int, help="timed repetitions per solve (default 5)")
    p.add_argument("--settings", nargs="+", metavar="NAME",
                   help="tolerance settings: low mid high (default: all three)")
    p.add_argument("--seed", type=int, default=0, help="base seed of the generators (default 0)")
    p.add_argument("--out", default=None,
                   help="output directory (default: a new runs/<date-time>/); an existing "
                        "one is resumed only by a run of the same options and code")
    p.add_argument("--quick", action="store_true",
                   help="a small grid (1 problem per set and size, 3 repetitions, setting mid, "
                        "short trajectory passes): a few minutes")
    p.add_argument("--rerun", action="store_true", help="measure again rows already stored")
    p.add_argument("--control-period", type=float, metavar="SECONDS",
                   help="Table I's control period along the trajectory (default 0.07, the "
                        "paper's; a 1 kHz table is always made beside it)")
    p.add_argument("--trajectory-cap", type=float, metavar="SECONDS",
                   help="wall time after which one trajectory pass is cut (default 8, "
                        "quick 0.2)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="run the grid on a local dask cluster of N single-threaded worker "
                        "processes (needs gfobench[dask]; default: serial, in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the grid on the dask cluster at ADDRESS (e.g. tcp://host:8786; "
                        "its workers need this gfobench)")
    p.add_argument("--chunk-seconds", type=float, metavar="S",
                   help="with --workers/--scheduler: at least S estimated seconds of solves "
                        "per dask task (default 0.5)")
    p.add_argument("--in-process", action="store_true",
                   help="solve in this process (debugging): no worker process per algorithm, "
                        "so a solver that hangs or crashes stops the run")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=handle)


def _names(values: list[str] | None) -> tuple[str, ...] | None:
    if values is None:
        return None
    out = tuple(v.strip() for raw in values for v in raw.split(",") if v.strip())
    if not out:
        raise UsageError("an empty list of names")
    return out


def parse_fingers(text: str) -> tuple[int, ...]:
    """'2-6' -> (2, 3, 4, 5, 6); '3,5' -> (3, 5)."""
    from gfobench.problems.generators import MAX_CONTACTS

    out: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                lo, hi = (int(v) for v in part.split("-", 1))
                out += list(range(lo, hi + 1))
            else:
                out.append(int(part))
    except ValueError:
        raise UsageError(f"--fingers: expected a range like 2-6 or a list like 3,4, got {text!r}"
                       ) from None
    if not out or any(not 2 <= k <= MAX_CONTACTS for k in out):
        raise UsageError(f"--fingers: numbers of fingers must be in 2..{MAX_CONTACTS}, "
                         f"got {text!r}")
    return tuple(sorted(set(out)))


def default_out() -> str:
    """A new directory per run: runs/<UTC date-time>."""
    from datetime import UTC, datetime

    return f"runs/{datetime.now(UTC):%Y%m%d-%H%M%S}"


def config_from_args(args):
    from gfobench import algorithms
    from gfobench.bench.config import ALL_SETS, RunConfig
    from gfobench.bench.settings import SETTINGS

    out = args.out or default_out()
    cfg = RunConfig(out=out, seed=args.seed, rerun=args.rerun,
                    quick=args.quick, fingers=parse_fingers(args.fingers))
    if args.quick:
        cfg = replace(cfg, **QUICK)
    if args.problems:  # resolved: the same files from another directory are the same run
        cfg = replace(cfg, problems=tuple(str(Path(p).resolve()) for p in args.problems),
                      sets=())
    sets = _names(args.sets)
    if sets is not None:
        bad = [s for s in sets if s not in ALL_SETS]
        if bad:
            raise UsageError(f"--sets: unknown set {bad[0]!r}; choose from {', '.join(ALL_SETS)}")
        cfg = replace(cfg, sets=tuple(dict.fromkeys(sets)))
    algs = _names(args.algorithms)
    if algs is not None:
        bad = [a for a in algs if a not in algorithms.available()]
        if bad:
            raise UsageError(f"--algorithms: unknown algorithm {bad[0]!r}; available: "
                           f"{', '.join(algorithms.available())}")
        cfg = replace(cfg, algorithms=tuple(dict.fromkeys(algs)))
    settings = _names(args.settings)
    if settings is not None:
        bad = [s for s in settings if s not in SETTINGS]
        if bad:
            raise UsageError(f"--settings: unknown setting {bad[0]!r}; choose from "
                           f"{', '.join(SETTINGS)}")
        cfg = replace(cfg, settings=tuple(dict.fromkeys(settings)))
    for opt, value in (("count", args.count), ("repeat", args.repeat)):
        if value is not None:
            if value < 1:
                raise UsageError(f"--{opt} must be >= 1, got {value}")
            cfg = replace(cfg, **{opt: value})
    cfg = _where(cfg, args)
    if args.control_period is not None:
        if not 1e-4 <= args.control_period <= 8.0:
            raise UsageError(f"--control-period must be in [1e-4, 8] s, got "
                             f"{args.control_period}")
        cfg = replace(cfg, control_period_s=args.control_period)
    if args.trajectory_cap is not None:
        if not args.trajectory_cap > 0:
            raise UsageError(f"--trajectory-cap must be > 0, got {args.trajectory_cap}")
        cfg = replace(cfg, trajectory_cap_s=args.trajectory_cap)
    return cfg


def _where(cfg, args):
    """--workers / --scheduler / --chunk-seconds: where the grid runs (not the run key)."""
    if args.workers is not None and args.scheduler is not None:
        raise UsageError("--workers and --scheduler exclude each other")
    if args.workers is not None:
        if args.workers < 1:
            raise UsageError(f"--workers must be >= 1, got {args.workers}")
        cfg = replace(cfg, workers=args.workers)
    if args.scheduler is not None:
        if not args.scheduler.strip():
            raise UsageError("--scheduler: an empty address")
        cfg = replace(cfg, scheduler=args.scheduler.strip())
    if args.chunk_seconds is not None:
        if not args.chunk_seconds > 0:
            raise UsageError(f"--chunk-seconds must be > 0, got {args.chunk_seconds}")
        cfg = replace(cfg, chunk_s=args.chunk_seconds)
    if args.in_process:
        if cfg.distributed:
            raise UsageError("--in-process and --workers/--scheduler exclude each other")
        cfg = replace(cfg, in_process=True)
    return cfg


def command_line(args, out: str | None = None) -> list[str]:
    """The options of this run as a command line (for the run metadata), with the output
    directory it wrote."""
    argv = ["run"]
    for opt in ("problems", "sets", "algorithms", "settings"):
        if getattr(args, opt) is not None:
            argv += [f"--{opt}", *getattr(args, opt)]
    if args.fingers != "2-6":
        argv += ["--fingers", args.fingers]
    for opt in ("count", "repeat", "control_period", "trajectory_cap", "workers",
                "chunk_seconds"):
        if getattr(args, opt) is not None:
            argv += [f"--{opt.replace('_', '-')}", f"{getattr(args, opt):g}"]
    if args.seed != 0:
        argv += ["--seed", str(args.seed)]
    if args.scheduler is not None:
        argv += ["--scheduler", args.scheduler]
    argv += ["--out", out or args.out or default_out()]
    argv += [f"--{f.replace('_', '-')}" for f in ("quick", "rerun", "in_process",
                                                          "no_progress")
             if getattr(args, f)]
    return argv


def handle(args) -> int:
    from rich.console import Console

    from gfobench.bench.orchestrate import run
    from gfobench.commands.progress import RichProgress
    from gfobench.report.build import build

    cfg = config_from_args(args)
    argv = command_line(args, cfg.out)
    if cfg.distributed:
        from gfobench.bench.workers.distributed import physical_cores, require

        require()
        if cfg.workers > physical_cores():
            print(f"gfobench run: warning: {cfg.workers} workers on {physical_cores()} "
                  "physical cores: timings are oversubscribed (the report says so)",
                  file=sys.stderr)

    def starting(out) -> None:  # once OUT accepts this run, before anything is written
        print(f"gfobench run: writing {out}/", file=sys.stderr, flush=True)

    with RichProgress(Console(stderr=True), enabled=not args.no_progress) as progress:
        summary = run(cfg, argv=argv, progress=progress, starting=starting)
    path = build(cfg.out)
    print_summary(cfg.out, summary)
    print(f"report: {path}")
    return 0


_SHORT = {"optimal": "opt", "feasible": "feas", "infeasible": "inf", "singular": "sing",
          "max_iter": "max", "time_limit": "time", "failed": "fail", "crashed": "crash",
          "wrong": "WRONG"}


def print_summary(out, summary, console=None) -> None:
    """One line per algorithm over every stored row of OUT (whole names and numbers at any
    width: ``commands.table``)."""
    import numpy as np

    from gfobench.commands.table import print_table
    from gfobench.report.data import load

    data = load(out)
    title = (f"gfobench run: {summary.rows} solves measured, {summary.skipped} kept, "
             f"{summary.trajectory_rows} trajectory steps, {summary.elapsed_s:.0f} s")
    cols = ("algorithm", "solves", "verified", "median ms", "statuses",
            "trajectory median ms", "p99 ms")
    res, traj = data.results, data.trajectory
    rows = []
    for a in data.algorithms():
        d = res[res["algorithm"] == a]
        tr = traj[traj["algorithm"] == a]["latency_s"].to_numpy()
        counts = d["status"].value_counts()
        rows.append([a, str(len(d)), f"{100 * d['verified'].mean():.0f}%" if len(d) else "-",
                     f"{1e3 * d['time_s'].median():.3g}" if len(d) else "-",
                     " ".join(f"{_SHORT.get(k, k)} {v}" for k, v in counts.items()),
                     f"{1e3 * np.median(tr):.3g}" if tr.size else "-",
                     f"{1e3 * np.percentile(tr, 99):.3g}" if tr.size else "-"])
    print_table(cols, rows, title=title,
                right=("solves", "verified", "median ms", "trajectory median ms", "p99 ms"))
