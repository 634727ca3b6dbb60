"""The certificate of the paper's chain (``certify --method paper``).

Every number comes from the sympy expressions of :mod:`.bounds` and :mod:`.conditions`,
evaluated exactly (rationals and square roots) except Y* = sup|D1 y_m|, which is
computed from the floating-point reference; margins are judged at 30 digits with a
tolerance that accounts for that, and a decided sign is then proved by an interval
enclosure of the exact margin (:mod:`~slidecert.analysis.exact.interval`), or the condition is left undecided.
The conditions decide ``conditions_hold``: ``True`` when every required condition holds
by a margin the numbers resolve, ``False`` when one fails by such a margin (the verdict
is ``refuted``), ``None`` otherwise (``inconclusive``).  What the certificate rests on
(the paper's claims it uses) is recorded in ``rests_on``; the audit decides those, and
:func:`chain_verdict` combines both into ``verdict``: ``certified`` only when the
conditions hold *and* every claim the chain rests on ``holds``; ``conditions hold, chain
unsound`` when the conditions hold but a claim is ``typo``, ``invalid``, ``undecided`` or
missing from the audit; ``conditions hold, chain not audited`` when no audit was
attached (:func:`certify` alone; :func:`with_audit` attaches one).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np
import sympy as sp

from slidecert.analysis.chain import bounds as bd
from slidecert.analysis.chain import conditions as cd
from slidecert.analysis.chain.exponential import ExponentialBound, max_pole_modulus, prop3_bounds
from slidecert.analysis.exact.interval import certain_sign
from slidecert.analysis.exact.poly import Poly, poly_mul
from slidecert.analysis.model.diophantine import Diophantine, norm, solve_diophantine
from slidecert.analysis.model.paper_values import printed_beside
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import y_star_sup
from slidecert.analysis.model.spec import Spec
from slidecert.errors import SpecError
from slidecert.vocabulary.statuses import MuSource
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["NU2_FORMS", "Certificate", "certify", "chain_verdict", "with_audit"]

NU2_FORMS = {"derived": (bd.nu_2_derived, "(A.15).1"), "printed": (bd.nu_2_printed, "(22)")}
"""ν2 forms: name -> (expression, equation it comes from)."""

REL_TOL = 1e-12
"""Margins smaller than this (relative to the compared terms) are not trusted: Y* is a float."""

_CHAIN_CLAIMS = ("(2)", "(6)", "(7)", "(21)", "Proposition 2", "(30)", "Proposition 3", "(31)",
                 "(32)", "(33)", "(35)", "(36)", "(40)", "(41)", "(42)", "(43)", "(45)", "(46)",
                 "(47)", "(48)", "(49)", "(50)", "(51)", "(52)", "(53)", "(54)", "(56)", "(57)",
                 "(58)", "Theorem")


@dataclass(frozen=True, slots=True, kw_only=True)
class Certificate:
    """Frozen result of the paper's certificate chain for one spec."""

    method: str
    plant: Plant
    D1: Poly
    diophantine: Diophantine
    norm: int | str
    rho_1: sp.Expr
    rho_2: sp.Expr
    nu_1_printed: sp.Expr
    nu_1_derived: sp.Expr
    nu_2_printed: sp.Expr
    nu_2_derived: sp.Expr
    nu_2_form: str
    nu_2: sp.Expr
    Prop1_printed: sp.Expr
    Prop1_derived: sp.Expr
    K_m1: sp.Expr
    Km1_exponent: int
    sigma: Fraction
    sigma_p: Fraction
    exponential_D1: ExponentialBound
    exponential_inverse: ExponentialBound
    K_p: Fraction
    d0_max: sp.Expr
    mu0: sp.Expr
    mu: sp.Expr
    mu_source: MuSource
    d0: sp.Expr
    Y_star: float
    C_l1: sp.Expr
    m_bar: sp.Expr
    F2: sp.Expr
    K: Fraction
    Phi: Fraction
    eta0: sp.Expr
    lambda_: Fraction
    s_decrease_region: sp.Expr  # (49): |s| > F2 + eta0/2
    steady_band: sp.Expr
    mu_max_design: sp.Expr  # sup of mu for which this design passes (47), (47) corrected, (58)
    conditions: tuple[cd.Condition, ...]
    conditions_hold: bool | None  # every required condition holds (None: not resolved)
    verdict: Verdict  # chain_verdict(conditions_hold, rests_on, rests_on_verdicts)
    rests_on: tuple[str, ...]
    rests_on_verdicts: tuple[tuple[str, str], ...] = ()  # (ref, audit verdict), when audited
    notes: tuple[str, ...] = field(default=())

    def __json__(self) -> dict[str, object]:
        """The document of ``certify --json`` in raw values (``slidecert.jsonout`` converts
        them): the ν forms grouped with their equations, the plant's poles and zeros, the
        paper's printed numbers beside the recomputed ones."""
        def exponential(e: ExponentialBound) -> dict[str, object]:
            return {"K_p": e.K_p, "sigma_p": e.sigma_p, "minimal": e.minimal,
                    "pole_modulus": e.pole_modulus}

        p = self.plant
        return {
            "method": self.method,
            "plant": {"A": p.A, "B": p.B, "d": p.d, "n": p.n, "m": p.m, "Ts": p.Ts,
                      "poles": p.poles(), "zeros": p.zeros(), "notes": p.notes},
            "D1": self.D1,
            "diophantine": {"S1": self.diophantine.S1, "R1": self.diophantine.R1},
            "theta_1": self.diophantine.theta_1,
            "theta_2": self.diophantine.theta_2,
            "theta_d": self.diophantine.theta_d,
            "theta_7": self.diophantine.theta_7,
            "norm": self.norm,
            "rho_1": self.rho_1,
            "rho_2": self.rho_2,
            "nu_1": {"printed": self.nu_1_printed, "derived": self.nu_1_derived,
                     "printed_ref": "(5)", "derived_ref": "(A.4)"},
            "nu_2": {"printed": self.nu_2_printed, "derived": self.nu_2_derived,
                     "printed_ref": "(22)", "derived_ref": "(A.15).1", "used": self.nu_2_form},
            "K_m1": self.K_m1,
            "Km1_exponent": self.Km1_exponent,
            "Prop1": {"printed": self.Prop1_printed, "derived": self.Prop1_derived},
            "sigma": self.sigma,
            "exponential": {"inverse": exponential(self.exponential_inverse),
                            "D1": exponential(self.exponential_D1)},
            "K_p": self.K_p,
            "sigma_p": self.sigma_p,
            "d0_max": self.d0_max,
            "mu0": self.mu0,
            "mu": self.mu,
            "mu_source": self.mu_source,
            "d0": self.d0,
            "Y_star": self.Y_star,
            "C_l1": self.C_l1,
            "m_bar": self.m_bar,
            "F2": self.F2,
            "K": self.K,
            "Phi": self.Phi,
            "eta0": self.eta0,
            "lambda": self.lambda_,
            "s_decrease_region": self.s_decrease_region,
            "steady_band": self.steady_band,
            "mu_max_design": self.mu_max_design,
            "conditions": self.conditions,
            "conditions_hold": self.conditions_hold,
            "verdict": self.verdict,
            "paper_printed": [{"name": name, "printed": printed, "recomputed": value}
                              for name, printed, value in printed_beside(self.plant)],
            "rests_on": self.rests_on,
            "rests_on_verdicts": [{"ref": r, "verdict": v} for r, v in self.rests_on_verdicts],
            "notes": self.notes,
        }

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        failed = tuple(c.ref for c in self.conditions if c.required and c.holds is not True)
        return short_repr(self, "verdict", "conditions_hold", ("failed", failed), "nu_2", "K_p",
                          "sigma_p", "mu0", "mu", "F2", "steady_band", "mu_max_design")

    def _repr_html_(self) -> str:
        """The verdict (coloured), the key numbers and every condition, for Jupyter."""
        from slidecert.display import certificate_html

        return certificate_html(self)


