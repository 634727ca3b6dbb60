"""Issue 15 part 2: input disturbance |w| <= W and output noise |n| <= N in the LMI
certificate and the simulator, and the certified |u| bound.

Properties: the certified |y - y_m|, true |s| and |u| are >= every simulated run (every
signal of :mod:`slidecert.sim.disturbance`, on the paper's plants and the DC motor, both
laws); the bounds grow with W and N; W = N = 0 gives the bounds without the table
exactly; a |u| bound without its sup |u°| term is caught by a run; bad [disturbance]
values name their field.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.analysis.lmi.exogenous import u0_sup, v_extra_box, v_extra_lft, v_extra_points
from slidecert.analysis.lmi.reference_bound import reference_enclosure
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import Disturbance
from slidecert.errors import SpecError
from slidecert.sim.crosscheck import CheckStatus, lmi_crosscheck
from slidecert.sim.disturbance import DisturbanceMode, Exogenous
from slidecert.sim.run import run
from slidecert.sim.simulate import simulate
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Verdict

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CHO = (EXAMPLES / "cho_noncircular.toml").read_text().split("[[families]]")[0]
MOTOR = (EXAMPLES / "dc_motor.toml").read_text().split("[[families]]")[0]


def _with(text: str, W: float | None, N: float | None) -> Spec:
    if W is None and N is None:
        return loads(text)
    return loads(text + f"\n[disturbance]\nW = {W}\nN = {N}\n")


def _cert(spec: Spec, law: str) -> LmiCertificate:
    return certify_lmi(spec, controller=law, include_families=False, executor="serial",
                       time_limit=300)


CASES = {  # (spec text, law, W, N); the noise makes (28) on the paper's (63), (64) need the
    # reaching certificate, which W > 0 refuses (Σ C_t w): N alone exercises it, W alone
    # the ellipsoid (the plant input's unit makes W = 1 small beside V̄ there)
    "cho-ptc": (CHO, "ptc", 0.01, 0.05),
    "cho-robust-N": (CHO, "robust", 0.0, 0.05),
    "cho-robust-W": (CHO, "robust", 1.0, 0.0),
    "motor-ptc": (MOTOR, "ptc", 0.001, 0.05),
    "motor-robust": (MOTOR, "robust", 0.001, 0.05),
}


@pytest.fixture(scope="module")
def certified() -> dict[str, tuple[Spec, LmiCertificate]]:
    out = {}
    for key, (text, law, W, N) in CASES.items():
        spec = _with(text, W, N)
        out[key] = (spec, _cert(spec, law))
    return out


@pytest.mark.parametrize("key", list(CASES))
def test_certified_bounds_hold_for_every_signal(certified, key: str) -> None:  # type: ignore[no-untyped-def]
    """Every certified set's |e|, true |s| and |u| bounds hold on runs with each signal
    (random with three seeds, worst, feedback, constant, alternating, none)."""
    spec, cert = certified[key]
    _, law, W, N = CASES[key]
    done = 0
    for res in cert.sets:
        if res.verdict is not Verdict.CERTIFIED:
            continue
        assert res.u_bound is not None
        for mode in DisturbanceMode:
            for seed in (0, 1, 2) if mode is DisturbanceMode.RANDOM else (0,):
                tr = run(spec, res.name, law, exogenous=Exogenous(mode=mode, W=W, N=N, seed=seed))
                assert not tr.diverged
                checks = lmi_crosscheck(tr, res, spec.design.D1)
                assert len(checks) == 3
                bad = [c for c in checks if c.status is CheckStatus.VIOLATED]
                assert not bad, (res.name, mode, bad)
                done += 1
    assert done >= 7  # at least the nominal plant was certified


def test_cho_with_input_disturbance_refuses_reaching_with_a_reason() -> None:
    """(28) on the paper's (63) with W > 0 and noise (no invariant ellipsoid): the reaching
    certificate does not apply (an integrator: Σ C_t w unbounded), the set is
    inconclusive and says why - not certified."""
    cert = _cert(_with(CHO, 0.01, 0.05), "robust")
    res = next(s for s in cert.sets if s.name == "parameter (63)")
    assert res.verdict is Verdict.INCONCLUSIVE
    assert any("C_t w" in note for note in res.notes), res.notes


@pytest.mark.parametrize("text", [CHO, MOTOR], ids=["cho", "motor"])
def test_zero_disturbance_gives_todays_bounds_exactly(text: str) -> None:
    """W = N = 0 in the table: the same V̄, |e|, |s| (and |u|) as without the table."""
    for law in ("ptc", "robust"):
        a, b = _cert(_with(text, None, None), law), _cert(_with(text, 0, 0), law)
        for x, y in zip(a.sets, b.sets, strict=True):
            assert (x.verdict, x.V_bar, x.tracking_error, x.s_ultimate, x.u_bound) == \
                   (y.verdict, y.V_bar, y.tracking_error, y.s_ultimate, y.u_bound)
        assert a.bounds == b.bounds


def test_bounds_grow_with_W_and_with_N() -> None:
    """The nominal DC motor under (24): V̄ and the |e| bound grow with W and with N."""
    text = MOTOR

    def nominal(W: float, N: float):  # type: ignore[no-untyped-def]
        return _cert(_with(text, W, N), "ptc").sets[0]

    base, more_w, more_n = nominal(0.001, 0.01), nominal(0.004, 0.01), nominal(0.001, 0.04)
    for big in (more_w, more_n):
        assert big.V_bar > base.V_bar
        assert big.tracking_error > base.tracking_error
        assert big.s_ultimate > base.s_ultimate


def test_u_bound_without_the_ideal_input_is_caught_by_a_run() -> None:
    """The |u| bound is sup|u°| + sqrt(Q_pp): it holds on the runs; the broken bound
    without sup|u°| (|ũ| alone) is exceeded by a run of the paper's order (64) under (28)."""
    spec = _with(CHO, None, None)
    cert = _cert(spec, "robust")
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
    u0 = u0_sup(reference_enclosure(spec.plant, y_m, spec.design))
    caught = 0
    for res in cert.sets:
        assert res.u_bound is not None
        peak = float(np.max(np.abs(run(spec, res.name, "robust").u)))
        assert peak <= float(res.u_bound)
        broken = res.u_bound - u0
        caught += peak > float(broken)
    assert caught >= 1


