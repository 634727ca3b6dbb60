"""slidecert.testing.specs() and the hypothesis profiles users load for property tests of bounds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

import slidecert
import slidecert.testing
from slidecert.sim import run
from slidecert.spec import Spec
from slidecert.testing import specs

slidecert.testing.register_profiles()


@given(specs(perturbed=True))
def test_generated_specs_are_valid_small_and_rebuildable(spec: Spec) -> None:
    """Every spec passes the reader again from its own tables, is short, and tracks something."""
    assert spec == Spec.from_dict(spec.raw)
    assert spec.reference.steps <= 32 * 3
    assert spec.reference.semi_axes[0] != spec.reference.semi_axes[1]
    assert [tp.name for tp in spec.plants] == ["nominal", "perturbed"]
    assert spec.families == ()


def test_the_profiles_have_no_deadline_and_no_shrink_by_default() -> None:
    """register_profiles: 'slidecert' has deadline None and no shrink phase; 'thorough' shrinks."""
    assert slidecert.testing.register_profiles() == ("slidecert", "slidecert-thorough")
    fast = settings.get_profile("slidecert")
    assert fast.deadline is None
    assert Phase.shrink not in fast.phases
    assert fast.max_examples <= 10
    assert Phase.shrink in settings.get_profile("slidecert-thorough").phases


# The README's example property test, as written there (about 10 s with cvxpy's first import).
@pytest.mark.slow
@settings(settings.get_profile("slidecert"), max_examples=5)
@given(spec=specs(), law=st.sampled_from(["ptc", "robust"]))
def test_simulated_error_within_the_lmi_bound(spec, law):
    cert = slidecert.certify(spec, method="lmi", controller=law, time_limit=60)
    nominal = cert.sets[0]  # the explicit nominal plant
    if nominal.verdict.value == "certified":
        trace = run(spec, "nominal", law)
        assert np.max(np.abs(trace.e)) <= float(nominal.tracking_error)
        assert np.max(np.abs(trace.s)) <= float(nominal.s_ultimate)


@pytest.mark.slow
@settings(settings.get_profile("slidecert"), max_examples=4)
@given(spec=specs(perturbed=True), law=st.sampled_from(["ptc", "robust"]))
def test_a_perturbed_plant_stays_within_its_certified_bound(spec: Spec, law: str) -> None:
    """A gain-perturbed true plant's simulated |e| and |s| stay within its own certified bounds."""
    cert = slidecert.certify(spec, method="lmi", controller=law, time_limit=60)
    for s in cert.sets:
        if s.verdict.value == "certified":
            assert s.tracking_error is not None
            assert s.s_ultimate is not None
            trace = run(spec, s.name, law)
            assert np.max(np.abs(trace.e)) <= float(s.tracking_error)
            assert np.max(np.abs(trace.s)) <= float(s.s_ultimate)


def test_the_check_rejects_a_bound_that_is_not_the_plants() -> None:
    """The comparison is not vacuous: the perturbed plant's run exceeds the nominal plant's bound."""
    spec = Spec.build(plant={"A": [1, -1.5, 0.5625], "B": [0.5, 0.25], "d": 1, "Ts": 0.001},
                      design={"D1": [1, -0.5], "Phi": 2, "K": 1},
                      uncertainty={"sigma": 0.9},
                      reference={"semi_axes": [20, 19.9], "points_per_rev": 16, "revolutions": 2},
                      plants=[{"name": "nominal"},
                              {"name": "perturbed", "A": [1, -1.5, 0.5625], "B": [0.55, 0.275],
                               "d": 1}],
                      simulation={"steady_revs": 1})
    cert = slidecert.certify(spec, method="lmi", controller="ptc", time_limit=60)
    nominal, perturbed = cert.sets
    assert nominal.verdict.value == perturbed.verdict.value == "certified"
    assert nominal.tracking_error is not None
    assert perturbed.tracking_error is not None
    peak = float(np.max(np.abs(run(spec, "perturbed", "ptc").e)))
    assert peak <= float(perturbed.tracking_error)
    assert peak > float(nominal.tracking_error)  # the broken variant: rejected
