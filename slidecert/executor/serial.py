"""The serial executor: every item in this process, when its result is asked for.

The default for tiny jobs and the reference of the determinism tests: an item runs only
when :meth:`SerialSession.wait` is asked for it, so a serial run never computes an
item a parallel run would have started speculatively.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .base import Executor, Session, Ticket

__all__ = ["SerialExecutor", "SerialSession"]


class SerialSession(Session):
    """``fn(shared, item)`` run in this process, one at a time."""

    def __init__(self, fn: Callable[[Any, Any], Any], shared: Any) -> None:
        self._fn = fn
        self._shared = shared
        self.workers = 1

    def submit(self, item: Any) -> Ticket:
        return Ticket(item)

    def wait(self, tickets: Sequence[Ticket], timeout: float | None) -> list[Ticket]:
        done = [t for t in tickets if t.done]
        if done or not tickets:
            return done
        ticket = tickets[0]  # the one needed now; the item checks its own deadline
        try:
            ticket.value = self._fn(self._shared, ticket.item)
        except Exception as exc:  # raised again by result(), as a call would (not Ctrl-C)
            ticket.error = exc
        ticket.done = True
        return [ticket]

    def close(self, *, abandon: bool = False) -> None:
        pass


class SerialExecutor(Executor):
    """No workers: items run in the calling process."""

    def __init__(self) -> None:
        self.name = "serial"

    @property
    def workers(self) -> int:
        return 1

    def session(self, fn: Callable[[Any, Any], Any], shared: Any) -> Session:
        return SerialSession(fn, shared)
