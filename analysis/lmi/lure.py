"""The closed loop of a true plant and the law (24) or (28) as an uncertain Lur'e system.

Deviations from the ideal trajectory are the state.  With u°(k) the nominal inverse
input, B(z^-1) u°(k) = A(z^-1) y_m(k+d) (what (24) applies when the model is exact), the
deviations ỹ = y - y_m and ũ = u - u° obey, for the law (24) (g = 0) and (28) (g = 1),

.. math::

    B S_1\\,ũ(k) = g\\,\\big(λ\\, s(k) + \\tfrac{K}{Φ}\\,ψ(s(k))\\big) - R_1 ỹ(k),
    \\qquad s(k) = D_1 ỹ(k),

because s - K sat(s/Φ) = λ s + (K/Φ) ψ(s) with the dead-zone ψ(s) = s - Φ sat(s/Φ)
((28), (29), (51)), and the true plant A_t y = C_t u (ARX, delay folded into C_t) gives

.. math:: A_t ỹ(k) = C_t ũ(k) - v(k), \\qquad v(k) = A_t y_m(k) - C_t u°(k),

so the reference enters only through the scalar v, affine in the true plant's
coefficients and zero for the nominal plant.  The state
x(k) = (ỹ(k-1), ..., ỹ(k-p), ũ(k-1), ..., ũ(k-q)) gives

.. math:: x(k+1) = A(θ) x(k) + B_v v(k) + B_ψ ψ(s(k)),\\qquad s(k) = C_s(θ) x(k) - v(k),

with A(θ), C_s(θ) affine in θ = (a_1..a_na, c_1..c_L) and B_v, B_ψ constant.  Inside the
boundary layer ψ = 0 (the loop of (50)); far outside ψ has slope 1.

References
----------
S. H. Cho, (6)-(9), (24), (27)-(29), (43), (50)-(51).
S. Tarbouriech, G. Garcia, J. M. Gomes da Silva Jr., I. Queinnec, *Stability and
Stabilization of Linear Systems with Saturating Actuators*, Springer 2011, Sec. 1.7.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import assert_never

import numpy as np

from slidecert.analysis.exact.poly import Poly, poly_mul, poly_scale, poly_sub, schur_stable, trim
from slidecert.analysis.model.design import Design, lambda_of
from slidecert.analysis.model.diophantine import solve_diophantine
from slidecert.analysis.model.plant import Plant
from slidecert.vocabulary.laws import Law

__all__ = ["LureLoop", "characteristic_polynomial", "ideal_input", "ideal_input_data",
           "lure_loop",
           "rho_lower_bound", "v_signal"]

Matrix = list[list[Fraction]]


@dataclass(frozen=True, slots=True, kw_only=True)
class LureLoop:
    """Controller data of the deviation loop; matrices for a true plant come from methods.

    ``beta`` are the coefficients of B S1 ((8), beta[0] = b0), ``R1`` of (6), ``D1``
    of (6); ``na`` and ``L`` the true plant's orders in y and u (ARX form).
    """

    law: Law
    D1: Poly
    beta: Poly
    R1: Poly
    K: Fraction
    Phi: Fraction
    na: int
    L: int
    p: int
    q: int

    @property
    def g(self) -> Fraction:
        """Weight of the sliding term λ s + (K/Φ) ψ(s) in the law: 0 for (24), 1 for (28)."""
        match self.law:  # exhaustive: mypy names this line when a Law is added
            case Law.PTC:
                return Fraction(0)
            case Law.ROBUST:
                return Fraction(1)
            case _:
                assert_never(self.law)

    @property
    def has_dead_zone(self) -> bool:
        """ψ(s) enters the loop (g != 0): the LMIs need its sector (S-procedure)."""
        return self.g != 0

    @property
    def lambda_(self) -> Fraction:
        return lambda_of(self.K, self.Phi)  # (51)

    @property
    def nx(self) -> int:
        return self.p + self.q

    def _h_y(self, theta: Sequence[Fraction]) -> list[Fraction]:
        """ỹ(k) = h_y x(k) - v(k): the true plant A_t ỹ = C_t ũ - v."""
        h = [Fraction(0)] * self.nx
        for i in range(self.na):
            h[i] = -theta[i]
        for j in range(self.L):
            h[self.p + j] = theta[self.na + j]
        return h

    def matrices(self, theta: Sequence[Fraction]) -> tuple[Matrix, list[Fraction], list[Fraction],
                                                             list[Fraction], Fraction]:
        """Exact (A, B_v, B_ψ, C_s, D_sv) for θ = (a_1..a_na, c_1..c_L)."""
        nx, p = self.nx, self.p
        h_y = self._h_y(theta)
        d0 = self.D1[0]
        C_s = [d0 * e for e in h_y]  # s(k) = D1 ỹ(k), (27)
        for i in range(1, len(self.D1)):
            C_s[i - 1] += self.D1[i]
        D_sv = -d0
        b0 = self.beta[0]
        gl = self.g * self.lambda_
        r0 = self.R1[0] if self.R1 else Fraction(0)
        # b0 ũ(k) = g λ s + g K/Φ ψ - Σ_{j>=1} β_j ũ(k-j) - Σ_i r_i ỹ(k-i)   (28), (24)
        h_u = [gl * C_s[i] - r0 * h_y[i] for i in range(nx)]
        for j in range(1, len(self.beta)):
            h_u[p + j - 1] -= self.beta[j]
        for i in range(1, len(self.R1)):
            h_u[i - 1] -= self.R1[i]
        h_u = [e / b0 for e in h_u]
        D_uv = (gl * D_sv + r0) / b0
        B_upsi = self.g * self.K / (self.Phi * b0)
        A = [[Fraction(0)] * nx for _ in range(nx)]
        A[0] = list(h_y)
        for i in range(1, p):
            A[i][i - 1] = Fraction(1)
        A[p] = h_u
        for j in range(1, self.q):
            A[p + j][p + j - 1] = Fraction(1)
        B_v = [Fraction(0)] * nx
        B_v[0] = Fraction(-1)
        B_v[p] = D_uv
        B_psi = [Fraction(0)] * nx
        B_psi[p] = B_upsi
        return A, B_v, B_psi, C_s, D_sv

    def c_error(self) -> list[Fraction]:
        """Row giving ỹ(k-1) = y(k-1) - y_m(k-1) from the state."""
        e = [Fraction(0)] * self.nx
        e[0] = Fraction(1)
        return e

    def c_s_past(self) -> list[Fraction]:
        """Row giving s(k-1) = D1 ỹ(k-1) from the state (27)."""
        e = [Fraction(0)] * self.nx
        for i, d in enumerate(self.D1):
            e[i] = d
        return e


def lure_loop(nominal: Plant, design: Design, law: Law, na: int, L: int) -> LureLoop:
    """The deviation loop of ``law`` designed on ``nominal`` for true plants of orders (na, L)."""
    dio = solve_diophantine(nominal, design.D1)
    nb = nominal.m + nominal.d
    beta = tuple(dio.theta_2[:nb])  # (8): B S1
    R1 = tuple(dio.theta_2[nb:])  # (8): R1
    D1 = tuple(design.D1)
    p = max(na, len(D1), len(R1) - 1, 1)
    q = max(L, len(beta) - 1, 1)
    return LureLoop(law=law, D1=D1, beta=beta, R1=R1, K=design.K, Phi=design.Phi, na=na, L=L,
                    p=p, q=q)


def characteristic_polynomial(loop: LureLoop, theta: Sequence[Fraction], *,
                              slope: Fraction = Fraction(0)) -> Poly:
    """Exact A_t B S1 - C_t (g (λ + slope K/Φ) D1 - R1): the loop with ψ = slope·s.

    slope 0 is the loop inside the boundary layer (50), slope 1 the loop far outside.
    """
    A_t = (Fraction(1),) + tuple(theta[:loop.na])
    C_t = (Fraction(0),) + tuple(theta[loop.na:])
    gain = loop.g * (loop.lambda_ + slope * loop.K / loop.Phi)
    fb = poly_sub(poly_scale(loop.D1, gain), loop.R1) if gain else poly_scale(loop.R1, Fraction(-1))
    return trim(poly_sub(poly_mul(A_t, loop.beta), poly_mul(C_t, fb)))


def rho_lower_bound(p: Poly, r: Fraction) -> bool:
    """Exactly decide that some root in z of z^N p(z^-1) has modulus >= r (Jury test).

    The roots of p_r(z^-1) = Σ p_k r^-k z^-k are those of p divided by r.
    """
    scaled = tuple(c / r**k for k, c in enumerate(p))
    return not schur_stable(scaled)


def ideal_input_data(nominal: Plant, design: Design | None,
                     ) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...], tuple[Fraction, ...]]:
    """(P, F, G) of the ideal input's recursion P u°(k) = F y_m(k+d) - G y_m(k).

    With the design: P = B S1, F = D1, G = R1, the law (24) itself with y = y_m, from rest
    ((6), (8)): then b0 ũ = -R1 ỹ + ... holds at every step of the run.  Without it,
    P = B, F = A, G = 0; the two agree when d = 1 (S1 = 1, D1 - z^-1 R1 = A), but for d >= 2
    from rest they differ at the first d - 1 steps by S1's initial conditions, and only the
    first is the loop the controller closes.
    """
    if design is None:
        return tuple(nominal.B), tuple(nominal.A), ()
    dio = solve_diophantine(nominal, design.D1)
    nb = nominal.m + nominal.d
    return tuple(dio.theta_2[:nb]), tuple(design.D1), tuple(dio.theta_2[nb:])


def ideal_input(nominal: Plant, y_m: np.ndarray, design: Design | None = None) -> np.ndarray:
    """u°(k), k = 0..len(y_m)-d-1, from P u°(k) = F y_m(k+d) - G y_m(k) at rest
    (:func:`ideal_input_data`; floating point)."""
    P, F, G = ([float(c) for c in poly] for poly in ideal_input_data(nominal, design))
    d = nominal.d
    N = len(y_m) - d
    u = np.zeros(N)
    for k in range(N):
        acc = sum(F[i] * y_m[k + d - i] for i in range(len(F)) if k + d - i >= 0)
        acc -= sum(G[i] * y_m[k - i] for i in range(len(G)) if k - i >= 0)
        acc -= sum(P[j] * u[k - j] for j in range(1, len(P)) if k - j >= 0)
        u[k] = acc / P[0]
    return u


def v_signal(theta_center: Sequence[float], theta_radius: Sequence[float], na: int,
             y_m: np.ndarray, u0: np.ndarray) -> float:
    """sup_k max over the box of |v(k)| = |A_t y_m(k) - C_t u°(k)| (floating point)."""
    N = len(u0)
    y = np.asarray(y_m[:N], dtype=float)
    L = len(theta_center) - na

    def lag(x: np.ndarray, i: int) -> np.ndarray:
        out = np.zeros_like(x)
        out[i:] = x[:N - i] if i else x
        return out

    cols = [lag(y, i) for i in range(1, na + 1)] + [-lag(u0, j) for j in range(1, L + 1)]
    center = y + sum(c * col for c, col in zip(theta_center, cols, strict=True))
    spread = sum(abs(r) * np.abs(col) for r, col in zip(theta_radius, cols, strict=True))
    return float(np.max(np.abs(center) + spread))
