"""The known drive: a bound on the run's |y - y_m| and |s| from the reference's own signal.

The invariant ellipsoid of :mod:`slidecert.analysis.lmi.box` treats the reference input
v(k; θ) of the deviation loop as any signal with |v| <= V̄, and bounds the state by an
ellipsoid that also holds every time-varying θ: on plants whose v is a slow, smooth
signal (a servo tracking a profile) that bound is 10-40x the ℓ1 gain times V̄, which is
itself ~ the simulated peak.  This module uses what is known instead.

*Structure* (checked exactly by :func:`channel_of`).  In the loop of
:mod:`slidecert.analysis.lmi.lure`, θ enters only through ỹ(k) = h_y(θ) x - v, so with a
centre θ_c, A_c = A(θ_c) and b = -B_v,

.. math:: A(θ) = A_c + b\\, Δh(θ)^T, \\qquad B_v = -b, \\qquad
          x^+ = A_c x + b\\,(Δh(θ)^T x - v(k; θ)),

Δh(θ) = Σ_i (θ_i - θ_{c,i}) Δh_i (Δh_i = h_y(θ_c + e_i) - h_y(θ_c), a signed unit row), and
v(k; θ) = r_0(k) + Σ_i (θ_i - θ°_i) X_i(k) (θ° the nominal plant, X_i the lagged y_m or
-u°, :mod:`slidecert.analysis.lmi.reference_bound`).  The law (28) is this loop while
|s| <= Φ (ψ = 0).

*Split.*  x = x_1 + x_2 from rest, with x_1^+ = A_c x_1 - b v(k; θ) (the centre loop
driven by the member's own v: affine in θ, x_1 = -(z_0 + Σ_i (θ_i - θ°_i) z_i), z_i the
centre loop's response to X_i, computed once) and x_2^+ = A_c x_2 + b ω,
ω = Δh(θ)^T (x_1 + x_2).  With Ω_1 >= sup_k sup_θ |Δh(θ)^T x_1(k; θ)| (θ = Σ_v λ_v θ_v
over the polytope's vertices: the max over pairs (v, w) of |Δh(θ_v)^T x_1(k; θ_w)|; above
:data:`PAIR_LIMIT` vertices, Σ_i r_i max_w |Δh_i x_1(k; θ_w)| with r_i >= |θ_i - θ_{c,i}|
over the box), N_r = Σ_{t>=0} |r A_c^t b| (the ℓ1 norm of a row r of the centre loop's
response to b) and γ = max_v N_{Δh(θ_v)} (|Δh(θ)^T x_2| is convex in θ): by induction on
k, Ω(k) = max_{m<=k} |ω(m)| <= Ω_1 + γ Ω(k-1), so if γ < 1, |ω| <= Ω_1 / (1 - γ) at
every step, and for every row r (r = e_0: ỹ(k-1); r = D1: s(k-1))

.. math:: |r\\, x(k)| <= \\sup_θ |r\\, x_1(k; θ)| + N_r\\, Ω_1 / (1 - γ).

(Sound for time-varying θ in the box too; the first term is exact up to rounding, the
second is second order in the box's width.)  When γ >= :data:`GAMMA_ELLIPSOID` the
remainder x_2^+ = A(θ) x_2 + b ω_1 (A_c + b Δh^T = A(θ)), |ω_1| <= Ω_1, is also bounded by
the invariant ellipsoid of :func:`slidecert.analysis.lmi.box.solve_box` with V̄ = Ω_1 (the
loop of the LMIs has B_v = -b: the same LMIs, re-checked exactly, without the sector rows),
and the smaller bound is kept: the ellipsoid's looseness then multiplies a second-order
Ω_1 instead of V̄.  For (28): if the |s| bound is <= Φ, then by
induction ψ(s(k)) = 0 at every step (the loop up to k is the linear one, whose s(k) obeys
the bound), so the bounds hold for (28) as well; otherwise no certificate.

*Rigour.*  The responses z_i and the ℓ1 sums are computed in floats.  A Lyapunov matrix
P ≻ 0 with α P - A_c^T P A_c ⪰ 0 (α < 1), rationalized and checked exactly in FLINT, bounds
the error: a recursion ẑ(k+1) = fl(Â ẑ + b̂ X̂) has local error
|ρ(k)| <= τ (|Â| |ẑ(k)| + |b̂| |X̂(k)|) + (1 + τ) |b̂| R_X(k) componentwise (τ = 1e-11 covers the
entries' rounding u and a dot product's γ_{n+1} <= 2 (n + 1) u, Higham Thm. 3.1; R_X the
enclosure's radius of X), so ||z - ẑ||_P <= max_k ||ρ(k)||_P / (1 - √α) and
|r (z - ẑ)| <= sqrt(r P^{-1} r) times that (||ρ||_P <= sqrt(tr P · n) ||ρ||_∞).  The tail of an
ℓ1 sum past M terms is <= sqrt(r P^{-1} r) ||A_c^M b||_P / (1 - √α).  Float sums of
nonnegative terms (at most 10^6) are within 1e-9 relative, and every float-derived bound
is multiplied by :data:`SLACK` before it becomes a rational; the rest is exact rationals.

References
----------
C. A. Desoer, M. Vidyasagar, *Feedback Systems: Input-Output Properties*, 1975, Ch. III
(small gain in ℓ∞).  N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2002.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from flint import fmpq, fmpq_mat

from slidecert.analysis.exact.linalg import (
    Matrix,
    fmpq_matrix,
    is_positive_definite_fmpq,
    is_positive_semidefinite_fmpq,
    sqrt_upper,
)
from slidecert.analysis.lmi.box import solve_box, state_scale, u_row
from slidecert.analysis.lmi.budget import Deadline
from slidecert.analysis.lmi.lure import LureLoop
from slidecert.analysis.lmi.reference_bound import ReferenceEnclosure

__all__ = ["SLACK", "DriveResult", "channel_of", "drive_bound", "lyapunov_certificate"]

SLACK = 1 + Fraction(1, 10**9)
"""Factor on every float-derived nonnegative bound (covers the float evaluation of sums of
at most 10^6 nonnegative terms, relative error <= 2.3e-10)."""
TAU = 1e-11
"""Relative local rounding error allowed per float step (>= u + γ_{n+1} for n <= 10^4)."""
TAIL = 1e-12
"""The ℓ1 sums run until α^{M/2} <= TAIL (at most :data:`MAX_TERMS` terms)."""
MAX_TERMS = 200_000
PAIR_LIMIT = 64
"""Up to this many vertices Ω_1 is the max over vertex pairs (keeps the correlation of θ);
above it, the box's radii times the per-coordinate sups (memory N V^2)."""
GAMMA_ELLIPSOID = Fraction(1, 2)
"""From this γ up, the remainder is also bounded by the vertex LMIs' ellipsoid (one SDP) and
the smaller bound is kept: near γ = 1 the small gain's 1/(1 - γ) is the looser."""


