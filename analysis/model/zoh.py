"""Zero-order-hold discretization of a continuous transfer function, in high precision.

The continuous plant num(s)/den(s) is put in controllable canonical form (A_c, B_c, C_c)
and the augmented matrix exponential

.. math:: \\exp\\left(\\begin{bmatrix} A_c & B_c \\\\ 0 & 0 \\end{bmatrix} T_s\\right)
          = \\begin{bmatrix} \\Phi & \\Gamma \\\\ 0 & 1 \\end{bmatrix}

is evaluated with mpmath, from ``DPS`` decimal digits up until two precisions agree.
The discrete denominator is det(zI - Φ) and the numerator is
C adj(zI - Φ) Γ = det(zI - Φ + Γ C) - det(zI - Φ).  The result is returned as exact
rationals of the high-precision values; ``ZOH_ERROR`` bounds their relative distance
from the true (transcendental) coefficients (checked by that agreement).

References
----------
G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
Sec. 4.3 (ZOH equivalent).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import mpmath

from slidecert.limits import MAX_CONTINUOUS_ORDER, MIN_POLE_TS, ZOH_TIME

__all__ = ["DPS", "ZOH_ERROR", "DiscreteTF", "ZohRefused", "check_pole_ts", "zoh"]

DPS = 60
"""Starting precision (decimal digits) of the ZOH computation."""
DPS_STEP = 30
"""Extra digits per refinement; the result is accepted when two precisions agree."""
MAX_DPS = 600
"""Largest precision tried before giving up (ValueError)."""
DPS_COST_EXPONENT = 1.6
"""An evaluation at p digits is assumed to cost (p / p_prev)^1.6 times the previous one
(mpmath's multiplication at these sizes); the next precision is not started when it
would end past ``slidecert.limits.ZOH_TIME``."""
ZOH_ERROR = Fraction(1, 10**45)
"""Bound on the relative error of each returned coefficient: two successive precisions
agree to it, the second having DPS_STEP more digits."""
MAX_POLE_TS = 10**4
"""Refuse plants whose poles may satisfy |p| Ts > MAX_POLE_TS (e^(p Ts) < 10^-4000)."""


class ZohRefused(ValueError):
    """The plant is outside what the high-precision ZOH handles (too stiff for Ts, too
    high an order, no agreement within MAX_DPS digits or ZOH_TIME seconds); ``about``
    is the spec key at fault, ``"continuous.den"`` or ``"Ts"``."""

    def __init__(self, message: str, about: str = "continuous.den") -> None:
        super().__init__(message)
        self.about = about


@dataclass(frozen=True, slots=True, kw_only=True)
class DiscreteTF:
    """z^-d B(z^-1) / A(z^-1) with A monic; coefficients in ascending powers of z^-1."""

    A: tuple[Fraction, ...]
    B: tuple[Fraction, ...]
    d: int


def _charpoly(M: mpmath.matrix) -> list[mpmath.mpf]:
    """Coefficients [1, c_1, ..., c_n] of det(zI - M), Faddeev-LeVerrier."""
    n = M.rows
    coeffs = [mpmath.mpf(1)]
    Mk = mpmath.eye(n)  # M_1 = I
    for k in range(1, n + 1):
        AM = M * Mk
        ck = -sum(AM[i, i] for i in range(n)) / k
        coeffs.append(ck)
        Mk = AM + ck * mpmath.eye(n)
    return coeffs


def zoh(num: Sequence[Fraction], den: Sequence[Fraction], Ts: Fraction) -> DiscreteTF:
    """ZOH equivalent of num(s)/den(s); see :func:`_zoh` (results are memoised: branch and
    bound over plant boxes asks for the same corners many times)."""
    return _zoh_cached(tuple(Fraction(c) for c in num), tuple(Fraction(c) for c in den),
                       Fraction(Ts), DPS)


@functools.lru_cache(maxsize=4096)
def _zoh_cached(num: tuple[Fraction, ...], den: tuple[Fraction, ...], Ts: Fraction,
                dps: int) -> DiscreteTF:
    return _zoh(num, den, Ts, dps)


def _zoh(num: Sequence[Fraction], den: Sequence[Fraction], Ts: Fraction,
         start_dps: int) -> DiscreteTF:
    """ZOH equivalent of num(s)/den(s) (descending powers of s), strictly proper.

    Returns the discrete model in the paper's form (1): z^-d B(z^-1)/A(z^-1).

    The work starts at ``DPS`` digits and repeats with ``DPS_STEP`` more until two
    successive precisions agree to ``ZOH_ERROR`` (relative, every coefficient): the
    numerator is a difference of determinants, and Faddeev-LeVerrier loses digits with
    the order, so a fixed 60 digits does not give 1e-45 for every plant (n = 10 at
    Ts = 1e-3 kept only 24 correct digits of B).  The numerator is computed for the
    normalised num (largest coefficient 1) and scaled back exactly, so a tiny or huge
    gain costs no digits.  Raises ``ValueError`` for a plant too stiff for ``Ts``
    (|pole| Ts may exceed ``MAX_POLE_TS``), for an order above
    ``slidecert.limits.MAX_CONTINUOUS_ORDER``, when no precision up to ``MAX_DPS`` agrees,
    or when the next precision would end past ``slidecert.limits.ZOH_TIME`` seconds.
    """
    num = [Fraction(c) for c in num]
    den = [Fraction(c) for c in den]
    while num and num[0] == 0:
        num.pop(0)
    while den and den[0] == 0:
        den.pop(0)
    n = len(den) - 1
    if n < 1 or not num or len(num) - 1 >= n:
        raise ValueError("the continuous plant must be strictly proper with order >= 1")
    if Ts <= 0:
        raise ValueError(f"Ts={float(Ts):g} must be > 0")
    if n > MAX_CONTINUOUS_ORDER:
        raise ZohRefused(f"order {n} > {MAX_CONTINUOUS_ORDER} (slidecert.limits."
                         "MAX_CONTINUOUS_ORDER): the high-precision ZOH would take minutes")
    # Fujiwara: every pole p has |p| <= 2 max_j |den_j/den_0|^(1/j)
    log_bound = max((_log10(c / den[0]) / j for j, c in enumerate(den) if j and c),
                    default=-math.inf)
    if log_bound > -math.inf and math.log10(2) + log_bound + _log10(Ts) > math.log10(
            MAX_POLE_TS):
        raise ZohRefused(f"the poles may reach |p| ~ {2 * 10**min(log_bound, 300):.3g} rad/s: "
                         f"|p| Ts > {MAX_POLE_TS} at Ts={float(Ts):g}, too stiff for a ZOH model "
                         "(its discrete pole e^(p Ts) is below any usable precision)")
    gain = max(abs(c) for c in num)
    unit_num = [c / gain for c in num]
    dps = start_dps
    start = time.monotonic()
    prev = _zoh_at(unit_num, den, Ts, dps)
    last = time.monotonic() - start
    while True:
        elapsed = time.monotonic() - start
        if elapsed + last * ((dps + DPS_STEP) / dps) ** DPS_COST_EXPONENT > ZOH_TIME:
            raise ZohRefused(f"the ZOH did not settle to {float(ZOH_ERROR):g} relative within "
                             f"the time limit {ZOH_TIME:g} s (slidecert.limits.ZOH_TIME; order "
                             f"{n}, {dps} digits reached after {elapsed:.1f} s): an "
                             "ill-conditioned plant (poles spread over many decades, or "
                             "repeated) -- give a discrete model A, B, d")
        t0 = time.monotonic()
        dps += DPS_STEP
        cur = _zoh_at(unit_num, den, Ts, dps)
        last = time.monotonic() - t0
        if cur is not None and _agree(prev, cur):
            # rounded back to DPS digits (relative 1e-60, far inside ZOH_ERROR): the
            # rationals stay as compact as a single DPS-digit evaluation's
            A = _keep_integrators(tuple(_round(c) for c in cur.A), _zero_poles(den))
            return DiscreteTF(A=A, B=tuple(gain * _round(c) for c in cur.B), d=cur.d)
        if dps >= MAX_DPS:
            raise ZohRefused(f"the ZOH did not settle to {float(ZOH_ERROR):g} relative within "
                             f"{MAX_DPS} digits (ill-conditioned plant)")
        prev = cur


def check_pole_ts(den: Sequence[Fraction], Ts: Fraction) -> None:
    """Refuse (ZohRefused, ``about="Ts"``) a Ts too small for the plant's poles: every
    nonzero pole with |p| Ts below ``slidecert.limits.MIN_POLE_TS`` (Fujiwara's bound
    |p| <= 2 max_j |den_j/den_0|^(1/j) on the poles other than s = 0)."""
    den = [Fraction(c) for c in den]
    while den and den[0] == 0:
        den.pop(0)
    slow = list(den[:len(den) - _zero_poles(den)])  # poles at s = 0 are exact (z = 1)
    if len(slow) > 1:
        fast = max(_log10(c / slow[0]) / j for j, c in enumerate(slow) if j and c)
        bound = math.log10(2) + fast + _log10(Ts)
        if bound < math.log10(MIN_POLE_TS):
            raise ZohRefused(f"Ts={float(Ts):g} too small for the plant's poles: every nonzero "
                             f"pole has |p| Ts < 1e{math.ceil(bound)} (below "
                             f"{MIN_POLE_TS:g}, slidecert.limits.MIN_POLE_TS), so every discrete "
                             "pole e^(p Ts) lies that close to z = 1, where double precision "
                             "(and, further down, the ZOH's digits) cannot tell the plant from "
                             "a chain of integrators; give a longer Ts", about="Ts")


def _zero_poles(den: Sequence[Fraction]) -> int:
    """How many poles of den(s) are exactly s = 0 (trailing zero coefficients)."""
    r = 0
    while r < len(den) - 1 and den[len(den) - 1 - r] == 0:
        r += 1
    return r


def _keep_integrators(A: tuple[Fraction, ...], r: int) -> tuple[Fraction, ...]:
    """A with its r exact factors (1 - z^-1) restored.

    A pole at s = 0 is a pole at z = 1 exactly, but rounding each coefficient to DPS
    digits leaves A(1) ~ 1e-60 instead of 0; the loops of (28) outside the boundary layer
    rely on the exact factor (analysis/lmi/reaching.py).  Dividing by (1 - z^-1) and
    dropping the remainder (of the rounding's size, checked) moves no coefficient by more
    than that remainder.
    """
    for _ in range(r):
        q = [A[0]]
        for c in A[1:-1]:
            q.append(c + q[-1])
        rem = A[-1] + q[-1]
        if abs(rem) > ZOH_ERROR * max(abs(c) for c in A):
            return A  # not a factor after all: leave the coefficients as computed
        A = tuple([q[0]] + [q[i] - q[i - 1] for i in range(1, len(q))] + [-q[-1]])
    return A


def _round(c: Fraction) -> Fraction:
    """c rounded to DPS significant digits (binary), as an exact rational."""
    with mpmath.workdps(DPS):
        return _exact(mpmath.mpf(c.numerator) / c.denominator)


def _exact(x: mpmath.mpf) -> Fraction:
    sign, man, exp, _ = mpmath.mpf(x)._mpf_
    value = Fraction(int(man)) * (Fraction(2) ** int(exp))
    return -value if sign else value


def _log10(x: Fraction) -> float:
    """log10 |x| of a nonzero rational, without overflow or underflow to float."""
    return math.log10(abs(x.numerator)) - math.log10(x.denominator)


def _agree(p: DiscreteTF | None, q: DiscreteTF | None) -> bool:
    if p is None or q is None:
        return False
    if p.d != q.d or len(p.A) != len(q.A) or len(p.B) != len(q.B):
        return False
    return all(abs(x - y) <= ZOH_ERROR * abs(y) for x, y in zip(p.A + p.B, q.A + q.B,
                                                                strict=True))


def _zoh_at(num: list[Fraction], den: list[Fraction], Ts: Fraction,
            dps: int) -> DiscreteTF | None:
    """One ZOH evaluation at ``dps`` digits (see :func:`zoh`); None if the numerator is
    lost in cancellation at this precision."""
    n = len(den) - 1
    zero = mpmath.mpf(10) ** (-(2 * dps) // 3)  # noise floor of a coefficient, relative
    with mpmath.workdps(dps):
        lead = mpmath.mpf(den[0].numerator) / den[0].denominator
        alpha = [mpmath.mpf(c.numerator) / c.denominator / lead for c in den[1:]]
        beta_full = [mpmath.mpf(0)] * (n - len(num)) + [
            mpmath.mpf(c.numerator) / c.denominator / lead for c in num
        ]
        T = mpmath.mpf(Ts.numerator) / Ts.denominator
        # controllable canonical form: x' = A_c x + B_c u, y = C_c x
        M = mpmath.zeros(n + 1, n + 1)
        for j in range(n):
            M[0, j] = -alpha[j] * T
        for i in range(1, n):
            M[i, i - 1] = T
        M[0, n] = T  # B_c = e_1
        E = mpmath.expm(M)
        Phi = mpmath.matrix(n, n)
        Gamma = mpmath.matrix(n, 1)
        for i in range(n):
            Gamma[i, 0] = E[i, n]
            for j in range(n):
                Phi[i, j] = E[i, j]
        # C_c = [beta_1 ... beta_n] (numerator beta_1 s^(n-1) + ... + beta_n)
        GC = mpmath.matrix(n, n)
        for i in range(n):
            for j in range(n):
                GC[i, j] = Gamma[i, 0] * beta_full[j]
        a = _charpoly(Phi)
        b_plus_a = _charpoly(Phi - GC)
        numz = [b_plus_a[i] - a[i] for i in range(n + 1)]  # descending powers of z
        scale = max(abs(c) for c in numz)
        if scale == 0:
            return None  # all digits cancelled: try more
        # numz[0] is z^n: zero for a strictly proper plant. Leading zeros set the delay.
        k = 0
        while k <= n and abs(numz[k]) <= zero * scale:
            k += 1
        d = k
        Bz = list(numz[k:])
        while Bz and abs(Bz[-1]) <= zero * scale:
            Bz.pop()

        A = tuple(_exact(c) for c in a)
        B = tuple(_exact(c) for c in Bz)
    return DiscreteTF(A=A, B=B, d=d)
