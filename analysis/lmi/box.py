"""Vertex LMIs for one box of true plants: an invariant ellipsoid, solved and re-checked exactly.

For the deviation loop of :mod:`slidecert.analysis.lmi.lure`,
x+ = A(θ) x + B_v v + B_ψ ψ(s), s = C_s(θ) x + D_sv v, |v| <= V̄, the ellipsoid
E = {x : x^T Q^{-1} x <= 1} is invariant and the origin exponentially stable (rate α
for v = 0) if, at every vertex θ of the box (Boyd et al. 1994, Sec. 6.1.3, invariant
ellipsoids with the S-procedure; Tarbouriech et al. 2011, Lemma 1.6, the generalized
sector condition ψ(s)(ψ(s) - G x - D_sv v) <= 0 on {|(C_s - G) x| <= Φ}),

.. math::

    \\begin{bmatrix} -αQ & 0 & Y^T & Q A^T \\\\ 0 & -(1-α) & V̄ D_{sv} & V̄ B_v^T \\\\
    Y & V̄ D_{sv} & -2S & S B_ψ^T \\\\ A Q & V̄ B_v & B_ψ S & -Q \\end{bmatrix} \\preceq 0,
    \\qquad
    \\begin{bmatrix} Q & (C_s Q - Y)^T \\\\ C_s Q - Y & Φ^2 \\end{bmatrix} \\succeq 0,

with Y = G Q and S = 1/τ > 0 (the congruence diag(Q, 1, S) of the S-procedure form; the
second LMI puts E inside the region where the sector condition holds).  Both are
affine in θ, so the vertices suffice (convexity).  The law (24) has no ψ: its rows and
the region LMI are dropped.  From x(0) = 0 (the run starts at rest, y_m(0) = 0) the
state stays in E, so |y - y_m| <= sqrt(Q_11) and |s| <= sqrt(c Q c^T) at every step.

A solution the solver calls optimal or almost optimal is rationalized and every LMI is
re-checked in exact rational arithmetic (LDL^T); only what passes is a certificate.
"""

from __future__ import annotations

import functools
import itertools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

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
from slidecert.analysis.lmi import budget
from slidecert.analysis.lmi.alpha_search import Stopped, certified_alpha
from slidecert.analysis.lmi.budget import Deadline
from slidecert.analysis.lmi.lure import LureLoop
from slidecert.analysis.lmi.sdp import Sdp
from slidecert.vocabulary.statuses import LmiStatus

__all__ = ["MARGIN", "U_DIRECTION", "BoxLmi", "solve_box", "state_scale", "u_row", "vertices"]

U_DIRECTION = True
"""Solve a second SDP per certified box, at the certified α with min Q_pp (the ũ(k-1)
direction) instead of min Q_11, re-checked exactly like the first: its sqrt(Q_pp) bounds
|u - u°| (:mod:`.exogenous`) far tighter than the |e|-optimal ellipsoid's (every certified
invariant ellipsoid holds the run; each bound is taken from the one that gives it)."""


def u_row(loop: LureLoop) -> list[Fraction]:
    """The row picking ũ(k-1) = x_p from the state of :meth:`LureLoop.matrices`."""
    return [Fraction(int(i == loop.p)) for i in range(loop.nx)]

MARGIN = 1e-7
"""Strictness asked of the float LMIs (relative), so that rounding keeps them feasible."""
_ALPHA_STEPS = 9
_RECHECKS = 3
_CANDIDATE = (LmiStatus.OPTIMAL, LmiStatus.OPTIMAL_INACCURATE)
"""Solver statuses whose solution is handed to the exact re-check.  The re-check decides,
not the status: Clarabel often stops at "almost solved" on these ill-scaled SDPs (Q's
entries span 1e4) with a solution that passes it, and the best bounds are among them."""
_V_BITS = 48
"""V̄ is rounded up to a dyadic of this many bits before the LMIs (it arrives with ~1000-bit
numerators from the interval reference bound; the rounded value is the one checked and
reported, within 2^-47 relative of the proved one)."""
_STRICTER = (10 * MARGIN, 100 * MARGIN, 1000 * MARGIN, 10000 * MARGIN)
"""Margins tried, in turn, at an α whose solution did not survive the exact re-check."""


