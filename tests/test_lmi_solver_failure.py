"""A solver failure splits the box (certificate._process_box / _retry_halves) instead of
leaving it failed: the halves are processed once, and they certify the box only when both
are certified, with the larger of their bounds."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from slidecert.analysis.lmi import certificate as cert_mod
from slidecert.analysis.lmi.lure import lure_loop
from slidecert.analysis.lmi.reference_bound import reference_enclosure
from slidecert.analysis.model.reference import reference_signal
from slidecert.spec import Spec, loads
from slidecert.vocabulary import Law
from slidecert.vocabulary.statuses import LmiStatus

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"
F = Fraction
NUM = [(F(159), F(160))]
DEN = [(F(2, 1000), F(205, 100000)), (F(1), F(1)), (F(0), F(0))]


@pytest.fixture(scope="module")
def setting() -> tuple[cert_mod._Context, object]:
    spec: Spec = loads(EXAMPLE.read_text().split("[[plants]]")[0])
    nom = spec.plant
    assert nom.Ts is not None
    y_m = reference_signal(spec.reference, spec.reference.steps + nom.d)
    y_m.setflags(write=False)
    ctx = cert_mod._Context(nominal=nom, design=spec.design, law=Law.PTC, Ts=nom.Ts, y_m=y_m,
                            enc=reference_enclosure(nom, y_m, spec.design),
                            y_max=float(np.max(np.abs(y_m))))
    return ctx, lure_loop(nom, spec.design, Law.PTC, 2, 2)


def _failing_first(monkeypatch: pytest.MonkeyPatch, fail: set[int]) -> list[int]:
    """_certify_box answering infeasible_inaccurate on the calls numbered in ``fail``."""
    real = cert_mod._certify_box
    calls: list[int] = []

    def fake(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(len(calls))
        if calls[-1] in fail:
            return cert_mod._Outcome(rechecked=False, solved=False,
                                     status=LmiStatus.INFEASIBLE_INACCURATE), F(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(cert_mod, "_certify_box", fake)
    return calls


@pytest.mark.slow  # four box solves of the example's small family
def test_a_failed_solve_is_retried_on_the_halves(setting, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    """The whole box's solve fails; its halves are certified, so the box is, with the
    larger of the halves' bounds (each half re-solved here directly for the comparison)."""
    ctx, loop = setting
    calls = _failing_first(monkeypatch, {0})
    ce, res, V, cnt = cert_mod._process_box(ctx, "f", loop, True, NUM, DEN)
    assert ce is None
    assert len(calls) == 3  # the box and its two halves, no deeper
    assert res.rechecked
    assert cnt[0] == 2  # both halves re-checked exactly
    monkeypatch.undo()
    halves = [cert_mod._process_box(ctx, "f", loop, True, n, d, retry=False)
              for n, d in cert_mod._split(NUM, DEN)]
    assert all(h[1].rechecked for h in halves)
    assert res.tracking_error == max(h[1].tracking_error for h in halves)
    assert res.s_bound == max(h[1].s_bound for h in halves)
    assert max(h[2] for h in halves) == V


@pytest.mark.slow  # one box solve
def test_a_failed_half_leaves_the_box_failed(setting, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    """The broken variant: the second half fails too, so the box is not certified and keeps
    its own failure for the branch and bound."""
    ctx, loop = setting
    _failing_first(monkeypatch, {0, 2})
    ce, res, _, _ = cert_mod._process_box(ctx, "f", loop, True, NUM, DEN)
    assert ce is None
    assert not res.rechecked
    assert res.status is LmiStatus.INFEASIBLE_INACCURATE


def test_no_retry_for_an_infeasible_box(setting, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    """A box the LMIs are infeasible on (not a solver failure) is not split here."""
    ctx, loop = setting
    real = cert_mod._certify_box
    calls: list[int] = []

    def infeasible(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        return cert_mod._Outcome(rechecked=False, solved=False, status=LmiStatus.INFEASIBLE), F(1)

    monkeypatch.setattr(cert_mod, "_certify_box", infeasible)
    _, res, _, _ = cert_mod._process_box(ctx, "f", loop, True, NUM, DEN)
    assert calls == [1]
    assert res.status is LmiStatus.INFEASIBLE
    assert real is not infeasible
