#!/usr/bin/env python
"""Reliability fuzz: adversarial grasps through every algorithm, each result judged
independently (issue 10, items 2, 3 and 8).

Usage::

    PYTHONPATH=src python scripts/fuzz.py [-n 10000] [--seed 0] [-a liu-li -a htl ...]
        [--time-limit 1.0] [--workers 2] [--kill-after 20] [--out results/fuzz]
        [--start 0]

- grasps: ``--generator wide`` (the default): ``gfobench.problems.fuzz_wide.wide_grasp``,
  the classic grasps unchanged in 11 of every 14 indices plus 3 new categories (e0 outside
  the dual cones, clusters of duplicated and near contacts, extreme wrench with extreme
  mu); ``--generator classic``: ``gfobench.problems.fuzz.fuzz_grasps`` (categories in its
  docstring), grasp i of category i % 11 (the runs before issue 20); deterministic per
  (seed, i);
- every solve runs in a worker process under a watchdog (``gfobench.bench.workers.fuzz``):
  a solve still running at 1.2 time-limit + 5 ms is stopped by its worker's alarm and
  recorded as ``stopped`` (``--no-stop-late``: not), one still running after
  ``--kill-after`` seconds is killed and recorded as ``hang``, its worker restarted; a
  solve over 2 s wall counts as a hang in the table either way;
- every result is judged by ``gfobench.reliability.judge`` (balance relative to the
  wrench, strict cone membership relative to the force scale, the gap in phi to
  ``gfobench.reference_optimum`` for max-det algorithms; verdicts ``verified``, ``false
  optimal``, ``false infeasible``, ...), and by ``gfobench.verify`` for comparison;
- output, through the benchmark's store (``gfobench.bench.fuzz_run``): ``<out>/fuzz.parquet``
  (one row per solve, the ``FUZZ`` schema; every row journaled as soon as it is judged),
  ``<out>/metadata.json`` (each start, with the run's key), and at the end
  ``<out>/table.md`` (algorithm x category), ``<out>/worst.md`` and ``<out>/run.json``, the
  table printed.  A run that is stopped or killed resumes with the same command: only the
  (grasp, algorithm) pairs without a row are judged; ``--out`` holding another
  configuration (or rows of another commit) is refused (exit 2).

Reproduce one row's grasp: ``grasp_of(seed, index, generator)`` from
``gfobench.problems.fuzz_wide`` (the generator is in run.json; "classic" when absent).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))

import gfobench  # noqa: E402
from gfobench.bench.fuzz_run import FuzzConfig, describe, run_fuzz  # noqa: E402
from gfobench.reliability import markdown, summarize  # noqa: E402


def _args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", "--count", type=int, default=10_000, help="grasps (default 10000)")
    ap.add_argument("--start", type=int, default=0, help="first grasp index (default 0)")
    ap.add_argument("--index", type=int, action="append", dest="indices",
                    help="only this grasp index (repeat; -n and --start then ignored)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--generator", choices=("wide", "classic"), default="wide",
                    help="the grasps (default wide; classic: the runs before issue 20)")
    ap.add_argument("-a", "--algorithm", action="append", dest="algorithms",
                    help="an algorithm (repeat; default: all of gfobench.available())")
    ap.add_argument("--time-limit", type=float, default=1.0, help="per solve [s] (default 1)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--kill-after", type=float, default=20.0,
                    help="a solve running this long is killed as a hang [s] (default 20)")
    ap.add_argument("--out", type=Path, default=Path("results/fuzz"))
    ap.add_argument("--no-stop-late", dest="stop_late", action="store_false",
                    help="no worker alarm: a late solve runs on until --kill-after (default: "
                         "stopped at 1.2 time-limit + 5 ms, verdict 'stopped')")
    return ap.parse_args(argv)


def config(args: argparse.Namespace) -> FuzzConfig:
    """The run's configuration from the command line."""
    indices = tuple(sorted(set(args.indices))) if args.indices else None
    return FuzzConfig(args.out, tuple(args.algorithms or gfobench.available()),
                      len(indices) if indices else args.count,
                      indices[0] if indices else args.start, indices, args.seed,
                      args.generator, args.time_limit, args.workers, args.kill_after,
                      args.stop_late)


def main(argv: list[str] | None = None) -> int:
    args = _args(argv)
    cfg = config(args)
    unknown = sorted(set(cfg.algorithms) - set(gfobench.available()))
    if unknown:
        print(f"unknown algorithm(s): {', '.join(unknown)}", file=sys.stderr)
        return 2
    t0 = time.monotonic()

    def progress(done: int, todo: int) -> None:
        if done % 50 == 0 or done == todo:
            el = time.monotonic() - t0
            print(f"{done}/{todo} grasps, {el:.0f} s, eta {el / done * (todo - done):.0f} s",
                  file=sys.stderr, flush=True)

    command = " ".join(sys.argv) if argv is None else "scripts/fuzz.py " + " ".join(argv)
    try:
        summary = run_fuzz(cfg, command=command, on_grasp=progress)
    except gfobench.GfobenchError as exc:
        print(f"scripts/fuzz.py: error: {exc}", file=sys.stderr)
        return 2
    print(markdown(summarize(summary.rows)) + "\n")
    print(describe(summary))
    print(f"\nper category: {cfg.out / 'table.md'}; worst cases: {cfg.out / 'worst.md'}; "
          f"rows: {cfg.out / 'fuzz.parquet'}; {summary.judged} solves judged in "
          f"{summary.elapsed_s:.0f} s ({len(summary.rows)} stored), {summary.restarts} "
          "worker restarts")
    return 0


if __name__ == "__main__":
    sys.exit(main())
