"""Coefficient expressions of named parameters: ``"K"``, ``"T * tau"``, ``"(T + tau) / 2"``.

A spec writes a continuous coefficient as a number or as a string in a small language:
numbers, parameter names, ``+ - *``, division by a parameter-free expression, unary ``-``
and parentheses.  :func:`parse` reads it with Python's :mod:`ast` restricted to those node
types (never ``eval``); a number enters exactly, from its text (``0.05`` is 1/20).

An :class:`Expr` is evaluated exactly (:meth:`Expr.evaluate`, Fractions), on arrays of
samples (:meth:`Expr.evaluate_array`, floats: simulation inputs) and over a box of
parameter intervals (:meth:`Expr.enclose`): exact rational interval arithmetic, so the
enclosure holds the expression's value at every point of the box (sound).  When each
parameter occurs once in the expression the enclosure is the exact range (the natural
interval extension of a single-use expression, Moore 1966); otherwise it may be wider.
"""

from __future__ import annotations

import ast
import difflib
from collections import Counter
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from typing import Any

from slidecert.errors import SpecError
from slidecert.limits import NUMBER_DIGITS, NUMBER_EXPONENT

__all__ = ["MAX_EXPRESSION_CHARS", "Expr", "Interval", "parse"]

Interval = tuple[Fraction, Fraction]

MAX_EXPRESSION_CHARS = 400
"""Longest expression accepted (a servo model's coefficient is a few products)."""
_MAX_DEPTH = 40
"""Deepest nesting of operations accepted."""
_OPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_OP_NAMES = {ast.Pow: "'**' (write the product, e.g. T * T)", ast.FloorDiv: "'//'",
             ast.Mod: "'%'", ast.MatMult: "'@'", ast.BitAnd: "'&'", ast.BitOr: "'|'",
             ast.BitXor: "'^' (for a power write the product)", ast.LShift: "'<<'",
             ast.RShift: "'>>'"}


