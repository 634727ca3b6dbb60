"""Figs. 5-8 are drawn, and the paper's qualitative claims about Figs. 7 and 8 are checked."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.model.design import Design
from slidecert.sim import run, run_result
from slidecert.sim.figures import fig8_plants, make_figures
from slidecert.spec import Spec
from slidecert.vocabulary import Law

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


@pytest.fixture(scope="module")
def spec(example_spec) -> Spec:
    return example_spec  # conftest: loaded once per session


def test_make_figures_writes_four_pdfs(spec: Spec, tmp_path: Path) -> None:
    """make_figures returns fig5..fig8, each a PDF file in the output directory."""
    from slidecert.sim import simulate

    paths = make_figures(spec, tmp_path, result=simulate(spec, crosscheck=False))
    assert sorted(paths) == ["fig5", "fig6", "fig7", "fig8"]
    for p in paths.values():
        assert p.parent == tmp_path
        assert p.read_bytes()[:5] == b"%PDF-"


def test_fig7_claim_robust_beats_ptc_under_order_uncertainty(spec: Spec) -> None:
    """Sec. 4, Fig. 7: under the order uncertainty (64) the robust law is superior to PTC."""
    ptc = run_result(run(spec, "order (64)", Law.PTC))
    rob = run_result(run(spec, "order (64)", Law.ROBUST))
    assert not rob.diverged
    assert ptc.diverged or ptc.rms_error > rob.rms_error


def test_fig8a_claim_robust_not_better_in_steady_state(spec: Spec) -> None:
    """Sec. 4, Fig. 8(a): under small parameter uncertainty (63) the robust law's steady error
    is not smaller than PTC's (Φ = 5, K = 0.5)."""
    (_, small), _ = fig8_plants(spec)
    ptc = run_result(run(spec, small, Law.PTC))
    rob = run_result(run(spec, small, Law.ROBUST))
    assert rob.rms_error >= ptc.rms_error


def test_phi_equal_k_makes_the_robust_law_perfect_tracking(spec: Spec) -> None:
    """Φ = K gives λ = 0 (51): inside the layer (28) is (24), so the traces coincide."""
    (_, small), _ = fig8_plants(spec)
    design = Design(D1=spec.design.D1, Phi=spec.design.K, K=spec.design.K)
    rob = run(spec, small, Law.ROBUST, design=design)
    ptc = run(spec, small, Law.PTC)
    assert float(np.max(np.abs(rob.s))) < float(design.Phi)
    np.testing.assert_allclose(rob.y, ptc.y, rtol=0, atol=1e-9)


def test_smaller_layer_smaller_steady_error_inside_it(spec: Spec) -> None:
    """Fig. 8: while s stays in the layer, the steady error grows with Φ (λ = 1 - K/Φ -> 1)."""
    (_, small), _ = fig8_plants(spec)
    rms = []
    for Phi in (Fraction(1), Fraction(2), Fraction(5), Fraction(10)):
        r = run_result(run(spec, small, Law.ROBUST,
                           design=Design(D1=spec.design.D1, Phi=Phi, K=spec.design.K)))
        assert r.inside_boundary_layer
        rms.append(r.rms_error)
    assert rms == sorted(rms)


@pytest.mark.parametrize("K2", [80, 120, 160])
@pytest.mark.parametrize("T2", ["0.005", "0.02"])
def test_fig8b_not_reproduced_robust_worse_for_larger_perturbations(spec: Spec, K2: int,
                                                                    T2: str) -> None:
    """Sec. 4, Fig. 8(b) says the robust law wins under a larger parameter perturbation (no
    parameters given). README: it does not reproduce; over K2 in 80-160, T2 in 0.005-0.02 the
    robust law's steady RMS error is the larger (neither run diverges)."""
    import dataclasses

    from slidecert.analysis.model.plant import plant_from_continuous
    from slidecert.spec import TruePlant

    assert spec.plant.Ts is not None
    p = plant_from_continuous([Fraction(K2)], [Fraction(T2), 1, 0], spec.plant.Ts)
    one = dataclasses.replace(spec, plants=(TruePlant(name="big", plant=p, is_nominal=False),))
    ptc = run_result(run(one, "big", Law.PTC))
    rob = run_result(run(one, "big", Law.ROBUST))
    assert not ptc.diverged
    assert not rob.diverged
    assert rob.rms_error > ptc.rms_error


