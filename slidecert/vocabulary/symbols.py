"""Every sympy Symbol of the paper, defined once, named as the paper writes it.

The chain (:mod:`slidecert.analysis.chain`), the audit (:mod:`slidecert.proofs`) and the
report import their symbols from here, so an expression built in one package is over the
very symbols another decides.  A Symbol's name is the paper's, so ``sympy.latex`` prints
the paper's symbol (``nu_2`` renders ``\\nu_{2}``).

sympy identifies a Symbol by its name *and* its assumptions.  Two quantities appear with
two sets of assumptions on purpose, and so have two Symbols here: F2 (nonnegative in the
chain, where μ = 0 gives F2 = 0; positive in Section 3's lemmas, which assume K > F2 > 0)
and μ (nonnegative in the chain, positive in Section 2's bounds).

Not imported by :mod:`slidecert.vocabulary` (sympy is slow to import).

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces", (2), (5),
(20)-(22), (29), (36)-(58), Propositions 1-3, (A.4), (A.15).
"""

from __future__ import annotations

import sympy as sp

__all__ = [
    "F2",
    "E",
    "F2_positive",
    "K",
    "K_p",
    "Phi",
    "U",
    "Y",
    "Y_star",
    "d",
    "d0",
    "eta_0",
    "eta_2",
    "lambda_",
    "m",
    "mu",
    "mu_positive",
    "n",
    "nu_2",
    "q",
    "rho_1",
    "rho_2",
    "s",
    "sigma",
    "sigma_p",
    "w",
    "z_inv",
]

# orders of the plant (1): A of degree n, B of degree m, delay d
n = sp.Symbol("n", integer=True, positive=True)
m = sp.Symbol("m", integer=True, nonnegative=True)
d = sp.Symbol("d", integer=True, positive=True)

# the uncertainty description, A1-A4 and (2)
sigma = sp.Symbol("sigma", positive=True)  # (2): the decay rate of the modelling error
rho_1 = sp.Symbol("rho_1", positive=True)  # A3
rho_2 = sp.Symbol("rho_2", nonnegative=True)  # A4
mu = sp.Symbol("mu", nonnegative=True)  # A2, in the chain (μ = 0: the nominal plant)
mu_positive = sp.Symbol("mu", positive=True)  # A2, in Section 2's bounds
nu_2 = sp.Symbol("nu_2", positive=True)  # (21)-(22), (A.15)
w = sp.Symbol("w", real=True)  # w = 1/σ, the variable of Section 2's sequence bounds

# Proposition 3 and the comparison system (36)-(42)
K_p = sp.Symbol("K_p", positive=True)
sigma_p = sp.Symbol("sigma_p", positive=True)
d0 = sp.Symbol("d_0", positive=True)  # Proposition 2: d0 = ν2 μ
Y_star = sp.Symbol("Y^*", nonnegative=True)  # Y* = sup |y*|, y* = D1 y_m
z_inv = sp.Symbol("z^{-1}")  # the shift of C_l(z^-1), (40)

# the sliding surface and the boundary layer, (27)-(58)
s = sp.Symbol("s", real=True)  # the sliding variable s(k), (27)
eta_2 = sp.Symbol("eta_2", real=True)  # η2 of (43)
K = sp.Symbol("K", positive=True)  # the switching gain of (28)
Phi = sp.Symbol("Phi", positive=True)  # the boundary layer's width, (29)
F2 = sp.Symbol("F_2", nonnegative=True)  # (46), in the chain
F2_positive = sp.Symbol("F_2", positive=True)  # (46), in Section 3's lemmas (K > F2 > 0)
eta_0 = sp.Symbol("eta_0", positive=True)  # (48): η0 = K - F2
lambda_ = sp.Symbol("lambda", real=True)  # (51): λ = 1 - K/Φ

# the z^-1 polynomials of the audit's operator identities (q = z^-1) and their signals
q = sp.Symbol("q")  # z^-1
U, Y, E = sp.symbols("U Y E")  # markers of the signals u, y, η in an operator identity
