"""The law (28) outside its boundary layer: a reaching certificate (LMI plus a scalar argument).

Write the law (28) as the loop "far outside the layer" plus a bounded input.  With
φ(s) = K sat(s/Φ) (|φ| <= K always), s - K sat(s/Φ) = s - φ, so the deviation loop of
:mod:`slidecert.analysis.lmi.lure` is, exactly and for every s,

.. math:: x^+ = A_o(θ) x + B_o v + b_φ φ(s), \\qquad s = C_s(θ) x + D_{sv} v,

with A_o = A + B_ψ C_s, B_o = B_v + B_ψ D_sv, b_φ = -(Φ/K) B_ψ.  When the true plant has an
integrator (A_t(1) = 0) and R_1(1) = D_1(1) (the nominal one has it too, (6) at z = 1),
the constant offset x_1 = (1, ..., 1, 0, ..., 0) (every past ỹ equal, ũ = 0) is an
eigenvector of A_o(θ) with eigenvalue 1 for *every* θ: outside the layer the position
error is not fed back except through K sgn s, which is why no quadratic Lyapunov function
covers runs that leave the layer (:mod:`slidecert.analysis.lmi.box`).  Split
x = x_1 ζ + E ρ with ζ = ℓ^T x, ℓ^T x_1 = 1, ℓ^T E = 0, ρ = F x (I = x_1 ℓ^T + E F):

.. math::

    ρ^+ = F A_o E\\, ρ + F B_o v + F b_φ φ, \\qquad
    ζ^+ = ζ + g(θ)^T ρ + h(k) - c_b φ, \\quad g^T = ℓ^T (A_o - I) E,\\;
    h = ℓ^T B_o v,\\; c_b = -ℓ^T b_φ.

ρ has no ζ in its dynamics (x_1 is invariant), so with |v| <= V̄ and |φ| <= K an
invariant ellipsoid {ρ^T Q^{-1} ρ <= 1} (vertex LMIs, Boyd et al. 1994, Sec. 6.1.3, one
S-procedure multiplier per bounded input) bounds ρ, hence |w| = |C_s E ρ + D_sv v| <= W
and |g^T ρ| <= Ē.  The scalar ζ is then a reaching law: with H(k) = Σ_{j<k} h(j),
|H| <= H̄, ξ = ζ - H obeys ξ^+ = ξ + g^T ρ - c_b φ, and s = σ ζ + w with σ = C_s x_1 = D_1(1).
If |ξ| > T = (Φ + W)/|σ| + H̄ then s has the sign of σ ξ and |s| > Φ, so φ = K sgn(σ ξ)
and |ξ| decreases by at least c_b sgn(σ) K - Ē > 0 (required).  By induction from rest,
|ξ(k)| <= Ξ = T + |c_b| K + Ē at every step, and

.. math:: |y - y_m| <= Ξ + H̄ + \\sqrt{E_0 Q E_0^T}, \\qquad |s| <= |σ| (Ξ + H̄) + W.

The ellipsoid's LMIs, Q, the multipliers and α are rationalized and re-checked exactly
at every vertex (LDL^T), and every quantity above is an exact rational rounded up; only
such a result is a certificate.  For a nominal delay d >= 2 the outside loop has every d-th
root of unity as an eigenvalue (s(k+d) = s(k) - K sgn s); only z = 1 is split off, so the
certificate then never applies near the nominal plant (it says so, it does not certify).
When A_o(θ) has no eigenvalue 1 at x_1, the same LMIs on the whole state (E = F = I, no
ζ) give the certificate if A_o is Schur stable.

The vertices must satisfy A_t(1) = 0 exactly: :func:`integrator_vertices` eliminates a_n
= -1 - Σ_{i<n} a_i, so every member with an integrator lies in their convex hull.

References
----------
S. H. Cho, (27)-(29), (43), (51) (the reaching law s(k+d) = s(k) - K sgn s).
S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, *Linear Matrix Inequalities in System
and Control Theory*, SIAM 1994, Sec. 6.1.3 and 10.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from flint import fmpq

from slidecert.analysis.exact.linalg import (
    Matrix,
    fmpq_matrix,
    is_positive_definite,
    is_positive_definite_fmpq,
    is_positive_semidefinite,
    is_positive_semidefinite_fmpq,
    mat_mul,
    quad_form,
    round_up_dyadic,
    sqrt_upper,
)
from slidecert.analysis.lmi import budget
from slidecert.analysis.lmi.alpha_search import Stopped, alpha_of, line_minimum
from slidecert.analysis.lmi.box import (
    _V_BITS,
    MARGIN,
    AlphaSearch,
    Engine,
    _check_engine,
    state_scale,
    vertices,
)
from slidecert.analysis.lmi.budget import Deadline
from slidecert.analysis.lmi.lure import LureLoop
from slidecert.analysis.lmi.sdp import Sdp
from slidecert.vocabulary.statuses import LmiStatus, ReachingMode

__all__ = ["ReachingResult", "integrator_vertices", "outside_loop", "reduced_vertices",
           "solve_reaching"]

_ALPHA_STEPS = 9
_RECHECKS = 3
_MARGINS = (MARGIN, 1e2 * MARGIN, 1e4 * MARGIN, 1e6 * MARGIN)
"""Strictness of the float LMIs, tried in turn: Q's entries can reach 1e6 (ũ ~ ỹ / b0), and
the solver's tolerance is relative, so a solution that rounds feasible may need a large one."""
_PULL_SHARE = 0.5
"""The SDP keeps Ē below this share of the pull |c_b| K (the argument needs Ē < |c_b| K)."""