@dataclass(frozen=True, slots=True, kw_only=True)
class DriveResult:
    """Outcome of the known-drive bound of one box."""

    rechecked: bool  # a certificate: P passed the exact check, γ < 1 (and |s| <= Φ for (28))
    reason: str  # why not, in words ("" when rechecked)
    tracking_error: Fraction | None = None
    s_bound: Fraction | None = None
    gamma: Fraction | None = None
    omega: Fraction | None = None  # Ω_1
    first_order_error: Fraction | None = None  # sup_k sup_θ |ỹ of x_1|: the exact part
    alpha: Fraction | None = None
    remainder: str = ""  # which bound of x_2 gave the |e| bound: "small gain" or "ellipsoid"
    u_tilde: Fraction | None = None  # sup |u - u°|: first term + the remainder's (small gain or ellipsoid)


def channel_of(loop: LureLoop, theta_c: Sequence[Fraction]) -> tuple[Matrix, list[Fraction],
                                                                      list[list[Fraction]]]:
    """(A_c, b, [Δh_i]) with A(θ) = A_c + b Δh(θ)^T and B_v = -b, checked exactly at every
    coordinate (A is affine in θ); ValueError if the loop does not have this structure."""
    A_c, B_v, _, _, _ = loop.matrices(theta_c)
    b = [-x for x in B_v]
    rows = []
    nx = loop.nx
    for i in range(len(theta_c)):
        t = list(theta_c)
        t[i] += 1
        A1, Bv1, _, _, _ = loop.matrices(t)
        if Bv1 != B_v:
            raise ValueError("B_v depends on θ")
        dA = [[A1[r][c] - A_c[r][c] for c in range(nx)] for r in range(nx)]
        piv = next((r for r in range(nx) if b[r]), None)
        if piv is None:
            raise ValueError("b = 0")
        dh = [dA[piv][c] / b[piv] for c in range(nx)]
        if any(dA[r][c] != b[r] * dh[c] for r in range(nx) for c in range(nx)):
            raise ValueError(f"coordinate {i} does not enter A through b Δh^T")
        rows.append(dh)
    return A_c, b, rows


