"""Exponential bounds of Proposition 3 by an LMI, and the certified K_p frontier.

For a proper filter num/den with companion matrix F of den, the state
x_k = (h(k), ..., h(k-q+1)) obeys x_{k+1} = F x_k once the numerator has acted
(k >= N).  Any P ≻ 0 with

.. math:: F^T P F \\preceq \\sigma_p^2 P

gives x_k^T P x_k <= σ_p^{2(k-N)} x_N^T P x_N, and with |h(k)| = |e_1^T x_k|,

.. math:: \\sup_{k \\ge N} |h(k)| \\sigma_p^{-k}
          \\le \\sigma_p^{-N} \\sqrt{(e_1^T P^{-1} e_1)(x_N^T P x_N)} .

The LMI chooses P to minimise that tail bound: minimise x̂_N^T P x̂_N subject to the
Schur complement [[P, e_1], [e_1^T, 1]] ⪰ 0 (i.e. e_1^T P^{-1} e_1 <= 1) and the decay
LMI (solved for σ_p slightly below the target so that rounding cannot break it).  The
head k < N is exact (integer impulse response).  The reported

.. math:: K_p = \\max\\big(\\max_{k<N} |h(k)| \\sigma_p^{-k},\\; T_N\\big)

is re-checked in exact arithmetic: P is rationalised, P ≻ 0 and σ_p^2 P - F^T P F ⪰ 0
are decided by exact LDLᵀ, T_N is evaluated exactly and its square root rounded up.
With N = N_min the bound is the plain Lyapunov/LMI bound; a longer exact head makes
it tight when the sup is attained early.

Only an OPTIMAL solver status counts.  ``optimal_inaccurate``, ``user_limit``,
``SolverError`` or a failed exact re-check make the LMI bound ``inconclusive``.
:func:`frontier_point` computes this bound and the exact modal bound of
:func:`~slidecert.analysis.chain.exponential.exponential_bound`, keeps the tighter certified
one for each of the two filters of Proposition 3, and takes K_p as their maximum.

References
----------
S. H. Cho, Proposition 3, (31)-(32).  S. Boyd et al., *Linear Matrix Inequalities in
System and Control Theory*, SIAM 1994, Sec. 5.1.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np

from slidecert.analysis.chain.exponential import (
    ExponentialBound,
    _companion,
    exponential_bound,
    impulse_response,
    max_pole_modulus,
    poles_inside,
)
from slidecert.analysis.exact.linalg import (
    is_positive_definite,
    is_positive_semidefinite,
    mat_mul,
    quad_form,
    rationalize,
    solve,
    sqrt_upper,
    transpose,
)
from slidecert.analysis.exact.poly import Poly, poly_mul, trim
from slidecert.vocabulary.statuses import BoundMethod
from slidecert.vocabulary.verdicts import Verdict

__all__ = ["FilterBound", "FrontierPoint", "LmiBound", "frontier_point", "lmi_bound",
           "prop3_filters"]

SIGMA_MARGIN = (1e-4, 1e-2)
"""The LMI is solved at σ_p - δ (σ_p - pole modulus); δ tried in this order."""

MAX_HEAD = 256
"""Longest exact head N of the LMI bound (doubled from N_min while the tail dominates)."""

EXP_MAX_HORIZON = 32
"""Horizon cap of the exact modal bound inside the frontier (it stays rigorous beyond)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LmiBound:
    """An LMI exponential bound |h(k)| <= K_p σ_p^k, with its status and evidence."""

    name: str
    sigma_p: Fraction
    K_p: Fraction | None  # None unless status is CERTIFIED
    status: Verdict
    solver_status: str
    head: int  # h(k) exact for k < head; LMI tail beyond
    head_max: Fraction | None
    tail_bound: Fraction | None  # rational upper bound of T_N
    P: tuple[tuple[Fraction, ...], ...] | None  # exactly re-checked Lyapunov matrix
    detail: str

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "name", "status", "sigma_p", "K_p", "head", "solver_status")


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterBound:
    """The chosen bound of one filter of Proposition 3 and both candidates."""

    name: str
    K_p: Fraction | None
    method: BoundMethod  # the bound chosen (NONE: neither certified)
    status: Verdict
    lmi: LmiBound | None
    exponential: ExponentialBound | None
    exponential_detail: str

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "name", "status", "K_p", "method")


