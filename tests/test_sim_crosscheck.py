"""Cross-check of certificate bounds against runs, and the simulate command around it."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.chain.certificate import certify
from slidecert.cli import main
from slidecert.jsonout import dumps
from slidecert.sim import CheckStatus, Eta, EtaMode, crosscheck, observed_mu, run
from slidecert.sim import simulate as sim_simulate
from slidecert.spec import Spec, load
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


@pytest.fixture(scope="module")
def certified_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Section 4 with mu = 5e-9, below the largest mu the design passes with (9.6e-9 by certify)."""
    text = EXAMPLE.read_text().replace("norm = 2 ", "norm = 2\nmu = 0.000000005 ", 1)
    path = tmp_path_factory.mktemp("spec") / "certified.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def spec(certified_spec: Path) -> Spec:
    return load(certified_spec)


def test_observed_mu_of_injected_eta(spec: Spec) -> None:
    """On the nominal plant η is exactly the injected one: observed μ <= μ, = μ if adversarial."""
    mu = 1e-6
    for mode in (EtaMode.RANDOM, EtaMode.ADVERSARIAL):
        tr = run(spec, "nominal", Law.ROBUST, eta=Eta(mode=mode, mu=mu, seed=2))
        got, _ = observed_mu(tr, spec.plant)
        assert got <= mu * (1 + 1e-9)
        if mode is EtaMode.ADVERSARIAL:
            assert got == pytest.approx(mu, rel=1e-6)


def test_certified_bounds_hold_under_adversarial_eta(spec: Spec) -> None:
    """Certified design, nominal plant, adversarial η at the certified μ: every claimed bound holds."""
    cert = certify(spec)
    assert cert.conditions_hold is True  # the chain claims its bounds
    tr = run(spec, "nominal", Law.ROBUST,
             eta=Eta(mode=EtaMode.ADVERSARIAL, mu=float(cert.mu)))
    checks = crosscheck(tr, cert, spec.plant)
    claimed = [c for c in checks if c.claimed]
    assert {c.ref for c in claimed} >= {"(21)", "(30)", "(36)", "(46)", "(57)", "(58)"}
    assert all(c.status is CheckStatus.HOLDS for c in claimed)


def test_bounds_are_recomputed_from_the_trace(spec: Spec) -> None:
    """The (21) and (58) ratios equal max |η2|/(ν2 μ m) and max steady |s|/Φ from the trace."""
    cert = certify(spec)
    tr = run(spec, "parameter (63)", Law.ROBUST)
    checks = {c.ref: c for c in crosscheck(tr, cert, spec.plant)}
    m = tr.m[1:]
    r21 = np.max(np.abs(tr.eta_2[1:]) / (float(cert.nu_2) * float(cert.mu) * m))
    assert checks["(21)"].worst_ratio == pytest.approx(r21, rel=1e-12)
    r58 = np.max(np.abs(tr.s[tr.steady_start:])) / float(cert.Phi)
    assert checks["(58)"].worst_ratio == pytest.approx(r58, rel=1e-12)
    # A2 fails for this plant at the certified mu, so nothing is claimed on it
    assert checks["A2"].status is CheckStatus.VIOLATED
    assert not any(c.claimed for c in checks.values())


def test_unclaimed_when_not_certified() -> None:
    """The paper's own design is refuted by its certificate: no bound counts as claimed."""
    spec = load(EXAMPLE)
    res = sim_simulate(spec, plant="nominal")
    assert res.certificate_verdict != "certified"
    assert res.checks
    assert not any(c.claimed for c in res.checks)


def test_violated_claim_exits_1_loudly(certified_spec: Path, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    """A certificate whose steady band is wrong (doctored here) is contradicted: exit 1, on stderr."""
    import slidecert.analysis.chain.certificate as cmod

    real = cmod.certify

    def doctored(spec: Spec, **kw: object) -> object:
        cert = real(spec)
        return dataclasses.replace(cert, steady_band=Fraction(1, 10**30))

    monkeypatch.setattr(cmod, "certify", doctored)
    status = main(["simulate", str(certified_spec), "--plant", "nominal", "--eta", "adversarial",
                   "--controller", "robust"])
    err = capsys.readouterr().err
    assert status == 1
    assert "VIOLATED: (57)" in err


def test_certified_run_exits_0(certified_spec: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The certified spec's nominal runs with adversarial η contradict nothing: exit 0."""
    status = main(["simulate", str(certified_spec), "--plant", "nominal", "--eta", "adversarial"])
    out = capsys.readouterr().out
    assert status == 0
    assert "no claimed bound is violated" in out


def test_cli_json_equals_api_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`simulate --json` prints exactly the JSON of simulate(spec); traces go to CSV files."""
    status = main(["simulate", str(EXAMPLE), "--json", "--trace-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 0
    api = json.loads(dumps(sim_simulate(load(EXAMPLE))))
    assert json.loads(out) == api
    assert len(api["runs"]) == 6
    assert set(api["runs"][0]) == {"plant", "controller", "rms_error", "peak_error", "peak_u",
                                   "max_abs_s_steady", "inside_boundary_layer", "diverged",
                                   "diverged_at", "spectral_radius", "expect_diverge",
                                   "peak_error_run", "peak_abs_s_run"}  # whole run (#15)
    # order (64) diverges under (24), as the paper's Fig. 7 shows; the spec marks it expected
    assert api["diverged_unexpectedly"] == []
    assert [(r["plant"], r["controller"]) for r in api["runs"] if r["diverged"]] == [
        ("order (64)", "ptc")]
    files = sorted(p.name for p in tmp_path.iterdir())
    assert len(files) == 6
    first = (tmp_path / files[0]).read_text().splitlines()
    assert first[0] == "k,y_m,y,u,s,e,m,eta_2"
    assert len(first) == 1 + 2500


@pytest.mark.parametrize(("argv", "field"), [
    (["--plant", "nope"], "plant"),
    (["--monte-carlo", "-3"], "--monte-carlo"),
    (["--eta", "random"], "uncertainty.mu"),
    (["--monte-carlo", "5"], "families"),
])
def test_bad_input_exits_2(argv: list[str], field: str, tmp_path: Path,
                           capsys: pytest.CaptureFixture[str]) -> None:
    """Bad input is one stderr line naming the field, exit 2."""
    no_families = tmp_path / "spec.toml"  # the example without any [[families]] table
    no_families.write_text(EXAMPLE.read_text().split("[[families]]")[0])
    status = main(["simulate", str(no_families), *argv])
    err = capsys.readouterr().err
    assert status == 2
    assert field in err
    assert err.count("\n") == 1