@dataclass(frozen=True, slots=True, kw_only=True)
class BoxLmi:
    """Outcome of the vertex LMIs of one box."""

    solved: bool  # a candidate (optimal or almost optimal) solution was found
    rechecked: bool  # ... and it passed the exact rational re-check
    status: LmiStatus
    alpha: Fraction | None = None
    V_bar: Fraction | None = None
    tracking_error: Fraction | None = None  # rational upper bound of sqrt(Q_11)
    s_bound: Fraction | None = None  # rational upper bound of sqrt(c Q c^T)
    Q: Matrix | None = None
    u_tilde: Fraction | None = None  # bound of |ũ(k-1)| = |x_p|: the tighter of sqrt(Q_pp)
    # and that of a second certified ellipsoid at the same α with min Q_pp (U_DIRECTION)


def vertices(box: Sequence[tuple[Fraction, Fraction]]) -> list[list[Fraction]]:
    """The vertices of a box (degenerate intervals give one coordinate)."""
    choices = [(lo,) if lo == hi else (lo, hi) for lo, hi in box]
    return [list(v) for v in itertools.product(*choices)]


def _float(M: Sequence[Sequence[Fraction]]) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in M])


def state_scale(loop: LureLoop) -> list[Fraction]:
    """Diagonal D of x = D x' balancing the state: ũ ~ ỹ / b0 (a power of two, exact)."""
    s_u = Fraction(2) ** round(math.log2(1 / abs(float(loop.beta[0]))))
    return [Fraction(1) if i < loop.p else s_u for i in range(loop.nx)]


def _blocks(loop: LureLoop, theta: Sequence[Fraction], V_bar: Fraction):  # type: ignore[no-untyped-def]
    A, B_v, B_psi, C_s, D_sv = loop.matrices(theta)
    return A, [V_bar * b for b in B_v], B_psi, C_s, V_bar * D_sv


Engine = Literal["clarabel", "cvxpy"]
"""Which modelling path poses the float SDP: the direct Clarabel layer of
:mod:`slidecert.analysis.lmi.sdp` (the default), or cvxpy (the previous path, kept for the
benchmark and as the oracle of the tests)."""
AlphaSearch = Literal["golden", "grid"]
"""How α is searched: golden-section on log(1 - α) (the default, few solves), or the grid of
:data:`_ALPHA_STEPS` points (the previous path)."""


def _check_engine(engine: str, alpha_search: str) -> None:
    if engine not in ("clarabel", "cvxpy"):
        from slidecert.errors import SpecError

        raise SpecError("engine", f"engine={engine!r} is not one of 'clarabel', 'cvxpy'")
    if alpha_search not in ("golden", "grid"):
        from slidecert.errors import SpecError

        raise SpecError("alpha_search", f"alpha_search={alpha_search!r} is not one of "
                        "'golden', 'grid'")


@dataclass(frozen=True, slots=True)
class _Data:
    """The float vertex data of one box in the balanced coordinates x = T z."""

    A: list[np.ndarray]
    bv: list[np.ndarray]
    bp: list[np.ndarray]
    cs: list[np.ndarray]
    dsv: list[float]
    T: np.ndarray
    Phi2: float


def _data(loop: LureLoop, thetas: list[list[Fraction]], V_bar: Fraction, T: np.ndarray) -> _Data:
    nx = loop.nx
    Ti = np.linalg.inv(T)
    out: _Data = _Data([], [], [], [], [], T, float(loop.Phi) ** 2)
    for theta in thetas:
        A, B_v, B_psi, C_s, D_sv = _blocks(loop, theta, V_bar)
        out.A.append(Ti @ _float(A) @ T)
        out.bv.append((Ti @ np.array([float(b) for b in B_v])).reshape(nx, 1))
        out.bp.append((Ti @ np.array([float(b) for b in B_psi])).reshape(nx, 1))
        out.cs.append(np.array([float(c) for c in C_s]).reshape(1, nx) @ T)
        out.dsv.append(float(D_sv))
    return out


_ONE = np.ones((1, 1))


