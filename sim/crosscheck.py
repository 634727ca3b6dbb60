"""Every bound of the certificate compared with what a run shows.

For each bound the worst observed ratio (observed / bound; <= 1 means it holds, strict
for (49) and (58)) and its step are reported.  A bound counts as *claimed* for a run
only if

- every required condition of the certificate holds (``conditions_hold``: the chain
  claims its bounds; whether the chain is a proof is the audit's question), and
- the run satisfies A2 with the certificate's μ: max_k |η(k)|/m(k) <= μ, with η the
  modelling error (1) of the nominal model along the run (:func:`modelling_error`), and
- the bound is about the loop that was run: (21) and Proposition 1 hold for any
  signals satisfying A2-A4; the others are statements about the robust law (28).

A violated claimed bound is a contradiction between the certificate and the simulation
(``slidecert simulate`` exits 1); unclaimed bounds are information.

References
----------
S. H. Cho, Proposition 1 (20), (21), (30), (36), (45)-(49), (56)-(58).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from slidecert.analysis.model.plant import Plant
from slidecert.vocabulary.laws import Law

from .run import Trace, modelling_error

if TYPE_CHECKING:  # the chain (sympy) is imported by whoever built the certificate
    from slidecert.analysis.chain.certificate import Certificate
    from slidecert.analysis.lmi.certificate import SetResult

__all__ = ["BoundCheck", "CheckStatus", "crosscheck", "lmi_crosscheck", "observed_mu"]

RATIO_SLACK = 1e-9
"""Relative slack on a ratio before it counts as a violation (float rounding of the run)."""

ETA_RTOL = 1e-12
"""Rounding allowance on the recomputed η(k), relative to max |y| + max |u| of the run."""

ZERO = 1e-12
"""An observed value below this over a zero bound counts as ratio 0 (rounding, not a signal)."""


class CheckStatus(enum.Enum):
    HOLDS = "holds"
    VIOLATED = "violated"


@dataclass(frozen=True, slots=True, kw_only=True)
class BoundCheck:
    """One bound of the certificate against one run."""

    ref: str
    statement: str
    plant: str
    controller: Law
    bound: float
    worst_ratio: float
    worst_step: int | None
    status: CheckStatus
    claimed: bool
    detail: str

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "ref", "plant", "controller", "status", "bound", "worst_ratio",
                          "worst_step", "claimed")


def _ratio(obs: np.ndarray, bound: np.ndarray | float) -> np.ndarray:
    obs = np.abs(np.asarray(obs, dtype=float))
    b = np.broadcast_to(np.asarray(bound, dtype=float), obs.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(b > 0, obs / np.where(b > 0, b, 1.0), np.where(obs <= ZERO, 0.0, np.inf))
    return np.where(np.isfinite(obs), r, np.inf)


def observed_mu(trace: Trace, nominal: Plant) -> tuple[float, int | None]:
    """The smallest μ with which this run satisfies A2: max_k |η(k)| / m(k), and its step.

    η(k) is the nominal model's modelling error (1) along the run; steps with m(k) = 0
    count only if η(k) is not (numerically) zero there, which makes μ infinite.  η is
    recomputed from u by the nominal model, so an allowance ``ETA_RTOL`` (max|y| + max|u|)
    for its rounding is subtracted first.
    """
    eta = modelling_error(trace, nominal)
    n = trace.diverged_at if trace.diverged_at is not None else len(eta)
    if n == 0:
        return 0.0, None
    # η is recomputed by filtering u through the nominal model: allow its rounding
    atol = ETA_RTOL * float(np.max(np.abs(trace.y[:n])) + np.max(np.abs(trace.u[:n])))
    r = _ratio(np.maximum(np.abs(eta[:n]) - atol, 0.0), trace.m[:n])
    k = int(np.argmax(r))
    return float(r[k]), k


def _num(x: Any) -> float:
    try:
        return float(x)
    except TypeError:  # sympy oo / zoo
        return math.inf


def crosscheck(trace: Trace, certificate: Certificate, nominal: Plant) -> tuple[BoundCheck, ...]:
    """Compare every bound of the paper chain's ``certificate`` with the run ``trace``."""
    # the chain claims its bounds when its conditions hold (whether the chain is a proof
    # is the audit's question: a violated claimed bound is evidence that it is not)
    certified = certificate.conditions_hold is True
    mu = _num(certificate.mu)
    mu_obs, mu_step = observed_mu(trace, nominal)
    a2 = mu_obs <= mu * (1 + RATIO_SLACK)
    robust = trace.controller is Law.ROBUST
    n = trace.diverged_at if trace.diverged_at is not None else len(trace.k)
    d = trace.d
    s, m, eta_2 = trace.s[:n], trace.m[:n], trace.eta_2[:n]
    D1 = np.asarray([float(c) for c in certificate.D1])
    y = np.nan_to_num(trace.y[:n])
    D1y = np.convolve(y, D1)[:n]
    theta2_phi2 = D1y - eta_2  # (7): θ2ᵀφ2(k-d) = D1 y(k) - η2(k)
    nu_2, F2 = _num(certificate.nu_2), _num(certificate.F2)
    d0, m_bar = _num(certificate.d0), _num(certificate.m_bar)
    band, region = _num(certificate.steady_band), _num(certificate.s_decrease_region)
    Phi = float(certificate.Phi)
    steady = slice(min(trace.steady_start, n), n)
    checks: list[BoundCheck] = []

    def add(ref: str, statement: str, bound: float, ratio: np.ndarray, offset: int,
            robust_only: bool, strict: bool = False, detail: str = "") -> None:
        if ratio.size:
            k = int(np.argmax(ratio))
            worst, step = float(ratio[k]), k + offset
        else:
            worst, step = 0.0, None
        ok = worst < 1.0 if strict else worst <= 1.0 + RATIO_SLACK
        claimed = certified and a2 and (robust or not robust_only)
        checks.append(BoundCheck(ref=ref, statement=statement, plant=trace.plant,
                                 controller=trace.controller, bound=bound, worst_ratio=worst,
                                 worst_step=step, claimed=claimed,
                                 status=CheckStatus.HOLDS if ok else CheckStatus.VIOLATED,
                                 detail=detail))

    a2_detail = (f"observed mu = max |eta|/m = {mu_obs:.6g} at k={mu_step} vs certified "
                 f"mu = {mu:.6g}: A2 {'holds' if a2 else 'fails'} on this run")
    add("A2", "|eta(k)| <= mu m(k)", mu, np.array([mu_obs / mu if mu > 0 else math.inf]),
        mu_step or 0, robust_only=False, detail=a2_detail)
    add("(21)", "|eta_2(k)| <= nu_2 mu m(k)", nu_2 * mu, _ratio(eta_2, nu_2 * mu * m), 0,
        robust_only=False)
    for ref, coef in (("Proposition 1", certificate.Prop1_printed),
                      ("(20).1", certificate.Prop1_derived)):
        c = _num(coef)
        add(ref, f"|theta_2^T phi_2(k-d)| <= {c:.6g} m(k)", c, _ratio(theta2_phi2, c * m), 0,
            robust_only=False)
    add("(30)", "|s(k)| <= d0 m(k)", d0, _ratio(s, d0 * m), 0, robust_only=True)
    add("(36)", "m(k) <= m_bar", m_bar, _ratio(m, m_bar), 0, robust_only=True)
    add("(46)", "|eta_2(k)| <= F2", F2, _ratio(eta_2, F2), 0, robust_only=True)
    if n > d:
        outside = np.abs(s[:-d]) > region  # (49)
        idx = np.nonzero(outside)[0]
        dec = _ratio(s[d:][idx], np.abs(s[:-d][idx]))
        add("(45)-(49)", f"|s(k+d)| < |s(k)| where |s(k)| > F2 + eta0/2 = {region:.6g}", region,
            dec, 0, robust_only=True, strict=True,
            detail=f"{idx.size} steps in the region (49)")
        if idx.size:
            checks[-1] = _with_step(checks[-1], int(idx[int(np.argmax(dec))]))
    # a run that diverged never reaches the steady state: the steady bounds fail there
    s_steady = s[steady] if not trace.diverged else np.array([np.inf])
    at = steady.start if not trace.diverged else (trace.diverged_at or 0)
    add("(57)", "steady |s(k)| <= F2/(1-|lambda|)", band, _ratio(s_steady, band), at,
        robust_only=True)
    add("(58)", "steady |s(k)| < Phi", Phi, _ratio(s_steady, Phi), at, robust_only=True,
        strict=True)
    if trace.diverged:
        checks.append(BoundCheck(ref="Proposition 3", statement="m(k), u(k), y(k) bounded",
                                 plant=trace.plant, controller=trace.controller, bound=m_bar,
                                 worst_ratio=math.inf, worst_step=trace.diverged_at,
                                 status=CheckStatus.VIOLATED, claimed=certified and a2 and robust,
                                 detail="the run diverged"))
    return tuple(checks)


