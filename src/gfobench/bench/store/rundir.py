"""A run directory belongs to one run: its key, and a lock while a run writes it.

The key is everything that decides what is measured (the grid, seed, settings,
algorithms, trajectory options) plus the gfobench version and git commit.  A run resumes
only a directory whose stored key is its own; a directory holding other results is refused,
so rows of different configurations, commits or grids never mix.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from gfobench.bench.store.metadata import METADATA, read_metadata
from gfobench.errors import GfobenchError, RunDirError

#: RunConfig fields that do not change what a run measures (where it runs: a run resumes
#: with another number of workers or on another cluster)
NOT_IN_KEY = ("out", "rerun", "workers", "scheduler", "chunk_s", "in_process")
LOCK = ".lock"
#: the files that hold a run's rows: the benchmark's, the fuzz's (and the fuzz's before it
#: went through the store: rows.parquet, rows.csv)
RESULT_FILES = ("results.parquet", "trajectory.parquet", "fuzz.parquet", "rows.parquet",
                "rows.csv")


def run_key(config: Mapping[str, Any], version: str, commit: str | None) -> dict:
    """The key of a run: its measuring configuration, version and commit."""
    return {"config": {k: v for k, v in config.items() if k not in NOT_IN_KEY},
            "gfobench": version, "git_commit": commit}


def digest(key: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:16]


def holds_results(out: Path) -> bool:
    """True when ``out`` has any stored or journaled rows."""
    out = Path(out)
    return any((out / f).exists() for f in RESULT_FILES) or any(out.glob(".*.journal.jsonl"))


def _plain(value: Any) -> Any:
    """``value`` as stored (JSON): tuples and lists alike, so only real changes show."""
    return json.loads(json.dumps(value, sort_keys=True, default=str))


def differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """What differs between two flat keys, ``name old -> new``; only what differs."""
    diffs = []
    for k in sorted(set(old) | set(new)):
        a, b = _plain(old.get(k)), _plain(new.get(k))
        if a != b:
            diffs.append(f"{k} {a!r} -> {b!r}")
    return "; ".join(diffs) or "unknown"


def check_resumable(out: Path, key: Mapping[str, Any]) -> None:
    """RunDirError unless ``out`` is empty of results or holds a run with this key."""
    out = Path(out)
    if not holds_results(out):
        return
    try:
        runs = read_metadata(out)
    except GfobenchError:
        raise RunDirError(f"{out} holds results but its {METADATA} is damaged, so it cannot "
                          "be told which run they belong to; use another --out "
                          "(gfobench report still reads the results)") from None
    stored = next((r.get("key") for r in reversed(runs) if r.get("key")), None)
    if stored is None:
        raise RunDirError(f"{out} holds results of a run without a key (older gfobench or "
                          "copied files); use another --out")
    if digest(stored) != digest(key):
        flat_old = stored.get("config", {}) | {k: stored.get(k) for k in ("gfobench",
                                                                          "git_commit")}
        flat_new = dict(key.get("config", {})) | {k: key.get(k) for k in ("gfobench",
                                                                          "git_commit")}
        raise RunDirError(f"{out} holds results of another run ({differences(flat_old, flat_new)}"
                          "); use another --out, or the same options and code to resume")


class RunLock:
    """An exclusive lock on ``OUT/.lock`` while a run writes ``OUT`` (released on exit,
    also when the process dies)."""

    def __init__(self, out: Path) -> None:
        self.path = Path(out) / LOCK
        self._f: IO[str] | None = None

    def __enter__(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        f = open(self.path, "a+", encoding="utf-8")  # noqa: SIM115
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            holder = f.read().strip() or "?"
            f.close()
            raise RunDirError(f"another gfobench run (pid {holder}) is writing "
                              f"{self.path.parent}; wait for it or use another --out") from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        self._f = f
        return self

    def __exit__(self, *exc: object) -> None:
        if self._f is not None:
            fcntl.flock(self._f, fcntl.LOCK_UN)
            self._f.close()
            self._f = None
