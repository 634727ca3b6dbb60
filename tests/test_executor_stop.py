"""Stopping local worker processes never waits forever (a hang seen under `make demo`).

The parent's SIGTERM handler (:func:`slidecert.outputs.cleanup_on_sigterm`) raises in the
main thread only; a forked worker inherited it, and when the kernel delivered the pool's
SIGTERM to the worker's watchdog thread, the worker's main thread, blocked on the call
queue's lock, never saw it: the worker lived on and the parent waited in
``pool.shutdown(wait=True)`` for good.  Workers now take SIGTERM's default action, and a
worker that survives SIGTERM is killed after :data:`STOP_GRACE` seconds.
"""

from __future__ import annotations

import signal
import time

from slidecert.executor import NOT_BACK, WorkQueue, open_executor
from slidecert.executor.processes import STOP_GRACE
from slidecert.outputs import cleanup_on_sigterm


def _sigterm_disposition(shared: None, item: int) -> bool:
    return signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def _ignores_sigterm(shared: float, item: int) -> int:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a worker that would survive terminate()
    time.sleep(shared)
    return item


def test_a_worker_dies_of_sigterm_whatever_its_parent_installed() -> None:
    previous = signal.getsignal(signal.SIGTERM)
    cleanup_on_sigterm()  # as every command does
    try:
        with open_executor("processes:1") as ex, ex.session(_sigterm_disposition, None) as s:
            assert WorkQueue(s).take(0, 0) is True
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_worker_that_survives_sigterm_is_killed_when_the_session_stops() -> None:
    """Closing the session while the worker ignores SIGTERM returns within the grace (not
    after the item's 60 s, and not never)."""
    t0 = time.monotonic()
    with open_executor("processes:1") as ex, ex.session(_ignores_sigterm, 60.0) as session:
        work = WorkQueue(session)
        assert work.take(0, 0, until=time.monotonic() + 1.0) is NOT_BACK
    assert time.monotonic() - t0 < 1.0 + 3 * STOP_GRACE + 5