Vec = list[Fraction]


@dataclass(frozen=True, slots=True, kw_only=True)
class ReachingResult:
    """Outcome of the reaching certificate of one box."""

    rechecked: bool  # a certificate: the LMIs passed the exact re-check, the pull is positive
    solved: bool  # a candidate float solution existed (whether or not it survived)
    status: LmiStatus
    mode: ReachingMode  # x_1 split off (integrator) or A_o Schur, the whole state (stable)
    tracking_error: Fraction | None = None
    s_bound: Fraction | None = None
    W: Fraction | None = None  # bound of |C_s E ρ + D_sv v|
    E_bar: Fraction | None = None  # bound of |g^T ρ|
    H_bar: Fraction | None = None  # bound of |Σ h|
    pull: Fraction | None = None  # c_b sgn(σ) K
    Q: Matrix | None = None  # the re-checked ellipsoid of ρ (original coordinates)
    u_tilde: Fraction | None = None  # bound of |ũ(k-1)| = |(E ρ)_p| (x_1 has no ũ part)
    alpha: Fraction | None = None
    beta: tuple[Fraction, Fraction] | None = None


def integrator_vertices(box: Sequence[tuple[Fraction, Fraction]], na: int) -> list[list[Fraction]]:
    """Vertices of θ = (a, c) with a_na = -1 - Σ_{i<na} a_i (A_t(1) = 0 exactly)."""
    reduced = list(box[:na - 1]) + list(box[na:])
    out = []
    for v in vertices(reduced):
        a = v[:na - 1]
        out.append(a + [-1 - sum(a, Fraction(0))] + v[na - 1:])
    return out


def outside_loop(loop: LureLoop, theta: Sequence[Fraction]) -> tuple[Matrix, Vec, Vec, Vec, Fraction]:
    """Exact (A_o, B_o, b_φ, C_s, D_sv): the law (28) as s - φ(s), φ = K sat(s/Φ)."""
    A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
    n = loop.nx
    A_o = [[A[i][j] + B_psi[i] * C_s[j] for j in range(n)] for i in range(n)]
    B_o = [B_v[i] + B_psi[i] * D_sv for i in range(n)]
    b_phi = [-B_psi[i] * loop.Phi / loop.K for i in range(n)]
    return A_o, B_o, b_phi, C_s, D_sv


def _matvec(M: Matrix, x: Sequence[Fraction]) -> Vec:
    return [sum((a * b for a, b in zip(row, x, strict=True)), Fraction(0)) for row in M]


