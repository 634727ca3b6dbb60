"""Progress on stderr (slidecert/progress.py): a bar on a terminal, nothing anywhere else.

The rendering is checked on a stream that says it is a terminal; the plumbing from the
commands through the API to the analysis with fake analysis functions that emit events
(so the tests do not depend on which analysis already takes ``progress=``); the whole
thing on a real pseudo-terminal (``os.openpty``) with the CLI in a subprocess.
"""

from __future__ import annotations

import importlib
import io
import json
import os
import re
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import pytest

from slidecert import api
from slidecert.cli import main
from slidecert.jsonout import dumps
from slidecert.progress import TASK_CHARS, is_terminal, progress_display
from slidecert.spec import load
from slidecert.vocabulary.progress import ProgressEvent

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")
# 2 revolutions (500 steps) and the nominal plant only: the search in a few seconds
NOMINAL_ONLY = (TEXT.replace("revolutions = 10", "revolutions = 2", 1).split("[[plants]]")[0]
                + '[[plants]]\nname = "nominal"\n[simulation]\nsteady_revs = 1\n')
SHORT = TEXT.replace("revolutions = 10", "revolutions = 2", 1) + "\n[simulation]\nsteady_revs = 1\n"
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


class FakeTerminal(io.StringIO):
    """A text stream that says it is a terminal (what rich draws on is kept)."""

    def isatty(self) -> bool:
        return True


def _plain(text: str) -> str:
    """The text a terminal shows, escape sequences removed."""
    return ANSI.sub("", text)


def _shows(pattern: str, text: str) -> bool:
    """Whether one drawn line of ``text`` (lines end at a carriage return or a newline)
    matches ``pattern``."""
    return any(re.search(pattern, line) for line in re.split(r"[\r\n]", _plain(text)))


def _events() -> list[ProgressEvent]:
    box = "family 'parameter box around (63)'"
    return ([ProgressEvent(task=box, done=k, total=k + 3, best=f"|e| <= {0.9 - k / 10:.1f} um")
             for k in range(6)]
            + [ProgressEvent(task="search: K_p frontier", done=3),
               ProgressEvent(task=box, done=8, total=8, best="|e| <= 0.4 um", finished=True)])


# --- rendering --------------------------------------------------------------------------

def test_bars_show_done_total_and_best() -> None:
    """Each task's line shows its name, done/total (an unknown total as '?'), its best bound
    and the times, as of its last event."""
    stream = FakeTerminal()
    with progress_display(stream=stream) as progress:
        assert progress is not None
        for event in _events():
            progress(event)
    shown = stream.getvalue()  # drawn at 4 Hz and when the block ends: the last state shows
    assert _shows(r"family 'parameter box.* 8/8 +\|e\| <= 0\.4 um", shown)
    assert _shows(r"search: K_p frontier.* 3/\?", shown)  # a total not known yet
    assert _shows(r"\d:\d\d:\d\d eta", shown)  # the elapsed time, then the estimate


def test_display_is_erased_and_the_cursor_restored() -> None:
    """The display is transient: the stream ends by showing the cursor again and erasing
    the lines, so what follows on stderr starts on a clean line."""
    stream = FakeTerminal()
    with progress_display(stream=stream) as progress:
        assert progress is not None
        progress(ProgressEvent(task="t", done=1, total=2))
    raw = stream.getvalue()
    assert raw.startswith("\x1b[?25l")  # cursor hidden while drawing
    tail = raw[raw.rindex("\x1b[?25h"):]  # cursor shown again, then the lines erased
    assert "\x1b[2K" in tail
    assert _plain(tail).strip() == ""


def test_an_exception_passes_through_and_the_display_stops() -> None:
    """Ctrl-C inside the block propagates unchanged (outputs.output_dir then removes its
    staging), and the display is stopped first: the cursor is shown again."""
    stream = FakeTerminal()

    def interrupted() -> None:
        with progress_display(stream=stream) as progress:
            assert progress is not None
            progress(ProgressEvent(task="t", done=1, total=2))
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted()
    assert "\x1b[?25h" in stream.getvalue()


def test_a_long_task_name_is_cut() -> None:
    """A task name longer than TASK_CHARS is cut with an ellipsis, never wrapped."""
    stream = FakeTerminal()
    name = "x" * (3 * TASK_CHARS)
    with progress_display(stream=stream) as progress:
        assert progress is not None
        progress(ProgressEvent(task=name, done=1, total=1, finished=True))
    assert "x" * TASK_CHARS not in _plain(stream.getvalue())
    assert "…" in _plain(stream.getvalue())