def _renamed_spec(revolutions: int = 3) -> Spec:
    """The example with plants named unlike the paper's, and a shorter reference."""
    from slidecert.spec import loads

    text = (EXAMPLE.read_text().replace('"parameter (63)"', '"slow servo"')
            .replace('"order (64)"', '"with lag"').replace('"nominal"', '"model"')
            .replace("revolutions = 10", f"revolutions = {revolutions}"))
    return loads(text)


def test_figures_for_any_plant_names(tmp_path: Path) -> None:
    """Figs. 5-8 are drawn for plants named unlike the paper's: Fig. 7 takes the plant
    expected to diverge, Fig. 8(a) the other perturbed plant."""
    from slidecert.sim.figures import fig7_plant

    spec = _renamed_spec()
    assert fig7_plant(spec)[0] == "with lag"
    assert fig8_plants(spec)[0][0] == "slow servo"
    paths = make_figures(spec, tmp_path, fmt="png")
    assert sorted(paths) == ["fig5", "fig6", "fig7", "fig8"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths.values())


def test_fig8_has_one_panel_for_a_discrete_nominal_model(tmp_path: Path) -> None:
    """With a discrete nominal model (not the paper's K/(s(1+Ts))) Fig. 8 shows panel (a)
    only, on the spec's own plant; Fig. 7 falls back to the last perturbed plant."""
    from slidecert.sim.figures import fig7_plant
    from slidecert.spec import loads

    text = EXAMPLE.read_text().split("[[plants]]")[0].replace(
        "continuous = { num = [160.0], den = [0.002, 1.0, 0.0] }",
        "A = [1.0, -1.81873, 0.81873]\nB = [0.00599, 0.00554]\nd = 1").replace(
        "revolutions = 10", "revolutions = 3")
    text += ('[[plants]]\nname = "a"\n[[plants]]\nname = "b"\nA = [1.0, -1.9, 0.9]\n'
             "B = [0.0023, 0.0022]\nd = 1\n")
    spec = loads(text)
    assert fig7_plant(spec)[0] == "b"
    assert [name for name, _ in fig8_plants(spec)] == ["b"]
    assert set(make_figures(spec, tmp_path, fmt="svg")) == {"fig5", "fig6", "fig7", "fig8"}


def test_simulate_figures_cli_with_other_plant_names(tmp_path: Path) -> None:
    """`slidecert simulate --figures` works for a spec whose plants are not named like the
    paper's (it needed a plant named like 'order (64)')."""
    from slidecert.cli import main

    path = tmp_path / "renamed.toml"
    path.write_text(EXAMPLE.read_text().replace('"order (64)"', '"with lag"')
                    .replace("revolutions = 10", "revolutions = 3"))
    out = tmp_path / "figs"
    assert main(["simulate", str(path), "--figures", str(out), "--no-crosscheck"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "fig5_desired_shape.pdf", "fig6_desired_trajectory.pdf", "fig7_order_uncertainty.pdf",
        "fig8_parameter_uncertainty.pdf"]


BACKEND_PROBE = """
import sys
import matplotlib
matplotlib.use("svg")  # a backend chosen before slidecert draws (as a notebook's inline one)

def refuse(*args, **kwargs):
    raise AssertionError("matplotlib.use called with a backend already chosen")

matplotlib.use = refuse
import slidecert
from slidecert.sim import simulate
from slidecert.sim.figures import make_figures
spec = slidecert.load(sys.argv[1])
import dataclasses
spec = dataclasses.replace(spec, reference=dataclasses.replace(spec.reference, revolutions=2))
sim = simulate(spec, crosscheck=False)
make_figures(spec, sys.argv[2], fmt="png", result=sim)
sim.plot()._repr_png_()
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
"""


def test_figures_never_switch_the_backend(tmp_path: Path) -> None:
    """With a non-Agg backend already chosen, make_figures and result.plot() never call
    matplotlib.use, leave the backend as it is and do not import pyplot (a fresh python)."""
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-c", BACKEND_PROBE, str(EXAMPLE), str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.split() == ["svg", "False"]
