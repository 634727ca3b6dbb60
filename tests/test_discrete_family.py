"""The LMI certificate of discrete-coefficient families, cross-checked by simulation.

The families are built around the ZOH of the paper's nominal plant (60) at Ts = 0.4 ms
(:func:`slidecert.analysis.model.zoh.zoh`, 60 digits), each coefficient's interval
rounded outward to 4 significant digits, so every golden interval comes from the ZOH and
not from the certificate under test.  Properties pinned: certified bounds are never
exceeded by simulated members (drawn uniformly in the θ box, run as ARX models); a
refuting member's instability is re-proved by an exact Jury test and shows in
simulation; a point box takes the same verdict and bounds as the same plant given as a
``[[plants]]`` discrete model (an independent path of the certificate).
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert import cli
from slidecert.analysis.lmi.box import vertices
from slidecert.analysis.lmi.certificate import LmiCertificate, certify_lmi
from slidecert.analysis.lmi.lure import characteristic_polynomial, lure_loop, rho_lower_bound
from slidecert.analysis.lmi.margin import family_margin, scaled_spec
from slidecert.analysis.lmi.multiplier import VERTEX_LIMIT
from slidecert.analysis.lmi.theta_family import CORNER_CHECKS, theta_cover, theta_points
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import DiscreteFamily, Spec
from slidecert.analysis.model.zoh import zoh
from slidecert.analysis.plant_sets.theta_box import theta_box
from slidecert.jsonout import dumps
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import TruePlantARX, controller_coefficients, spectral_radius
from slidecert.sim.families import draw_members, uniform_theta
from slidecert.sim.run import run
from slidecert.sim.simulate import simulate
from slidecert.spec import loads
from slidecert.vocabulary import Law, SetKind, Verdict

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
HEAD = EXAMPLE.read_text(encoding="utf-8").split("[[plants]]")[0]

# the paper's nominal plant (60) and its ZOH at Ts = 0.4 ms (the example's [plant])
_TF = zoh([Fraction(160)], [Fraction(2, 1000), Fraction(1), Fraction(0)], Fraction(4, 10000))
A_ZOH, B_ZOH = _TF.A, _TF.B
assert _TF.d == 1
assert len(A_ZOH) == 3
assert len(B_ZOH) == 2


def _outward(x: Fraction, share: Fraction, digits: int = 4) -> str:
    """[lo, hi] ⊇ x (1 ± share), the ends rounded outward to ``digits`` significant digits."""
    lo, hi = sorted((x * (1 - share), x * (1 + share)))
    q = Fraction(10) ** (math.floor(math.log10(abs(x))) - digits + 1)
    return f"[{float(math.floor(lo / q) * q)!r}, {float(math.ceil(hi / q) * q)!r}]"


def _family(name: str, share_a: Fraction | None, share_b: Fraction, samples: int = 100) -> str:
    """A discrete family around the ZOH; share_a None: A fixed at the ZOH's e = 1 - a_2
    rounded to 10 digits, a_1 = -(1 + e), a_2 = e, so that A(1) = 0 exactly (an integrator)."""
    if share_a is None:
        e = Fraction(round(A_ZOH[2] * 10**10), 10**10)
        A = f"[1.0, {float(-(1 + e))!r}, {float(e)!r}]"
        assert Fraction(repr(float(-(1 + e)))) + Fraction(repr(float(e))) == -1
    else:
        A = f"[1.0, {_outward(A_ZOH[1], share_a)}, {_outward(A_ZOH[2], share_a)}]"
    B = f"[{_outward(B_ZOH[0], share_b)}, {_outward(B_ZOH[1], share_b)}]"
    return f'[[families]]\nname = "{name}"\nsamples = {samples}\nA = {A}\nB = {B}\nd = 1\n'


NOMINAL = '[[plants]]\nname = "nominal"\n\n'
B2 = "A fixed, b +-2 %"  # an integrator family (A(1) = 0 forced)
ALL02 = "a, b +-0.2 %"  # A(1) free: no integrator
GOOD = HEAD + NOMINAL + _family(B2, None, Fraction(2, 100)) + _family(ALL02, Fraction(2, 1000),
                                                                        Fraction(2, 1000))
UNSTABLE = HEAD + NOMINAL + _family("a, b +-10 %", Fraction(1, 10), Fraction(1, 10))
ALL2 = HEAD + NOMINAL + _family("a, b +-2 %", Fraction(2, 100), Fraction(2, 100))


@pytest.fixture(scope="module")
def good() -> Spec:
    return loads(GOOD)


@pytest.fixture(scope="module")
def certs(good: Spec) -> dict[Law, LmiCertificate]:
    return {law: certify_lmi(good, controller=law, include_plants=False, max_boxes=8,
                             executor="serial", time_limit=300) for law in Law}


def _set(cert: LmiCertificate, name: str):  # type: ignore[no-untyped-def]
    return next(s for s in cert.sets if s.name == name)


def _simulate_members(spec: Spec, law: Law, count: int, seed: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """|e| and |s| peaks over every step of the run from rest, per member, and the family
    index and divergence step of each member."""
    draw = draw_members(spec.families, count, 0.0, seed=seed)
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, law, y_m, sigma=float(spec.uncertainty.sigma),
                      y_bound=1e9, steady_start=0, record=True)
    e = np.max(np.abs(batch.rec[0] - y_m[None, :T]), axis=1)
    s = np.max(np.abs(batch.rec[2]), axis=1)
    return e, s, draw.family, batch.diverged_at


def test_the_families_are_read_as_discrete_boxes(good: Spec) -> None:
    """Both families are discrete; the first forces A(1) = 0 (integrator), the second does not."""
    f1, f2 = good.families
    assert isinstance(f1, DiscreteFamily)
    assert isinstance(f2, DiscreteFamily)
    assert theta_box(f1).integrator
    assert not theta_box(f2).integrator
    # the ZOH's coefficients lie in the intervals (f1's A is the ZOH's rounded, within 1e-10)
    assert all(lo <= x <= hi for (lo, hi), x in zip(f2.A + f2.B, A_ZOH + B_ZOH, strict=True))
    assert all(lo <= x <= hi for (lo, hi), x in zip(f1.B, B_ZOH, strict=True))
    assert all(abs(lo - x) <= Fraction(1, 10**10) for (lo, _), x in zip(f1.A, A_ZOH, strict=True))


@pytest.mark.parametrize("law", list(Law))
def test_certified_under_both_laws(certs: dict[Law, LmiCertificate], law: Law) -> None:
    """Each family is certified (kind family), every box re-checked exactly, with finite bounds."""
    cert = certs[law]
    assert cert.verdict is Verdict.CERTIFIED, [s.notes for s in cert.sets]
    for name in (B2, ALL02):
        s = _set(cert, name)
        assert s.kind is SetKind.FAMILY
        assert s.verdict is Verdict.CERTIFIED
        assert s.tracking_error is not None
        assert s.s_ultimate is not None
        assert s.V_bar is not None
        assert s.counterexample is None
    assert cert.exact_rechecked >= cert.boxes["certified"]
    assert cert.exact_failed == 0


@pytest.mark.parametrize("law", list(Law))
def test_monte_carlo_members_never_exceed_the_certified_bounds(
        good: Spec, certs: dict[Law, LmiCertificate], law: Law) -> None:
    """300 members drawn uniformly in the θ boxes, run from rest: none diverges, and every
    step's |y - y_m| and |s| stay within their family's certified bounds."""
    e, s, fam, diverged_at = _simulate_members(good, law, 300, seed=3)
    assert np.all(diverged_at < 0)
    for i, f in enumerate(good.families):
        res = _set(certs[law], f.name)
        mine = fam == i
        assert mine.sum() > 100
        assert float(np.max(e[mine])) <= float(res.tracking_error)
        assert float(np.max(s[mine])) <= float(res.s_ultimate)
        # not vacuous: measured 1.2-13.5x (2000 members; (24) on the fixed-A family is the
        # loosest, its members' |e| being tiny); 40x leaves room for a smaller draw
        assert float(res.tracking_error) <= 40 * float(np.max(e[mine]))


@pytest.mark.parametrize("law", list(Law))
def test_the_cross_check_flags_a_bound_certified_for_another_set(
        good: Spec, certs: dict[Law, LmiCertificate], law: Law) -> None:
    """The broken variant: the free-A family's members exceed the bound certified for the
    fixed-A family (a bound that does not cover them), so the comparison can fail."""
    e, _, fam, _ = _simulate_members(good, law, 60, seed=4)
    assert float(np.max(e[fam == 1])) > float(_set(certs[law], B2).tracking_error)


def test_simulate_lists_the_discrete_family(good: Spec) -> None:
    """simulate's Monte-Carlo draws from both families, names them, and reports the worst
    member's A and B (A monic, in the family's box); no member diverges."""
    res = simulate(good, monte_carlo=40, seed=1, controller="ptc", crosscheck=False,
                   executor="serial")
    mc = res.monte_carlo
    assert mc is not None
    assert mc.families == (B2, ALL02)
    assert sum(mc.members_per_family) == 40
    (summary,) = mc.by_controller
    assert summary.diverged == 0
    assert summary.diverged_unexpectedly == 0
    assert summary.worst_member_A is not None
    assert summary.worst_member_B is not None
    assert summary.worst_member_num is None
    assert summary.worst_member_A[0] == 1.0
    fams = [f for f in good.families if isinstance(f, DiscreteFamily)]
    assert any(all(float(lo) <= x <= float(hi) for (lo, hi), x in
                   zip(f.A + f.B, summary.worst_member_A + summary.worst_member_B, strict=True))
               for f in fams)


def test_uniform_theta_stays_in_the_box_and_fills_it(good: Spec) -> None:
    """Drawn θ lie in the θ box (fixed coordinates exact) and reach near both ends of each interval."""
    fam = good.families[1]
    assert isinstance(fam, DiscreteFamily)
    tb = theta_box(fam)
    a, c = uniform_theta(fam, 2000, np.random.default_rng(0))
    theta = np.hstack((a, c))
    for j, (lo, hi) in enumerate(tb.box):
        assert float(lo) <= theta[:, j].min()
        assert theta[:, j].max() <= float(hi)
        if lo != hi:
            width = float(hi - lo)
            assert theta[:, j].min() < float(lo) + 0.01 * width
            assert theta[:, j].max() > float(hi) - 0.01 * width


@pytest.fixture(scope="module")
def refuted() -> tuple[Spec, dict[Law, LmiCertificate]]:
    spec = loads(UNSTABLE)
    return spec, {law: certify_lmi(spec, controller=law, include_plants=False, max_boxes=4,
                                   executor="serial", time_limit=300) for law in Law}


@pytest.mark.parametrize("law", list(Law))
def test_a_family_with_an_unstable_member_is_refuted(
        refuted: tuple[Spec, dict[Law, LmiCertificate]], law: Law) -> None:
    """+-10 % holds a member whose loop is unstable: refuted, with that member (a point of
    the θ box) as counterexample, its spectral radius > 1 re-proved by an exact Jury test."""
    spec, certs = refuted
    cert = certs[law]
    assert cert.verdict is Verdict.REFUTED
    (res,) = cert.sets
    ce = res.counterexample
    assert res.kind is SetKind.FAMILY
    assert ce is not None
    assert ce.num is None
    fam = spec.families[0]
    assert isinstance(fam, DiscreteFamily)
    tb = theta_box(fam)
    assert all(lo <= t <= hi for (lo, hi), t in zip(tb.box, ce.theta, strict=True))
    assert ce.rho_lower_bound > 1
    loop = lure_loop(spec.plant, spec.design, law, tb.na, tb.L)
    p = characteristic_polynomial(loop, list(ce.theta))
    assert rho_lower_bound(p, ce.rho_lower_bound)  # re-proved here, exactly
    # the simulator's own closed loop (floats, another code path) agrees
    true = TruePlantARX(a=np.array([float(x) for x in ce.theta[:tb.na]]),
                        c=np.array([float(x) for x in ce.theta[tb.na:]]))
    rho = spectral_radius(controller_coefficients(spec.plant, spec.design), true, law)
    assert rho == pytest.approx(ce.spectral_radius, rel=1e-9)
    assert rho >= float(ce.rho_lower_bound)
    # the broken variant: past the spectral radius the same Jury test says no
    assert not rho_lower_bound(p, Fraction(rho) * Fraction(101, 100))


@pytest.mark.parametrize("law", list(Law))
def test_the_counterexample_diverges_in_simulation(
        refuted: tuple[Spec, dict[Law, LmiCertificate]], law: Law) -> None:
    """The refuting member, simulated as its own discrete model (1), diverges; the family's
    centre does not (it is not a counterexample)."""
    spec, certs = refuted
    ce = certs[law].counterexample
    assert ce is not None
    fam = spec.families[0]
    assert isinstance(fam, DiscreteFamily)
    na = fam.n
    member = Plant(A=(Fraction(1), *ce.theta[:na]), B=tuple(ce.theta[na + fam.d - 1:]), d=fam.d)
    assert run(spec, member, law).diverged
    cA, cB = fam.centre()
    assert not run(spec, Plant(A=cA, B=cB, d=fam.d), law).diverged


POINT = (HEAD + "[[plants]]\nname = \"integrator plant\"\nA = [1.0, -1.818730753, 0.818730753]\n"
         "B = [0.005994, 0.005607]\nd = 1\n"
         "[[plants]]\nname = \"type-0 plant\"\nA = [1.0, -1.8185, 0.8186]\n"
         "B = [0.005994, 0.005607]\nd = 1\n"
         "[[families]]\nname = \"integrator point\"\nA = [1.0, [-1.818730753, -1.818730753], "
         "0.818730753]\nB = [0.005994, [0.005607, 0.005607]]\nd = 1\n"
         "[[families]]\nname = \"type-0 point\"\nA = [1.0, -1.8185, 0.8186]\n"
         "B = [0.005994, 0.005607]\nd = 1\n")


@pytest.mark.parametrize("law", list(Law))
def test_a_point_box_family_is_the_discrete_plant(law: Law) -> None:
    """A family whose intervals are points gets the verdict, |e| and |s| bounds and V̄ of the
    same coefficients given as a [[plants]] discrete plant (with and without an integrator)."""
    cert = certify_lmi(loads(POINT), controller=law, executor="serial", time_limit=300)
    for plant, family in (("integrator plant", "integrator point"),
                          ("type-0 plant", "type-0 point")):
        p, f = _set(cert, plant), _set(cert, family)
        assert p.kind is SetKind.PLANT
        assert f.kind is SetKind.FAMILY
        assert p.verdict is Verdict.CERTIFIED, p.notes
        assert (f.verdict, f.tracking_error, f.s_ultimate, f.V_bar, dict(f.certified_by)) == \
            (p.verdict, p.tracking_error, p.s_ultimate, p.V_bar, dict(p.certified_by))


def test_margin_runs_on_a_discrete_family(good: Spec) -> None:
    """family_margin bisects a discrete family's scaling: the bracket's certified end is
    certified when re-certified on its own, and its failed end (if any) is not."""
    m = family_margin(good, 1, controller="ptc", r_max=Fraction(4), rel_tol=Fraction(1, 4),
                      max_boxes=2, time_limit=300, executor="serial")
    assert m.family == ALL02
    assert m.r_certified >= 1
    assert m.steps[0].r == 1
    assert m.steps[0].verdict is Verdict.CERTIFIED
    if m.r_failed is not None:
        assert m.r_failed > m.r_certified
        assert next(st for st in m.steps if st.r == m.r_failed).verdict is not Verdict.CERTIFIED
    again = certify_lmi(scaled_spec(good, 1, m.r_certified), controller="ptc",
                        include_plants=False, max_boxes=2, refine=0, executor="serial")
    assert again.verdict is Verdict.CERTIFIED


def test_certify_cli_json_names_the_discrete_family(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """``certify --method lmi --json`` on a spec with a discrete family: exit 0, the set of
    kind family with its bounds (the API's result)."""
    p = tmp_path / "spec.toml"
    p.write_text(HEAD + NOMINAL + _family(B2, None, Fraction(2, 100)), encoding="utf-8")
    status = cli.main(["certify", str(p), "--method", "lmi", "--controller", "ptc", "--json",
                       "--scheduler", "serial", "--max-boxes", "2"])
    out, _ = capsys.readouterr()
    assert status == 0
    import json

    doc = json.loads(out)
    fam = next(s for s in doc["sets"] if s["name"] == B2)
    assert fam["kind"] == "family"
    assert fam["verdict"] == "certified"
    assert fam["tracking_error"] is not None


@pytest.mark.slow  # the +-2 % box on all four coefficients: ~10-30 s under load
def test_two_percent_on_every_coefficient_under_24() -> None:
    """The brief's family (+-2 % on a_1, a_2, b_0, b_1 of the ZOH) is certified under (24),
    and 200 simulated members stay within the (large: the corners' loops reach spectral
    radius 0.997) certified bound."""
    spec = loads(ALL2)
    cert = certify_lmi(spec, controller="ptc", include_plants=False, max_boxes=8, refine=0,
                       executor="serial", time_limit=600)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    e, s, _, diverged_at = _simulate_members(spec, Law.PTC, 200, seed=5)
    assert np.all(diverged_at < 0)
    assert float(np.max(e)) <= float(res.tracking_error)
    assert float(np.max(s)) <= float(res.s_ultimate)


@pytest.mark.slow  # two worker processes on a small discrete family (~20 s)
def test_worker_processes_give_the_serial_result_on_a_theta_box(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The θ boxes' processing runs in worker processes with the serial run's result, byte for byte."""
    spec = loads(HEAD + NOMINAL + _family(ALL02, Fraction(2, 1000), Fraction(2, 1000)))
    serial = certify_lmi(spec, controller="ptc", include_plants=False, max_boxes=3, refine=1,
                         executor="serial")
    parallel = certify_lmi(spec, controller="ptc", include_plants=False, max_boxes=3, refine=1,
                           executor="processes:2")
    assert serial.exact_rechecked >= 3
    assert dumps(parallel) == dumps(serial)


def test_a_box_above_the_vertex_limit_takes_the_multiplier_lmis() -> None:
    """Five free θ coordinates (32 corners > VERTEX_LIMIT): the box is handed to the
    multiplier LMIs as one polytope, certified under (24), and 200 simulated members stay
    within its bounds."""
    five = _family("five", Fraction(2, 1000), Fraction(2, 1000)).replace(
        "]\nd = 1", ", [-0.000001, 0.000001]]\nd = 1")  # b_2 in [-1e-6, 1e-6]
    spec = loads(HEAD + NOMINAL + five)
    fam = spec.families[0]
    assert isinstance(fam, DiscreteFamily)
    tb = theta_box(fam)
    assert tb.free == 5
    assert 2 ** tb.free > VERTEX_LIMIT
    cover = theta_cover(tb.box, tb.na, tb.integrator)
    assert cover is not None
    (poly,) = cover.polytopes
    assert sorted(map(tuple, cover.vertices())) == sorted(map(tuple, vertices(tb.box)))
    assert not poly.generators
    cert = certify_lmi(spec, controller="ptc", include_plants=False, max_boxes=2, refine=0,
                       executor="serial", time_limit=300)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    e, s, _, diverged_at = _simulate_members(spec, Law.PTC, 200, seed=6)
    assert np.all(diverged_at < 0)
    assert float(np.max(e)) <= float(res.tracking_error)
    assert float(np.max(s)) <= float(res.s_ultimate)


def test_small_boxes_keep_the_vertex_lmis_of_one_plant() -> None:
    """At most VERTEX_LIMIT corners (a point box included): no polytope, the vertex LMIs of
    the box itself, the path of one exact discrete plant."""
    point = ((Fraction(1), Fraction(1)), (Fraction(2), Fraction(2)))
    assert theta_cover(point, 1, False) is None
    four = tuple((Fraction(i), Fraction(i + 1)) for i in range(4))
    assert theta_cover(four, 2, False) is None


@pytest.mark.parametrize("free", [0, 1, 3, 8, 9, 12])
def test_refutation_points_are_members(free: int) -> None:
    """The points checked for an unstable member lie in the box and include its centre:
    every corner up to CORNER_CHECKS, else the ends of the axes through the centre."""
    box = tuple((Fraction(i), Fraction(i) + (1 if i < free else 0)) for i in range(free + 2))
    pts = theta_points(box)
    assert all(lo <= x <= hi for p in pts for (lo, hi), x in zip(box, p, strict=True))
    assert pts[-1] == [(lo + hi) / 2 for lo, hi in box]
    expected = 2 ** free if 2 ** free <= CORNER_CHECKS else 2 * free
    assert len(pts) == expected + 1
    assert len({tuple(p) for p in pts[:-1]}) == expected  # distinct


def test_a_longer_delay_than_the_nominal_is_placed_after_it() -> None:
    """A family with d = 2 around a d = 1 nominal: certified under (28) (refuted under (24),
    whose loop the extra delay destabilises); members drawn in the spec's own A, B
    intervals and run as plants z^-2 B/A by the simulator (its own placement of B after
    the delay, not the θ box's) stay within the bounds."""
    body = _family("d = 2", Fraction(2, 1000), Fraction(2, 1000)).replace("d = 1\n", "d = 2\n")
    spec = loads(HEAD + NOMINAL + body)
    fam = spec.families[0]
    assert isinstance(fam, DiscreteFamily)
    assert fam.d == 2
    assert theta_box(fam).c[0] == (0, 0)
    cert = certify_lmi(spec, controller="robust", include_plants=False, max_boxes=2, refine=0,
                       executor="serial", time_limit=300)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert certify_lmi(spec, controller="ptc", include_plants=False, max_boxes=2, refine=0,
                       executor="serial").verdict is Verdict.REFUTED
    rng = np.random.default_rng(8)
    for _ in range(20):
        A = tuple(lo + (hi - lo) * Fraction(float(rng.random())) for lo, hi in fam.A)
        B = tuple(lo + (hi - lo) * Fraction(float(rng.random())) for lo, hi in fam.B)
        trace = run(spec, Plant(A=A, B=B, d=2), "robust")
        assert not trace.diverged
        assert float(np.max(np.abs(trace.e))) <= float(res.tracking_error)
        assert float(np.max(np.abs(trace.s))) <= float(res.s_ultimate)


def test_a_discrete_nominal_without_ts_takes_a_discrete_family() -> None:
    """No Ts anywhere: the certificate and the Monte-Carlo sweep of a discrete family need
    no ZOH (the nominal given as A, B, d; the family certified, its members simulated)."""
    head = HEAD.split("[plant]")[0] + ("[plant]\nA = [1.0, -1.818730753, 0.818730753]\n"
                                       "B = [0.005994, 0.005607]\nd = 1\n\n[design]"
                                       + HEAD.split("[design]")[1])
    spec = loads(head + NOMINAL + _family(B2, None, Fraction(2, 100)))
    assert spec.plant.Ts is None
    cert = certify_lmi(spec, controller="ptc", include_plants=False, max_boxes=1,
                       executor="serial")
    assert cert.verdict is Verdict.CERTIFIED
    mc = simulate(spec, monte_carlo=10, seed=2, controller="ptc", crosscheck=False,
                  executor="serial").monte_carlo
    assert mc is not None
    assert mc.by_controller[0].diverged == 0