@dataclass(frozen=True, slots=True, kw_only=True)
class Expr:
    """A node: ``op`` is ``"num"`` (``value``), ``"par"`` (``name``), ``"neg"`` or a binary
    ``"+" "-" "*" "/"`` over ``args`` (a ``"/"``'s divisor is parameter-free and nonzero)."""

    op: str
    args: tuple[Expr, ...] = ()
    value: Fraction = Fraction(0)
    name: str = ""

    # --- construction (the lag's products, :mod:`.parameters`) ---------------------
    @staticmethod
    def number(value: Fraction) -> Expr:
        return Expr(op="num", value=Fraction(value))

    @staticmethod
    def parameter(name: str) -> Expr:
        return Expr(op="par", name=name)

    def is_number(self, value: Fraction | None = None) -> bool:
        return self.op == "num" and (value is None or self.value == value)

    def plus(self, other: Expr) -> Expr:
        """self + other, a zero term dropped."""
        if other.is_number(Fraction(0)):
            return self
        if self.is_number(Fraction(0)):
            return other
        return Expr(op="+", args=(self, other))

    def times(self, other: Expr) -> Expr:
        """self * other, a factor 1 dropped and a factor 0 giving 0."""
        if self.is_number(Fraction(0)) or other.is_number(Fraction(0)):
            return Expr.number(Fraction(0))
        if self.is_number(Fraction(1)):
            return other
        if other.is_number(Fraction(1)):
            return self
        return Expr(op="*", args=(self, other))

    # --- evaluation ---------------------------------------------------------------
    def evaluate(self, values: Mapping[str, Fraction]) -> Fraction:
        """The exact value at ``values`` (a name -> value mapping holding every name used)."""
        if self.op == "num":
            return self.value
        if self.op == "par":
            return Fraction(values[self.name])
        x = [a.evaluate(values) for a in self.args]
        return _apply(self.op, x)

    def evaluate_array(self, values: Mapping[str, Any]) -> Any:
        """The value on arrays of samples (numpy broadcasting; floats)."""
        if self.op == "num":
            return float(self.value)
        if self.op == "par":
            return values[self.name]
        x = [a.evaluate_array(values) for a in self.args]
        return _apply(self.op, x)

    def enclose(self, box: Mapping[str, Interval]) -> Interval:
        """An interval holding the value at every point of ``box`` (exact interval arithmetic)."""
        if self.op == "num":
            return self.value, self.value
        if self.op == "par":
            lo, hi = box[self.name]
            return Fraction(lo), Fraction(hi)
        if self.op == "neg":
            lo, hi = self.args[0].enclose(box)
            return -hi, -lo
        (a, b), (c, d) = self.args[0].enclose(box), self.args[1].enclose(box)
        if self.op == "+":
            return a + c, b + d
        if self.op == "-":
            return a - d, b - c
        if self.op == "/":  # the divisor is a nonzero constant (parse checks it)
            assert c == d != 0
            c = d = 1 / c
        products = (a * c, a * d, b * c, b * d)
        return min(products), max(products)

    def names(self) -> Counter[str]:
        """How often each parameter occurs."""
        if self.op == "par":
            return Counter({self.name: 1})
        out: Counter[str] = Counter()
        for a in self.args:
            out += a.names()
        return out

    # --- printing -----------------------------------------------------------------
    def text(self, names: Mapping[str, str] | None = None) -> str:
        """Infix text (parentheses where precedence needs them); ``names`` renames leaves."""
        return self._show(names or {}, latex=False)

    def latex(self, names: Mapping[str, str] | None = None) -> str:
        """LaTeX (math mode) of the expression; ``names`` gives a leaf's LaTeX."""
        return self._show(names or {}, latex=True)

    def _show(self, names: Mapping[str, str], latex: bool) -> str:
        if self.op == "num":
            return _fmt(self.value)
        if self.op == "par":
            return names.get(self.name, self.name)
        if self.op == "neg":
            return "-" + _wrap(self.args[0], 2, names, latex)
        rank = _RANK[self.op]
        left = _wrap(self.args[0], rank, names, latex)
        right = _wrap(self.args[1], rank + (self.op in "-/"), names, latex)
        sym = {"*": " \\cdot " if latex else " * ", "/": " / ", "+": " + ", "-": " - "}[self.op]
        return left + sym + right

    def __repr__(self) -> str:
        return f"Expr({self.text()!r})"


_RANK = {"+": 0, "-": 0, "*": 1, "/": 1, "neg": 2, "num": 3, "par": 3}


def _wrap(e: Expr, rank: int, names: Mapping[str, str], latex: bool) -> str:
    s = e._show(names, latex)
    own = 3 if e.op == "num" and e.value >= 0 else 2 if e.op == "num" else _RANK[e.op]
    if own < rank:
        return ("\\left(" + s + "\\right)") if latex else f"({s})"
    return s


def _fmt(x: Fraction) -> str:
    if x.denominator == 1:
        return str(x.numerator)
    d = Decimal(x.numerator) / Decimal(x.denominator)
    if Fraction(d) == x:
        return format(d.normalize(), "f") if abs(d.adjusted()) < 8 else format(d.normalize(), "g")
    return f"{x.numerator}/{x.denominator}"


def _apply(op: str, x: list[Any]) -> Any:
    if op == "neg":
        return -x[0]
    if op == "+":
        return x[0] + x[1]
    if op == "-":
        return x[0] - x[1]
    if op == "*":
        return x[0] * x[1]
    return x[0] / x[1]


# --- parsing ------------------------------------------------------------------------

def parse(text: str, field: str, names: Collection[str]) -> Expr:
    """The expression ``text`` over the parameters ``names``; SpecError(``field``) if bad.

    Accepted: numbers (exact, from their text), names of ``names``, binary ``+ - *``,
    ``/`` by a parameter-free nonzero expression, unary ``+``/``-``, parentheses."""
    if len(text) > MAX_EXPRESSION_CHARS:
        raise SpecError(field, f"an expression of {len(text)} characters: at most "
                        f"{MAX_EXPRESSION_CHARS} are accepted")
    if not text.strip():
        raise SpecError(field, "an empty expression: give a number or parameter names "
                        "with + - * and parentheses")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        msg = getattr(exc, "msg", None) or type(exc).__name__
        raise SpecError(field, f"{text!r} is not an expression of numbers, parameter names, "
                        f"+ - * / and parentheses ({msg})") from None
    return _node(tree.body, text.strip(), field, frozenset(names), 0)


