"""The text tables of ``slidecert/commands/tables.py`` render from attributes what the former
JSON-keyed renderer showed (commit 74e128c), line for line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from slidecert.analysis.chain.certificate import Certificate, certify, with_audit
from slidecert.commands.tables import format_certificate
from slidecert.jsonout import to_data
from slidecert.spec import loads

TEXT = (Path(__file__).parents[1] / "examples" / "cho_noncircular.toml").read_text()


def _old_fmt(x: object) -> str:
    v = to_data(x)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_old_fmt(e) for e in v) + "]"
    return str(v)


def _old_fmt_c(zs: list[dict[str, float]]) -> str:
    out = []
    for z in zs:
        out.append(f"{z['re']:.6g}" if abs(z["im"]) < 1e-12 else f"{z['re']:.6g}{z['im']:+.6g}j")
    return "[" + ", ".join(out) + "]"


def _old_format_certificate(cert: object) -> str:
    """Oracle: ``slidecert.commands.certify.format_certificate`` before it moved (from JSON)."""
    d: Any = to_data(cert)
    p = d["plant"]
    f = _old_fmt
    lines = [
        f"plant (1):   A = {f(p['A'])}   B = {f(p['B'])}   d = {p['d']}",
        f"             poles = {_old_fmt_c(p['poles'])}   zeros = {_old_fmt_c(p['zeros'])}",
        f"D1 (6):      {f(d['D1'])}",
        f"Diophantine: S1 = {f(d['diophantine']['S1'])}   R1 = {f(d['diophantine']['R1'])}",
        f"theta_2 (8): {f(d['theta_2'])}",
        f"rho_1 = {f(d['rho_1'])}   rho_2 = {f(d['rho_2'])}   (norm {d['norm']})",
        f"nu_1:        printed (5) = {f(d['nu_1']['printed'])}   "
        f"derived (A.4) = {f(d['nu_1']['derived'])}",
        f"nu_2:        printed (22) = {f(d['nu_2']['printed'])}   derived (A.15).1 = "
        f"{f(d['nu_2']['derived'])}   [used: {d['nu_2']['used']}]",
        f"Prop. 1:     K_m1 = {f(d['K_m1'])}, bound K_m1 sigma^{d['Km1_exponent']} = "
        f"{f(d['Prop1']['printed'])} (printed), {f(d['Prop1']['derived'])} ((20) line 1)",
        f"Prop. 3:     sigma_p = {f(d['sigma_p'])}   K_p(1/D1) = "
        f"{f(d['exponential']['D1']['K_p'])}   K_p(A/(D1 B)) = "
        f"{f(d['exponential']['inverse']['K_p'])}",
        f"mu0 = d0_max/nu_2 = {f(d['mu0'])}   mu = {f(d['mu'])} ({d['mu_source']})",
        f"m_bar (36) = {f(d['m_bar'])}   F2 (46) = {f(d['F2'])}   "
        f"steady band (57) = {f(d['steady_band'])}",
        f"largest mu this design passes with: {f(d['mu_max_design'])}",
        "",
        f"{'condition':<20} {'holds':<6} {'margin':>12}  detail",
    ]
    for c in d["conditions"]:
        holds = {True: "yes", False: "NO", None: "?"}[c["holds"]]
        tag = "" if c["required"] else " (info)"
        lines.append(f"{c['ref'] + tag:<20} {holds:<6} {c['margin']:>12.4g}  {c['detail']}")
    if d["rests_on_verdicts"]:
        weak = [f"{r['ref']} ({r['verdict']})" for r in d["rests_on_verdicts"]
                if r["verdict"] != "holds"]
        lines.append("")
        lines.append("rests on claims of the paper: " + ", ".join(d["rests_on"]))
        if weak:
            lines.append("  of which NOT proved as printed: " + ", ".join(weak))
    else:
        lines.append("")
        lines.append("rests on claims of the paper: " + ", ".join(d["rests_on"]))
    for row in d.get("paper_printed", []):
        lines.append(f"Section 4:   {row['name']} printed {row['printed']}, "
                     f"recomputed {row['recomputed']:.6g}")
    for note in d["notes"]:
        lines.append(f"note: {note}")
    lines.append("")
    lines.append(f"verdict: {d['verdict']}")
    # issue 12: holding conditions on a chain that rests on a claim not proved are no longer
    # `certified` with a WARNING, but `conditions hold, chain unsound`, the claims named
    audited = {r["ref"]: r["verdict"] for r in d["rests_on_verdicts"]}
    if d["verdict"] == "conditions hold, chain unsound":
        weak = [f"{ref} ({audited.get(ref, 'not decided')})" for ref in d["rests_on"]
                if audited.get(ref) != "holds"]
        lines.append("every condition holds, but the chain rests on claims the audit does not "
                     "prove: " + ", ".join(weak) + ". It is not a proof for the robust law (28); "
                     "see `slidecert certify --method lmi`.")
    elif d["verdict"] == "conditions hold, chain not audited":
        lines.append("every condition holds, but the claims the chain rests on were not audited "
                     "(--no-audit): the chain is not shown to be a proof.")
    return "\n".join(lines)


def _audited(cert: Certificate) -> Certificate:
    """The certificate with audit verdicts of every kind attached (as ``api.certify`` does)."""
    words = ("holds", "typo", "invalid", "undecided")
    return with_audit(cert, {ref: words[i % 4] for i, ref in enumerate(cert.rests_on)})


@pytest.fixture(scope="module")
def example() -> Certificate:
    return certify(loads(TEXT))


def _certified(example: Certificate) -> Certificate:
    mu = float(example.mu_max_design) * 0.5
    return _audited(certify(loads(TEXT.replace("norm = 2 ", f"norm = 2\nmu = {mu!r} ", 1))))


def _not_the_papers(example: Certificate) -> Certificate:
    return certify(loads(TEXT.replace("num = [160.0], den = [0.002, 1.0, 0.0] }   # K1",
                                      "num = [150.0], den = [0.002, 1.0, 0.0] }   # K1")))


@pytest.mark.parametrize("make", [lambda c: c, _audited, _certified, _not_the_papers],
                         ids=["refuted", "refuted-audited", "chain-unsound", "other-plant"])
def test_certificate_table_is_the_former_one(example: Certificate, make: Any) -> None:
    """Every branch of the table (audit verdicts, chain unsound, Section 4 rows or none)."""
    cert = make(example)
    assert format_certificate(cert) == _old_format_certificate(cert)


def test_chain_unsound_table_names_the_claims() -> None:
    """The oracle comparison above exercises the chain-unsound line (it is not vacuous)."""
    ex = certify(loads(TEXT))
    text = format_certificate(_certified(ex))
    assert "verdict: conditions hold, chain unsound" in text
    assert "claims the audit does not prove: (6) (typo)" in text
