"""The cheap screen of ``slidecert design``: eigenvalues, then the batched kernel.

For one candidate design and one law, the screen runs on a fixed set of members: the
spec's true plants (``[[plants]]``), each family's corners and centre (ZOH in floating
point), and ``members`` Monte-Carlo members per family (:func:`~slidecert.sim.families.draw_members`,
seeded).  First the linear loop of every member is checked (its spectral radius,
:func:`~slidecert.sim.controller.spectral_radius`: for (28) the loop inside the boundary
layer, (50)); a member with radius >= 1 excludes the design.  Otherwise every member is
run from rest over the spec's reference in one call of the batched kernel
(:func:`~slidecert.sim.batch.run_batch`), and the worst |y - y_m|, |u| and |s| over the
whole run are returned, with the worst error the invariant-ellipsoid certificate can at
best show (``gain_bound``: per member V̄ times the l1 norm over the run of the loop from
the reference input v to y - y_m, :mod:`slidecert.analysis.lmi.lure`).

Each simulated worst case is a *lower* bound of what a certificate over the same sets
can prove (the members are in the sets and the certificate's bounds hold at every step
of the same run), so the screen orders and prunes candidates and never certifies one.
Floating point throughout.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from slidecert.analysis.lmi.lure import ideal_input_data
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.design_screening import Screening
from slidecert.vocabulary.laws import Law

from .batch import run_batch
from .controller import (
    TruePlantARX,
    characteristic_polynomial,
    controller_coefficients,
    spectral_radius,
    true_plant_arx,
)
from .families import draw_members, zoh_batch

__all__ = ["MEMBERS", "Screener"]

MEMBERS = 32
"""Monte-Carlo members per family in the screen (beside the corners and the centre)."""


def _corners(spec: Spec) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Every family's corners and centre, discretised (float ZOH): names, a, c."""
    names: list[str] = []
    rows_a: list[np.ndarray] = []
    rows_c: list[np.ndarray] = []
    Ts = float(spec.plant.Ts) if spec.plant.Ts is not None else 0.0
    for fam in spec.families:
        coeffs = [*fam.num, *fam.den]
        pts = [tuple(float(v) for v in p) for p in itertools.product(*[sorted({lo, hi})
                                                                         for lo, hi in coeffs])]
        pts.append(tuple(float(lo + hi) / 2 for lo, hi in coeffs))
        arr = np.array(pts)
        a, c = zoh_batch(arr[:, :len(fam.num)], arr[:, len(fam.num):], Ts)
        names += [f"{fam.name} corner {i}" for i in range(len(pts) - 1)] + [f"{fam.name} centre"]
        rows_a += list(a)
        rows_c += list(c)
    if not rows_a:
        return names, np.zeros((0, 0)), np.zeros((0, 0))
    return names, np.array(rows_a), np.array(rows_c)


