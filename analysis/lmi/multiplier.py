"""Multiplier LMIs for one polytope of true plants: an invariant ellipsoid whose size grows
linearly, not exponentially, in the number of uncertain directions.

The coefficient polytope of :class:`slidecert.analysis.plant_sets.interval_zoh.ZohPolytope`
is θ = θ_v + Σ_j ε_j f_j, |ε_j| <= 1, with θ_v in the convex hull of a few *points* (the
centre alone, or the vertices over some generators: :func:`lft_of`) and f_j the other
generators and the remainder's half-widths.  θ enters the deviation loop of
:mod:`slidecert.analysis.lmi.lure` only through h_y(θ), linearly, so each direction is a
rank-one term, checked exactly by :func:`channels_of`:

.. math::

    A(θ) = A(θ_v) + Σ_j ε_j b_j c_j^T,\\qquad C_s(θ) = C_s(θ_v) + Σ_j ε_j e_j c_j^T,

with B_v, B_ψ, D_sv constant.  With z_j = c_j^T x and w_j = ε_j z_j (so w_j² <= z_j²) the
loop is an LFT with a diagonal real Δ = diag(ε_j), and the S-procedure with one D-scaling
1/μ_j > 0 per channel (Boyd, El Ghaoui, Feron, Balakrishnan 1994, Sec. 5.1 and 8.1.1)
replaces the vertex LMIs of :mod:`slidecert.analysis.lmi.box` by, at every point θ_v,

.. math::

    N(θ_v) = \\begin{bmatrix}
      αQ & 0 & -Y^T & 0 & -QA^T & -QC \\\\
      0 & 1-α & -V̄ D_{sv} & 0 & -V̄ B_v^T & 0 \\\\
      -Y & -V̄ D_{sv} & 2S & -e^T M & -S B_ψ^T & 0 \\\\
      0 & 0 & -M e & M & -M B^T & 0 \\\\
      -AQ & -V̄ B_v & -B_ψ S & -B M & Q & 0 \\\\
      -C^T Q & 0 & 0 & 0 & 0 & M
    \\end{bmatrix} \\succeq 0,
    \\qquad
    \\begin{bmatrix} Q & (C_s Q - Y)^T \\\\ C_s Q - Y & Φ^2 \\end{bmatrix} \\succeq 0,

with A = A(θ_v), C_s = C_s(θ_v), B = [b_j], C = [c_j], e = (e_j), M = diag(μ_j); for the
law (24) the ψ row, Y, S and the region LMI are dropped.  The order is 2 n_x + 2 + 2m
(m channels) instead of 2^(m) blocks of order 2 n_x + 2.

Why it is sound for every θ in the polytope (the chain the exact re-check rests on):

1. Q ≻ 0, S > 0, μ_j > 0 and N(θ_v) ⪰ 0 at every point, exactly (rational LDL^T).
   N is affine in θ_v for fixed (Q, Y, S, μ) (b_j, c_j, e_j do not depend on θ_v), so
   N ⪰ 0 on the points' convex hull; likewise the region LMI.
2. Schur complements on M ≻ 0 (last block) and Q ≻ 0 (x^+ block), then the congruence
   x = Qξ, ψ = Sψ̃, w = Mω give, for every (x, v', ψ, w),
   V(x^+) <= α V(x) + (1-α) v'² + (2/S) ψ (ψ - Gx - e^T w - D_sv V̄ v')
   + Σ_j (w_j² - z_j²)/μ_j, with V(x) = x^T Q^{-1} x, G = Y Q^{-1} and
   x^+ = A x + V̄ B_v v' + B_ψ ψ + B w.
3. A member θ = θ_v + Σ ε_j f_j of the polytope has, with w_j = ε_j z_j, exactly the loop
   x^+ = A(θ) x + B_v v + B_ψ ψ(s), s = C_s(θ) x + D_sv v = C_s(θ_v) x + e^T w + D_sv v
   (v = V̄ v', |v'| <= 1), and w_j² <= z_j²: the last sum is <= 0.
4. On E = {V <= 1} the region LMI gives |(C_s(θ_v) - G) x| <= Φ, where the dead zone obeys
   the generalized sector ψ(s)(ψ(s) - s + (C_s(θ_v) - G) x) <= 0 (Tarbouriech et al. 2011,
   Lemma 1.6), and s - (C_s(θ_v) - G) x = Gx + e^T w + D_sv v: the ψ term is <= 0.
5. So V(x^+) <= α + (1 - α) = 1 on E: E is invariant, x(0) = 0 is in it, and
   |y - y_m| <= sqrt(Q_11), |s| <= sqrt(c Q c^T) at every step, as for the vertex LMIs.

As in :mod:`slidecert.analysis.lmi.box`, the float SDP is posed once per LFT shape on
:mod:`slidecert.analysis.lmi.sdp` and α is searched by
:func:`slidecert.analysis.lmi.alpha_search.line_minimum` (``engine="cvxpy"``,
``alpha_search="grid"`` keep the previous path); step 1 is decided by :func:`exact_check`
on FLINT ``fmpq_mat`` matrices (:func:`exact_check_fraction`, in Fraction, is its oracle).

References
----------
S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, *Linear Matrix Inequalities in System
and Control Theory*, SIAM 1994, Sec. 5.1, 6.1.3 and 8.1.
C. W. Scherer, "LPV control and full block multipliers", *Automatica* 37 (2001) 361-375.
S. Tarbouriech, G. Garcia, J. M. Gomes da Silva Jr., I. Queinnec, *Stability and
Stabilization of Linear Systems with Saturating Actuators*, Springer 2011, Sec. 1.7.
"""