@dataclass(frozen=True, slots=True, kw_only=True)
class FrontierPoint:
    """One point σ_p -> K_p(σ_p) of the frontier: K_p bounds both filters of Prop. 3."""

    sigma_p: Fraction
    K_p: Fraction | None
    status: Verdict
    D1: FilterBound  # 1/D1
    inverse: FilterBound  # A/(D1 B)

    def __json__(self) -> dict[str, object]:
        """One row of the search's ``kp_frontier``: K_p of each filter and how it was bounded."""
        inv = self.inverse
        return {"sigma_p": self.sigma_p, "K_p": self.K_p, "status": self.status,
                "K_p_D1": self.D1.K_p, "method_D1": self.D1.method,
                "K_p_inverse": inv.K_p, "method_inverse": inv.method,
                "K_p_inverse_lmi": inv.lmi.K_p if inv.lmi else None,
                "K_p_inverse_exponential": inv.exponential.K_p if inv.exponential else None}

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "sigma_p", "K_p", "status", ("K_p_D1", self.D1.K_p),
                          ("K_p_inverse", self.inverse.K_p))


def prop3_filters(A: Poly, B: Poly, D1: Poly) -> tuple[tuple[str, Poly, Poly], ...]:
    """The two filters of Proposition 3 as (name, num, den): 1/D1 and A/(D1 B)."""
    return (("1/D1", (Fraction(1),), trim(D1)), ("A/(D1 B)", trim(A), poly_mul(D1, B)))


@lru_cache(maxsize=32)
def _problem(F_key: tuple[float, ...], q: int) -> tuple[Any, Any, Any, Any]:
    """The parametrised SDP for a companion matrix (cached: DPP re-solves are cheap)."""
    import cvxpy as cp

    F = np.array(F_key).reshape(q, q)
    P = cp.Variable((q, q), symmetric=True)
    s2 = cp.Parameter(nonneg=True)
    X = cp.Parameter((q, q), PSD=True)
    e1 = np.zeros((q, 1))
    e1[0, 0] = 1.0
    schur = cp.bmat([[P, e1], [e1.T, np.ones((1, 1))]])
    cons = [s2 * P - F.T @ P @ F >> 0, schur >> 0]  # F^T P F <= sigma_p^2 P; e1^T P^-1 e1 <= 1
    prob = cp.Problem(cp.Minimize(cp.trace(X @ P)), cons)
    return prob, P, s2, X


def _solve_sdp(F: np.ndarray, sigma_solve: float, x_hat: np.ndarray) -> tuple[str, np.ndarray | None]:
    """Solve the SDP with clarabel; (status string, P or None).  Never raises."""
    import cvxpy as cp

    q = F.shape[0]
    prob, P, s2, X = _problem(tuple(float(v) for v in F.ravel()), q)
    s2.value = sigma_solve**2
    X.value = np.outer(x_hat, x_hat)
    try:
        with warnings.catch_warnings():  # "may be inaccurate": the status says it, not a warning
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        return f"SolverError: {exc}", None
    status = str(prob.status)
    if status != cp.OPTIMAL or P.value is None:
        return status, None
    return status, np.array(P.value)


def _head(num: Poly, den: Poly, sigma_p: Fraction, N: int) -> tuple[Fraction, list[Fraction]]:
    """Exact max_{k<N} |h(k)| σ_p^-k and the state x_N = (h(N), ..., h(N-q+1))."""
    q = len(den) - 1
    h = impulse_response(num, den, N + 1)
    head = max(abs(h[k]) / sigma_p**k for k in range(N))
    x_N = [h[N - i] if N - i >= 0 else Fraction(0) for i in range(q)]
    return head, x_N