@functools.lru_cache(maxsize=8)
def _structure(nx: int, robust: bool, nverts: int) -> Sdp:
    """The SDP of :func:`_build` for a box shape (order, law, number of vertices): the same
    LMIs, posed once on :class:`~slidecert.analysis.lmi.sdp.Sdp`; the numbers are parameters."""
    pr = Sdp()
    Q = pr.symmetric("Q", nx)
    alpha = pr.parameter("alpha")
    margin = pr.parameter("margin")
    pr.lmi([nx], ">>", margin).add(0, 0, Q)
    if robust:
        Y = pr.matrix("Y", 1, nx)
        S = pr.scalar("S")
        pr.nonneg([(S, 1.0)], const_times=[(-1.0, margin)])  # S >= margin
        phi2 = pr.parameter("Phi2", (1, 1))
    for v in range(nverts):
        Az = pr.parameter(f"A{v}", (nx, nx))
        bv = pr.parameter(f"bv{v}", (nx, 1))
        if robust:
            bp = pr.parameter(f"bp{v}", (nx, 1))
            cs = pr.parameter(f"cs{v}", (1, nx))
            dsv = pr.parameter(f"dsv{v}", (1, 1))
            L = pr.lmi([nx, 1, 1, nx], "<<", margin)
            L.add(0, 0, Q, scale=-1, times=alpha)
            L.const(1, 1, _ONE, scale=-1).const(1, 1, _ONE, times=alpha)
            L.add(2, 0, Y).const(2, 1, dsv).add(2, 2, S, left=_ONE, scale=-2)
            L.add(3, 0, Q, left=Az).const(3, 1, bv).add(3, 2, S, left=bp).add(3, 3, Q, scale=-1)
            R = pr.lmi([nx, 1], ">>", margin)
            R.add(0, 0, Q).add(1, 0, Q, left=cs).add(1, 0, Y, scale=-1).const(1, 1, phi2)
        else:
            L = pr.lmi([nx, 1, nx], "<<", margin)
            L.add(0, 0, Q, scale=-1, times=alpha)
            L.const(1, 1, _ONE, scale=-1).const(1, 1, _ONE, times=alpha)
            L.add(2, 0, Q, left=Az).const(2, 1, bv).add(2, 2, Q, scale=-1)
    pr.minimize([(Q, pr.parameter("t0", (nx,)))])
    return pr


@dataclass(frozen=True, slots=True)
class _Built:
    """A box's SDP: the structure, its vertex data, and (cvxpy engine) the cvxpy problem."""

    engine: str
    robust: bool
    data: _Data
    values: dict[str, np.ndarray]
    margin: float
    cvx: tuple | None = None  # type: ignore[type-arg]


def _build(loop: LureLoop, thetas: list[list[Fraction]], V_bar: Fraction,
           T: np.ndarray, margin: float = MARGIN, engine: Engine = "clarabel") -> _Built:
    """The float SDP (coordinates x = T z) with α a parameter; min Q_11."""
    data = _data(loop, thetas, V_bar, T)
    robust = loop.has_dead_zone
    if engine == "cvxpy":
        return _Built(engine, robust, data, {}, margin, _build_cvxpy(loop, data, margin))
    values: dict[str, np.ndarray] = {"margin": np.array(margin), "t0": T[0, :],
                                     "Phi2": np.array([[data.Phi2]])}
    for v in range(len(thetas)):
        values[f"A{v}"], values[f"bv{v}"] = data.A[v], data.bv[v]
        values[f"bp{v}"], values[f"cs{v}"] = data.bp[v], data.cs[v]
        values[f"dsv{v}"] = np.array([[data.dsv[v]]])
    return _Built(engine, robust, data, values, margin)


def _build_cvxpy(loop: LureLoop, data: _Data, margin: float):  # type: ignore[no-untyped-def]
    """The previous path: the same SDP in cvxpy (α a cvxpy Parameter)."""
    import cvxpy as cp

    nx = loop.nx
    robust = loop.has_dead_zone
    alpha = cp.Parameter(nonneg=True)
    Qz = cp.Variable((nx, nx), symmetric=True)
    cons = [Qz >> margin * np.eye(nx)]
    Y = cp.Variable((1, nx)) if robust else None
    S = cp.Variable() if robust else None
    eps = margin
    one_minus = cp.reshape(alpha - 1, (1, 1), order="F")
    for Az, bv, bp, csz, dsv in zip(data.A, data.bv, data.bp, data.cs, data.dsv, strict=True):
        AQ = Az @ Qz
        if robust:
            assert Y is not None
            assert S is not None
            M = cp.bmat([
                [-alpha * Qz, np.zeros((nx, 1)), Y.T, AQ.T],
                [np.zeros((1, nx)), one_minus, np.array([[dsv]]), bv.T],
                [Y, np.array([[dsv]]), cp.reshape(-2 * S, (1, 1), order="F"), S * bp.T],
                [AQ, bv, S * bp, -Qz],
            ])
            cons.append((M + M.T) / 2 << -eps * np.eye(2 * nx + 2))
            R = cp.bmat([[Qz, (csz @ Qz - Y).T],
                         [csz @ Qz - Y, np.array([[data.Phi2]])]])
            cons.append((R + R.T) / 2 >> eps * np.eye(nx + 1))
        else:
            M = cp.bmat([
                [-alpha * Qz, np.zeros((nx, 1)), AQ.T],
                [np.zeros((1, nx)), one_minus, bv.T],
                [AQ, bv, -Qz],
            ])
            cons.append((M + M.T) / 2 << -eps * np.eye(2 * nx + 1))
    if robust:
        assert S is not None
        cons.append(S >= eps)
    t0 = data.T[0, :]
    prob = cp.Problem(cp.Minimize(t0 @ Qz @ t0), cons)
    return prob, alpha, Qz, Y, S


