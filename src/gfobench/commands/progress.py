"""The rich progress bar of ``gfobench run`` (a ProgressSink of gfobench.bench.orchestrate)."""

from __future__ import annotations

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
    """A bar on ``console``; ``start(total)`` sizes it, ``update`` advances it."""

    def __init__(self, console: Console, *, enabled: bool = True) -> None:
        self.bar = Progress(TextColumn("{task.description:<44}"), BarColumn(),
                            MofNCompleteColumn(), TimeElapsedColumn(), TextColumn("ETA"),
                            TimeRemainingColumn(), console=console, disable=not enabled)
        self.task: TaskID | None = None

    def __enter__(self) -> RichProgress:
        self.bar.__enter__()
        self.task = self.bar.add_task("planning", total=None)
        return self

    def __exit__(self, *exc: Any) -> None:
        self.bar.__exit__(*exc)

    def start(self, total: int) -> None:
        assert self.task is not None
        self.bar.update(self.task, total=total, completed=0)

    def update(self, description: str, advance: int = 0) -> None:
        assert self.task is not None
        self.bar.update(self.task, description=description, advance=advance)