def _rat(x: Fraction | int) -> sp.Rational:
    return bd.to_sympy(Fraction(x))  # type: ignore[return-value]


def _num(x: sp.Expr) -> float:
    val = sp.N(x, 30)
    if val.is_infinite or val == sp.zoo:
        return float("inf") if val.is_positive or val == sp.oo else float("-inf")
    return float(val)


def _condition(ref: str, values: dict[sp.Symbol, sp.Expr], detail: str, *,
               required: bool = True, scale: float | None = None) -> cd.Condition:
    """Evaluate the relation ``cd.RELATIONS[ref]``; margin > 0 when it holds."""
    lhs_expr, op, rhs_expr = cd.RELATIONS[ref]
    lhs_v, rhs_v = lhs_expr.subs(values), rhs_expr.subs(values)
    left, right = _num(lhs_v), _num(rhs_v)
    margin = right - left if op == "<" else left - right
    if not np.isfinite(margin):
        holds: bool | None = bool(margin > 0)
    else:
        tol = REL_TOL * (scale if scale is not None else max(abs(left), abs(right), 1e-300))
        holds = None if abs(margin) <= tol else bool(margin > 0)
        # the float decision stands only if an interval enclosure of the exact margin
        # proves its sign (a 30-digit float is an estimate, not a proof)
        if holds is not None:
            exact = rhs_v - lhs_v if op == "<" else lhs_v - rhs_v
            if certain_sign(exact) != (1 if holds else -1):
                holds = None
    return cd.Condition(ref=ref, statement=cd.relation_latex(ref), holds=holds, margin=margin,
                        detail=detail, required=required)


