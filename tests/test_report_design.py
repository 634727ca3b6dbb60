"""The report's "Certified design" section (issue 16), built from real LMI certificates."""

from __future__ import annotations

import dataclasses
import subprocess
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import slidecert
from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.analysis.lmi.margin import family_margin
from slidecert.analysis.model.design import Design
from slidecert.analysis.search.design_result import (
    CertifiedDesign,
    D1Stabilizability,
    DesignResult,
    DesignStatus,
    FrontierPoint,
)
from slidecert.reports.context_design import design_context
from slidecert.reports.inputs import Part, ReportInputs, design_runs
from slidecert.spec import Spec
from slidecert.vocabulary import Law, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
PLANT = "order_64 & 5% #x"  # TeX specials in a true plant's name
LAW = Law.ROBUST
BOXES = 8

needs_tex = pytest.mark.usefixtures("tex_tools")


@pytest.fixture(scope="module")
def spec() -> Spec:
    return slidecert.loads(EXAMPLE.read_text().replace('name = "order (64)"', f'name = "{PLANT}"'))


def _certified(spec: Spec, design: Design) -> CertifiedDesign:
    """``design`` certified on every set of ``spec`` (small budget, unrefined boxes)."""
    cert = certify_lmi(dataclasses.replace(spec, design=design), controller=LAW, max_boxes=BOXES,
                       refine=0, time_limit=300, executor="serial")
    return _from_certificate(design, cert)


def _from_certificate(design: Design, cert: LmiCertificate) -> CertifiedDesign:
    return CertifiedDesign(
        design=design, D1_roots=tuple(complex(z) for z in np.roots([float(c) for c in design.D1])),
        certificate=cert, tracking_error={s.name: s.tracking_error for s in cert.sets},
        s_bound={s.name: s.s_ultimate for s in cert.sets},
        u_bound={s.name: s.u_bound for s in cert.sets},
        worst=cert.bounds["tracking_error"])


@pytest.fixture(scope="module")
def result(spec: Spec) -> DesignResult:
    """The spec's design and D1 = (1 - 0.3 z^-1)^2 certified; the frontier of the latter from
    family_margin with a loose rel_tol (measured: ~40 s serial on a loaded 2-core machine)."""
    paper = _certified(spec, spec.design)
    other = Design(D1=(Fraction(1), Fraction(-3, 5), Fraction(9, 100)), Phi=spec.design.Phi,
                   K=spec.design.K)
    best = _certified(spec, other)
    m = family_margin(dataclasses.replace(spec, design=other), 0, controller=LAW,
                      rel_tol=Fraction(1, 4), max_boxes=BOXES, time_limit=300, executor="serial")
    frontier = tuple(FrontierPoint(design=best, error_bound=max(st.tracking_error, best.worst or 0),
                                   r=st.r)
                     for st in m.steps if st.verdict is Verdict.CERTIFIED and st.tracking_error)
    return DesignResult(status=DesignStatus.CERTIFIED, controller=LAW, unit=spec.reference.unit,
                        best=best, frontier=frontier, paper_design=paper, screened=12, certified=2,
                        seconds=1.5, notes=("a note with 50% & _",))


def test_fixture_designs_are_certified(result: DesignResult) -> None:
    """Both designs of the test's result are certified on every set (else the test means little)."""
    assert result.best is not None
    assert result.best.certificate.verdict is Verdict.CERTIFIED
    assert result.paper_design.certificate.verdict is Verdict.CERTIFIED
    assert result.frontier


def test_comparison_rounds_bounds_up(result: DesignResult, spec: Spec) -> None:
    """Every bound in the comparison is >= the certificate's (rounded up, still a bound), and
    the worst is the max over the sets."""
    ctx = design_context(result, spec)
    assert ctx["certified"]
    for who, cd in (("paper", result.paper_design), ("best", result.best)):
        assert cd is not None
        for name, b in ctx[who]["bounds"].items():
            e = cd.tracking_error[name]
            assert e is not None
            assert b["e"] >= float(e)
            assert b["e"] <= float(e) * (1 + 1e-3)  # 4 significant digits
        assert ctx[who]["worst"] >= max(float(v) for v in cd.tracking_error.values() if v)