def _solve(built: _Built, alpha_value: float, deadline: Deadline | None = None):  # type: ignore[no-untyped-def]
    """Solve the built SDP for one α; an optimal or almost optimal status gives a candidate.
    The solver gets the time left before ``deadline`` (it then stops: "user_limit")."""
    T = built.data.T
    if built.engine == "cvxpy":
        return _solve_cvxpy(built, alpha_value, deadline)
    pr = _structure(len(T), built.robust, len(built.data.A))
    sol = pr.solve({**built.values, "alpha": np.array(alpha_value)}, deadline=deadline)
    if sol.status not in _CANDIDATE or sol.values is None:
        return sol.status, None, None, None
    Qx = T @ sol["Q"] @ T.T
    Yx = sol["Y"] @ T.T if built.robust else None
    Sv = float(sol["S"]) if built.robust else None
    return sol.status, Qx, Yx, Sv


def _solve_cvxpy(built: _Built, alpha_value: float, deadline: Deadline | None = None):  # type: ignore[no-untyped-def]
    import cvxpy as cp

    assert built.cvx is not None
    prob, alpha, Qz, Y, S = built.cvx
    T = built.data.T
    alpha.value = alpha_value
    try:
        with warnings.catch_warnings():  # "inaccurate" is a status, judged below
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, **budget.solver_options(deadline))
    except cp.error.SolverError:
        return LmiStatus.SOLVER_ERROR, None, None, None
    status = LmiStatus.of_solver(prob.status)
    if status not in _CANDIDATE or Qz.value is None:
        return status, None, None, None
    Qx = T @ Qz.value @ T.T
    Yx = (Y.value @ T.T) if Y is not None and Y.value is not None else None
    Sv = float(S.value) if S is not None and S.value is not None else None
    return status, Qx, Yx, Sv