def _stack(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    parts = [(a, c) for a, c in parts if a.shape[0]]
    na = max(a.shape[1] for a, _ in parts)
    L = max(c.shape[1] for _, c in parts)
    P = sum(a.shape[0] for a, _ in parts)
    A, C = np.zeros((P, na)), np.zeros((P, L))
    row = 0
    for a, c in parts:
        A[row:row + a.shape[0], :a.shape[1]] = a
        C[row:row + c.shape[0], :c.shape[1]] = c
        row += a.shape[0]
    for arr in (A, C):
        arr.setflags(write=False)
    return A, C


@dataclass(frozen=True, slots=True, kw_only=True)
class Screener:
    """The screen of one spec under one law: call it with a design.

    ``eigen`` rows (true plants, corners, centres) get the eigenvalue test; every row is
    simulated.  Build it with :meth:`of`."""

    spec: Spec
    law: Law
    names: tuple[str, ...]
    a: np.ndarray
    c: np.ndarray
    eigen: int  # the first ``eigen`` rows are checked by their spectral radius
    y_m: np.ndarray = field(repr=False)
    members: int = MEMBERS
    seed: int = 0

    @classmethod
    def of(cls, spec: Spec, law: Law | str, *, members: int = MEMBERS, seed: int = 0) -> Screener:
        """The members of ``spec`` (true plants, family corners and centres, ``members``
        Monte-Carlo draws per family from ``seed``) and its reference."""
        law = Law.parse(law)
        plants = [true_plant_arx(tp.plant) for tp in spec.plants]
        parts = [(np.array([p.a]), np.array([p.c])) for p in plants]
        names = [tp.name for tp in spec.plants]
        cnames, ca, cc = _corners(spec)
        parts.append((ca, cc))
        names += cnames
        eigen = len(names)
        if spec.families and members > 0 and spec.plant.Ts is not None:
            draw = draw_members(spec.families, members * len(spec.families),
                                float(spec.plant.Ts), seed)
            parts.append((draw.a, draw.c))
            names += [f"{spec.families[int(f)].name} member {i}" for i, f in enumerate(draw.family)]
        a, c = _stack(parts)
        y_m = reference_signal(spec.reference, spec.reference.steps + spec.plant.d)
        y_m.setflags(write=False)
        return cls(spec=spec, law=law, names=tuple(names), a=a, c=c, eigen=eigen, y_m=y_m,
                   members=members, seed=seed)

    def _v_bar(self, design: Design) -> np.ndarray:
        """Per member, sup_k |v(k)| with v = A_t y_m - C_t u° over the run (u° the ideal
        input of :func:`~slidecert.analysis.lmi.lure.ideal_input_data`, from rest)."""
        P, Fy, G = ([float(c) for c in p] for p in ideal_input_data(self.spec.plant, design))
        d = self.spec.plant.d
        T = len(self.y_m) - d
        rhs = lfilter(Fy, [1.0], self.y_m)[d:d + T] if Fy else np.zeros(T)
        if G:
            rhs = rhs - lfilter(G, [1.0], self.y_m[:T])
        u0 = lfilter([1.0], P, rhs)
        y = self.y_m[:T]
        out = np.empty(self.a.shape[0])
        for i in range(self.a.shape[0]):
            v = lfilter(np.concatenate(([1.0], self.a[i])), [1.0], y)
            v -= lfilter(np.concatenate(([0.0], self.c[i])), [1.0], u0)
            out[i] = np.max(np.abs(v))
        return out

    def __call__(self, design: Design) -> Screening:
        ctrl = controller_coefficients(self.spec.plant, design)
        T = len(self.y_m) - self.spec.plant.d
        impulse = np.zeros(T)
        impulse[0] = 1.0
        rho, worst, gain = 0.0, "", np.zeros(self.a.shape[0])
        s_gain = np.zeros(self.a.shape[0])
        D1_beta = np.convolve(ctrl.D1, ctrl.theta_u)  # s = D1 (y - y_m), (27)
        for i in range(self.a.shape[0]):  # the eigen rows first: an exclusion ends it early
            true = TruePlantARX(a=self.a[i], c=self.c[i])
            r = spectral_radius(ctrl, true, self.law)
            if r > rho:
                rho, worst = r, self.names[i] if i < self.eigen else "a Monte-Carlo member"
            if r >= 1:
                return Screening(error=math.inf, u_peak=math.inf, s_peak=math.inf,
                                 spectral_radius=rho,
                                 reason=f"the loop on {worst!r} has spectral radius {r:.4g} >= 1")
            # y - y_m = -B S1 / (A_t B S1 - C_t (g D1 - R1)) v inside the boundary layer
            p = characteristic_polynomial(ctrl, true, self.law)
            gain[i] = float(np.sum(np.abs(lfilter(ctrl.theta_u, p, impulse))))
            s_gain[i] = float(np.sum(np.abs(lfilter(D1_beta, p, impulse))))
        v_bar = self._v_bar(design)
        gain_bound = float(np.max(gain * v_bar))
        s_gain_bound = float(np.max(s_gain * v_bar))
        batch = run_batch(ctrl, self.a, self.c, self.law, self.y_m,
                          sigma=float(self.spec.uncertainty.sigma),
                          y_bound=float(self.spec.simulation.divergence_bound), steady_start=0)
        if np.any(batch.diverged_at >= 0):
            i = int(np.argmax(batch.diverged_at >= 0))
            return Screening(error=math.inf, u_peak=math.inf, s_peak=math.inf,
                             spectral_radius=rho, gain_bound=gain_bound,
                             s_gain_bound=s_gain_bound,
                             reason=f"the run on {self.names[i]!r} diverged")
        worst_e = int(np.argmax(batch.stats[:, 1]))
        return Screening(error=float(batch.stats[worst_e, 1]), u_peak=float(np.max(batch.stats[:, 2])),
                         s_peak=float(np.max(batch.stats[:, 3])), spectral_radius=rho,
                         gain_bound=gain_bound, s_gain_bound=s_gain_bound,
                         worst=self.names[worst_e])