def test_best_design_runs_stay_within_its_bounds(result: DesignResult, spec: Spec) -> None:
    """The best design simulated on every true plant never exceeds its certified |e| and |s|
    bounds (the check flags a peak above a bound it is given)."""
    rows, traces = design_runs(result, spec)
    assert [r.plant for r in rows] == [tp.name for tp in spec.plants]
    assert len(traces) == len(rows)
    best = result.best
    assert best is not None
    for r in rows:
        assert not r.diverged
        e, s = best.tracking_error[r.plant], best.s_bound[r.plant]
        assert e is not None
        assert s is not None
        assert r.peak_error <= float(e)
        assert r.peak_s <= float(s)
    ctx = design_context(result, spec, rows)
    assert not ctx["any_violation"]
    broken = [dataclasses.replace(rows[0], peak_error=float(best.tracking_error[rows[0].plant] or 0) * 2)]
    assert design_context(result, spec, broken)["any_violation"]


def _render(result: DesignResult, spec: Spec, figdir: Path) -> tuple[str, ReportInputs]:
    from slidecert.reports import render
    from slidecert.reports.figures import design_figures

    rows, traces = design_runs(result, spec)
    figdir.mkdir(parents=True, exist_ok=True)
    skipped = {k: Part(name=k, missing="skipped") for k in ("certificate", "audit", "simulation",
                                                             "search")}
    inputs = ReportInputs(spec=spec, design=Part(name="design", result=result), design_runs=rows,
                          figures=design_figures(result, traces, figdir),
                          **skipped)  # type: ignore[arg-type]
    return render(inputs), inputs


@pytest.mark.slow
@needs_tex
def test_section_compiles_escapes_and_shows_the_page(tmp_path: Path, result: DesignResult,
                                                     spec: Spec) -> None:
    """The section compiles with its two figures, escapes the plant name, and the PDF says the
    status, the comparison and the simulated runs; the page renders as PNG."""
    from slidecert.reports import compile_report

    tex, inputs = _render(result, spec, tmp_path / "fig")
    section = tex[tex.index("\\section{Certified design}"):]
    assert "order\\slcchar{95}\\allowbreak{}64 \\& 5\\% \\#x" in section
    assert "a note with 50\\% \\& \\slcchar{95}" in section
    assert set(inputs.figures) == {"design_frontier", "design_runs"}
    done = compile_report(tex, inputs.figures, tmp_path / "out", timeout=120)
    flat = " ".join(subprocess.run(["pdftotext", str(done.pdf), "-"], capture_output=True,
                                   text=True, check=True).stdout.split()).replace("\u2212", "-")
    assert "Certified design" in flat
    assert "Status: certified" in flat
    assert PLANT in flat
    assert "The best design simulated on every true plant" in flat
    subprocess.run(["pdftoppm", "-png", "-r", "60", str(done.pdf), str(tmp_path / "page")],
                   check=True)
    assert list(tmp_path.glob("page*.png"))


@pytest.mark.slow
@needs_tex
def test_not_certified_says_so_with_the_proof(tmp_path: Path, result: DesignResult, spec: Spec) -> None:
    """status 'no certified design found': the section says so, shows the spec design's
    certificate and the D1 stabilizability proof, and no best-design runs."""
    from slidecert.reports import compile_report

    proof = D1Stabilizability(plant=PLANT, stabilizable=False, D1=None, min_spectral_radius=1.0234,
                              proof="every D1 of the cover has spectral radius > 1 (exact)")
    none = dataclasses.replace(result, status=DesignStatus.NONE_FOUND, best=None, frontier=(),
                               stabilizability=(proof,))
    ctx = design_context(none, spec)
    assert not ctx["certified"]
    assert ctx["best"] is None
    tex, inputs = _render(none, spec, tmp_path / "fig")
    assert "design_runs" not in inputs.figures
    done = compile_report(tex, inputs.figures, tmp_path / "out", timeout=120)
    flat = " ".join(subprocess.run(["pdftotext", str(done.pdf), "-"], capture_output=True,
                                   text=True, check=True).stdout.split()).replace("\u2212", "-")
    assert "No design tried was certified on every set" in flat
    assert "no D1 stabilizes it" in flat
    assert "every D1 of the cover has spectral radius > 1 (exact)" in flat
    assert "certificate per set: nominal: certified" in flat
    assert "simulated on every true plant" not in flat