def _q(x: Fraction) -> fmpq:
    return fmpq(x.numerator, x.denominator)


def lyapunov_certificate(A: Matrix, scale: Sequence[Fraction]) -> tuple[Fraction, Matrix, fmpq_mat] | None:
    """(α, P, P^{-1}) with P ≻ 0 and α P - A^T P A ⪰ 0, α < 1, checked exactly; None if the
    float search fails (A not Schur, or the re-check rejects every try)."""
    n = len(A)
    D = np.diag([float(s) for s in scale])
    Af = np.array([[float(x) for x in row] for row in A])
    As = np.linalg.inv(D) @ Af @ D  # balanced: x = D x'
    rho = float(np.max(np.abs(np.linalg.eigvals(As)))) if n else 0.0
    if not rho < 1:
        return None
    from scipy.linalg import solve_discrete_lyapunov

    Aq = fmpq_matrix(A)
    for share in (0.5, 0.25, 0.75, 0.1):
        sa = rho + share * (1 - rho)  # √α
        alpha = Fraction(sa * sa).limit_denominator(10**12)
        if not alpha < 1:
            continue
        try:  # A'^T P' A' / α - P' = -I  =>  α P' - A'^T P' A' = α I
            Ps = solve_discrete_lyapunov((As / math.sqrt(float(alpha))).T, np.eye(n))
        except (np.linalg.LinAlgError, ValueError):
            continue
        Ps = (Ps + Ps.T) / 2
        if not np.all(np.isfinite(Ps)):
            continue
        Ps /= float(np.max(np.abs(Ps)))
        # P = D^-T P' D^-1 (D diagonal, powers of two: exact)
        P = [[Fraction(float(Ps[i, j])) / (scale[i] * scale[j]) for j in range(n)]
             for i in range(n)]
        Pm = fmpq_matrix(P)
        if not is_positive_definite_fmpq(Pm):
            continue
        M = Pm * _q(alpha) - Aq.transpose() * Pm * Aq
        if is_positive_semidefinite_fmpq(M):
            return alpha, P, Pm.inv()
    return None


def _pnorm_row(Pinv: fmpq_mat, r: Sequence[Fraction]) -> Fraction:
    """sqrt(r P^{-1} r^T), rounded up: |r x| <= this times ||x||_P."""
    rv = fmpq_mat(1, len(r), [_q(x) for x in r])
    val = (rv * Pinv * rv.transpose())[0, 0]
    return sqrt_upper(Fraction(int(val.p), int(val.q)))


def _up(x: float) -> Fraction:
    """A rational >= a nonnegative float-derived bound (times :data:`SLACK`)."""
    if not math.isfinite(x):
        raise OverflowError("a float bound is not finite")
    return Fraction(max(x, 0.0)) * SLACK


def _responses(Af: np.ndarray, bf: np.ndarray, X_mid: np.ndarray, X_rad: np.ndarray,
               ) -> tuple[np.ndarray, np.ndarray]:
    """ẑ(k) (k = 0..N, ẑ(0) = 0) of z(k+1) = A z(k) + b X(k) for every column of X
    ((N, m) arrays), and the local error bounds |ρ(k)|_∞ per column, (m,) max over k."""
    N, m = X_mid.shape
    n = len(Af)
    Z = np.zeros((N + 1, n, m))
    rho = np.zeros(m)
    absA, absb = np.abs(Af), np.abs(bf)
    z = np.zeros((n, m))
    for k in range(N):
        nz = Af @ z + np.outer(bf, X_mid[k])
        loc = TAU * (absA @ np.abs(z) + np.outer(absb, np.abs(X_mid[k]))) \
            + (1 + TAU) * np.outer(absb, X_rad[k])
        rho = np.maximum(rho, np.max(loc, axis=0))
        z = nz
        Z[k + 1] = z
    return Z, rho


def _l1(Af: np.ndarray, bf: np.ndarray, rows: np.ndarray, sqrt_alpha: float,
        ) -> tuple[np.ndarray, float, np.ndarray]:
    """Float Σ_{t<M} |r ĥ(t)| (plus its rounding) per row, the max local error |ρ|_∞ of
    ĥ(t) = Â^t b̂, and ĥ(M)."""
    M = MAX_TERMS if sqrt_alpha >= 1 else min(MAX_TERMS, max(1, math.ceil(
        math.log(TAIL) / math.log(sqrt_alpha))))
    h = bf.copy()
    acc = np.zeros(len(rows))
    rho = float(np.max(np.abs(bf))) * TAU  # b̂ = fl(b)
    absA, absR = np.abs(Af), np.abs(rows)
    for _ in range(M):
        acc += np.abs(rows @ h) + TAU * (absR @ np.abs(h))  # the row's dot product's error
        rho = max(rho, float(np.max(TAU * (absA @ np.abs(h)))))
        h = Af @ h
    return acc, rho, h