@pytest.mark.parametrize("options", [{"quiet": True}, {"json": True}, {"tty": False}])
def test_nothing_without_a_terminal_or_with_quiet_or_json(options: dict[str, bool]) -> None:
    """--quiet, --json or a stream that is not a terminal: no callback, nothing written."""
    stream = FakeTerminal() if options.pop("tty", True) else io.StringIO()
    with progress_display(stream=stream, **options) as progress:
        assert progress is None
    assert stream.getvalue() == ""


class _Closed:
    def isatty(self) -> bool:
        raise ValueError("I/O operation on closed file")


@pytest.mark.parametrize(("stream", "expected"), [(FakeTerminal(), True), (io.StringIO(), False),
                                                  (_Closed(), False), (object(), False)])
def test_is_terminal(stream: object, expected: bool) -> None:
    """Only a stream whose isatty() says so is a terminal: a closed or odd one is not."""
    assert is_terminal(stream) is expected


def test_disabled_display_does_not_import_rich() -> None:
    """Without a terminal the CLI's progress path imports no rich (import cost), and with
    one it does (the probe is not blind)."""
    probe = ("import io, sys\n"
             "from slidecert.progress import progress_display\n"
             "class T(io.StringIO):\n    def isatty(self): return True\n"
             "with progress_display(stream=io.StringIO()) as p: assert p is None\n"
             "with progress_display(stream=T(), quiet=True) as p: assert p is None\n"
             "print('rich' in sys.modules)\n"
             "with progress_display(stream=T()) as p: assert p is not None\n"
             "print('rich' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True,
                         text=True, timeout=120, check=True).stdout.split()
    assert out == ["False", "True"]


# --- the analysis reports events ----------------------------------------------------------

def _check_tasks(events: list[ProgressEvent]) -> dict[str, list[ProgressEvent]]:
    """Per task: done never decreases nor exceeds total, and exactly the last event is
    finished, with done == total."""
    tasks: dict[str, list[ProgressEvent]] = {}
    for e in events:
        tasks.setdefault(e.task, []).append(e)
    for name, es in tasks.items():
        dones = [e.done for e in es]
        assert dones == sorted(dones), name
        assert all(e.total is None or e.done <= e.total for e in es), name
        assert [e.finished for e in es] == [False] * (len(es) - 1) + [True], name
        assert es[-1].done == es[-1].total, name
    return tasks


def test_frontier_reports_each_point_and_computes_the_same() -> None:
    """maximise_mu0 with a callback: one event per frontier point, well formed, the count
    and the final best those of the result, which equals the one computed without."""
    from slidecert.analysis.search.mu0_search import FRONTIER_TASK, maximise_mu0

    spec = load(EXAMPLE)
    events: list[ProgressEvent] = []
    args = (spec.plant, spec.design.D1, spec.uncertainty)
    res = maximise_mu0(*args, grid=6, refine=3, progress=events.append)
    assert list(_check_tasks(events)) == [FRONTIER_TASK]
    assert [e.done for e in events[:-1]] == list(range(1, len(res.kp_frontier) + 1))
    assert events[-1].done == len(res.kp_frontier)
    assert events[-1].best == f"mu0 {float(res.optima[0].mu0):.4g}"
    assert dumps(maximise_mu0(*args, grid=6, refine=3)) == dumps(res)


@pytest.mark.slow
def test_search_reports_each_stage(tmp_path: Path) -> None:
    """api.search with a callback: its tasks in the order they run, each well formed, the
    frontier's count and the coverage's words those of the result."""
    from slidecert.analysis.search.chain_search import COVERAGE_TASK
    from slidecert.analysis.search.mu0_search import FRONTIER_TASK

    events: list[ProgressEvent] = []
    result = api.search(load(_write(tmp_path, NOMINAL_ONLY)), progress=events.append)
    tasks = _check_tasks(events)
    assert list(tasks) == [api.RUNS_TASK, FRONTIER_TASK, COVERAGE_TASK]  # all covered: no sweep
    assert tasks[FRONTIER_TASK][-1].done == len(result.kp_frontier)
    assert tasks[FRONTIER_TASK][-1].best == f"mu0 {float(result.best.mu0):.4g}"
    assert tasks[COVERAGE_TASK][-1].best == "1 of 1 covered"


