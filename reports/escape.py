"""LaTeX escaping of user text, and the :class:`Latex` marker for text that is already LaTeX.

Every string that reaches a template is escaped unless it is a :class:`Latex` (made by
this package from numbers and sympy expressions, never from user input).  The escape
covers the ten special characters ``\\ { } $ & # ^ _ ~ %``, the ASCII characters that
OT1 fonts typeset as something else (``< > | "``), control characters, and every
non-ASCII character: accented Latin letters become accent commands, Greek letters and a
few symbols become math, anything else is shown as ``[U+XXXX]``.  The result uses only
Type 1 fonts of the base TeX Live packages, so ``pdftotext`` gives the original text
back for ASCII input (a title ``\\input{/etc/passwd}`` is printed, not executed).
"""

from __future__ import annotations

import math
import unicodedata
from fractions import Fraction

__all__ = ["Latex", "fmt_float", "fmt_num", "latex_escape"]


class Latex(str):
    """A string that is LaTeX source already (the template environment does not escape it)."""

    __slots__ = ()


def _tt(code: int) -> str:
    return f"\\slcchar{{{code}}}"  # defined in the preamble: {\ttfamily\char<code>}


_ASCII: dict[str, str] = {
    "\\": _tt(92), "{": "\\{", "}": "\\}", "$": _tt(36), "&": "\\&", "#": "\\#",
    "^": _tt(94), "_": _tt(95), "~": _tt(126), "%": "\\%", "<": _tt(60), ">": _tt(62),
    "|": _tt(124), '"': _tt(34), "`": _tt(18), "'": _tt(13), "-": "-{}",
    "\n": " ", "\t": " ", "\r": " ",
}

_ACCENTS: dict[str, str] = {
    "\u0300": "`", "\u0301": "'", "\u0302": "^", "\u0303": "~", "\u0304": "=",
    "\u0306": "u", "\u0307": ".", "\u0308": '"', "\u030a": "r", "\u030b": "H",
    "\u030c": "v", "\u0327": "c", "\u0328": "k",
}

_MATH_ACCENTS: dict[str, str] = {
    "\u0300": "grave", "\u0301": "acute", "\u0302": "hat", "\u0303": "tilde",
    "\u0304": "bar", "\u0306": "breve", "\u0307": "dot", "\u0308": "ddot", "\u030c": "check",
}
"""Combining marks on a Greek letter (typeset in math): θ̄ -> $\\bar{\\theta}$."""

_GREEK = ["alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota",
          "kappa", "lambda", "mu", "nu", "xi", "omicron", "pi", "rho", "final sigma", "sigma",
          "tau", "upsilon", "phi", "chi", "psi", "omega"]

_SYMBOLS: dict[str, str] = {
    "\u00b5": "$\\mu$", "\u00b0": "$^{\\circ}$", "\u00b1": "$\\pm$", "\u00d7": "$\\times$",
    "\u00f7": "$\\div$", "\u2212": "$-$", "\u2264": "$\\leq$", "\u2265": "$\\geq$",
    "\u2260": "$\\neq$", "\u221e": "$\\infty$", "\u2013": "--", "\u2014": "---",
    "\u2018": "`", "\u2019": "'", "\u201c": "``", "\u201d": "''", "\u00a0": "~",
    "\u2026": "\\ldots{}", "\u00df": "\\ss{}", "\u00e6": "\\ae{}", "\u00c6": "\\AE{}",
    "\u00f8": "\\o{}", "\u00d8": "\\O{}", "\u0142": "\\l{}", "\u0141": "\\L{}",
    "\u00e5": "\\aa{}", "\u00c5": "\\AA{}", "\u0131": "\\i{}", "\u00a7": "\\S{}",
}


