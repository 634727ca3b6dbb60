"""Dask on this machine: a real LocalCluster (2 worker processes) gives the serial run's
JSON byte for byte, a worker killed mid-certificate has its box re-run, and neither a
SIGKILLed parent nor Ctrl-C leaves a worker behind.  Each test starts a cluster (~10 s)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.cli import main
from slidecert.executor import open_executor
from slidecert.executor.dask_cluster import DaskExecutor
from slidecert.jsonout import dumps
from slidecert.spec import loads
from slidecert.vocabulary.progress import ProgressEvent

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text()
FAMILY = TEXT.split("[[plants]]")[0] + '[[plants]]\nname = "nominal"\n\n[[families]]' + \
    TEXT.split("[[families]]")[1]
"""The example's nominal plant and its family: under (28) the whole box and its first
halves fail, so --max-boxes 5 solves five boxes over three levels."""
MAX_BOXES = 5

sys.path.insert(0, str(ROOT / "tests"))
from test_executor import _descendants, _gone, orphan_check  # noqa: E402


@pytest.fixture(scope="module")
def family_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("dask") / "family.toml"
    path.write_text(FAMILY)
    return path


@pytest.fixture(scope="module")
def serial_certificate() -> LmiCertificate:
    return certify_lmi(loads(FAMILY), max_boxes=MAX_BOXES, refine=2, executor="serial")


def _cli_json(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    capsys.readouterr()
    main([*argv, "--json"])
    return capsys.readouterr().out


def test_certify_on_a_local_cluster_is_the_serial_run(family_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """certify --method lmi on a family: --scheduler local:2 prints the JSON of
    --scheduler serial, byte for byte (boxes taken in id order, whoever solved them)."""
    argv = ["certify", str(family_path), "--method", "lmi", "--max-boxes", str(MAX_BOXES)]
    serial = _cli_json([*argv, "--scheduler", "serial"], capsys)
    cluster = _cli_json([*argv, "--scheduler", "local:2"], capsys)
    assert '"sets"' in serial
    assert cluster == serial


def test_monte_carlo_on_a_local_cluster_is_the_serial_run(capsys: pytest.CaptureFixture[str]) -> None:
    """simulate --monte-carlo with random eta: local:2 and serial print the same JSON (each
    batch draws from its own SeedSequence child, whichever worker runs it)."""
    argv = ["simulate", str(EXAMPLE), "--monte-carlo", "3000", "--seed", "5", "--eta", "random",
            "--mu", "1e-3", "--no-crosscheck"]
    serial = _cli_json([*argv, "--scheduler", "serial"], capsys)
    cluster = _cli_json([*argv, "--scheduler", "local:2"], capsys)
    assert '"monte_carlo"' in serial
    assert cluster == serial
    assert _cli_json([*argv, "--seed", "6", "--scheduler", "serial"], capsys) != serial


def test_a_killed_worker_s_box_is_rerun(serial_certificate: LmiCertificate) -> None:
    """SIGKILL one Dask worker while the family's boxes run: the cluster re-runs its box
    and the certificate is complete and equal to the serial one."""
    killed: list[int] = []
    with open_executor("local:2") as ex:
        assert isinstance(ex, DaskExecutor)
        pids = sorted(ex.worker_pids().values())

        def kill_one(event: ProgressEvent) -> None:
            if event.task.startswith("family") and not event.finished and not killed:
                os.kill(pids[0], signal.SIGKILL)  # mid-box: the other boxes are in flight
                killed.append(pids[0])

        cert = certify_lmi(loads(FAMILY), max_boxes=MAX_BOXES, refine=2, executor=ex,
                           progress=kill_one)
        assert killed
        assert sorted(ex.worker_pids().values()) != pids  # the nanny started a new worker
    assert dumps(cert) == dumps(serial_certificate)


def test_no_dask_worker_outlives_its_parent(tmp_path: Path) -> None:
    """SIGKILL of a process that started a LocalCluster: its workers are gone soon after."""
    orphan_check("local:2", tmp_path)


def test_ctrl_c_stops_the_cluster_and_writes_nothing(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) during certify on a
    LocalCluster: exit 130, nothing on stdout, and every process it started is gone.  The
    family is the example's widened to K2 in [140, 170], T2 in [1, 6] ms (about 50 s of
    boxes: the example's own family now finishes within the 8 s this test waits)."""
    family_path = tmp_path / "wide.toml"
    family_path.write_text(FAMILY.replace("[[150.0, 160.0]]", "[[140.0, 170.0]]").replace(
        "[[0.002, 0.005]", "[[0.001, 0.006]"))
    assert "[[140.0, 170.0]]" in family_path.read_text()
    out = tmp_path / "out.json"
    with out.open("w") as stdout:
        proc = subprocess.Popen([sys.executable, "-m", "slidecert.cli", "certify", str(family_path),
                                 "--method", "lmi", "--scheduler", "local:2", "--json"],
                                stdout=stdout, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
        try:
            deadline = time.monotonic() + 120
            while len(_descendants(proc.pid)) < 2 and time.monotonic() < deadline:
                time.sleep(0.5)
            time.sleep(8)  # the cluster is up and the boxes run
            workers = _descendants(proc.pid)
            os.killpg(proc.pid, signal.SIGINT)
            _, err = proc.communicate(timeout=60)
        finally:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert out.read_text() == ""
    assert _gone(workers, 15) == []


def _length_plus(shared: bytes, item: int) -> int:
    time.sleep(0.3)
    return len(shared) + item


def test_shared_lost_with_its_last_worker_is_scattered_again() -> None:
    """Dask's memory manager keeps one copy of a broadcast: killing every worker that holds
    ``shared`` makes the scheduler forget it and cancel its tasks ("already forgotten",
    the CI failure of test_a_killed_worker_s_box_is_rerun).  The session scatters it
    again and resubmits them: every item's result is right."""
    with open_executor("local:2") as ex:
        assert isinstance(ex, DaskExecutor)
        client = ex._start()
        pids = ex.worker_pids()
        with ex.session(_length_plus, bytes(100)) as session:
            tickets = [session.submit(i) for i in range(6)]
            time.sleep(0.1)  # some items run
            holders = client.who_has([session._shared])[session._shared.key]  # type: ignore[attr-defined]
            assert holders
            for address in holders:
                os.kill(pids[address], signal.SIGKILL)
            results = []
            for t in tickets:
                while not t.done:
                    session.wait([t], 60.0)
                results.append(session.result(t))
    assert results == [100 + i for i in range(6)]
