"""A sweep's progress: missions done and failed, missions per minute and the time left.

`SweepProgress` counts; `RichBar` draws a progress bar on the terminal (rich, on stderr); `JsonLines`
writes one JSON object per update to a stream (`--json-progress`), for a scheduler or a notebook:

    {"event": "progress", "done": 12, "failed": 1, "skipped": 40, "total": 60, "per_minute": 3.1,
     "eta_s": 135.0, "elapsed_s": 232.4, "last": "mine/frontier/none/seed3", "last_status": "ok"}

The rate counts only missions flown by this run (skipped ones, done before, cost nothing).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import IO, Any, Protocol


@dataclass
class SweepProgress:
    """Counts of one run of a sweep. `total`: its missions, skipped (already in the store) included."""

    total: int
    skipped: int = 0
    done: int = 0
    failed: int = 0
    started: float = field(default_factory=time.monotonic)
    last: str = ""
    last_status: str = ""

    @property
    def flown(self) -> int:
        return self.done + self.failed

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self.started

    @property
    def per_minute(self) -> float:
        return 60.0 * self.flown / self.elapsed_s if self.flown and self.elapsed_s > 0 else 0.0

    @property
    def eta_s(self) -> float | None:
        left = self.total - self.skipped - self.flown
        if left <= 0:
            return 0.0
        return 60.0 * left / self.per_minute if self.per_minute > 0 else None

    def record(self, label: str, ok: bool) -> None:
        self.last, self.last_status = label, "ok" if ok else "failed"
        if ok:
            self.done += 1
        else:
            self.failed += 1

    def to_dict(self, event: str = "progress") -> dict[str, Any]:
        eta = self.eta_s
        return {"event": event, "done": self.done, "failed": self.failed, "skipped": self.skipped,
                "total": self.total, "per_minute": round(self.per_minute, 3),
                "eta_s": None if eta is None else round(eta, 1), "elapsed_s": round(self.elapsed_s, 1),
                "last": self.last, "last_status": self.last_status}


class ProgressView(Protocol):
    def update(self, progress: SweepProgress) -> None: ...

    def close(self, progress: SweepProgress, event: str = "end") -> None: ...


class JsonLines:
    """One JSON line per update on `stream` (flushed, so a reader sees it at once)."""

    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream

    def update(self, progress: SweepProgress) -> None:
        self.stream.write(json.dumps(progress.to_dict()) + "\n")
        self.stream.flush()

    def close(self, progress: SweepProgress, event: str = "end") -> None:
        self.stream.write(json.dumps(progress.to_dict(event)) + "\n")
        self.stream.flush()


class RichBar:
    """A rich progress bar: done of total (skipped ones count as done), failed, per minute, ETA."""

    def __init__(self, progress: SweepProgress, stream: IO[str]) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                             TextColumn("{task.fields[failed]} failed"), TextColumn("{task.fields[rate]}/min"),
                             TextColumn("ETA {task.fields[eta]}"), TimeElapsedColumn(),
                             console=Console(file=stream), transient=False)
        self._task = self._bar.add_task("sweep", total=progress.total, completed=progress.skipped, failed=0,
                                        rate="-", eta="-")
        self._bar.start()

    def update(self, progress: SweepProgress) -> None:
        eta = progress.eta_s
        self._bar.update(self._task, completed=progress.skipped + progress.flown, failed=progress.failed,
                         rate=f"{progress.per_minute:.1f}", eta="-" if eta is None else _clock(eta))
        if progress.last_status == "failed":
            self._bar.console.print(f"failed: {progress.last}")

    def close(self, progress: SweepProgress, event: str = "end") -> None:
        self.update(progress)
        self._bar.stop()


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
