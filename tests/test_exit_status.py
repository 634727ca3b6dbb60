"""The exit-status table (cli.py, README): one test per row and command.

0 = answered yes, 1 = answered no or not proved, 2 = bad input or usage, 3 = internal
error (one line; the traceback only with --debug).  Each "yes" row is paired with a
variant that flips it, so no row passes because the command always answers the same.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import slidecert.analysis.chain.certificate as cmod
from slidecert import api
from slidecert.analysis.chain.certificate import Verdict, chain_verdict
from slidecert.cli import main
from slidecert.spec import load

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")
# a short run of Section 4 (2 revolutions, 500 steps; order (64) diverges under (24) at
# k = 289): every command in a second or so
SHORT = (TEXT.replace("revolutions = 10", "revolutions = 2", 1)
         + "\n[simulation]\nsteady_revs = 1\n")
NOMINAL_ONLY = (SHORT.split("[[plants]]")[0]
                + '[[plants]]\nname = "nominal"\n[simulation]\nsteady_revs = 1\n')


def _write(tmp: Path, name: str, text: str) -> Path:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return path


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _write(tmp_path_factory.mktemp("exit"), "short.toml", SHORT)


@pytest.fixture(scope="module")
def chain_passes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The short spec with mu at half the largest mu its design passes with: every
    condition of the chain holds (the chain's own verdict, decided below)."""
    mu = float(cmod.certify(load(_write(tmp_path_factory.mktemp("exit"), "s.toml", SHORT)))
               .mu_max_design) / 2
    text = SHORT.replace("norm = 2 ", f"norm = 2\nmu = {mu!r} ", 1)
    path = _write(tmp_path_factory.mktemp("exit"), "passes.toml", text)
    assert cmod.certify(load(path)).conditions_hold is True
    return path


def _audit_says(monkeypatch: pytest.MonkeyPatch, verdict_of: Callable[[str], str]) -> None:
    """Replace the audit (memoised verdicts) by ``verdict_of(ref)`` for every claim."""
    import slidecert.audit_cache as cache

    def fake(refs: Iterable[str], norm: int | str, compute: Any) -> dict[str, str]:
        return {r: verdict_of(r) for r in refs}

    monkeypatch.setattr(cache, "cached_verdicts", fake)


def _boom(*args: object, **kwargs: object) -> Any:
    raise RuntimeError("simulated bug\nsecond line of the message")


# --- the decision itself -------------------------------------------------------------

@pytest.mark.parametrize(("conditions_hold", "audited", "expected"), [
    (True, {"(30)": "holds", "Theorem": "holds"}, Verdict.CERTIFIED),
    (True, {"(30)": "invalid", "Theorem": "holds"}, Verdict.CHAIN_UNSOUND),
    (True, {"(30)": "typo", "Theorem": "holds"}, Verdict.CHAIN_UNSOUND),
    (True, {"(30)": "undecided", "Theorem": "holds"}, Verdict.CHAIN_UNSOUND),
    (True, {"(30)": "holds"}, Verdict.CHAIN_UNSOUND),  # the Theorem was not decided
    (True, None, Verdict.NOT_AUDITED),
    (False, {"(30)": "holds", "Theorem": "holds"}, Verdict.REFUTED),
    (None, {"(30)": "holds", "Theorem": "holds"}, Verdict.INCONCLUSIVE),
])
def test_chain_verdict(conditions_hold: bool | None, audited: dict[str, str] | None,
                       expected: Verdict) -> None:
    """`certified` needs the conditions and every rested-on claim `holds`; one claim that
    does not (or is missing) makes it `conditions hold, chain unsound`."""
    assert chain_verdict(conditions_hold, ("(30)", "Theorem"), audited) is expected


# --- certify --method paper --------------------------------------------------------