def test_u0_sup_encloses_the_float_ideal_input() -> None:
    """sup|u°| (proved) >= the simulated |u| of the nominal plant without disturbance
    (where u = u°), and within 1e-9 of it."""
    spec = _with(MOTOR, None, None)
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
    u0 = u0_sup(reference_enclosure(spec.plant, y_m, spec.design))
    peak = float(np.max(np.abs(run(spec, "nominal", "ptc").u)))
    assert peak <= float(u0) <= peak * (1 + 1e-9)


def test_v_extra_is_the_sup_over_the_set() -> None:
    """W Σ|c| + N (1 + Σ|a|): exact on a point, the box's corners bound its points, the
    vertices' max bounds the hull, and the LFT form covers its corners."""
    d = Disturbance(W=Fraction(1, 10), N=Fraction(1, 100))
    theta = [Fraction(-3, 2), Fraction(1, 2), Fraction(2), Fraction(-1)]
    point = tuple((t, t) for t in theta)
    assert v_extra_box(point, 2, d) == Fraction(1, 10) * 3 + Fraction(1, 100) * 3
    box = tuple((t - Fraction(1, 4), t + Fraction(1, 4)) for t in theta)
    rng = np.random.default_rng(0)
    for _ in range(50):
        th = [Fraction(lo) + (hi - lo) * Fraction(float(rng.uniform())) for lo, hi in box]
        assert v_extra_points([th], 2, d) <= v_extra_box(box, 2, d)
    f = [Fraction(1, 4), Fraction(0), Fraction(-1, 4), Fraction(1, 8)]
    lft = v_extra_lft([theta], [f], 2, d)
    for eps in (-1, 1):
        corner = [t + eps * fi for t, fi in zip(theta, f, strict=True)]
        assert v_extra_points([corner], 2, d) <= lft
    assert v_extra_box(box, 2, Disturbance()) == 0


