"""The margin and the simulated worst member in the report's LMI section, and in certify's table."""

from __future__ import annotations

import dataclasses
import subprocess
from fractions import Fraction
from pathlib import Path

import pytest

import slidecert
from slidecert import cached
from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.analysis.lmi.margin import family_margin
from slidecert.commands.tables import format_lmi
from slidecert.reports.inputs import Part, ReportInputs
from slidecert.sim.simulate import FamilyWorst
from slidecert.spec import Spec
from slidecert.vocabulary import Law, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
NAME = "box_1 & 50% #2"  # TeX specials: the report must escape them

needs_tex = pytest.mark.usefixtures("tex_tools")


@pytest.fixture(scope="module")
def spec() -> Spec:
    text = EXAMPLE.read_text().replace('name = "parameter box around (63)"', f'name = "{NAME}"')
    head, fam = text.split("[[families]]")
    return slidecert.loads(head.split("[[plants]]")[0] + "[[families]]" + fam)


@pytest.fixture(scope="module")
def cert(spec: Spec) -> LmiCertificate:
    """(24) on the family, with its margin (a loose bisection: about 4 small certificates)."""
    lmi = certify_lmi(spec, controller="ptc", max_boxes=8, time_limit=300, executor="serial",
                      include_plants=False)
    m = family_margin(spec, 0, controller="ptc", rel_tol=Fraction(1, 4), max_boxes=8,
                      time_limit=300, executor="serial", at_one=lmi.sets[0])
    return dataclasses.replace(lmi, sets=(dataclasses.replace(lmi.sets[0], margin=m),))


@pytest.fixture(scope="module")
def worst(spec: Spec) -> tuple[FamilyWorst, ...]:
    return cached.monte_carlo_worst(spec, controller=Law.PTC, members=300)


@pytest.mark.slow
def test_simulated_worst_member_within_the_certified_bound(spec: Spec, cert: LmiCertificate,
                                                           worst: tuple[FamilyWorst, ...]) -> None:
    """The worst simulated member lies in the family's box and its whole-run peak |y - y_m| stays
    below the certified bound (and above a bound ten times smaller: the comparison can fail)."""
    (w,) = worst
    assert w.family == NAME
    assert w.members == 300
    assert w.diverged == 0
    assert w.num is not None
    assert w.den is not None
    fam = spec.families[0]
    assert all(lo <= c <= hi for c, (lo, hi) in zip(w.num, fam.num, strict=True))
    assert all(lo <= c <= hi for c, (lo, hi) in zip(w.den, fam.den, strict=True))
    bound = cert.sets[0].tracking_error
    assert bound is not None
    assert 0 < w.worst_peak_error <= float(bound)
    assert not w.worst_peak_error <= float(bound) / 10


@pytest.mark.slow
def test_table_shows_margin_and_simulation(cert: LmiCertificate, worst: tuple[FamilyWorst, ...]) -> None:
    """certify's table has the margin sentence and the simulated worst beside the bound."""
    text = format_lmi(cert, worst)
    m = cert.sets[0].margin
    assert m is not None
    assert m.certified
    assert f"margin ({NAME}): tolerates {m.percent:.4g} % of the modelled uncertainty" in text
    assert f"simulation ({NAME}): simulated worst |y-y_m|" in text
    assert "certified bound / simulated worst" in text


@pytest.mark.slow
@needs_tex
def test_report_section_escapes_and_compiles(tmp_path: Path, spec: Spec, cert: LmiCertificate,
                                             worst: tuple[FamilyWorst, ...]) -> None:
    """The LMI section lists the family's margin and worst member, the name escaped; the PDF
    says it verbatim."""
    from slidecert.reports import compile_report, render

    skipped = {k: Part(name=k, missing="skipped") for k in ("certificate", "audit", "simulation",
                                                             "search")}
    inputs = ReportInputs(spec=spec, lmi=Part(name="lmi", result=(cert,)),
                          family_worst={"ptc": worst}, **skipped)  # type: ignore[arg-type]
    tex = render(inputs)
    section = tex[tex.index("\\section{Beyond the paper"):tex.index("\\section{Design search")]
    assert "box\\slcchar{95}\\allowbreak{}1 \\& 50\\% \\#2" in section
    assert "tolerates" in section
    assert "Simulated worst over 300 members" in section
    done = compile_report(tex, inputs.figures, tmp_path / "out", timeout=120)
    flat = " ".join(subprocess.run(["pdftotext", str(done.pdf), "-"], capture_output=True,
                                   text=True, check=True).stdout.split())
    m = cert.sets[0].margin
    assert m is not None
    assert f"{NAME}: tolerates {m.percent:.4g} % of the modelled uncertainty" in flat
    assert cert.sets[0].verdict is Verdict.CERTIFIED