def _remainder_ellipsoid(loop: LureLoop, thetas: Sequence[Sequence[Fraction]],
                         box: Sequence[tuple[Fraction, Fraction]], omega: Fraction,
                         deadline: Deadline | None,
                         ) -> tuple[Fraction, Fraction, Fraction | None] | None:
    """(|e|, |s|, |ũ|) bounds of x_2 from the invariant ellipsoid of :func:`.box.solve_box`
    for x_2^+ = A(θ) x_2 + b ω_1, |ω_1| <= Ω_1 (B_v = -b: the loop of the LMIs with V̄ = Ω_1;
    ψ = 0, also for (28), whose bounds are then checked against Φ), re-checked exactly;
    |ũ| = |e_p x_2| <= the ellipsoid's sqrt(Q_pp) (or its second, ũ-direction ellipsoid's)."""
    lin = _LinearLoop(**{f.name: getattr(loop, f.name) for f in dataclasses.fields(loop)})
    th = [list(t) for t in thetas]
    rho = max(float(np.max(np.abs(np.linalg.eigvals(
        np.array([[float(x) for x in row] for row in lin.matrices(t)[0]]))))) for t in th)
    if rho >= 1:
        return None
    res = solve_box(lin, box, max(omega, Fraction(1, 10**30)), rho, thetas=th, deadline=deadline)
    if not res.rechecked or res.tracking_error is None or res.s_bound is None:
        return None
    return res.tracking_error, res.s_bound, res.u_tilde


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class _LinearLoop(LureLoop):
    """The loop with ψ = 0 (its matrices are the law's, (28)'s λ included): no sector rows."""

    @property
    def has_dead_zone(self) -> bool:
        return False


