"""python-control systems -> the spec's model tables, exactly.

A ``control.TransferFunction`` or ``control.StateSpace`` becomes the table the spec file
would hold for the same model (``continuous = {num, den}`` in descending powers of s, or
discrete ``A``, ``B``, ``d`` in ascending powers of z^-1), so that the reader
(:mod:`slidecert.spec`) validates it with exactly the checks of the TOML path.  Every
float is taken as its exact binary value (``Fraction(0.1)``, not 1/10); a state-space
model's transfer function is computed exactly, in rationals (FLINT's characteristic
polynomials):

.. math:: C (sI - A)^{-1} B + D = \\frac{\\det(sI - A + BC) - \\det(sI - A)}{\\det(sI - A)} + D.

A family is given as a callable of named parameters that returns a continuous system,
with a range per parameter; its table is the box of coefficients spanned by the corners of
the parameter box (:func:`family_table`).

``control`` is imported only when one of these functions meets a python-control object:
``import slidecert`` stays light (``tests/test_import_cost.py``).

References
----------
S. H. Cho, (1), (60)-(64).
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from typing import Any

from slidecert.analysis.exact.poly import as_fraction, fmt_g
from slidecert.errors import SpecError

__all__ = ["MAX_FAMILY_PARAMETERS", "family_table", "is_system", "model_table"]

MAX_FAMILY_PARAMETERS = 6
"""Parameters of a family callable: the multi-affinity check evaluates it 3^p times."""
AFFINE_TOLERANCE = 1e-9
"""Relative tolerance of the multi-affinity check (the callable computes in doubles)."""


def is_system(obj: object) -> bool:
    """Whether ``obj`` is a python-control LTI system (without importing ``control``)."""
    control = sys.modules.get("control")
    return control is not None and isinstance(obj, control.LTI)


def _siso(system: Any, field: str) -> None:
    if system.ninputs != 1 or system.noutputs != 1:
        raise SpecError(field, f"a system with {system.ninputs} input(s) and "
                        f"{system.noutputs} output(s): the paper's plant (1) is SISO")


def _coefficients(values: Any, field: str) -> list[Fraction]:
    """Exact values of a coefficient array (floats as stored); NaN and inf refused."""
    import numpy as np

    out = []
    for i, c in enumerate(np.atleast_1d(np.asarray(values)).ravel()):
        if np.iscomplexobj(c) and c.imag != 0:
            raise SpecError(f"{field}[{i}]", f"coefficient {c} is complex")
        x = float(np.real(c))
        if not np.isfinite(x):
            raise SpecError(f"{field}[{i}]", f"{x} is not a finite number")
        out.append(as_fraction(x))
    return out


def _strip(p: list[Fraction]) -> list[Fraction]:
    while len(p) > 1 and p[0] == 0:
        p = p[1:]
    return p


def _charpoly(M: Sequence[Sequence[Fraction]]) -> list[Fraction]:
    """det(sI - M), descending powers of s, exactly (FLINT)."""
    from flint import fmpq, fmpq_mat

    n = len(M)
    if n == 0:
        return [Fraction(1)]
    Q = fmpq_mat(n, n, [fmpq(x.numerator, x.denominator) for row in M for x in row])
    asc = Q.charpoly().coeffs()  # ascending powers
    return [Fraction(int(c.p), int(c.q)) for c in reversed(asc)]


def _transfer_function(system: Any, field: str) -> tuple[list[Fraction], list[Fraction]]:
    """(num, den) in descending powers of s (or z) of a SISO TransferFunction or StateSpace."""
    import control

    if isinstance(system, control.TransferFunction):
        num = _coefficients(system.num[0][0], f"{field}.num")
        den = _coefficients(system.den[0][0], f"{field}.den")
        return _strip(num), _strip(den)
    if not isinstance(system, control.StateSpace):
        raise SpecError(field, f"expected a control.TransferFunction or control.StateSpace, got "
                        f"{type(system).__name__}")
    n = system.nstates
    A = [_coefficients(row, f"{field}.A") for row in system.A] if n else []
    B = _coefficients(system.B, f"{field}.B") if n else []
    C = _coefficients(system.C, f"{field}.C") if n else []
    D = _coefficients(system.D, f"{field}.D")[0]
    den = _charpoly(A)
    closed = _charpoly([[A[i][j] - B[i] * C[j] for j in range(n)] for i in range(n)])
    num = [c - o + D * o for c, o in zip(closed, den, strict=True)]
    return _strip(num), den


def model_table(system: Any, Ts: object | None = None, *, field: str = "plant") -> dict[str, Any]:
    """The spec table of a python-control SISO system: ``continuous`` or ``A, B, d``.

    Parameters
    ----------
    system : control.TransferFunction or control.StateSpace
        Continuous (``dt = 0``) or discrete (``dt > 0`` or ``True``), one input and one output.
    Ts : number, optional
        The sampling period: required for a continuous system (the ZOH), optional for a
        discrete one, whose ``dt`` it must then equal.  A float is its binary value; give
        ``Fraction(4, 10000)`` or ``Decimal("0.0004")`` for the decimal.
    field : str
        The spec field the system stands for (``"plant"``, ``"plants[1]"``), for errors.

    Returns
    -------
    dict
        ``{"continuous": {"num", "den"}, "Ts"}`` (descending powers of s) or
        ``{"A", "B", "d", "Ts"}`` (ascending powers of z^-1), exact :class:`~fractions.Fraction`
        coefficients; ``Ts`` only when known.
    """
    import control

    if not isinstance(system, control.LTI):
        raise SpecError(field, f"expected a control.TransferFunction or control.StateSpace, got "
                        f"{type(system).__name__}")
    _siso(system, field)
    num, den = _transfer_function(system, f"{field}.system")
    if system.isctime():
        table: dict[str, Any] = {"continuous": {"num": num, "den": den}}
        if Ts is not None:
            table["Ts"] = Ts
        return table
    # discrete, num(z)/den(z) in descending powers of z: z^-d B(z^-1)/A(z^-1), d = n - m
    table = {"A": den, "B": num, "d": (len(den) - 1) - (len(num) - 1)}
    dt = None if system.dt is True else as_fraction(float(system.dt))
    if Ts is not None and dt is not None and as_fraction(Ts) != dt:
        raise SpecError(f"{field}.Ts", f"Ts={fmt_g(as_fraction(Ts))} differs from the discrete "
                        f"system's dt={fmt_g(dt)}")
    if Ts is not None or dt is not None:
        table["Ts"] = Ts if Ts is not None else dt
    return table


def family_table(system: Callable[..., Any], ranges: Mapping[str, Sequence[object]], *,
                 name: str | None = None, samples: int = 100, expect_diverge: bool = False,
                 field: str = "family") -> dict[str, Any]:
    """The ``[[families]]`` table of a continuous system whose parameters lie in ranges.

    The family is the box of continuous coefficients spanned by the members at the
    corners of the parameter box: a coefficient equal at every corner is fixed, the others
    are the interval [min, max] over the corners (exact binary values of the doubles
    python-control holds).  That box contains every member when each coefficient is
    affine in each parameter separately (``K``, ``T``, ``T1*T2``, ``T1+T2``: a multi-affine
    function takes its extremes at the corners); this is checked on the 3^p grid of the
    parameters' ends and midpoints, and a callable that fails it (``w**2``) is refused.
    A product or sum computed by the callable is a double (within 1.1e-16 relative of the
    real value); a coefficient that is a parameter itself is the range's end exactly.

    Parameters
    ----------
    system : callable
        ``system(**parameters)`` returns a continuous SISO ``control.TransferFunction`` or
        ``control.StateSpace`` of the same order at every point of the box.
    ranges : mapping
        Parameter name -> ``(lo, hi)`` (numbers, lo <= hi), at most
        :data:`MAX_FAMILY_PARAMETERS` of them.
    name : str, optional
        The family's name (default: the reader's ``"family i"``).
    samples : int
        Monte-Carlo members drawn by ``simulate --monte-carlo`` (uniform in the
        coefficient box, not in the parameters).
    expect_diverge : bool
        Members are expected to diverge (``simulate`` does not exit 1 for them).
    field : str
        The spec field of the family, for errors.

    Returns
    -------
    dict
        The family's table in the spec format (``name``, ``samples``, ``continuous`` with
        ``[lo, hi]`` intervals), for :meth:`slidecert.Spec.build`'s ``families``.
    """
    if not callable(system):
        raise SpecError(f"{field}.system", f"expected a callable of the parameters, got "
                        f"{type(system).__name__}")
    if not isinstance(ranges, Mapping) or not ranges:
        raise SpecError(f"{field}.ranges", "expected a mapping parameter -> (lo, hi), not empty")
    if len(ranges) > MAX_FAMILY_PARAMETERS:
        raise SpecError(f"{field}.ranges", f"{len(ranges)} parameters: at most "
                        f"{MAX_FAMILY_PARAMETERS} (the check evaluates the callable 3^p times)")
    bounds: dict[str, tuple[Fraction, Fraction]] = {}
    for key, rng in ranges.items():
        where = f"{field}.ranges.{key}"
        if isinstance(rng, str) or not isinstance(rng, Sequence) or len(rng) != 2:
            raise SpecError(where, "a range is (lo, hi)")
        try:
            lo, hi = as_fraction(rng[0]), as_fraction(rng[1])
        except (TypeError, ValueError):
            raise SpecError(where, f"expected two finite numbers, got {rng!r}") from None
        if lo > hi:
            raise SpecError(where, f"range ({fmt_g(lo)}, {fmt_g(hi)}) has lo > hi")
        bounds[key] = (lo, hi)
    names = list(bounds)
    levels = {k: (lo, (lo + hi) / 2, hi) for k, (lo, hi) in bounds.items()}
    grid: dict[tuple[int, ...], tuple[list[Fraction], list[Fraction]]] = {}
    for idx in itertools.product((0, 1, 2), repeat=len(names)):
        point = {k: float(levels[k][i]) for k, i in zip(names, idx, strict=True)}
        grid[idx] = _member(system, point, field)
    shape = {(len(n), len(d)) for n, d in grid.values()}
    if len(shape) != 1:
        raise SpecError(f"{field}.system", "the members do not all have the same degrees of num "
                        "and den (a leading coefficient vanishes in the box)")
    corners = [idx for idx in grid if all(i != 1 for i in idx)]
    _check_multi_affine(grid, corners, names, field)
    num_n, den_n = shape.pop()

    def hull(part: int, j: int) -> object:
        vals = [grid[c][part][j] for c in corners]
        lo, hi = min(vals), max(vals)
        return lo if lo == hi else [lo, hi]

    table: dict[str, Any] = {
        "samples": samples,
        "continuous": {"num": [hull(0, j) for j in range(num_n)],
                       "den": [hull(1, j) for j in range(den_n)]},
        "expect_diverge": expect_diverge,
    }
    if name is not None:
        table["name"] = name
    return table


def _member(system: Callable[..., Any], point: Mapping[str, float], field: str,
            ) -> tuple[list[Fraction], list[Fraction]]:
    import control

    try:
        member = system(**point)
    except Exception as exc:  # the user's callable: its failure is bad input, with the point
        raise SpecError(f"{field}.system", f"the callable failed at {dict(point)}: "
                        f"{type(exc).__name__}: {exc}") from None
    if not isinstance(member, control.LTI) or not member.isctime():
        raise SpecError(f"{field}.system", "the callable must return a continuous "
                        "control.TransferFunction or control.StateSpace (families are "
                        f"continuous), got {type(member).__name__} at {dict(point)}")
    _siso(member, f"{field}.system")
    return _transfer_function(member, f"{field}.system")


def _check_multi_affine(grid: Mapping[tuple[int, ...], tuple[list[Fraction], list[Fraction]]],
                        corners: list[tuple[int, ...]], names: list[str], field: str) -> None:
    """Each coefficient at every grid point equals the multilinear interpolant of the corners."""
    for idx, (num, den) in grid.items():
        if idx in corners:
            continue
        for part, coeffs in (("num", num), ("den", den)):
            for j, value in enumerate(coeffs):
                interp = Fraction(0)
                for c in corners:  # weight prod_i (1/2 at a midpoint, else 1 if c_i == idx_i)
                    w = Fraction(1)
                    for ci, ii in zip(c, idx, strict=True):
                        w *= Fraction(1, 2) if ii == 1 else Fraction(int(ci == ii))
                    if w:
                        p = grid[c][0] if part == "num" else grid[c][1]
                        interp += w * p[j]
                scale = max(abs(value), abs(interp), Fraction(1, 10**300))
                if abs(value - interp) > Fraction(AFFINE_TOLERANCE) * scale:
                    mids = [k for k, i in zip(names, idx, strict=True) if i == 1]
                    raise SpecError(f"{field}.system", f"continuous.{part}[{j}] is not affine in "
                                    f"{', '.join(mids)} ({float(value):.6g} at the midpoint, "
                                    f"{float(interp):.6g} interpolated from the corners): the "
                                    "box of corner coefficients would not contain every member; "
                                    "give the coefficients' intervals directly")
