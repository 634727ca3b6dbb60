"""``certify --method lmi --margin``: the JSON and table through the CLI, api.certify(margin=True),
and the cache (a margin the time limit stopped is never stored).  The certificate and the
bisection are replaced by fakes here (the real ones are tests/test_lmi_margin.py's)."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from slidecert import api, cached
from slidecert.analysis.lmi import certificate as lmi_module
from slidecert.analysis.lmi import margin as margin_module
from slidecert.analysis.lmi.certificate import LmiCertificate, SetResult
from slidecert.analysis.lmi.margin import Margin, MarginStep
from slidecert.cli import main
from slidecert.errors import SpecError
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law, SetKind, Verdict

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text().split("[[plants]]")[0] + """
[[families]]
name = "box"
samples = 20
continuous = { num = [[150.0, 160.0]], den = [[0.002, 0.005], 1.0, 0.0] }
"""


@pytest.fixture
def spec_file(tmp_path: Path) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(TEXT)
    return p


def _fake_lmi(spec: Spec, **kw: Any) -> LmiCertificate:
    sets = tuple(SetResult(name=f.name, kind=SetKind.FAMILY, verdict=Verdict.CERTIFIED, certified=1,
                           refuted=0, inconclusive=0, s_ultimate=Fraction(2),
                           tracking_error=Fraction(5), V_bar=Fraction(1), counterexample=None)
                 for f in spec.families)
    return LmiCertificate(method="lmi", controller=Law.parse(kw.get("controller", "robust")),
                          verdict=Verdict.CERTIFIED, unit="um", sets=sets, exact_rechecked=1,
                          exact_failed=0, time_limit=kw.get("time_limit"))


def _fake_margin(calls: list[Any], stopped: bool = False) -> Any:
    def family_margin(spec: Spec, index: int, **kw: Any) -> Margin:
        calls.append((index, kw))
        steps = (MarginStep(r=Fraction(1), verdict=Verdict.CERTIFIED, tracking_error=Fraction(5)),
                 MarginStep(r=Fraction(3, 2), verdict=Verdict.REFUTED, tracking_error=None),
                 MarginStep(r=Fraction(5, 4), verdict=Verdict.CERTIFIED, tracking_error=Fraction(9)))
        return Margin(family=spec.families[index].name, controller=Law.parse(kw["controller"]),
                      r_certified=Fraction(5, 4), r_failed=Fraction(3, 2),
                      failed_verdict=Verdict.REFUTED, tracking_error=Fraction(9), steps=steps,
                      r_max=Fraction(8), r_refuted=Fraction(3, 2), unit="um",
                      time_limit_reached=stopped)
    return family_margin


@pytest.fixture
def fakes(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    calls: list[Any] = []
    monkeypatch.setattr(lmi_module, "certify_lmi", _fake_lmi)
    monkeypatch.setattr(margin_module, "family_margin", _fake_margin(calls))
    return calls


def test_json_has_each_familys_margin(spec_file: Path, fakes: list[Any],
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """--margin --json: the family set gains margin with its documented keys, from one bisection
    given the certificate's own set as its r = 1 step."""
    assert main(["certify", str(spec_file), "--method", "lmi", "--margin", "--json"]) == 0
    (fam,) = json.loads(capsys.readouterr().out)["sets"]
    m = fam["margin"]
    assert m["r_certified"] == 1.25
    assert m["percent"] == 125.0
    assert m["r_failed"] == 1.5
    assert m["failed_verdict"] == "refuted"
    assert m["tracking_error"] == 9.0
    assert [s["r"] for s in m["steps"]] == [1.0, 1.5, 1.25]
    assert {"verdict", "tracking_error"} <= set(m["steps"][0])
    assert m["time_limit_reached"] is False
    assert len(fakes) == 1
    assert fakes[0][1]["at_one"].name == "box"


def test_without_margin_no_key_and_no_bisection(spec_file: Path, fakes: list[Any],
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """Without --margin the sets have no margin key and no bisection runs (opt-in)."""
    assert main(["certify", str(spec_file), "--method", "lmi", "--json"]) == 0
    (fam,) = json.loads(capsys.readouterr().out)["sets"]
    assert "margin" not in fam
    assert fakes == []


def test_table_has_margin_and_simulated_worst(spec_file: Path, fakes: list[Any],
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """The table says the margin in words and the Monte-Carlo worst beside the bound."""
    assert main(["certify", str(spec_file), "--method", "lmi", "--margin"]) == 0
    out = capsys.readouterr().out
    assert ("margin (box): tolerates 125 % of the modelled uncertainty (refuted at 150 %); "
            "at 125 % |y-y_m| <= 9 um") in out
    assert "simulation (box): simulated worst |y-y_m|" in out
    assert "over 20 members" in out


def test_margin_with_paper_method_is_refused(spec_file: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """--margin belongs to --method lmi: exit 2 naming it; api.certify says the same."""
    assert main(["certify", str(spec_file), "--margin"]) == 2
    assert "--margin" in capsys.readouterr().err
    with pytest.raises(SpecError) as exc:
        api.certify(loads(TEXT), margin=True)
    assert exc.value.field == "margin"


def test_cache_keeps_final_margins_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """A margin is served from the cache the second time; one the time limit stopped is not stored."""
    spec = loads(TEXT)
    calls: list[Any] = []
    monkeypatch.setattr(margin_module, "family_margin", _fake_margin(calls))
    first = cached.margin(spec, 0, controller="ptc")
    assert cached.margin(spec, 0, controller="ptc") == first
    assert len(calls) == 1
    monkeypatch.setattr(margin_module, "family_margin", _fake_margin(calls, stopped=True))
    cached.margin(spec, 0, controller="robust")
    cached.margin(spec, 0, controller="robust")
    assert len(calls) == 3
