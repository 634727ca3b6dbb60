"""LaTeX of the analysis' own sympy expressions, symbolic and with the plant's numbers.

The formulas shown in a report are the expressions :mod:`slidecert.analysis.chain.bounds` and
:mod:`slidecert.analysis.chain.conditions` evaluate, printed with :func:`sympy.latex`; the
substituted form replaces the integer symbols (n, m, d) first, so exponents and
``max`` collapse, then the real symbols by rounded numbers without evaluating, so the
reader sees the arithmetic.  The value itself is always the one the certificate holds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fractions import Fraction

import sympy as sp

from .escape import Latex, fmt_num

__all__ = ["poly_latex", "substituted", "symbolic"]


def symbolic(expr: sp.Expr) -> Latex:
    """``sympy.latex`` of the expression, as the analysis holds it."""
    return Latex(sp.latex(expr))


def substituted(expr: sp.Expr, integers: Mapping[sp.Symbol, int],
                reals: Mapping[sp.Symbol, object], digits: int = 6) -> Latex:
    """The expression with the integers substituted (evaluated) and the reals shown as numbers.

    Each real symbol is replaced by a placeholder symbol that sorts like the original, so
    the printed structure is the symbolic one; the placeholder's LaTeX is then swapped
    for the rounded number (in parentheses when negative), with explicit ``\\cdot``.
    """
    partial = expr.subs({s: sp.Integer(v) for s, v in integers.items()})
    present = sorted((s for s in reals if s in partial.free_symbols), key=lambda s: s.name)
    holders = {s: sp.Symbol(f"PH{i:03d}x", positive=True) for i, s in enumerate(present)}
    text = sp.latex(partial.xreplace(holders), mul_symbol="dot")
    for s, h in holders.items():
        value = float(sp.N(sp.sympify(reals[s]), 30))  # type: ignore[arg-type]
        shown = fmt_num(value, digits)
        text = text.replace(h.name, f"\\left({shown}\\right)" if value < 0 else f"{{{shown}}}")
    return Latex(text)


def poly_latex(coeffs: Sequence[Fraction], var: str = "z^{-1}", digits: int = 6, *,
               descending: bool = False) -> Latex:
    """c_0 + c_1 z^{-1} + ... with rounded coefficients (``coeffs`` ascending in ``var``);
    ``descending`` prints the highest power first (s-polynomials)."""
    terms: list[tuple[bool, str]] = []
    for i, c in enumerate(coeffs):
        if c == 0 and len(coeffs) > 1:
            continue
        mag = fmt_num(abs(c), digits)
        if i == 0:
            power = ""
        elif var == "z^{-1}":
            power = " z^{-1}" if i == 1 else f" z^{{-{i}}}"
        else:
            power = f" {var}" if i == 1 else f" {var}^{{{i}}}"
        body = f"{mag if (i == 0 or mag != '1') else ''}{power}".strip()
        terms.append((c < 0, body))
    if descending:
        terms.reverse()
    out = [("-" if neg else "") + body if k == 0 else ("- " if neg else "+ ") + body
           for k, (neg, body) in enumerate(terms)]
    return Latex(" ".join(out) if out else "0")