def default_sigma_p(plant: Plant, D1: Poly) -> Fraction:
    """σ_p halfway between the largest pole modulus of 1/D1, A/(D1 B) and 1 (a rational)."""
    r = max(max_pole_modulus(D1), max_pole_modulus(poly_mul(D1, plant.B)))
    return Fraction(r + (1 - r) / 2).limit_denominator(10**6)


def certify(spec: Spec, *, method: str = "paper", nu_2_form: str = "derived",
            sigma_p: Fraction | None = None) -> Certificate:
    """Run the paper's certificate chain on a spec (see the module docstring)."""
    if method != "paper":
        raise SpecError("method", f"method={method!r}: only 'paper' is available in this version")
    if nu_2_form not in NU2_FORMS:
        raise SpecError("nu_2_form", f"nu_2_form={nu_2_form!r}: one of {', '.join(NU2_FORMS)}")
    plant: Plant = spec.plant
    design = spec.design
    unc = spec.uncertainty
    D1 = design.D1
    dio = solve_diophantine(plant, D1)
    notes: list[str] = list(plant.notes)

    # A3, A4: rho_1 >= ||theta_1||, rho_2 >= ||theta_d||
    rho_1_nom, rho_2_nom = norm(dio.theta_1, unc.norm), norm(dio.theta_d, unc.norm)
    rho_1 = _rat(unc.rho_1) if unc.rho_1 is not None else rho_1_nom
    rho_2 = _rat(unc.rho_2) if unc.rho_2 is not None else rho_2_nom
    if unc.rho_1 is not None and bool(rho_1 < rho_1_nom):
        raise SpecError("uncertainty.rho1", f"rho1={float(rho_1):g} < ||theta_1||="
                        f"{float(rho_1_nom):.6g}: assumption A3 is broken for the nominal model")
    if unc.rho_2 is not None and bool(rho_2 < rho_2_nom):
        raise SpecError("uncertainty.rho2", f"rho2={float(rho_2):g} < ||theta_d||="
                        f"{float(rho_2_nom):.6g}: assumption A4 is broken for the nominal model")
    if rho_2 == 0:
        rho_2 = rho_2_nom
    vals = {"n": plant.n, "m": plant.m, "d": plant.d, "sigma": unc.sigma,
            "rho_1": rho_1, "rho_2": rho_2}
    nu = {name: bd.evaluate(expr, **vals) for name, expr in
          (("nu_1_printed", bd.nu_1_printed), ("nu_1_derived", bd.nu_1_derived),
           ("nu_2_printed", bd.nu_2_printed), ("nu_2_derived", bd.nu_2_derived))}
    nu_2_expr, nu_2_ref = NU2_FORMS[nu_2_form]
    nu_2 = bd.evaluate(nu_2_expr, **vals)
    K_m1 = bd.evaluate(bd.K_m1, **vals)
    exponent = int(bd.evaluate(bd.Km1_exponent_printed, **vals))

    # Proposition 3: one pair (K_p, sigma_p) for 1/D1 and A/(D1 B)
    sp_used = sigma_p if sigma_p is not None else unc.sigma_p
    if sp_used is None:
        sp_used = default_sigma_p(plant, D1)
        notes.append(f"sigma_p={float(sp_used):.6g} chosen halfway between the largest pole "
                     "modulus and 1 (give uncertainty.sigma_p, or run `slidecert search`)")
    try:
        e_D1, e_inv = prop3_bounds(plant.A, plant.B, D1, sp_used)
    except ValueError as exc:
        raise SpecError("uncertainty.sigma_p", f"{exc} (Proposition 3 needs sigma_p above "
                        "every pole of 1/D1 and A/(D1 B))") from None
    Kp = max(e_D1.K_p, e_inv.K_p)

    base = {cd.K_p: _rat(Kp), cd.sigma_p: _rat(sp_used), bd.sigma: _rat(unc.sigma),
            cd.nu_2: nu_2}
    d0_max = cd.d0_max.subs(base)
    mu0 = cd.mu0_expr.subs(base)
    if unc.mu is not None:
        mu_val: sp.Expr = _rat(unc.mu)
        mu_source = MuSource.SPEC
    else:
        mu_val = mu0 / 2
        mu_source = MuSource.HALF_MU0
    d0_val = nu_2 * mu_val  # Proposition 2: d0 = nu_2 mu
    base[cd.d0] = d0_val
    base[cd.mu] = mu_val
    C_l1 = cd.C_l1.subs(base)

    Y_star = y_star_sup(D1, spec.reference)  # Y* = sup |y*|, y* = D1 y_m over the run
    base[cd.Y_star] = sp.Rational(Fraction(Y_star).numerator, Fraction(Y_star).denominator)
    base[cd.K] = _rat(design.K)
    base[cd.Phi] = _rat(design.Phi)
    stable_chain = bool(_num(C_l1) > 0)
    m_bar = cd.m_bar_expr.subs(base) if stable_chain else sp.oo
    F2 = cd.F2_expr.subs(base) if stable_chain else sp.oo
    base[cd.F2] = F2
    lam = design.lambda_
    eta0 = cd.eta0_expr.subs(base)
    band = cd.band_expr.subs({cd.F2: F2, cd.lambda_: _rat(lam)}) if abs(lam) < 1 else sp.oo
    Phi_s = _rat(design.Phi)

    base[cd.lambda_] = _rat(lam)
    conds = [
        _condition("(42)", base, f"d0 = nu_2 mu = {_num(d0_val):.6g}, d0_max = {_num(d0_max):.6g} "
                   f"(mu = {_num(mu_val):.6g}, mu0 = {_num(mu0):.6g})"),
        _condition("(41)", base, f"C_l(1) = {_num(C_l1):.6g}: the comparison system (36)-(40) "
                   "is stable", scale=_num((1 - _rat(unc.sigma)) * (1 - _rat(sp_used)))),
        _condition("(47)", base, f"K = {float(design.K):g}, F2 = nu_2 mu m_bar = {_num(F2):.6g} "
                   f"(46), m_bar = {_num(m_bar):.6g} (36)"),
        _condition("(47) corrected", base, f"2 Phi - F2 = {_num(2 * Phi_s - F2):.6g}: |s| "
                   "decreases for every |s| >= Phi (the printed second condition, "
                   "K > 2|s_i(k)| - F2, has the inequality reversed)"),
        _condition("(47) printed", base, "the second condition of (47) as printed, at "
                   "|s_i(k)| = Phi; shown for information, the audit decides it", required=False),
        _condition("(48)", base, f"eta0 = K - F2 = {_num(eta0):.6g}", scale=float(design.K)),
        _condition("(53)", base, f"lambda = 1 - K/Phi = {float(lam):g} (51)"),
        _condition("(58)", base, f"steady band F2/(1-|lambda|) = {_num(band):.6g} (57), "
                   f"Phi = {float(design.Phi):g}"),
    ]
    mu_design = _mu_max_design(base)
    required = [c for c in conds if c.required]
    conditions_hold = (False if any(c.holds is False for c in required) else
                       True if all(c.holds is True for c in required) else None)
    if design.lambda_given is not None:
        notes.append(f"lambda={float(design.lambda_given):g} as given agrees with (51)")
    rests_on = tuple(sorted({*_CHAIN_CLAIMS, nu_2_ref, "Proposition 1"}, key=_ref_key))
    return Certificate(
        method="paper", plant=plant, D1=D1, diophantine=dio, norm=unc.norm,
        rho_1=rho_1, rho_2=rho_2, nu_1_printed=nu["nu_1_printed"],
        nu_1_derived=nu["nu_1_derived"], nu_2_printed=nu["nu_2_printed"],
        nu_2_derived=nu["nu_2_derived"], nu_2_form=nu_2_form, nu_2=nu_2,
        Prop1_printed=bd.evaluate(bd.Prop1_bound_printed, **vals),
        Prop1_derived=bd.evaluate(bd.Prop1_bound_derived, **vals), K_m1=K_m1,
        Km1_exponent=exponent, sigma=unc.sigma, sigma_p=sp_used, exponential_D1=e_D1,
        exponential_inverse=e_inv, K_p=Kp, d0_max=d0_max, mu0=mu0, mu=mu_val,
        mu_source=mu_source, d0=d0_val, Y_star=Y_star, C_l1=C_l1, m_bar=m_bar, F2=F2,
        K=design.K, Phi=design.Phi, eta0=eta0, lambda_=lam,
        s_decrease_region=cd.s_region_expr.subs(base) if stable_chain else sp.oo,
        steady_band=band,
        mu_max_design=mu_design, conditions=tuple(conds), conditions_hold=conditions_hold,
        verdict=chain_verdict(conditions_hold, rests_on, None), rests_on=rests_on,
        notes=tuple(notes))


