"""The TeX sandbox: shell escape off, file access restricted, timeout, atomic output."""

from __future__ import annotations

from pathlib import Path

import pytest

from slidecert.reports import LatexError, LatexMissing, compile_report

needs_tex = pytest.mark.usefixtures("tex_tools")  # conftest: a missing TeX fails, never skips

GOOD = "\\documentclass{article}\\begin{document}Hello\\end{document}\n"


@needs_tex
def test_success_publishes_pdf_tex_and_figures(tmp_path: Path) -> None:
    """A good run leaves report.pdf (a whole PDF), report.tex and figures/, and no log."""
    fig = tmp_path / "f.pdf"
    fig.write_bytes(b"%PDF-1.4\n%%EOF\n")
    out = tmp_path / "out"
    done = compile_report(GOOD, {"f": fig}, out, timeout=60)
    assert done.pdf.read_bytes().startswith(b"%PDF")
    assert (out / "report.tex").read_text() == GOOD
    assert (out / "figures" / "f.pdf").is_file()
    assert not (out / "report.log").exists()
    assert sorted(p.name for p in out.iterdir()) == ["figures", "report.pdf", "report.tex"]


@needs_tex
def test_failure_keeps_tex_and_log_removes_pdf(tmp_path: Path) -> None:
    """A LaTeX error: the first error line is reported, .tex and .log kept, no PDF left."""
    out = tmp_path / "out"
    compile_report(GOOD, None, out, timeout=60)
    bad = "\\documentclass{article}\\begin{document}\\undefinedmacro\\end{document}\n"
    with pytest.raises(LatexError) as info:
        compile_report(bad, None, out, timeout=60)
    assert "Undefined control sequence" in info.value.first_error
    assert not (out / "report.pdf").exists()
    assert (out / "report.tex").read_text() == bad
    assert "Undefined control sequence" in (out / "report.log").read_text(encoding="latin-1")


@needs_tex
def test_absolute_input_is_refused(tmp_path: Path) -> None:
    """openin_any=p: even unescaped \\input{/etc/passwd} cannot read the file."""
    tex = "\\documentclass{article}\\begin{document}\\input{/etc/passwd}\\end{document}\n"
    with pytest.raises(LatexError):
        compile_report(tex, None, tmp_path, timeout=60)
    assert "root:" not in (tmp_path / "report.log").read_text(encoding="latin-1")
    assert not (tmp_path / "report.pdf").exists()


@needs_tex
def test_shell_escape_is_off(tmp_path: Path) -> None:
    """\\write18 does not run a command (shell escape disabled)."""
    marker = tmp_path / "pwned"
    tex = ("\\documentclass{article}\\begin{document}\\immediate\\write18{touch "
           f"{marker}}}x\\end{{document}}\n")
    compile_report(tex, None, tmp_path / "out", timeout=60)
    assert not marker.exists()


@needs_tex
def test_timeout_kills_the_run(tmp_path: Path) -> None:
    """An endless macro loop is stopped at the timeout: LatexError, no PDF."""
    tex = "\\documentclass{article}\\begin{document}\\def\\x{\\x}\\x\\end{document}\n"
    with pytest.raises(LatexError, match="timed out"):
        compile_report(tex, None, tmp_path, timeout=2)
    assert not (tmp_path / "report.pdf").exists()


def test_missing_pdflatex_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                           ) -> None:
    """Without pdflatex on PATH: LatexMissing naming the Debian packages, nothing written."""
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(LatexMissing, match="texlive-latex-base"):
        compile_report(GOOD, None, tmp_path / "out", timeout=60)
    assert not (tmp_path / "out").exists()
