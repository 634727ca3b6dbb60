"""Hypothesis strategies for property-based tests of the paper's bounds.

Users who write their own tests import them::

    from hypothesis import given
    from slidecert.testing import designs, plants

    @given(data=st.data())
    def test_my_bound(data):
        plant = data.draw(plants(max_n=4))
        design = data.draw(designs(plant))
        ...

Every strategy builds its objects so that the paper's assumptions hold *by
construction* (no ``assume``, so no filtered-out examples):

- ``plants``: B(z^-1) = b0 prod (1 - z_i z^-1) with every zero z_i strictly inside the
  unit circle (minimum phase, b0 != 0), A(z^-1) = prod (1 - p_j z^-1) monic.  Real
  zeros (and real parts of complex zeros) lie on the lattice k/20, real poles (and
  real parts of complex poles) on the odd multiples of 1/40, and complex roots have
  imaginary part at least 1/20, so no pole is closer than 1/40 to a zero: A and B
  are coprime (A1) with a margin far above the near-cancellation warning.
- ``designs``: D1 monic with every root inside |z| <= 9/10 (strictly stable) and
  deg D1 <= n + d - 1 (the Diophantine equation (6) is solvable), Φ > 0, K > 0.
- ``uncertainties``: 0 < σ < 1 (2), norm 1, 2 or "inf" (A3, A4).
- ``specs``: whole specs, small and fast (a discrete nominal plant, a short ellipse
  reference, optionally a perturbed true plant), built through :meth:`Spec.build`, so
  they pass the spec reader's validation.

Property tests of certificates need settings of their own: one example runs exact
arithmetic and an SDP (a second or more), and hypothesis' default shrinking may then take
minutes.  :func:`register_profiles` registers them::

    from hypothesis import settings
    import slidecert.testing

    slidecert.testing.register_profiles()
    settings.load_profile("slidecert")       # or @settings(settings.get_profile("slidecert"))

All coefficients are exact rationals (:class:`fractions.Fraction`).

References
----------
S. H. Cho, (1), (2), (6), (28), A1-A4.
"""

from __future__ import annotations

import math
from fractions import Fraction

from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st

from slidecert.analysis.exact.poly import Poly, poly_mul
from slidecert.analysis.model.design import Design, Uncertainty
from slidecert.analysis.model.plant import Plant, plant_from_discrete
from slidecert.analysis.model.spec import Spec

__all__ = ["PROFILES", "designs", "plants", "register_profiles", "roots_polynomial", "specs",
           "uncertainties"]

ZERO_GRID = 20
"""Zeros of B (and their real parts) are multiples of 1/ZERO_GRID."""
POLE_GRID = 40
"""Poles of A (and their real parts) are odd multiples of 1/POLE_GRID: never a zero."""

_ONE: Poly = (Fraction(1),)
_NORMS: tuple[int | str, ...] = (1, 2, "inf")


def _real_factor(r: Fraction) -> Poly:
    return (Fraction(1), -r)  # 1 - r z^-1


def _complex_factor(re: Fraction, im: Fraction) -> Poly:
    return (Fraction(1), -2 * re, re * re + im * im)  # (1 - z z^-1)(1 - z̄ z^-1)


@st.composite
def roots_polynomial(draw: st.DrawFn, degree: int, *, max_modulus: Fraction,
                     grid: int, odd: bool = False, complex_roots: bool = True) -> Poly:
    """Monic prod (1 - r z^-1) of ``degree`` roots with |r| <= max_modulus.

    Real roots (and real parts) are multiples of 1/grid, only the odd ones when
    ``odd``; complex pairs have imaginary part a positive multiple of 1/grid.
    """
    out = _ONE
    left = degree
    k_max = math.floor(max_modulus * grid)
    while left > 0:
        pair = complex_roots and left >= 2 and draw(st.booleans())
        if pair:
            # real part: |re| small enough to leave room for im >= 1/grid
            re_max = math.isqrt(max(0, math.floor((max_modulus * grid) ** 2) - 1))
            re = _lattice(draw, re_max, grid, odd)
            room = (max_modulus * grid) ** 2 - (re * grid) ** 2
            im_max = max(1, math.isqrt(math.floor(room)))
            im = Fraction(draw(st.integers(1, im_max)), grid)
            out = poly_mul(out, _complex_factor(re, im))
            left -= 2
        else:
            out = poly_mul(out, _real_factor(_lattice(draw, k_max, grid, odd)))
            left -= 1
    return out


