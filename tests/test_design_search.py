"""``slidecert design``: every returned design certified and re-checked, a changed claim
rejected, simulation never above a certified bound, the budget honoured, the JSON's shape."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.search.design import design_search
from slidecert.analysis.search.design_certify import recheck
from slidecert.analysis.search.design_frontier import pareto
from slidecert.analysis.search.design_result import DesignResult, DesignStatus, FrontierPoint
from slidecert.jsonout import dumps
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients, true_plant_arx
from slidecert.sim.design_screen import Screener
from slidecert.sim.families import draw_members
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law, Verdict

EXAMPLE = (Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml").read_text()
HEAD = EXAMPLE.split("[[plants]]")[0].replace("revolutions = 10", "revolutions = 4")
PLANTS = '''[[plants]]
name = "nominal"
[[plants]]
name = "parameter (63)"
continuous = { num = [150.0], den = [0.005, 1.0, 0.0] }
'''
SPACE = '''
[design_space]
D1_roots = "real"
D1_radius = [0.0, 0.5]
Phi = [3.0, 8.0]
lambda = [0.6, 0.95]
'''
FAMILY = '''[[families]]
name = "small box"
samples = 100
continuous = { num = [[158.0, 160.0]], den = [[0.002, 0.0021], 1.0, 0.0] }
'''
BUDGET = {"evaluations": 60, "candidates": 2, "refine_steps": 1, "seed": 0}


def _search(spec: Spec, law: str = "robust", **kw: object) -> DesignResult:
    opts = {**BUDGET, "frontier": 0, "time_limit": 600.0, "executor": "processes:2", **kw}
    return design_search(spec, screen=Screener.of(spec, law, members=8), controller=law,
                         **opts)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def plants_spec() -> Spec:
    return loads(HEAD + PLANTS + SPACE)


@pytest.fixture(scope="module")
def result(plants_spec: Spec) -> DesignResult:
    return _search(plants_spec)


def test_best_is_certified_on_every_set_and_not_worse_than_the_spec(result: DesignResult) -> None:
    """status certified; best certified on every set with exact re-checks of its boxes; its
    worst bound is the largest set bound and at most the spec design's."""
    assert result.status is DesignStatus.CERTIFIED
    best = result.best
    assert best is not None
    assert best.worst is not None
    cert = best.certificate
    assert cert.verdict is Verdict.CERTIFIED
    assert all(s.verdict is Verdict.CERTIFIED for s in cert.sets)
    assert cert.exact_rechecked >= sum(s.certified for s in cert.sets) >= len(cert.sets)
    assert best.worst == max(v for v in best.tracking_error.values() if v is not None)
    assert result.paper_design.worst is not None
    assert best.worst <= result.paper_design.worst
    assert result.certified >= 1
    assert result.screened >= result.certified
    assert -1 < best.design.lambda_ < 1
    assert best.design.K > 0


def test_recheck_accepts_the_best_and_rejects_changed_claims(plants_spec: Spec,
                                                             result: DesignResult) -> None:
    """The re-check (a fresh certificate, exact LDL^T of every box) accepts the returned
    design and rejects: its bound lowered, another design claiming its bounds, a D1 that is
    not Schur stable, the certificate it carries with a set's |e| or |u| bound lowered."""
    best = result.best
    assert best is not None
    assert best.worst is not None
    assert recheck(plants_spec, best, Law.ROBUST)
    lowered = dataclasses.replace(best, tracking_error={k: v / 2 for k, v in best.tracking_error.items()
                                                         if v is not None}, worst=best.worst / 2)
    assert not recheck(plants_spec, lowered, Law.ROBUST)
    worse = next((cd for cd in [result.paper_design]
                  if cd.worst is not None and cd.worst > best.worst), None)
    if worse is not None:  # the spec's design claiming the best design's bounds
        moved = dataclasses.replace(best, design=worse.design)
        assert not recheck(plants_spec, moved, Law.ROBUST)
    # K moved so that the boundary layer's eigenvalue lambda = 1 - K/Phi nears -1: the
    # claimed bounds no longer hold (or the loop is not certified at all)
    stiff = dataclasses.replace(best.design, K=best.design.Phi * Fraction(199, 100))
    assert not recheck(plants_spec, dataclasses.replace(best, design=stiff), Law.ROBUST)
    unstable = dataclasses.replace(best.design, D1=(Fraction(1), Fraction(-2), Fraction(1)))
    assert not recheck(plants_spec, dataclasses.replace(best, design=unstable), Law.ROBUST)
    # the certificate it carries perturbed: one set's |e| bound, or its |u| bound, lowered
    sets = best.certificate.sets
    for field in ("tracking_error", "u_bound"):
        changed = tuple(dataclasses.replace(x, **{field: getattr(x, field) / 2}) if i == 1 else x
                        for i, x in enumerate(sets))
        cert = dataclasses.replace(best.certificate, sets=changed)
        assert not recheck(plants_spec, dataclasses.replace(best, certificate=cert), Law.ROBUST)


