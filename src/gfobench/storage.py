"""Results on disk: parquet tables written atomically, a journal so no measured row is lost,
and the run metadata.

Every row is appended to ``OUT/.<table>.journal.jsonl`` as soon as it is measured; the table
``OUT/<table>.parquet`` is rewritten from time to time through a temporary file and
``os.replace``, after which the journal is emptied.  A run killed at any moment leaves a
valid parquet file plus a journal holding the rows measured since; loading merges both
(a torn last journal line is dropped) and keeps one row per key, the newest.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from importlib import metadata as importlib_metadata
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from gfobench.errors import GfobenchError
from gfobench.schema import Schema, SchemaError

METADATA = "metadata.json"


def _fsync_replace(tmp: Path, path: Path) -> None:
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_parquet(df: pd.DataFrame | pa.Table, schema: Schema, path: Path) -> None:
    """Check ``df`` against ``schema`` and write it atomically (temp file + os.replace)."""
    table = df if isinstance(df, pa.Table) else schema.to_arrow(df)
    if table.schema != schema.arrow:
        raise SchemaError(f"{schema.name} table: schema {table.schema} is not {schema.arrow}")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        _fsync_replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json(data: object, path: Path) -> None:
    """Write JSON atomically."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")
        _fsync_replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def read_table(out: Path, schema: Schema) -> pd.DataFrame:
    """The stored rows of one table (parquet + journal), checked; empty if none."""
    return Table(out, schema, create=False).frame()


class Table:
    """One stored table: ``OUT/<name>.parquet`` plus the journal of rows not yet in it."""

    def __init__(self, out: Path, schema: Schema, *, flush_every: float = 5.0,
                 create: bool = True) -> None:
        self.out = Path(out)
        self.schema = schema
        self.path = self.out / f"{schema.name}.parquet"
        self.journal = self.out / f".{schema.name}.journal.jsonl"
        self.flush_every = flush_every
        self._rows: dict[tuple, dict] = {}
        self._dirty = False
        self._last_flush = time.monotonic()
        self._jf = None
        if create:
            self.out.mkdir(parents=True, exist_ok=True)
        self._load()

    # -- reading ----------------------------------------------------------------------
    def _load(self) -> None:
        if self.path.exists():
            try:
                table = pq.read_table(self.path)
            except Exception as exc:  # pyarrow raises several types on a bad file
                raise GfobenchError(f"{self.path}: not a readable parquet file ({exc})") from None
            try:
                if table.schema.names != self.schema.names:
                    raise ValueError("other columns")
                table = table.cast(self.schema.arrow)
            except (ValueError, TypeError, NotImplementedError) as exc:
                raise GfobenchError(f"{self.path}: does not match the {self.schema.name} "
                                    f"schema ({exc}); use another --out") from None
            for row in table.to_pylist():
                self._put(row)
        if self.journal.exists():
            for line in self.journal.read_text().splitlines():
                try:
                    row = self.schema.check_row(json.loads(line))
                except (ValueError, TypeError):  # a line torn by a kill: not a measured row
                    continue
                self._put(row)
                self._dirty = True

    def _put(self, row: dict) -> None:
        self._rows[tuple(row[c] for c in self.schema.key)] = row

    def keys(self) -> set[tuple]:
        """Keys (``schema.key`` values) of the stored rows."""
        return set(self._rows)

    def rows(self) -> list[dict]:
        return list(self._rows.values())

    def frame(self) -> pd.DataFrame:
        return self.schema.frame(self._rows.values(), checked=True)

    def __len__(self) -> int:
        return len(self._rows)

    # -- writing ----------------------------------------------------------------------
    def add(self, rows: Iterable[Mapping[str, object]]) -> None:
        """Check and record rows (journal first, so a kill right after loses nothing)."""
        checked = [self.schema.check_row(r) for r in rows]
        if not checked:
            return
        if self._jf is None:
            self._jf = open(self.journal, "a", encoding="utf-8")  # noqa: SIM115
        self._jf.write("".join(json.dumps(_jsonable(r)) + "\n" for r in checked))
        self._jf.flush()
        for r in checked:
            self._put(r)
        self._dirty = True
        if time.monotonic() - self._last_flush >= self.flush_every:
            self.flush()

    def discard(self, keys: Iterable[tuple]) -> None:
        """Forget rows (``--rerun``); takes effect on disk at the next flush."""
        for k in keys:
            if self._rows.pop(k, None) is not None:
                self._dirty = True

    def flush(self) -> None:
        """Rewrite the parquet file atomically from every row, then empty the journal."""
        self._last_flush = time.monotonic()
        if not self._dirty:
            return
        write_parquet(self.schema.arrow_rows(self._rows.values(), checked=True), self.schema,
                      self.path)
        if self._jf is not None:
            self._jf.close()
            self._jf = None
        self.journal.unlink(missing_ok=True)
        self._dirty = False

    def close(self) -> None:
        self.flush()
        if self._jf is not None:
            self._jf.close()
            self._jf = None

    def __enter__(self) -> Table:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _jsonable(row: dict) -> dict:
    # json writes inf/nan as Infinity/NaN and reads them back; keep that explicit here
    return {k: (float(v) if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in row.items()}


# -- run metadata ---------------------------------------------------------------------
_PACKAGES = ("gfobench", "numpy", "scipy", "cvxpy", "clarabel", "scs", "osqp", "proxsuite",
             "pandas", "pyarrow", "matplotlib", "rich")


def _version(package: str) -> str | None:
    try:
        return importlib_metadata.version(package)
    except importlib_metadata.PackageNotFoundError:
        return None


def _git_commit() -> str | None:
    """HEAD of the checkout gfobench runs from (``-dirty`` with uncommitted changes to tracked
    files); for an installed copy, of the current directory's checkout, if any."""
    for where in (Path(__file__).resolve().parent, Path.cwd()):
        try:
            sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                                 text=True, timeout=5, check=True).stdout.strip()
            # results/ is the run's own output: regenerating it does not make the code dirty
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no",
                                    "--", ".", ":(exclude)results"],
                                   cwd=where, capture_output=True, text=True, timeout=5,
                                   check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            continue
        if sha:
            return sha + ("-dirty" if dirty else "")
    return None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def run_metadata(argv: Sequence[str] | None, config: Mapping[str, object]) -> dict:
    """What a report needs to say which code, machine and options produced a run."""
    from gfobench import __version__

    return {
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "command": "gfobench " + shlex.join(argv if argv is not None else sys.argv[1:]),
        "gfobench": __version__,
        "git_commit": _git_commit(),
        "python": platform.python_version(),
        "versions": {p: _version(p) for p in _PACKAGES},
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "config": dict(config),
    }


def read_metadata(out: Path) -> list[dict]:
    """Every run recorded in ``OUT/metadata.json``, oldest first."""
    path = Path(out) / METADATA
    if not path.exists():
        return []
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise GfobenchError(f"{path}: not valid JSON ({exc})") from None
    return list(data.get("runs", []))


def append_metadata(out: Path, meta: Mapping[str, object]) -> None:
    """Record one run in ``OUT/metadata.json`` (atomically)."""
    runs = read_metadata(out) + [dict(meta)]
    write_json({"runs": runs}, Path(out) / METADATA)


def update_last_run(out: Path, **fields: object) -> None:
    """Amend the newest run's record (e.g. its end time and row counts)."""
    runs = read_metadata(out)
    if runs:
        runs[-1].update(fields)
        write_json({"runs": runs}, Path(out) / METADATA)