def drive_bound(loop: LureLoop, enc: ReferenceEnclosure, thetas: Sequence[Sequence[Fraction]],
                box: Sequence[tuple[Fraction, Fraction]], *, ellipsoid: bool = True,
                v_floor: Fraction = Fraction(0),
                deadline: Deadline | None = None) -> DriveResult:
    """The known-drive bounds of the module's docstring for the members in the convex hull
    of ``thetas`` (exact vertices) that also lie in ``box`` (θ = (a_1..a_na, c_1..c_L)).

    ``ellipsoid``: when the small gain fails (γ >= 1), the remainder x_2 is bounded by the
    vertex LMIs' invariant ellipsoid instead (:func:`.box.solve_box` with V̄ = Ω_1, one
    SDP, re-checked exactly); ``False``: the small gain alone (no SDP).  ``v_floor``: a
    further input of the loop, |v_f(k)| <= v_floor, any signal (a larger bound is still a
    bound; the certificate passes a floor so that a nominal plant's bound, exactly ~0, stays
    above a float simulation's rounding)."""
    na, dim, nx = loop.na, len(box), loop.nx
    if enc.N == 0:
        return DriveResult(rechecked=False, reason="an empty run")
    centre = [sum((Fraction(t[i]) for t in thetas), Fraction(0)) / len(thetas) for i in range(dim)]
    try:
        A_c, b, dh = channel_of(loop, centre)
    except ValueError as exc:
        return DriveResult(rechecked=False, reason=str(exc))
    lyap = lyapunov_certificate(A_c, state_scale(loop))
    if lyap is None:
        return DriveResult(rechecked=False, reason="no Lyapunov certificate of the centre loop")
    alpha, P, Pinv = lyap
    sa_lo = sqrt_upper(alpha)  # √α <= this
    if not sa_lo < 1:
        return DriveResult(rechecked=False, reason="α too close to 1")
    decay = 1 / (1 - sa_lo)  # >= 1/(1 - √α)
    trP = sum((P[i][i] for i in range(nx)), Fraction(0))
    to_P = sqrt_upper(trP * nx)  # ||x||_P <= to_P ||x||_∞
    # the drive: X_0 = r_0 (coefficient 1), X_i = y(k-i) / -u°(k-j)
    N = enc.N
    L = dim - na
    a0 = list(enc.a0) + [Fraction(0)] * max(na - len(enc.a0), 0)
    c0 = list(enc.c0) + [Fraction(0)] * max(L - len(enc.c0), 0)
    if len(enc.a0) > na or len(enc.c0) > L:
        return DriveResult(rechecked=False, reason="the nominal plant has more coefficients")
    nominal = a0[:na] + c0[:L]
    Xm = np.zeros((N, dim + 1))
    Xr = np.zeros((N, dim + 1))
    Xm[:, 0], Xr[:, 0] = enc.r0_mid[:N], enc.r0_rad[:N]
    for i in range(1, na + 1):
        Xm[i:, i] = enc.y[:N - i]
    for j in range(1, L + 1):
        Xm[j:, na + j] = -enc.u_mid[:N - j]
        Xr[j:, na + j] = enc.u_rad[:N - j]
    Af = np.array([[float(x) for x in row] for row in A_c])
    bf = np.array([float(x) for x in b])
    Z, rho_z = _responses(Af, bf, Xm, Xr)  # Z[k] = ẑ(k), k = 0..N
    E_z = [float(_up(float(r)) * to_P * decay) for r in rho_z]  # ||z_i - ẑ_i||_P <= E_z[i]
    # the rows: e_0 (ỹ(k-1)), c_s (s(k-1)), Δh_i
    rows = [loop.c_error(), loop.c_s_past(), u_row(loop)] + dh  # ỹ(k-1), s(k-1), ũ(k-1)
    rows_f = np.array([[float(x) for x in r] for r in rows])
    pr = [float(_pnorm_row(Pinv, r)) for r in rows]
    W = np.einsum("rn,knm->krm", rows_f, Z[1:])  # r ẑ_i(k), k = 1..N: (N, rows, dim+1)
    Wabs = np.einsum("rn,knm->krm", np.abs(rows_f), np.abs(Z[1:]))
    verts = np.array([[float(Fraction(t[i]) - nominal[i]) for i in range(dim)] for t in thetas])
    verts_err = np.array([[abs(float(Fraction(float(Fraction(t[i]) - nominal[i]))
                                     - (Fraction(t[i]) - nominal[i]))) for i in range(dim)]
                          for t in thetas])
    coef = np.concatenate([np.ones((len(thetas), 1)), verts], axis=1)  # (V, dim+1)
    cerr = np.concatenate([np.zeros((len(thetas), 1)), verts_err], axis=1)
    # value(k, r, v) = -Σ_i coef[v, i] W[k, r, i]; error: float, ẑ's, coefficients' rounding
    sval = np.einsum("kri,vi->krv", W, coef)
    err = TAU * (np.einsum("kri,vi->krv", np.abs(W) + Wabs, np.abs(coef))) \
        + np.einsum("kri,vi->krv", np.abs(W), cerr) \
        + np.outer(pr, np.abs(coef) @ np.array(E_z)).reshape(1, len(rows), len(thetas))
    F = np.max(np.abs(sval) + err, axis=2)  # (N, rows): sup over the polytope of |r x_1(k)|
    # Ω_1: θ = Σ λ_v θ_v, so ω_1 = Σ_{v,w} λ_v λ_w (θ_v - θ_c)^T [Δh_i x_1(k; θ_w)]_i, and
    # |ω_1(k)| <= max_{v,w} |Σ_i δ_{v,i} Δh_i x_1(k; θ_w)| (+ its errors)
    delta = [[Fraction(t[i]) - centre[i] for i in range(dim)] for t in thetas]
    dl = np.array([[float(x) for x in row] for row in delta]) if dim else np.zeros((len(thetas), 0))
    dl_abs = np.abs(dl) * (1 + 1e-15)
    om = 0.0
    if len(thetas) > PAIR_LIMIT:  # |ω_1(k)| <= Σ_i r_i sup_θ |Δh_i x_1(k; θ)|, r_i from the box
        r_box = [max(abs(hi - c), abs(c - lo)) for (lo, hi), c in zip(box, centre, strict=True)]
        rb = np.array([float(r) for r in r_box]) * (1 + 1e-15)
        om = float(np.max(F[:, 3:] @ rb)) if dim else 0.0
    for k0 in range(0, N if len(thetas) <= PAIR_LIMIT else 0, 256):
        sv = sval[k0:k0 + 256, 3:, :]  # (k, i, w)
        er = err[k0:k0 + 256, 3:, :]
        pair = np.abs(np.einsum("vi,kiw->kvw", dl, sv)) * (1 + TAU) \
            + np.einsum("vi,kiw->kvw", dl_abs, er + TAU * np.abs(sv))
        om = max(om, float(np.max(pair)) if pair.size else 0.0)
    omega1 = _up(om) + v_floor  # the floor enters like ω: through b
    # ℓ1 norms of the rows' responses to b; Δh(θ_v) = Σ_i δ_{v,i} Δh_i per vertex
    vrows = [[sum((d[i] * dh[i][c] for i in range(dim)), Fraction(0)) for c in range(nx)]
             for d in delta]
    rows += vrows
    pr += [float(_pnorm_row(Pinv, r)) for r in vrows]
    rows_f = np.array([[float(x) for x in r] for r in rows])
    acc, rho_h, hM = _l1(Af, bf, rows_f, float(sa_lo))
    E_h = float(_up(rho_h) * to_P * decay)  # ||h(t) - ĥ(t)||_P <= E_h for every t
    M = min(MAX_TERMS, max(1, math.ceil(math.log(TAIL) / math.log(float(sa_lo)))))
    hMq = [Fraction(float(x)) for x in hM]
    hM_P = sqrt_upper(sum((hMq[i] * P[i][j] * hMq[j] for i in range(nx) for j in range(nx)),
                          Fraction(0)))
    err_h = M * Fraction(E_h) + (hM_P + Fraction(E_h)) * decay  # ĥ's error, and the tail
    norms = [_up(float(acc[k])) + Fraction(pr[k]) * SLACK * err_h for k in range(len(rows))]
    # sup over the polytope of |Δh(θ)^T x_2(k)| <= max_v N_{Δh(θ_v)} Ω(k-1) (convex in θ)
    gamma = max(norms[3 + dim:], default=Fraction(0))
    first = _up(float(np.max(F[:, 0])))
    first_s = _up(float(np.max(F[:, 1])))
    first_u = _up(float(np.max(F[:, 2])))
    if loop.has_dead_zone and first_s > loop.Phi:  # no remainder bound can bring it under Φ
        return DriveResult(rechecked=False, reason=f"|s| of the centre loop's response alone "
                           f"{float(first_s):.3g} > Φ: (28) may leave the boundary layer",
                           gamma=gamma, omega=omega1, first_order_error=first, alpha=alpha)
    bounds: list[tuple[Fraction, Fraction, str]] = []
    us: list[Fraction] = []  # |ũ(k-1)| = |e_p x(k)|: the same split, row e_p
    if gamma < 1:
        big = omega1 / (1 - gamma)
        bounds.append((first + norms[0] * big, first_s + norms[1] * big, "small gain"))
        us.append(first_u + norms[2] * big)
    if ellipsoid and not gamma < GAMMA_ELLIPSOID:
        # x_2^+ = A(θ) x_2 + b ω_1: the vertex LMIs' invariant ellipsoid with V̄ = Ω_1
        rem = _remainder_ellipsoid(loop, thetas, box, omega1, deadline)
        if rem is not None:  # s = D1 e and e_2 = 0 before the run: |s_2| <= ||D1||_1 |e_2|
            d1 = sum((abs(d) for d in loop.D1), Fraction(0))
            bounds.append((first + rem[0], first_s + min(rem[1], d1 * rem[0]), "ellipsoid"))
            if rem[2] is not None:  # every bound of x_2 holds: keep the smaller for ũ too
                us.append(first_u + rem[2])
    u_tilde = min(us) if us else None
    if not bounds:
        return DriveResult(rechecked=False, reason=f"small gain fails (γ = {float(gamma):.3g} >= 1)"
                           + (" and so does the remainder's ellipsoid" if ellipsoid else ""),
                           gamma=gamma, omega=omega1, first_order_error=first, alpha=alpha)
    e_bound, _, how = min(bounds, key=lambda b: b[0])  # each pair holds: keep the smaller
    s_bound = min(b[1] for b in bounds)
    if loop.has_dead_zone and s_bound > loop.Phi:
        return DriveResult(rechecked=False, reason=f"|s| bound {float(s_bound):.3g} > Φ (28) may "
                           "leave the boundary layer", gamma=gamma, omega=omega1,
                           first_order_error=first, alpha=alpha)
    return DriveResult(rechecked=True, reason="", tracking_error=e_bound, s_bound=s_bound,
                       gamma=gamma, omega=omega1, first_order_error=first, alpha=alpha,
                       remainder=how, u_tilde=u_tilde)