def lmi_bound(num: Poly, den: Poly, sigma_p: Fraction, *, name: str = "h",
              max_head: int = MAX_HEAD) -> LmiBound:
    """LMI bound |h(k)| <= K_p σ_p^k (see the module docstring), exactly re-checked.

    Raises ``ValueError`` when a pole of num/den lies on or outside |z| = σ_p (no
    exponential bound with that σ_p exists).
    """
    num, den = trim(num), trim(den)
    if not den or den[0] == 0:
        raise ValueError("den must have a nonzero constant term (a proper, causal filter)")
    r_max = max_pole_modulus(den)
    if not poles_inside(den, sigma_p):  # exact (scaled Jury test)
        raise ValueError(f"sigma_p={float(sigma_p):g} does not exceed the largest pole modulus "
                         f"{r_max:.6g} of {name}")
    q = len(den) - 1
    if q == 0:  # FIR: exact, no LMI needed
        h = impulse_response(num, den, len(num))
        K = max((abs(x) / sigma_p**k for k, x in enumerate(h)), default=Fraction(0))
        return LmiBound(name=name, sigma_p=sigma_p, K_p=K, status=Verdict.CERTIFIED,
                        solver_status="not needed (FIR)", head=len(h), head_max=K,
                        tail_bound=Fraction(0), P=None, detail="finite impulse response")
    F = _companion(den)
    Ff = np.array([[float(x) for x in row] for row in F])
    FT = transpose(F)
    e1 = [Fraction(1)] + [Fraction(0)] * (q - 1)
    N = max(len(num), q) + 1
    last = "not solved"
    P_ok: list[list[Fraction]] | None = None
    c_term = Fraction(0)
    gap = max(float(sigma_p) - r_max, 0.0)
    while True:
        head, x_N = _head(num, den, sigma_p, N)
        scale = max(abs(float(x)) for x in x_N) or 1.0
        x_hat = np.array([float(x) / scale for x in x_N])
        if P_ok is None:  # one Lyapunov matrix serves every head length
            for delta in SIGMA_MARGIN:
                last, Pf = _solve_sdp(Ff, float(sigma_p) - delta * gap, x_hat)
                if Pf is None:
                    return LmiBound(name=name, sigma_p=sigma_p, K_p=None,
                                    status=Verdict.INCONCLUSIVE, solver_status=last, head=N,
                                    head_max=head, tail_bound=None, P=None,
                                    detail=f"solver status {last}: not a result")
                P = rationalize(Pf / np.max(np.abs(Pf)), symmetric=True)
                FPF = mat_mul(mat_mul(FT, P), F)
                S = [[sigma_p**2 * P[i][j] - FPF[i][j] for j in range(q)] for i in range(q)]
                if is_positive_definite(P) and is_positive_semidefinite(S):  # exact LDL^T
                    P_ok = P
                    c_term = solve(P, e1)[0]  # e1^T P^-1 e1, exact
                    break
            if P_ok is None:
                return LmiBound(name=name, sigma_p=sigma_p, K_p=None, status=Verdict.INCONCLUSIVE,
                                solver_status=last, head=N, head_max=head, tail_bound=None,
                                P=None, detail="the rationalised P fails the exact re-check: "
                                "the LMI margin is below the re-check's precision")
        T2 = c_term * quad_form(P_ok, x_N) / sigma_p ** (2 * N)
        tail = sqrt_upper(T2)
        if tail <= head or 2 * N > max_head:
            K = max(head, tail)
            return LmiBound(name=name, sigma_p=sigma_p, K_p=K, status=Verdict.CERTIFIED,
                            solver_status=last, head=N, head_max=head, tail_bound=tail,
                            P=tuple(tuple(r) for r in P_ok),
                            detail="exact head, LMI tail; P re-checked exactly"
                            + (" (tail dominates)" if tail > head else ""))
        N *= 2


def _filter_bound(name: str, num: Poly, den: Poly, sigma_p: Fraction,
                  methods: tuple[BoundMethod | str, ...]) -> FilterBound:
    wanted = {BoundMethod(m) for m in methods}
    lmi = lmi_bound(num, den, sigma_p, name=name) if BoundMethod.LMI in wanted else None
    expo: ExponentialBound | None = None
    expo_detail = "not computed"
    if BoundMethod.EXPONENTIAL in wanted:
        try:
            expo = exponential_bound(num, den, sigma_p, name=name, max_horizon=EXP_MAX_HORIZON)
            expo_detail = "exact impulse response, exactly checked Lyapunov tail"
        except ValueError as exc:  # no exact Lyapunov certificate found
            expo_detail = str(exc)
    cands: list[tuple[Fraction, BoundMethod]] = []
    if lmi is not None and lmi.status is Verdict.CERTIFIED and lmi.K_p is not None:
        cands.append((lmi.K_p, BoundMethod.LMI))
    if expo is not None and expo.lyapunov_checked:
        cands.append((expo.K_p, BoundMethod.EXPONENTIAL))
    if not cands:
        return FilterBound(name=name, K_p=None, method=BoundMethod.NONE, status=Verdict.INCONCLUSIVE,
                           lmi=lmi, exponential=expo, exponential_detail=expo_detail)
    K, method = min(cands, key=lambda c: c[0])
    return FilterBound(name=name, K_p=K, method=method, status=Verdict.CERTIFIED, lmi=lmi,
                       exponential=expo, exponential_detail=expo_detail)


def frontier_point(A: Poly, B: Poly, D1: Poly, sigma_p: Fraction, *,
                   methods: tuple[BoundMethod | str, ...] = (BoundMethod.LMI, BoundMethod.EXPONENTIAL),
                   ) -> FrontierPoint:
    """K_p(σ_p) for Proposition 3: the tighter certified bound of each filter, then the max."""
    (n1, num1, den1), (n2, num2, den2) = prop3_filters(A, B, D1)
    b1 = _filter_bound(n1, num1, den1, sigma_p, methods)
    b2 = _filter_bound(n2, num2, den2, sigma_p, methods)
    ok = b1.K_p is not None and b2.K_p is not None
    K = max(b1.K_p, b2.K_p) if b1.K_p is not None and b2.K_p is not None else None
    return FrontierPoint(sigma_p=sigma_p, K_p=K,
                         status=Verdict.CERTIFIED if ok else Verdict.INCONCLUSIVE,
                         D1=b1, inverse=b2)
