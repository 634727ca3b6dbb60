"""A deadline that survives the trip to a worker on another machine.

:class:`slidecert.limits.Deadline` is on this machine's monotonic clock; a work item
carries a :class:`PortableDeadline` instead, on the wall clock (synchronised between the
machines of a cluster), and the worker turns it back into a ``Deadline`` on its own
monotonic clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from slidecert.limits import Deadline

__all__ = ["PortableDeadline"]


@dataclass(frozen=True, slots=True, kw_only=True)
class PortableDeadline:
    """``seconds`` of budget that run out at ``wall`` (``time.time()``)."""

    seconds: float | None
    wall: float
    option: str = "--time-limit"

    @classmethod
    def of(cls, deadline: Deadline | None) -> PortableDeadline | None:
        if deadline is None:
            return None
        return cls(seconds=deadline.seconds, option=deadline.option,
                   wall=time.time() + deadline.remaining())

    def local(self) -> Deadline:
        """The same instant on this machine's monotonic clock."""
        return Deadline(seconds=self.seconds, option=self.option,
                        at=time.monotonic() + (self.wall - time.time()))
