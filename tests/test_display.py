"""Notebook reprs: short, readable reprs; well-formed, escaped HTML; LaTeX of the model.

The exact values stay the attributes: a repr shows 6 significant digits of them.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law, SetKind, SetMethod, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
REPR_LIMIT = 600
"""Characters a repr of a spec or a result may take (it was ~5000 for a spec)."""


class _Checker(HTMLParser):
    """Counts open tags; records a close tag that does not match the open one."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.tags: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.stack.append(tag)
        self.tags.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if not self.stack or self.stack.pop() != tag:
            self.errors.append(tag)

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def well_formed(html: str) -> _Checker:
    """Parse ``html``; assert every tag is closed in order, and return the parser."""
    checker = _Checker()
    checker.feed(html)
    checker.close()
    assert checker.errors == [], checker.errors
    assert checker.stack == [], checker.stack
    return checker


@pytest.fixture(scope="module")
def spec(example_spec: Spec) -> Spec:
    return example_spec


def test_spec_repr_is_short_and_holds_the_key_numbers(spec: Spec) -> None:
    """repr(spec) is under REPR_LIMIT characters, with A, B, D1, Φ, K, σ to 6 digits and the
    plant names; the exact coefficients are the attributes."""
    text = repr(spec)
    assert len(text) < REPR_LIMIT
    for part in ("A=[1, -1.81873, 0.818731]", "B=[0.00599384, 0.00560739]", "d=1",
                 "D1=[1, -0.4, 0.04]", "Phi=5", "K=0.5", "sigma=0.9", "'order (64)'",
                 "semi_axes=[20.05, 19.95]"):
        assert part in text, part
    assert "Fraction" not in text
    assert isinstance(spec.plant.A[1], Fraction)
    assert f"{float(spec.plant.A[1]):.6g}" in text


def test_reprs_of_the_parts_are_short(spec: Spec) -> None:
    """The plant, design, true plants and families each repr in one short line."""
    for obj in (spec.plant, spec.design, spec.uncertainty, spec.reference, *spec.plants,
                *spec.families):
        text = repr(obj)
        assert len(text) < 300, text
        assert "Fraction(" not in text
        assert text.startswith(type(obj).__name__ + "(")


def test_a_long_sequence_is_cut(spec: Spec) -> None:
    """A sequence longer than 12 items shows its head and its length, not every item."""
    from slidecert.display import fmt

    assert fmt(tuple(range(1000))) == "[0, 1, 2, 3, 4, 5, … (1000 items)]"
    assert fmt(Fraction(1, 3)) == "0.333333"


def test_spec_html_is_well_formed(spec: Spec) -> None:
    """The spec's HTML parses with every tag closed, and shows the plants and the family."""
    checker = well_formed(spec._repr_html_())
    text = " ".join(checker.text)
    assert "order (64)" in text
    assert "parameter box around (63)" in text
    assert "[[0.002, 0.005], 1, 0]" in text


def _hostile_spec() -> Spec:
    text = EXAMPLE.read_text().replace('name = "order (64)"', 'name = "<script>alert(1)</script>"')
    text = text.replace('title = "Noncircular', 'title = "<b>&amp; Noncircular')
    return loads(text)


def test_html_escapes_names_and_titles() -> None:
    """A plant named "<script>" and a title with markup appear escaped, never as tags."""
    hostile = _hostile_spec()
    html = hostile._repr_html_()
    checker = well_formed(html)
    assert "script" not in checker.tags
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "&lt;b&gt;&amp;amp; Noncircular" in html
    assert "<script>alert(1)</script>" in " ".join(checker.text)


def test_plant_and_design_latex(spec: Spec) -> None:
    """The plant's LaTeX is z^-d B/A (and the continuous model, Ts); D1's is the polynomial."""
    latex = spec.plant._repr_latex_()
    assert latex.startswith("$$")
    assert latex.endswith("$$")
    assert "\\frac{z^{-1}\\,(0.00599384 + 0.00560739\\,z^{-1})}{1 - 1.81873\\,z^{-1} + " \
           "0.818731\\,z^{-2}}" in latex
    assert "G(s) = \\frac{160}{0.002\\,s^{2} + s}" in latex
    assert "T_s = 0.0004" in latex
    assert "D_1(z^{-1}) = 1 - 0.4\\,z^{-1} + 0.04\\,z^{-2}" in spec.design._repr_latex_()


def test_poly_latex_signs_and_exponents() -> None:
    """Negative and tiny coefficients, zero terms and a delay render as one expects."""
    from slidecert.display import poly_latex

    assert poly_latex([Fraction(-1), 0, Fraction(1, 10**9)]) == "-1 + 1 \\cdot 10^{-9}\\,z^{-2}"
    assert poly_latex([2, 0, 1], "s", descending=True) == "2\\,s^{2} + 1"
    assert poly_latex([0]) == "0"