def _with_step(check: BoundCheck, step: int) -> BoundCheck:
    import dataclasses

    return dataclasses.replace(check, worst_step=step)


def lmi_crosscheck(trace: Trace, result: SetResult, D1: Sequence[object]) -> tuple[BoundCheck, ...]:
    """The LMI certificate's bounds of one set (``result``, a certified
    :class:`~slidecert.analysis.lmi.certificate.SetResult`) against a run of a member of
    that set, over the whole run: |y - y_m| <= ``tracking_error``, the true
    |s| = |D1 (y - y_m)| <= ``s_ultimate`` (not the controller's measured s when the run
    has output noise) and |u| <= ``u_bound``.  Each is claimed (the certificate holds for
    every member, every step and every w, n within the spec's ``[disturbance]``); a bound
    the set does not have is left out.  A diverged run violates each."""
    n = trace.diverged_at if trace.diverged_at is not None else len(trace.k)
    e = np.nan_to_num(trace.e[:n], nan=np.inf)
    s_true = np.convolve(e, np.asarray([float(c) for c in D1]))[:n]  # type: ignore[arg-type]
    out = []
    for ref, statement, bound, obs in (
            ("LMI |e|", "|y(k) - y_m(k)| <= E", result.tracking_error, e),
            ("LMI |s|", "|D1 (y - y_m)(k)| <= S", result.s_ultimate, s_true),
            ("LMI |u|", "|u(k)| <= U", result.u_bound, np.nan_to_num(trace.u[:n], nan=np.inf))):
        if bound is None:
            continue
        b = float(bound)
        ratio = _ratio(obs, b) if not trace.diverged else np.array([np.inf])
        k = int(np.argmax(ratio)) if ratio.size else 0
        worst = float(ratio[k]) if ratio.size else 0.0
        out.append(BoundCheck(ref=ref, statement=statement, plant=trace.plant,
                              controller=trace.controller, bound=b, worst_ratio=worst,
                              worst_step=k if ratio.size else None, claimed=True,
                              status=(CheckStatus.HOLDS if worst <= 1.0 + RATIO_SLACK
                                      else CheckStatus.VIOLATED),
                              detail=f"set {result.name!r}, disturbance "
                                     f"{trace.disturbance.value}"))
    return tuple(out)

