"""Progress of a long computation, as the analysis reports it; rendering it is the CLI's.

The analysis layers (the branch and bound of :mod:`slidecert.analysis.lmi.certificate`,
the Monte-Carlo batches of :mod:`slidecert.sim`, the searches) take an optional
``progress`` callback and call it with a :class:`ProgressEvent` after each work item;
they never print.  :mod:`slidecert.progress` turns the events into a bar on a terminal's
stderr (or nothing: with ``--json``, ``--quiet``, or when stderr is not a terminal).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["ProgressCallback", "ProgressEvent"]


@dataclass(frozen=True, slots=True, kw_only=True)
class ProgressEvent:
    """One step of a long task.

    ``task`` names it (e.g. ``"family 'parameter box around (63)'"``); ``done`` work
    items are decided and ``total`` are known so far (done + queued; None when unknown,
    it may grow as a branch and bound splits boxes); ``best`` is the best bound so far in
    words (``"|e| <= 0.684 um"``); ``finished`` is set on the task's last event.
    """

    task: str
    done: int
    total: int | None = None
    best: str | None = None
    finished: bool = False


ProgressCallback = Callable[[ProgressEvent], None]
"""What a long computation calls after each work item (it must return quickly)."""