def _exact_check(loop: LureLoop, thetas: list[list[Fraction]], V_bar: Fraction,
                 alpha: Fraction, Q: Matrix, Y: list[Fraction] | None,
                 S: Fraction | None) -> bool:
    """Every vertex LMI, exactly: Q ≻ 0, S > 0, -L(θ) ⪰ 0, R(θ) ⪰ 0, built and decided in
    FLINT (``fmpq_mat``; LDL^T signs from its fraction-free LU).  The same matrices as
    :func:`_exact_check_fraction`, the oracle of the tests."""
    nx = loop.nx
    Qm = fmpq_matrix(Q)
    if not is_positive_definite_fmpq(Qm):
        return False
    robust = loop.has_dead_zone
    if robust and (S is None or Y is None or S <= 0):
        return False
    a = fmpq(alpha.numerator, alpha.denominator)
    q = [[Qm[i, j] for j in range(nx)] for i in range(nx)]
    zero = fmpq(0)
    Sq = fmpq(S.numerator, S.denominator) if S is not None else zero
    Yq = [fmpq(y.numerator, y.denominator) for y in Y] if Y is not None else []
    phi2 = fmpq(loop.Phi.numerator, loop.Phi.denominator) ** 2
    for theta in thetas:
        A, B_v, B_psi, C_s, D_sv = _blocks(loop, theta, V_bar)
        AQm = fmpq_matrix(A) * Qm
        aq = [[AQm[i, j] for j in range(nx)] for i in range(nx)]
        bv = [fmpq(b.numerator, b.denominator) for b in B_v]
        size = 2 * nx + (2 if robust else 1)
        o = nx + (2 if robust else 1)
        N = [[zero] * size for _ in range(size)]  # N = -L
        for i in range(nx):
            Ni, No = N[i], N[o + i]
            for j in range(nx):
                Ni[j] = a * q[i][j]
                No[o + j] = q[i][j]
                No[j] = -aq[i][j]
                N[j][o + i] = -aq[i][j]
        N[nx][nx] = 1 - a
        for i in range(nx):
            N[o + i][nx] = N[nx][o + i] = -bv[i]
        if robust:
            w = nx + 1
            bp = [fmpq(b.numerator, b.denominator) for b in B_psi]
            dsv = fmpq(D_sv.numerator, D_sv.denominator)
            for i in range(nx):
                N[w][i] = N[i][w] = -Yq[i]
                N[o + i][w] = N[w][o + i] = -Sq * bp[i]
            N[w][nx] = N[nx][w] = -dsv
            N[w][w] = 2 * Sq
            if not is_positive_semidefinite_fmpq(fmpq_matrix(N)):
                return False
            CQ = fmpq_matrix([C_s]) * Qm
            row = [CQ[0, j] - Yq[j] for j in range(nx)]
            R = [q[i] + [row[i]] for i in range(nx)] + [row + [phi2]]
            if not is_positive_semidefinite_fmpq(fmpq_matrix(R)):
                return False
        elif not is_positive_semidefinite_fmpq(fmpq_matrix(N)):
            return False
    return True


def _exact_check_fraction(loop: LureLoop, thetas: list[list[Fraction]], V_bar: Fraction,
                          alpha: Fraction, Q: Matrix, Y: list[Fraction] | None,
                          S: Fraction | None) -> bool:
    """Every vertex LMI, exactly, in :class:`fractions.Fraction` (the previous re-check, kept
    as the oracle of :func:`_exact_check`)."""
    nx = loop.nx
    if not is_positive_definite(Q, backend="fraction"):
        return False
    robust = loop.has_dead_zone
    if robust and (S is None or Y is None or S <= 0):
        return False
    zero = Fraction(0)
    for theta in thetas:
        A, B_v, B_psi, C_s, D_sv = _blocks(loop, theta, V_bar)
        AQ = [[sum((A[i][t] * Q[t][j] for t in range(nx)), zero) for j in range(nx)]
              for i in range(nx)]
        size = 2 * nx + (2 if robust else 1)
        N = [[zero] * size for _ in range(size)]  # N = -L
        o = nx + (2 if robust else 1)  # offset of the last block
        for i in range(nx):
            for j in range(nx):
                N[i][j] = alpha * Q[i][j]
                N[o + i][o + j] = Q[i][j]
                N[o + i][j] = -AQ[i][j]
                N[j][o + i] = -AQ[i][j]
        N[nx][nx] = 1 - alpha
        for i in range(nx):
            N[o + i][nx] = N[nx][o + i] = -B_v[i]
        if robust:
            assert Y is not None
            assert S is not None
            w = nx + 1
            for i in range(nx):
                N[w][i] = N[i][w] = -Y[i]
                N[o + i][w] = N[w][o + i] = -S * B_psi[i]
            N[w][nx] = N[nx][w] = -D_sv
            N[w][w] = 2 * S
            if not is_positive_semidefinite(N, backend="fraction"):
                return False
            row = [sum((C_s[t] * Q[t][j] for t in range(nx)), zero) - Y[j] for j in range(nx)]
            R = [list(Q[i]) + [row[i]] for i in range(nx)] + [row + [loop.Phi ** 2]]
            if not is_positive_semidefinite(R, backend="fraction"):
                return False
        elif not is_positive_semidefinite(N, backend="fraction"):
            return False
    return True


