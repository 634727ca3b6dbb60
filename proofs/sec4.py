"""Claims of Section 4: the example's printed numbers recomputed, (59)-(66).

The plant (60) is discretized by the toolkit's 60-digit ZOH (:mod:`slidecert.analysis.model.zoh`,
relative error <= ``ZOH_ERROR``) and compared with the printed decimals at their digits.

References
----------
S. H. Cho, Section 4, Eqs. (59)-(66).
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import sympy as sp

from slidecert.analysis.exact.poly import schur_stable
from slidecert.analysis.model.diophantine import solve_diophantine
from slidecert.analysis.model.paper_values import (
    D1_CORRECTED,
    D1_PRINTED,
    K_1,
    LAMBDA,
    PHI,
    PRINTED,
    T_1,
    ZERO_PRINTED,
    K,
    N,
    Ts_PRINTED,
    n_s,
)
from slidecert.analysis.model.plant import plant_from_continuous, plant_from_discrete
from slidecert.analysis.model.zoh import ZOH_ERROR, zoh
from slidecert.errors import SpecError

from .checks import identity_claim, number_claim, well_formed
from .claims import Claim, Kind, Outcome
from .zpoly import q

__all__ = ["claims"]



def Ts_59() -> Fraction:
    """(59): T_s = 1/((n_s/60) N)."""
    return 1 / ((n_s / 60) * N)  # (59)


def _discrete() -> dict[str, Fraction]:
    tf = zoh([K_1], [T_1, Fraction(1), Fraction(0)], Ts_59())  # (60) -> (61)
    return {"a1": tf.A[1], "a2": tf.A[2], "b0": tf.B[0], "b1": tf.B[1]}


def _coefficient(name: str) -> Outcome:
    val = _discrete()[name]
    corrected = Fraction(round(val * 10**5), 10**5)
    return number_claim(PRINTED[name], val, 5, error=abs(val) * ZOH_ERROR,
                        what=name, corrected=corrected)


def _zero() -> Outcome:
    """The closed-loop zero: the root -b1/b0 of B(z^-1) for the ZOH plant."""
    c = _discrete()
    zero = -c["b1"] / c["b0"]
    return number_claim(ZERO_PRINTED, zero, 4, error=abs(zero) * 4 * ZOH_ERROR,
                        what="closed loop zero", corrected=Fraction(round(zero * 10**4), 10**4))


def _eq61() -> Outcome:
    """(61): the ZOH of (60) has the form z^-1(b0 + b1 z^-1)/(1 + a1 z^-1 + a2 z^-2)."""
    p = plant_from_continuous([K_1], [T_1, 1, 0], Ts_59())
    ok = (p.d, p.n, p.m) == (1, 2, 1)
    return Outcome(holds=ok, method="60-digit ZOH (analysis.zoh)",
                   counterexample=None if ok else {"d": p.d, "n": p.n, "m": p.m},
                   reason=f"ZOH of (60) has d={p.d}, n={p.n}, m={p.m}")


def _eq62() -> Outcome:
    """(62) = -b1/b0 of the ZOH, at 60 digits, for several (K1, T1, Ts) (an identity in
    a = Ts/T1, so agreement at several points is the check)."""
    worst = mpmath.mpf(0)
    for K1, T1, Ts in [(K_1, T_1, Ts_59()), (Fraction(3), Fraction(1, 7), Fraction(1, 10)),
                       (Fraction(50), Fraction(1, 100), Fraction(3, 1000)),
                       (Fraction(1), Fraction(2), Fraction(1, 3))]:
        tf = zoh([K1], [T1, Fraction(1), Fraction(0)], Ts)
        with mpmath.workdps(60):
            a = mpmath.mpf(Ts.numerator) / Ts.denominator / (mpmath.mpf(T1.numerator) / T1.denominator)
            e = mpmath.exp(-a)
            printed = 1 + a * (1 - e) / (1 - e - a)  # (62)
            zero = -mpmath.mpf(tf.B[1].numerator) / tf.B[1].denominator / (
                mpmath.mpf(tf.B[0].numerator) / tf.B[0].denominator)
            worst = max(worst, abs(printed - zero))
    ok = worst < mpmath.mpf(10) ** -30
    return Outcome(holds=ok, method="60-digit evaluation at 4 parameter points vs the ZOH zero",
                   counterexample=None if ok else {"max difference": float(worst)},
                   reason=f"(62) equals -b1/b0 of the ZOH (max difference {float(worst):.1e})")


def _d1() -> Outcome:
    """Section 4's D1: (6) needs D1 monic (d_0 = 1) and Schur stable, deg D1 <= n+d-1."""
    plant = plant_from_discrete([Fraction(1), PRINTED["a1"], PRINTED["a2"]],
                                [PRINTED["b0"], PRINTED["b1"]], 1)

    def ok(D1: tuple[Fraction, ...]) -> tuple[bool, str]:
        if D1[0] != 1:
            return False, f"d_0 = {D1[0]} != 1: (6) requires D1 = 1 + d_1 z^-1 + ..."
        if not schur_stable(D1):
            return False, "not Schur stable"
        try:
            solve_diophantine(plant, D1)
        except SpecError as exc:
            return False, str(exc)
        return True, "monic, Schur stable, (6) solvable"

    good, why = ok(D1_PRINTED)
    corr, _ = ok(D1_CORRECTED)
    return Outcome(holds=good, method="exact: monic, Jury test, Diophantine (6) solved",
                   counterexample=None if good else {"D1": [str(c) for c in D1_PRINTED],
                                                     "why": why},
                   correction="(1 - 0.2 z^-1)^2 = 1 - 0.4 z^-1 + 0.04 z^-2",
                   correction_holds=corr, reason=f"printed (0 - 0.2 z^-1)^2: {why}")