def _row(x: Sequence[Fraction], M: Matrix) -> Vec:
    return [sum((x[i] * M[i][j] for i in range(len(x))), Fraction(0)) for j in range(len(M[0]))]


@dataclass(frozen=True, slots=True)
class _Split:
    """x = x_1 ζ + E ρ, ζ = ℓ^T x, ρ = F x (exact); E = F = I without an integrator."""

    ell: Vec | None
    E: Matrix
    F: Matrix


def _split(loop: LureLoop, A_center: np.ndarray) -> _Split | None:
    """ℓ from the float left eigenvector of A_o at eigenvalue 1 (any ℓ with ℓ^T x_1 = 1 is
    sound: the error of the float eigenvector is what g(θ) measures, exactly)."""
    n, p = loop.nx, loop.p
    x1 = [Fraction(1) if i < p else Fraction(0) for i in range(n)]
    w, V = np.linalg.eig(A_center.T)
    i = int(np.argmin(np.abs(w - 1)))
    lf = np.real(V[:, i])
    ell = [Fraction(float(c)) for c in lf]
    norm = sum((a * b for a, b in zip(ell, x1, strict=True)), Fraction(0))
    if norm == 0:
        return None
    ell = [c / norm for c in ell]
    j0 = max(range(p), key=lambda j: abs(ell[j]))
    if ell[j0] == 0:
        return None
    J = [j for j in range(n) if j != j0]
    Pi = [[(Fraction(1) if r == c else Fraction(0)) - x1[r] * ell[c] for c in range(n)]
          for r in range(n)]
    # (Π[J,J])^{-1} = I + x_1[J] ℓ[J]^T / ℓ[j0]   (Sherman-Morrison; 1 - ℓ[J]^T x_1[J] = ℓ[j0])
    M = [[(Fraction(1) if a == b else Fraction(0)) + x1[ja] * ell[jb] / ell[j0]
          for b, jb in enumerate(J)] for a, ja in enumerate(J)]
    E = mat_mul([[Pi[r][c] for c in J] for r in range(n)], M)
    F = [list(Pi[r]) for r in J]
    return _Split(ell=ell, E=E, F=F)


@dataclass(frozen=True, slots=True)
class _Vertex:
    Abar: Matrix
    Bv: Vec  # F B_o
    Bphi: Vec  # F b_φ
    cw: Vec  # C_s E
    g: Vec  # ℓ^T (A_o - I) E (empty without an integrator)
    sigma: Fraction


def _reduce(loop: LureLoop, thetas: list[list[Fraction]], sp: _Split) -> list[_Vertex] | None:
    n, p = loop.nx, loop.p
    x1 = [Fraction(1) if i < p else Fraction(0) for i in range(n)]
    out = []
    for theta in thetas:
        A_o, B_o, b_phi, C_s, _ = outside_loop(loop, theta)
        if sp.ell is not None and _matvec(A_o, x1) != x1:
            return None  # x_1 is not invariant at this vertex
        AE = mat_mul(A_o, sp.E)
        Abar = mat_mul(sp.F, AE)
        if sp.ell is not None:
            g = [a - b for a, b in zip(_row(sp.ell, AE), _row(sp.ell, sp.E), strict=True)]
            sigma = sum((c * x for c, x in zip(C_s, x1, strict=True)), Fraction(0))
        else:
            g, sigma = [], Fraction(0)
        out.append(_Vertex(Abar=Abar, Bv=_matvec(sp.F, B_o), Bphi=_matvec(sp.F, b_phi),
                           cw=_row(C_s, sp.E), g=g, sigma=sigma))
    return out


