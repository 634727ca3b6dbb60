"""The closed-loop recurrence, batched across true plants: the one implementation.

Every run of the toolkit (a single trace, the six runs of a spec, a Monte-Carlo sweep)
goes through :func:`closed_loop`.  Its one Python source is compiled twice by numba when
numba is installed (:func:`make_closed_loop` fixes the block size as a compile-time
constant): serially, one member at a time, for small batches (a parallel launch costs
more than a single 2,500-step run), and with ``parallel=True``, blocks of ``BLOCK``
members split across cores, for large ones; without numba the same source runs as
plain Python.  There is exactly one
copy of the recurrence either way.

Per member p and step k (zero initial conditions; ``H`` leading zeros stand for k < 0):

1. true plant:  y_p(k) = -Σ a_i y_p(k-i) + Σ c_j u(k-j)                          (1)
2. m(k) = σ m(k-1) + |u(k-1)| + |y(k-1)|, m(0) = m0                             (2)
3. additive modelling error η(k), |η(k)| <= μ m(k): none, random (μ m(k) w(k),
   w uniform on [-1, 1]) or adversarial (μ m(k) sgn s(k), pushing s away)     A2
4. y(k) = y_p(k) + η(k); the controller measures ŷ(k) = y(k) + n(k) (output noise,
   ``[disturbance]`` N) and s(k) = D1(z^-1)[ŷ(k) - y_m(k)]                     (27)
5. b0 u(k) = g (s(k) - K sat(s(k)/Φ)) + D1 y_m(k+d) - θ̄2ᵀ φ̄2(k), φ̄2 with ŷ   (24), (28)
6. the plant receives u(k) + w(k) (input disturbance, ``[disturbance]`` W)      (1)
7. η2(k) = D1 y(k) - θ2ᵀ φ2(k-d)                                                (7)

w and n (``dist_mode``): none; given signals (rows of ``dist_w``, ``dist_n``: one row per
member, or one row for all); or the sign feedback w(k) = W sgn(b0) sgn e(k),
n(k) = -N sgn e(k) (e = y - y_m, the true error), each pushing e away from 0.

A member diverges at the first step where y or u is not finite or |y| exceeds
``y_bound``; it stops there and its recorded samples after that step stay NaN.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["BLOCK", "DIST_NONE", "DIST_SIGNAL", "DIST_WORST", "ETA_ADVERSARIAL", "ETA_NONE",
           "ETA_RANDOM", "HAVE_NUMBA", "NSTATS",
           "PARALLEL_MIN", "closed_loop", "closed_loop_source", "make_closed_loop"]

ETA_NONE, ETA_RANDOM, ETA_ADVERSARIAL = 0, 1, 2
DIST_NONE, DIST_SIGNAL, DIST_WORST = 0, 1, 2
NSTATS = 6
"""Columns of ``stats``: Σ e² (steady), max |e| (steady), max |u| (whole run), max |s| (steady),
max |e| (whole run), max |D1 e| (whole run: the true s, without the noise the controller sees)."""

PARALLEL_MIN = 128
"""Batches of at least this many members use the parallel, blocked compilation."""

BLOCK = 128
"""Members advanced together, step by step, in one thread: each operation of the step is a
loop over the block (SIMD lanes), and the members' independent recurrences interleave in
the CPU's pipelines (one member alone is bound by its own latency chain)."""

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba

    HAVE_NUMBA = True
    _prange: Any = numba.prange
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False
    _prange = range