def test_report_stages_are_tasks(tmp_path: Path) -> None:
    """gather steps its certificates stage per component; skipped stages report nothing."""
    from slidecert.reports.inputs import gather
    from slidecert.reports.stages import CERTIFICATES_TASK

    events: list[ProgressEvent] = []
    inputs = gather(load(EXAMPLE), tmp_path, with_simulation=False, with_search=False,
                    with_audit=False, with_lmi=False, progress=events.append)
    assert inputs.certificate.ok
    assert [(e.task, e.done, e.total, e.finished) for e in events] == [
        (CERTIFICATES_TASK, 0, 1, False), (CERTIFICATES_TASK, 1, 1, True)]


# --- the commands pass the callback through the API ----------------------------------------

def _on_terminal(monkeypatch: pytest.MonkeyPatch) -> FakeTerminal:
    """sys.stderr replaced by a stream that says it is a terminal (in the test's body: the
    capture of pytest sets sys.stderr again when the call phase starts)."""
    stream = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", stream)
    return stream


def _emitting(real: Any, task: str, calls: list[dict[str, Any]]) -> Any:
    """``real`` as the contract has it: it takes ``progress=`` and reports two events."""

    def fake(*args: Any, progress: Any = None, **kwargs: Any) -> Any:
        calls.append({"progress": progress})
        if progress is not None:
            progress(ProgressEvent(task=task, done=2, total=5, best="|e| <= 0.684 um"))
            progress(ProgressEvent(task=task, done=5, total=5, best="|e| <= 0.5 um",
                                   finished=True))
        return real(*args, **kwargs)

    return fake


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