def _balance(verts: list[_Vertex], V_bar: float, K: float) -> np.ndarray:
    """T with T T^T the reachability Gramian of the first vertex (plus a floor): in the
    coordinates ρ = T ρ', Q' = T^-1 Q T^-T is near I and the solver's relative tolerance
    means what it should (Q's own eigenvalues spread over 1e4)."""
    from scipy.linalg import solve_discrete_lyapunov

    vt = verts[0]
    Ab = np.array([[float(x) for x in row] for row in vt.Abar])
    Bs = np.column_stack([V_bar * np.array([float(x) for x in vt.Bv]),
                          K * np.array([float(x) for x in vt.Bphi])])
    try:
        X = solve_discrete_lyapunov(Ab, Bs @ Bs.T)
    except (np.linalg.LinAlgError, ValueError):  # (near-)unit-circle eigenvalues
        return np.eye(len(Ab))
    if not np.all(np.isfinite(X)):
        return np.eye(len(Ab))
    X = (X + X.T) / 2
    X += 1e-9 * max(float(np.trace(X)), 1e-300) * np.eye(len(X))
    try:
        return np.linalg.cholesky(X)
    except np.linalg.LinAlgError:
        return np.eye(len(X))


@functools.lru_cache(maxsize=8)
def _structure(m: int, nverts: int, with_g: bool) -> Sdp:
    """The SDP of :func:`_build` for a shape (order m, vertices, whether g is bounded)."""
    pr = Sdp()
    Q = pr.symmetric("Q", m)
    b0, b1, tw = pr.scalar("beta0"), pr.scalar("beta1"), pr.scalar("tw")
    alpha, margin = pr.parameter("alpha"), pr.parameter("margin")
    pr.lmi([m], ">>", margin).add(0, 0, Q)
    for v in (b0, b1, tw):
        pr.nonneg([(v, 1.0)])
    pr.nonneg([(b0, -1.0), (b1, -1.0)], const=1.0, const_times=[(-1.0, alpha), (-1.0, margin)])
    e1, e2 = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [0.0, 1.0]])
    g_cap = pr.parameter("g_cap") if with_g else None
    for v in range(nverts):
        Ab, Bs = pr.parameter(f"A{v}", (m, m)), pr.parameter(f"B{v}", (m, 2))
        L = pr.lmi([m, 2, m], ">>", margin)
        L.add(0, 0, Q, times=alpha).add(1, 1, b0, left=e1).add(1, 1, b1, left=e2)
        L.add(2, 0, Q, left=Ab).const(2, 1, Bs).add(2, 2, Q)
        pr.nonneg([(tw, 1.0), (Q, pr.parameter(f"cw{v}", (m,)), -1.0)])
        if g_cap is not None:
            pr.nonneg([(Q, pr.parameter(f"g{v}", (m,)), -1.0)], const_times=[(1.0, g_cap)])
    pr.minimize([(tw, pr.parameter("weight")), (Q, pr.parameter("e0", (m,)))])
    return pr


def _build(verts: list[_Vertex], V_bar: float, K: float, e0: np.ndarray, pull: float | None,
           sigma: float | None, T: np.ndarray, margin: float = MARGIN,
           engine: Engine = "clarabel"):  # type: ignore[no-untyped-def]
    """Float SDP in Q' (Q = T Q' T^T), β_v, β_φ for a parameter α; minimizes a weighted sum
    of the bounds.  The vertex LMI is posed in the congruent form diag(T^-1, I, T^-1).
    Returns a function of α giving (status, objective, Q', β) (Q', β None without a point)."""
    m = len(verts[0].Abar)
    Ti = np.linalg.inv(T)
    with_g = pull is not None and bool(verts[0].g)
    weight = 1.0 / sigma ** 2 if sigma else 1.0
    vals: dict[str, np.ndarray] = {"margin": np.array(margin), "e0": T.T @ e0,
                                   "weight": np.array(weight)}
    if with_g:
        assert pull is not None
        vals["g_cap"] = np.array((_PULL_SHARE * pull) ** 2)
    for v, vt in enumerate(verts):
        vals[f"A{v}"] = Ti @ np.array([[float(x) for x in row] for row in vt.Abar]) @ T
        vals[f"B{v}"] = Ti @ np.column_stack([V_bar * np.array([float(x) for x in vt.Bv]),
                                              K * np.array([float(x) for x in vt.Bphi])])
        vals[f"cw{v}"] = T.T @ np.array([float(x) for x in vt.cw])
        if with_g:
            vals[f"g{v}"] = T.T @ np.array([float(x) for x in vt.g])
    if engine == "cvxpy":
        return _build_cvxpy(vals, m, len(verts), with_g)
    pr = _structure(m, len(verts), with_g)

    def solve(a: float, deadline: Deadline | None):  # type: ignore[no-untyped-def]
        sol = pr.solve({**vals, "alpha": np.array(a)}, deadline=deadline)
        if sol.values is None:
            return sol.status, None, None, None
        return (sol.status, sol.objective, sol["Q"],
                np.array([float(sol["beta0"]), float(sol["beta1"])]))
    return solve