def _lattice(draw: st.DrawFn, k_max: int, grid: int, odd: bool) -> Fraction:
    """A multiple of 1/grid in [-k_max/grid, k_max/grid] (odd multiples if ``odd``)."""
    if odd:
        j_max = (k_max - 1) // 2
        return Fraction(2 * draw(st.integers(-j_max - 1, j_max)) + 1, grid)
    return Fraction(draw(st.integers(-k_max, k_max)), grid)


@st.composite
def plants(draw: st.DrawFn, max_n: int = 6, max_m: int = 4, max_d: int = 4, *,
           min_n: int = 1, min_m: int = 0, min_d: int = 1,
           max_zero_modulus: Fraction = Fraction(9, 10),
           max_pole_modulus: Fraction = Fraction(6, 5),
           Ts: Fraction | None = None) -> Plant:
    """Plants (1) that satisfy A1, b0 != 0 and minimum phase by construction.

    Parameters
    ----------
    max_n, max_m, max_d, min_n, min_m, min_d
        Ranges of the orders n = deg A, m = deg B and the delay d >= 1.
    max_zero_modulus
        Every zero of B lies in |z| <= max_zero_modulus (< 1: minimum phase).
    max_pole_modulus
        Every pole lies in |z| <= max_pole_modulus; the paper lets A be unstable
        (its own example has an integrator), so the default exceeds 1.
    Ts
        Sampling period recorded in the plant (optional).
    """
    if not 1 <= min_n <= max_n or not 0 <= min_m <= max_m or not 1 <= min_d <= max_d:
        raise ValueError("need 1 <= min_n <= max_n, 0 <= min_m <= max_m, 1 <= min_d <= max_d")
    if not 0 < max_zero_modulus < 1:
        raise ValueError("max_zero_modulus must lie in (0, 1): B minimum phase")
    n = draw(st.integers(min_n, max_n))
    m = draw(st.integers(min_m, max_m))
    d = draw(st.integers(min_d, max_d))
    A = roots_polynomial(n, max_modulus=max_pole_modulus, grid=POLE_GRID, odd=True)
    monic_B = roots_polynomial(m, max_modulus=max_zero_modulus, grid=ZERO_GRID)
    A_poly = draw(A)
    B_poly = draw(monic_B)
    sign = draw(st.sampled_from((1, -1)))
    b0 = sign * Fraction(draw(st.integers(1, 200)), draw(st.sampled_from((1, 10, 100, 1000))))
    B = tuple(b0 * c for c in B_poly)
    return plant_from_discrete(A_poly, B, d, Ts=Ts, field_prefix="plant")


@st.composite
def designs(draw: st.DrawFn, plant: Plant, *, min_degree: int = 1,
            max_root_modulus: Fraction = Fraction(9, 10), lambda_stable: bool = True) -> Design:
    """Designs (D1, Φ, K) admissible for ``plant``.

    D1 is monic with its roots in |z| <= max_root_modulus (strictly stable) and
    min_degree <= deg D1 <= n + d - 1, so (6) has its unique solution.  Φ > 0 and
    K > 0; with ``lambda_stable`` also K < 2Φ, i.e. |λ| = |1 - K/Φ| < 1 as (53) asks.
    """
    top = plant.n + plant.d - 1
    degree = draw(st.integers(min(min_degree, top), top))
    D1 = draw(roots_polynomial(degree, max_modulus=max_root_modulus, grid=ZERO_GRID))
    Phi = Fraction(draw(st.integers(1, 1000)), draw(st.sampled_from((1, 10, 100))))
    K_max = 2 * Phi if lambda_stable else 100 * Phi
    # K = t K_max with t in (0, 1) on a grid
    K = K_max * Fraction(draw(st.integers(1, 999)), 1000)
    return Design(D1=D1, Phi=Phi, K=K)


@st.composite
def uncertainties(draw: st.DrawFn, *, with_mu: bool = False) -> Uncertainty:
    """Uncertainty descriptions: σ in (0, 1) (2), norm in {1, 2, "inf"} (A3, A4)."""
    sigma = Fraction(draw(st.integers(1, 999)), 1000)
    norm = draw(st.sampled_from(_NORMS))
    mu = Fraction(draw(st.integers(0, 1000)), 10**6) if with_mu else None
    return Uncertainty(sigma=sigma, norm=norm, mu=mu)


