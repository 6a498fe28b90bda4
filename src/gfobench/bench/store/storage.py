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
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TextIO

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from gfobench.bench.store.schema import FUZZ, SCHEMAS, Schema
from gfobench.errors import GfobenchError, SchemaError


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


def read_fuzz_rows(run: Path) -> pd.DataFrame | None:
    """A fuzz directory's rows: the store's (``fuzz.parquet`` and its journal), else the
    files of the runs before the fuzz went through the store (``rows.parquet``,
    ``rows.csv``, read as written); None without rows."""
    run = Path(run)
    if (run / f"{FUZZ.name}.parquet").exists() or (run / f".{FUZZ.name}.journal.jsonl").exists():
        return read_table(run, FUZZ)
    for name, read in (("rows.parquet", pd.read_parquet), ("rows.csv", pd.read_csv)):
        if (run / name).exists():
            return read(run / name)
    return None


DISCARD = "__discard__"  # a journal line that removes the row with this key


class Table:
    """One stored table: ``OUT/<name>.parquet`` and its journal.

    The journal (``OUT/.<name>.journal.jsonl``) is the table's complete, append-only log:
    every row is written there first (flushed at once, so a kill loses no measured row),
    discards are logged as tombstones, and the parquet file is a compacted snapshot of it,
    rewritten atomically every ``flush_every`` seconds.  A parquet file that cannot be read
    is set aside (``<name>.parquet.damaged``, named in ``warnings``) and the rows are
    rebuilt from the journal.  A directory copied without its journal (e.g. a committed
    ``results/``) reads from the parquet file alone.
    """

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
        self._jf: TextIO | None = None
        self.filled: list[str] = []  # columns the stored file lacked (schema defaults used)
        self.warnings: list[str] = []  # what was recovered, and from where
        if create:
            self.out.mkdir(parents=True, exist_ok=True)
        self._load()

    # -- reading ----------------------------------------------------------------------
    def _load(self) -> None:
        table = None
        if self.path.exists():
            try:
                table = pq.read_table(self.path)
            except Exception as exc:  # pyarrow raises several types on a bad file
                if not self.journal.exists():
                    raise GfobenchError(f"{self.path}: not a readable parquet file ({exc}) "
                                        "and no journal to rebuild it from") from None
                damaged = self.path.with_name(self.path.name + ".damaged")
                self.path.replace(damaged)
                self.warnings.append(f"{self.path} was not readable ({exc}); set aside as "
                                     f"{damaged.name}, rows rebuilt from {self.journal.name}")
                self._dirty = True
        if table is not None:
            try:
                for c in self.schema.names:  # columns added since the file was written
                    if c not in table.schema.names and c in self.schema.defaults:
                        self.filled.append(c)
                        table = table.append_column(c, pa.array(
                            [self.schema.defaults[c]] * table.num_rows))
                if set(table.schema.names) == set(self.schema.names):
                    table = table.select(self.schema.names)
                if table.schema.names != self.schema.names:
                    raise ValueError("other columns")
                table = table.cast(self.schema.arrow)
            except (ValueError, TypeError, NotImplementedError) as exc:
                raise GfobenchError(f"{self.path}: does not match the {self.schema.name} "
                                    f"schema ({exc}); use another --out") from None
            for row in table.to_pylist():
                self._put(row)
        snapshot = dict(self._rows)
        if self.journal.exists():
            for line in self.journal.read_text().splitlines():
                try:
                    data = json.loads(line)
                    if DISCARD in data:
                        self._rows.pop(tuple(data[DISCARD]), None)
                        continue
                    row = self.schema.check_row(self.schema.defaults | data)
                except (ValueError, TypeError, KeyError):  # a line torn by a kill
                    continue
                self._put(row)
            # rows the snapshot lacks (written after its last flush): rewrite it
            self._dirty = self._dirty or self._rows.keys() != snapshot.keys() or any(
                not _same(self._rows[k], snapshot[k]) for k in snapshot)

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
        self._log("".join(json.dumps(_jsonable(r)) + "\n" for r in checked))
        for r in checked:
            self._put(r)
        self._dirty = True
        if time.monotonic() - self._last_flush >= self.flush_every:
            self.flush()

    def _log(self, text: str) -> None:
        if self._jf is None:
            self._jf = open(self.journal, "a", encoding="utf-8")  # noqa: SIM115
        self._jf.write(text)
        self._jf.flush()

    def discard(self, keys: Iterable[tuple]) -> None:
        """Forget rows (``--rerun``): a tombstone in the journal, gone from the snapshot at
        the next flush."""
        gone = [k for k in keys if self._rows.pop(k, None) is not None]
        if gone:
            self._log("".join(json.dumps({DISCARD: list(k)}) + "\n" for k in gone))
            self._dirty = True

    def flush(self) -> None:
        """Rewrite the parquet snapshot atomically from every row (the journal stays)."""
        self._last_flush = time.monotonic()
        if not self._dirty:
            return
        write_parquet(self.schema.arrow_rows(self._rows.values(), checked=True), self.schema,
                      self.path)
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


def _same(a: dict, b: dict) -> bool:
    """Equal rows (NaN equal to NaN)."""
    return a is b or all(x == y or (x != x and y != y) for x, y in zip(a.values(), b.values(),
                                                                        strict=True))


def _jsonable(row: dict) -> dict:
    # json writes inf/nan as Infinity/NaN and reads them back; keep that explicit here
    return {k: (float(v) if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in row.items()}


def fold_journals(out: Path) -> None:
    """A finished run: every table's journal folded into its parquet file, then removed
    (the parquet holds every row; a journal only matters while a run may be killed)."""
    for name, schema in SCHEMAS.items():
        journal = Path(out) / f".{name}.journal.jsonl"
        if not journal.exists():
            continue
        table = Table(out, schema, create=False)
        table._dirty = True  # write the snapshot from the merged rows, then drop the log
        table.close()
        if len(read_table(out, schema)) == len(table):
            journal.unlink()