def _build_cvxpy(vals: dict[str, np.ndarray], m: int, nverts: int, with_g: bool):  # type: ignore[no-untyped-def]
    """The previous path: the same SDP in cvxpy (α a cvxpy Parameter)."""
    import cvxpy as cp

    margin = float(vals["margin"])
    alpha = cp.Parameter(nonneg=True)
    Q = cp.Variable((m, m), symmetric=True)
    beta = cp.Variable(2, nonneg=True)
    tw = cp.Variable(nonneg=True)
    cons = [Q >> margin * np.eye(m), cp.sum(beta) <= 1 - alpha - margin]
    for v in range(nverts):
        Ab, Bs = vals[f"A{v}"], vals[f"B{v}"]
        AQ = Ab @ Q
        L = cp.bmat([[alpha * Q, np.zeros((m, 2)), AQ.T],
                     [np.zeros((2, m)), cp.diag(beta), Bs.T],
                     [AQ, Bs, Q]])
        cons.append((L + L.T) / 2 >> margin * np.eye(2 * m + 2))
        cw = vals[f"cw{v}"]
        cons.append(cw @ Q @ cw <= tw)
        if with_g:
            g = vals[f"g{v}"]
            cons.append(g @ Q @ g <= float(vals["g_cap"]))
    e0 = vals["e0"]
    prob = cp.Problem(cp.Minimize(float(vals["weight"]) * tw + e0 @ Q @ e0), cons)

    def solve(a: float, deadline: Deadline | None):  # type: ignore[no-untyped-def]
        alpha.value = a
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL, **budget.solver_options(deadline))
        except cp.error.SolverError:
            return LmiStatus.SOLVER_ERROR, None, None, None
        st = LmiStatus.of_solver(prob.status)
        if Q.value is None:
            return st, None, None, None
        return st, float(prob.value), Q.value, beta.value
    return solve


def _exact_check(verts: list[_Vertex], V_bar: Fraction, K: Fraction, alpha: Fraction, Q: Matrix,
                 beta: Sequence[Fraction]) -> bool:
    """Q ≻ 0, β >= 0, α + Σβ <= 1 and every vertex LMI, exactly, built and decided in FLINT
    (``fmpq_mat``); the same matrices as :func:`_exact_check_fraction`, the tests' oracle."""
    if any(b < 0 for b in beta) or alpha < 0 or alpha + sum(beta) > 1:
        return False
    Qm = fmpq_matrix(Q)
    if not is_positive_definite_fmpq(Qm):
        return False
    m = len(Q)
    zero = fmpq(0)
    a = fmpq(alpha.numerator, alpha.denominator)
    q = [[Qm[i, j] for j in range(m)] for i in range(m)]
    b0, b1 = (fmpq(b.numerator, b.denominator) for b in beta)
    V, Kq = fmpq(V_bar.numerator, V_bar.denominator), fmpq(K.numerator, K.denominator)
    for vt in verts:
        AQm = fmpq_matrix(vt.Abar) * Qm
        size = 2 * m + 2
        N = [[zero] * size for _ in range(size)]
        o = m + 2
        for i in range(m):
            for j in range(m):
                N[i][j] = a * q[i][j]
                N[o + i][o + j] = q[i][j]
                N[o + i][j] = N[j][o + i] = AQm[i, j]
        N[m][m], N[m + 1][m + 1] = b0, b1
        for i in range(m):
            bv = fmpq(vt.Bv[i].numerator, vt.Bv[i].denominator)
            bp = fmpq(vt.Bphi[i].numerator, vt.Bphi[i].denominator)
            N[o + i][m] = N[m][o + i] = V * bv
            N[o + i][m + 1] = N[m + 1][o + i] = Kq * bp
        if not is_positive_semidefinite_fmpq(fmpq_matrix(N)):
            return False
    return True


