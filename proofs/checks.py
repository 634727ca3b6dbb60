"""Checkers shared by the registry: bounds on sequences, z^-1 identities, well-formed
definitions and printed numbers.  Each returns an :class:`Outcome`; none returns a
verdict (that is derived in :mod:`slidecert.proofs.claims`).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Sequence
from fractions import Fraction

import sympy as sp

from .claims import Outcome
from .seqbounds import Block, Coefficients, bound_decide

__all__ = ["GRID", "GRID_U", "bound_claim", "identity_claim", "number_claim", "well_formed"]

GRID: tuple[tuple[int, int, int], ...] = tuple((n, 0, d) for n in (1, 2, 3) for d in (1, 2, 3))
"""Orders (n, m, d) for which η-bounds are decided: n <= 3, d <= 3 (m does not enter)."""
GRID_U: tuple[tuple[int, int, int], ...] = tuple((n, m, d) for n in (1, 2, 3) for m in (0, 1)
                                                 for d in (1, 2, 3))
"""Orders for u/y bounds: n <= 3, m <= 1, d <= 3."""


def _scope(grid: Sequence[tuple[int, int, int]]) -> str:
    if all(g == (0, 0, 0) for g in grid):
        return "the symbolic (order-free) statement"
    ns = sorted({g[0] for g in grid})
    ms = sorted({g[1] for g in grid})
    ds = sorted({g[2] for g in grid})
    return f"every n<={ns[-1]}, m<={ms[-1]}, d<={ds[-1]}" if len(ms) > 1 or ms[0] else \
        f"every n<={ns[-1]}, d<={ds[-1]}"


def bound_claim(blocks_at: Callable[[Coefficients], Sequence[Block]],
                printed: sp.Expr | Callable[[int, int, int], sp.Expr],
                corrected: sp.Expr | Callable[[int, int, int], sp.Expr] | None,
                correction_text: str | None, norm: int | str, *,
                grid: Sequence[tuple[int, int, int]] = GRID, sequences: str = "eta",
                what: str = "") -> Outcome:
    """A bound on filtered sequences, printed and corrected (:func:`bound_decide`)."""
    holds, cx, why = bound_decide(blocks_at, printed, grid, norm, sequences=sequences)
    method = (f"z3 on the coefficient statement for {_scope(grid)} (norm {norm} in A3/A4); "
              "refutations realised as exact sequences")
    if holds is None:
        return Outcome(holds=None, method=method, reason=f"{why}; a symbolic proof would decide")
    if holds:
        return Outcome(holds=True, method=method,
                       reason=f"{what} proved for {_scope(grid)}".strip())
    corr = None
    if corrected is not None:
        corr, _, _ = bound_decide(blocks_at, corrected, grid, norm, sequences=sequences)
    assert cx is not None
    params = ", ".join(f"{k}={v}" for k, v in cx.items() if k not in ("n", "m", "d", "sequences"))
    seq = cx.get("sequences")
    shown = ""
    if isinstance(seq, dict) and "mu" in seq:
        shown = (f"; sequences u = 0, y = η, μ = {seq['mu']}: |P η(k)| = {seq['|P eta(k)|']} > "
                 f"ν μ m(k) = {seq['nu mu m(k)']}")
    elif isinstance(seq, dict):
        shown = (f"; a unit pulse {seq['pulse at lag']} steps back in the signal of term "
                 f"{seq['block'] + 1}, all else 0: |filtered(k)| = {seq['|filtered(k)|']} > "
                 f"β m(k) = {seq['beta m(k)']}")
    return Outcome(holds=False, method=method, counterexample=cx, correction=correction_text,
                   correction_holds=corr,
                   reason=f"{what} fails at (n,m,d)=({cx['n']},{cx['m']},{cx['d']}), {params}"
                   + shown + (f"; correction proved for {_scope(grid)}" if corr else ""))


def _random_point(syms: Iterable[sp.Symbol], rng: random.Random) -> dict[sp.Symbol, sp.Rational]:
    return {s: sp.Rational(rng.randint(-9, 9) or 1, rng.randint(1, 5)) for s in syms}


def identity_claim(residual: Callable[[int, int, int], sp.Expr],
                   corrected: Callable[[int, int, int], sp.Expr] | None,
                   correction_text: str | None,
                   grid: Sequence[tuple[int, int, int]] = GRID_U, *,
                   what: str = "") -> Outcome:
    """An identity: ``residual(n, m, d)`` (lhs - rhs, in symbols) expands to 0 for each order.

    A failure is witnessed by an exact rational point where the residual is nonzero.
    """
    method = f"sympy expansion of lhs - rhs for {_scope(grid)}"

    def first_failure(res: Callable[[int, int, int], sp.Expr]) -> dict[str, object] | None:
        rng = random.Random(0)
        for n, m, d in grid:
            r = sp.expand(res(n, m, d))
            if r != 0:
                syms = sorted(r.free_symbols, key=str)
                for _ in range(50):
                    pt = _random_point(syms, rng)
                    val = r.xreplace(pt)
                    if val != 0:
                        return {"n": n, "m": m, "d": d, **{str(k): v for k, v in pt.items()},
                                "lhs - rhs": val}
                return {"n": n, "m": m, "d": d, "lhs - rhs": str(r)}
        return None

    cx = first_failure(residual)
    if cx is None:
        return Outcome(holds=True, method=method, reason=f"{what} identity verified for "
                       f"{_scope(grid)}".strip())
    corr = None if corrected is None else first_failure(corrected) is None
    return Outcome(holds=False, method=method, counterexample=cx, correction=correction_text,
                   correction_holds=corr,
                   reason=f"{what} fails at (n,m,d)=({cx['n']},{cx['m']},{cx['d']}), ".strip()
                   + " " + ", ".join(f"{k}={v}" for k, v in cx.items() if k not in ("n", "m", "d"))
                   + " (q = z^-1; U, Y, E mark u, y, η)"
                   + ("; correction verified" if corr else ""))


def well_formed(statement: sp.Basic | Sequence[sp.Basic], declared: Iterable[str], *,
                correction: sp.Basic | Sequence[sp.Basic] | None = None,
                correction_text: str | None = None, what: str = "definition") -> Outcome:
    """A definition holds when every symbol it uses is declared (by the paper's text)."""
    names = set(declared)

    def undeclared(st: sp.Basic | Sequence[sp.Basic]) -> list[str]:
        items: Sequence[sp.Basic] = st if isinstance(st, list | tuple) else [st]  # type: ignore[assignment]
        free: set[str] = set()
        for it in items:
            free |= {str(s) for s in it.free_symbols}
        return sorted(free - names)

    bad = undeclared(statement)
    method = "well-formedness: every symbol declared in the paper's text"
    if not bad:
        return Outcome(holds=True, method=method, reason=f"{what}: well-formed")
    corr = None if correction is None else not undeclared(correction)
    return Outcome(holds=False, method=method, counterexample={"undeclared symbols": bad},
                   correction=correction_text, correction_holds=corr,
                   reason=f"{what}: uses undeclared {', '.join(bad)}")


def number_claim(printed: Fraction, computed: Fraction, decimals: int, *, error: Fraction,
                 what: str, corrected: Fraction | None = None) -> Outcome:
    """A printed number: holds iff the recomputed value rounds to it at the printed digits,
    i.e. |computed - printed| <= 10^-decimals / 2 + error (error: bound of the recomputation)."""
    tol = Fraction(1, 2 * 10**decimals)
    method = f"exact recomputation (error <= {float(error):.1e}), rounding to {decimals} decimals"
    diff = abs(computed - printed)
    if diff <= tol - error:
        return Outcome(holds=True, method=method,
                       reason=f"{what}: recomputed {float(computed):.10g} rounds to the printed "
                              f"{float(printed):g}")
    if diff <= tol + error:
        return Outcome(holds=None, method=method,
                       reason=f"{what}: at the rounding boundary; more digits would decide")
    corr = None
    if corrected is not None:
        corr = abs(computed - corrected) <= tol - error
    return Outcome(holds=False, method=method,
                   counterexample={"printed": f"{float(printed):.12g}",
                                   "recomputed": f"{float(computed):.12g}",
                                   "difference": f"{float(computed - printed):.6g}"},
                   correction=None if corrected is None else f"{float(corrected):g}",
                   correction_holds=corr,
                   reason=f"{what}: printed {float(printed):g}, recomputed "
                          f"{float(computed):.10g}")
