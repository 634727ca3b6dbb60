"""Opening executors, and the one a command runs under (a context variable).

A library call takes ``executor=`` (an open :class:`~slidecert.executor.base.Executor`,
an address, or None); None means the executor of the innermost :func:`using` block,
else ``SLIDECERT_SCHEDULER``, else the default for the kind of work
(:data:`~slidecert.executor.address.DEFAULTS`).  ``slidecert report --scheduler`` opens
one executor with :func:`using` and every certificate and simulation inside runs on it
(a LocalCluster is started once).  The executor never changes a result, only where it
is computed, so this is not a global default of the kind STYLE.md rules out.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

from .address import DEFAULTS, SCHEDULER_ENV, Address, default_workers, parse_address
from .base import Executor

__all__ = ["current", "executor_for", "open_executor", "using"]

_CURRENT: ContextVar[Executor | None] = ContextVar("slidecert_executor", default=None)


def open_executor(address: Address | str, *, work: str = "boxes") -> Executor:
    """An executor for ``address`` (its workers start at its first session)."""
    addr = address if isinstance(address, Address) else parse_address(address)
    kind = DEFAULTS[work] if addr.kind == "auto" else addr.kind
    if kind == "serial":
        from .serial import SerialExecutor

        return SerialExecutor()
    if kind == "processes":
        from .processes import ProcessExecutor

        return ProcessExecutor(addr.workers or default_workers())
    from .dask_cluster import DaskExecutor

    if kind == "local":
        return DaskExecutor(workers=addr.workers or default_workers())
    return DaskExecutor(address=addr.url)


def _from_environment() -> Address | None:
    text = os.environ.get(SCHEDULER_ENV)
    return None if text is None or not text.strip() else parse_address(text, SCHEDULER_ENV)


def current() -> Executor | None:
    """The executor of the innermost :func:`using` block (None outside)."""
    return _CURRENT.get()


@contextmanager
def using(address: Address | str | None) -> Iterator[Executor | None]:
    """Run the block's work on one executor opened from ``address`` (None:
    ``SLIDECERT_SCHEDULER``; when that is unset too, each call keeps its own default),
    closed (a LocalCluster stopped) when the block ends, Ctrl-C included."""
    addr = parse_address(address) if isinstance(address, str) else address
    if addr is None:
        addr = _from_environment()
    if addr is None or addr.kind == "auto":
        yield None
        return
    executor = open_executor(addr)
    token = _CURRENT.set(executor)
    try:
        executor.warm()  # an unreachable scheduler is an error now, before any work
        yield executor
    finally:
        _CURRENT.reset(token)
        executor.close()


@contextmanager
def executor_for(executor: Executor | Address | str | None, *, work: str) -> Iterator[Executor]:
    """The executor a call runs on: ``executor`` if open (left open), else the current
    one, else one opened for the call from the address, the environment or the default
    for ``work`` (``"boxes"``, ``"monte-carlo"``) and closed when it returns."""
    if isinstance(executor, Executor):
        yield executor
        return
    if executor is None and (cur := current()) is not None:
        yield cur
        return
    addr = parse_address(executor, "executor") if isinstance(executor, str) else executor
    if addr is None:
        addr = _from_environment() or Address(kind="auto")
    opened = open_executor(addr, work=work)
    try:
        yield opened
    finally:
        opened.close()
