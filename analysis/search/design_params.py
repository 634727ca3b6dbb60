"""The design search's coordinates: a point of the unit box -> an exact :class:`Design`.

The global search (:mod:`slidecert.analysis.search.design`) moves in [0, 1]^k; this
module maps a point to a design of the :class:`~slidecert.analysis.model.design_space.DesignSpace`
and back (to seed the search with the spec's own design).  Coordinates, in order:

- the roots of D1, two coordinates per pair (``D1_roots`` ``"any"`` or ``"complex"``)
  and one per single real root: a pair (a, w) with a, w in [-r, r] (r the largest
  modulus) is the complex pair a ± i w when w >= 0 (its modulus clipped into the radius
  range) and the real roots a ± |w| when w < 0 (``"any"`` only; each clipped into the
  range), continuous at w = 0, the double root a;  a single real root is
  sign(t) (lo + |t| (hi - lo)) for t in [-1, 1];
- for the robust law (28): log Φ (log-uniform over its range) and λ (uniform), with
  K = (1 - λ) Φ (51).

The design is made exact and short: D1's coefficients are rounded to :data:`D1_DIGITS`
decimals, Φ and K to :data:`SIGNIFICANT` significant digits (decimals, so that the TOML
snippet of a design reads back as the same rationals), and D1 is re-checked Schur
stable exactly (:func:`~slidecert.analysis.model.design.check_design`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction

import numpy as np

from slidecert.analysis.exact.poly import poly, roots_z, schur_stable
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.design_space import DesignSpace
from slidecert.vocabulary.laws import Law

__all__ = ["D1_DIGITS", "SIGNIFICANT", "Coordinates", "d1_roots", "decimal_round"]

D1_DIGITS = 6
"""Decimals kept of D1's coefficients."""
SIGNIFICANT = 4
"""Significant digits kept of Φ and K."""


def decimal_round(x: float, digits: int) -> Fraction:
    """``x`` to ``digits`` significant digits, as the exact rational of that decimal."""
    return Fraction(Decimal(f"{x:.{digits}g}"))


def _coefficient(x: float) -> Fraction:
    return Fraction(round(x * 10**D1_DIGITS), 10**D1_DIGITS)


