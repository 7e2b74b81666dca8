"""One progress bar for every long stage: a label, done/total, time, and a note (losses, successes)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


class StageBar:
    """What a stage reports: `start` once its size is known, then `advance` or `update`."""

    def __init__(self, bar, job):
        self._bar, self._job = bar, job

    def start(self, total: int | None, completed: int = 0, note: str = "") -> None:
        self._bar.update(self._job, total=total, completed=completed, note=note)

    def advance(self, n: int = 1, note: str | None = None) -> None:
        self._bar.update(self._job, advance=n, **({} if note is None else {"note": note}))

    def update(self, completed: int, note: str | None = None) -> None:
        self._bar.update(self._job, completed=completed, **({} if note is None else {"note": note}))


def _progress(console, remaining: bool):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    clock = TimeRemainingColumn() if remaining else TimeElapsedColumn()
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), clock,
                    TextColumn("{task.fields[note]}"), console=console, transient=True)


@contextlib.contextmanager
def stage_progress(label: str, total: int | None, console, remaining: bool = True) -> Iterator[StageBar]:
    """A transient bar on `console` (stderr), gone when the stage ends. `remaining`: show the
    time left (a stage of known length) rather than the time spent."""
    with _progress(console, remaining) as bar:
        yield StageBar(bar, bar.add_task(label, total=total, note=""))


class SharedProgress:
    """One display for stages that run at the same time (a terminal holds one live display):
    `stage(label, total)` adds a bar, as `stage_progress` does, and removes it when the stage ends."""

    def __init__(self, console, remaining: bool = False):
        self._bar = _progress(console, remaining)

    def __enter__(self) -> "SharedProgress":
        self._bar.start()
        return self

    def __exit__(self, *exc) -> None:
        self._bar.stop()

    @contextlib.contextmanager
    def stage(self, label: str, total: int | None) -> Iterator[StageBar]:
        job = self._bar.add_task(label, total=total, note="")
        try:
            yield StageBar(self._bar, job)
        finally:
            self._bar.remove_task(job)