@pytest.mark.parametrize(("table", "field"), [
    ("W = -0.1", "disturbance.W"),
    ('N = "0.1"', "disturbance.N"),
    ("W = 0.1\nnoise = 0.2", "disturbance.noise"),
    ("N = nan", "disturbance.N"),
])
def test_spec_errors_name_the_field(table: str, field: str) -> None:
    with pytest.raises(SpecError) as info:
        loads(CHO + f"\n[disturbance]\n{table}\n")
    assert info.value.field == field


def test_spec_default_is_no_disturbance() -> None:
    assert loads(CHO).disturbance == Disturbance()
    assert not loads(CHO + "\n[disturbance]\n").disturbance.active
    d = loads(CHO + "\n[disturbance]\nW = 0.5\n").disturbance
    assert (d.W, d.N, d.active) == (Fraction(1, 2), 0, True)


def test_simulate_default_mode_and_none() -> None:
    """simulate() runs with random signals when the spec bounds them, none otherwise;
    "none" gives the undisturbed runs exactly; a bad mode names the field."""
    spec = _with(MOTOR, 0.001, 0.05)
    quiet = simulate(_with(MOTOR, None, None), crosscheck=False, controller="ptc")
    noisy = simulate(spec, crosscheck=False, controller="ptc")
    off = simulate(spec, crosscheck=False, controller="ptc", disturbance="none")
    assert quiet.disturbance is DisturbanceMode.NONE
    assert noisy.disturbance is DisturbanceMode.RANDOM
    assert off.runs[0].peak_u == quiet.runs[0].peak_u
    assert noisy.runs[0].peak_u != quiet.runs[0].peak_u
    with pytest.raises(SpecError) as info:
        simulate(spec, crosscheck=False, disturbance="loud")
    assert info.value.field == "disturbance"


def test_worst_signal_reaches_the_l1_norm_on_the_linear_loop() -> None:
    """Under (24) the loop is linear: on the nominal plant (the reference's own error is
    0) the worst signal's |e(T-1)| is W ||h_w||_1 + N ||h_n||_1, and no random run beats it
    at that step (a check of the worst-case construction itself)."""
    spec = _with(MOTOR, 0.001, 0.05)
    worst = run(spec, "nominal", "ptc", exogenous=Exogenous(mode=DisturbanceMode.WORST,
                                                              W=0.001, N=0.05))
    end = abs(float(worst.e[-1]))
    for seed in range(5):
        tr = run(spec, "nominal", "ptc", exogenous=Exogenous(mode=DisturbanceMode.RANDOM,
                                                               W=0.001, N=0.05, seed=seed))
        assert abs(float(tr.e[-1])) <= end * (1 + 1e-9)


FAMILIES = {"motor": ("dc_motor.toml", 0.001, 0.01), "cho": ("cho_noncircular.toml", 0.01, 0.01)}


@pytest.mark.slow  # a family certificate (4-10 s) and 300 members per case
@pytest.mark.parametrize("example", list(FAMILIES))
@pytest.mark.parametrize("law", ["ptc", "robust"])
@pytest.mark.parametrize("mode", ["random", "worst"])
def test_family_monte_carlo_within_the_certified_bounds(example: str, law: str, mode: str) -> None:
    """The DC-motor family (W = 0.001, N = 0.01) and the paper's (W = N = 0.01): certified;
    300 members with random (and, for ``worst``, the sign-feedback) signals never exceed
    the family's |e|, true |s| and |u| bounds over the whole run."""
    name, W, N = FAMILIES[example]
    spec = loads((EXAMPLES / name).read_text() + f"\n[disturbance]\nW = {W}\nN = {N}\n")
    cert = certify_lmi(spec, controller=law, include_plants=False, executor="serial",
                       time_limit=300, refine=0, max_boxes=8)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert res.u_bound is not None
    sim = simulate(spec, controller=law, monte_carlo=300, seed=5, crosscheck=False,
                   executor="serial", disturbance=mode)
    assert sim.monte_carlo is not None
    (mc,) = sim.monte_carlo.by_controller
    assert mc.diverged == 0
    assert mc.worst_peak_error_run <= float(res.tracking_error)
    assert mc.worst_abs_s_run <= float(res.s_ultimate)
    assert mc.worst_peak_u <= float(res.u_bound)