@dataclass(frozen=True, slots=True, kw_only=True)
class Coordinates:
    """The map between [0, 1]^k and the designs of ``space`` under ``law``."""

    space: DesignSpace
    law: Law
    Phi: Fraction  # the spec's Φ and K: kept for (24), which does not use them
    K: Fraction

    @property
    def pairs(self) -> int:
        return 0 if self.space.D1_roots == "real" else self.space.D1_degree // 2

    @property
    def singles(self) -> int:
        return self.space.D1_degree - 2 * self.pairs

    @property
    def robust(self) -> bool:
        return self.law is Law.ROBUST

    @property
    def dimension(self) -> int:
        return 2 * self.pairs + self.singles + (2 if self.robust else 0)

    def names(self) -> tuple[str, ...]:
        out = [n for i in range(self.pairs) for n in (f"pair {i} a", f"pair {i} w")]
        out += [f"root {i}" for i in range(self.singles)]
        return tuple(out + (["log Phi", "lambda"] if self.robust else []))

    # --- roots -------------------------------------------------------------------------
    def _clip_modulus(self, z: complex) -> complex:
        lo, hi = (float(v) for v in self.space.D1_radius)
        r = abs(z)
        if r > hi:
            return z * hi / r
        if r < lo:
            return complex(lo, 0.0) if r == 0 else z * lo / r
        return z

    def _real(self, t: float) -> float:
        lo, hi = (float(v) for v in self.space.D1_radius)
        u = 2 * t - 1
        return math.copysign(lo + abs(u) * (hi - lo), u) if u != 0 else lo

    def roots(self, x: np.ndarray) -> list[complex]:
        """The roots of D1 (floats) at the point ``x``."""
        hi = float(self.space.D1_radius[1])
        out: list[complex] = []
        for i in range(self.pairs):
            a = (2 * x[2 * i] - 1) * hi
            w = (2 * x[2 * i + 1] - 1) * hi if self.space.D1_roots == "any" else x[2 * i + 1] * hi
            if w >= 0:
                z = self._clip_modulus(complex(a, w))
                out += [z, z.conjugate()]
            else:
                out += [self._clip_modulus(complex(a + w, 0)), self._clip_modulus(complex(a - w, 0))]
        base = 2 * self.pairs
        out += [complex(self._real(x[base + i]), 0) for i in range(self.singles)]
        return out

    def design(self, x: np.ndarray) -> Design | None:
        """The exact design at ``x`` (None when rounding left D1 not Schur stable)."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        coeffs = np.real(np.poly(self.roots(x))) if self.space.D1_degree else np.ones(1)
        D1 = poly(_coefficient(float(c)) for c in coeffs)
        if not D1 or D1[0] != 1 or (len(D1) > 1 and not schur_stable(D1)):
            return None
        if not self.robust:
            return Design(D1=D1, Phi=self.Phi, K=self.K)
        k = 2 * self.pairs + self.singles
        plo, phi = (float(v) for v in self.space.Phi)
        Phi = decimal_round(plo * (phi / plo) ** x[k], SIGNIFICANT)
        llo, lhi = (float(v) for v in self.space.lambda_)
        lam = llo + (lhi - llo) * x[k + 1]
        K = decimal_round((1 - lam) * float(Phi), SIGNIFICANT)  # (51)
        if Phi <= 0 or K <= 0 or K >= 2 * Phi:  # (53)
            return None
        return Design(D1=D1, Phi=Phi, K=K)

    def point(self, design: Design) -> np.ndarray:
        """A point of [0, 1]^k whose design is (close to) ``design`` (clipped into the space)."""
        hi = float(self.space.D1_radius[1]) or 1.0
        lo = float(self.space.D1_radius[0])
        roots = sorted(roots_z(design.D1).tolist(), key=lambda z: (-abs(z.imag), z.real))
        roots += [0j] * (self.space.D1_degree - len(roots))
        roots = roots[:self.space.D1_degree]
        x: list[float] = []
        complex_roots = [z for z in roots if z.imag > 1e-12]
        real_roots = sorted((z.real for z in roots if abs(z.imag) <= 1e-12), reverse=True)
        for _ in range(self.pairs):
            if complex_roots:
                z = complex_roots.pop(0)
                a, w = z.real, abs(z.imag)
            elif len(real_roots) >= 2:
                r1, r2 = real_roots.pop(0), real_roots.pop(-1)
                a, w = (r1 + r2) / 2, -abs(r1 - r2) / 2
            else:
                a, w = (real_roots.pop(0) if real_roots else 0.0), 0.0
            if self.space.D1_roots == "complex":
                x += [(a / hi + 1) / 2, max(w, 0.0) / hi]
            else:
                x += [(a / hi + 1) / 2, (w / hi + 1) / 2]
        rest = real_roots + [z.real for z in complex_roots]
        for i in range(self.singles):
            r = rest[i] if i < len(rest) else 0.0
            span = (hi - lo) or 1.0
            u = math.copysign(max(abs(r) - lo, 0.0) / span, r) if r != 0 else 0.0
            x.append((u + 1) / 2)
        if self.robust:
            plo, phi = (float(v) for v in self.space.Phi)
            ratio = math.log(phi / plo) if phi > plo else 1.0
            x.append(math.log(float(design.Phi) / plo) / ratio if phi > plo else 0.5)
            llo, lhi = (float(v) for v in self.space.lambda_)
            x.append((float(design.lambda_) - llo) / (lhi - llo) if lhi > llo else 0.5)
        return np.clip(np.array(x, dtype=float), 0.0, 1.0)


def d1_roots(design: Design) -> tuple[complex, ...]:
    """The roots in z of D1 (floats), complex pairs as conjugates, sorted by modulus."""
    roots = roots_z(design.D1)
    return tuple(sorted((complex(z) for z in roots), key=lambda z: (abs(z), z.imag)))