@pytest.fixture(scope="module")
def certificate(spec: Spec) -> Any:
    from slidecert import api

    return api.certify(spec, with_audit=False)


def test_certificate_repr_and_html(certificate: Any) -> None:
    """The chain's repr is short (verdict, the failed conditions, μ0 to 6 digits; the exact
    μ0 is the attribute); its HTML is well-formed with the verdict in a red cell."""
    text = repr(certificate)
    assert len(text) < REPR_LIMIT
    assert "verdict='refuted'" in text
    assert "mu0=6.32725e-07" in text
    assert "'(47)'" in text
    assert not isinstance(certificate.mu0, float)  # a sympy number, exact
    html = certificate._repr_html_()
    well_formed(html)
    assert 'class="slidecert-verdict verdict-refuted" style="background:#f8d7da' in html
    assert html.count("<tr>") >= len(certificate.conditions)


def _lmi_certificate(verdict: Verdict = Verdict.CERTIFIED) -> Any:
    from slidecert.analysis.lmi.certificate import Counterexample, LmiCertificate, SetResult

    ok = SetResult(name="<nominal>", kind=SetKind.PLANT, verdict=Verdict.CERTIFIED, certified=1,
                   refuted=0, inconclusive=0, s_ultimate=Fraction(2574, 1000),
                   tracking_error=Fraction(406542, 100000), V_bar=Fraction(1),
                   counterexample=None, certified_by={SetMethod.ELLIPSOID: 1})
    bad = SetResult(name="lag", kind=SetKind.PLANT, verdict=Verdict.REFUTED, certified=0,
                    refuted=1, inconclusive=0, s_ultimate=None, tracking_error=None, V_bar=None,
                    counterexample=Counterexample(plant_set="lag", num=None, den=None,
                                                  theta=(Fraction(1, 3),) * 40,
                                                  spectral_radius=1.0234,
                                                  rho_lower_bound=Fraction(1011, 1000)))
    sets = (ok,) if verdict is Verdict.CERTIFIED else (ok, bad)
    return LmiCertificate(method="lmi", controller=Law.ROBUST, verdict=verdict, unit="um",
                          sets=sets, exact_rechecked=1, exact_failed=0, notes=("a & b",))


def test_lmi_certificate_repr_and_html() -> None:
    """The LMI certificate: short repr with its bound; HTML with a green verdict, one row
    per set, a refuted set red, names escaped; a 40-coefficient counterexample stays short."""
    cert = _lmi_certificate()
    text = repr(cert)
    assert len(text) < REPR_LIMIT
    assert "verdict='certified'" in text
    assert "tracking_error=4.06542" in text
    html = cert._repr_html_()
    well_formed(html)
    assert 'class="slidecert-verdict verdict-certified"' in html
    assert "&lt;nominal&gt;" in html
    assert "a &amp; b" in html
    refuted = _lmi_certificate(Verdict.REFUTED)
    html = refuted._repr_html_()
    well_formed(html)
    assert html.count("verdict-refuted") == 2  # the certificate's and the set's
    assert len(repr(refuted.sets[1])) < 300
    assert "1.0234" in html


def test_simulation_repr_html_and_plot(spec: Spec) -> None:
    """The simulation: short repr; HTML with one row per run and the cross-check's verdict
    coloured; plot() a Figure that renders to PNG, for one plant or all."""
    from slidecert.sim import simulate

    short = dataclasses.replace(spec, reference=dataclasses.replace(spec.reference, revolutions=3))
    sim = simulate(short, crosscheck=False)
    assert len(repr(sim)) < REPR_LIMIT
    assert "order (64) (ptc): diverged at" in repr(sim)
    html = sim._repr_html_()
    well_formed(html)
    assert html.count("<tr>") >= 1 + len(sim.runs)
    fig = sim.plot(plant="order (64)")
    assert fig._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(fig.axes) == 2
    assert len(sim.runs[0].plot().axes[0].lines) == 1
    assert len(repr(sim.runs[0].trace)) < 300


def test_plot_refuses_what_selects_nothing(spec: Spec) -> None:
    """plot() of an unknown plant or a result without runs is a SpecError naming the field."""
    import slidecert
    from slidecert.errors import SpecError
    from slidecert.sim import simulate

    short = dataclasses.replace(spec, reference=dataclasses.replace(spec.reference, revolutions=2))
    sim = simulate(short, plant="nominal", crosscheck=False)
    with pytest.raises(SpecError, match="no run of a true plant named 'x'") as info:
        sim.plot(plant="x")
    assert info.value.field == "plant"
    with pytest.raises(SpecError) as info:
        slidecert.plot(spec)
    assert info.value.field == "result"