def _node(node: ast.AST, text: str, field: str, names: frozenset[str], depth: int) -> Expr:
    if depth > _MAX_DEPTH:
        raise SpecError(field, f"{text!r} is nested deeper than {_MAX_DEPTH} operations")
    if isinstance(node, ast.Constant):
        return Expr.number(_literal(node, text, field))
    if isinstance(node, ast.Name):
        if node.id not in names:
            close = difflib.get_close_matches(node.id, sorted(names), n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            known = (f"declared: {', '.join(sorted(names))}" if names
                     else "no [[parameters]] table declares one (a coefficient is a number, "
                     "or an expression of [[parameters]] names)")
            raise SpecError(field, f"unknown parameter {node.id!r}{hint}; {known}")
        return Expr.parameter(node.id)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        inner = _node(node.operand, text, field, names, depth + 1)
        if isinstance(node.op, ast.UAdd):
            return inner
        if inner.op == "num":
            return Expr.number(-inner.value)
        return Expr(op="neg", args=(inner,))
    if isinstance(node, ast.BinOp):
        if type(node.op) not in _OPS:
            what = _OP_NAMES.get(type(node.op), type(node.op).__name__)
            raise SpecError(field, f"{text!r}: the operator {what} is not allowed; only "
                            "+ - * / (by a number) and parentheses")
        op = _OPS[type(node.op)]
        left = _node(node.left, text, field, names, depth + 1)
        right = _node(node.right, text, field, names, depth + 1)
        if op == "/":
            if right.names():
                raise SpecError(field, f"{text!r}: division by an expression of parameters "
                                f"({right.text()}) is not allowed; divide by a number only "
                                "(the interval enclosure would need the divisor's sign)")
            divisor = right.evaluate({})
            if divisor == 0:
                raise SpecError(field, f"{text!r}: division by zero")
            right = Expr.number(divisor)
        return Expr(op=op, args=(left, right))
    what = {ast.Call: "a function call", ast.Attribute: "an attribute",
            ast.Subscript: "an index", ast.Compare: "a comparison", ast.BoolOp: "'and'/'or'",
            ast.Lambda: "a lambda", ast.IfExp: "a conditional"}.get(type(node),
                                                                   type(node).__name__)
    raise SpecError(field, f"{text!r}: {what} is not allowed; only numbers, parameter names, "
                    "+ - * / (by a number) and parentheses")


def _literal(node: ast.Constant, text: str, field: str) -> Fraction:
    """A number constant, exactly as written (its source text), within the spec's limits."""
    value = node.value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(field, f"{text!r}: the constant {value!r} is not a number")
    source = ast.get_source_segment(text, node) or repr(value)
    try:
        dec = Decimal(source.replace("_", ""))
    except InvalidOperation:  # 0x1f, 0o7, 0b1: an integer in another base
        if not isinstance(value, int):
            raise SpecError(field, f"{text!r}: cannot read the number {source!r}") from None
        dec = Decimal(value)
    if not dec.is_finite():
        raise SpecError(field, f"{text!r}: {source} is not a finite number")
    if dec != 0:
        if len(dec.as_tuple().digits) > NUMBER_DIGITS:
            raise SpecError(field, f"{text!r}: a number of more than {NUMBER_DIGITS} "
                            "significant digits (slidecert.limits.NUMBER_DIGITS)")
        if not -NUMBER_EXPONENT <= dec.adjusted() <= NUMBER_EXPONENT:
            raise SpecError(field, f"{text!r}: {source} is outside the range +-[1e-"
                            f"{NUMBER_EXPONENT}, 1e{NUMBER_EXPONENT}] that slidecert handles")
    return Fraction(dec)