def solve_box(loop: LureLoop, box: Sequence[tuple[Fraction, Fraction]], V_bar: Fraction,
              rho_max: float, *, thetas: list[list[Fraction]] | None = None,
              deadline: Deadline | None = None, engine: Engine = "clarabel",
              alpha_search: AlphaSearch = "golden") -> BoxLmi:
    """Search α in (ρ_max², 1), solve the vertex SDP, rationalize and re-check exactly.

    ``rho_max`` is the largest spectral radius of A(θ) over the vertices (floats); the
    S-procedure needs α > ρ(A(θ))² at every vertex.  ``thetas``: the vertices of a
    polytope containing the members, used instead of the box's (e.g. with a_n eliminated
    for plants with an integrator, :func:`slidecert.analysis.lmi.reaching.integrator_vertices`).
    ``deadline``: checked before every solve and exact re-check; once it has passed the
    box is left undecided with status :data:`slidecert.analysis.lmi.budget.STATUS`.
    """
    _check_engine(engine, alpha_search)
    V_bar = round_up_dyadic(V_bar, _V_BITS)  # a larger V̄ is still a bound: the one checked
    exact_vertices = vertices(box) if thetas is None else thetas
    width = max((float(hi - lo) for lo, hi in box), default=0.0)
    centre = [sum(c, Fraction(0)) / len(exact_vertices) for c in zip(*exact_vertices, strict=True)]
    float_vertices = exact_vertices if width > 1e-20 else [centre]
    if rho_max >= 1:
        return BoxLmi(solved=False, rechecked=False, status=LmiStatus.UNSTABLE_VERTEX)
    scale = np.array([float(x) for x in state_scale(loop)])
    lo = rho_max ** 2
    built_at: dict[float, object] = {}

    def built(margin: float):  # type: ignore[no-untyped-def]
        if margin not in built_at:
            built_at[margin] = _build(loop, float_vertices, V_bar, np.diag(scale), margin, engine)
        return built_at[margin]

    def exact(alpha_f: float, Qx, Yx, Sv) -> tuple[Fraction, Matrix] | None:  # type: ignore[no-untyped-def]
        alpha_r = Fraction(alpha_f)
        Q = [[Fraction(float(x)) for x in row] for row in (Qx + Qx.T) / 2]
        Y = [Fraction(float(x)) for x in np.ravel(Yx)] if Yx is not None else None
        S = Fraction(Sv) if Sv is not None else None
        return (alpha_r, Q) if _exact_check(loop, exact_vertices, V_bar, alpha_r, Q, Y, S) else None

    stopped = BoxLmi(solved=False, rechecked=False, status=budget.STATUS, V_bar=V_bar)

    def solve_at(alpha: float, margin: float):  # type: ignore[no-untyped-def]
        st, Qx, Yx, Sv = _solve(built(margin), alpha, deadline)
        return st, ((Qx, Yx, Sv) if st in _CANDIDATE and Qx is not None else None)

    try:
        found, status = certified_alpha(
            solve_at, lambda sol: float(sol[0][0, 0]),
            lambda alpha, sol: exact(alpha, *sol), rho2=lo, margin=MARGIN,
            stricter=_STRICTER, rechecks=_RECHECKS, method=alpha_search, deadline=deadline)
    except Stopped:
        return stopped
    if found is None:
        if budget.expired(deadline):  # the solver stopped at the deadline ("user_limit")
            return stopped
        return BoxLmi(solved=status is LmiStatus.RECHECK_FAILED, rechecked=False, status=status,
                      V_bar=V_bar)
    alpha_r, Q = found
    e = loop.c_error()
    c = loop.c_s_past()
    q_e = quad_form(Q, e)
    q_s = quad_form(Q, c)
    u_t = sqrt_upper(quad_form(Q, u_row(loop)))
    if U_DIRECTION and not budget.expired(deadline):
        Tm = np.diag(scale)
        r = np.array([float(x) for x in u_row(loop)])
        for margin in (MARGIN, *_STRICTER[:2]):
            b = built(margin)
            assert isinstance(b, _Built)
            if b.engine != "clarabel" or budget.expired(deadline):
                break
            b2 = _Built(b.engine, b.robust, b.data, {**b.values, "t0": Tm.T @ r}, b.margin, b.cvx)
            st, Qx, Yx, Sv = _solve(b2, float(alpha_r), deadline)
            if st not in _CANDIDATE or Qx is None:
                continue
            got = exact(float(alpha_r), Qx, Yx, Sv)
            if got is not None:
                u_t = min(u_t, sqrt_upper(quad_form(got[1], u_row(loop))))
                break
    return BoxLmi(solved=True, rechecked=True, status=LmiStatus.OPTIMAL, alpha=alpha_r, V_bar=V_bar,
                  tracking_error=sqrt_upper(q_e), s_bound=sqrt_upper(q_s), Q=Q, u_tilde=u_t)