def chain_verdict(conditions_hold: bool | None, rests_on: tuple[str, ...],
                  audited: Mapping[str, str] | None) -> Verdict:
    """The verdict of the chain: its conditions, and the audit of the claims it rests on.

    Parameters
    ----------
    conditions_hold
        Whether every required condition (41)-(58) holds (``None``: not resolved).
    rests_on
        The paper's claims the chain uses.
    audited
        The audit's verdict (``"holds"``, ``"typo"``, ``"invalid"``, ``"undecided"``) of
        each claim, or ``None`` when the claims were not audited.

    Returns
    -------
    ``refuted`` when a condition fails, ``inconclusive`` when one is not resolved; when
    they all hold, ``certified`` only if every claim in ``rests_on`` holds, ``conditions
    hold, chain unsound`` if one does not (or the audit has no verdict for it), and
    ``conditions hold, chain not audited`` without an audit.
    """
    if conditions_hold is None:
        return Verdict.INCONCLUSIVE
    if not conditions_hold:
        return Verdict.REFUTED
    if audited is None:
        return Verdict.NOT_AUDITED
    if all(audited.get(ref) == "holds" for ref in rests_on):
        return Verdict.CERTIFIED
    return Verdict.CHAIN_UNSOUND


def with_audit(cert: Certificate, audited: Mapping[str, str]) -> Certificate:
    """``cert`` with the audit's verdicts of the claims it rests on, and its verdict decided
    by :func:`chain_verdict`."""
    return replace(cert, rests_on_verdicts=tuple(audited.items()),
                   verdict=chain_verdict(cert.conditions_hold, cert.rests_on, audited))


