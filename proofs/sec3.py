"""Claims of Section 3: the control laws, Propositions 2 and 3, the Theorem, (23)-(58).

The checkers live in :mod:`.sec3_algebra` (identities, sat, the m̄ recursion),
:mod:`.sec3_sliding` ((44)-(58), the Theorem) and :mod:`.sec3_loops` (exact closed-loop
runs for (30)-(33) and the Propositions).

References
----------
S. H. Cho, Eqs. (23)-(58), Propositions 2-3, Theorem.
"""

from __future__ import annotations

import sympy as sp

from .checks import identity_claim, well_formed
from .claims import Claim, Kind, LaterUse
from .lemma import Statement, lemma
from .sec3_algebra import (
    _both,
    _eq24_1,
    _eq29,
    _eq35,
    _eq36,
    _eq37,
    _eq39,
    _eq40,
    _eq43,
    _eq52,
    _jury,
    _law_identity,
    _self_reference,
)
from .sec3_loops import _eq30, _eq31, _eq32, _eq33, _prop2, _prop3
from .sec3_sliding import _eq49, _eq54, _eq55, _eq56, _eq57, _eq58, _theorem
from .sec3_symbols import EQ41, EQ42, F_2, ORDER_FREE, K, Phi, eta_0, eta_2, lam, s, sat

__all__ = ["claims"]


