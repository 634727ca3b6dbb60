"""The control laws (24) and (28)-(29) as floating-point coefficients, and the linear loop.

Both laws are used in their first-line (implementable) form,

.. math::

    u(k) = \\frac{1}{b_0}\\Big[g\\,\\big(s(k) - K\\,\\mathrm{sat}(s(k)/\\Phi)\\big)
           + D_1(z^{-1}) y_m(k+d) - \\bar\\theta_2^T \\bar\\phi_2(k)\\Big]

with g = 0 for perfect tracking (24) and g = 1 for the robust law (28).  θ2 = (B S1, R1)
(8) comes from the nominal model's Diophantine solution (6).

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces", (6)-(9),
(24)-(29), (43), (50)-(51).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import assert_never

import numpy as np

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant
from slidecert.vocabulary.laws import Law

__all__ = ["ControllerCoefficients", "TruePlantARX", "characteristic_polynomial",
           "controller_coefficients", "spectral_radius", "true_plant_arx"]


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerCoefficients:
    """Floating-point coefficients of (24)/(28) for one nominal model and design.

    ``theta_u`` holds the u-part of θ2 (the coefficients of B S1, length m+d; its first
    entry is b0) and ``R1`` the y-part (length n), both as in (8).
    """

    D1: np.ndarray  # (1, d_1, ..., d_n'), ascending powers of z^-1
    theta_u: np.ndarray  # B S1: (b_0, b_0 s_1 + b_1, ...), (8)
    R1: np.ndarray  # (r_0, ..., r_{n-1}), (8)
    d: int  # nominal delay
    K: float
    Phi: float
    lambda_: float  # λ of (51), from Design.lambda_, not retyped

    @property
    def b0(self) -> float:
        return float(self.theta_u[0])


@dataclass(frozen=True, slots=True, kw_only=True)
class TruePlantARX:
    """A true plant as y_p(k) = -Σ a_i y_p(k-i) + Σ_{j>=1} c_j u(k-j) (delay folded into c)."""

    a: np.ndarray  # (a_1, ..., a_na)
    c: np.ndarray  # (c_1, ..., c_L): coefficient of u(k-j)


def _ro(x: np.ndarray) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=float)
    x.setflags(write=False)
    return x


def controller_coefficients(nominal: Plant, design: Design) -> ControllerCoefficients:
    """Coefficients of (24)/(28) from the nominal Diophantine solution (6), (8)."""
    from slidecert.analysis.model.diophantine import solve_diophantine

    dio = solve_diophantine(nominal, design.D1)
    nu = nominal.m + nominal.d
    theta_u = np.array([float(c) for c in dio.theta_2[:nu]])  # (8): B S1
    R1 = np.array([float(c) for c in dio.theta_2[nu:]])  # (8): R1
    return ControllerCoefficients(D1=_ro(np.array([float(c) for c in design.D1])),
                                  theta_u=_ro(theta_u), R1=_ro(R1), d=nominal.d,
                                  K=float(design.K), Phi=float(design.Phi),
                                  lambda_=float(design.lambda_))


def true_plant_arx(plant: Plant) -> TruePlantARX:
    """The true plant's own discrete model (1) with z^-d B folded into lags 1..d+m."""
    a = np.array([float(x) for x in plant.A[1:]])
    c = np.zeros(plant.d + plant.m)
    c[plant.d - 1:] = [float(x) for x in plant.B]
    return TruePlantARX(a=_ro(a), c=_ro(c))


def characteristic_polynomial(ctrl: ControllerCoefficients, true: TruePlantARX,
                              law: Law) -> np.ndarray:
    """Closed-loop characteristic polynomial in z^-1 (ascending) of the linear loop.

    With g = 0 (24) or g = λ (28) inside the boundary layer (50), the loop is
    B S1 u = (g D1 - R1) y + (input terms) and A_t y = C_t u, so its characteristic
    polynomial is A_t B S1 - C_t (g D1 - R1).
    """
    match law:  # exhaustive: mypy names this line when a Law is added
        case Law.PTC:
            g = 0.0  # (24)
        case Law.ROBUST:
            g = ctrl.lambda_  # (28) inside the boundary layer, (50)-(51)
        case _:
            assert_never(law)
    A_t = np.concatenate(([1.0], true.a))
    C_t = np.concatenate(([0.0], true.c))
    fb = np.zeros(max(len(ctrl.D1), len(ctrl.R1)))
    fb[:len(ctrl.D1)] += g * ctrl.D1
    fb[:len(ctrl.R1)] -= ctrl.R1
    return np.polysub(np.convolve(A_t, ctrl.theta_u)[::-1], np.convolve(C_t, fb)[::-1])[::-1]


def spectral_radius(ctrl: ControllerCoefficients, true: TruePlantARX,
                    law: Law) -> float:
    """Largest |root| in z of the linear loop's characteristic polynomial."""
    p = characteristic_polynomial(ctrl, true, law)
    nz = np.nonzero(p)[0]
    p = p[:nz[-1] + 1] if nz.size else p[:0]  # trailing zeros: roots at z = 0
    if len(p) < 2:
        return 0.0
    return float(np.max(np.abs(np.roots(p))))