def _exact_check_fraction(verts: list[_Vertex], V_bar: Fraction, K: Fraction, alpha: Fraction, Q: Matrix,
                 beta: Sequence[Fraction]) -> bool:
    """Q ≻ 0, β >= 0, α + Σβ <= 1 and every vertex LMI, exactly, in Fraction (the previous
    re-check, kept as the oracle of :func:`_exact_check`)."""
    if any(b < 0 for b in beta) or alpha < 0 or alpha + sum(beta) > 1:
        return False
    if not is_positive_definite(Q, backend="fraction"):
        return False
    m = len(Q)
    zero = Fraction(0)
    for vt in verts:
        AQ = mat_mul(vt.Abar, Q, backend="fraction")
        size = 2 * m + 2
        N = [[zero] * size for _ in range(size)]
        o = m + 2
        for i in range(m):
            for j in range(m):
                N[i][j] = alpha * Q[i][j]
                N[o + i][o + j] = Q[i][j]
                N[o + i][j] = N[j][o + i] = AQ[i][j]
        N[m][m], N[m + 1][m + 1] = beta[0], beta[1]
        for i in range(m):
            N[o + i][m] = N[m][o + i] = V_bar * vt.Bv[i]
            N[o + i][m + 1] = N[m + 1][o + i] = K * vt.Bphi[i]
        if not is_positive_semidefinite(N, backend="fraction"):
            return False
    return True


def _qf_sqrt(Q: Matrix, x: Sequence[Fraction]) -> Fraction:
    return sqrt_upper(quad_form(Q, x))


def reduced_vertices(loop: LureLoop, thetas: list[list[Fraction]], *, integrator: bool,
                     tiny: bool = False) -> tuple[_Split, list[_Vertex], list[_Vertex]] | LmiStatus:
    """The split x = x_1 ζ + E ρ (exact) and the ρ-system at every vertex, and at the
    vertices the float SDP is posed on (their centre when ``tiny``); or why there is none.

    ℓ is the float left eigenvector at eigenvalue 1 of A_o at the vertices' centre, taken
    in the balanced coordinates of :func:`slidecert.analysis.lmi.box.state_scale` and mapped
    back (E = D E', F = F' D^-1, ℓ = D^-1 ℓ'); without ``integrator``, E = F = I.
    """
    n = loop.nx
    D = state_scale(loop)
    centre = [sum(c, Fraction(0)) / len(thetas) for c in zip(*thetas, strict=True)]
    ft = [centre] if tiny else thetas  # the centre keeps A_t(1) = 0: the constraint is affine
    if integrator:
        A_c = outside_loop(loop, centre)[0]
        A_cf = np.array([[float(A_c[i][j] * D[j] / D[i]) for j in range(n)] for i in range(n)])
        found = _split(loop, A_cf)
        if found is None:
            return LmiStatus.NO_LEFT_EIGENVECTOR
        sp = _Split(ell=None if found.ell is None else [found.ell[i] / D[i] for i in range(n)],
                    E=[[D[i] * found.E[i][j] for j in range(len(found.E[0]))] for i in range(n)],
                    F=[[found.F[r][j] / D[j] for j in range(n)] for r in range(len(found.F))])
    else:
        eye = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
        sp = _Split(ell=None, E=eye, F=eye)
    verts = _reduce(loop, thetas, sp)
    fverts = _reduce(loop, ft, sp) if tiny else verts
    if verts is None or fverts is None:
        return LmiStatus.NOT_EIGENVECTOR
    return sp, verts, fverts


