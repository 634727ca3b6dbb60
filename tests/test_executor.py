"""The executor seam (slidecert/executor): addresses, the work queue's order, local
processes (results, faults, no worker outliving its parent), an unreachable scheduler."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from slidecert.cli import main
from slidecert.errors import SpecError
from slidecert.executor import NOT_BACK, WorkerLost, WorkQueue, open_executor, parse_address
from slidecert.executor.serial import SerialSession

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"


def _square(shared: int, item: int) -> int:
    return shared * item * item


def _sleepy(shared: float, item: int) -> int:
    time.sleep(shared)
    return item


def _dies_once(shared: str, item: int) -> int:
    """Kills its own worker the first time item 3 runs (a marker file says it did)."""
    marker = Path(shared)
    if item == 3 and not marker.exists():
        marker.write_text("killed")
        os.kill(os.getpid(), signal.SIGKILL)
    return item


def _always_dies(shared: None, item: int) -> int:
    os.kill(os.getpid(), signal.SIGKILL)
    return item


def _fails_on_2(shared: None, item: int) -> int:
    if item == 2:
        raise ValueError("item 2")
    return item


@pytest.mark.parametrize(("text", "kind", "workers"), [
    ("serial", "serial", None), ("processes", "processes", None), ("processes:3", "processes", 3),
    ("local:2", "local", 2), ("local", "local", None), ("auto", "auto", None),
    ("tcp://10.0.0.1:8786", "remote", None), ("tcp://head-node.cluster:8786", "remote", None)])
def test_addresses_parse(text: str, kind: str, workers: int | None) -> None:
    """Every documented address form parses, and prints back as given."""
    addr = parse_address(text)
    assert (addr.kind, addr.workers) == (kind, workers)
    assert str(addr) == text


@pytest.mark.parametrize("text", ["", "threads", "local:0", "processes:-1", "local:100000",
                                  "tcp://host", "tcp://host:0", "tcp://host:99999", "http://h:1"])
def test_bad_addresses_are_spec_errors(text: str) -> None:
    """A malformed address (or N out of range) is a SpecError naming the option."""
    with pytest.raises(SpecError, match="--scheduler"):
        parse_address(text)


@pytest.mark.parametrize("address", ["serial", "processes:2"])
def test_work_queue_results_in_the_callers_order(address: str) -> None:
    """Taken in any order, with any lookahead, each item's result is fn(shared, item)."""
    keys = [5, 1, 4, 0, 3, 2, 6]
    with open_executor(address) as ex, ex.session(_square, 3) as session:
        work = WorkQueue(session)
        out = []
        for k, key in enumerate(keys):
            work.want((j, j) for j in keys[k:])
            out.append(work.take(key, key))
    assert out == [3 * k * k for k in keys]
    assert work.taken == len(keys)


def test_serial_runs_only_what_is_taken() -> None:
    """A serial session computes an item only when it is taken (nothing speculative)."""
    calls: list[int] = []
    session = SerialSession(lambda shared, item: calls.append(item) or item, None)
    work = WorkQueue(session)
    work.want((i, i) for i in range(10))
    assert calls == []
    assert work.take(4, 4) == 4
    assert calls == [4]


def test_an_items_exception_is_raised_where_it_is_taken() -> None:
    """An item's exception reaches the caller at take(), as a call in-process would."""
    with open_executor("processes:2") as ex, ex.session(_fails_on_2, None) as session:
        work = WorkQueue(session)
        work.want((i, i) for i in range(4))
        assert work.take(0, 0) == 0
        with pytest.raises(ValueError, match="item 2"):
            work.take(2, 2)


def test_an_item_not_back_by_its_deadline_is_not_back() -> None:
    """take(until=...) returns NOT_BACK for an item still running, and closing the session
    stops the worker at once (not after the item's 30 s)."""
    t0 = time.monotonic()
    with open_executor("processes:1") as ex, ex.session(_sleepy, 30.0) as session:
        work = WorkQueue(session)
        assert work.take(0, 0, until=time.monotonic() + 0.5) is NOT_BACK
    assert time.monotonic() - t0 < 15