def claims() -> list[Claim]:
    """The claims of Section 3."""
    dV = sp.Abs(s + eta_2 - K * sp.sign(s)) - sp.Abs(s)  # (45)
    ws = {"y", "y_m", "k", "d", "D1", "q", "s", "V", "u", "K", "Phi", "F_2", "eta_2", "nu_2",
          "mu", "m", "lambda", "eta_0", "r_star", "K_p", "sigma_p", "y_star"}
    Sy = sp.Symbol
    return [
        Claim(ref="(23)", kind=Kind.DEFINITION,
              statement=r"D_1(z^{-1})[y(k+d) - y_m(k+d)] = 0",
              check=lambda: well_formed(Sy("D1") * (Sy("y") - Sy("y_m")), ws)),
        Claim(ref="(24).1", kind=Kind.IDENTITY, uses=("(7)", "(23)"),
              statement=r"u(k) = \frac{1}{b_0}[D_1 y_m(k+d) - \bar\theta_2^T\bar\phi_2(k)]"
                        r"\ \Rightarrow\ (23)\ \text{when } \eta_2 = 0",
              check=lambda: identity_claim(_eq24_1, None, None, grid=ORDER_FREE,
                                           what="(24) into (7):")),
        Claim(ref="(24).2", kind=Kind.IDENTITY, uses=("(24).1", "(6)"),
              statement=r"u(k) = \frac{A}{D_1 B}y^*(k+d)\ (\eta = 0)",
              check=lambda: identity_claim(_law_identity("24"), None, None,
                                           what="second line of (24), η = 0:")),
        Claim(ref="(24)", kind=Kind.IDENTITY, uses=("(24).1", "(24).2"),
              statement=r"\text{both lines of (24)}",
              check=lambda: _both("(24)", identity_claim(_eq24_1, None, None, grid=ORDER_FREE),
                                  identity_claim(_law_identity("24"), None, None))),
        Claim(ref="(25)", kind=Kind.DEFINITION, statement=r"\bar\theta_2^T = [b_0, \bar\theta_2^T]",
              check=lambda: _self_reference(True)),
        Claim(ref="(26)", kind=Kind.DEFINITION, statement=r"\bar\phi_2^T(k) = [u(k), \bar\phi_2^T(k)]",
              check=lambda: _self_reference(True)),
        Claim(ref="(27)", kind=Kind.DEFINITION, statement=r"s(k) = D_1(z^{-1})[y(k) - y_m(k)]",
              check=lambda: well_formed(Sy("s") - Sy("D1") * (Sy("y") - Sy("y_m")), ws)),
        Claim(ref="(28).1", kind=Kind.IDENTITY, uses=("(7)", "(27)"),
              statement=r"u(k) = \frac{1}{b_0}[s(k) + D_1 y_m(k+d) - \bar\theta_2^T\bar\phi_2(k)"
                        r" - K\,\mathrm{sat}(s(k)/\Phi)]\ \Rightarrow\ (43)",
              check=lambda: identity_claim(_eq43, None, None, grid=ORDER_FREE,
                                           what="(28) into (7):")),
        Claim(ref="(28).2", kind=Kind.IDENTITY, uses=("(28).1", "(6)"),
              later_use=LaterUse.PRINTED,
              statement=r"u(k) = \frac{A}{D_1 B}[s(k) + y^*(k+d) - K\,\mathrm{sat}(s(k)/\Phi)]",
              check=lambda: identity_claim(_law_identity("28"), _law_identity("corrected"),
                                           "u(k) = A/(D1 B) [s(k) + y*(k+d) - K sat - R1 η(k)]",
                                           what="second line of (28) with η != 0:")),
        Claim(ref="(28)", kind=Kind.IDENTITY, uses=("(28).1", "(28).2"),
              later_use=LaterUse.PRINTED, statement=r"\text{both lines of (28)}",
              check=lambda: _both("(28)", identity_claim(_eq43, None, None, grid=ORDER_FREE),
                                  identity_claim(_law_identity("28"), _law_identity("corrected"),
                                                 "second line: u(k) = A/(D1 B) [s(k) + y*(k+d) "
                                                 "- K sat - R1 η(k)]"))),
        Claim(ref="(29)", kind=Kind.DEFINITION,
              statement=r"\mathrm{sat}(s/\Phi) = 1\ (\phi \le s),\ s/\Phi\ (|s| < \Phi),\ -1\ "
                        r"(s \le -\Phi)",
              check=_eq29),
        Claim(ref="(30)", kind=Kind.IDENTITY, uses=("(27)", "(28).1", "(21)", "(22)"),
              later_use=LaterUse.PRINTED,
              statement=r"|s(k)| = |\eta_2(k)| \le \nu_2\mu m(k) \le d_0 m(k)\ "
                        r"\text{(robust loop (1), (28))}",
              check=_eq30),
        Claim(ref="Proposition 2", kind=Kind.IMPLICATION, uses=("(30)",),
              later_use=LaterUse.PRINTED,
              statement=r"\forall d_0>0\ \exists\mu_0>0\ \forall \mu\in[0,\mu_0],\ \forall "
                        r"\text{initial conditions}: |s(k)| \le d_0 m(k)",
              check=_prop2),
        Claim(ref="(31)", kind=Kind.INEQUALITY, uses=("(27)",),
              statement=r"|y(k-1)| \le \frac{K_p}{1-\sigma_p z^{-1}}\{|s(k-1)| + |y^*(k-1)|\}",
              check=_eq31),
        Claim(ref="(32)", kind=Kind.INEQUALITY, uses=("(28).2",),
              statement=r"|u(k-1)| \le \frac{K_p}{1-\sigma_p z^{-1}}\{|s(k-1)| + |y^*(k+d-1)| + K\}",
              check=_eq32),
        Claim(ref="(33)", kind=Kind.INEQUALITY, uses=("(2)", "(31)", "(32)", "Proposition 2"),
              later_use=LaterUse.PRINTED,
              statement=r"m(k) \le \sigma m(k-1) + \frac{K_p}{1-\sigma_p z^{-1}}\{d_0 m(k-1) + "
                        r"|y^*(k-1)|\} + \frac{K_p}{1-\sigma_p z^{-1}}\{d_0 m(k-1) + |y^*(k+d-1)| + K\}",
              check=_eq33),
        Claim(ref="(34)", kind=Kind.DEFINITION,
              statement=r"r^*(k) = \frac{K_p}{1-\sigma_p z^{-1}}\{|y^*(k-1)| + |y^*(k+d-1)| + K\}",
              check=lambda: well_formed(Sy("r_star") - Sy("K_p") / (1 - Sy("sigma_p") * Sy("q"))
                                        * (Sy("y_star") + Sy("K")), ws)),
        Claim(ref="(35)", kind=Kind.IDENTITY, uses=("(33)", "(34)"),
              statement=r"m(k) \le \sigma m(k-1) + \frac{2K_p d_0}{1-\sigma_p z^{-1}}m(k-1) + r^*(k)",
              check=lambda: identity_claim(_eq35, None, None, grid=ORDER_FREE,
                                           what="right side of (33) = right side of (35):")),
        Claim(ref="(36)", kind=Kind.IMPLICATION, uses=("(35)",),
              statement=r"\bar m(k) = \sigma\bar m(k-1) + \frac{2K_p d_0}{1-\sigma_p z^{-1}}"
                        r"\bar m(k-1) + r^*(k)\ \text{bounds } m(k)",
              check=_eq36),
        Claim(ref="(37)", kind=Kind.IDENTITY, uses=("(36)",),
              statement=r"(1-\sigma z^{-1})\bar m(k) = r^*(k) + \frac{2K_p d_0 z^{-1}}"
                        r"{1-\sigma_p z^{-1}}\bar m(k)",
              check=lambda: identity_claim(_eq37, None, None, grid=ORDER_FREE,
                                           what="(36) rearranged:")),
        Claim(ref="(38)", kind=Kind.DEFINITION,
              statement=r"\bar u(k) = r^*(k) + \frac{2K_p d_0 z^{-1}}{1-\sigma_p z^{-1}}\bar m(k)",
              check=lambda: well_formed(Sy("u") - Sy("r_star") - Sy("K_p") * Sy("q") * Sy("m"),
                                        ws)),
        Claim(ref="(39)", kind=Kind.IDENTITY, uses=("(37)", "(38)"),
              statement=r"\bar m(k) = \frac{1}{1-\sigma z^{-1}}\bar u(k)",
              check=lambda: identity_claim(_eq39, None, None, grid=ORDER_FREE,
                                           what="(38), (39) give (37):")),
        Claim(ref="(40)", kind=Kind.IDENTITY, uses=("(38)", "(39)"),
              statement=r"C_l(z^{-1}) = (1-\sigma z^{-1})(1-\sigma_p z^{-1}) - 2K_p d_0 z^{-1}",
              check=lambda: identity_claim(_eq40, None, None, grid=ORDER_FREE,
                                           what="characteristic polynomial of (38), (39):")),
        Claim(ref="(41)", kind=Kind.IMPLICATION, uses=("(40)",),
              statement=r"(1-\sigma)(1-\sigma_p) - 2K_p d_0 > 0 \Rightarrow \bar m\ "
                        r"\text{bounded (roots of (40) inside the unit circle)}",
              check=_jury),
        Claim(ref="(42)", kind=Kind.IMPLICATION, uses=("(41)",),
              statement=r"2K_p d_0 < (1-\sigma)(1-\sigma_p) \Leftrightarrow (41)",
              check=lambda: lemma(Statement(hypotheses=(), conclusion=sp.And(
                  sp.Implies(EQ42, EQ41), sp.Implies(EQ41, EQ42))),
                  what="(42) is (41) rearranged")),
        Claim(ref="(43)", kind=Kind.IDENTITY, uses=("(7)", "(27)", "(28).1"),
              statement=r"s(k+d) = s(k) + \eta_2(k+d) - K\,\mathrm{sat}(s(k)/\Phi)",
              check=lambda: identity_claim(_eq43, None, None, grid=ORDER_FREE,
                                           what="(27), (28) into (7):")),
        Claim(ref="(44)", kind=Kind.DEFINITION, statement=r"V(k) = |s(k)|",
              check=lambda: well_formed(Sy("V") - sp.Abs(Sy("s")), ws)),
        Claim(ref="(45)", kind=Kind.IDENTITY, uses=("(43)", "(44)"),
              statement=r"|s| \ge \Phi \Rightarrow \Delta V = |s + \eta_2 - K\,\mathrm{sgn}(s)| - |s|",
              check=lambda: lemma(Statement(
                  hypotheses=(sp.Abs(s) >= Phi,),
                  conclusion=sp.Eq(sp.Abs(s + eta_2 - K * sat(s)) - sp.Abs(s), dV)),
                  what="sat = sgn outside the boundary layer")),
        Claim(ref="(46)", kind=Kind.DEFINITION, uses=("(21)", "(22)", "Proposition 3"),
              statement=r"|\eta_2(k)| \le \nu_2\mu m(k) \le F_2",
              check=lambda: well_formed(Sy("nu_2") * Sy("mu") * Sy("m") - Sy("F_2"), ws)),
        Claim(ref="(47)", kind=Kind.IMPLICATION, uses=("(45)", "(46)"),
              statement=r"K > F_2,\ K > 2|s| - F_2 \Rightarrow \Delta V < 0",
              check=lambda: lemma(
                  Statement(hypotheses=(sp.Abs(s) >= Phi, sp.Abs(eta_2) <= F_2, K > F_2,
                                        K > 2 * sp.Abs(s) - F_2), conclusion=dV < 0),
                  Statement(hypotheses=(sp.Abs(s) >= Phi, sp.Abs(eta_2) <= F_2, K > F_2,
                                        K < 2 * sp.Abs(s) - F_2), conclusion=dV < 0),
                  what="both conditions of (47) make ΔV < 0")),
        Claim(ref="(47).1", kind=Kind.IMPLICATION, uses=("(45)", "(46)"),
              statement=r"K > F_2 \Rightarrow s + \eta_2 - K < s\ (s \ge \Phi)",
              check=lambda: lemma(Statement(
                  hypotheses=(s >= Phi, sp.Abs(eta_2) <= F_2, K > F_2),
                  conclusion=s + eta_2 - K < s), what="K > F2: s(k+d) < s(k) above the layer")),
        Claim(ref="(47).2", kind=Kind.IMPLICATION, uses=("(45)", "(46)"),
              statement=r"K > 2|s| - F_2 \Rightarrow s + \eta_2 - K > -s\ (s \ge \Phi)",
              check=lambda: lemma(
                  Statement(hypotheses=(s >= Phi, sp.Abs(eta_2) <= F_2, K > 2 * s - F_2),
                            conclusion=s + eta_2 - K > -s),
                  Statement(hypotheses=(s >= Phi, sp.Abs(eta_2) <= F_2, K < 2 * s - F_2),
                            conclusion=s + eta_2 - K > -s),
                  what="second condition of (47): no overshoot below -s")),
        Claim(ref="(48)", kind=Kind.DEFINITION, uses=("(47).1",),
              statement=r"K = F_2 + \eta_0",
              check=lambda: lemma(Statement(hypotheses=(sp.Eq(K, F_2 + eta_0),),
                                            conclusion=K > F_2),
                                  what="(48) with η0 > 0 meets (47).1")),
        Claim(ref="(49)", kind=Kind.IMPLICATION, uses=("(43)", "(45)", "(47)", "(48)"),
              statement=r"|s| > F_2 + \eta_0/2 \Rightarrow \Delta V < 0\ \text{for (43) (with sat)}",
              check=_eq49),
        Claim(ref="(50)", kind=Kind.IDENTITY, uses=("(43)",),
              statement=r"|s| < \Phi \Rightarrow s(k+d) = (1 - K/\Phi)s(k) + \eta_2(k+d)",
              check=lambda: lemma(Statement(
                  hypotheses=(sp.Abs(s) < Phi,),
                  conclusion=sp.Eq(s + eta_2 - K * sat(s), (1 - K / Phi) * s + eta_2)),
                  what="sat(s/Φ) = s/Φ inside the layer")),
        Claim(ref="(51)", kind=Kind.DEFINITION, statement=r"1 - K/\Phi = \lambda",
              check=lambda: well_formed(1 - Sy("K") / Sy("Phi") - Sy("lambda"), ws)),
        Claim(ref="(52)", kind=Kind.IDENTITY, uses=("(48)", "(51)"),
              statement=r"\Phi = \frac{F_2 + \eta_0}{1 - \lambda}",
              check=lambda: identity_claim(_eq52, None, None, grid=ORDER_FREE,
                                           what="(48), (51) solved for Φ:")),
        Claim(ref="(53)", kind=Kind.IMPLICATION, uses=("(50)", "(51)"),
              statement=r"|1 - K/\Phi| < 1\ \Leftrightarrow\ (50)\ \text{contracts}",
              check=lambda: lemma(Statement(hypotheses=(), conclusion=sp.And(
                  sp.Implies(sp.And(sp.Abs(lam) < 1, sp.Ne(s, 0)),
                             sp.Abs(lam * s) < sp.Abs(s)),
                  sp.Implies(sp.Abs(lam) >= 1, sp.Abs(lam * s) >= sp.Abs(s)))),
                  what="|λ| < 1 iff the homogeneous (50) contracts")),
        Claim(ref="(54)", kind=Kind.IDENTITY, uses=("(50)",),
              statement=r"s_i(k) = \lambda^{\mathrm{int}(k/d)}s(i-1) + \sum_{j=0}^{\mathrm{int}"
                        r"(k/d)-1}\lambda^j\eta_2(k-jd)",
              check=_eq54),
        Claim(ref="(55)", kind=Kind.IDENTITY, uses=("(54)", "(53)"),
              statement=r"\lim_k s_i(k) = \lim_k\sum_{j=0}^\infty\lambda^j\eta_2(k-jd)",
              check=_eq55),
        Claim(ref="(56)", kind=Kind.INEQUALITY, uses=("(55)", "(46)"),
              statement=r"|\lim s(k)| \le \{1 + |\lambda| + |\lambda|^2 + \dots\}F_2",
              check=_eq56),
        Claim(ref="(57)", kind=Kind.INEQUALITY, uses=("(56)", "(47).1"),
              statement=r"|\lim s(k)| \le \frac{F_2}{1-|\lambda|} < \frac{K}{1-|\lambda|}",
              check=_eq57),
        Claim(ref="(58)", kind=Kind.IMPLICATION, uses=("(57)", "(51)", "(53)"),
              later_use=LaterUse.PRINTED,
              statement=r"(57),\ (51),\ (53) \Rightarrow |\lim s(k)| < \Phi",
              check=_eq58),
        Claim(ref="Proposition 3", kind=Kind.IMPLICATION,
              uses=("Proposition 2", "(31)", "(32)", "(33)", "(35)", "(36)", "(41)", "(42)"),
              later_use=LaterUse.PRINTED,
              statement=r"(42) \Rightarrow m(k), u(k), y(k)\ \text{bounded (robust loop)}",
              check=_prop3),
        Claim(ref="Theorem", kind=Kind.IMPLICATION,
              uses=("(43)", "(45)", "(46)", "(47)", "(48)", "(49)", "(50)", "(51)", "(52)",
                    "(53)", "(54)", "(55)", "(56)", "(57)", "(58)", "Proposition 3"),
              later_use=LaterUse.PRINTED,
              statement=r"(46), (48), (51), (53): |s| > \Phi \Rightarrow |s(k+d)| < |s(k)|;\ "
                        r"|s| \le \Phi \Rightarrow |s(k+d)| \le \Phi",
              check=_theorem),
    ]