def make_closed_loop(block: int) -> Callable[..., None]:
    """The recurrence for members advanced ``block`` at a time (one source for every variant)."""

    def closed_loop_source(a, c, D1, theta_u, R1, d, K, Phi, robust, sigma, m0, mu, eta_mode, W,
                    dist_mode, dist_W, dist_N, dist_w, dist_n,
                    ym_hist, ystar_lead, y_bound, steady_start, rec, stats, diverged_at):  # type: ignore[no-untyped-def]
        """Run the loop for every member; results go into ``rec``, ``stats``, ``diverged_at``.

        Parameters
        ----------
        a, c : (P, na), (P, L) float arrays
            True plants (ARX form, delay folded into ``c``; zero padding allowed).
        D1, theta_u, R1 : 1-d float arrays
            Nominal controller: D1 (6), the u-part of θ2 (B S1, first entry b0) and R1 (8).
        d : int
            Nominal delay (for η2 (7) and the preview y_m(k+d)).
        K, Phi : float
            Gain and boundary layer of (28)-(29); used only when ``robust``.
        robust : bool
            True: law (28); False: perfect tracking (24).
        sigma, m0 : float
            σ of (2) and m(0).
        mu, eta_mode, W : float, int, (P, T) or (0, 0) array
            Additive η of A2: bound μ m(k); W holds w(k) in [-1, 1] for the random mode.
        dist_mode, dist_W, dist_N, dist_w, dist_n : int, float, float, 2-d arrays
            Input disturbance and output noise: ``DIST_NONE``; ``DIST_SIGNAL``, w(k) =
            dist_w[p or 0, k], n(k) = dist_n[p or 0, k] (one row: every member); or
            ``DIST_WORST``, the sign feedback of the module docstring with bounds W, N.
        ym_hist : (H + T,) array
            y_m(k) at index H + k (zeros for k < 0).
        ystar_lead : (T,) array
            y*(k+d) = D1(z^-1) y_m(k+d).
        y_bound : float
            Divergence bound on |y|.
        steady_start : int
            First step of the steady-state window.
        rec : (6, P, T) or (0, 0, 0) array
            Recorded y, u, s, m, η2, η (when non-empty); pre-filled with NaN.
        stats : (P, NSTATS) array, zeros on entry
        diverged_at : (P,) int array, -1 on entry
        """
        P = a.shape[0]
        T = ystar_lead.shape[0]
        na = a.shape[1]
        L = c.shape[1]
        nD = D1.shape[0]
        nu = theta_u.shape[0]
        nr = R1.shape[0]
        H = ym_hist.shape[0] - T
        record = rec.shape[0] > 0
        b0 = theta_u[0]
        B = block  # a compile-time constant of each compiled variant
        for blk in _prange((P + B - 1) // B):
            p0 = blk * B
            nb = min(B, P - p0)
            aT = np.zeros((na, B))  # the block's plants, member index innermost
            cT = np.zeros((L, B))
            for q in range(nb):
                for j in range(na):
                    aT[j, q] = a[p0 + q, j]
                for j in range(L):
                    cT[j, q] = c[p0 + q, j]
            yp = np.zeros((H + T, B))  # histories of the block's members, side by side
            y = np.zeros((H + T, B))
            u = np.zeros((H + T, B))
            ym_meas = np.zeros((H + T, B))  # the output the controller measures, y + n
            u_in = np.zeros((H + T, B))  # the plant's input, u + w
            nk = np.zeros(B)
            peak_e_all = np.zeros(B)
            peak_s_true = np.zeros(B)
            sgn_b0 = 1.0 if b0 >= 0.0 else -1.0
            rows_w = dist_w.shape[0]
            rows_n = dist_n.shape[0]
            mk = np.full(B, m0)
            acc = np.zeros(B)
            s = np.zeros(B)
            eta = np.zeros(B)
            v = np.zeros(B)
            sse = np.zeros(B)
            peak_e = np.zeros(B)
            peak_u = np.zeros(B)
            peak_s = np.zeros(B)
            alive = np.zeros(B, dtype=np.bool_)
            alive[:nb] = True
            div_k = np.full(B, -1, dtype=np.int64)
            n_alive = nb
            for k in range(T):
                if n_alive == 0:
                    break
                i = H + k
                ym_k = ym_hist[i]
                # each statement below is one loop over the block's members (SIMD lanes)
                for q in range(B):
                    acc[q] = 0.0
                for j in range(na):
                    for q in range(B):
                        acc[q] -= aT[j, q] * yp[i - 1 - j, q]  # (1): A_t y_p
                for j in range(L):
                    for q in range(B):
                        acc[q] += cT[j, q] * u_in[i - 1 - j, q]  # (1): z^-d B_t (u + w)
                if k > 0:
                    for q in range(B):
                        mk[q] = sigma * mk[q] + abs(u[i - 1, q]) + abs(y[i - 1, q])  # (2)
                for q in range(B):
                    yp[i, q] = acc[q]
                    s[q] = D1[0] * (acc[q] - ym_k)
                for j in range(1, nD):
                    for q in range(B):
                        s[q] += D1[j] * (ym_meas[i - j, q] - ym_hist[i - j])  # (27) before η(k)
                if eta_mode == 1:
                    for q in range(nb):
                        eta[q] = mu * mk[q] * W[p0 + q, k]  # A2, random
                elif eta_mode == 2:
                    for q in range(B):
                        eta[q] = mu * mk[q] if s[q] >= 0.0 else -mu * mk[q]  # A2, adversarial
                for q in range(B):
                    y[i, q] = acc[q] + eta[q]  # (1)
                if dist_mode == 1:
                    for q in range(nb):
                        nk[q] = dist_n[p0 + q if rows_n > 1 else 0, k] if rows_n > 0 else 0.0
                elif dist_mode == 2:
                    for q in range(B):
                        nk[q] = -dist_N if y[i, q] - ym_k >= 0.0 else dist_N
                for q in range(B):
                    ym_meas[i, q] = y[i, q] + nk[q]  # what the controller measures
                    s[q] += D1[0] * (eta[q] + nk[q])  # (27), measured
                    v[q] = ystar_lead[k]  # D1 y_m(k+d)
                for j in range(1, nu):
                    for q in range(B):
                        v[q] -= theta_u[j] * u[i - j, q]  # θ̄2ᵀ φ̄2(k), u-part (25)-(26)
                for j in range(nr):
                    for q in range(B):
                        v[q] -= R1[j] * ym_meas[i - j, q]  # θ̄2ᵀ φ̄2(k), y-part (measured)
                if robust:
                    for q in range(B):
                        sat = min(1.0, max(-1.0, s[q] / Phi))  # (29)
                        v[q] += s[q] - K * sat  # (28)
                for q in range(B):
                    u[i, q] = v[q] / b0  # (24) / (28)
                    u_in[i, q] = u[i, q]
                if dist_mode == 1 and rows_w > 0:
                    for q in range(nb):
                        u_in[i, q] += dist_w[p0 + q if rows_w > 1 else 0, k]
                elif dist_mode == 2:
                    for q in range(B):
                        u_in[i, q] += dist_W * sgn_b0 if y[i, q] - ym_k >= 0.0 else -dist_W * sgn_b0
                steady = k >= steady_start
                for q in range(B):
                    yk = y[i, q]
                    uk = u[i, q]
                    bad = not (np.isfinite(yk) and np.isfinite(uk)) or abs(yk) > y_bound
                    died = alive[q] and bad
                    div_k[q] = k if died else div_k[q]
                    ok = alive[q] and not bad
                    alive[q] = ok
                    e = yk - ym_k
                    peak_u[q] = max(peak_u[q], abs(uk) if ok else 0.0)
                    peak_e_all[q] = max(peak_e_all[q], abs(e) if ok else 0.0)
                    s_true = D1[0] * e
                    for j in range(1, nD):
                        s_true += D1[j] * (y[i - j, q] - ym_hist[i - j])
                    peak_s_true[q] = max(peak_s_true[q], abs(s_true) if ok else 0.0)
                    if steady:
                        sse[q] += e * e if ok else 0.0
                        peak_e[q] = max(peak_e[q], abs(e) if ok else 0.0)
                        peak_s[q] = max(peak_s[q], abs(s[q]) if ok else 0.0)
                n_alive = 0
                for q in range(nb):
                    n_alive += 1 if alive[q] else 0
                if record:
                    for q in range(nb):
                        if alive[q]:
                            p = p0 + q
                            e2 = 0.0
                            for j in range(nD):
                                e2 += D1[j] * y[i - j, q]
                            for j in range(nu):
                                e2 -= theta_u[j] * u[i - d - j, q]
                            for j in range(nr):
                                e2 -= R1[j] * y[i - d - j, q]  # (7): η2 = D1 y - θ2ᵀ φ2(k-d)
                            rec[0, p, k] = y[i, q]
                            rec[1, p, k] = u[i, q]
                            rec[2, p, k] = s[q]
                            rec[3, p, k] = mk[q]
                            rec[4, p, k] = e2
                            rec[5, p, k] = eta[q]
            for q in range(nb):
                stats[p0 + q, 0] = sse[q]
                stats[p0 + q, 1] = peak_e[q]
                stats[p0 + q, 2] = peak_u[q]
                stats[p0 + q, 3] = peak_s[q]
                stats[p0 + q, 4] = peak_e_all[q]
                stats[p0 + q, 5] = peak_s_true[q]
                diverged_at[p0 + q] = div_k[q]

    return closed_loop_source


closed_loop_source = make_closed_loop(BLOCK)
"""The kernel as plain Python (what numba compiles), with the parallel variant's block."""

if HAVE_NUMBA:  # pragma: no cover - one branch per environment
    _serial: Callable[..., None] = numba.njit(cache=True)(make_closed_loop(1))
    _parallel: Callable[..., None] = numba.njit(cache=True, parallel=True)(make_closed_loop(BLOCK))
else:  # pragma: no cover
    _serial = make_closed_loop(1)
    _parallel = closed_loop_source


def closed_loop(*args: Any) -> None:
    """:func:`closed_loop_source`, compiled: serial below ``PARALLEL_MIN`` members, else parallel."""
    kernel = _parallel if args[0].shape[0] >= PARALLEL_MIN else _serial
    kernel(*args)
