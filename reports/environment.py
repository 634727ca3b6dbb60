"""The jinja2 environment for the LaTeX templates: LaTeX-safe delimiters, escape by default.

Delimiters that cannot clash with LaTeX: ``\\VAR{x}`` for a value, ``\\BLOCK{if ...}`` for
a statement, ``\\#{...}`` for a comment; ``%%`` starts a line statement and ``%#`` a line
comment.  Every value printed with ``\\VAR{}`` passes through ``finalize``, which escapes
it with :func:`~slidecert.reports.escape.latex_escape` unless it is a
:class:`~slidecert.reports.escape.Latex` (numbers and sympy formulas made by the filters
below): user text cannot reach TeX unescaped, even if a template forgets a filter.
"""

from __future__ import annotations

from typing import Any

import jinja2

from .escape import Latex, fmt_num, latex_escape

__all__ = ["make_environment"]


def _finalize(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, Latex):
        return value
    return latex_escape(value)


def _num(value: Any, digits: int = 6) -> Latex:
    """Math-mode number, wrapped in $...$."""
    return Latex(f"${fmt_num(value, digits)}$")


def _mnum(value: Any, digits: int = 6) -> Latex:
    """Math-mode number without the dollars (inside a formula)."""
    return fmt_num(value, digits)


def _ljoin(items: Any, sep: str = ", ") -> Latex:
    """Join values, escaping those that are not LaTeX already."""
    return Latex(latex_escape(sep).join(_finalize(x) for x in items))


_BREAK_AFTER = ("\\slcchar{95}", "-{}", "/", "(", ")", ".")  # escaped _, -, and / ( ) .


def _wrap(value: Any) -> Latex:
    """Escaped text that may break after _ - / ( ) . (a long name in a narrow p-column,
    e.g. ``parameter_box_around_(63)``, would otherwise run into the next column).
    LaTeX made by this package is left as it is."""
    if isinstance(value, Latex):
        return value
    text = _finalize(value)
    for mark in _BREAK_AFTER:
        text = text.replace(mark, mark + "\\allowbreak{}")
    return Latex(text)


def make_environment() -> jinja2.Environment:
    """The environment loading ``reports/templates/*.tex.j2`` from the installed package."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("slidecert.reports", "templates"),
        block_start_string="\\BLOCK{", block_end_string="}",
        variable_start_string="\\VAR{", variable_end_string="}",
        comment_start_string="\\#{", comment_end_string="}",
        line_statement_prefix="%%", line_comment_prefix="%#",
        trim_blocks=True, lstrip_blocks=True, autoescape=False,
        undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
        finalize=_finalize,
    )
    env.filters["num"] = _num
    env.filters["mnum"] = _mnum
    env.filters["e"] = latex_escape
    env.filters["ljoin"] = _ljoin
    env.filters["wrap"] = _wrap
    return env
