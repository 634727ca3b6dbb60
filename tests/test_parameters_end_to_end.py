"""Parameters with percentages end to end: a spec whose family is K = 1250 +- 12 %,
T = 0.035 s +- 20 % (the lead-screw stage of examples/dc_motor.toml, its family written
with named parameters; a sub-box of that example's certified family) is certified under
(24) and (28) by ``certify --method lmi``; Monte-Carlo members (drawn as parameters) never
exceed the certified bounds, over the whole run and through ``simulate --monte-carlo``;
the report lists the family with its parameters and its coefficient box."""

from __future__ import annotations

import subprocess
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import slidecert
from slidecert import api
from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.model.reference import reference_signal
from slidecert.reports.build import build_report
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members
from slidecert.vocabulary import Law, Verdict

SPEC = """
title = "lead-screw stage, named parameters"

[[parameters]]
name = "K"                   # um/(V s)
nominal = 1250.0
tolerance_percent = 12       # [1100, 1400]

[[parameters]]
name = "T"                   # s
nominal = 0.035
tolerance_percent = 20       # [0.028, 0.042]

[plant]                      # the design model of examples/dc_motor.toml
continuous = { num = [1217.5], den = [0.0254, 1.0, 0.0] }
Ts = 0.002

[design]
D1 = [1.0, -0.5, 0.0625]
Phi = 1.0
K = 0.3
lambda = 0.7

[uncertainty]
sigma = 0.9

[reference]
semi_axes = [5.25, 4.75]
points_per_rev = 1000
revolutions = 3
unit = "um"

[[plants]]
name = "at the nominals"
continuous = { num = ["K"], den = ["T", 1.0, 0.0] }

[[plants]]
name = "light"
continuous = { num = ["K"], den = ["T", 1.0, 0.0] }
values = { K = 1400, T = 0.028 }

[[families]]
name = "K x T"
samples = 1000
continuous = { num = ["K"], den = ["T", 1.0, 0.0] }
"""


@pytest.fixture(scope="module")
def spec() -> slidecert.Spec:
    return slidecert.loads(SPEC)


def test_spec_reads_the_percentages(spec: slidecert.Spec) -> None:
    """K in [1100, 1400], T in [0.028, 0.042]; the plants are the expressions at their values."""
    (fam,) = spec.families
    assert fam.num == ((1100, 1400),)
    assert fam.den[0] == (Fraction(28, 1000), Fraction(42, 1000))
    nominal, light = spec.plants
    assert nominal.plant.continuous_num == (1250,)
    assert light.plant.continuous_den == (Fraction(28, 1000), 1, 0)


@pytest.mark.slow  # two certificates (~10 s each) and 2 x 200 members
@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_certified_and_monte_carlo_never_above_the_bound(spec: slidecert.Spec, law: str) -> None:
    """The parameter family is certified; 200 members drawn as parameters never exceed the
    certified |y - y_m| and |s| at any step, and the Monte-Carlo sweep of simulate (its
    own draw, through sim/monte_carlo.py) has no divergence and no peak above the bound."""
    cert = certify_lmi(spec, controller=law, include_plants=False, max_boxes=8, time_limit=300,
                       executor="serial")
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert any("named parameters" in n for n in res.notes)
    assert spec.plant.Ts is not None
    draw = draw_members(spec.families, 200, float(spec.plant.Ts), seed=17)
    assert 1100 <= draw.num.min()
    assert draw.num.max() <= 1400
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law(law), y_m, sigma=float(spec.uncertainty.sigma),
                      y_bound=1e9, steady_start=0, record=True)
    assert np.all(batch.diverged_at < 0)
    e = batch.rec[0] - y_m[None, :T]
    assert float(np.max(np.abs(e))) <= float(res.tracking_error)
    assert float(np.max(np.abs(batch.rec[2]))) <= float(res.s_ultimate)
    sim = api.simulate(spec, controller=law, monte_carlo=200, seed=3, crosscheck=False)
    assert sim.monte_carlo is not None
    (summary,) = sim.monte_carlo.by_controller
    assert summary.members == 200
    assert summary.diverged == 0
    assert summary.worst_peak_error <= float(res.tracking_error)


@pytest.mark.slow  # a pdflatex run
@pytest.mark.usefixtures("tex_tools")
def test_report_lists_the_parameter_family(spec: slidecert.Spec, tmp_path: Path) -> None:
    """The compiled report's spec section names the family, its parameters' intervals and
    tolerances, and its coefficient box."""
    out = build_report(spec, tmp_path / "rep", with_simulation=False, with_search=False,
                       with_audit=False, with_lmi=False)
    text = subprocess.run(["pdftotext", str(out.pdf), "-"], capture_output=True, text=True,
                          check=True).stdout
    flat = " ".join(text.split())
    assert "K x T:" in flat
    assert "[1100, 1400]" in flat
    assert "[0.028, 0.042]" in flat
    assert "1250 ± 12 %" in flat
    assert "0.035 ± 20 %" in flat
    assert "coefficient box" in flat


EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "dc_motor_parameters.toml"


@pytest.mark.slow  # two certificates of the example (~30-60 s each under load) and 200 members
@pytest.mark.parametrize("law", ["ptc", "robust"])
def test_example_certified_under_both_laws(law: str) -> None:
    """examples/dc_motor_parameters.toml (issue 15's DC motor, K = 50 +- 10 %, T = 0.05 s +-
    20 %, Ts = 1 ms): the family is certified under (24) and (28), and 200 members drawn
    as parameters stay within the certified |y - y_m| over the whole run."""
    spec = slidecert.load(EXAMPLE)
    cert = certify_lmi(spec, controller=law, include_plants=False, max_boxes=16,
                       time_limit=600)
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.tracking_error is not None
    assert spec.plant.Ts is not None
    draw = draw_members(spec.families, 200, float(spec.plant.Ts), seed=23)
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law(law), y_m, sigma=float(spec.uncertainty.sigma),
                      y_bound=1e9, steady_start=0, record=True)
    assert np.all(batch.diverged_at < 0)
    assert float(np.max(np.abs(batch.rec[0] - y_m[None, :T]))) <= float(res.tracking_error)