from __future__ import annotations

import functools
import itertools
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
    quad_form,
    round_up_dyadic,
    sqrt_upper,
)
from slidecert.analysis.lmi import box as _box
from slidecert.analysis.lmi import budget
from slidecert.analysis.lmi.alpha_search import Stopped, certified_alpha
from slidecert.analysis.lmi.box import (
    _V_BITS,
    MARGIN,
    AlphaSearch,
    BoxLmi,
    Engine,
    _check_engine,
    state_scale,
    u_row,
)
from slidecert.analysis.lmi.budget import Deadline
from slidecert.analysis.lmi.lure import LureLoop
from slidecert.analysis.lmi.sdp import Sdp
from slidecert.analysis.plant_sets.interval_zoh import ZohPolytope
from slidecert.vocabulary.statuses import LmiStatus

__all__ = [
    "HYBRID_GENERATORS",
    "REACHING_VERTEX_LIMIT",
    "VERTEX_LIMIT",
    "Channels",
    "Lft",
    "channels_of",
    "cover_vertex_count",
    "exact_check",
    "exact_check_fraction",
    "lft_of",
    "lft_of_cover",
    "plan",
    "plan_cover",
    "solve_multiplier",
    "vertex_count",
]

Vec = list[Fraction]

_ALPHA_STEPS = 9
"""Steps of the previous α grid (``alpha_search="grid"``)."""
_RECHECKS = 3
_CANDIDATE = (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE)
_STRICTER = (10 * MARGIN, 100 * MARGIN, 1000 * MARGIN, 10000 * MARGIN)
"""Margins tried, in turn, at an α whose solution did not survive the exact re-check."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Lft:
    """θ ∈ conv(points) + {Σ_j ε_j f_j : |ε_j| <= 1} (full θ = (a_1..a_n, c_1..c_L))."""

    points: tuple[tuple[Fraction, ...], ...]
    directions: tuple[tuple[Fraction, ...], ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Channels:
    """The rank-one channels of an :class:`Lft`: ΔA_j = b_j c_j^T, ΔC_s_j = e_j c_j^T."""

    b: tuple[Vec, ...]
    c: tuple[Vec, ...]
    e: tuple[Fraction, ...]


def _power_of_two(x: float) -> Fraction:
    return Fraction(2) ** round(math.log2(x)) if x > 0 and math.isfinite(x) else Fraction(1)


def lft_of(polytope: ZohPolytope, *, integrator: bool = False,
           vertex_generators: int = 0) -> Lft:
    """The polytope as points and directions: the vertices over its first
    ``vertex_generators`` (nonzero) generators are the points, the other generators and
    the remainder's half-widths the directions.

    ``integrator``: a_n = -1 - Σ_{i<n} a_i is not a coordinate of its own (as in
    :meth:`ZohPolytope.vertices`): a direction moving a_i (i < n) moves a_n by its negative,
    and the remainder of a_n is not used.
    """
    n = polytope.n
    dim = len(polytope.centre)
    keep = [i for i in range(dim) if not (integrator and i == n - 1)]

    def full(v: Sequence[Fraction], affine: bool) -> tuple[Fraction, ...]:
        out = list(v)
        if integrator:
            out[n - 1] = (Fraction(-1) if affine else Fraction(0)) - sum(out[:n - 1], Fraction(0))
        return tuple(out)

    gens = [full(g, False) for g in polytope.generators if any(g[i] for i in keep)]
    mid = [(lo + hi) / 2 for lo, hi in polytope.remainder]
    base = full([polytope.centre[i] + mid[i] for i in range(dim)], True)
    rem = []
    for i in keep:
        lo, hi = polytope.remainder[i]
        if hi != lo:
            f = [Fraction(0)] * dim
            f[i] = (hi - lo) / 2
            rem.append(full(f, False))
    k = min(vertex_generators, len(gens))
    points = []
    for signs in itertools.product((-1, 1), repeat=k):
        p = list(base)
        for sgn, g in zip(signs, gens[:k], strict=True):
            p = [a + sgn * x for a, x in zip(p, g, strict=True)]
        points.append(tuple(p))
    return Lft(points=tuple(points), directions=tuple(gens[k:]) + tuple(rem))


def channels_of(loop: LureLoop, lft: Lft) -> Channels:
    """The exact rank-one factors of every direction (channels scaled by powers of two so
    that |b_j| ~ |c_j|); a direction that moves nothing is dropped.

    Raises ValueError if a direction does not act through one rank-one term with B_v, B_ψ,
    D_sv unchanged (the structure of :meth:`LureLoop.matrices` this module relies on).
    """
    p0 = lft.points[0]
    A0, Bv0, Bp0, Cs0, D0 = loop.matrices(p0)
    nx = loop.nx
    bs, cs, es = [], [], []
    for f in lft.directions:
        A1, Bv1, Bp1, Cs1, D1 = loop.matrices([a + b for a, b in zip(p0, f, strict=True)])
        if Bv1 != Bv0 or Bp1 != Bp0 or D1 != D0:
            raise ValueError("a direction changes B_v, B_psi or D_sv: not a channel of h_y")
        dA = [[A1[i][j] - A0[i][j] for j in range(nx)] for i in range(nx)]
        dC = [Cs1[j] - Cs0[j] for j in range(nx)]
        r = next((i for i in range(nx) if any(dA[i])), None)
        if r is None:
            if any(dC):
                raise ValueError("a direction moves C_s but not A")
            continue
        c = dA[r]
        k = next(j for j in range(nx) if c[j])
        b = [dA[i][k] / c[k] for i in range(nx)]
        e = dC[k] / c[k]
        if any(dA[i][j] != b[i] * c[j] for i in range(nx) for j in range(nx)) or \
                any(dC[j] != e * c[j] for j in range(nx)):
            raise ValueError("a direction is not a rank-one term b c^T of A(theta)")
        scale = _power_of_two(math.sqrt(max(abs(float(x)) for x in b)
                                        / max(abs(float(x)) for x in c)))
        bs.append([x / scale for x in b])
        cs.append([x * scale for x in c])
        es.append(e / scale)
    return Channels(b=tuple(bs), c=tuple(cs), e=tuple(es))


def _float(M: Sequence[Sequence[Fraction]]) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in M])


def _vec(v: Sequence[Fraction]) -> np.ndarray:
    return np.array([float(x) for x in v])


@dataclass(frozen=True, slots=True)
class _Data:
    """The float data of one LFT in the balanced coordinates x = T z: per point A, b_v, b_ψ,
    c_s, d_sv (V̄ folded into b_v and d_sv), and the channels B_z, C_z, e (shared)."""

    A: list[np.ndarray]
    bv: list[np.ndarray]
    bp: list[np.ndarray]
    cs: list[np.ndarray]
    dsv: list[float]
    Bz: np.ndarray  # nx × m
    Cz: np.ndarray  # nx × m
    e: np.ndarray  # 1 × m
    T: np.ndarray
    Phi2: float


def _data(loop: LureLoop, points: Sequence[Sequence[Fraction]], ch: Channels, V_bar: Fraction,
          T: np.ndarray) -> _Data:
    nx, m = loop.nx, len(ch.c)
    Ti = np.linalg.inv(T)
    Bz = np.column_stack([Ti @ _vec(b) for b in ch.b]) if m else np.zeros((nx, 0))
    Cz = np.column_stack([T.T @ _vec(c) for c in ch.c]) if m else np.zeros((nx, 0))
    out = _Data([], [], [], [], [], Bz, Cz, _vec(ch.e).reshape(1, m), T, float(loop.Phi) ** 2)
    for theta in points:
        A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
        out.A.append(Ti @ _float(A) @ T)
        out.bv.append((Ti @ _vec(B_v) * float(V_bar)).reshape(nx, 1))
        out.bp.append((Ti @ _vec(B_psi)).reshape(nx, 1))
        out.cs.append(_vec(C_s).reshape(1, nx) @ T)
        out.dsv.append(float(D_sv * V_bar))
    return out


_ONE = np.ones((1, 1))


@functools.lru_cache(maxsize=8)
def _structure(nx: int, robust: bool, npoints: int, m: int) -> Sdp:
    """The SDP of :func:`_build` for an LFT shape (order, law, points, channels) on
    :class:`~slidecert.analysis.lmi.sdp.Sdp`, posed once: the numbers are parameters.
    N(θ_v) ⪰ margin I with the blocks of the module's docstring, in the order ξ, v', [ψ̃],
    [ω], x+, [z]; M = diag(μ) is one scalar variable per channel (μ_j times E_jj)."""
    pr = Sdp()
    Q = pr.symmetric("Q", nx)
    mu = [pr.scalar(f"mu{j}") for j in range(m)]
    alpha = pr.parameter("alpha")
    margin = pr.parameter("margin")
    pr.lmi([nx], ">>", margin).add(0, 0, Q)
    for v in mu:
        pr.nonneg([(v, 1.0)], const_times=[(-1.0, margin)])  # μ_j >= margin
    if robust:
        Y = pr.matrix("Y", 1, nx)
        S = pr.scalar("S")
        pr.nonneg([(S, 1.0)], const_times=[(-1.0, margin)])  # S >= margin
        phi2 = pr.parameter("Phi2", (1, 1))
    unit = [np.eye(m)[:, [j]] for j in range(m)]  # m × 1
    Ejj = [u @ u.T for u in unit]
    Bj = [pr.parameter(f"B{j}", (nx, m)) for j in range(m)]  # b_j e_j^T
    ej = [pr.parameter(f"e{j}", (m, 1)) for j in range(m)]  # e_j unit_j
    CzT = pr.parameter("CzT", (m, nx)) if m else None
    sizes = [nx, 1] + ([1] if robust else []) + ([m] if m else []) + [nx] + ([m] if m else [])
    i_p = 2
    i_w = 2 + (1 if robust else 0)
    i_x = i_w + (1 if m else 0)
    i_z = i_x + 1
    for k in range(npoints):
        Az = pr.parameter(f"A{k}", (nx, nx))
        bv = pr.parameter(f"bv{k}", (nx, 1))
        N = pr.lmi(sizes, ">>", margin)
        N.add(0, 0, Q, times=alpha)
        N.const(1, 1, _ONE).const(1, 1, _ONE, scale=-1, times=alpha)
        N.add(i_x, 0, Q, left=Az, scale=-1).const(i_x, 1, bv, scale=-1).add(i_x, i_x, Q)
        if robust:
            bp = pr.parameter(f"bp{k}", (nx, 1))
            cs = pr.parameter(f"cs{k}", (1, nx))
            dsv = pr.parameter(f"dsv{k}", (1, 1))
            N.add(i_p, 0, Y, scale=-1).const(i_p, 1, dsv, scale=-1)
            N.add(i_p, i_p, S, left=_ONE, scale=2).add(i_x, i_p, S, left=bp, scale=-1)
            R = pr.lmi([nx, 1], ">>", margin)
            R.add(0, 0, Q).add(1, 0, Q, left=cs).add(1, 0, Y, scale=-1).const(1, 1, phi2)
        if m:
            assert CzT is not None
            N.add(i_z, 0, Q, left=CzT, scale=-1)
            for j, v in enumerate(mu):
                N.add(i_w, i_w, v, left=Ejj[j]).add(i_z, i_z, v, left=Ejj[j])
                N.add(i_x, i_w, v, left=Bj[j], scale=-1)
                if robust:
                    N.add(i_w, i_p, v, left=ej[j], scale=-1)
    pr.minimize([(Q, pr.parameter("t0", (nx,)))])
    return pr


@dataclass(frozen=True, slots=True)
class _Built:
    """An LFT's SDP: the engine, its data, the parameters' values (clarabel engine) or the
    cvxpy problem (cvxpy engine)."""

    engine: str
    robust: bool
    data: _Data
    values: dict[str, np.ndarray]
    margin: float
    cvx: tuple | None = None  # type: ignore[type-arg]


def _build(loop: LureLoop, points: Sequence[Sequence[Fraction]], ch: Channels, V_bar: Fraction,
           T: np.ndarray, margin: float, engine: Engine = "clarabel") -> _Built:
    """The float SDP in coordinates x = T x_z, α a parameter; min Q_11 (blocks as N above).
    ``engine``: the direct Clarabel layer (default) or cvxpy (the previous path)."""
    data = _data(loop, points, ch, V_bar, T)
    robust = loop.has_dead_zone
    if engine == "cvxpy":
        return _Built(engine, robust, data, {}, margin, _build_cvxpy(loop, data, margin))
    m = data.Bz.shape[1]
    values: dict[str, np.ndarray] = {"margin": np.array(margin), "t0": T[0, :],
                                     "Phi2": np.array([[data.Phi2]]), "CzT": data.Cz.T}
    for j in range(m):
        Bj = np.zeros((loop.nx, m))
        Bj[:, j] = data.Bz[:, j]
        ej = np.zeros((m, 1))
        ej[j, 0] = data.e[0, j]
        values[f"B{j}"], values[f"e{j}"] = Bj, ej
    for k in range(len(points)):
        values[f"A{k}"], values[f"bv{k}"] = data.A[k], data.bv[k]
        values[f"bp{k}"], values[f"cs{k}"] = data.bp[k], data.cs[k]
        values[f"dsv{k}"] = np.array([[data.dsv[k]]])
    return _Built(engine, robust, data, values, margin)


def _build_cvxpy(loop: LureLoop, data: _Data, margin: float):  # type: ignore[no-untyped-def]
    """The previous path: the same SDP in cvxpy (α a cvxpy Parameter)."""
    import cvxpy as cp

    nx, m = loop.nx, data.Bz.shape[1]
    robust = loop.has_dead_zone
    T = data.T
    alpha = cp.Parameter(nonneg=True)
    Q = cp.Variable((nx, nx), symmetric=True)
    mu = cp.Variable(m) if m else None
    Y = cp.Variable((1, nx)) if robust else None
    S = cp.Variable() if robust else None
    cons = [Q >> margin * np.eye(nx)]
    if mu is not None:
        cons.append(mu >= margin)
    Bz, Cz, e = data.Bz, data.Cz, data.e
    M = cp.diag(mu) if mu is not None else None
    Z = np.zeros
    for Az, bv, bp, csz, dsv_f in zip(data.A, data.bv, data.bp, data.cs, data.dsv, strict=True):
        dsv = np.array([[dsv_f]])
        AQ = Az @ Q
        one_minus = cp.reshape(1 - alpha, (1, 1), order="F")
        # block order: ξ, v', [ψ̃], [ω], x+, [z]
        r_xi: list[object] = [alpha * Q, Z((nx, 1))]
        r_v: list[object] = [Z((1, nx)), one_minus]
        r_p: list[object] = []
        if robust:
            assert Y is not None
            assert S is not None
            r_xi.append(-Y.T)
            r_v.append(-dsv)
            r_p = [-Y, -dsv, cp.reshape(2 * S, (1, 1), order="F")]
        if M is not None:
            r_xi.append(Z((nx, m)))
            r_v.append(Z((1, m)))
            if robust:
                r_p.append(-e @ M)
        r_xi += [-AQ.T] + ([-Q @ Cz] if m else [])
        r_v += [-bv.T] + ([Z((1, m))] if m else [])
        if robust:
            assert S is not None
            r_p += [-S * bp.T] + ([Z((1, m))] if m else [])
        rows: list[list[object]] = [r_xi, r_v] + ([r_p] if robust else [])
        if M is not None:
            r_w: list[object] = [Z((m, nx)), Z((m, 1))]
            if robust:
                r_w.append(-M @ e.T)
            r_w += [M, -M @ Bz.T, Z((m, m))]
            rows.append(r_w)
        r_x: list[object] = [-AQ, -bv]
        if robust:
            assert S is not None
            r_x.append(-S * bp)
        if M is not None:
            r_x.append(-Bz @ M)
        r_x += [Q] + ([Z((nx, m))] if m else [])
        rows.append(r_x)
        if M is not None:
            r_z: list[object] = [-Cz.T @ Q, Z((m, 1))]
            if robust:
                r_z.append(Z((m, 1)))
            r_z += [Z((m, m)), Z((m, nx)), M]
            rows.append(r_z)
        N = cp.bmat(rows)
        size = 2 * nx + 1 + (1 if robust else 0) + 2 * m
        cons.append((N + N.T) / 2 >> margin * np.eye(size))
        if robust:
            assert Y is not None
            R = cp.bmat([[Q, (csz @ Q - Y).T], [csz @ Q - Y, np.array([[data.Phi2]])]])
            cons.append((R + R.T) / 2 >> margin * np.eye(nx + 1))
    if robust:
        assert S is not None
        cons.append(S >= margin)
    t0 = T[0, :]
    prob = cp.Problem(cp.Minimize(t0 @ Q @ t0), cons)
    return prob, alpha, Q, Y, S, mu


def _solve(built: _Built, T: np.ndarray, alpha_value: float,  # type: ignore[no-untyped-def]
           deadline: Deadline | None):
    """Solve the built SDP at one α: (status, (Q, Y, S, μ) in x's coordinates, or None
    unless the status is a candidate).  The solver gets the time left before ``deadline``."""
    if built.engine == "cvxpy":
        return _solve_cvxpy(built, T, alpha_value, deadline)
    d = built.data
    m = d.Bz.shape[1]
    pr = _structure(len(T), built.robust, len(d.A), m)
    sol = pr.solve({**built.values, "alpha": np.array(alpha_value)}, deadline=deadline)
    if sol.status not in _CANDIDATE or sol.values is None:
        return sol.status, None
    Qx = T @ sol["Q"] @ T.T
    Yx = (sol["Y"] @ T.T).ravel() if built.robust else None
    Sv = float(sol["S"]) if built.robust else None
    mv = np.array([float(sol[f"mu{j}"]) for j in range(m)])
    return sol.status, (Qx, Yx, Sv, mv)


def _solve_cvxpy(built: _Built, T: np.ndarray, alpha_value: float,  # type: ignore[no-untyped-def]
                 deadline: Deadline | None):
    import cvxpy as cp

    assert built.cvx is not None
    prob, alpha, Q, Y, S, mu = built.cvx
    alpha.value = alpha_value
    try:
        with warnings.catch_warnings():  # "inaccurate" is a status, judged by the re-check
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, **budget.solver_options(deadline))
    except cp.error.SolverError:
        return LmiStatus.SOLVER_ERROR, None
    status = LmiStatus.of_solver(prob.status)
    if status not in _CANDIDATE or Q.value is None:
        return status, None
    Qx = T @ Q.value @ T.T
    Yx = (Y.value @ T.T).ravel() if Y is not None and Y.value is not None else None
    Sv = float(S.value) if S is not None and S.value is not None else None
    mv = np.asarray(mu.value, dtype=float) if mu is not None and mu.value is not None else np.zeros(0)
    return status, (Qx, Yx, Sv, mv)


def _mul(A: Matrix, Q: Matrix) -> Matrix:
    n = len(Q)
    zero = Fraction(0)
    return [[sum((A[i][t] * Q[t][j] for t in range(n)), zero) for j in range(n)]
            for i in range(len(A))]


def _setter(N: Matrix):  # type: ignore[no-untyped-def]
    """Symmetric assignment N[i][j] = N[j][i] = x."""
    def put(i: int, j: int, x: Fraction) -> None:
        N[i][j] = x
        N[j][i] = x
    return put


def _q(x: Fraction) -> fmpq:
    return fmpq(x.numerator, x.denominator)


def exact_check(loop: LureLoop, points: Sequence[Sequence[Fraction]], ch: Channels,
                V_bar: Fraction, alpha: Fraction, Q: Matrix, Y: Vec | None, S: Fraction | None,
                mu: Vec) -> bool:
    """Steps 1 of the module's chain, exactly: Q ≻ 0, S > 0, μ_j > 0, N(θ_v) ⪰ 0 and the
    region LMI at every point, built and decided in FLINT (``fmpq_mat``; LDL^T signs from
    its fraction-free LU).  The same matrices as :func:`exact_check_fraction`, the oracle
    of the tests."""
    nx, m = loop.nx, len(ch.c)
    robust = loop.has_dead_zone
    if len(mu) != m or any(x <= 0 for x in mu):
        return False
    if robust and (S is None or Y is None or S <= 0):
        return False
    Qm = fmpq_matrix(Q)
    if not is_positive_definite_fmpq(Qm):
        return False
    q = [[Qm[i, j] for j in range(nx)] for i in range(nx)]
    zero = fmpq(0)
    a = _q(alpha)
    V = _q(V_bar)
    muq = [_q(x) for x in mu]
    Sq = _q(S) if S is not None else zero
    Yq = [_q(y) for y in Y] if Y is not None else []
    eq = [_q(x) for x in ch.e]
    bq = [[_q(x) for x in b] for b in ch.b]
    CQm = fmpq_matrix(list(ch.c)) * Qm if m else None
    CQ = [[CQm[j, i] for i in range(nx)] for j in range(m)] if CQm is not None else []
    phi2 = _q(loop.Phi) ** 2
    r = 1 if robust else 0
    i_v, i_p, i_w = nx, nx + 1, nx + 1 + r
    i_x = i_w + m
    i_z = i_x + nx
    size = i_z + m
    for theta in points:
        A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
        AQm = fmpq_matrix(A) * Qm
        N = [[zero] * size for _ in range(size)]
        put = _setter(N)  # type: ignore[arg-type]
        for i in range(nx):
            Ni, Nx = N[i], N[i_x + i]
            qi = q[i]
            for j in range(nx):
                Ni[j] = a * qi[j]
                Nx[i_x + j] = qi[j]
                x = -AQm[i, j]
                Nx[j] = x
                N[j][i_x + i] = x
            put(i_x + i, i_v, -V * _q(B_v[i]))
        N[i_v][i_v] = 1 - a
        if robust:
            N[i_p][i_p] = 2 * Sq
            put(i_p, i_v, -V * _q(D_sv))
            for i in range(nx):
                put(i_p, i, -Yq[i])
                put(i_x + i, i_p, -Sq * _q(B_psi[i]))
            for j in range(m):
                put(i_w + j, i_p, -eq[j] * muq[j])
        for j in range(m):
            N[i_w + j][i_w + j] = muq[j]
            N[i_z + j][i_z + j] = muq[j]
            for i in range(nx):
                put(i_x + i, i_w + j, -bq[j][i] * muq[j])
                put(i_z + j, i, -CQ[j][i])
        if not is_positive_semidefinite_fmpq(fmpq_matrix(N)):
            return False
        if robust:
            CsQ = fmpq_matrix([C_s]) * Qm
            row = [CsQ[0, j] - Yq[j] for j in range(nx)]
            R = [q[i] + [row[i]] for i in range(nx)] + [row + [phi2]]
            if not is_positive_semidefinite_fmpq(fmpq_matrix(R)):
                return False
    return True


def exact_check_fraction(loop: LureLoop, points: Sequence[Sequence[Fraction]], ch: Channels,
                         V_bar: Fraction, alpha: Fraction, Q: Matrix, Y: Vec | None,
                         S: Fraction | None, mu: Vec) -> bool:
    """:func:`exact_check` in :class:`fractions.Fraction` (the previous re-check, kept as
    its oracle in the tests)."""
    nx, m = loop.nx, len(ch.c)
    robust = loop.has_dead_zone
    if len(mu) != m or any(x <= 0 for x in mu) or not is_positive_definite(Q, backend="fraction"):
        return False
    if robust and (S is None or Y is None or S <= 0):
        return False
    zero = Fraction(0)
    CQ = [[sum((c[t] * Q[t][j] for t in range(nx)), zero) for j in range(nx)] for c in ch.c]
    r = 1 if robust else 0
    i_v, i_p, i_w = nx, nx + 1, nx + 1 + r
    i_x = i_w + m
    i_z = i_x + nx
    size = i_z + m
    for theta in points:
        A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
        AQ = _mul(A, Q)
        N = [[zero] * size for _ in range(size)]
        put = _setter(N)

        for i in range(nx):
            for j in range(nx):
                N[i][j] = alpha * Q[i][j]
                N[i_x + i][i_x + j] = Q[i][j]
                N[i_x + i][j] = N[j][i_x + i] = -AQ[i][j]
            put(i_x + i, i_v, -V_bar * B_v[i])
        N[i_v][i_v] = 1 - alpha
        if robust:
            assert Y is not None
            assert S is not None
            N[i_p][i_p] = 2 * S
            put(i_p, i_v, -V_bar * D_sv)
            for i in range(nx):
                put(i_p, i, -Y[i])
                put(i_x + i, i_p, -S * B_psi[i])
            for j in range(m):
                put(i_w + j, i_p, -ch.e[j] * mu[j])
        for j in range(m):
            N[i_w + j][i_w + j] = mu[j]
            N[i_z + j][i_z + j] = mu[j]
            for i in range(nx):
                put(i_x + i, i_w + j, -ch.b[j][i] * mu[j])
                put(i_z + j, i, -CQ[j][i])
        if not is_positive_semidefinite(N, backend="fraction"):
            return False
        if robust:
            assert Y is not None
            row = [sum((C_s[t] * Q[t][j] for t in range(nx)), zero) - Y[j] for j in range(nx)]
            R = [list(Q[i]) + [row[i]] for i in range(nx)] + [row + [loop.Phi ** 2]]
            if not is_positive_semidefinite(R, backend="fraction"):
                return False
    return True


def _rho_max(loop: LureLoop, lft: Lft) -> float:
    """Largest spectral radius of A(θ) at the points and at the centre ± each direction
    (floats; it only places the α search)."""
    p0 = lft.points[0]
    probes = [list(p) for p in lft.points]
    probes += [[a + s * b for a, b in zip(p0, f, strict=True)] for f in lft.directions for s in (-1, 1)]
    return max(float(np.max(np.abs(np.linalg.eigvals(_float(loop.matrices(t)[0]))))) for t in probes)


def solve_multiplier(loop: LureLoop, lft: Lft, V_bar: Fraction, *,
                     deadline: Deadline | None = None, engine: Engine = "clarabel",
                     alpha_search: AlphaSearch = "golden") -> BoxLmi:
    """Search α in (ρ², 1), solve the multiplier SDP, rationalize and re-check exactly.

    The result reads as :func:`slidecert.analysis.lmi.box.solve_box`'s (``status``
    ``UNSTABLE_VERTEX`` if A(θ) at a point or a probe has spectral radius >= 1), and so do
    the keywords: ``engine`` poses the float SDP on the direct Clarabel layer (default) or
    in cvxpy (the previous path); ``alpha_search`` is the line search of
    :mod:`.alpha_search` (default) or the previous 9-step grid.  V̄ is rounded up to a
    48-bit dyadic first, as in :func:`.box.solve_box`: the rounded value is the one checked
    and reported.
    """
    _check_engine(engine, alpha_search)
    V_bar = round_up_dyadic(V_bar, _V_BITS)  # a larger V̄ is still a bound: the one checked
    ch = channels_of(loop, lft)
    rho = _rho_max(loop, lft)
    if rho >= 1:
        return BoxLmi(solved=False, rechecked=False, status=LmiStatus.UNSTABLE_VERTEX)
    T = np.diag([float(x) for x in state_scale(loop)])
    stopped = BoxLmi(solved=False, rechecked=False, status=budget.STATUS, V_bar=V_bar)
    built_at: dict[float, _Built] = {}

    def built(margin: float) -> _Built:
        if margin not in built_at:
            built_at[margin] = _build(loop, lft.points, ch, V_bar, T, margin, engine)
        return built_at[margin]

    def exact(alpha_f: float, sol) -> tuple[Fraction, Matrix] | None:  # type: ignore[no-untyped-def]
        Qx, Yx, Sv, mv = sol
        alpha_r = Fraction(alpha_f)
        Q = [[Fraction(float(x)) for x in row] for row in (Qx + Qx.T) / 2]
        Y = [Fraction(float(x)) for x in Yx] if Yx is not None else None
        S = Fraction(Sv) if Sv is not None else None
        mu = [Fraction(float(x)) for x in mv]
        ok = exact_check(loop, lft.points, ch, V_bar, alpha_r, Q, Y, S, mu)
        return (alpha_r, Q) if ok else None

    try:
        found, status = certified_alpha(
            lambda alpha, margin: _solve(built(margin), T, alpha, deadline),
            lambda sol: float(sol[0][0, 0]), exact, rho2=rho ** 2, margin=MARGIN,
            stricter=_STRICTER, rechecks=_RECHECKS, method=alpha_search, deadline=deadline)
    except Stopped:
        return stopped
    if found is None:
        if budget.expired(deadline):
            return stopped
        return BoxLmi(solved=status is LmiStatus.RECHECK_FAILED, rechecked=False, status=status,
                      V_bar=V_bar)
    alpha_r, Q = found
    s_bound = sqrt_upper(quad_form(Q, loop.c_s_past()))
    if engine == "clarabel":  # a second certified ellipsoid, for the |s| direction
        s_bound = min(s_bound, _s_direction(built, exact, loop, T, float(alpha_r), deadline)
                      or s_bound)
    u_t = sqrt_upper(quad_form(Q, u_row(loop)))
    if engine == "clarabel" and _box.U_DIRECTION:  # and one for |ũ| (:data:`.box.U_DIRECTION`)
        u_t = min(u_t, _direction(built, exact, u_row(loop), T, float(alpha_r), deadline) or u_t)
    return BoxLmi(solved=True, rechecked=True, status=LmiStatus.OPTIMAL, alpha=alpha_r, V_bar=V_bar,
                  tracking_error=sqrt_upper(quad_form(Q, loop.c_error())),
                  s_bound=s_bound, Q=Q, u_tilde=u_t)


def _s_direction(built, exact, loop: LureLoop, T: np.ndarray,  # type: ignore[no-untyped-def]
                 alpha_f: float, deadline: Deadline | None) -> Fraction | None:
    """The |s| bound of a second invariant ellipsoid at the certified α: the same LMIs with
    min c Q c^T (c the row of s(k-1)) instead of min Q_11, re-checked exactly like the
    first (any certified ellipsoid bounds every step of the run; the box reports the
    tighter |s| bound of the two, and the |e| bound of the first).  None when no solution
    passes the re-check (or the deadline has passed)."""
    return _direction(built, exact, loop.c_s_past(), T, alpha_f, deadline)


def _direction(built, exact, row: Sequence[Fraction], T: np.ndarray,  # type: ignore[no-untyped-def]
               alpha_f: float, deadline: Deadline | None) -> Fraction | None:
    """sqrt(row Q row^T) of the certified ellipsoid with min row Q row^T at α (None: none
    passed the exact re-check): :func:`_s_direction` for any row of the state."""
    c = np.array([float(x) for x in row])
    for margin in (MARGIN,) + _STRICTER[:2]:
        if budget.expired(deadline):
            return None
        b = built(margin)
        b2 = _Built(b.engine, b.robust, b.data, {**b.values, "t0": T.T @ c}, b.margin, b.cvx)
        _, sol = _solve(b2, T, alpha_f, deadline)
        if sol is None:
            continue
        got = exact(alpha_f, sol)
        if got is not None:
            return sqrt_upper(quad_form(got[1], list(row)))
    return None


VERTEX_LIMIT = 16
"""At most this many polytope vertices: the vertex LMIs of :mod:`.box` (exact for a common
Q on the polytope).  Above it, :func:`plan`'s LFT.  Measured on the example's family
(32 vertices per box, 2 workers, loaded machine, same process): (24) 117.5 s and
|e| <= 0.6860 um with the multipliers vs 362.5 s and 0.6842 um with the vertices; (28)
206.6 s and 3.3574 um with the multipliers (issue 13's bars: 0.690, 3.358).  One free
coefficient with an integrator has 16 vertices and keeps the vertex LMIs."""
HYBRID_GENERATORS = 0
"""Up to this many generators stay vertices (2^4 = 16 points) and only the remainder's
coordinates, small, become multiplier channels; above it every direction is a channel."""


def vertex_count(polytope: ZohPolytope, *, integrator: bool = False) -> int:
    """Number of vertices :meth:`ZohPolytope.vertices` would list (without listing them)."""
    lft = lft_of(polytope, integrator=integrator)
    return 2 ** len(lft.directions)


def plan(polytope: ZohPolytope, *, integrator: bool = False) -> Lft | None:
    """The LMIs for one polytope: None for the vertex LMIs (:data:`VERTEX_LIMIT`), else the
    hybrid or all-multiplier :class:`Lft` (:data:`HYBRID_GENERATORS`)."""
    if vertex_count(polytope, integrator=integrator) <= VERTEX_LIMIT:
        return None
    gens = sum(1 for g in polytope.generators if any(g))
    return lft_of(polytope, integrator=integrator,
                  vertex_generators=gens if gens <= HYBRID_GENERATORS else 0)
def lft_of_cover(polytopes: Sequence[ZohPolytope], *, integrator: bool = False,
                 vertex_generators: bool = True) -> Lft:
    """The convex hull of a union of polytopes (a :class:`.cover.ZohCover`) as one :class:`Lft`.

    Each polytope is c_k + Σ_t δ_t g_{k,t} + R_k.  The remainder boxes R_k are axis-aligned
    with midpoints m_k and half-widths h_k; with h = max_k h_k per coordinate,
    R_k ⊆ m_k + [-h, h].  So a member θ = Σ_k λ_k θ_k (θ_k in polytope k, Σ λ_k = 1) is
    Σ_k λ_k (c_k + m_k + Σ_t δ_{k,t} g_{k,t}) + r with r ∈ [-h, h] (a convex combination
    of points of one box is in it).  ``vertex_generators``: the points are every
    polytope's vertices over its generators (shifted by m_k), and the directions are
    the axes scaled by h; otherwise the points are the c_k + m_k and every polytope's
    generators are directions too (the Minkowski sum of the zonotopes {Σ δ g_{k,t}}, each
    holding 0, contains every convex combination of their points: sound, looser).
    """
    if not polytopes:
        raise ValueError("an empty cover")
    parts = [lft_of(p, integrator=integrator,
                    vertex_generators=len(p.generators) if vertex_generators else 0)
             for p in polytopes]
    n = polytopes[0].n
    dim = len(polytopes[0].centre)
    keep = [i for i in range(dim) if not (integrator and i == n - 1)]
    points = tuple(dict.fromkeys(pt for part in parts for pt in part.points))
    directions: list[tuple[Fraction, ...]] = []
    if not vertex_generators:
        for p in polytopes:
            gens = sum(1 for g in p.generators if any(g[i] for i in keep))
            directions += lft_of(p, integrator=integrator).directions[:gens]
    for i in keep:
        h = max((p.remainder[i][1] - p.remainder[i][0]) / 2 for p in polytopes)
        if h:
            f = [Fraction(0)] * dim
            f[i] = h
            if integrator:
                f[n - 1] = -sum(f[:n - 1], Fraction(0))
            directions.append(tuple(f))
    return Lft(points=points, directions=tuple(directions))


def cover_vertex_count(polytopes: Sequence[ZohPolytope], *, integrator: bool = False) -> int:
    """Vertices the union's vertex LMIs would have (at most; duplicates not removed)."""
    return sum(vertex_count(p, integrator=integrator) for p in polytopes)


def plan_cover(polytopes: Sequence[ZohPolytope], *, integrator: bool = False) -> Lft | None:
    """The LMIs for the hull of a union of polytopes: None for the vertex LMIs (at most
    :data:`VERTEX_LIMIT` vertices in all); one polytope as :func:`plan`; several: the
    points over every polytope's generators with the remainders as channels
    (:func:`lft_of_cover`) while those points are at most :data:`VERTEX_LIMIT`, else
    the all-multiplier form."""
    if len(polytopes) == 1:
        return plan(polytopes[0], integrator=integrator)
    if cover_vertex_count(polytopes, integrator=integrator) <= VERTEX_LIMIT:
        return None
    hybrid = lft_of_cover(polytopes, integrator=integrator, vertex_generators=True)
    if len(hybrid.points) <= VERTEX_LIMIT:
        return hybrid
    return lft_of_cover(polytopes, integrator=integrator, vertex_generators=False)


REACHING_VERTEX_LIMIT = 64
"""(28)'s reaching certificate (:mod:`.reaching`) is written at the polytope's vertices;
a box with more is not given it (it is split instead)."""
