"""Dask: a ``LocalCluster`` slidecert starts and stops (``local:N``), or a running cluster
joined by its scheduler's address (``tcp://host:port``).

``distributed`` is imported here only, when such an executor is opened, so ``import
slidecert`` stays light.  A session scatters ``shared`` to every worker once
(``broadcast``) and submits each item as one task with that future as its argument.
A worker that dies mid-item is replaced by the cluster and its task runs again on
another worker (Dask's ``allowed-failures``, 3 by default); past that the task's
``KilledWorker`` is :class:`~slidecert.executor.base.WorkerLost`.  The cluster's logs
are kept off the terminal (slidecert's stderr is one line per error).

Scattered data is not recomputable, and a broadcast does not keep its copies: Dask's
active memory manager (``ReduceReplicas``, on by default) drops all but one within
seconds.  A worker killed while it holds the last copy of ``shared`` makes the scheduler
forget it and cancel every task that needs it ("already forgotten").  The session then
scatters ``shared`` again and resubmits those items, at most :data:`RESUBMITS` times each.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from typing import Any

from slidecert.errors import SpecError

from .base import Executor, Session, Ticket, WorkerLost

__all__ = ["CONNECT_SECONDS", "RESUBMITS", "RESULT_PACKAGES", "DaskExecutor", "DaskSession"]

CONNECT_SECONDS = 3.0
"""How long joining a scheduler (and waiting for its first worker) may take."""
RESULT_PACKAGES = ("slidecert", "numpy", "scipy", "cvxpy", "clarabel", "flint", "numba")
"""Packages whose versions decide the numbers: a worker must have this process's."""
RESUBMITS = 3
"""How often an item cancelled by the cluster (its ``shared`` lost with a worker) is
resubmitted before it is :class:`~slidecert.executor.base.WorkerLost`."""


def _versions() -> dict[str, str]:
    import importlib

    out = {}
    for name in RESULT_PACKAGES:
        try:
            out[name] = str(getattr(importlib.import_module(name), "__version__", "?"))
        except ImportError:
            out[name] = "missing"
    return out


def _quiet() -> None:
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


class DaskSession(Session):
    """Tasks ``fn(shared, item)`` on a Dask cluster."""

    def __init__(self, client: Any, fn: Callable[[Any, Any], Any], shared: Any,
                 workers: int) -> None:
        self._client = client
        self._fn = fn
        self.workers = workers
        self._value = shared
        self._shared = self._scatter()
        self._finished = threading.Event()  # set by a future's done-callback
        self._resubmitted: dict[Ticket, int] = {}
        self._closed = False

    def _scatter(self) -> Any:
        # one key for the whole of shared (a tuple or dict would be scattered item by item)
        return self._client.scatter([self._value], broadcast=True, hash=False)[0]

    def _future(self, item: Any) -> Any:
        future = self._client.submit(self._fn, self._shared, item, pure=False)
        future.add_done_callback(lambda _: self._finished.set())
        return future

    def submit(self, item: Any) -> Ticket:
        return Ticket(item, self._future(item))

    def _resubmit(self, ticket: Ticket) -> bool:
        """Submit a cancelled item again (scattering ``shared`` again if the cluster lost
        it); False when it was cancelled :data:`RESUBMITS` times already."""
        count = self._resubmitted.get(ticket, 0) + 1
        if count > RESUBMITS:
            return False
        self._resubmitted[ticket] = count
        if self._shared.status != "finished":
            self._shared.release()
            self._shared = self._scatter()
        ticket.handle.release()
        ticket.handle = self._future(ticket.item)
        return True

    def wait(self, tickets: Sequence[Ticket], timeout: float | None) -> list[Ticket]:
        from concurrent.futures import CancelledError

        from distributed.scheduler import KilledWorker

        done = [t for t in tickets if t.done]
        if done or not tickets:
            return done
        self._finished.clear()
        if not any(t.handle.done() for t in tickets):
            self._finished.wait(timeout)
        for t in tickets:
            if t.handle.done():
                try:
                    t.value = t.handle.result()
                except KilledWorker as exc:
                    t.error = WorkerLost(f"a Dask worker died running this item more often than "
                                         f"the cluster retries it: {exc}")
                except CancelledError as exc:
                    if self._closed:
                        t.error = exc
                    elif self._resubmit(t):
                        continue
                    else:
                        t.error = WorkerLost(f"the Dask cluster cancelled this item {RESUBMITS + 1}"
                                             f" times (its input lost with a worker): {exc}")
                except Exception as exc:
                    t.error = exc
                t.done = True
                self._resubmitted.pop(t, None)
                t.handle.release()
        return [t for t in tickets if t.done]

    def close(self, *, abandon: bool = False) -> None:
        # a running task cannot be stopped on a worker: its item checks its own deadline
        self._closed = True
        self._client.cancel([self._shared], force=True)


class DaskExecutor(Executor):
    """A Dask client: on a LocalCluster of ``workers`` processes, or on ``address``."""

    def __init__(self, *, address: str | None = None, workers: int | None = None) -> None:
        self.name = address if address is not None else f"local:{workers}"
        self._address = address
        self._local = workers
        self._client: Any = None
        self._cluster: Any = None

    def _start(self) -> Any:
        if self._client is not None:
            return self._client
        import distributed

        _quiet()
        if self._address is None:
            self._cluster = distributed.LocalCluster(
                n_workers=self._local, threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=logging.CRITICAL)
            self._client = distributed.Client(self._cluster, set_as_default=False)
            return self._client
        try:
            client = distributed.Client(self._address, timeout=CONNECT_SECONDS,
                                        set_as_default=False)
        except Exception as exc:  # refused, unresolvable, timed out: one line, exit 2
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise SpecError("--scheduler", f"cannot reach the Dask scheduler at {self._address}"
                            f": {text}") from None
        try:
            client.wait_for_workers(1, timeout=CONNECT_SECONDS)
        except Exception:
            client.close()
            raise SpecError("--scheduler", f"the Dask scheduler at {self._address} has no "
                            f"worker (none joined within {CONNECT_SECONDS:g} s)") from None
        mine = _versions()
        for worker, theirs in client.run(_versions).items():
            if theirs != mine:
                client.close()
                diff = ", ".join(f"{k} {theirs.get(k)} (here {v})" for k, v in mine.items()
                                 if theirs.get(k) != v)
                raise SpecError("--scheduler", f"Dask worker {worker} runs {diff}: its numbers "
                                "could differ from this process's; install the same versions")
        self._client = client
        return client

    def warm(self) -> None:
        """Join the scheduler (or start the LocalCluster) now: an unreachable address is
        an error before any work, within :data:`CONNECT_SECONDS`."""
        self._start()

    @property
    def workers(self) -> int:
        return max(1, sum(self._start().nthreads().values()))

    def session(self, fn: Callable[[Any, Any], Any], shared: Any) -> Session:
        client = self._start()
        return DaskSession(client, fn, shared, self.workers)

    def worker_pids(self) -> dict[str, int]:
        """The process id of each worker (tests kill one)."""
        import os

        return dict(self._start().run(os.getpid))

    def close(self) -> None:
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