def _mu_max_design(base: dict[sp.Symbol, sp.Expr]) -> sp.Expr:
    """Largest mu (a supremum) for which the design passes every condition on F2.

    (47), (47) corrected and (58) each cap F2 (they are linear in it); F2 of (46) increases
    with mu (d0 = nu_2 mu); the cap solved for mu is the answer (0 if nothing passes).
    """
    fixed = {k: v for k, v in base.items() if k not in (cd.F2, cd.mu, cd.d0)}
    caps = []
    for ref in ("(47)", "(47) corrected", "(58)"):
        lhs, _, rhs = cd.RELATIONS[ref]
        caps += sp.solve(sp.Eq((lhs - rhs).subs(fixed), 0), cd.F2)
    if not caps:
        return sp.Integer(0)
    F2_cap = min(caps, key=_num)
    if _num(F2_cap) <= 0:
        return sp.Integer(0)
    F2_of_mu = cd.F2_expr.subs({cd.d0: cd.nu_2 * cd.mu}).subs(fixed)  # Proposition 2
    sols = [s for s in sp.solve(sp.Eq(F2_of_mu, F2_cap), cd.mu) if _num(s) > 0]
    return min(sols, key=_num) if sols else sp.Integer(0)


def _ref_key(ref: str) -> tuple[int, float, str]:
    import re

    mnum = re.match(r"\((A\.)?(\d+)\)", ref)
    if mnum:
        return (1 if mnum.group(1) else 0, float(mnum.group(2)), ref)
    return (2, 0.0, ref)
