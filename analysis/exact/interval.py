"""Rigorous sign of a closed-form number: an interval enclosure of a sympy expression.

The margins of the paper's chain are sympy numbers built from rationals, square roots
(the 2-norms of A3/A4), absolute values and integer powers.  :func:`enclose` evaluates
such a number in interval arithmetic (``mpmath.iv``, outward rounding), so
:func:`certain_sign` is a proof of the sign, not a float estimate: a ``certified``
verdict rests on it (DESIGN.md, "Exactness and verdicts").
"""

from __future__ import annotations

import mpmath
import sympy as sp

__all__ = ["DPS", "certain_sign", "enclose"]

DPS = 60
"""Working digits of the enclosure (its width is ~10^-DPS relative to the terms)."""


def enclose(expr: sp.Basic) -> mpmath.ctx_iv.ivmpf:
    """An interval containing the real number ``expr`` (no free symbols).

    Raises ``TypeError`` for anything but rationals (and sympy Floats, exact binary
    numbers), +, *, integer powers, square roots and Abs (the vocabulary of
    :mod:`~slidecert.analysis.chain.bounds` and :mod:`~slidecert.analysis.chain.conditions`).
    """
    iv = mpmath.iv
    if expr.free_symbols:
        raise TypeError(f"free symbols in {expr}")
    if expr.is_Rational:
        q = sp.Rational(expr)
        return iv.mpf(q.p) / iv.mpf(q.q)
    if expr.is_Float:  # a binary number, taken as the exact value it is (outward if wider)
        return iv.mpf(mpmath.mpf(expr._mpf_))  # type: ignore[attr-defined]
    if expr.is_Add:
        out = iv.mpf(0)
        for a in expr.args:
            out += enclose(a)
        return out
    if expr.is_Mul:
        out = iv.mpf(1)
        for a in expr.args:
            out *= enclose(a)
        return out
    if expr.is_Pow:
        base, ex = expr.args
        b = enclose(base)
        if ex.is_Integer:
            k = int(ex)  # type: ignore[call-overload]
            out = iv.mpf(1)
            for _ in range(abs(k)):
                out *= b
            return out if k >= 0 else 1 / out
        if ex == sp.Rational(1, 2):
            return iv.sqrt(b)
        if ex == sp.Rational(-1, 2):
            return 1 / iv.sqrt(b)
    if isinstance(expr, sp.Abs):
        x = enclose(expr.args[0])
        lo, hi = x.a, x.b
        if lo >= 0:
            return x
        if hi <= 0:
            return -x
        return iv.mpf([0, max(-lo, hi)])
    raise TypeError(f"no interval enclosure for {type(expr).__name__}: {expr}")


def certain_sign(expr: sp.Basic) -> int | None:
    """+1 or -1 when the enclosure of ``expr`` excludes 0, else None (not resolved)."""
    iv = mpmath.iv
    saved = iv.dps  # the interval context has no workdps(): set and restore
    iv.dps = DPS
    try:
        x = enclose(expr)
    except (TypeError, ZeroDivisionError):
        return None
    finally:
        iv.dps = saved
    if x.a > 0:
        return 1
    if x.b < 0:
        return -1
    return None