def test_search_html_is_well_formed_and_coloured() -> None:
    """The search's card (duck-typed: the real search is slow) is well-formed, the verdict
    amber when not decided, and a plant name escaped."""
    from slidecert.display import search_html

    best = SimpleNamespace(nu_2_form="derived", mu0=Fraction(1, 10**6), sigma=Fraction(9, 10),
                           sigma_p=Fraction(97, 100), K_p=Fraction(430), status=Verdict.CERTIFIED)
    layer = SimpleNamespace(Phi=5, K=Fraction(1, 2), lambda_=Fraction(9, 10), status=Verdict.REFUTED)
    cov = SimpleNamespace(plant="<p>", covered=None, mu_needed=2e-6, factor=2.0, reason="r")
    res = SimpleNamespace(verdict=Verdict.INCONCLUSIVE, status=Verdict.CERTIFIED, best=best,
                          boundary_layer=layer, spec_design=layer, coverage=(cov,),
                          optima=(best,), notes=())
    html = search_html(res)
    well_formed(html)
    assert 'verdict-inconclusive" style="background:#fff3cd' in html
    assert "&lt;p&gt;" in html


def test_mu0_frontier_figure_is_the_reports(tmp_path: Path) -> None:
    """The frontier a search plots in a notebook is the figure the report saves as PDF."""
    from slidecert.analysis.search.figures import mu0_frontier_figure
    from slidecert.analysis.search.mu0_search import SigmaPoint
    from slidecert.reports.figures import search_figures

    pts = tuple(SigmaPoint(nu_2_form=f, sigma=s, mu0=1e-6 * s * (1.5 if f == "printed" else 1),
                           sigma_p=0.97, K_p=430.0)
                for f in ("derived", "printed") for s in (0.5, 0.7, 0.9))
    fig = mu0_frontier_figure(pts, (), operating=(0.9, 6e-7))
    assert [len(line.get_xdata()) for line in fig.axes[0].lines] == [3, 3, 1]
    assert fig._repr_png_()[:4] == b"\x89PNG"
    out = search_figures(SimpleNamespace(frontier=pts, optima=()), tmp_path, operating=(0.9, 6e-7))
    pdf = out["mu0_frontier"].read_bytes()
    assert pdf[:5] == b"%PDF-"
    assert b"/Subtype /Image" not in pdf  # vector, as the report needs
    assert b"/FontFile2" in pdf  # TrueType fonts embedded (the report's pdf.fonttype = 42)


@pytest.mark.slow
def test_search_result_repr_html_and_plot(spec: Spec) -> None:
    """The real search result: short repr, well-formed HTML, and plot() its μ0 frontier."""
    from slidecert import api

    res = api.search(spec)
    assert len(repr(res)) < REPR_LIMIT
    assert f"mu0={float(res.best.mu0):.6g}" in repr(res)
    well_formed(res._repr_html_())
    assert res.plot().axes[0].get_yscale() == "log"


@settings(max_examples=40)
@given(data=st.data())
def test_reprs_and_latex_of_random_plants_are_bounded(data: st.DataObject) -> None:
    """For any plant (orders up to 6, delays up to 4) and admissible design: the repr is
    one line below 400 characters without a Fraction, the LaTeX has one \\frac and balanced
    braces, and every coefficient appears to 6 digits."""
    from slidecert.display import fmt
    from slidecert.testing import designs, plants, uncertainties

    plant = data.draw(plants())
    design = data.draw(designs(plant))
    for obj in (plant, design, data.draw(uncertainties(with_mu=True))):
        text = repr(obj)
        assert len(text) < 400, text
        assert "Fraction" not in text
        assert "\n" not in text
    latex = plant._repr_latex_()
    assert latex.count("\\frac") == 1
    assert latex.count("{") == latex.count("}")
    assert f"z^{{-{plant.d}}}" in latex or plant.d == 1
    for c in plant.A[1:] + plant.B:
        if c != 0:
            assert fmt(abs(c)).split("e")[0] in latex
    assert design._repr_latex_().count("{") == design._repr_latex_().count("}")


def test_spec_html_of_a_discrete_spec_with_every_option() -> None:
    """A discrete nominal model with μ, ρ1, ρ2, σ_p given: the HTML shows them, well-formed."""
    text = EXAMPLE.read_text().split("[[plants]]")[0].replace(
        "continuous = { num = [160.0], den = [0.002, 1.0, 0.0] }",
        "A = [1.0, -1.81873, 0.81873]\nB = [0.00599, 0.00554]\nd = 1").replace(
        "norm = 2", "norm = 2\nmu = 1e-9\nrho1 = 3.0\nrho2 = 2.0\nsigma_p = 0.97")
    spec = loads(text)
    html = spec._repr_html_()
    checker = well_formed(html)
    words = " ".join(checker.text)
    for part in ("mu (A2)", "1e-09", "rho1 (A3)", "sigma_p (Prop. 3)", "0.97"):
        assert part in words, part
    assert "continuous" not in words
    assert "mu=1e-09" in repr(spec)
