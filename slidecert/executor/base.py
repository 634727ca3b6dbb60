"""The seam every independent work item goes through: an executor, its sessions, tickets.

An :class:`Executor` owns the workers (none, local processes, a Dask cluster); a
:class:`Session` runs one function ``fn(shared, item)`` on many items, with ``shared``
(the spec's context: the reference enclosure, the loop) shipped to each worker once and
the items small picklable dataclasses.  ``submit`` returns a :class:`Ticket`; ``wait``
returns the tickets that are done; ``result`` gives the item's return value or raises
its exception, as a call in this process would.  Nothing here decides which items run
or in what order their results are used: :class:`slidecert.executor.queue.WorkQueue`
does, the same way for every executor, so results never depend on it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

from slidecert.errors import SlidecertError

__all__ = ["Executor", "Session", "Ticket", "WorkerLost"]


class WorkerLost(SlidecertError):
    """Work items were lost with their workers more often than an executor retries them."""


class Ticket:
    """One submitted item: its ``item`` and the executor's handle on it (``handle``)."""

    __slots__ = ("done", "error", "handle", "item", "value")

    def __init__(self, item: Any, handle: Any = None) -> None:
        self.item = item
        self.handle = handle
        self.done = False
        self.value: Any = None
        self.error: BaseException | None = None


class Session(ABC):
    """Items of one function ``fn(shared, item)`` run on an executor's workers."""

    workers: int
    """How many items run at once (the executor's capacity)."""

    @abstractmethod
    def submit(self, item: Any) -> Ticket:
        """Start ``fn(shared, item)`` (a serial session starts it when it is waited for)."""

    @abstractmethod
    def wait(self, tickets: Sequence[Ticket], timeout: float | None) -> list[Ticket]:
        """The tickets of ``tickets`` that are done, waiting up to ``timeout`` seconds
        (None: until one is) for the first.  ``tickets[0]`` is the one the caller needs
        now: a serial session runs it (and ignores the timeout)."""

    def result(self, ticket: Ticket) -> Any:
        """The item's return value; its exception is raised here."""
        if not ticket.done:
            raise RuntimeError("result() of a ticket that is not done")
        if ticket.error is not None:
            raise ticket.error
        return ticket.value

    @abstractmethod
    def close(self, *, abandon: bool = False) -> None:
        """End the session: wait for the items running, or (``abandon``) stop them now."""

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close(abandon=True)  # what is still running is not needed (or an error unwinds)


class Executor(ABC):
    """Where work items run; opened once per command, shared by its sessions."""

    name: str
    """The address it was opened from (``serial``, ``processes:2``, ``local:2``, ``tcp://...``)."""

    @property
    @abstractmethod
    def workers(self) -> int:
        """Items that can run at once (may start the workers)."""

    @abstractmethod
    def session(self, fn: Callable[[Any, Any], Any], shared: Any) -> Session:
        """A session running ``fn(shared, item)``; ``fn`` must be a module-level function."""

    def warm(self) -> None:  # noqa: B027 - only some executors have anything to start early
        """Start what the first session needs in the background (the caller has other
        work first, e.g. the reference enclosure); never required."""

    def close(self) -> None:  # noqa: B027 - most executors start nothing to stop
        """Stop the workers this executor started (nothing for a cluster it only joined)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
