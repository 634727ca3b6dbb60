"""Bounded exogenous inputs in the deviation loop: input disturbance w, output noise n, and
the certified bound on |u|.

The spec's ``[disturbance]`` (:class:`slidecert.analysis.model.spec.Disturbance`) bounds
|w(k)| <= W, added to the plant input, and |n(k)| <= N, added to the output the controller
measures, at every step k >= 0 (both zero before the run, as the plant is at rest).

*The loop in the measured deviation.*  The deviation loop of
:mod:`slidecert.analysis.lmi.lure` is A_t ỹ = C_t ũ - v with v = A_t y_m - C_t u°, ỹ = y -
y_m, ũ = u - u° (u the controller's output).  With the disturbance the plant receives
u + w, so A_t y = C_t (u + w) and

.. math:: A_t ỹ = C_t ũ - (v - C_t w).

The controller sees y + n, so it acts on ŷ = ỹ + n (the deviation it measures) exactly as
it acted on ỹ without noise (the laws (24), (28) are functions of the measured output, the
past inputs and y_m; s as the controller computes it is D1 ŷ).  Since A_t ŷ = A_t ỹ + A_t n,

.. math:: A_t ŷ = C_t ũ - v_{eff}, \\qquad v_{eff} = v - C_t w - A_t n,

which is the Lur'e system of :mod:`.lure` with ŷ in place of ỹ and v_eff in place of v:
every certificate of :mod:`.box`, :mod:`.multiplier` and :mod:`.reaching` applies
unchanged once V̄ bounds |v_eff|.  With (C_t w)(k) = Σ_j c_j w(k-j) and (A_t n)(k) =
n(k) + Σ_i a_i n(k-i),

.. math:: |v_{eff}(k)| <= V̄ + W \\sup_θ Σ_j |c_j| + N \\sup_θ (1 + Σ_i |a_i|),

the sups over the set of true plants the certificate covers: over a box, each |θ_i| at its
larger end point (exact rationals, so exact for a one-point box); over a polytope given by
its vertices, the maximum at the vertices (Σ |θ_i| is convex); over the multiplier LFT
θ = θ_v + Σ_j ε_j f_j, |ε_j| <= 1, the maximum over its points of Σ_i (|θ_v,i| + Σ_j |f_j,i|).

*What the ellipsoid then bounds.*  Its |y - y_m| bound E is a bound on |ŷ|; the true error
is ỹ = ŷ - n, so |y - y_m| <= E + N.  The true s = D1 ỹ (27) = D1 ŷ - D1 n, so
|s| <= min(s_ellipsoid, ||D1||_1 E) + ||D1||_1 N (the first term is
:func:`slidecert.analysis.lmi.certificate._s_bound` of the measured loop).

*The reaching certificate* (:mod:`.reaching`) also needs the running sum Σ_{j<k} v_eff(j).
For a plant with an integrator (A_t(1) = Σ_i a_i = 0, a_0 = 1) the noise part telescopes:
with S(t) = Σ_{m=0}^{t} n(m) (0 for t < 0),

.. math:: Σ_{j<k} (A_t n)(j) = Σ_i a_i S(k-1-i) = -Σ_i a_i Σ_{m=k-i}^{k-1} n(m),

so |Σ_{j<k} A_t n| <= N Σ_i i |a_i|, and the range of the sum widens by that on each side.
The disturbance part Σ_{j<k} C_t w(j) is not bounded by the box's data (a constant w makes
it grow like k C_t(1) W): with W > 0 the reaching certificate of an integrator box is not
tried, and the box says why (:data:`LmiStatus.DISTURBANCE_SUM`); never an unsound bound.
Without an integrator the reaching certificate does not use the sum.

*The bound on |u|.*  ũ(k-1) is the state component x_p of the loop (``LureLoop.matrices``),
so on the certified ellipsoid {x^T Q^{-1} x <= 1} |ũ| <= sqrt(Q_pp), Q the exactly
re-checked matrix in the loop's own coordinates (box.py and multiplier.py solve in scaled
coordinates x = T x' and map back, x Q x^T with Q = T Q' T^T, before the re-check; the
reaching certificate's ρ-ellipsoid gives ũ = (E ρ)_p, as x_1 has no ũ component).  With
u = u° + ũ, |u(k)| <= sup_k |u°(k)| + sqrt(Q_pp), the first term from the proved interval
enclosure of u° (:class:`.reference_bound.ReferenceEnclosure`: u°(k) in [mid - rad,
mid + rad], summed exactly as rationals), the second rounded up (``sqrt_upper``).  It bounds
the controller's output u (the actuator command); the plant's input u + w is within W more.

References
----------
S. H. Cho, (1), (24), (27)-(28).
S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, *Linear Matrix Inequalities in System
and Control Theory*, SIAM 1994, Sec. 6.1.3 (invariant ellipsoids with bounded inputs).
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from slidecert.analysis.exact.linalg import Matrix, quad_form, sqrt_upper
from slidecert.analysis.lmi.reference_bound import ReferenceEnclosure
from slidecert.analysis.model.spec import Disturbance

__all__ = ["cumsum_widening", "u0_sup", "u_bound", "v_extra_box", "v_extra_lft",
           "v_extra_points"]


def _extra(abs_a: Sequence[Fraction], abs_c: Sequence[Fraction], dist: Disturbance) -> Fraction:
    return dist.W * sum(abs_c, Fraction(0)) + dist.N * (1 + sum(abs_a, Fraction(0)))


def v_extra_box(box: Sequence[tuple[Fraction, Fraction]], na: int, dist: Disturbance) -> Fraction:
    """W sup Σ|c_j| + N sup (1 + Σ|a_i|) over the box θ = (a_1..a_na, c_1..c_L) (exact)."""
    if not dist.active:
        return Fraction(0)
    mags = [max(abs(lo), abs(hi)) for lo, hi in box]
    return _extra(mags[:na], mags[na:], dist)


def v_extra_points(thetas: Sequence[Sequence[Fraction]], na: int, dist: Disturbance) -> Fraction:
    """The same sup over the convex hull of ``thetas`` (at a vertex: Σ|θ_i| is convex)."""
    if not dist.active:
        return Fraction(0)
    return max(_extra([abs(x) for x in th[:na]], [abs(x) for x in th[na:]], dist)
               for th in thetas)


def v_extra_lft(points: Sequence[Sequence[Fraction]], directions: Sequence[Sequence[Fraction]],
                na: int, dist: Disturbance) -> Fraction:
    """The same sup over θ_v + Σ_j ε_j f_j, θ_v in the points' hull, |ε_j| <= 1."""
    if not dist.active:
        return Fraction(0)
    spread = [sum((abs(f[i]) for f in directions), Fraction(0)) for i in range(len(points[0]))]
    return max(_extra([abs(x) + r for x, r in zip(p[:na], spread[:na], strict=True)],
                      [abs(x) + r for x, r in zip(p[na:], spread[na:], strict=True)], dist)
               for p in points)