def _eq65() -> Outcome:
    """(65): the ZOH of (63) has the same structure as (61) (d = 1, n = 2, m = 1)."""
    p = plant_from_continuous([150], [Fraction(5, 1000), 1, 0], Ts_59())
    ok = (p.d, p.n, p.m) == (1, 2, 1)
    return Outcome(holds=ok, method="60-digit ZOH (analysis.zoh)",
                   counterexample=None if ok else {"d": p.d, "n": p.n, "m": p.m},
                   reason=f"ZOH of (63) has d={p.d}, n={p.n}, m={p.m}")


def _eq66(n: int, m: int, d: int) -> sp.Expr:
    """(66) times A equals (65) times its denominator: the same difference equation."""
    a1, a2, b0, b1, da1, da2, db0, db1, Y, U = sp.symbols(
        "a_1 a_2 b_0 b_1 delta_a1 delta_a2 delta_b0 delta_b1 Y U")
    A = 1 + a1 * q + a2 * q**2
    B = b0 + b1 * q
    e65 = (A + da1 * q + da2 * q**2) * Y - q * (B + (db0 + db1 * q)) * U
    e66 = A * Y - (q * B * U - (da1 + da2 * q) * q * Y + (db0 + db1 * q) * q * U)
    return sp.expand(e65 - e66)


