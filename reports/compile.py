"""Compilation of ``report.tex`` to PDF, sandboxed, with a timeout, written atomically.

The TeX run happens in a fresh temporary directory: ``latexmk -pdf -norc`` (no rc files,
so no Perl from the user's configuration), or ``pdflatex`` run until the references
settle when latexmk is missing; shell escape off (``-no-shell-escape`` and
``shell_escape=f``), file access restricted by kpathsea (``openin_any=p``,
``openout_any=p``: no absolute paths, no dot files, nothing above the working
directory), and one wall-clock timeout for the whole run, after which the process group
is killed.

Output goes into ``DIR`` only when the run succeeded: ``report.pdf``, ``report.tex`` and
``figures/`` are moved in with :func:`os.replace`; on failure ``DIR/report.tex`` and
``DIR/report.log`` are kept for the user, any stale ``DIR/report.pdf`` is removed, and
:class:`LatexError` carries the first LaTeX error line.  No partial PDF is ever left.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from slidecert.errors import SlidecertError

__all__ = ["TEX_PACKAGES", "CompiledReport", "LatexError", "LatexMissing", "compile_report",
           "find_tex", "tex_version"]

TEX_PACKAGES = ("texlive-latex-base", "texlive-latex-recommended", "texlive-fonts-recommended",
                "latexmk", "poppler-utils")
"""The Debian packages that provide everything the templates use (see the Makefile)."""

DEFAULT_TIMEOUT = 120.0


class LatexMissing(SlidecertError):
    """pdflatex is not installed (or not on PATH)."""

    def __init__(self) -> None:
        super().__init__("pdflatex not found on PATH: the PDF report needs TeX Live; on Debian "
                         f"install {' '.join(TEX_PACKAGES)} (or run `make tex`)")


class LatexError(SlidecertError):
    """The TeX run failed or timed out; ``first_error`` is the first ``!`` line of the log."""

    def __init__(self, first_error: str, log_path: Path | None) -> None:
        self.first_error = first_error
        self.log_path = log_path
        where = f" (log: {log_path})" if log_path else ""
        super().__init__(f"LaTeX failed: {first_error}{where}")


@dataclass(frozen=True, slots=True, kw_only=True)
class CompiledReport:
    """Where the report went and what the run cost."""

    pdf: Path
    tex: Path
    figures: Path
    seconds: float
    runs: int
    engine: str


def find_tex() -> tuple[str, str | None]:
    """(pdflatex path, latexmk path or None); raises :class:`LatexMissing`."""
    pdflatex = shutil.which("pdflatex")
    if pdflatex is None:
        raise LatexMissing()
    return pdflatex, shutil.which("latexmk")


def tex_version() -> str:
    """First line of ``pdflatex --version`` (or "not installed")."""
    path = shutil.which("pdflatex")
    if path is None:
        return "not installed"
    try:
        out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=20,
                             check=False, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    return out.stdout.splitlines()[0].strip() if out.stdout else "unknown"


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("TEXINPUTS", "TEXMFOUTPUT", "TEXMFCNF"))}
    env.update(openin_any="p", openout_any="p", shell_escape="f", LC_ALL="C")
    return env


def _run(cmd: list[str], cwd: Path, deadline: float) -> int:
    """Run in its own process group; on timeout kill that group (and nothing else)."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=_env(), stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        return proc.wait(timeout=max(deadline - time.monotonic(), 0.1))
    except BaseException:  # the timeout, or SIGTERM/Ctrl-C unwinding the command
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        raise


_PDFLATEX_FLAGS = ["-no-shell-escape", "-interaction=nonstopmode", "-halt-on-error",
                   "-file-line-error"]


def _first_error(log: Path) -> str:
    try:
        text = log.read_text(encoding="latin-1")
    except OSError:
        return "no log written"
    for line in text.splitlines():
        if line.startswith("!") or re.match(r"^[^:\s]+\.tex:\d+: ", line):
            return line.strip()
    return "no error line in the log (see the log)"