def test_a_killed_worker_process_is_replaced_and_its_item_rerun(tmp_path: Path) -> None:
    """A worker that dies mid-item breaks its pool; the session starts a new one and the
    lost items run again: every result is still there."""
    with open_executor("processes:2") as ex, ex.session(_dies_once, str(tmp_path / "m")) as session:
        work = WorkQueue(session)
        out = []
        for k in range(6):
            work.want((j, j) for j in range(k, 6))
            out.append(work.take(k, k))
    assert out == list(range(6))
    assert (tmp_path / "m").exists()


def test_workers_that_keep_dying_are_an_error() -> None:
    """An item whose worker always dies ends in WorkerLost after a few restarts, not a loop."""
    with open_executor("processes:1") as ex, ex.session(_always_dies, None) as session:
        work = WorkQueue(session)
        with pytest.raises(WorkerLost):
            work.take(0, 0)


_ORPHAN = textwrap.dedent("""
    import sys, time
    from slidecert.executor import WorkQueue, open_executor
    sys.path.insert(0, {tests!r})
    from test_executor import _sleepy
    if __name__ == "__main__":
        with open_executor({address!r}) as ex, ex.session(_sleepy, 600.0) as s:
            work = WorkQueue(s)
            work.want((i, i) for i in range(4))
            print("started", flush=True)
            work.take(0, 0)
""")


def _descendants(pid: int) -> list[int]:
    import psutil

    return [p.pid for p in psutil.Process(pid).children(recursive=True)]


def _gone(pids: list[int], seconds: float) -> list[int]:
    """The pids still alive (zombies count as gone) after waiting up to ``seconds``."""
    import psutil

    end = time.monotonic() + seconds
    while True:
        alive = [p for p in pids if psutil.pid_exists(p)
                 and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        if not alive or time.monotonic() > end:
            return alive
        time.sleep(0.2)


def orphan_check(address: str, tmp_path: Path) -> None:
    """Start items of 600 s on ``address`` in a child python, SIGKILL it, and require
    every process it started to be gone within 10 s."""
    script = tmp_path / "orphan.py"
    script.write_text(_ORPHAN.format(tests=str(ROOT / "tests"), address=address))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "started"
        time.sleep(2)  # the workers have started their items
        workers = _descendants(proc.pid)
        assert workers, "no worker process was started"
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        assert _gone(workers, 10) == []
    finally:
        proc.kill()
        proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()


def test_no_worker_process_outlives_its_parent(tmp_path: Path) -> None:
    """SIGKILL of the parent: its local worker processes are gone soon after (the fork
    pool's workers used to sleep on, ~200 MB each)."""
    orphan_check("processes:2", tmp_path)


def test_an_unreachable_scheduler_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    """--scheduler tcp://... with nothing listening: exit 2 and one line naming the option,
    within seconds (not a hang)."""
    t0 = time.monotonic()
    rc = main(["certify", str(EXAMPLE), "--method", "lmi", "--scheduler", "tcp://127.0.0.1:9"])
    assert time.monotonic() - t0 < 20
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--scheduler" in err[0]
    assert "cannot reach" in err[0]


def test_scheduler_applies_to_the_parallel_work_only(capsys: pytest.CaptureFixture[str]) -> None:
    """--scheduler where nothing runs in parallel would be ignored: a usage error instead."""
    assert main(["certify", str(EXAMPLE), "--scheduler", "serial"]) == 2
    assert main(["simulate", str(EXAMPLE), "--scheduler", "serial"]) == 2
    assert main(["certify", str(EXAMPLE), "--method", "lmi", "--scheduler", "nowhere"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 3
    assert all("--scheduler" in line for line in lines)


def test_a_bad_environment_address_names_the_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    """SLIDECERT_SCHEDULER=garbage is a SpecError naming the variable."""
    from slidecert.executor import executor_for

    monkeypatch.setenv("SLIDECERT_SCHEDULER", "garbage")
    with pytest.raises(SpecError, match="SLIDECERT_SCHEDULER"), executor_for(None, work="boxes"):
        pass