def claims() -> list[Claim]:
    """The claims of Section 4."""
    S = sp.Symbol
    ws = {"Y", "U", "s", "K_1", "T_1", "K_2", "T_2", "T_3"}

    def coef(name: str, ref: str) -> Claim:
        return Claim(ref=ref, kind=Kind.NUMERICAL_VALUE, uses=("(61)",),
                     statement=f"{name} = {float(PRINTED[name]):g}",
                     check=lambda: _coefficient(name))

    return [
        Claim(ref="(59)", kind=Kind.NUMERICAL_VALUE,
              statement=r"T_s = 1/((n_s/60)N) = 0.4\ \mathrm{ms}\ (n_s = 600, N = 250)",
              check=lambda: number_claim(Ts_PRINTED, Ts_59(), 4, error=Fraction(0),
                                         what="T_s (s)")),
        Claim(ref="Section 4: Ts", kind=Kind.NUMERICAL_VALUE, uses=("(59)",),
              statement=r"T_s = 0.4\ \mathrm{ms}",
              check=lambda: number_claim(Ts_PRINTED * 1000, Ts_59() * 1000, 1, error=Fraction(0),
                                         what="T_s (ms)")),
        Claim(ref="(60)", kind=Kind.DEFINITION, statement=r"Y/U = K_1/(s(1+T_1 s))",
              check=lambda: well_formed(S("Y") - S("K_1") / (S("s") * (1 + S("T_1") * S("s")))
                                        * S("U"), ws)),
        Claim(ref="(61)", kind=Kind.IDENTITY, uses=("(59)", "(60)"),
              statement=r"y/u = z^{-1}(b_0 + b_1 z^{-1})/(1 + a_1 z^{-1} + a_2 z^{-2})",
              check=_eq61),
        Claim(ref="(62)", kind=Kind.IDENTITY, uses=("(61)",),
              statement=r"\text{zero} = 1 + \frac{(T_s/T_1)(1 - e^{-T_s/T_1})}{1 - e^{-T_s/T_1}"
                        r" - T_s/T_1}",
              check=_eq62),
        coef("a1", "Section 4: a1"), coef("a2", "Section 4: a2"),
        coef("b0", "Section 4: b0"), coef("b1", "Section 4: b1"),
        Claim(ref="Section 4: closed loop zero", kind=Kind.NUMERICAL_VALUE,
              uses=("(62)", "Section 4: b0", "Section 4: b1"),
              statement="closed loop zero = 0.9325 + 0j", check=_zero),
        Claim(ref="Section 4: D1", kind=Kind.NUMERICAL_VALUE, uses=("(6)",),
              statement=r"D_1 = (0 - 0.2z^{-1})^2", check=_d1),
        Claim(ref="Section 4: lambda", kind=Kind.NUMERICAL_VALUE, uses=("(51)",),
              statement=r"\Phi = 5.0,\ K = 0.5,\ \lambda = 1 - K/\Phi = 0.9",
              check=lambda: number_claim(LAMBDA, 1 - K / PHI, 1, error=Fraction(0),
                                         what="λ = 1 - K/Φ")),
        Claim(ref="(63)", kind=Kind.DEFINITION, statement=r"Y/U = K_2/(s(1+T_2 s))",
              check=lambda: well_formed(S("Y") - S("K_2") / (S("s") * (1 + S("T_2") * S("s")))
                                        * S("U"), ws)),
        Claim(ref="(64)", kind=Kind.DEFINITION,
              statement=r"Y/U = K_1/(s(1+T_1 s)(1+T_3 s))",
              check=lambda: well_formed(S("Y") - S("K_1") / (S("s") * (1 + S("T_1") * S("s"))
                                                             * (1 + S("T_3") * S("s"))) * S("U"),
                                        ws)),
        Claim(ref="(65)", kind=Kind.IDENTITY, uses=("(63)",),
              statement=r"y/u = z^{-1}[(b_0+\delta b_0) + (b_1+\delta b_1)z^{-1}]/"
                        r"[1 + (a_1+\delta a_1)z^{-1} + (a_2+\delta a_2)z^{-2}]",
              check=_eq65),
        Claim(ref="(66)", kind=Kind.IDENTITY, uses=("(65)",),
              statement=r"y = \frac{z^{-1}B}{A}u - \frac{\delta a_1 + \delta a_2 z^{-1}}{A}y(k-1)"
                        r" + \frac{\delta b_0 + \delta b_1 z^{-1}}{A}u(k-1)",
              check=lambda: identity_claim(_eq66, None, None, grid=((0, 0, 0),),
                                           what="(66) is (65) rearranged:")),
    ]