def _compile(work: Path, timeout: float) -> tuple[int, str]:
    pdflatex, latexmk = find_tex()
    deadline = time.monotonic() + timeout
    if latexmk is not None:
        pdf_cmd = " ".join([pdflatex, *_PDFLATEX_FLAGS, "%O", "%S"])
        rc = _run([latexmk, "-norc", "-pdf", "-silent", f"-pdflatex={pdf_cmd}", "report.tex"],
                  work, deadline)
        return (1 if rc == 0 else 0), "latexmk"
    runs = 0
    for runs in range(1, 5):  # pdflatex until no "Rerun" request, at most 4 runs
        rc = _run([pdflatex, *_PDFLATEX_FLAGS, "report.tex"], work, deadline)
        if rc != 0:
            return 0, "pdflatex"
        log = (work / "report.log").read_text(encoding="latin-1")
        if runs >= 2 and "Rerun to get" not in log and "Label(s) may have changed" not in log:
            break
    return runs, "pdflatex"


def _replace_dir(src: Path, dst: Path) -> None:
    old = dst.with_name(f".{dst.name}.old")
    if old.exists():
        shutil.rmtree(old)
    if dst.exists():
        os.replace(dst, old)
    os.replace(src, dst)
    if old.exists():
        shutil.rmtree(old)


def compile_report(tex_source: str, figures: Mapping[str, Path] | None, outdir: Path, *,
                   timeout: float = DEFAULT_TIMEOUT) -> CompiledReport:
    """Compile ``tex_source`` (which includes ``figures/<name>.pdf``) and publish to ``outdir``.

    Raises
    ------
    LatexMissing
        pdflatex is not on PATH (nothing is written).
    LatexError
        The run failed or exceeded ``timeout`` seconds; ``outdir/report.tex`` and
        ``outdir/report.log`` are written, ``outdir/report.pdf`` does not exist.
    """
    find_tex()
    outdir.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="slidecert-tex-") as tmp:
        work = Path(tmp)
        (work / "report.tex").write_text(tex_source, encoding="utf-8")
        figdir = work / "figures"
        figdir.mkdir()
        for path in (figures or {}).values():
            shutil.copy2(path, figdir / Path(path).name)
        try:
            runs, engine = _compile(work, timeout)
        except subprocess.TimeoutExpired:
            runs, engine = 0, "timeout"
        pdf = work / "report.pdf"
        ok = runs > 0 and pdf.is_file() and pdf.read_bytes()[-1024:].rstrip().endswith(b"%%EOF")
        stage = Path(tempfile.mkdtemp(prefix=".report-", dir=outdir))
        try:
            shutil.copy2(work / "report.tex", stage / "report.tex")
            if not ok:
                log = work / "report.log"
                first = (f"timed out after {timeout:g} s" if engine == "timeout"
                         else _first_error(log))
                kept_log = None
                if log.is_file():
                    shutil.copy2(log, stage / "report.log")
                    os.replace(stage / "report.log", outdir / "report.log")
                    kept_log = outdir / "report.log"
                os.replace(stage / "report.tex", outdir / "report.tex")
                # the kept report.tex goes with this run's figures, not a previous run's
                shutil.copytree(figdir, stage / "figures")
                _replace_dir(stage / "figures", outdir / "figures")
                (outdir / "report.pdf").unlink(missing_ok=True)
                raise LatexError(first, kept_log)
            shutil.copytree(figdir, stage / "figures")
            shutil.copy2(pdf, stage / "report.pdf")
            os.replace(stage / "report.tex", outdir / "report.tex")
            _replace_dir(stage / "figures", outdir / "figures")
            (outdir / "report.log").unlink(missing_ok=True)
            os.replace(stage / "report.pdf", outdir / "report.pdf")  # last: the PDF appears whole
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    return CompiledReport(pdf=outdir / "report.pdf", tex=outdir / "report.tex",
                          figures=outdir / "figures", seconds=time.monotonic() - start,
                          runs=runs, engine=engine)
