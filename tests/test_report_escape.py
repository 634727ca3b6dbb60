"""Escaping of user text and the template environment (no TeX run except one batch)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slidecert.reports import Latex, compile_report, latex_escape, make_environment
from slidecert.reports.formulas import poly_latex

needs_tex = pytest.mark.usefixtures("tex_tools")  # conftest: a missing TeX fails, never skips

SPECIALS = "\\{}$&#^_~%<>|\"`"

# What the escape may emit: its own macros, escaped specials, letters and digits.
_SAFE_TOKENS = re.compile(r"\\slcchar\{\d+\}|\\slcuni\{[0-9A-F]+\}|\\[{}&#%]|-\{\}")


def _residue(escaped: str) -> str:
    return _SAFE_TOKENS.sub("", escaped)


@given(st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126)))
def test_ascii_escape_leaves_no_active_character(text: str) -> None:
    """Escaped printable ASCII contains no TeX special outside the escape's own tokens."""
    rest = _residue(latex_escape(text))
    assert not set(rest) & set("\\{}$&#^_~%")


@given(st.text())
def test_escape_output_is_ascii_and_balanced(text: str) -> None:
    """Any Unicode text escapes to ASCII with balanced braces (cannot break the document)."""
    out = latex_escape(text)
    assert out.isascii()
    depth = 0
    for i, ch in enumerate(out):
        if ch in "{}" and i > 0 and out[i - 1] == "\\":
            continue
        depth += {"{": 1, "}": -1}.get(ch, 0)
        assert depth >= 0
    assert depth == 0


def test_environment_escapes_values_by_default() -> None:
    """A template printing a plain string escapes it; a Latex value passes through."""
    env = make_environment()
    tpl = env.from_string(r"A: \VAR{x} B: \VAR{y}")
    out = tpl.render(x=r"\input{/etc/passwd} 100% $x$", y=Latex(r"$\nu_2$"))
    assert r"\input" not in out
    assert r"\slcchar{92}input\{/etc/passwd\} 100\% \slcchar{36}x\slcchar{36}" in out
    assert out.endswith(r"B: $\nu_2$")


def test_environment_undefined_is_an_error() -> None:
    """A misspelt template variable fails loudly instead of printing nothing."""
    import jinja2

    with pytest.raises(jinja2.UndefinedError):
        make_environment().from_string(r"\VAR{nope}").render()


def test_poly_latex_signs_and_powers() -> None:
    """1 - 0.4 z^-1 + 0.04 z^-2 (the paper's D1) prints with signs and powers of z^-1."""
    from fractions import Fraction

    out = poly_latex((Fraction(1), Fraction(-2, 5), Fraction(1, 25)))
    assert out == "1 - 0.4 z^{-1} + 0.04 z^{-2}"


def _pdftext(pdf: Path) -> str:
    return subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True,
                          text=True, check=True).stdout


@needs_tex
def test_escaped_text_roundtrips_through_pdf(tmp_path: Path) -> None:
    """Strings full of specials typeset to themselves: pdftotext gives them back verbatim."""
    samples = [r"\input{/etc/passwd}", r"\def\x{\x}\x", "$a^b_c$ & #1 ~ 50% <b>|x|",
               r"{\catcode`\^=7}", "a--b---c ``q'' !` ?`", "\\\\ \\", "}{", '"quoted"',
               r"\csname relax\endcsname \write18{touch pwned}"]
    body = "\n\n".join(f"L{i}:{latex_escape(s)}:E" for i, s in enumerate(samples))
    tex = ("\\documentclass{article}\\newcommand{\\slcchar}[1]{{\\ttfamily\\char#1\\relax}}"
           "\\newcommand{\\slcuni}[1]{{\\ttfamily[U+#1]}}\\begin{document}\n"
           f"{body}\n\\end{{document}}\n")
    done = compile_report(tex, None, tmp_path, timeout=60)
    text = _pdftext(done.pdf)
    for i, s in enumerate(samples):
        line = next(ln for ln in text.splitlines() if f"L{i}:" in ln)
        got = line.split(f"L{i}:", 1)[1].rsplit(":E", 1)[0]
        assert got.replace(" ", "") == s.replace(" ", ""), (i, line)
    assert not (tmp_path / "pwned").exists()


@needs_tex
def test_non_ascii_is_typeset_not_passed(tmp_path: Path) -> None:
    """Accents, Greek, symbols and unknown scripts become TeX that compiles (no inputenc error)."""
    text = "Caf\u00e9 \u00e7a \u00fc\u00df \u03bc\u03c3\u03a6 \u00b1 5\u00b0 \u4e2d\u6587 \U0001f600 \u2013"
    tex = ("\\documentclass{article}\\newcommand{\\slcchar}[1]{{\\ttfamily\\char#1\\relax}}"
           "\\newcommand{\\slcuni}[1]{{\\ttfamily[U+#1]}}\\usepackage{amsmath}"
           f"\\begin{{document}}\n{latex_escape(text)}\n\\end{{document}}\n")
    done = compile_report(tex, None, tmp_path, timeout=60)
    out = _pdftext(done.pdf)
    assert "[U+4E2D][U+6587]" in out.replace(" ", "")
    assert "[U+1F600]" in out
    assert "\u03bc" in out or "\u00b5" in out


def test_greek_letters_become_math() -> None:
    """Greek letters (Unicode spells lambda LAMDA) become their TeX math symbols."""
    assert latex_escape("\u03bb\u039b\u03bc\u03a3") == r"$\lambda$$\Lambda$$\mu$$\Sigma$"


def test_combining_marks_on_greek_letters_become_math_accents() -> None:
    """The audit's θ̄_2 (θ + U+0304) is typeset as $\\bar{\\theta}$, not θ followed by
    [U+0304]; a mark after a symbol that is not a letter stays shown as its code point."""
    assert latex_escape("\u03b8\u0304") == r"$\bar{\theta}$"
    assert latex_escape("\u03bc\u0302\u03c3\u0303") == r"$\hat{\mu}$$\tilde{\sigma}$"
    assert latex_escape("\u221e\u0304") == r"$\infty$\slcuni{0304}"
    assert latex_escape("V\u0304") == r"\={V}"


@needs_tex
def test_greek_math_accents_compile(tmp_path: Path) -> None:
    """θ̄ and μ̂ compile, and no [U+0304] is left in the PDF's text."""
    body = latex_escape("x \u03b8\u0304 y \u03bc\u0302")
    tex = ("\\documentclass{article}\\newcommand{\\slcchar}[1]{{\\ttfamily\\char#1\\relax}}"
           "\\newcommand{\\slcuni}[1]{{\\ttfamily[U+#1]}}\\usepackage{amsmath}"
           f"\\begin{{document}}\n{body}\n\\end{{document}}\n")
    done = compile_report(tex, None, tmp_path, timeout=60)
    assert "U+0304" not in _pdftext(done.pdf)
