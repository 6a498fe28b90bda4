"""The reliability fuzz as a run of its own directory, through the benchmark's store.

Every judged solve of ``FuzzPool`` (bench/workers/fuzz.py) is a row of the ``FUZZ`` schema
(bench/store/schema.py), journaled as soon as it is judged and kept in ``OUT/fuzz.parquet``
(bench/store/storage.py).  The directory has a key (bench/store/rundir.py: the options
below but ``out`` and ``workers``, the gfobench version and commit): a run killed at any
moment and started again with the same options judges only the (grasp, algorithm) pairs
it has no row for; a directory holding another fuzz configuration, or any other results,
is refused.  Each start is recorded in ``OUT/metadata.json`` as ``gfobench run`` records
its runs; a finished run writes ``table.md`` (algorithm x category), ``worst.md`` and
``run.json`` (what the report reads).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gfobench.algorithms.worker.process import make_solver
from gfobench.bench.store import storage
from gfobench.bench.store.metadata import _git_commit as git_commit
from gfobench.bench.store.metadata import (
    append_metadata,
    read_metadata,
    run_metadata,
    set_aside_damaged_metadata,
    update_last_run,
)
from gfobench.bench.store.rundir import RunLock, check_resumable, run_key
from gfobench.bench.store.schema import FUZZ, FUZZ_MISSING
from gfobench.bench.workers.fuzz import KILL_AFTER, REFERENCE_KILL_AFTER, FuzzPool
from gfobench.reliability.table import markdown, summarize, worst
from gfobench.version import __version__

FLUSH_S = 30.0  # s between rewrites of fuzz.parquet (the journal holds every row at once)


@dataclass(frozen=True)
class FuzzConfig:
    """What a fuzz run judges (``out`` and ``workers`` are not in its key)."""

    out: Path
    algorithms: tuple[str, ...]
    count: int = 10_000
    start: int = 0
    indices: tuple[int, ...] | None = None  # only these grasps (count and start from them)
    seed: int = 0
    generator: str = "wide"
    time_limit: float | None = 1.0
    workers: int = 1
    kill_after: float = KILL_AFTER
    stop_late: bool = True

    def grasps(self) -> list[int]:
        if self.indices:
            return sorted(set(self.indices))
        return list(range(self.start, self.start + self.count))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["out"], d["algorithms"] = str(self.out), list(self.algorithms)
        d["indices"] = None if self.indices is None else list(self.indices)
        return d


@dataclass
class FuzzSummary:
    """What a call of ``run_fuzz`` leaves: every row of the directory, and its own work."""

    rows: pd.DataFrame  # every stored row, by grasp, then algorithm
    judged: int  # solves judged by this call (the rest were stored)
    elapsed_s: float  # this call's
    restarts: int


def fuzz_row(row: dict[str, Any]) -> dict[str, Any]:
    """A judged row as the schema stores it: what its solve did not say filled in
    (``FUZZ_MISSING``), a time limit of None as nan."""
    filled = {c: FUZZ_MISSING[t] for c, t in FUZZ.columns
              if t in FUZZ_MISSING and row.get(c) is None}
    return row | filled


def ordered(df: pd.DataFrame, algorithms: Sequence[str]) -> pd.DataFrame:
    """The rows by grasp, then in the run's algorithm order (a resumed run's rows, or
    several workers' interleaved ones, in the order of one uninterrupted serial run)."""
    rank = df["algorithm"].map({a: i for i, a in enumerate(algorithms)}).fillna(-1)
    order = np.lexsort((rank.to_numpy(), df["index"].to_numpy()))
    return df.iloc[order].reset_index(drop=True)


def run_fuzz(config: FuzzConfig, *, command: str = "scripts/fuzz.py",
             factory: Callable[[str], Any] = make_solver,
             on_grasp: Callable[[int, int], None] | None = None,
             reference_kill_after: float = REFERENCE_KILL_AFTER) -> FuzzSummary:
    """Judge every (grasp, algorithm) of ``config`` that ``config.out`` has no row for;
    ``on_grasp(done, todo)`` after each grasp; ``factory``: how a worker builds a solver
    (tests); RunDirError for a directory that holds other results."""
    out = Path(config.out)
    key = run_key(config.to_dict(), __version__, git_commit())
    check_resumable(out, key)
    with RunLock(out):
        check_resumable(out, key)  # again, under the lock
        set_aside_damaged_metadata(out)
        append_metadata(out, run_metadata(None, config.to_dict())
                        | {"command": command, "kind": "fuzz", "key": key})
        table = storage.Table(out, FUZZ, flush_every=FLUSH_S)
        grasps = config.grasps()
        done = table.keys()
        todo = sum(any((i, a) not in done for a in config.algorithms) for i in grasps)
        pool = FuzzPool(config.seed, config.algorithms, config.time_limit, config.workers,
                        config.kill_after, reference_kill_after, factory=factory,
                        stop_late=config.stop_late, generator=config.generator)
        t0, judged, finished = time.monotonic(), 0, False
        try:
            for row in pool.run(grasps, done=done, on_grasp=None if on_grasp is None
                                else lambda n: on_grasp(n, todo)):
                table.add([fuzz_row(row)])
                judged += 1
            finished = True
        finally:
            table.close()
            elapsed = time.monotonic() - t0
            update_last_run(out, finished=finished, elapsed_s=round(elapsed, 1),
                            rows=len(table), worker_restarts=pool.restarts,
                            alarm_stops=pool.stops)
        storage.fold_journals(out)
        df = ordered(table.frame(), config.algorithms)
        _write_outputs(out, config, df, command)
    return FuzzSummary(df, judged, elapsed, pool.restarts)


def _write_outputs(out: Path, config: FuzzConfig, df: pd.DataFrame, command: str) -> None:
    """``table.md``, ``worst.md`` and ``run.json`` of a finished run (its times and
    restarts summed over every start recorded in metadata.json)."""
    grasps = config.grasps()
    (out / "table.md").write_text(
        f"# Fuzz reliability: {len(grasps)} {config.generator} grasps (seed {config.seed}, "
        + (f"indices {', '.join(map(str, grasps))}), " if config.indices else
           f"from {config.start}), ")
        + f"time_limit {config.time_limit} s\n\n{markdown(summarize(df))}\n")
    lines = []
    for alg, cases in worst(df).items():
        lines += [f"## {alg}\n", *(f"- {c}" for c in cases), ""]
    (out / "worst.md").write_text("# Worst cases per algorithm\n\n" + "\n".join(lines))
    runs = read_metadata(out)
    starts = [r for r in runs if r.get("key") == runs[-1]["key"]]
    storage.write_json({
        "count": len(grasps), "start": grasps[0] if grasps else config.start,
        "indices": None if config.indices is None else grasps, "seed": config.seed,
        "generator": config.generator, "algorithms": list(config.algorithms),
        "time_limit": config.time_limit, "workers": config.workers,
        "kill_after": config.kill_after, "stop_late": config.stop_late,
        "elapsed_s": sum(r.get("elapsed_s", 0.0) for r in starts), "rows": len(df),
        "worker_restarts": sum(r.get("worker_restarts", 0) for r in starts),
        "alarm_stops": sum(r.get("alarm_stops", 0) for r in starts), "command": command,
        "git_commit": starts[-1].get("git_commit"), "starts": len(starts),
    }, out / "run.json")


def describe(summary: FuzzSummary) -> str:
    """The per-algorithm table, printed at the end of a run."""
    return markdown(summarize(summary.rows, by_category=False))
