"""Real-arithmetic lemmas with |.|, sgn and sat, decided by z3; sympy -> z3 translation.

Every z3 model that refutes a statement is converted to rationals and re-checked
exactly with sympy (:func:`recheck`) before it is reported as a counterexample.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction

import sympy as sp
import z3

__all__ = ["Z3_TIMEOUT_MS", "abs_", "find", "prove", "recheck", "sat_", "sgn_", "to_z3"]

Z3_TIMEOUT_MS = 4000
"""Per-query z3 time limit; a timeout is reported as undecided, never as a proof."""


def abs_(x: z3.ArithRef) -> z3.ArithRef:
    """|x| as a z3 term."""
    return z3.If(x >= 0, x, -x)


def sgn_(x: z3.ArithRef) -> z3.ArithRef:
    """sgn x as a z3 term (sgn 0 = 0)."""
    return z3.If(x > 0, z3.RealVal(1), z3.If(x < 0, z3.RealVal(-1), z3.RealVal(0)))


def sat_(x: z3.ArithRef, Phi: z3.ArithRef) -> z3.ArithRef:
    """sat{x/Φ} of (29) (corrected: +1 for Φ <= x), Φ > 0 assumed by the caller."""
    return z3.If(x >= Phi, z3.RealVal(1), z3.If(x <= -Phi, z3.RealVal(-1), x / Phi))


def to_z3(expr: sp.Expr, env: Mapping[sp.Symbol, z3.ArithRef]) -> z3.ArithRef:
    """Translate a sympy expression (polynomial, Abs, sign, Piecewise, relations) into z3."""
    if expr.is_Symbol:
        return env[expr]  # type: ignore[index]
    if expr.is_Rational:
        q = sp.Rational(expr)
        return z3.RealVal(f"{q.p}/{q.q}")
    if expr.is_Add:
        return z3.Sum([to_z3(a, env) for a in expr.args])  # type: ignore[arg-type]
    if expr.is_Mul:
        out = to_z3(expr.args[0], env)  # type: ignore[arg-type]
        for a in expr.args[1:]:
            out = out * to_z3(a, env)  # type: ignore[arg-type]
        return out
    if expr.is_Pow:
        base, ex = expr.args
        if ex.is_Integer and int(ex) >= 0:  # type: ignore[arg-type]
            b = to_z3(base, env)  # type: ignore[arg-type]
            out = z3.RealVal(1)
            for _ in range(int(ex)):  # type: ignore[arg-type]
                out = out * b
            return out
        if ex.is_Integer and int(ex) < 0:  # type: ignore[arg-type]
            return 1 / to_z3(base ** (-ex), env)  # type: ignore[arg-type, operator]
    if isinstance(expr, sp.Abs):
        return abs_(to_z3(expr.args[0], env))
    if isinstance(expr, sp.sign):
        return sgn_(to_z3(expr.args[0], env))
    if isinstance(expr, sp.Piecewise):
        pw: z3.ExprRef = to_z3(expr.args[-1][0], env)
        for val, cond in reversed(expr.args[:-1]):
            pw = z3.If(to_z3(cond, env), to_z3(val, env), pw)
        return pw
    if isinstance(expr, sp.Max | sp.Min):
        terms = [to_z3(a, env) for a in expr.args]
        best = terms[0]
        for t in terms[1:]:
            best = z3.If(t > best, t, best) if isinstance(expr, sp.Max) else z3.If(t < best, t, best)
        return best
    rel = {sp.StrictLessThan: lambda a, b: a < b, sp.LessThan: lambda a, b: a <= b,
           sp.StrictGreaterThan: lambda a, b: a > b, sp.GreaterThan: lambda a, b: a >= b,
           sp.Equality: lambda a, b: a == b, sp.Unequality: lambda a, b: a != b}
    for cls, op in rel.items():
        if isinstance(expr, cls):
            return op(to_z3(expr.lhs, env), to_z3(expr.rhs, env))  # type: ignore[attr-defined]
    if isinstance(expr, sp.And):
        return z3.And(*[to_z3(a, env) for a in expr.args])
    if isinstance(expr, sp.Or):
        return z3.Or(*[to_z3(a, env) for a in expr.args])
    if isinstance(expr, sp.Not):
        return z3.Not(to_z3(expr.args[0], env))
    if isinstance(expr, sp.Implies):
        return z3.Implies(to_z3(expr.args[0], env), to_z3(expr.args[1], env))
    if expr is sp.true or expr == sp.true:
        return z3.BoolVal(True)
    if expr is sp.false or expr == sp.false:
        return z3.BoolVal(False)
    raise TypeError(f"cannot translate {expr!r} to z3")


def _value(v: z3.ExprRef) -> Fraction:
    if z3.is_rational_value(v):
        return Fraction(v.numerator_as_long(), v.denominator_as_long())  # type: ignore[attr-defined]
    if z3.is_algebraic_value(v):
        return Fraction(v.approx(30).as_fraction())  # type: ignore[attr-defined]
    raise TypeError(f"unexpected z3 value {v}")


def find(constraints: Iterable[z3.BoolRef], variables: Sequence[z3.ArithRef],
         timeout_ms: int = Z3_TIMEOUT_MS) -> tuple[str, dict[str, Fraction] | None]:
    """Look for a real point satisfying all ``constraints``: ("sat", point), ("unsat", None)
    or ("unknown", None)."""
    s = z3.Solver()
    s.set("timeout", timeout_ms)
    s.add(*constraints)
    res = s.check()
    if res == z3.unsat:
        return "unsat", None
    if res == z3.sat:
        model = s.model()
        point = {}
        for v in variables:
            val = model.eval(v, model_completion=True)
            point[str(v)] = _value(val)
        return "sat", point
    return "unknown", None


def prove(hypotheses: Sequence[z3.BoolRef], conclusion: z3.BoolRef,
          variables: Sequence[z3.ArithRef],
          timeout_ms: int = Z3_TIMEOUT_MS) -> tuple[str, dict[str, Fraction] | None]:
    """Decide ∀ vars: hyps ⇒ concl.  Returns ("proved", None), ("refuted", point) or
    ("unknown", None)."""
    status, point = find([*hypotheses, z3.Not(conclusion)], variables, timeout_ms)
    return {"unsat": ("proved", None), "sat": ("refuted", point),
            "unknown": ("unknown", None)}[status]


def recheck(hypotheses: Sequence[sp.Basic], negated_conclusion: sp.Basic,
            point: Mapping[str, Fraction]) -> bool:
    """Exact sympy check that ``point`` satisfies every hypothesis and the negation."""
    def truth(rel: sp.Basic) -> bool:
        subs = {sym: sp.Rational(point[str(sym)].numerator, point[str(sym)].denominator)
                for sym in rel.free_symbols if str(sym) in point}
        val = rel.xreplace(subs)
        return bool(val == sp.true)

    return all(truth(h) for h in hypotheses) and truth(negated_conclusion)