def _greek(ch: str) -> str | None:
    name = unicodedata.name(ch, "")
    for prefix, upper in (("GREEK SMALL LETTER ", False), ("GREEK CAPITAL LETTER ", True)):
        if name.startswith(prefix):
            word = name[len(prefix):].lower()
            word = {"lamda": "lambda"}.get(word, word)  # Unicode spells it LAMDA
            if word not in _GREEK or word in ("omicron", "final sigma"):
                return {"omicron": "o", "final sigma": "$\\varsigma$"}.get(word)
            if upper:
                word = word.capitalize()
                if word in ("Alpha", "Beta", "Epsilon", "Zeta", "Eta", "Iota", "Kappa", "Mu",
                            "Nu", "Rho", "Tau", "Chi"):
                    return word[0] if word != "Chi" else "X"
            return f"$\\{word}$"
    return None


def _non_ascii(ch: str) -> str:
    if ch in _SYMBOLS:
        return _SYMBOLS[ch]
    greek = _greek(ch)
    if greek is not None:
        return greek
    decomposed = unicodedata.normalize("NFD", ch)
    base, marks = decomposed[0], decomposed[1:]
    if base.isascii() and base.isalpha() and marks and all(m in _ACCENTS for m in marks):
        out = "\\i{}" if base == "i" else ("\\j{}" if base == "j" else base)
        for mark in marks:
            out = f"\\{_ACCENTS[mark]}{{{out}}}"
        return out
    return f"\\slcuni{{{ord(ch):04X}}}"  # [U+XXXX] in typewriter


def latex_escape(text: object) -> Latex:
    """LaTeX for arbitrary user text: every character is typeset, none is interpreted.

    Examples
    --------
    >>> latex_escape("50% & more")
    '50\\\\% \\\\& more'
    """
    if isinstance(text, Latex):
        return text
    out: list[str] = []
    accentable = False  # out[-1] is a letter a following combining mark may go on
    greek = False  # out[-1] is a Greek letter in math ($\\theta$): a mark becomes a math accent
    for ch in unicodedata.normalize("NFC", str(text)):
        if accentable and ch in _ACCENTS:  # a mark with no precomposed form: V̄ -> \\={V}
            out[-1] = f"\\{_ACCENTS[ch]}{{{out[-1]}}}"
            continue
        if greek and ch in _MATH_ACCENTS:  # θ̄ (the paper's θ̄_2) -> $\\bar{\\theta}$
            out[-1] = f"$\\{_MATH_ACCENTS[ch]}{{{out[-1][1:-1]}}}$"
            continue
        accentable = ch.isascii() and ch.isalpha()
        greek = False
        if ch in _ASCII:
            out.append(_ASCII[ch])
        elif ch.isascii():
            out.append(ch if ch.isprintable() else f"\\slcuni{{{ord(ch):04X}}}")
        else:
            out.append(_non_ascii(ch))
            greek = _greek(ch) is not None and out[-1].startswith("$\\") and out[-1].endswith("$")
    return Latex("".join(out))


def fmt_float(x: float, digits: int = 6) -> Latex:
    """A float in LaTeX math-mode notation with ``digits`` significant digits (1.2\\times10^{-5})."""
    if math.isnan(x):
        return Latex("\\mathrm{NaN}")
    if math.isinf(x):
        return Latex("\\infty" if x > 0 else "-\\infty")
    if x == 0:
        return Latex("0")
    mant, _, exp = f"{x:.{digits}g}".partition("e")
    if not exp:
        return Latex(mant)
    e = int(exp)
    return Latex(f"{mant}\\times 10^{{{e}}}")


def fmt_num(x: object, digits: int = 6) -> Latex:
    """Any number (int, Fraction, float, numpy or sympy number) for math mode; None -> ---."""
    if x is None:
        return Latex("\\text{---}")
    if isinstance(x, bool):
        return Latex("\\text{" + ("yes" if x else "no") + "}")
    if isinstance(x, int):
        return Latex(str(x))
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return Latex(str(x.numerator))
        return fmt_float(float(x), digits)
    try:
        return fmt_float(float(x), digits)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return Latex("\\text{" + latex_escape(x) + "}")
