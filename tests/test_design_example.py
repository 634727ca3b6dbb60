"""The example's best design (what ``slidecert design`` returns for
examples/cho_noncircular.toml under (28)), certified afresh and run over 1000 members of
the example's own family: never above its bounds (issue 16).  Its own file so that
``--dist loadfile`` runs it beside tests/test_design_search.py, not after it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.model.reference import reference_signal
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients, true_plant_arx
from slidecert.sim.families import draw_members
from slidecert.spec import loads
from slidecert.vocabulary import Law, Verdict

EXAMPLE = (Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml").read_text()
BEST_EXAMPLE_DESIGN = '''[design]
D1 = [1.0, -1.106208, 0.185587]
Phi = 2.634
K = 5.004
'''
"""The [design] snippet ``slidecert design examples/cho_noncircular.toml`` returned under
(28) (2026-12-24, 1543 screened, 2 certified, 166 s; the same as on 2026-12-17): an input
here, the bounds below are computed by the test."""


@pytest.mark.slow
def test_monte_carlo_of_the_examples_best_design_never_exceeds_its_certified_bounds() -> None:
    """The example's best design, certified afresh on all four sets (exact re-checks) with
    a worst bound at most half the spec design's; 1000 Monte-Carlo members of the
    example's family and every true plant, run with it over the whole reference, never
    exceed their set's certified |y - y_m| and |u| bounds."""
    before, after = EXAMPLE.split("[design]")
    spec = loads(before + BEST_EXAMPLE_DESIGN + after[after.index("[uncertainty]"):])
    cert = certify_lmi(spec, controller="robust", executor="serial")
    assert cert.verdict is Verdict.CERTIFIED
    assert cert.exact_rechecked >= len(cert.sets)
    bounds = {s.name: s for s in cert.sets}
    paper = certify_lmi(loads(EXAMPLE), controller="robust", executor="serial")
    worst = max(s.tracking_error for s in cert.sets if s.tracking_error is not None)
    paper_worst = max(s.tracking_error for s in paper.sets if s.tracking_error is not None)
    assert worst <= paper_worst / 2
    ctrl = controller_coefficients(spec.plant, spec.design)
    y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
    sigma = float(spec.uncertainty.sigma)
    (fam,) = spec.families
    draw = draw_members(spec.families, 1000, float(spec.plant.Ts), seed=11)
    runs = [(fam.name, draw.a, draw.c)]
    for tp in spec.plants:
        arx = true_plant_arx(tp.plant)
        runs.append((tp.name, np.array([arx.a]), np.array([arx.c])))
    for name, a, c in runs:
        b = run_batch(ctrl, a, c, Law.ROBUST, y_m, sigma=sigma, y_bound=1e9, steady_start=0)
        s = bounds[name]
        assert s.tracking_error is not None
        assert s.u_bound is not None
        assert np.all(b.diverged_at == -1), name
        assert float(np.max(b.stats[:, 4])) <= float(s.tracking_error), name  # whole run
        assert float(np.max(b.stats[:, 2])) <= float(s.u_bound), name