@st.composite
def specs(draw: st.DrawFn, *, max_n: int = 2, max_m: int = 1, max_d: int = 2,
          Ts: Fraction = Fraction(1, 1000), points_per_rev: tuple[int, int] = (8, 32),
          revolutions: tuple[int, int] = (2, 3), perturbed: bool = False) -> Spec:
    """Whole valid specs, small enough that a certificate of one takes about a second.

    The nominal plant is discrete (:func:`plants`, recorded with ``Ts``), the design
    :func:`designs` of it (|λ| < 1), the uncertainty :func:`uncertainties`; the reference
    an ellipse with unequal semi-axes (never the zero reference), ``points_per_rev`` and
    ``revolutions`` in the given ranges, one ramp revolution and a one-revolution steady
    window.  Every spec is built through :meth:`Spec.build`: the reader's validation.

    Parameters
    ----------
    max_n, max_m, max_d
        Largest orders n = deg A, m = deg B and delay d of the nominal plant.
    Ts
        Sampling period in s recorded in the plant.
    points_per_rev
        Range (lo, hi) of the reference's points per revolution (N of (59)).
    revolutions
        Range (lo, hi) of the revolutions, lo >= 2 (one ramp, one steady).
    perturbed
        Add a second true plant, ``"perturbed"``: the nominal A with B scaled by a factor
        in [9/10, 11/10] (a gain error).

    Returns
    -------
    SearchStrategy of Spec
        Specs with true plants ``["nominal"]`` (and ``"perturbed"``) and no families.
    """
    if revolutions[0] < 2 or not revolutions[0] <= revolutions[1]:
        raise ValueError("revolutions: need 2 <= lo <= hi (one ramp and one steady revolution)")
    if not 4 <= points_per_rev[0] <= points_per_rev[1]:
        raise ValueError("points_per_rev: need 4 <= lo <= hi")
    plant = draw(plants(max_n=max_n, max_m=max_m, max_d=max_d, Ts=Ts))
    design = draw(designs(plant))
    unc = draw(uncertainties())
    a = Fraction(draw(st.integers(1000, 30000)), 1000)  # mm
    b = a * (1 - Fraction(draw(st.integers(1, 100)), 1000))  # b < a: never a circle
    table = {"A": list(plant.A), "B": list(plant.B), "d": plant.d, "Ts": Ts}
    true_plants: list[dict[str, object]] = [{"name": "nominal"}]
    if perturbed:
        gain = Fraction(draw(st.integers(90, 110)), 100)
        true_plants.append({"name": "perturbed", "A": list(plant.A),
                            "B": [gain * c for c in plant.B], "d": plant.d})
    return Spec.build(
        plant=table, design={"D1": list(design.D1), "Phi": design.Phi, "K": design.K},
        uncertainty={"sigma": unc.sigma, "norm": unc.norm},
        reference={"semi_axes": [a, b], "points_per_rev": draw(st.integers(*points_per_rev)),
                   "revolutions": draw(st.integers(*revolutions)), "ramp_revs": 1, "unit": "um"},
        plants=true_plants, simulation={"steady_revs": 1}, title="slidecert.testing.specs")


PROFILES: dict[str, dict[str, object]] = {
    "slidecert": {"deadline": None, "max_examples": 10,
                  "phases": (Phase.explicit, Phase.reuse, Phase.generate),
                  "suppress_health_check": (HealthCheck.too_slow,)},
    "slidecert-thorough": {"deadline": None, "max_examples": 100,
                           "phases": (Phase.explicit, Phase.reuse, Phase.generate, Phase.target,
                                      Phase.shrink),
                           "suppress_health_check": (HealthCheck.too_slow,)},
}
"""The hypothesis profiles :func:`register_profiles` registers.

``slidecert``: for property tests of certificates and bounds, whose examples take seconds
(exact arithmetic, SDPs, simulations): no deadline (a slow example is not a failure), 10
examples, and no shrink phase (shrinking a failure of a certificate can take minutes; the
failing example is still reported, unshrunk).  ``slidecert-thorough``: 100 examples with
shrinking, for a nightly run."""


def register_profiles() -> tuple[str, ...]:
    """Register the hypothesis settings profiles of :data:`PROFILES`.

    Load one with ``hypothesis.settings.load_profile("slidecert")``, or apply it to one test
    with ``@settings(settings.get_profile("slidecert"))``.

    Returns
    -------
    tuple of str
        The names registered.
    """
    for name, kwargs in PROFILES.items():
        settings.register_profile(name, **kwargs)  # type: ignore[arg-type]
    return tuple(PROFILES)
