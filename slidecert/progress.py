"""Progress of the long commands on a terminal's stderr: one ``rich`` bar per task, or nothing.

The analysis reports :class:`~slidecert.vocabulary.progress.ProgressEvent`\\ s through a
callback and never prints; this module is the one place that turns them into output.
:func:`progress_display` is the context manager the commands use::

    with progress_display(quiet=args.quiet, json=args.json) as progress:
        result = api.search(spec, progress=progress)

It yields the callback, or None when nothing is to be shown: with ``--quiet``, with
``--json``, or when stderr is not a terminal (a pipe, a file, a CI log).  Then ``rich`` is
not even imported, and stderr carries exactly what it carries without this module.

On a terminal each task (``ProgressEvent.task``) is one line: its name, a bar, ``done/total``
(items decided / items known so far; ``?`` while unknown), the best bound so far, the
elapsed and the estimated remaining time.  The display is transient: it is erased when the
block ends, normally or by an exception (Ctrl-C, SIGTERM, an error), so the result on stdout
and the one-line messages on stderr read as without it.  It replaces neither ``sys.stdout``
nor ``sys.stderr`` (rich's redirection is off) and swallows no exception, so the staging
of :mod:`slidecert.outputs` still leaves no partial file behind.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import Any, TextIO

from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent

__all__ = ["BAR_CHARS", "REFRESH_PER_SECOND", "TASK_CHARS", "ProgressBars", "is_terminal",
           "progress_display", "progress_for"]

REFRESH_PER_SECOND = 4
"""Redraws per second (by rich's refresh thread; an event itself only records the state)."""

TASK_CHARS = 48
"""Longest task name kept; a longer one is cut with an ellipsis (and again to fit the line)."""

BAR_CHARS = 12
"""Width of the bar itself."""


def is_terminal(stream: object) -> bool:
    """Whether ``stream`` is a terminal (``isatty()``; False for a closed or odd stream)."""
    isatty = getattr(stream, "isatty", None)
    if isatty is None:
        return False
    try:
        return bool(isatty())
    except (OSError, ValueError):  # a closed file
        return False


def _cut(text: str, chars: int) -> str:
    return text if len(text) <= chars else text[: chars - 1] + "…"


class ProgressBars:
    """The callback: records each event in a ``rich.progress.Progress``, one task per name.

    Parameters
    ----------
    progress
        A started ``rich.progress.Progress`` with a ``best`` field in its columns.
    """

    def __init__(self, progress: Any) -> None:
        self._progress = progress
        self._tasks: dict[str, Any] = {}

    def __call__(self, event: ProgressEvent) -> None:
        """Show ``event``: create its task's line on first sight, then update it."""
        best = event.best or ""
        total = event.total
        if event.finished and (total is None or total < event.done):
            total = event.done  # a finished task is a full bar
        task_id = self._tasks.get(event.task)
        if task_id is None:
            task_id = self._progress.add_task(_cut(event.task, TASK_CHARS), total=total,
                                              completed=event.done, best=best)
            self._tasks[event.task] = task_id
        # (update, not add_task, marks a full bar finished: its eta reads 0:00:00)
        self._progress.update(task_id, completed=event.done, total=total, best=best)
        if event.finished:
            self._progress.stop_task(task_id)  # its clock stops at the time it took


def _bars(stream: TextIO) -> Any:
    """The ``rich.progress.Progress`` drawn on ``stream`` (imports rich).

    The line fills the terminal's width; the bar, ``done/total`` and the times keep their
    widths and the task name and the best bound share the rest (cut with an ellipsis), so
    every column stays on an 80-column terminal."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.table import Column

    def shrinking(ratio: int) -> Column:
        return Column(ratio=ratio, no_wrap=True, overflow="ellipsis", min_width=8)

    return Progress(TextColumn("{task.description}", markup=False, table_column=shrinking(3)),
                    BarColumn(bar_width=BAR_CHARS), MofNCompleteColumn(),
                    TextColumn("{task.fields[best]}", markup=False, table_column=shrinking(2)),
                    TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                    console=Console(file=stream), expand=True,
                    transient=True, redirect_stdout=False, redirect_stderr=False,
                    refresh_per_second=REFRESH_PER_SECOND)


@contextmanager
def progress_display(*, quiet: bool = False, json: bool = False,
                     stream: TextIO | None = None) -> Iterator[ProgressCallback | None]:
    """Show the progress events of the block on ``stream`` (default: ``sys.stderr``).

    Parameters
    ----------
    quiet
        ``--quiet``: show nothing.
    json
        ``--json``: show nothing (the output is for a program).
    stream
        Where the bars go; nothing is shown unless it is a terminal.

    Yields
    ------
    ProgressCallback or None
        The callback to pass as ``progress=`` to the library, or None when nothing is
        shown (then ``rich`` is not imported).
    """
    out = sys.stderr if stream is None else stream
    if quiet or json or not is_terminal(out):
        yield None
        return
    bars = _bars(out)
    with bars:  # stops the refresh thread and erases the lines on any exit
        yield ProgressBars(bars)


def progress_for(args: object) -> AbstractContextManager[ProgressCallback | None]:
    """:func:`progress_display` for a subcommand's parsed arguments (``--quiet``, ``--json``)."""
    return progress_display(quiet=bool(getattr(args, "quiet", False)),
                            json=bool(getattr(args, "json", False)))