def cumsum_widening(box: Sequence[tuple[Fraction, Fraction]], na: int,
                    dist: Disturbance) -> Fraction | None:
    """How much the range of Σ_{j<k} v_eff(j) widens on each side for members with an
    integrator in ``box``: N Σ_i i sup|a_i|; None when it is not bounded (W > 0)."""
    if dist.W > 0:
        return None
    return dist.N * sum((i * max(abs(lo), abs(hi)) for i, (lo, hi) in enumerate(box[:na], start=1)),
                        Fraction(0))


def u0_sup(enc: ReferenceEnclosure) -> Fraction:
    """A proved sup_k |u°(k)|: max_k |mid_k| + rad_k, as exact rationals of the floats."""
    if enc.N == 0:
        return Fraction(0)
    mags = [abs(float(m)) + float(r) for m, r in zip(enc.u_mid, enc.u_rad, strict=True)]
    k = max(range(len(mags)), key=mags.__getitem__)
    # the float sums above only choose a candidate; the bound is the exact maximum of the
    # candidates within rounding of it
    top = mags[k] * (1 - 1e-12)
    return max(abs(Fraction(float(enc.u_mid[i]))) + Fraction(float(enc.u_rad[i]))
               for i in range(len(mags)) if mags[i] >= top)


def u_bound(Q: Matrix, row: Sequence[Fraction], u0: Fraction) -> Fraction:
    """sup |u| <= u0 + sqrt(row Q row^T), rounded up: ``row`` picks ũ(k-1) from the state."""
    return u0 + sqrt_upper(quad_form(Q, list(row)))