CASES = {
    "certify --method lmi": ("slidecert.analysis.lmi.certificate.certify_lmi", NOMINAL_ONLY,
                             ["certify", "{spec}", "--method", "lmi", "--controller", "ptc"]),
    "simulate --monte-carlo": ("slidecert.sim.simulate", SHORT,
                               ["simulate", "{spec}", "--monte-carlo", "4", "--controller",
                                "robust", "--no-crosscheck"]),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("flag", [None, "--quiet", "--json"])
def test_commands_pass_the_callback(case: str, flag: str | None, tmp_path: Path,
                                    monkeypatch: pytest.MonkeyPatch,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """On a terminal the analysis gets a callback and its events show on stderr; with
    --quiet or --json it gets none (the keyword is not even passed) and stderr is empty."""
    target, text, argv = CASES[case]
    module, name = target.rsplit(".", 1)
    owner = importlib.import_module(module)
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr(owner, name, _emitting(getattr(owner, name), "fake task", calls))
    args = [a.format(spec=_write(tmp_path, text)) for a in argv] + ([flag] if flag else [])
    terminal = _on_terminal(monkeypatch)
    status = main(args)
    out = capsys.readouterr().out
    assert status in (0, 1)
    assert len(calls) == 1
    if flag is None:
        assert callable(calls[0]["progress"])
        assert _shows(r"fake task.* 5/5 +\|e\| <= 0\.5 um", terminal.getvalue())
    else:
        assert calls[0]["progress"] is None
        assert terminal.getvalue() == ""
    if flag == "--json":
        json.loads(out)


def test_report_passes_the_callback_and_ctrl_c_leaves_nothing(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """report on a terminal: the stages' events show; Ctrl-C in the middle is exit 130 with
    the one line after the erased display, and the -o directory it created is gone."""
    import slidecert.reports as reports

    seen: list[Any] = []

    def interrupted(spec: Any, outdir: Any, *, progress: Any = None, **kwargs: Any) -> Any:
        seen.append(progress)
        assert progress is not None
        progress(ProgressEvent(task="report: certificates", done=1, total=4))
        raise KeyboardInterrupt

    monkeypatch.setattr(reports, "build_report", interrupted)
    out = tmp_path / "new" / "out"
    terminal = _on_terminal(monkeypatch)
    status = main(["report", str(EXAMPLE), "-o", str(out)])
    assert status == 130
    assert seen
    assert not (tmp_path / "new").exists()
    raw = terminal.getvalue()
    assert "1/4" in _plain(raw)
    assert raw.endswith("slidecert: interrupted\n")
    assert "\x1b[?25h" in raw[:raw.rindex("slidecert: interrupted")]  # display stopped first
    assert capsys.readouterr().out == ""


def test_simulate_ctrl_c_leaves_no_trace_dir(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """simulate --monte-carlo --trace-dir interrupted during the sweep: exit 130 and the
    trace directory it created removed, with the progress display on."""
    import slidecert.sim as sim

    def interrupted(spec: Any, *, progress: Any = None, **kwargs: Any) -> Any:
        assert progress is not None
        progress(ProgressEvent(task="Monte-Carlo", done=1, total=4))
        raise KeyboardInterrupt

    monkeypatch.setattr(sim, "simulate", interrupted)
    traces = tmp_path / "traces"
    terminal = _on_terminal(monkeypatch)
    status = main(["simulate", str(_write(tmp_path, SHORT)), "--monte-carlo", "4",
                   "--trace-dir", str(traces)])
    assert status == 130
    assert not traces.exists()
    assert terminal.getvalue().endswith("slidecert: interrupted\n")


def test_quiet_is_accepted_before_the_subcommand(monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """`slidecert --quiet SUBCOMMAND` works like `--quiet` after it (as --debug does)."""
    seen: list[Any] = []

    def fake_search(spec: Any, *, progress: Any = None, **kwargs: Any) -> Any:
        seen.append(progress)
        raise KeyboardInterrupt

    monkeypatch.setattr(api, "search", fake_search)
    _on_terminal(monkeypatch)
    assert main(["--quiet", "search", str(EXAMPLE)]) == 130
    assert main(["search", str(EXAMPLE)]) == 130
    assert seen[0] is None
    assert callable(seen[1])


# --- on a real pseudo-terminal --------------------------------------------------------------

def _cli_on_pty(argv: list[str], *, stderr_on_pty: bool = True) -> tuple[int, str, str]:
    """Run the CLI in a subprocess with stderr on a pty's slave end (or a pipe); returns
    the exit status, stdout, and what reached stderr."""
    master, slave = os.openpty()
    try:
        proc = subprocess.Popen([sys.executable, "-m", "slidecert.cli", *argv], cwd=ROOT,
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=slave if stderr_on_pty else subprocess.PIPE)
    finally:
        os.close(slave)
    chunks: list[bytes] = []

    def drain() -> None:  # read while it runs: a full pty would block the child
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the child closed its end
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        out, err = proc.communicate(timeout=600)
    finally:
        proc.kill()
        reader.join(timeout=10)
        os.close(master)
    pty_text = b"".join(chunks).decode("utf-8", "replace").replace("\r\n", "\n")
    return proc.returncode, out.decode(), pty_text if stderr_on_pty else err.decode()


@pytest.mark.slow
def test_search_shows_its_bar_on_a_pty() -> None:
    """`search` on the example with stderr on a pty: its tasks with done/total, the best
    mu0 and the times appear, the last frontier state a full bar; stdout is the result."""
    status, out, err = _cli_on_pty(["search", str(EXAMPLE)])
    assert status == 1  # the example's verdict: (63), (64) not covered
    assert out.startswith("verdict: refuted")
    shown = _plain(err)
    for task in ("search: runs of the true", "search: K_p frontier", "search: coverage"):
        assert task in shown
    full = re.findall(r"search: K_p frontier\s+\S+\s+(\d+)/(\d+)\s+mu0 (\S+)", shown)
    assert full
    assert full[-1][0] == full[-1][1]
    best = re.search(r"best mu0 = (\S+)", out)
    assert best is not None
    assert float(full[-1][2]) == pytest.approx(float(best.group(1)), rel=1e-3)
    assert re.search(r"\d:\d\d:\d\d eta \d:\d\d:\d\d", shown)
    assert err.rstrip().endswith("\x1b[2K")  # erased at the end: the terminal is clean


@pytest.mark.slow
@pytest.mark.parametrize("how", ["--json", "--quiet", "pipe"])
def test_no_progress_with_json_quiet_or_a_pipe(how: str, tmp_path: Path) -> None:
    """The same search (stopped by its time limit after some events) with --json, --quiet,
    or stderr a pipe: stderr is only the time-limit line, as without progress."""
    argv = ["search", str(_write(tmp_path, NOMINAL_ONLY)), "--time-limit", "0.1"]
    if how != "pipe":
        argv.append(how)
    status, _, err = _cli_on_pty(argv, stderr_on_pty=how != "pipe")
    assert status == 1
    assert re.fullmatch(r"slidecert: error: time limit: --time-limit 0\.1 s reached; "
                        r"search: [^\n\x1b]*\n", err)
