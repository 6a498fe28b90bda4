"""The rich progress bar of ``gfobench run`` (a ProgressSink of gfobench.bench.orchestrate)."""

from __future__ import annotations

import time
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


class RichProgress:
    """A bar on ``console``; ``start(total)`` sizes it, ``update`` advances it.  When the
    console is not a terminal (a pipe, a CI log), one plain line per stage instead."""

    def __init__(self, console: Console, *, enabled: bool = True) -> None:
        self.console = console
        self.lines = enabled and not console.is_terminal
        self.bar = Progress(TextColumn("{task.description:<44}"), BarColumn(),
                            MofNCompleteColumn(), TimeElapsedColumn(), TextColumn("ETA"),
                            TimeRemainingColumn(), console=console,
                            disable=not enabled or self.lines)
        self.task: TaskID | None = None
        self.stage = ""
        self.done = 0
        self.total = 0
        self.t0 = time.monotonic()

    def __enter__(self) -> RichProgress:
        self.bar.__enter__()
        self.task = self.bar.add_task("planning", total=None)
        return self

    def __exit__(self, *exc: Any) -> None:
        self.bar.__exit__(*exc)

    def start(self, total: int) -> None:
        assert self.task is not None
        self.total = total
        self.bar.update(self.task, total=total, completed=0)

    def update(self, description: str, advance: int = 0) -> None:
        assert self.task is not None
        self.done += advance
        self.bar.update(self.task, description=description, advance=advance)
        stage = description.split(" [")[0].split(" @")[0]
        if self.lines and stage != self.stage:
            self.stage = stage
            self.console.print(f"[{time.monotonic() - self.t0:6.0f} s] {self.done}/"
                               f"{self.total or '?'} {stage}", markup=False, highlight=False)