def test_lmi_checks_flag_a_shrunken_bound(certified) -> None:  # type: ignore[no-untyped-def]
    """lmi_crosscheck and lmi_checks hold for the certificate and say VIOLATED for the same
    certificate with each bound shrunk below what a run shows (the checker can fail)."""
    import dataclasses

    from slidecert.sim import lmi_checks

    spec, cert = certified["motor-ptc"]
    res = next(s for s in cert.sets if s.name == "nominal")
    sim = simulate(spec, controller="ptc", crosscheck=False, disturbance="worst")
    good = lmi_checks(sim, {cert.controller: cert})
    assert len(good) == 3
    assert all(c.status is CheckStatus.HOLDS for c in good)
    r = sim.runs[0]
    for attr, obs in (("tracking_error", r.peak_error_run), ("s_ultimate", r.peak_abs_s_run),
                      ("u_bound", r.peak_u)):
        small = dataclasses.replace(res, **{attr: Fraction(obs) / 2})
        broken = dataclasses.replace(cert, sets=(small,))
        assert sum(c.status is CheckStatus.VIOLATED for c in lmi_checks(sim, {cert.controller: broken})) == 1
        tr = r.trace
        assert tr is not None
        assert sum(c.status is CheckStatus.VIOLATED
                   for c in lmi_crosscheck(tr, small, spec.design.D1)) == 1


def test_cli_lmi_crosscheck(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """``simulate --disturbance worst --lmi-crosscheck``: exit 0, the LMI lines printed."""
    from slidecert.cli import main

    p = tmp_path / "motor.toml"
    p.write_text(MOTOR + "\n[disturbance]\nW = 0.001\nN = 0.05\n")
    rc = main(["simulate", str(p), "--controller", "ptc", "--disturbance", "worst",
               "--lmi-crosscheck", "--no-crosscheck"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "disturbance: worst" in out
    assert "LMI |u|" in out


def test_u_direction_ellipsoid_never_loosens_the_u_bound(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The second (min Q_pp) ellipsoid of box.U_DIRECTION only tightens |u|; |e| and |s|
    come from the first and do not change."""
    from slidecert.analysis.lmi import box

    spec = _with(MOTOR, 0.001, 0.05)
    with_u = _cert(spec, "ptc").sets[0]
    monkeypatch.setattr(box, "U_DIRECTION", False)
    without = _cert(spec, "ptc").sets[0]
    assert with_u.u_bound is not None
    assert without.u_bound is not None
    assert with_u.u_bound <= without.u_bound
    assert (with_u.tracking_error, with_u.s_ultimate) == (without.tracking_error, without.s_ultimate)


def test_spec_build_takes_the_disturbance() -> None:
    """Spec.build(disturbance=...) is validated as the TOML table is."""
    import tomllib
    from decimal import Decimal

    data = tomllib.loads(CHO, parse_float=Decimal)
    sections = {k: data[k] for k in ("plant", "design", "uncertainty", "reference")}
    spec = Spec.build(**sections, disturbance={"W": 0.5, "N": 0.25})
    assert (spec.disturbance.W, spec.disturbance.N) == (Fraction(1, 2), Fraction(1, 4))
    with pytest.raises(SpecError) as info:
        Spec.build(**sections, disturbance={"W": -1})
    assert info.value.field == "disturbance.W"


@given(seed=st.integers(0, 2**31), scale_w=st.floats(0, 1), scale_n=st.floats(0, 1),
       mode=st.sampled_from(list(DisturbanceMode)))
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_any_signal_within_the_bounds_stays_within_the_certificate(
        certified, seed: int, scale_w: float, scale_n: float, mode: DisturbanceMode) -> None:  # type: ignore[no-untyped-def]
    """Signals of any mode, seed and amplitude up to the spec's W, N keep the DC motor's
    certified (24) and (28) bounds (the certificate holds for every |w| <= W, |n| <= N)."""
    for key in ("motor-ptc", "motor-robust"):
        spec, cert = certified[key]
        _, law, W, N = CASES[key]
        res = cert.sets[0]
        exo = Exogenous(mode=mode, W=W * scale_w, N=N * scale_n, seed=seed)
        checks = lmi_crosscheck(run(spec, res.name, law, exogenous=exo), res, spec.design.D1)
        assert all(c.status is CheckStatus.HOLDS for c in checks), checks
