"""Local worker processes: a :class:`concurrent.futures.ProcessPoolExecutor` per session.

Each session starts its workers with the session's ``fn`` and ``shared`` installed by
the pool's initializer; the items travel alone.  Where it is safe (one thread, numba's
parallel layer not started) the workers are forks of this process and inherit ``fn``
and ``shared`` without a copy, in milliseconds.  A process that has run numba's OpenMP
threads (the Monte-Carlo kernel) or holds other threads (a Dask client) cannot fork
safely ("fork() called from a process already using GNU OpenMP" kills the child): then
the workers come from multiprocessing's fork server, which imports :data:`PRELOAD` once
(seconds, overlapped with the caller's work by :meth:`ProcessExecutor.warm`) and exits
when this process does, and each worker unpickles ``shared`` once.

A worker ignores Ctrl-C (the parent handles it and stops the pool) and never outlives
this process: on Linux the kernel kills it when its parent (this process or the fork
server) dies (``PR_SET_PDEATHSIG``), and everywhere a watchdog thread exits it within
:data:`WATCHDOG_SECONDS` once its parent or this process is gone.  A worker that dies
breaks the pool; the session starts a new one and submits the items that were lost
again, up to :data:`RESTARTS` times.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from .base import Executor, Session, Ticket, WorkerLost

__all__ = ["PRELOAD", "RESTARTS", "STOP_GRACE", "WATCHDOG_SECONDS", "ProcessExecutor",
           "ProcessSession"]

PRELOAD = ("slidecert.analysis.lmi.certificate", "slidecert.sim.monte_carlo")
"""Modules the fork server imports once: those whose functions the sessions run (named,
not imported: the executor sits below them)."""

RESTARTS = 3
"""Times a session replaces a broken pool (a worker killed) before it gives up."""
WATCHDOG_SECONDS = 0.5
"""How often a worker checks that its parent is alive (where the kernel cannot tell it)."""
STOP_GRACE = 2.0
"""Seconds a stopped worker has to exit after SIGTERM before it is sent SIGKILL."""
_PR_SET_PDEATHSIG = 1

_WORKER: tuple[Callable[[Any, Any], Any], Any] | None = None
"""In a worker process: the session's (fn, shared)."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's (a reused pid): not ours, but alive
        return True
    return True


def _die_with(owner: int) -> None:
    """Exit this worker when its parent (the fork server, or ``owner`` itself) or
    ``owner`` (the process that started the pool) is gone."""
    import signal

    parent = os.getppid()
    try:  # Linux: the kernel sends SIGKILL when the parent dies
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        while os.getppid() == parent and _alive(owner):
            time.sleep(WATCHDOG_SECONDS)
        os._exit(1)

    if not _alive(owner):  # gone before the kernel was told
        os._exit(1)
    threading.Thread(target=watch, name="slidecert-watchdog", daemon=True).start()


def _init_worker(fn: Callable[[Any, Any], Any], shared: Any, owner: int) -> None:
    import signal

    global _WORKER
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    # SIGTERM (the pool's terminate) kills a worker at once: the parent's handler, inherited
    # by a fork, raises in the main thread only, and when the kernel delivers the signal to
    # the watchdog thread a main thread blocked on the call queue's lock never sees it (a
    # worker hung in Queue.get and its parent in pool.shutdown, seen under make demo)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with(owner)
    _WORKER = (fn, shared)


def _call(item: Any) -> Any:
    assert _WORKER is not None, "a slidecert worker without its session"
    fn, shared = _WORKER
    return fn(shared, item)


def _fork_is_safe() -> bool:
    """One thread, and numba's threading layer (OpenMP, TBB) never started here."""
    import sys

    parallel = sys.modules.get("numba.np.ufunc.parallel")
    return threading.active_count() == 1 and not getattr(parallel, "_is_initialized", False)


def _context() -> Any:
    import multiprocessing

    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and _fork_is_safe():
        return multiprocessing.get_context("fork")
    if "forkserver" not in methods:
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    # without "__main__": a worker does not re-import the caller's script (which breaks a
    # script that calls the library at top level); the sessions' functions live in PRELOAD
    ctx.set_forkserver_preload(list(PRELOAD))
    return ctx


def _stop(pool: cf.ProcessPoolExecutor) -> None:
    """Stop a pool's workers now, running items included, and reap them."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
    else:
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
    for proc in procs:  # a worker that did not die of SIGTERM within the grace is killed,
        proc.join(STOP_GRACE)  # so that shutdown(wait=True) below cannot wait forever
        if proc.is_alive():
            proc.kill()
            proc.join(STOP_GRACE)
    pool.shutdown(wait=True, cancel_futures=True)


class ProcessSession(Session):
    """A pool of worker processes running ``fn(shared, item)``."""

    def __init__(self, fn: Callable[[Any, Any], Any], shared: Any, workers: int) -> None:
        self._fn = fn
        self._shared = shared
        self.workers = workers
        self._restarts = 0
        self._pool: cf.ProcessPoolExecutor | None = None
        self._open: list[Ticket] = []  # submitted, not done (resubmitted if the pool breaks)

    def _start(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=_context(), initializer=_init_worker,
                initargs=(self._fn, self._shared, os.getpid()))
        return self._pool

    def submit(self, item: Any) -> Ticket:
        ticket = Ticket(item)
        ticket.handle = self._start().submit(_call, item)
        self._open.append(ticket)
        return ticket

    def _restart(self) -> None:
        """A worker died: a new pool, and every open item submitted to it again."""
        self._restarts += 1
        if self._restarts > RESTARTS:
            raise WorkerLost(f"local worker processes died {self._restarts} times; the "
                             "items they ran are lost (out of memory, or killed)")
        if self._pool is not None:
            pool, self._pool = self._pool, None
            _stop(pool)
        pool = self._start()
        for ticket in self._open:
            ticket.handle = pool.submit(_call, ticket.item)

    def wait(self, tickets: Sequence[Ticket], timeout: float | None) -> list[Ticket]:
        done = [t for t in tickets if t.done]
        if done or not tickets:
            return done
        futures = {t.handle: t for t in tickets}
        finished, _ = cf.wait(futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        broken = False
        for future in finished:
            ticket = futures[future]
            exc = future.exception()
            if isinstance(exc, cf.process.BrokenProcessPool):
                broken = True
                continue
            ticket.done = True
            ticket.value, ticket.error = (None, exc) if exc is not None else (future.result(), None)
            self._open.remove(ticket)
        if broken:
            self._restart()
        return [t for t in tickets if t.done]

    def close(self, *, abandon: bool = False) -> None:
        if self._pool is not None:
            pool, self._pool = self._pool, None
            if abandon:
                _stop(pool)
            else:
                pool.shutdown(wait=True)
        self._open.clear()


class ProcessExecutor(Executor):
    """``workers`` local processes per session (``processes:N``)."""

    def __init__(self, workers: int) -> None:
        self.name = f"processes:{workers}"
        self._workers = workers

    @property
    def workers(self) -> int:
        return self._workers

    def warm(self) -> None:
        """Start the fork server now, if the workers will need it: it imports
        :data:`PRELOAD` while this process works."""
        ctx = _context()
        if ctx.get_start_method() == "forkserver":
            from multiprocessing import forkserver

            forkserver.ensure_running()

    def session(self, fn: Callable[[Any, Any], Any], shared: Any) -> Session:
        return ProcessSession(fn, shared, self._workers)