def test_toml_snippet_pasted_into_the_spec_certifies_with_the_same_bounds(result: DesignResult) -> None:
    """The [design] snippet replaces the spec's; certify --method lmi of that spec gives
    the best design's bounds on every set."""
    best = result.best
    assert best is not None
    before, after = (HEAD + PLANTS + SPACE).split("[design]")
    rest = after[after.index("[uncertainty]"):]
    spec2 = loads(before + best.toml() + "\n" + rest)
    assert spec2.design.D1 == best.design.D1
    assert spec2.design.Phi == best.design.Phi
    assert spec2.design.K == best.design.K
    cert = certify_lmi(spec2, controller="robust", executor="serial")
    assert {s.name: s.tracking_error for s in cert.sets} == dict(best.tracking_error)


def test_simulated_runs_never_exceed_the_best_designs_certified_bounds(plants_spec: Spec,
                                                                      result: DesignResult) -> None:
    """Every true plant's run (from rest, the spec's reference) stays within the bound."""
    best = result.best
    assert best is not None
    ctrl = controller_coefficients(plants_spec.plant, best.design)
    y_m = reference_signal(plants_spec.reference, plants_spec.reference.steps + plants_spec.plant.d)
    for tp in plants_spec.plants:
        arx = true_plant_arx(tp.plant)
        b = run_batch(ctrl, np.array([arx.a]), np.array([arx.c]), Law.ROBUST, y_m, sigma=0.9,
                      y_bound=1e9, steady_start=0)
        bound = best.tracking_error[tp.name]
        assert bound is not None
        assert b.diverged_at[0] == -1
        assert b.stats[0, 1] <= float(bound)


def test_json_has_the_documented_shape(result: DesignResult) -> None:
    """status / best (D1, D1_roots, Phi, K, lambda, bounds per set, exact_recheck) /
    frontier / paper_design / screened / certified / seconds."""
    data = json.loads(dumps(result))
    assert data["status"] == "certified"
    assert data["controller"] == "robust"
    for key in ("best", "frontier", "paper_design", "screened", "certified", "seconds"):
        assert key in data
    best = data["best"]
    for key in ("D1", "D1_roots", "Phi", "K", "lambda", "bounds", "exact_recheck", "toml", "worst"):
        assert key in best
    assert set(best["bounds"]) == {"nominal", "parameter (63)"}
    assert best["exact_recheck"]["passed"] >= 2
    assert best["exact_recheck"]["failed"] >= 0
    assert best["lambda"] == pytest.approx(1 - best["K"] / best["Phi"])
    assert isinstance(data["frontier"], list)


def test_pareto_keeps_only_undominated_points(result: DesignResult) -> None:
    """A point with a smaller bound and a larger r removes the other; the front is strictly
    increasing in both r and bound."""
    cd = result.paper_design
    pts = [FrontierPoint(design=cd, error_bound=Fraction(e), r=Fraction(r))
           for e, r in [(1, 1), (2, 1), (2, 3), (3, 2), (4, 4), (4, 4)]]
    front = pareto(pts)
    assert [(p.error_bound, p.r) for p in front] == [(1, 1), (2, 3), (4, 4)]


def test_ptc_searches_d1_and_certifies_or_says_why(plants_spec: Spec) -> None:
    """Under (24) only D1 moves (Phi, K stay the spec's); the result is certified with a
    design at least as good as the spec's, or says why not."""
    r = _search(plants_spec, "ptc", refine_steps=0)
    assert r.controller is Law.PTC
    if r.best is not None:
        assert r.best.design.Phi == plants_spec.design.Phi
        assert r.best.design.K == plants_spec.design.K
        assert r.best.certificate.verdict is Verdict.CERTIFIED
    else:
        assert r.status is not DesignStatus.CERTIFIED
        assert r.notes


def test_time_limit_is_honoured(plants_spec: Spec) -> None:
    """A budget far too small: status 'time limit', and the run ends soon after it."""
    r = _search(loads(HEAD + PLANTS + FAMILY + SPACE), time_limit=1.0, evaluations=100000)
    assert r.status is DesignStatus.TIME_LIMIT
    assert r.seconds < 60  # the budget, the grace for workers, a loaded machine


@pytest.mark.slow
def test_frontier_and_monte_carlo_of_the_best_design_on_a_family() -> None:
    """With a family: the frontier's points are certified (each design's certificate
    re-checked exactly), increasing in r and bound; 1000 Monte-Carlo members of the family
    run with the best design never exceed its certified family bound."""
    spec = loads(HEAD + PLANTS + FAMILY + SPACE)
    r = _search(spec, candidates=1, refine_steps=0, frontier=1)
    assert r.best is not None
    assert r.best.worst is not None
    for p in r.frontier:
        assert p.design.certificate.verdict is Verdict.CERTIFIED
        assert p.design.certificate.exact_rechecked >= 1
        assert p.r > 0
        assert p.error_bound >= min(v for v in p.design.tracking_error.values()
                                                if v is not None)
    assert all(a.r < b.r and a.error_bound < b.error_bound
               for a, b in zip(r.frontier, r.frontier[1:], strict=False))
    bound = r.best.tracking_error["small box"]
    assert bound is not None
    draw = draw_members(spec.families, 1000, float(spec.plant.Ts), seed=7)
    ctrl = controller_coefficients(spec.plant, r.best.design)
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
    b = run_batch(ctrl, draw.a, draw.c, Law.ROBUST, y_m, sigma=0.9, y_bound=1e9, steady_start=0)
    assert np.all(b.diverged_at == -1)
    assert float(np.max(b.stats[:, 1])) <= float(bound)