def test_certify_0_certified_when_every_claim_holds(chain_passes: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """Row 0: conditions hold and the audit proves every claim the chain rests on."""
    _audit_says(monkeypatch, lambda ref: "holds")
    status, out, _ = _run(["certify", str(chain_passes)], capsys)
    assert (status, out.splitlines()[-1]) == (0, "verdict: certified")


def test_certify_1_chain_unsound_when_one_claim_is_invalid(
        chain_passes: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: the same design with one rested-on claim (Proposition 2) invalid is not certified."""
    _audit_says(monkeypatch, lambda ref: "invalid" if ref == "Proposition 2" else "holds")
    status, out, _ = _run(["certify", str(chain_passes), "--json"], capsys)
    assert status == 1
    assert '"verdict": "conditions hold, chain unsound"' in out
    assert '"conditions_hold": true' in out


def test_certify_1_chain_unsound_by_the_real_audit(chain_passes: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1 with the paper's own audit: the chain rests on refuted claims."""
    status, out, _ = _run(["certify", str(chain_passes)], capsys)
    assert status == 1
    assert "verdict: conditions hold, chain unsound" in out
    assert "Theorem (invalid)" in out


def test_certify_1_not_audited(chain_passes: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: with --no-audit the chain is not shown sound, so holding conditions are not
    `certified`."""
    status, out, _ = _run(["certify", str(chain_passes), "--no-audit"], capsys)
    assert status == 1
    assert "verdict: conditions hold, chain not audited" in out


def test_certify_1_refuted(short: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: the paper's design fails (47) at mu = mu0/2."""
    status, out, _ = _run(["certify", str(short), "--no-audit"], capsys)
    assert (status, out.splitlines()[-1]) == (1, "verdict: refuted")


def test_certify_2_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 2: a misspelt key is one line naming it."""
    path = _write(tmp_path, "bad.toml", SHORT.replace("sigma = 0.9", "sigmaa = 0.9", 1))
    status, out, err = _run(["certify", str(path)], capsys)
    assert (status, out, err.count("\n")) == (2, "", 1)
    assert "sigmaa" in err


def test_certify_lmi_0_certified(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 0 of --method lmi: the nominal plant alone under (24) is certified."""
    path = _write(tmp_path, "nominal.toml", NOMINAL_ONLY)
    status, out, _ = _run(["certify", str(path), "--method", "lmi", "--controller", "ptc"],
                          capsys)
    assert status == 0
    assert "verdict: certified" in out


def test_certify_lmi_1_not_certified(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1 of --method lmi: a refuted LMI certificate exits 1 (the real refutation of
    order (64) under (24) is in test_lmi_certificate.py; it takes a minute)."""
    import slidecert.analysis.lmi.certificate as lmod

    real = lmod.certify_lmi
    monkeypatch.setattr(lmod, "certify_lmi", lambda spec, **kw: dataclasses.replace(
        real(spec, **kw), verdict=Verdict.REFUTED))
    path = _write(tmp_path, "nominal.toml", NOMINAL_ONLY)
    status, _, _ = _run(["certify", str(path), "--method", "lmi", "--controller", "ptc"],
                        capsys)
    assert status == 1


def test_certify_lmi_2_bad_option(short: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 2 of --method lmi: --max-boxes 0 is bad usage."""
    status, _, err = _run(["certify", str(short), "--method", "lmi", "--max-boxes", "0"], capsys)
    assert (status, err.count("\n")) == (2, 1)


# --- simulate -------------------------------------------------------------------------

def test_simulate_0_expected_divergence_only(short: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """Row 0: order (64) diverges under (24) as the spec expects (expect_diverge = true)."""
    status, out, err = _run(["simulate", str(short)], capsys)
    assert status == 0, err
    assert "(expected)" in out
    assert "DIVERGED" not in err


def test_simulate_1_unexpected_divergence(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: the same run without the marking is a diverged plant: exit 1, named on stderr."""
    assert "expect_diverge = true" in SHORT
    path = _write(tmp_path, "nomark.toml", SHORT.replace("expect_diverge = true", "", 1))
    status, _, err = _run(["simulate", str(path)], capsys)
    assert status == 1
    assert "slidecert: DIVERGED: order (64) (ptc)" in err


def test_simulate_1_unexpected_monte_carlo_divergence(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: Monte-Carlo members of a family (here the order-(64) plant as a family) that
    diverge exit 1, and marking the family expect_diverge makes it exit 0."""
    family = ('\n[[families]]\nname = "third order"\nsamples = 10\ncontinuous = '
              '{ num = [160.0], den = [0.000006, 0.005, 1.0, 0.0] }\n')
    base = SHORT.split('[[plants]]\nname = "order (64)"')[0] + "[simulation]\nsteady_revs = 1\n"
    argv = ["--monte-carlo", "4", "--controller", "ptc", "--no-crosscheck"]
    path = _write(tmp_path, "mc.toml", base + family)
    status, _, err = _run(["simulate", str(path), *argv], capsys)
    assert status == 1
    assert "4 of 4 Monte-Carlo members (ptc)" in err
    marked = _write(tmp_path, "mc-marked.toml", base + family + "expect_diverge = true\n")
    status, _, err = _run(["simulate", str(marked), *argv], capsys)
    assert status == 0, err


def test_simulate_1_claimed_bound_violated(chain_passes: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: a bound the chain claims that a run violates (a doctored steady band)."""
    real = cmod.certify
    monkeypatch.setattr(cmod, "certify", lambda spec, **kw: dataclasses.replace(
        real(spec), steady_band=Fraction(1, 10**30)))
    status, _, err = _run(["simulate", str(chain_passes), "--plant", "nominal",
                           "--controller", "robust"], capsys)
    assert status == 1
    assert "VIOLATED: (57)" in err


def test_simulate_2_bad_input(short: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 2: an unknown --plant is one line naming the option."""
    status, out, err = _run(["simulate", str(short), "--plant", "nope"], capsys)
    assert (status, out, err.count("\n")) == (2, "", 1)
    assert "--plant" in err


def test_expect_diverge_is_validated(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """expect_diverge is a boolean like every key: a string is bad input naming the field."""
    path = _write(tmp_path, "s.toml", SHORT.replace("expect_diverge = true",
                                                   'expect_diverge = "yes"', 1))
    status, _, err = _run(["simulate", str(path)], capsys)
    assert (status, err.count("\n")) == (2, 1)
    assert "plants[2].expect_diverge: expected a boolean" in err


# --- search ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def search_result(short: Path) -> Any:
    return api.search(load(short))


def test_search_0_design_and_every_plant_covered(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Row 0: a certified design that covers the spec's only (nominal) plant."""
    path = _write(tmp_path, "nominal.toml", NOMINAL_ONLY)
    status, out, _ = _run(["search", str(path)], capsys)
    assert status == 0
    assert out.startswith("verdict: certified")


def test_search_1_exit_follows_the_printed_verdict(short: Path, search_result: Any,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """Row 1: design certified but (63), (64) not covered: the first line says `refuted`, and
    the exit status follows it; with every coverage forced to covered it flips to 0."""
    import slidecert.api as api_mod

    assert search_result.status is Verdict.CERTIFIED
    monkeypatch.setattr(api_mod, "search", lambda spec, **kw: search_result)
    status, out, _ = _run(["search", str(short)], capsys)
    assert status == 1
    assert out.splitlines()[0] == ("verdict: refuted (design certified; not covered by its mu0: "
                                   "parameter (63), order (64))")
    covered = dataclasses.replace(search_result, coverage=tuple(
        dataclasses.replace(c, covered=True) for c in search_result.coverage))
    monkeypatch.setattr(api_mod, "search", lambda spec, **kw: covered)
    status, out, _ = _run(["search", str(short), "--json"], capsys)
    assert status == 0
    assert '"verdict": "certified"' in out


def test_search_2_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Row 2: a spec that is not TOML."""
    path = _write(tmp_path, "bad.toml", "[plant\n")
    status, out, err = _run(["search", str(path)], capsys)
    assert (status, out, err.count("\n")) == (2, "", 1)


# --- audit, report, usage -------------------------------------------------------------

def test_audit_0_and_2(capsys: pytest.CaptureFixture[str]) -> None:
    """audit is a report: 0 when it ran (a refuted claim is a finding), 2 for an unknown claim."""
    status, out, _ = _run(["audit", "--only", "(22)"], capsys)
    assert status == 0
    assert "invalid" in out  # (22) is refuted, and the audit still exits 0
    status, _, err = _run(["audit", "--only", "(9999)"], capsys)
    assert (status, err.count("\n")) == (2, 1)


def test_report_2_output_is_a_file(short: Path, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    """report row 2: -o onto an existing file is bad usage (row 1, a TeX failure, is in
    test_report.py)."""
    target = _write(tmp_path, "a-file", "x")
    status, _, err = _run(["report", str(short), "-o", str(target)], capsys)
    assert (status, err.count("\n")) == (2, 1)


@pytest.mark.parametrize("argv", [[], ["frobnicate"], ["certify"], ["simulate", "--bogus"]])
def test_usage_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """Row 2 for usage: no or an unknown subcommand, a missing argument, an unknown option."""
    status, out, err = _run(argv, capsys)
    assert (status, out, err.count("\n")) == (2, "", 1)


# --- 3: internal errors ---------------------------------------------------------------

INTERNAL = [
    (["certify", "{spec}", "--no-audit"], cmod, "certify"),
    (["simulate", "{spec}"], None, "slidecert.sim.simulate"),
    (["search", "{spec}"], api, "search"),
    (["audit", "--only", "(22)"], None, "slidecert.proofs.audit"),
    (["report", "{spec}", "-o", "{out}"], None, "slidecert.reports.build_report"),
]


def _break(monkeypatch: pytest.MonkeyPatch, owner: object, name: str) -> None:
    if owner is None:
        monkeypatch.setattr(name, _boom)
    else:
        monkeypatch.setattr(owner, name, _boom)


@pytest.mark.parametrize(("argv", "owner", "name"), INTERNAL)
def test_internal_error_3_one_line(argv: list[str], owner: object, name: str, short: Path,
                                   tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    """Row 3: a bug in a library call is exit 3 and one stderr line, no traceback."""
    _break(monkeypatch, owner, name)
    args = [a.format(spec=short, out=tmp_path / "out") for a in argv]
    status, out, err = _run(args, capsys)
    assert status == 3
    assert err == ("slidecert: internal error: RuntimeError: simulated bug second line of the "
                   "message (run with --debug for the traceback)\n")
    assert "Traceback" not in out + err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("where", ["before", "after"])
def test_internal_error_3_debug_traceback(where: str, short: Path,
                                          monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """Row 3 with --debug (before or after the subcommand): the traceback, then the line."""
    _break(monkeypatch, cmod, "certify")
    argv = (["--debug", "certify", str(short), "--no-audit"] if where == "before" else
            ["certify", str(short), "--no-audit", "--debug"])
    status, _, err = _run(argv, capsys)
    assert status == 3
    assert err.startswith("Traceback (most recent call last):")
    assert "in _boom" in err
    assert err.endswith("slidecert: internal error: RuntimeError: simulated bug second line "
                        "of the message\n")


def test_debug_changes_nothing_without_an_error(short: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """--debug is only about internal errors: the same status and output otherwise."""
    plain = _run(["certify", str(short), "--no-audit"], capsys)
    debug = _run(["--debug", "certify", str(short), "--no-audit"], capsys)
    assert plain == debug


def test_simulate_2_no_true_plant(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`plants = []` is bad input: simulate would run nothing and exit 0 (found by the fuzz
    test); leaving the key out simulates the nominal plant."""
    head = SHORT.partition("[[plants]]")[0]
    path = _write(tmp_path, "empty.toml",
                  "plants = []\n" + head + "[simulation]\nsteady_revs = 1\n")
    status, _, err = _run(["simulate", str(path)], capsys)
    assert (status, err.count("\n")) == (2, 1)
    assert "plants: an empty array" in err