def solve_reaching(loop: LureLoop, thetas: list[list[Fraction]], V_bar: Fraction,
                   cumsum: tuple[Fraction, Fraction], *, integrator: bool,
                   tiny: bool = False, deadline: Deadline | None = None,
                   engine: Engine = "clarabel", alpha_search: AlphaSearch = "golden") -> ReachingResult:
    """The reaching certificate for the box whose exact vertices are ``thetas``.

    ``integrator``: every member has A_t(1) = 0 and ``thetas`` satisfy it
    (:func:`integrator_vertices`); otherwise the whole-state variant is tried.
    ``cumsum`` = (lo, hi) encloses Σ_{j<k} v(j) over the run and the box.  ``tiny``: the float
    SDP is posed at the vertices' centre only (the exact re-check still takes them all).
    ``deadline``: checked before every solve and exact re-check; once it has passed the
    result is not a certificate, with status :data:`slidecert.analysis.lmi.budget.STATUS`.
    ``engine``, ``alpha_search``: as :func:`slidecert.analysis.lmi.box.solve_box`.
    """
    _check_engine(engine, alpha_search)
    V_bar = round_up_dyadic(V_bar, _V_BITS)  # a larger V̄ is still a bound: the one checked
    K, Phi = loop.K, loop.Phi
    mode = ReachingMode.INTEGRATOR if integrator else ReachingMode.STABLE
    split = reduced_vertices(loop, thetas, integrator=integrator, tiny=tiny)
    if isinstance(split, LmiStatus):
        return ReachingResult(rechecked=False, solved=False, mode=mode, status=split)
    sp, verts, fverts = split
    sigmas = [vt.sigma for vt in verts]
    if sp.ell is not None:
        if not (all(s > 0 for s in sigmas) or all(s < 0 for s in sigmas)):
            return ReachingResult(rechecked=False, solved=False, mode=mode,
                                  status=LmiStatus.OFFSET_UNSEEN)
        sgn = 1 if sigmas[0] > 0 else -1
        sigma_min = min(abs(s) for s in sigmas)
        c_b = -sum((a * b for a, b in zip(sp.ell, outside_loop(loop, thetas[0])[2], strict=True)),
                   Fraction(0))
        pull = c_b * sgn * K
        if pull <= 0:
            return ReachingResult(rechecked=False, solved=False, mode=mode, pull=pull,
                                  status=LmiStatus.NO_PULL)
        g_v = sum((a * b for a, b in zip(sp.ell, outside_loop(loop, thetas[0])[1], strict=True)),
                  Fraction(0))
        ends = (g_v * cumsum[0], g_v * cumsum[1])
        H_c = (ends[0] + ends[1]) / 2  # H(k) - H_c in [-H_bar, H_bar]
        H_bar = abs(ends[1] - ends[0]) / 2
    else:
        sgn, sigma_min, c_b, pull = 1, Fraction(0), Fraction(0), None
        H_c, H_bar = Fraction(0), Fraction(0)
    m = len(sp.F)
    rho = 0.0
    for vt in fverts:
        Ab = np.array([[float(x) for x in row] for row in vt.Abar])
        rho = max(rho, float(np.max(np.abs(np.linalg.eigvals(Ab)))) if m else 0.0)
    if rho >= 1 - 1e-9:  # (the exact re-check would refuse it anyway; d >= 2 puts every d-th
        # root of unity on the circle, of which only z = 1 is split off)
        return ReachingResult(rechecked=False, solved=False, mode=mode,
                              status=LmiStatus.UNSTABLE_OUTSIDE)
    e0 = np.array([float(x) for x in sp.E[0]])
    status, found = LmiStatus.INFEASIBLE, None
    T = _balance(fverts, float(V_bar), float(K))
    Tq = [[Fraction(float(x)) for x in row] for row in T]
    stopped = ReachingResult(rechecked=False, solved=False, mode=mode, status=budget.STATUS)
    try:
        for margin in _MARGINS:
            if budget.expired(deadline):
                return stopped
            solve = _build(fverts, float(V_bar), float(K), e0, None if pull is None else float(pull),
                           float(sigma_min) or None, T, margin, engine)
            cands: list[tuple[float, float, np.ndarray, np.ndarray]] = []
            statuses: list[LmiStatus] = []

            def objective(t: float, solve=solve, cands=cands, statuses=statuses) -> float:  # type: ignore[no-untyped-def]
                if budget.expired(deadline):
                    raise Stopped
                a = alpha_of(t, rho ** 2)
                st, val, Qf, bf = solve(a, deadline)
                if st in (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE) and Qf is not None \
                        and val is not None:
                    cands.append((float(val), a, Qf, bf))
                    return float(val)
                if not cands:
                    statuses.append(st)
                return math.inf

            # the line search first; if none of its candidates survives the exact re-check
            # (its best α may sit at the feasible set's edge), the old grid's α
            phases = ["grid"] if alpha_search == "grid" else ["search", "grid"]
            for phase in phases:
                if phase == "grid":
                    tried = {c[1] for c in cands}
                    cands.clear()
                    for t in np.geomspace(0.6, 0.003, _ALPHA_STEPS):
                        a = alpha_of(float(t), rho ** 2)
                        if a not in tried:
                            objective(float(t))
                else:
                    line_minimum(objective)
                if statuses:
                    status = statuses[-1]
                cands.sort(key=lambda c: c[0])
                for _, a, Qf, bf in cands[:_RECHECKS]:
                    if budget.expired(deadline):
                        return stopped
                    Qp = [[Fraction(float(x)) for x in row] for row in (Qf + Qf.T) / 2]
                    Q = mat_mul(mat_mul(Tq, Qp), [list(r) for r in zip(*Tq, strict=True)])
                    bet = [max(Fraction(float(b)), Fraction(0)) for b in bf]
                    if _exact_check(verts, V_bar, K, Fraction(a), Q, bet):
                        found = (Q, Fraction(a), (bet[0], bet[1]))
                        break
                    status = LmiStatus.RECHECK_FAILED
                if found is not None or not cands:
                    break
            if found is not None:
                break
    except Stopped:
        return stopped
    if found is None:
        if budget.expired(deadline):  # the solver stopped at the deadline ("user_limit")
            return stopped
        return ReachingResult(rechecked=False, solved=status is LmiStatus.RECHECK_FAILED,
                              status=status, mode=mode)
    Q, alpha_r, beta_r = found
    W = max(_qf_sqrt(Q, vt.cw) for vt in verts) + abs(loop.matrices(thetas[0])[4]) * V_bar
    e_rho = _qf_sqrt(Q, sp.E[0])
    u_tilde = _qf_sqrt(Q, sp.E[loop.p])  # x = x_1 ζ + E ρ and x_1[p] = 0: ũ(k-1) = (E ρ)_p
    if sp.ell is None:
        return ReachingResult(rechecked=True, solved=True, status=LmiStatus.OPTIMAL, mode=mode,
                              tracking_error=e_rho, s_bound=W, W=W, Q=Q, u_tilde=u_tilde,
                              alpha=alpha_r,
                              beta=beta_r)
    E_bar = max(_qf_sqrt(Q, vt.g) for vt in verts)
    assert pull is not None
    if E_bar >= pull:
        return ReachingResult(rechecked=False, solved=True, mode=mode, pull=pull, E_bar=E_bar,
                              status=LmiStatus.COUPLING)
    T_reach = (Phi + W) / sigma_min + H_bar
    Xi = max(T_reach + abs(c_b) * K + E_bar, abs(H_c))  # ξ(0) = ζ(0) - H(0) + H_c = H_c
    x10 = Fraction(1)  # x_1[0]: e(k-1) = ζ + (E ρ)_0
    return ReachingResult(rechecked=True, solved=True, status=LmiStatus.OPTIMAL, mode=mode,
                          tracking_error=(Xi + H_bar) * x10 + e_rho,
                          s_bound=max(abs(s) for s in sigmas) * (Xi + H_bar) + W, W=W,
                          E_bar=E_bar, H_bar=H_bar, pull=pull, Q=Q, u_tilde=u_tilde,
                          alpha=alpha_r, beta=beta_r)
