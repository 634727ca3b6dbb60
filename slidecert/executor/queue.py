"""Work computed ahead on an executor's workers, results taken in the program's own order.

A :class:`WorkQueue` turns any executor into a work queue whose results do not depend on
it: the caller (the branch and bound, the Monte-Carlo sweep) is an ordinary serial
program that asks :meth:`WorkQueue.take` for one keyed item after another, in an order
its results alone decide; :meth:`WorkQueue.want` tells the queue, in priority order,
which items it will (or may) ask for next.  Whenever a worker is free the queue starts
the first wanted item not yet started, so the workers stay busy (a worker that finishes
takes the next item) while every decision is made in the serial order.  An item is a
pure function of its key, so an item computed speculatively and never taken costs time,
never a different result.

Memory stays bounded: at most ``session.workers`` items run at once, and only the first
``lookahead`` wanted items are considered.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Hashable, Iterable
from typing import Any

from .base import Session, Ticket

__all__ = ["NOT_BACK", "WorkQueue"]


class _NotBack:
    def __repr__(self) -> str:
        return "NOT_BACK"


NOT_BACK: Any = _NotBack()
"""What :meth:`WorkQueue.take` returns for an item not back by its ``until``."""


class WorkQueue:
    """Keyed items run ahead on ``session``'s workers, taken one at a time by key."""

    def __init__(self, session: Session, *, lookahead: int | None = None) -> None:
        self._session = session
        self.capacity = max(1, session.workers)
        self.lookahead = lookahead if lookahead is not None else 4 * self.capacity + 4
        self._tickets: dict[Hashable, Ticket] = {}  # submitted, not taken
        self._taken: set[Hashable] = set()
        self._wanted: list[tuple[Hashable, Any]] = []
        self.submitted = 0
        self.taken = 0

    def want(self, wanted: Iterable[tuple[Hashable, Any]]) -> None:
        """The (key, item) pairs the caller will or may take next, most certain first;
        replaces the previous list and starts items on free workers."""
        self._wanted = list(itertools.islice(wanted, self.lookahead))
        self._fill()

    def _running(self) -> list[Ticket]:
        return [t for t in self._tickets.values() if not t.done]

    def _submit(self, key: Hashable, item: Any) -> Ticket:
        ticket = self._session.submit(item)
        self._tickets[key] = ticket
        self.submitted += 1
        return ticket

    def _fill(self) -> None:
        running = len(self._running())
        for key, item in self._wanted:
            if running >= self.capacity:
                break
            if key in self._tickets or key in self._taken:
                continue
            self._submit(key, item)
            running += 1

    def take(self, key: Hashable, item: Any, until: float | None = None) -> Any:
        """The result of ``item`` (known by ``key``), started now if it was not; its
        exception is raised here.  ``until`` (``time.monotonic()``): past it, an item
        not back is :data:`NOT_BACK`.  Each key is taken once."""
        if key in self._taken:
            raise KeyError(f"work item {key!r} was already taken")
        ticket = self._tickets.get(key) or self._submit(key, item)
        while not ticket.done:
            others = [t for t in self._running() if t is not ticket]
            timeout = None if until is None else max(0.0, until - time.monotonic())
            self._session.wait([ticket, *others], timeout)
            self._fill()
            if not ticket.done and until is not None and time.monotonic() >= until:
                return NOT_BACK
        del self._tickets[key]
        self._taken.add(key)
        self.taken += 1
        return self._session.result(ticket)

    def started(self, key: Hashable) -> bool:
        """True when ``key``'s item was submitted (running, back or taken)."""
        return key in self._tickets or key in self._taken

    def done(self, key: Hashable) -> bool:
        """True when ``key``'s item is back (not yet taken)."""
        ticket = self._tickets.get(key)
        return ticket is not None and ticket.done
