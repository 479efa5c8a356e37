"""Progress of a sweep on stderr: points done, failures and an ETA; and the one-line warnings
that studies print there."""

from __future__ import annotations

import sys
import time

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.progress import Progress as RichProgress


class Progress:
    """Points done, failures and an ETA: a live bar on a terminal, a line per 10 % elsewhere."""

    def __init__(self, total: int, label: str, enabled: bool = True) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.start = time.perf_counter()
        self.console = Console(stderr=True)
        self.enabled = enabled and total > 0
        self.live = self.enabled and self.console.is_terminal
        self._next_line = 0.1
        if self.live:
            self.bar = RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[failed]} failed"),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=self.console,
            )
            self.task = self.bar.add_task(label, total=total, failed=0)
            self.bar.start()

    def advance(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        if self.live:
            self.bar.update(self.task, advance=1, failed=self.failed)
        elif self.enabled and self.done >= self._next_line * self.total:
            elapsed = time.perf_counter() - self.start
            eta = elapsed / self.done * (self.total - self.done)
            self.console.print(
                f"  {self.done}/{self.total} points, {self.failed} failed, "
                f"{elapsed:.0f} s elapsed, ETA {eta:.0f} s",
                highlight=False,
            )
            self._next_line += 0.1

    def close(self) -> None:
        if self.live:
            self.bar.stop()


def stderr_warning(message: str) -> None:
    """``warning: message`` on stderr (the default ``warn`` of every study)."""
    sys.stderr.write(f"warning: {message}\n")
    sys.stderr.flush()
