"""The sound certificate for sets of true plants (``certify --method lmi``).

For each explicit true plant (``[[plants]]``) and each family (``[[families]]``, a box of
continuous coefficients) of a spec, and one law ((24) ``ptc`` or (28) ``robust``):

1. the continuous box is mapped to polytopes of discrete ARX coefficients whose convex
   hull contains every member's ZOH (:func:`slidecert.analysis.plant_sets.cover.zoh_cover`:
   first-order polytopes with the numerator at its corners and w = 1/den[0]; a_n = -1 - Σ a_i
   eliminated when every member has an integrator); a family of discrete coefficients
   (``A``, ``B`` intervals with ``d``) is a box of θ already and is taken as it is
   (:mod:`slidecert.analysis.lmi.theta_family`, the same branch and bound);
2. the reference enters the deviation loop (:mod:`slidecert.analysis.lmi.lure`) through
   v = A_t y_m - C_t u°, whose sup over the run and the box is V̄, proved by
   :mod:`slidecert.analysis.lmi.reference_bound` (u° in interval arithmetic);
3. the vertex LMIs of :mod:`slidecert.analysis.lmi.box` give an invariant ellipsoid,
   re-checked exactly: the box is ``certified``, with rational bounds on |y - y_m| and |s|
   valid at every step of the run from rest.  For (28), a box whose runs may leave the
   boundary layer (no such ellipsoid: the loop outside has an eigenvalue 1) gets the
   reaching certificate of :mod:`slidecert.analysis.lmi.reaching` instead, also
   re-checked exactly, with looser bounds;
4. members of the box (the corners and the centre of the continuous box) whose loop
   around the ideal trajectory has spectral radius > 1 (for (28): both inside the
   boundary layer, (50), and far outside it), shown exactly by a Jury test on the scaled
   characteristic polynomial, refute the set; such a member is the counterexample;
5. otherwise the box is split along its widest (relative) coefficient (a box the solver
   failed on is split at once, its halves tried in the same worker), up to a budget of
   boxes (``max_boxes`` per family, each box solved at most once) and a wall-time budget
   (``time_limit`` for the whole spec, :mod:`slidecert.analysis.lmi.budget`); boxes left
   are ``inconclusive``.  When the time runs out the boxes decided so far are kept, the
   rest are inconclusive and the set says ``time limit`` (a set whose every box was
   already certified stays certified: only its refinement, which tightens the bound,
   stopped).

A set is certified when all its boxes are, refuted when one member is a counterexample,
inconclusive otherwise; the spec's verdict is refuted if one set is, certified if all are.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import math
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from slidecert.analysis.exact.poly import roots_z
from slidecert.analysis.lmi import budget, multiplier
from slidecert.analysis.lmi.box import solve_box, u_row, vertices
from slidecert.analysis.lmi.budget import TIME_LIMIT, Deadline
from slidecert.analysis.lmi.drive import drive_bound
from slidecert.analysis.lmi.exogenous import (
    cumsum_widening,
    u0_sup,
    u_bound,
    v_extra_box,
    v_extra_lft,
    v_extra_points,
)
from slidecert.analysis.lmi.lure import (
    LureLoop,
    characteristic_polynomial,
    lure_loop,
    rho_lower_bound,
)
from slidecert.analysis.lmi.reaching import integrator_vertices, solve_reaching
from slidecert.analysis.lmi.reference_bound import (
    ReferenceEnclosure,
    reference_enclosure,
    v_cumsum_range,
    v_sup,
)
from slidecert.analysis.lmi.reference_lft import v_sup_lft
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import DiscreteFamily, Disturbance, Family, Spec
from slidecert.analysis.model.zoh import ZohRefused, zoh
from slidecert.analysis.plant_sets.cover import ZohCover, zoh_cover
from slidecert.analysis.plant_sets.interval_zoh import Box, zoh_enclosure
from slidecert.errors import SpecError
from slidecert.executor import NOT_BACK, Executor, PortableDeadline, WorkQueue, executor_for
from slidecert.executor.serial import SerialExecutor
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent
from slidecert.vocabulary.statuses import LmiStatus, SetKind, SetMethod
from slidecert.vocabulary.verdicts import Verdict

if TYPE_CHECKING:  # margin.py imports this module: the annotation only
    from slidecert.analysis.lmi.margin import Margin

__all__ = ["TIME_LIMIT", "Counterexample", "LmiCertificate", "SetResult", "certify_lmi"]

V_FLOOR = 1e-4
"""Smallest V̄ used, relative to max |y_m| for the ellipse and to the largest step change
max |y_m(k) - y_m(k-1)| for the other kinds (:func:`_floor_scale`; a larger V̄ is still a
bound; avoids V̄ = 0)."""
MAX_BOXES = 64
"""Default budget of boxes per family in the branch and bound."""
REFINE = 2
"""Default number of refinement splits of the loosest certified box (tightens the bound).
Measured on the example's family (quiet 2-core machine, two workers): 0, 2 and 8 splits
give |e| <= 0.902, 0.606, 0.599 um under (24) in 4.5, 8.8, 22.2 s, and 7.86, 3.355,
3.335 um under (28) in 3.1, 7.4, 30.3 s: past two splits the bound moves by ~1 % for
three times the time.  ``certify_lmi(refine=N)`` asks for more."""
DRIVE_REFINE = 8
"""Further refinement splits allowed (``drive=True``, ``refine > 0``: ``refine=0`` asks for
none, e.g. the margin's bisection) while the loosest certified box is a known-drive one
(:mod:`.drive`: each costs no SDP, ~0.5 s)."""
U_REFINE = 4
"""Splits (``refine > 0``) of the certified box with the largest |u| bound, after the |e|
refinement, while the budget allows: the family's |u| bound is that box's, and the |e|
refinement never looks at it (on the example's best design a box with |e| <= 0.26 um held
|u| <= 206 while the members' runs reach 50).  Its halves replace it when both are
certified, their |u| bounds are no larger and their |e| bounds are within the family's."""
DRIVE_FLOOR = Fraction(1, 10**9)
"""Unknown input |v_f| <= this times max |y_m| added to the known drive (:mod:`.drive`): the
nominal plant's exact error is ~0, a float run's is ~1e-15 of max |y_m|."""
EXACT_RECHECK = ("rational LDL^T of every vertex LMI (Q, Y, S rationalized from the solver's "
                 "floats)")
"""How a certified box is re-checked (in the JSON's ``exact_recheck``)."""

_GRACE = 1.0
"""Seconds past the deadline the parent waits for boxes on workers (each stops itself at
its next solve) before it abandons them and stops the worker processes."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Counterexample:
    """A member whose loop around the ideal trajectory is unstable."""

    plant_set: str
    num: tuple[Fraction, ...] | None  # continuous member, descending powers of s
    den: tuple[Fraction, ...] | None
    theta: tuple[Fraction, ...]  # (a_1..a_n, c_1..c_L) of its discrete loop
    spectral_radius: float
    rho_lower_bound: Fraction  # proved exactly: spectral radius >= this > 1
    spectral_radius_outside: float | None = None  # (28): the loop with ψ of slope 1

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "plant_set", "spectral_radius", "rho_lower_bound",
                          "spectral_radius_outside")


@dataclass(frozen=True, slots=True, kw_only=True)
class SetResult:
    """The certificate of one plant set (an explicit plant or a family)."""

    name: str
    kind: SetKind
    verdict: Verdict
    certified: int
    refuted: int
    inconclusive: int
    s_ultimate: Fraction | None
    tracking_error: Fraction | None
    V_bar: Fraction | None
    counterexample: Counterexample | None
    notes: tuple[str, ...] = ()
    certified_by: Mapping[SetMethod, int] = field(default_factory=dict)  # boxes per certificate
    time_limit_reached: bool = False  # the wall-time budget stopped this set's boxes
    u_bound: Fraction | None = None  # certified sup |u(k)| (plant input unit); None: not certified
    margin: Margin | None = None  # a family's certified margin, when asked (certify --margin)

    def __post_init__(self) -> None:
        # frozen all the way down: a caller's dict is copied into a read-only view
        object.__setattr__(self, "certified_by", MappingProxyType(dict(self.certified_by)))

    def __json__(self) -> dict[str, object]:
        """One set of ``certify --method lmi --json``: the box counts grouped under ``boxes``;
        ``margin`` only when it was computed (``--margin``)."""
        out: dict[str, object] = {"name": self.name, "kind": self.kind, "verdict": self.verdict,
                "boxes": {"certified": self.certified, "refuted": self.refuted,
                          "inconclusive": self.inconclusive},
                "s_ultimate": self.s_ultimate, "tracking_error": self.tracking_error,
                "V_bar": self.V_bar, "certified_by": self.certified_by,
                "u_bound": self.u_bound,
                "counterexample": self.counterexample, "notes": self.notes,
                "time_limit_reached": self.time_limit_reached}
        if self.margin is not None:
            out["margin"] = self.margin
        return out

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "name", "kind", "verdict", "certified", "refuted",
                          "inconclusive", "tracking_error", "s_ultimate", "u_bound",
                          "counterexample")


@dataclass(frozen=True, slots=True, kw_only=True)
class LmiCertificate:
    """Result of ``certify --method lmi`` for one spec and one law."""

    method: str
    controller: Law
    verdict: Verdict
    unit: str
    sets: tuple[SetResult, ...]
    exact_rechecked: int  # certified boxes, each re-checked exactly
    exact_failed: int  # boxes whose float solution did not survive the exact re-check
    notes: tuple[str, ...] = field(default=())
    time_limit: float | None = None  # the wall-time budget in seconds
    time_limit_reached: bool = False  # ... and it stopped the branch and bound of some set

    @property
    def boxes(self) -> dict[str, int]:
        return {"certified": sum(s.certified for s in self.sets),
                "refuted": sum(s.refuted for s in self.sets),
                "inconclusive": sum(s.inconclusive for s in self.sets)}

    @property
    def bounds(self) -> dict[str, Fraction | None]:
        """Bounds over every set, when every set is certified (else None); ``u`` (sup |u|,
        the plant input's unit) is None also when some set has no |u| bound."""
        if self.verdict is not Verdict.CERTIFIED or not self.sets:
            return {"s_ultimate": None, "tracking_error": None, "u": None}
        us = [s.u_bound for s in self.sets]
        return {"s_ultimate": max(s.s_ultimate for s in self.sets if s.s_ultimate is not None),
                "tracking_error": max(s.tracking_error for s in self.sets
                                      if s.tracking_error is not None),
                "u": None if any(u is None for u in us) else max(u for u in us if u is not None)}

    @property
    def counterexample(self) -> Counterexample | None:
        return next((s.counterexample for s in self.sets if s.counterexample), None)

    def __json__(self) -> dict[str, object]:
        """The document of ``certify --method lmi --json`` in raw values (``slidecert.jsonout``
        converts them): the box counts and bounds over all sets, and how boxes are re-checked."""
        return {
            "method": self.method,
            "controller": self.controller,
            "verdict": self.verdict,
            "unit": self.unit,
            "boxes": self.boxes,
            "bounds": self.bounds,
            "counterexample": self.counterexample,
            "exact_recheck": {"passed": self.exact_rechecked, "failed": self.exact_failed,
                              "method": EXACT_RECHECK},
            "sets": self.sets,
            "notes": self.notes,
            "time_limit": self.time_limit,
            "time_limit_reached": self.time_limit_reached,
        }

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "controller", "verdict", ("tracking_error", self.bounds["tracking_error"]),
                          ("s_ultimate", self.bounds["s_ultimate"]), ("u", self.bounds["u"]), "unit",
                          ("boxes", self.boxes),
                          ("sets", tuple(f"{s.name}: {s.verdict.value}" for s in self.sets)))

    def _repr_html_(self) -> str:
        """The verdict (coloured), the bounds and one row per plant set, for Jupyter."""
        from slidecert.display import lmi_html

        return lmi_html(self)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Context:
    nominal: Plant
    design: Design
    law: Law
    Ts: Fraction
    y_m: np.ndarray
    enc: ReferenceEnclosure
    y_max: float
    dist: Disturbance = field(default_factory=Disturbance)  # the spec's [disturbance]
    u0: Fraction = Fraction(0)  # proved sup |u°| (exogenous.u0_sup)
    drive: bool = False  # try the known-drive bound (lmi/drive.py) before the LMIs
    floor_scale: float | None = None  # V_FLOOR's scale (_floor_scale); None: y_max

    @property
    def v_floor(self) -> Fraction:
        """The smallest V̄ used (:data:`V_FLOOR`)."""
        return Fraction(V_FLOOR) * Fraction(self.y_max if self.floor_scale is None
                                            else self.floor_scale)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Outcome:
    """One box's certificate: the vertex LMIs of lmi_box, else (28)'s reaching certificate."""

    rechecked: bool
    solved: bool
    status: LmiStatus  # of the vertex LMIs (lmi_box)
    reaching: LmiStatus | None = None  # of the reaching certificate, when it was tried
    tracking_error: Fraction | None = None
    s_bound: Fraction | None = None
    method: SetMethod | None = None  # which certificate proved the box (None: none did)
    u_bound: Fraction | None = None  # sup |u| (None: no bound on ũ from this certificate)

    @property
    def detail(self) -> str:
        """The statuses in words, for a note."""
        if self.reaching is None or self.method is not None:
            return self.status.value
        return f"{self.status.value}; reaching: {self.reaching.value}"

    @property
    def stopped(self) -> bool:
        """Left undecided by the wall-time budget."""
        return self.status == budget.STATUS


_STOPPED = _Outcome(rechecked=False, solved=False, status=budget.STATUS)


def _certify_box(ctx: _Context, loop: LureLoop, box: Box, integrator: bool,
                 counters: list[int], thetas: list[list[Fraction]] | None = None,
                 deadline: Deadline | None = None,
                 cover: ZohCover | None = None) -> tuple[_Outcome, Fraction]:
    """The invariant ellipsoid of the whole loop; for (28), the reaching certificate when
    that fails (runs leaving the boundary layer).  ``loop``: the set's deviation loop
    (built once per set); ``thetas``: vertices of a polytope inside ``box`` containing the
    members (default: the box's, a_n eliminated for an integrator); v is affine in θ, so
    its bounds over the polytope are those at the vertices.  ``deadline``: past it, the
    box is left undecided (:data:`_STOPPED`).  ``cover``: polytopes whose convex hull holds
    the members (:func:`_enclose`), instead of ``thetas``: :func:`.multiplier.plan_cover`
    chooses their vertex LMIs (few vertices) or the multiplier LMIs of :mod:`.multiplier`,
    whose size is linear in the directions."""
    na = loop.na
    if ctx.drive:
        got = _drive_box(ctx, loop, box, integrator, counters, thetas, cover, deadline)
        if got is not None:
            return got
    lft = None
    if cover is not None:
        lft = multiplier.plan_cover(cover.polytopes, integrator=integrator)
        if lft is None:
            thetas = cover.vertices(integrator=integrator)
    given = thetas is not None or lft is not None
    # V bounds |v_eff| = |v - C_t w - A_t n| (:mod:`.exogenous`; the extra terms are 0
    # without a [disturbance])
    dist = ctx.dist
    V_box = _v_bar(ctx, box, na) + v_extra_box(box, na, dist)
    if lft is not None:  # the zonotope's own bound on v, no vertex enumerated
        V = min(max(v_sup_lft(ctx.enc, lft.points, lft.directions, na),
                    ctx.v_floor)
                + v_extra_lft(lft.points, lft.directions, na, dist), V_box)
        res = multiplier.solve_multiplier(loop, lft, V, deadline=deadline)
    elif thetas is None:
        thetas = integrator_vertices(box, na) if integrator else vertices(box)
        V = V_box
    else:  # the members lie in the polytope and in the box: either bound holds, keep the better
        V = min(max(_v_bar(ctx, tuple((t, t) for t in th), na) for th in thetas)
                + v_extra_points(thetas, na, dist), V_box)
    if lft is None:
        assert thetas is not None
        res = solve_box(loop, box, V, _rho_max(loop, thetas), thetas=thetas, deadline=deadline)
    if res.rechecked:
        counters[0] += 1
        assert res.Q is not None
        assert res.tracking_error is not None
        u_sup = u_bound(res.Q, u_row(loop), ctx.u0)  # sup|u°| + sqrt(Q_pp) (:mod:`.exogenous`)
        if res.u_tilde is not None:  # ... or the ũ-direction ellipsoid's (box.U_DIRECTION)
            u_sup = min(u_sup, ctx.u0 + res.u_tilde)
        return _measured(ctx, loop, res.status, res.tracking_error, res.s_bound, u_sup,
                         SetMethod.ELLIPSOID), V
    if res.solved:
        counters[1] += 1
    if res.status == budget.STATUS or budget.expired(deadline):
        return _STOPPED, V
    if ctx.law is not Law.ROBUST:
        return _Outcome(rechecked=False, solved=res.solved, status=res.status), V
    if thetas is None:  # the reaching certificate is written at the vertices
        assert cover is not None
        if (multiplier.cover_vertex_count(cover.polytopes, integrator=integrator)
                > multiplier.REACHING_VERTEX_LIMIT):
            return _Outcome(rechecked=False, solved=res.solved, status=res.status), V
        thetas = cover.vertices(integrator=integrator)
    widen = cumsum_widening(box, na, dist) if integrator else Fraction(0)
    if widen is None:  # Σ C_t w is not bounded by the box's data (:mod:`.exogenous`)
        return _Outcome(rechecked=False, solved=res.solved, status=res.status,
                        reaching=LmiStatus.DISTURBANCE_SUM), V
    if given:  # the running sum of v is needed only here (the reaching certificate)
        ends = [_cumsum(ctx, tuple((t, t) for t in th), na) for th in thetas]
        box_lo, box_hi = _cumsum(ctx, box, na)
        cumsum = (max(min(e[0] for e in ends), box_lo), min(max(e[1] for e in ends), box_hi))
    else:
        cumsum = _cumsum(ctx, box, na)
    cumsum = (cumsum[0] - widen, cumsum[1] + widen)  # Σ A_t n telescopes (integrator)
    width = max((float(hi - lo) for lo, hi in box), default=0.0)
    reach = solve_reaching(loop, thetas, V, cumsum, integrator=integrator,
                           tiny=width <= 1e-20, deadline=deadline)
    if reach.rechecked:
        counters[0] += 1
        assert reach.tracking_error is not None
        return _measured(ctx, loop, reach.status, reach.tracking_error, reach.s_bound,
                         None if reach.u_tilde is None else ctx.u0 + reach.u_tilde,
                         SetMethod.REACHING), V
    if reach.solved:
        counters[1] += 1
    if reach.status == budget.STATUS:
        return _STOPPED, V
    return _Outcome(rechecked=False, solved=res.solved or reach.solved,
                    status=res.status, reaching=reach.status), V


def _measured(ctx: _Context, loop: LureLoop, status: LmiStatus, e_hat: Fraction,
              s_direct: Fraction | None, u_sup: Fraction | None, method: SetMethod) -> _Outcome:
    """A certified box's outcome from the bounds of the measured loop (:mod:`.exogenous`):
    |ŷ| <= ``e_hat`` gives |y - y_m| <= e_hat + N and |s| <= min(s_direct, ||D1||_1 e_hat)
    + ||D1||_1 N (the same as without the table when N = 0)."""
    N = ctx.dist.N
    s_hat = _s_bound(loop, s_direct, e_hat)
    d1 = sum((abs(d) for d in loop.D1), Fraction(0))
    return _Outcome(rechecked=True, solved=True, status=status, tracking_error=e_hat + N,
                    s_bound=None if s_hat is None else s_hat + d1 * N, method=method,
                    u_bound=u_sup)


def _loosest_is_drive(leaves: list[tuple[_Cbox, Any, Fraction, bool, str]]) -> bool:
    """The refinable leaf with the largest bound was certified by the known drive (its
    split costs no SDP, and the drive's bound shrinks with the box: refine further)."""
    refinable = [leaf for leaf in leaves if leaf[3]]
    return bool(refinable) and max(refinable, key=lambda leaf: leaf[1].tracking_error)[1].method \
        is SetMethod.DRIVE


def _drive_box(ctx: _Context, loop: LureLoop, box: Box, integrator: bool, counters: list[int],
               thetas: list[list[Fraction]] | None,
               cover: ZohCover | None,
               deadline: Deadline | None = None) -> tuple[_Outcome, Fraction] | None:
    """The known-drive bound of :mod:`.drive` on the box's polytope (its exact re-check is
    the Lyapunov matrix's; the rest is rational arithmetic on rigorous float bounds), or
    None when it does not apply (small gain fails, (28) may leave the layer): the LMIs
    then decide the box as before."""
    if cover is not None:
        verts = cover.vertices(integrator=integrator)
    elif thetas is not None:
        verts = thetas
    else:
        verts = integrator_vertices(box, loop.na) if integrator else vertices(box)
    # w and n enter the measured loop like v (:mod:`.exogenous`): through the same channel b
    # as the drive's floor, any signal with |v_extra| <= v_extra_box
    extra = v_extra_box(box, loop.na, ctx.dist)
    res = drive_bound(loop, ctx.enc, verts, box, deadline=deadline,
                      v_floor=DRIVE_FLOOR * Fraction(ctx.y_max) + extra)
    if not res.rechecked:
        return None
    counters[0] += 1
    assert res.tracking_error is not None
    u_sup = None if res.u_tilde is None else ctx.u0 + res.u_tilde
    return (_measured(ctx, loop, LmiStatus.OPTIMAL, res.tracking_error, res.s_bound, u_sup,
                      SetMethod.DRIVE), _v_bar(ctx, box, loop.na) + extra)


def _s_bound(loop: LureLoop, direct: Fraction | None, e_bound: Fraction | None) -> Fraction | None:
    """The tighter of a certificate's own |s| bound and the one its |y - y_m| bound implies:
    s(k) = D1(z^-1) e(k) (27) with |e(j)| <= E at every step j >= 0 and e(j) = 0 before the
    run (from rest), so |s(k)| <= ||D1||_1 E (exact rationals; both bounds hold, keep the
    smaller).  The ellipsoid's sqrt(c Q c^T) is the bound of the direction Q was not
    optimised for, and on the families' boxes it came out 10-90x looser than this."""
    if e_bound is None:
        return direct
    implied = sum((abs(d) for d in loop.D1), Fraction(0)) * e_bound
    return implied if direct is None or implied < direct else direct


def _theta_of(A: Sequence[Fraction], B: Sequence[Fraction], d: int, L: int) -> list[Fraction]:
    c = [Fraction(0)] * (d - 1) + list(B)
    c += [Fraction(0)] * (L - len(c))
    return list(A[1:]) + c[:L]


def _proved_radius(p: tuple[Fraction, ...]) -> tuple[float, Fraction | None]:
    """Float spectral radius of z^N p(z^-1) and an exactly proved lower bound > 1, if any."""
    roots = roots_z(p)
    rho = float(np.max(np.abs(roots))) if roots.size else 0.0
    if rho <= 1 + 1e-9:
        return rho, None
    r = Fraction(1 + (rho - 1) / 2).limit_denominator(10**9)
    return rho, (r if r > 1 and rho_lower_bound(p, r) else None)


def _member_check(ctx: _Context, loop: LureLoop, name: str, theta: list[Fraction],
                  num: tuple[Fraction, ...] | None,
                  den: tuple[Fraction, ...] | None) -> Counterexample | None:
    """An exact proof that this member's loop is unstable, or None.

    (24): the linear loop has spectral radius > 1.  (28): both the loop inside the
    boundary layer (50) and the loop far outside it (ψ of slope 1) have spectral radius
    > 1; outside, x+ = A_out x + (bounded input), so its unstable mode grows without
    bound.  (With only the inside loop unstable the ideal trajectory is unstable but the
    run may stay bounded: that member leaves its box inconclusive, not refuted.)
    """
    rho, r = _proved_radius(characteristic_polynomial(loop, theta))
    if r is None:
        return None
    rho_out: float | None = None
    if ctx.law is Law.ROBUST:
        rho_out, r_out = _proved_radius(characteristic_polynomial(loop, theta, slope=Fraction(1)))
        if r_out is None:
            return None
    return Counterexample(plant_set=name, num=num, den=den, theta=tuple(theta),
                          spectral_radius=rho, rho_lower_bound=r,
                          spectral_radius_outside=rho_out)


_PARAMETER_NOTE = ("a family of named parameters: its coefficient box is the exact interval "
                   "enclosure of the coefficient expressions over the parameters' box, which "
                   "holds every member's coefficients; the box is what is certified")
_PARAMETER_BOX_NOTE = ("a family of named parameters used in several coefficients: the "
                       "boxes split are boxes of the parameters, each certified through the "
                       "exact interval enclosure of the coefficient expressions over it "
                       "(which holds its members' coefficients); a counterexample is a member")

MAX_PARAMETER_CORNERS = 2**10
"""Most corners of a parameter box tried for a member that refutes it (10 free parameters)."""


def _member_refutation(ctx: _Context, fam: Family, res: SetResult) -> SetResult:
    """A refutation of a parameter family whose coefficient box holds points that are no
    member's (:attr:`Family.box_is_members` false): the box's counterexample may be no
    plant of the family, so the parameters' corners and nominals (members) are checked;
    one of them proved unstable refutes the family, else the set is inconclusive."""
    free = [p for p in fam.parameters if not p.fixed]
    points: list[dict[str, Fraction]] = [{p.name: p.nominal for p in fam.parameters}]
    if 2 ** len(free) <= MAX_PARAMETER_CORNERS:
        for corner in itertools.product(*(p.interval for p in free)):
            points.append({**points[0], **{p.name: x for p, x in zip(free, corner, strict=True)}})
    n = len(fam.den) - 1
    loop = lure_loop(ctx.nominal, ctx.design, ctx.law, n, n)
    for values in points:
        num = tuple(e.evaluate(values) for e in fam.num_expr)
        den = tuple(e.evaluate(values) for e in fam.den_expr)
        tf = zoh(list(num), list(den), ctx.Ts)
        ce = _member_check(ctx, loop, fam.name, _theta_of(tf.A, tf.B, tf.d, loop.L), num, den)
        if ce is not None:
            return dataclasses.replace(res, counterexample=ce, notes=res.notes + (
                "the counterexample is the member at the parameter values "
                + ", ".join(f"{k} = {float(v):g}" for k, v in values.items()),))
    return dataclasses.replace(res, verdict=Verdict.INCONCLUSIVE, refuted=0,
                               inconclusive=res.inconclusive + 1, counterexample=None,
                               notes=res.notes + (
        "a point of the coefficient box (the interval enclosure of the parameter "
        "expressions) has an unstable loop, but it is not shown to be a member of the "
        "parameter family (a parameter occurs in several coefficients), and no corner of "
        "the parameters' box is unstable: not refuted",))


def _v_bar(ctx: _Context, box: Box, na: int) -> Fraction:
    """A proved V̄ >= sup |v| over the run and the box (analysis/reference_bound.py)."""
    floor = ctx.v_floor
    v = v_sup(ctx.enc, box, na)
    return v if v > floor else floor


def _cumsum(ctx: _Context, box: Box, na: int) -> tuple[Fraction, Fraction]:
    """Proved (lo, hi) of Σ_{j<k} v(j) over the run and the box."""
    return v_cumsum_range(ctx.enc, box, na)


def _rho_max(loop: LureLoop, thetas: list[list[Fraction]]) -> float:
    best = 0.0
    for v in thetas:
        A = np.array([[float(x) for x in row] for row in loop.matrices(v)[0]])
        best = max(best, float(np.max(np.abs(np.linalg.eigvals(A)))))
    return best


def _split(num: list[tuple[Fraction, Fraction]], den: list[tuple[Fraction, Fraction]]):  # type: ignore[no-untyped-def]
    """Bisect the coefficient with the largest relative width."""
    coeffs = num + den
    widths = [(hi - lo) / max(abs(lo), abs(hi)) if hi != lo else Fraction(0) for lo, hi in coeffs]
    i = max(range(len(coeffs)), key=lambda j: widths[j])
    lo, hi = coeffs[i]
    mid = (lo + hi) / 2
    halves = []
    for part in ((lo, mid), (mid, hi)):
        c = list(coeffs)
        c[i] = part
        halves.append((c[:len(num)], c[len(num):]))
    return halves


def _corners(num: list[tuple[Fraction, Fraction]],
             den: list[tuple[Fraction, Fraction]]) -> list[tuple[tuple[Fraction, ...], ...]]:
    coeffs = num + den
    pts = [tuple(v) for v in vertices(coeffs)]
    pts.append(tuple((lo + hi) / 2 for lo, hi in coeffs))
    return [(p[:len(num)], p[len(num):]) for p in pts]


def _volume(num: list[tuple[Fraction, Fraction]], den: list[tuple[Fraction, Fraction]]) -> Fraction:
    out = Fraction(1)
    for lo, hi in num + den:
        if hi != lo:
            out *= hi - lo
    return out


def _process_box(ctx: _Context, name: str, loop: LureLoop, integrator: bool,
                 bnum: list[tuple[Fraction, Fraction]], bden: list[tuple[Fraction, Fraction]],
                 deadline: Deadline | None = None, retry: bool = True,
                 ) -> tuple[Counterexample | None, Any, Fraction, list[int]]:
    """One box of a family: its members' refutation check, then its certificate.

    ``loop`` is the family's deviation loop, built once by :func:`_family`; the box's ZOH
    enclosure (box and polytope) and its vertices are built here once and passed on.
    Returns (counterexample, outcome, V̄, [re-checks passed, failed]); module-level so
    that a worker process can run it.  Past ``deadline`` the outcome is :data:`_STOPPED`.

    ``retry``: a box the solver failed on (:data:`SOLVER_FAILURES`: an inaccurate or
    failed solve, a solution the exact re-check rejected) is split at once and its halves
    processed here, one level (:func:`_retry_halves`): a smaller box is better conditioned,
    and the failure costs the branch and bound no box of its budget.
    """
    return _box_once(ctx, name, loop, integrator, bnum, bden, deadline, retry)


def _box_once(ctx: _Context, name: str, loop: LureLoop, integrator: bool,
              bnum: list[tuple[Fraction, Fraction]], bden: list[tuple[Fraction, Fraction]],
              deadline: Deadline | None, retry: bool,
              ) -> tuple[Counterexample | None, Any, Fraction, list[int]]:
    """:func:`_process_box`'s work (the halves of a retry come here, not through it)."""
    counters = [0, 0]
    if budget.expired(deadline):
        return None, _STOPPED, Fraction(0), counters
    for pnum, pden in _corners(bnum, bden):
        if pden[0] == 0:
            continue
        tf = zoh(list(pnum), list(pden), ctx.Ts)
        theta = _theta_of(tf.A, tf.B, tf.d, loop.L)
        ce = _member_check(ctx, loop, name, theta, tuple(pnum), tuple(pden))
        if ce is not None:
            return ce, None, Fraction(0), counters
    if budget.expired(deadline):
        return None, _STOPPED, Fraction(0), counters
    box, cover = _enclose(bnum, bden, ctx.Ts, name, integrator)
    res, V = _certify_box(ctx, loop, box, integrator, counters, deadline=deadline, cover=cover)
    if (retry and not res.rechecked and not res.stopped and cover is not None
            and (res.status in SOLVER_FAILURES or res.reaching in SOLVER_FAILURES)):
        retried = _retry_halves(ctx, name, loop, integrator, bnum, bden, deadline, counters)
        if retried is not None:
            return retried
    return None, res, V, counters


SOLVER_FAILURES = frozenset({LmiStatus.INFEASIBLE_INACCURATE, LmiStatus.SOLVER_ERROR,
                             LmiStatus.RECHECK_FAILED, LmiStatus.UNBOUNDED_INACCURATE,
                             LmiStatus.INFEASIBLE_OR_UNBOUNDED})
"""Statuses of a box that say the solver failed, not that the LMIs are infeasible: such a
box is split and its halves tried (:func:`_process_box`) before it counts as failed."""


def _retry_halves(ctx: _Context, name: str, loop: LureLoop, integrator: bool,
                  bnum: list[tuple[Fraction, Fraction]], bden: list[tuple[Fraction, Fraction]],
                  deadline: Deadline | None, counters: list[int],
                  once: _Process | None = None,
                  ) -> tuple[Counterexample | None, Any, Fraction, list[int]] | None:
    """The box as its two halves (:func:`_split`), each processed once (no further retry).

    A counterexample in a half refutes the box (it is a member); both halves certified
    certify the box, with the larger of their bounds and V̄ (every member is in a half,
    and each half's bounds hold for its members at every step); the method is the one of
    the half with the larger bound.  Otherwise None: the box stays failed, and the branch
    and bound decides what to do with it.  ``counters`` gets the halves' re-checks.
    ``once``: how a half is processed (default :func:`_box_once`, a continuous box).
    """
    halves = []
    for hnum, hden in _split(bnum, bden):
        ce, res, V, cnt = (once or _box_once)(ctx, name, loop, integrator, hnum, hden, deadline,
                                              retry=False)
        counters[0] += cnt[0]
        counters[1] += cnt[1]
        if ce is not None:
            return ce, None, Fraction(0), counters
        if not res.rechecked:
            return None
        halves.append((res, V))
    worst = max(halves, key=lambda h: h[0].tracking_error)[0]
    us = [h[0].u_bound for h in halves]
    out = _Outcome(rechecked=True, solved=True, status=LmiStatus.OPTIMAL,
                   tracking_error=worst.tracking_error,
                   s_bound=max(h[0].s_bound for h in halves), method=worst.method,
                   u_bound=None if any(u is None for u in us) else max(u for u in us if u is not None))
    return None, out, max(h[1] for h in halves), counters


def _enclose(bnum: list[tuple[Fraction, Fraction]], bden: list[tuple[Fraction, Fraction]],
             Ts: Fraction, name: str, integrator: bool,
             cover: bool = True) -> tuple[Box, ZohCover | None]:
    """The box of every member's θ, and polytopes whose convex hull holds them (None: one
    plant, the box is all).  The polytopes are the cover's (:func:`.cover.zoh_cover`: the
    numerator at its corners, w = 1/den[0]), which keeps the correlation of the
    coefficients through the physical parameters: a box's corners are plants no member is
    near (a's from one T2, c's from another).  The box is the interval ZOH's
    (:func:`.interval_zoh.zoh_box`) cut to the cover's bounding box (both hold every member).
    ``cover=False``: the first-order polytope of :func:`.interval_zoh.zoh_polytope` alone
    (the enclosure before the cover, kept for the comparison in bench/bench_enclosure.py).
    ``integrator`` is the caller's (the vertices are listed with it, by ``_certify_box``)."""
    del integrator
    enclosure = zoh_enclosure(bnum, bden, Ts, field=name)
    box = enclosure.box.theta
    if not any(lo != hi for lo, hi in bnum + bden):
        return box, None
    if not cover:
        return box, ZohCover(n=enclosure.polytope.n, polytopes=(enclosure.polytope,))
    union = zoh_cover(bnum, bden, Ts, field=name)
    box = tuple((max(lo, clo), min(hi, chi))
                for (lo, hi), (clo, chi) in zip(box, union.box(), strict=True))
    return box, union


_Cbox = tuple[list[tuple[Fraction, Fraction]], list[tuple[Fraction, Fraction]]]

_Process = Callable[..., tuple["Counterexample | None", Any, Fraction, list[int]]]
"""How one box of a family is processed on a worker: (ctx, name, loop, integrator, num,
den, deadline) -> (counterexample, outcome, V̄, [re-checks passed, failed])."""


@dataclass(frozen=True, slots=True, kw_only=True)
class _BoxKind:
    """How :func:`_family` reads its boxes: the loop's orders, the integrator flag, the
    module-level function a worker runs on one box, and the note a counterexample gets."""

    na: int
    L: int
    integrator: bool
    process: _Process
    counterexample_note: str


def _continuous_kind(den: list[tuple[Fraction, Fraction]]) -> _BoxKind:
    """A box of continuous coefficients: members enclosed through their ZOH."""
    n = len(den) - 1
    return _BoxKind(na=n, L=n,
                    integrator=den[-1] == (0, 0),  # every member has a pole at s = 0: A_t(1) = 0
                    process=_process_box,
                    counterexample_note="the counterexample's coefficients are its 60-digit ZOH "
                    "values (relative error <= 1e-45, far below its margin rho - 1)")


@dataclass(frozen=True, slots=True, kw_only=True)
class _BoxItem:
    """One box of a family as a work item; the family's context reaches a worker once
    (the session's ``shared``: the context, the set's name, its loop, the integrator flag)."""

    num: list[tuple[Fraction, Fraction]]
    den: list[tuple[Fraction, Fraction]]
    deadline: PortableDeadline | None = None


def _run_box(shared: tuple[_Context, str, LureLoop, bool, _Process], item: _BoxItem,
             ) -> tuple[Counterexample | None, Any, Fraction, list[int]]:
    """A worker's call: the box kind's processing (:func:`_process_box` for a continuous
    box, :func:`_process_theta_box` for a θ box) of one box, the deadline on the worker's
    clock."""
    ctx, name, loop, integrator, process = shared
    deadline = None if item.deadline is None else item.deadline.local()
    return process(ctx, name, loop, integrator, item.num, item.den, deadline)


def _family(ctx: _Context, name: str, num: list[tuple[Fraction, Fraction]],
            den: list[tuple[Fraction, Fraction]], kind: SetKind, max_boxes: int,
            counters: list[int], refine: int = 0, executor: Executor | None = None,
            deadline: Deadline | None = None, progress: ProgressCallback | None = None,
            unit: str = "", box_kind: _BoxKind | None = None) -> SetResult:
    """Branch and bound over the continuous box as a work queue; then refine the loosest
    certified boxes.  At most ``max_boxes`` boxes are solved (at least the whole box);
    past ``deadline`` no box is started or split, the boxes decided are kept and the rest
    are inconclusive.

    A box is known by its path of splits (``""`` the whole box, ``"01"`` the upper half of
    its lower half).  The run is that of a serial breadth-first search: boxes are taken in
    the order of their ids (by length, then lexicographically), and each decision (keep,
    split, stop) is made from the boxes taken before.  Meanwhile ``executor``'s workers
    (default: serial) solve the boxes queued and, when one is idle, the children a box
    still running would get if it fails (:class:`~slidecert.executor.WorkQueue`): a box's
    result depends on the box alone, so the result is the serial run's, byte for byte,
    on any executor.  ``progress`` is called after each box with the worst certified
    |y - y_m| bound so far (in ``unit``).

    ``box_kind``: how the boxes are read (:class:`_BoxKind`); default a continuous box,
    ``num`` and ``den`` its intervals.  For a θ box (:func:`_discrete_family`) ``num`` and
    ``den`` are the intervals of (a_1..a_na) and (c_1..c_L); the splitting, the budget,
    the refinement and the work queue are the same."""
    bk = box_kind or _continuous_kind(den)
    na, L, integrator = bk.na, bk.L, bk.integrator
    stopped = False  # the deadline stopped a box or the search
    notes: list[str] = []
    loop = lure_loop(ctx.nominal, ctx.design, ctx.law, na, L)  # once for every box
    boxes: dict[str, _Cbox] = {"": (num, den)}
    until = (None if deadline is None or not math.isfinite(deadline.at)
             else deadline.at + _GRACE)
    queue: deque[str] = deque([""])  # ids created, not yet taken (breadth first)
    leaves: list[tuple[_Cbox, Any, Fraction, bool, str]] = []  # (box, result, V, refinable, id)
    undecided: list[_Cbox] = []
    created = 1  # boxes created (each is solved once): the budget max_boxes counts these
    taken = 0

    def children(bid: str) -> list[str]:
        kids = [bid + "0", bid + "1"]
        if kids[0] not in boxes:
            boxes.update(zip(kids, _split(*boxes[bid]), strict=True))
        return kids

    def splittable(bid: str) -> bool:
        bnum, bden = boxes[bid]
        return any(lo != hi for lo, hi in bnum + bden)

    def item(bid: str) -> _BoxItem:
        return _BoxItem(num=boxes[bid][0], den=boxes[bid][1], deadline=PortableDeadline.of(deadline))

    def search_hints(head: str) -> Iterator[tuple[str, _BoxItem]]:
        """The box taken next and the queue (each is solved unless a counterexample or the
        deadline ends the run), then the children boxes would get if they all failed,
        breadth first, within the budget (speculative: they start on idle workers only)."""
        level = [head, *queue]
        yield from ((b, item(b)) for b in level)
        budget_left = max_boxes - created
        while level and budget_left >= 2:
            nxt: list[str] = []
            for b in level:
                if budget_left < 2:
                    break
                if splittable(b):
                    budget_left -= 2
                    kids = children(b)
                    nxt += kids
                    yield from ((k, item(k)) for k in kids)
            level = nxt

    def refine_hints(order: list[int], budget_left: int, steps: int) -> Iterator[tuple[str, _BoxItem]]:
        """The children of the loosest refinable leaf, then those of the next loosest."""
        for j in order:
            if budget_left < 2 or steps < 1:
                return
            bid = leaves[j][4]
            if splittable(bid):
                budget_left -= 2
                steps -= 1
                yield from ((k, item(k)) for k in children(bid))

    def take(bid: str) -> tuple[Counterexample | None, Any, Fraction]:
        nonlocal taken
        r = work.take(bid, item(bid), until)
        taken += 1
        if r is NOT_BACK:  # its worker did not return by the deadline and the grace
            return None, _STOPPED, Fraction(0)
        ce, res, V, cnt = r
        counters[0] += cnt[0]
        counters[1] += cnt[1]
        return ce, res, V

    def report(finished: bool = False) -> None:
        if progress is None:
            return
        e = max((leaf[1].tracking_error for leaf in leaves), default=None)
        progress(ProgressEvent(task=f"{kind.value} {name!r}", done=taken,
                               total=taken + len(queue),
                               best=None if e is None else f"|y - y_m| <= {float(e):.4g} {unit}",
                               finished=finished))

    session = (executor or SerialExecutor()).session(_run_box, (ctx, name, loop, integrator,
                                                               bk.process))
    try:
        work = WorkQueue(session)
        while queue:
            bid = queue.popleft()
            expired = budget.expired(deadline)
            if expired and not work.started(bid):  # not started before the deadline
                stopped = True
                undecided.append(boxes[bid])
                continue
            work.want([] if expired else search_hints(bid))
            ce, res, V = take(bid)
            report()
            if ce is not None:
                notes.append(bk.counterexample_note)
                return SetResult(name=name, kind=kind, verdict=Verdict.REFUTED,
                                 certified=len(leaves), refuted=1,
                                 inconclusive=len(undecided) + len(queue),
                                 s_ultimate=None, tracking_error=None, V_bar=None,
                                 counterexample=ce, notes=tuple(notes),
                                 time_limit_reached=stopped)
            if res.rechecked:
                leaves.append((boxes[bid], res, V, True, bid))
                continue
            if res.stopped or budget.expired(deadline):  # undecided, and not split
                stopped = True
                undecided.append(boxes[bid])
                continue
            # the budget of a serial run: boxes created (solved or queued) plus the two children
            if splittable(bid) and created + 2 <= max_boxes:
                queue.extend(children(bid))
                created += 2
            else:
                undecided.append(boxes[bid])
                notes.append(f"a box was left undecided: {res.detail}")
        # refinement: split the certified box with the largest bound while the budget allows;
        # the parent's certificate stays valid if a child fails
        refined = 0
        while not undecided and created + 2 <= max_boxes and (refined < refine or (
                ctx.drive and 0 < refine and refined < refine + DRIVE_REFINE
                and _loosest_is_drive(leaves))):
            if budget.expired(deadline):
                stopped = True
                notes.append("the time limit stopped the refinement (every box was already "
                             "certified; the bound is that of the boxes refined so far)")
                break
            refined += 1
            refinable = [i for i, leaf in enumerate(leaves) if leaf[3]]
            if not refinable:
                break
            i = max(refinable, key=lambda j: leaves[j][1].tracking_error)
            cbox, parent, Vp, _, bid = leaves[i]
            if not splittable(bid):
                leaves[i] = (cbox, parent, Vp, False, bid)
                continue
            order = sorted(refinable, key=lambda j: -leaves[j][1].tracking_error)  # i first
            work.want(refine_hints(order, max_boxes - created, refine - refined + 1))
            kid_ids = children(bid)
            kids = [(k, *take(k)) for k in kid_ids]
            created += 2
            report()
            if (all(ce is None and res.rechecked for _, ce, res, _ in kids)
                    and (max(res.tracking_error for _, _, res, _ in kids) < parent.tracking_error
                         or (ctx.drive  # a box certified as its two halves: they are its kids
                             and max(res.tracking_error for _, _, res, _ in kids)
                             <= parent.tracking_error))):
                leaves[i:i + 1] = [(boxes[k], res, V, True, k) for k, _, res, V in kids]
            else:
                leaves[i] = (cbox, parent, Vp, False, bid)
        # |u| refinement: the family's |u| bound is its largest box's; split that box
        u_tried: set[str] = set()
        u_steps = 0
        while (not undecided and not stopped and refine > 0 and u_steps < U_REFINE
               and created + 2 <= max_boxes and leaves
               and all(leaf[1].u_bound is not None for leaf in leaves)):
            if budget.expired(deadline):
                stopped = True
                notes.append("the time limit stopped the refinement (every box was already "
                             "certified; the bound is that of the boxes refined so far)")
                break
            i = max(range(len(leaves)), key=lambda j: leaves[j][1].u_bound)
            cbox, parent, Vp, flag, bid = leaves[i]
            if bid in u_tried or not splittable(bid):
                break  # the largest |u| box cannot be improved: neither can the family's
            u_tried.add(bid)
            u_steps += 1
            work.want((k, item(k)) for k in children(bid))
            kid_ids = children(bid)
            kids = [(k, *take(k)) for k in kid_ids]
            created += 2
            report()
            e_family = max(leaf[1].tracking_error for leaf in leaves)
            if (all(ce is None and res.rechecked and res.u_bound is not None
                    for _, ce, res, _ in kids)
                    # <=: a box certified as its two halves (a retry) has their bound, and
                    # the split that can improve it is then a half's
                    and max(res.u_bound for _, _, res, _ in kids) <= parent.u_bound
                    and max(res.tracking_error for _, _, res, _ in kids) <= e_family):
                leaves[i:i + 1] = [(boxes[k], res, V, flag, k) for k, _, res, V in kids]
    finally:
        session.close(abandon=True)  # what still runs was speculative (or an error unwinds)
        report(finished=True)
    if stopped and undecided:
        assert deadline is not None
        notes.append(budget.note(deadline))
    total = _volume(num, den)
    covered = sum((_volume(*leaf[0]) for leaf in leaves), Fraction(0))
    if undecided:
        notes.append(f"certified share of the box: {float(covered / total):.1%}" if total
                     else "certified share of the box: 0")
    verdict = Verdict.CERTIFIED if not undecided else Verdict.INCONCLUSIVE
    e_max = max((leaf[1].tracking_error for leaf in leaves), default=None)
    s_max = max((leaf[1].s_bound for leaf in leaves), default=None)
    v_max = max((leaf[2] for leaf in leaves), default=None)
    ok = verdict is Verdict.CERTIFIED
    u_leaves = [leaf[1].u_bound for leaf in leaves]
    u_max = (max(u for u in u_leaves if u is not None)
             if ok and u_leaves and all(u is not None for u in u_leaves) else None)
    if ok and u_max is None:
        notes.append("no |u| bound: a certified box has none")
    by: dict[SetMethod, int] = {}
    for leaf in leaves:
        method = leaf[1].method
        assert method is not None  # a leaf is a certified box
        by[method] = by.get(method, 0) + 1
    if by.get(SetMethod.DRIVE):
        notes.append(f"{by[SetMethod.DRIVE]} of {len(leaves)} certified boxes by the known drive "
                     "(the centre loop's response to the members' own v, a second-order "
                     "remainder; Lyapunov matrix checked exactly)")
    if by.get(SetMethod.REACHING):
        notes.append(f"{by[SetMethod.REACHING]} of {len(leaves)} certified boxes by the reaching "
                     "certificate (runs may leave the boundary layer; looser bounds)")
    return SetResult(name=name, kind=kind, verdict=verdict, certified=len(leaves), refuted=0,
                     inconclusive=len(undecided), s_ultimate=s_max if ok else None,
                     tracking_error=e_max if ok else None, V_bar=v_max, counterexample=None,
                     notes=tuple(dict.fromkeys(notes)), certified_by=by,
                     time_limit_reached=stopped, u_bound=u_max)


def _floor_scale(kind: str, y_m: np.ndarray) -> float:
    """The scale of :data:`V_FLOOR`: max |y_m| for the paper's ellipse (as it always was);
    for the other kinds max |y_m(k) - y_m(k-1)| (y_m(-1) = 0), which a ramp's or a held
    step's size does not inflate (max |y_m| made the floor 19x the proved V̄ of a 120 um
    ramp on the paper's small family, and the bound 14x looser)."""
    if kind == "ellipse" or not len(y_m):
        return float(np.max(np.abs(y_m))) if len(y_m) else 0.0
    return float(np.max(np.abs(np.diff(y_m, prepend=0.0))))


def _discrete_plant(ctx: _Context, name: str, plant: Plant, counters: list[int],
                    deadline: Deadline | None = None) -> SetResult:
    """An explicit plant given by exact discrete coefficients: a one-point box."""
    na, L = plant.n, plant.n + plant.d - 1 + 0
    L = max(L, plant.d + plant.m)
    theta = _theta_of(plant.A, plant.B, plant.d, L)
    loop = lure_loop(ctx.nominal, ctx.design, ctx.law, na, L)
    ce = _member_check(ctx, loop, name, theta, None, None)
    if ce is not None:
        return SetResult(name=name, kind=SetKind.PLANT, verdict=Verdict.REFUTED, certified=0,
                         refuted=1, inconclusive=0, s_ultimate=None, tracking_error=None,
                         V_bar=None, counterexample=ce)
    box = tuple((t, t) for t in theta)
    res, V = ((_STOPPED, Fraction(0)) if budget.expired(deadline) else
              _certify_box(ctx, loop, box, sum(plant.A, Fraction(0)) == 0, counters,
                           deadline=deadline))
    if res.stopped:
        assert deadline is not None
        return SetResult(name=name, kind=SetKind.PLANT, verdict=Verdict.INCONCLUSIVE, certified=0,
                         refuted=0, inconclusive=1, s_ultimate=None, tracking_error=None,
                         V_bar=None, counterexample=None, notes=(budget.note(deadline),),
                         time_limit_reached=True)
    if res.rechecked:
        return SetResult(name=name, kind=SetKind.PLANT, verdict=Verdict.CERTIFIED, certified=1,
                         refuted=0, inconclusive=0, s_ultimate=res.s_bound,
                         tracking_error=res.tracking_error, V_bar=V, counterexample=None,
                         certified_by={} if res.method is None else {res.method: 1},
                         u_bound=res.u_bound)
    return SetResult(name=name, kind=SetKind.PLANT, verdict=Verdict.INCONCLUSIVE, certified=0,
                     refuted=0, inconclusive=1, s_ultimate=None, tracking_error=None, V_bar=V,
                     counterexample=None, notes=(f"LMIs: {res.detail}",))


def certify_lmi(spec: Spec, *, controller: Law | str = Law.ROBUST, max_boxes: int = MAX_BOXES,
                refine: int = REFINE, include_plants: bool = True,
                include_families: bool = True, time_limit: float = TIME_LIMIT,
                drive: bool = True, parameter_boxes: bool = True,
                executor: Executor | str | None = None,
                progress: ProgressCallback | None = None) -> LmiCertificate:
    """The LMI certificate of every true plant and family of ``spec`` for one law.

    ``max_boxes``: boxes solved per family (>= 1); ``time_limit``: the wall-time budget in
    seconds of the whole call (finite, > 0; default :data:`TIME_LIMIT`): when it runs out
    the branch and bound stops, the boxes decided so far are kept, the others are
    inconclusive and the sets stopped say so (``time_limit_reached``, a note).
    ``executor``: where the families' boxes are solved, an open
    :class:`~slidecert.executor.Executor` or an address (``"serial"``, ``"processes:2"``,
    ``"local:2"``, ``"tcp://host:8786"``); default the one of an enclosing
    :func:`slidecert.executor.using`, else ``SLIDECERT_SCHEDULER``, else local processes.
    The result does not depend on it.  ``progress`` is called after each box of a set
    with a :class:`~slidecert.vocabulary.progress.ProgressEvent`.  ``drive``: each box is
    first given the known-drive bound of :mod:`.drive` (the centre loop's exact response
    to the member's own reference input plus a small-gain remainder; certified by
    :data:`SetMethod.DRIVE`), and the LMIs only where it does not apply; ``drive=False``
    is the previous path (the LMIs alone).  ``parameter_boxes``: a parameter family whose
    coefficient box is larger than its members (:attr:`Family.box_is_members` false: a
    lag, a parameter in several coefficients) is split in its parameters' box
    (:mod:`.parameter_family`); False is the previous path (its coefficient box split,
    a refutation re-checked at the parameters' corners by :func:`_member_refutation`).
    """
    deadline = Deadline.after(budget.check_time_limit(time_limit))
    if isinstance(max_boxes, bool) or not isinstance(max_boxes, int) or max_boxes < 1:
        raise SpecError("max_boxes", f"max_boxes={max_boxes!r} must be an integer >= 1 "
                        "(boxes solved per family)")
    law = Law.parse(controller)
    nominal: Plant = spec.plant
    if (nominal.Ts is None and include_families
            and any(not isinstance(f, DiscreteFamily) for f in spec.families)):
        raise SpecError("plant.Ts", "continuous families (ZOH) need the nominal plant's Ts")
    families = include_families and bool(spec.families)
    # (Ctrl-C included) each family's session stops its workers, and an executor opened
    # here (a LocalCluster) is stopped when the block ends; opened before the reference
    # enclosure so that its workers start meanwhile
    with (executor_for(executor, work="boxes") if families else contextlib.nullcontext()) as ex:
        if ex is not None:
            ex.warm()
        # (24) previews y_m(k+d): past the run the formula goes on, samples hold their last value
        y_m = reference_signal(spec.reference, spec.reference.steps + nominal.d)
        y_m.setflags(write=False)  # held by the frozen context
        enc = reference_enclosure(nominal, y_m, spec.design)
        ctx = _Context(nominal=nominal, design=spec.design, law=law,
                       Ts=nominal.Ts if nominal.Ts is not None else Fraction(0), y_m=y_m,
                       enc=enc, y_max=float(np.max(np.abs(y_m))), dist=spec.disturbance,
                       u0=u0_sup(enc), drive=drive,
                       floor_scale=_floor_scale(spec.reference.kind, y_m))
        counters = [0, 0]
        sets: list[SetResult] = []
        if include_plants:
            for tp in spec.plants:
                pl = tp.plant
                if pl.continuous_num is not None and pl.continuous_den is not None:
                    sets.append(_family(ctx, tp.name, [(c, c) for c in pl.continuous_num],
                                        [(c, c) for c in pl.continuous_den], SetKind.PLANT, 1, counters,
                                        deadline=deadline, progress=progress,
                                        unit=spec.reference.unit))
                else:
                    sets.append(_discrete_plant(ctx, tp.name, pl, counters, deadline))
        if families:
            for i, fam in enumerate(spec.families):
                if isinstance(fam, DiscreteFamily):  # a box of θ already: no ZOH
                    from slidecert.analysis.lmi.theta_family import discrete_family

                    sets.append(discrete_family(ctx, fam, max_boxes, counters, refine, ex,
                                                deadline, progress, spec.reference.unit))
                    continue
                try:
                    if parameter_boxes and not fam.box_is_members:
                        from slidecert.analysis.lmi.parameter_family import parameter_family

                        res = parameter_family(ctx, fam, max_boxes, counters, refine, ex,
                                               deadline, progress, spec.reference.unit)
                    else:
                        res = _family(ctx, fam.name, list(fam.num), list(fam.den),
                                      SetKind.FAMILY, max_boxes, counters, refine, ex,
                                      deadline, progress, spec.reference.unit)
                    if res.verdict is Verdict.REFUTED and not fam.box_is_members \
                            and not parameter_boxes:
                        res = _member_refutation(ctx, fam, res)
                    if fam.parameters:
                        note = (_PARAMETER_BOX_NOTE if parameter_boxes and not fam.box_is_members
                                else _PARAMETER_NOTE)
                        res = dataclasses.replace(res, notes=res.notes + (note,))
                    sets.append(res)
                except ZohRefused as exc:  # a member outside what the exact ZOH handles
                    raise SpecError(f"families[{i}].continuous.den", f"a member of family "
                                    f"{fam.name!r}: {exc}") from None
    if any(s.verdict is Verdict.REFUTED for s in sets):
        verdict = Verdict.REFUTED
    elif sets and all(s.verdict is Verdict.CERTIFIED for s in sets):
        verdict = Verdict.CERTIFIED
    else:
        verdict = Verdict.INCONCLUSIVE
    notes = ["bounds hold at every step of the spec's run from rest (x(0) = 0), in "
             f"{spec.reference.unit}; V̄ >= sup |A_t y_m - C_t u°| is proved (u° in interval "
             "arithmetic, the float reference samples taken as exact)"]
    if spec.disturbance.active:
        notes.append(f"with the [disturbance] |w| <= {float(spec.disturbance.W):g} on the plant "
                     f"input and |n| <= {float(spec.disturbance.N):g} {spec.reference.unit} on "
                     "the measured output: V̄ bounds v - C_t w - A_t n, and the bounds are on "
                     "the true y - y_m and s (the measured ones plus N, ||D1||_1 N)")
    notes.append("u_bound bounds the controller's output u = u° + ũ (sup |u°| proved, |ũ| "
                 "from the box's certificate: ellipsoid or known drive); the plant input "
                 "u + w is within W of it")
    if law is Law.ROBUST:
        notes.append("(28) outside the boundary layer has an eigenvalue 1 (s(k+d) = s(k) - K "
                     "sgn s, (43)): the global sector fails; the region |s - G x| <= Phi is used, "
                     "and a box it cannot certify gets the reaching certificate (an ellipsoid "
                     "for the loop without its offset mode, and the pull K sgn s on the offset)")
    reached = any(s.time_limit_reached for s in sets)
    if reached:
        notes.append(budget.note(deadline))
    return LmiCertificate(method="lmi", controller=law, verdict=verdict,
                          unit=spec.reference.unit, sets=tuple(sets),
                          exact_rechecked=counters[0], exact_failed=counters[1],
                          notes=tuple(notes), time_limit=deadline.seconds,
                          time_limit_reached=reached)

