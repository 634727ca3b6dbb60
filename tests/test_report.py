"""``slidecert report``: the example report compiled for real, checked through pdftotext."""

from __future__ import annotations

import math
import re
import subprocess
import unicodedata
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import slidecert
from slidecert.analysis.chain.certificate import certify
from slidecert.cli import main
from slidecert.reports.inputs import Part, ReportInputs, gather
from slidecert.vocabulary import Law

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "cho_noncircular.toml"

needs_tex = pytest.mark.usefixtures("tex_tools")  # conftest: a missing TeX fails, never skips


def _text(pdf: Path) -> str:
    raw = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True, text=True,
                         check=True).stdout
    return raw.replace("\u2212", "-")  # math minus -> ASCII


def _layout(pdf: Path) -> str:
    """pdftotext -layout: a table row stays on one line."""
    raw = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True,
                         text=True, check=True).stdout
    return raw.replace("\u2212", "-")


@pytest.fixture(scope="module")
def example_run(tmp_path_factory: pytest.TempPathFactory,
                tex_tools: None) -> tuple[Path, str, ReportInputs]:
    """The CLI's report of the example, once per module, with the ReportInputs it rendered
    (caught on their way from gather to render, so tests compare against the very objects)."""
    import slidecert.reports.build as build

    out = tmp_path_factory.mktemp("report")
    seen: list[ReportInputs] = []

    def spy(*args: Any, **kwargs: Any) -> ReportInputs:
        seen.append(gather(*args, **kwargs))
        return seen[-1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(build, "gather", spy)
        assert main(["report", str(EXAMPLE), "-o", str(out)]) == 0
    (inputs,) = seen
    return out, _text(out / "report.pdf"), inputs


@pytest.fixture(scope="module")
def example_report(example_run: tuple[Path, str, ReportInputs]) -> tuple[Path, str]:
    return example_run[0], example_run[1]


def _g6(x: float) -> str:
    s = f"{x:.6g}"
    return s.split("e")[0]  # the mantissa; the exponent is typeset as x 10^k


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_writes_pdf_tex_and_figures(example_report: tuple[Path, str]) -> None:
    """report.pdf (several pages, text extractable), report.tex and figures/ exist."""
    out, text = example_report
    assert (out / "report.tex").is_file()
    assert (out / "figures").is_dir()
    info = subprocess.run(["pdfinfo", str(out / "report.pdf")], capture_output=True, text=True,
                          check=True).stdout
    pages = int(re.search(r"Pages:\s+(\d+)", info).group(1))  # type: ignore[union-attr]
    assert pages >= 3
    assert "Noncircular machining" in text


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_shows_paper_numbers_beside_recomputed(example_report: tuple[Path, str]) -> None:
    """The printed (a1, a2, b0, b1) of Section 4 and the ZOH of (60) recomputed independently."""
    _, text = example_report
    for printed in ("-1.81873", "0.81873", "0.00599", "0.00554", "0.9325"):
        assert printed in text
    # independent oracle: ZOH of 160/(s(1+0.002 s)) at Ts = 0.4 ms, T = Ts/T1 = 0.2
    e = math.exp(-0.2)
    a1, a2 = -(1 + e), e
    b0 = 160 * 0.002 * (0.2 - 1 + e)
    b1 = 160 * 0.002 * (1 - e - 0.2 * e)
    for value in (a1, a2, b0, b1):
        assert _g6(value) in text, value


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_shows_the_certificate(example_report: tuple[Path, str]) -> None:
    """Verdict, μ0, K_p, F2 and every condition's equation number match the certificate."""
    _, text = example_report
    cert = certify(slidecert.load(EXAMPLE))
    assert f"Verdict: {cert.verdict.value}" in text
    for value in (cert.mu0, cert.K_p, cert.F2, cert.nu_2, cert.rho_1, cert.steady_band):
        assert _g6(float(value)) in text, value
    for cond in cert.conditions:
        assert cond.ref in text
    for ref in ("(5)", "(A.4)", "(22)", "(A.15).1", "Proposition 1"):
        assert ref in text


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_lists_versions_and_spec_hash(example_report: tuple[Path, str]) -> None:
    """The provenance table carries the spec's sha256 and the dependencies' versions."""
    import hashlib
    import importlib.metadata

    _, text = example_report
    digest = hashlib.sha256(EXAMPLE.read_bytes()).hexdigest()
    assert digest in text.replace("\n", "")
    for dist in ("numpy", "sympy", "jinja2"):
        assert importlib.metadata.version(dist) in text


@needs_tex
def test_title_injection_is_printed_not_executed(tmp_path: Path) -> None:
    """A title \\input{/etc/passwd} (and specials in plant names) appears verbatim, reads nothing."""
    spec_text = EXAMPLE.read_text().replace(
        'title = "Noncircular machining, electro-hydraulic tool servo (Cho, Section 4)"',
        'title = \'\\input{/etc/passwd} $x^2$ & #1 ~ 50% _a_ {b}\'\n'
        'notes = "caf\u00e9 \u03bc=0.1 \\\\write18{touch pwned}"',
    ).replace('name = "nominal"', 'name = "nom_{1}^\\\\relax"')
    spec_path = tmp_path / "evil.toml"
    spec_path.write_text(spec_text, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["report", str(spec_path), "-o", str(out), "--no-simulation",
                 "--no-search", "--no-audit", "--no-lmi"]) == 0
    text = _text(out / "report.pdf")
    flat = text.replace(" ", "")
    assert r"\input{/etc/passwd}$x^2$&#1~50%_a_{b}" in flat
    assert r"nom_{1}^\relax" in flat
    assert r"\write18{touchpwned}" in flat
    assert "root:" not in text
    assert not (tmp_path / "pwned").exists()


def test_missing_pdflatex_exit_1_with_message(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """No pdflatex on PATH: exit 1, one stderr line naming the packages, no traceback, no PDF."""
    monkeypatch.setenv("PATH", str(tmp_path))
    status = main(["report", str(EXAMPLE), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 1
    assert "pdflatex not found" in err
    assert "texlive-latex-base" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out" / "report.pdf").exists()


def test_bad_spec_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A spec error is exit 2 with the field named, before anything is written."""
    bad = tmp_path / "bad.toml"
    bad.write_text(EXAMPLE.read_text().replace("Phi = 5.0", "Phi = -5.0"))
    assert main(["report", str(bad), "-o", str(tmp_path / "out")]) == 2
    assert "design.Phi" in capsys.readouterr().err
    assert not (tmp_path / "out" / "report.pdf").exists()


@needs_tex
def test_audit_section_renders_claims_and_refuted_steps(tmp_path: Path) -> None:
    """An audit result (duck-typed) is tabulated; a refuted claim the certificate uses is named."""
    import dataclasses

    from slidecert.reports import compile_report, render
    from slidecert.reports.inputs import Part, ReportInputs

    @dataclasses.dataclass(frozen=True)
    class Claim:
        ref: str
        statement: str
        kind: str
        verdict: str
        method: str
        counterexample: dict[str, object] | None
        correction: str | None
        correction_verdict: str | None
        rests_on: tuple[str, ...]
        reason: str

    @dataclasses.dataclass(frozen=True)
    class Audit:
        claims: tuple[Claim, ...]
        seconds: float

    spec = slidecert.load(EXAMPLE)
    cert = certify(spec)
    audit = Audit(seconds=1.0, claims=(
        Claim(ref="(22)", statement="nu_2 = 1 + 3 rho_1 rho_2 n (d-1) sigma^(-n-(d-1))",
              kind="inequality", verdict="invalid", method="sympy",
              counterexample={"n": 2, "d": 1, "sigma": 0.9, "eta": [1.5, -2.25]},
              correction="(A.15) line 1", correction_verdict="holds", rests_on=("(A.15).1",),
              reason="the 3-term collapse drops rho_2 (d-1) sigma^-(d-1) & 50% of #cases"),
        Claim(ref="(41)", statement="C_l(1) > 0 bounds m", kind="implication", verdict="holds",
              method="z3", counterexample=None, correction=None, correction_verdict=None,
              rests_on=("(22)",), reason="proved"),
    ))
    inputs = ReportInputs(spec=spec, certificate=Part(name="certificate", result=cert),
                          audit=Part(name="audit", result=audit),
                          simulation=Part(name="simulation", missing="skipped"),
                          search=Part(name="search", missing="skipped"))
    done = compile_report(render(inputs), None, tmp_path, timeout=60)
    text = _text(done.pdf)
    flat = text.replace(" ", "").replace("\n", "")
    assert "sigma=0.9" in flat
    assert "eta=[1.5,-2.25]" in flat
    assert "&50%of#cases" in flat
    assert "invalid" in text
    assert "(41)" in text  # the step (41) rests on the refuted (22)


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_fonts_are_vector_and_figures_are_vector(example_report: tuple[Path, str]
                                                         ) -> None:
    """No bitmap fonts in the report; every figure is a PDF without raster images."""
    out, _ = example_report
    fonts = subprocess.run(["pdffonts", str(out / "report.pdf")], capture_output=True,
                           text=True, check=True).stdout
    bitmap = [ln for ln in fonts.splitlines() if ln.startswith("[none]") and "Type 3" in ln]
    assert not bitmap  # TeX's pk bitmap fonts (matplotlib's vector Type 3 glyphs are fine)
    figures = sorted((out / "figures").glob("*.pdf"))
    for fig in figures:
        images = subprocess.run(["pdfimages", "-list", str(fig)], capture_output=True,
                                text=True, check=True).stdout.splitlines()
        assert len(images) <= 2, fig  # the header lines only


DISCRETE = """
title = "Discrete plant d=2 \u2014 Gr\u00f6\u00dfe \u00b1 5 \u00b5m"

[plant]
A = [1.0, -1.5, 0.7]
B = [1.0, 0.5]
d = 2
Ts = 0.001

[design]
D1 = [1.0, -0.5]
Phi = 5.0
K = 0.5

[uncertainty]
sigma = 0.95
norm = "inf"
mu = 1e-6

[reference]
semi_axes = [20.05, 19.95]
points_per_rev = 50
revolutions = 4
ramp_revs = 1
"""


@needs_tex
def test_discrete_non_paper_spec(tmp_path: Path) -> None:
    """A discrete d=2 plant (not the paper's): no printed column, exact S1 of (6), accents kept."""
    from fractions import Fraction

    spec_path = tmp_path / "d2.toml"
    spec_path.write_text(DISCRETE, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["report", str(spec_path), "-o", str(out), "--no-simulation", "--no-search",
                 "--no-audit"]) == 0
    text = unicodedata.normalize("NFC", _text(out / "report.pdf"))  # TeX accents decompose
    assert "Gr\u00f6\u00dfe \u00b1 5" in text
    assert "printed in Section 4" not in text
    # (6) by hand: D1 = A S1 + z^-2 R1 with S1 = 1 + s1 z^-1: s1 = d1 - a1 = -0.5 + 1.5 = 1
    cert = certify(slidecert.load(spec_path))
    assert cert.diophantine.S1 == (Fraction(1), Fraction(1))
    assert "1 + z" in text.replace("\n", " ")


@needs_tex
def test_latex_failure_exit_1_first_error_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """A TeX error: exit 1, the first error line (file:line) on stderr, .tex and .log kept."""
    import slidecert.reports.build as build

    monkeypatch.setattr(build, "render", lambda inputs, **kw: (
        "\\documentclass{article}\\begin{document}\\nosuchmacro\\end{document}\n"))
    out = tmp_path / "out"
    status = main(["report", str(EXAMPLE), "-o", str(out), "--no-simulation", "--no-search",
                   "--no-audit", "--no-lmi"])
    err = capsys.readouterr().err
    assert status == 1
    assert "report.tex:1: Undefined control sequence." in err  # file:line: message
    assert "Traceback" not in err
    assert (out / "report.tex").is_file()
    assert (out / "report.log").is_file()
    assert not (out / "report.pdf").exists()


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_formulas_are_the_analysis_expressions(example_report: tuple[Path, str]
                                                       ) -> None:
    """report.tex prints sympy.latex of the very expressions bounds.py and conditions.py hold."""
    import sympy as sp

    from slidecert.analysis.chain import bounds as bd
    from slidecert.analysis.chain import conditions as cd

    out, _ = example_report
    tex = (out / "report.tex").read_text()
    for printed, derived in bd.BOUNDS.values():
        assert sp.latex(printed.expr) in tex
        assert sp.latex(derived.expr) in tex
    for expr in (cd.d0_max, cd.mu0_expr, cd.C_l1, cd.m_bar_expr, cd.F2_expr, cd.band_expr):
        assert sp.latex(expr) in tex


# --- the LMI certificate (Section "Beyond the paper") ----------------------------------

def _up4(x: Fraction) -> Fraction:
    """x rounded up to 4 significant digits (exact: the printed number must stay a bound)."""
    e = math.floor(math.log10(float(x))) - 3
    scale = Fraction(10) ** e
    return math.ceil(x / scale) * scale


def _shown(x: Fraction) -> str:
    """How the report's 4-digit bound of x reads in pdftotext (mantissa only)."""
    return f"{float(_up4(x)):.4g}".split("e")[0]


@pytest.mark.slow  # the fixture runs every component (~2.5 min)
@needs_tex
def test_example_shows_the_lmi_certificate(example_run: tuple[Path, str, ReportInputs]) -> None:
    """Each law's table row per plant set carries the verdict, boxes and bounds of the
    LmiCertificate the report rendered; printed bounds are >= the proved ones."""
    out, text, inputs = example_run
    assert inputs.lmi.ok
    certs = inputs.lmi.result
    assert [c.controller for c in certs] == [Law.PTC, Law.ROBUST]
    layout = _layout(out / "report.pdf")
    section = layout[layout.index("Beyond the paper"):layout.index("Design search\n")]
    parts = re.split(r"Law \((?:24|28)\) (?:ptc|robust): ", section)
    assert len(parts) == 3  # intro, (24), (28)
    for cert, part in zip(certs, parts[1:], strict=True):
        assert part.startswith(cert.verdict.value)
        for s in cert.sets:
            row = next(ln for ln in part.splitlines() if ln.strip().startswith(s.name))
            cells = row.split()
            assert s.verdict.value in cells, row
            assert f"{s.certified}/{s.refuted}/{s.inconclusive}" in cells, row
            for bound in (s.tracking_error, s.s_ultimate, s.V_bar):
                if bound is not None:
                    assert _shown(bound) in cells, (row, bound)
                    assert _up4(bound) >= bound  # the defining property of an outward bound
            if s.counterexample is not None:
                r = s.counterexample.rho_lower_bound
                shown = re.search(r"proved ≥ ([0-9.]+) > 1", part.replace("\n", " "))
                assert shown is not None
                assert 1 < Fraction(shown.group(1)) <= r  # rounded down: still a lower bound
    summary = text[:text.index("Components")]
    for cert, label in zip(certs, ("(24) ptc", "(28) robust"), strict=True):
        assert f"law {label} {cert.verdict.value}" in summary.replace("\n", " ")
    assert "Comparison with the paper" in text
    families = text[text.index("Plant families"):text.index("Plant and discretization")]
    for fam in inputs.spec.families:  # the families the tables name are described in the spec
        assert fam.name in " ".join(families.split())
        for lo, hi in fam.num + fam.den:
            if lo != hi:
                assert f"[{float(lo):g},{float(hi):g}]" in "".join(families.split())


@needs_tex
def test_no_lmi_leaves_the_section_out(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    """--no-lmi: the section says it was skipped (like --no-search), the summary has no LMI
    verdicts, and --json lists lmi among the missing sections."""
    import json

    out = tmp_path / "out"
    assert main(["report", str(EXAMPLE), "-o", str(out), "--no-simulation", "--no-search",
                 "--no-audit", "--no-lmi", "--json"]) == 0
    assert "lmi" in json.loads(capsys.readouterr().out)["sections_missing"]
    text = _text(out / "report.pdf")
    flat = " ".join(text.split())
    assert "Beyond the paper" in flat
    assert "LMI certificate skipped (--no-lmi)" in flat
    assert "design search skipped (--no-search)" in flat
    assert "Law (24)" not in flat
    assert "LMI certificate for the spec" not in flat
    assert "LMI: no" in flat


def _tiny_spec(name: str) -> slidecert.Spec:
    """The example's nominal plant as the only true plant, named ``name`` (no family: the
    LMI certificate takes about a second per law)."""
    head = EXAMPLE.read_text().split("[[plants]]")[0]
    return slidecert.loads(head + f"[[plants]]\nname = '{name}'\n")


@needs_tex
def test_lmi_table_escapes_tex_specials(tmp_path: Path) -> None:
    """A plant-set name with TeX specials is escaped in the LMI tables and the comparison
    and comes back verbatim from the PDF, beside the verdict certify_lmi gave."""
    from slidecert.reports import compile_report, render

    name = "a_b & 50% #1 {x} ~ ^ \\relax"
    spec = _tiny_spec(name)
    inputs = gather(spec, tmp_path / "fig", with_simulation=False, with_search=False,
                    with_audit=False)
    assert inputs.lmi.ok
    tex = render(inputs)
    section = tex[tex.index("\\section{Beyond the paper"):tex.index("\\section{Design search")]
    escaped = "a\\slcchar{95}\\allowbreak{}b \\& 50\\% \\#1 \\{x\\} \\slcchar{126} \\slcchar{94} "
    assert section.count(escaped) == 3  # the table of each law and the comparison
    done = compile_report(tex, inputs.figures, tmp_path / "out", timeout=60)
    layout = _layout(done.pdf)
    for cert in inputs.lmi.result:
        (s,) = cert.sets
        rows = [ln for ln in layout.splitlines() if ln.strip().startswith("a_b & 50% #1 {x} ~ ^")]
        assert any(s.verdict.value in ln.split() for ln in rows)
    assert "\\relax" in _text(done.pdf)


def test_missing_lmi_part_says_why() -> None:
    """ReportInputs without an lmi Part (older callers) render the section as not computed."""
    from slidecert.reports import render

    spec = _tiny_spec("nominal")
    inputs = ReportInputs(spec=spec, certificate=Part(name="certificate", missing="skipped"),
                          audit=Part(name="audit", missing="skipped"),
                          simulation=Part(name="simulation", missing="skipped"),
                          search=Part(name="search", missing="skipped"))
    tex = render(inputs)
    assert "\\notavailable{the LMI certificate was not computed for this report}" in tex


def test_combining_mark_goes_on_its_letter() -> None:
    """'V̄' (V + U+0304, no precomposed form) is \\={V}, not V[U+0304]; NFC forms are kept."""
    from slidecert.reports import latex_escape

    assert latex_escape("V\u0304 >= 1") == "\\={V} \\slcchar{62}= 1"
    assert latex_escape("e\u0301") == latex_escape("\u00e9") == "\\'{e}"
    assert latex_escape("\u0304a") == "\\slcuni{0304}a"  # nothing to put it on
