"""Certified design synthesis (``slidecert design``, issue 16): the best D1, Φ, K, λ.

The objective is the certified worst |y - y_m| over every plant set of the spec
(``[[plants]]`` and ``[[families]]``), each set certified by the LMI certificate
(:func:`~slidecert.analysis.lmi.certificate.certify_lmi`), subject to the optional
certified constraints of the design space (``u_max``, ``s_over_Phi``).  The search:

1. **screen**: a global derivative-free search (scipy's ``differential_evolution``,
   seeded, a bounded number of evaluations) over the coordinates of
   :mod:`~slidecert.analysis.search.design_params`, minimising the screen's simulated
   worst |e| (:data:`~slidecert.analysis.search.design_screening.Screen`: designs whose
   linear loop is unstable on the nominal, a true plant or a family corner are excluded,
   the others run through the batched kernel over the true plants, the corners and
   Monte-Carlo members).  The simulated worst case is a lower bound of any certified one;
2. **certify** the most promising screened designs (the best :data:`CANDIDATES`, kept
   apart in the coordinates) and the spec's own design, as independent work items on the
   executor (:func:`~slidecert.analysis.search.design_certify.certify_candidate`);
3. **refine** the best certified design by a pattern search on the certified worst bound
   (:data:`REFINE_STEPS` rounds of the 2k neighbours at a shrinking step; a neighbour
   whose simulated worst case is already above the best certified bound is not
   certified: it cannot improve it);
4. **frontier**: for the best :data:`FRONTIER` designs, the certified margin of every
   family (:mod:`~slidecert.analysis.search.design_frontier`).

Under (24) (Φ and K play no part) only D1 is searched; before the search every true
plant is asked whether *some* D1 makes the loop of (24) stable on it
(:func:`slidecert.analysis.search.d1_stability.d1_stabilizability`, when installed): a
plant proved not stabilisable ends the search with that proof.

Every design returned (``best``, each frontier point) carries its certificate, whose
boxes were re-checked exactly; the result depends on the executor only through the time
it takes (the candidates' certificates are those of a serial run).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from slidecert.analysis.lmi.budget import Deadline, check_time_limit
from slidecert.analysis.lmi.certificate import LmiCertificate
from slidecert.analysis.model.design import Design
from slidecert.analysis.model.design_space import DesignSpace, default_design_space
from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.design_certify import (
    CANDIDATE_SECONDS,
    CandidateItem,
    certified_design,
    certify_candidate,
    constraint_failure,
)
from slidecert.analysis.search.design_frontier import MarginItem, design_points, margin_of, pareto
from slidecert.analysis.search.design_params import Coordinates
from slidecert.analysis.search.design_result import (
    CertifiedDesign,
    D1Stabilizability,
    DesignResult,
    DesignStatus,
    FrontierPoint,
)
from slidecert.analysis.search.design_screening import Screen, Screening
from slidecert.executor import NOT_BACK, Executor, PortableDeadline, WorkQueue, executor_for
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent

__all__ = ["CANDIDATES", "EVALUATIONS", "FRONTIER", "REFINE_STEPS", "TIME_LIMIT", "design_search"]

TIME_LIMIT = 1200.0
"""Default wall-time budget (s) of the whole search."""
EVALUATIONS = 1500
"""Screen evaluations of the global search (each a few ms: the eigenvalues and one
batched run of the true plants, the corners and 32 members per family)."""
POPSIZE = 15
"""Population of the differential evolution, per coordinate."""
CANDIDATES = 4
"""Screened designs given to the certificate (besides the spec's own)."""
SEPARATION = 0.05
"""Smallest distance (in the unit box) between two candidates certified."""
REFINE_STEPS = 1
"""Rounds of the pattern search on the certified bound."""
NEIGHBOURS = 4
"""Neighbours certified per round (those with the best screen value; the 2k of a round
cost 2k certificates, the largest part of the run)."""
STEP = 0.04
"""First step of the pattern search (unit box)."""
FRONTIER = 2
"""Designs whose robustness frontier is computed."""
MARGIN_SECONDS = 120.0
"""Most seconds of one (design, family) margin."""
_PENALTY = 1e6
"""Screen value of an excluded design (plus its spectral radius, so that the global
search is pulled toward stable loops)."""
_GRACE = 2.0
"""Seconds past the deadline the search waits for certificates on workers."""


@dataclass(slots=True)
class _State:
    """What the search has seen: screened designs, certified ones, counts."""

    screened: dict[Design, Screening] = field(default_factory=dict)
    order: list[tuple[float, Design, np.ndarray]] = field(default_factory=list)
    certified: dict[Design, CertifiedDesign] = field(default_factory=dict)
    failures: dict[Design, str] = field(default_factory=dict)
    stopped: int = 0  # candidate certificates their own time cap stopped
    time_limit: bool = False
    notes: list[str] = field(default_factory=list)


def _value(s: Screening, design: Design, space: DesignSpace) -> float:
    """The screening objective: simulated worst |e|, penalised outside the constraints."""
    if s.excluded:
        return _PENALTY + s.spectral_radius
    v = s.value
    if space.K is not None and not space.K[0] <= design.K <= space.K[1]:
        lo, hi = (float(k) for k in space.K)
        k = float(design.K)
        v += _PENALTY * (max(lo - k, k - hi, 0.0) / hi + 1e-3)
    if space.u_max is not None and s.u_peak > float(space.u_max):
        v += s.error * (s.u_peak / float(space.u_max))  # infeasible: worse than any feasible
        v += _PENALTY / 10
    if space.s_over_Phi is not None and s.s_peak > float(space.s_over_Phi * design.Phi):
        v += _PENALTY / 10 + s.s_peak / float(design.Phi)
    return v


def _stabilizability(spec: Spec, degree: int, seconds: float, notes: list[str]
                     ) -> tuple[D1Stabilizability, ...]:
    """(24): whether some D1 makes each non-nominal true plant's loop stable (lazy import:
    the module may be absent, then nothing is decided and a note says so)."""
    try:
        from slidecert.analysis.search.d1_stability import (  # type: ignore[import-not-found, unused-ignore]
            d1_stabilizability,
        )
    except ImportError:
        notes.append("whether some D1 stabilises (24) on each true plant was not decided "
                     "(slidecert.analysis.search.d1_stability is not installed)")
        return ()
    out: list[D1Stabilizability] = []
    plants = [tp for tp in spec.plants if not tp.is_nominal]
    for tp in plants:
        res: D1Stabilizability = d1_stabilizability(spec.plant, tp.plant, tp.name, degree=degree,
                                                    time_limit=max(seconds / max(len(plants), 1), 1.0))
        out.append(res)
    return tuple(out)


def design_search(spec: Spec, *, screen: Screen,
                  controller: Law | str = Law.ROBUST, time_limit: float = TIME_LIMIT,
                  executor: Executor | str | None = None,
                  progress: ProgressCallback | None = None, evaluations: int = EVALUATIONS,
                  candidates: int = CANDIDATES, refine_steps: int = REFINE_STEPS,
                  frontier: int = FRONTIER, seed: int = 0, boxes: str = "serial",
                  candidate_seconds: float = CANDIDATE_SECONDS) -> DesignResult:
    """The best certified design of ``spec`` under ``controller`` (module docstring).

    Parameters
    ----------
    spec
        A validated spec; its ``design_space`` (default
        :func:`~slidecert.analysis.model.design_space.default_design_space`) bounds the search.
    screen
        The screen of a design under ``controller`` (:class:`slidecert.sim.design_screen.Screener`
        of the spec and the law).
    controller
        ``Law.ROBUST`` (28) or ``Law.PTC`` (24).
    time_limit
        Wall-time budget of the whole search (s); when it runs out the result has status
        ``time limit`` and the best design certified so far.
    executor
        Where the candidates' certificates run (an open executor or an address; default
        :func:`~slidecert.executor.executor_for`'s for boxes).
    progress
        Called with a :class:`~slidecert.vocabulary.progress.ProgressEvent` per stage item.
    evaluations, candidates, refine_steps, frontier, seed
        The budgets: screen evaluations, screened designs certified, pattern-search
        rounds, designs on the frontier; the seed of the global search.
    boxes
        The executor of each candidate's own boxes (``"serial"``: the candidates are the
        parallel items; an address such as ``"processes:2"`` with ``executor="serial"``
        runs the candidates one after the other, each on the workers).
    candidate_seconds
        Cap (s) of one candidate's certificate.
    """
    start = time.monotonic()
    deadline = Deadline.after(check_time_limit(time_limit))
    law = Law.parse(controller)
    space = spec.design_space or default_design_space(spec.plant, spec.design)
    coords = Coordinates(space=space, law=law, Phi=spec.design.Phi, K=spec.design.K)
    state = _State()

    def report(task: str, done: int, total: int | None, best: str | None,
               finished: bool = False) -> None:
        if progress is not None:
            progress(ProgressEvent(task=f"design: {task}", done=done, total=total, best=best,
                                   finished=finished))

    def screened(design: Design) -> Screening:
        got = state.screened.get(design)
        if got is None:
            got = state.screened[design] = screen(design)
        return got

    with executor_for(executor, work="boxes") as ex, \
            ex.session(certify_candidate, (spec, law, boxes)) as session:
        work = WorkQueue(session)
        until = deadline.at + _GRACE if math.isfinite(deadline.at) else None

        def item(design: Design) -> CandidateItem:
            return CandidateItem(design=design, seconds=candidate_seconds,
                                 deadline=PortableDeadline.of(deadline))

        def take(design: Design) -> CertifiedDesign | None:
            if design in state.certified:
                return state.certified[design]
            if deadline.expired() and not work.started(design):
                state.time_limit = True
                return None
            r = work.take(design, item(design), until)
            if r is NOT_BACK:
                state.time_limit = True
                return None
            cert: LmiCertificate = r.value()
            if cert.time_limit_reached:
                if deadline.expired():
                    state.time_limit = True
                else:
                    state.stopped += 1
            cd = certified_design(design, cert)
            state.certified[design] = cd
            why = constraint_failure(cd, space)
            if why:
                state.failures[design] = why
            return cd

        # the spec's own design first: its certificate runs while the screen does
        work.want([(spec.design, item(spec.design))])
        stabilizability: tuple[D1Stabilizability, ...] = ()
        if law is Law.PTC:
            stabilizability = _stabilizability(spec, space.D1_degree,
                                               min(60.0, max(deadline.remaining() / 4, 1.0)),
                                               state.notes)
        proved = [s for s in stabilizability if s.stabilizable is False]
        if proved:
            state.notes += [f"no D1 of degree <= {space.D1_degree} makes (24) stable on "
                            f"{s.plant!r}: {s.proof}" for s in proved]
        else:
            _global_search(coords, space, screened, state, evaluations, seed, deadline, report,
                           [spec.design, *_witnesses(stabilizability, spec.design)])
        paper = take(spec.design)
        chosen = [] if proved else _choose(state, coords, candidates)
        work.want([(d, item(d)) for d in chosen])
        best: CertifiedDesign | None = None if paper is None or spec.design in state.failures else paper
        for i, d in enumerate(chosen):
            if (best is not None and best.worst is not None
                    and _lower(state.screened[d], d, law) >= best.worst):
                continue  # its lower bound already exceeds the best certified bound
            cd = take(d)
            if cd is not None and d not in state.failures and (best is None or _better(cd, best)):
                best = cd
            report("certify", i + 1, len(chosen), _shown(best, spec))
            if state.time_limit:
                break
        report("certify", len(chosen), len(chosen), _shown(best, spec), finished=True)
        if best is not None and not state.time_limit and refine_steps > 0:
            best = _refine(best, coords, screened, take, work, item, state, refine_steps,
                           report, spec)
        points: tuple[FrontierPoint, ...] = ()
        top = _top(state, frontier)
        if top and spec.families and not state.time_limit:
            points = _frontier(spec, law, top, ex, deadline, report, state)
        elif not spec.families:
            state.notes.append("no [[families]]: the robustness frontier (family scaling r) is empty")
    if paper is None:  # the time ran out before even the spec's design was certified
        from slidecert.analysis.lmi.certificate import certify_lmi  # a short, stopped one

        paper = certified_design(spec.design, certify_lmi(spec, controller=law, time_limit=0.01,
                                                          executor="serial"))
    if best is None:
        status = DesignStatus.TIME_LIMIT if state.time_limit else DesignStatus.NONE_FOUND
    else:
        status = DesignStatus.TIME_LIMIT if state.time_limit else DesignStatus.CERTIFIED
    if state.screened and all(sc.excluded for sc in state.screened.values()):
        low = min(state.screened.values(), key=lambda sc: sc.spectral_radius)
        state.notes.append(f"every one of the {len(state.screened)} screened designs was excluded; "
                           f"the smallest largest spectral radius seen is {low.spectral_radius:.6g} "
                           f"({low.reason}) -- evidence from the search, not a proof")
    if spec.design in state.failures:
        state.notes.append(f"the spec's design: {state.failures[spec.design]}")
    if space.u_max is not None and any(not cd.u_bound for cd in state.certified.values()):
        state.notes.append("u_max is set but the LMI certificate gives no certified |u| bound "
                           "(SetResult.u_bound is None): |u| <= u_max cannot be certified, so no "
                           "design meets it")
    if state.stopped:
        state.notes.append(f"{state.stopped} candidate certificate(s) stopped at their cap of "
                           f"{candidate_seconds:g} s (counted as not certified)")
    return DesignResult(status=status, controller=law, unit=spec.reference.unit, best=best,
                        frontier=points, paper_design=paper, screened=len(state.screened),
                        certified=len(state.certified), seconds=time.monotonic() - start,
                        stabilizability=stabilizability, notes=tuple(dict.fromkeys(state.notes)),
                        stopped=state.stopped)


def _witnesses(stab: Sequence[D1Stabilizability], design: Design) -> list[Design]:
    from slidecert.analysis.exact.poly import poly

    return [Design(D1=poly(s.D1), Phi=design.Phi, K=design.K) for s in stab
            if s.stabilizable and s.D1 is not None]


def _lower(s: Screening, design: Design, law: Law) -> float:
    """The screen's lower bound of what the certificate can show (:meth:`Screening.lower_bound`)."""
    return s.lower_bound(None if law is Law.PTC else float(design.Phi))


def _better(a: CertifiedDesign, b: CertifiedDesign) -> bool:
    assert a.worst is not None
    assert b.worst is not None
    return a.worst < b.worst


def _shown(cd: CertifiedDesign | None, spec: Spec) -> str | None:
    if cd is None or cd.worst is None:
        return None
    return f"|e| <= {float(cd.worst):.4g} {spec.reference.unit}"


def _global_search(coords: Coordinates, space: DesignSpace, screened: Callable[[Design], Screening],
                   state: _State, evaluations: int, seed: int, deadline: Deadline,
                   report: Callable[..., None], seeds: Sequence[Design]) -> None:
    """Differential evolution over the unit box on the screen's value (the designs seen
    are kept in ``state.order``)."""
    from scipy.optimize import differential_evolution

    k = coords.dimension
    count = [0]
    best = [math.inf]

    def f(x: np.ndarray) -> float:
        design = coords.design(x)
        if design is None:
            return 2 * _PENALTY
        s = screened(design)
        v = _value(s, design, space)
        state.order.append((v, design, np.array(x, dtype=float)))
        count[0] += 1
        if v < best[0]:
            best[0] = v
        if count[0] % 50 == 0:
            report("screen", count[0], evaluations,
                   None if best[0] >= _PENALTY else f"screened |e| {best[0]:.4g}")
        return v

    for d in seeds:  # the spec's design (and witnesses of (24)) are screened too
        f(coords.point(d))
    if k == 0:
        return
    popsize = max(POPSIZE, 5)
    maxiter = max(1, evaluations // (popsize * k) - 1)

    def stop(intermediate_result: Any) -> bool:
        if deadline.expired():
            state.time_limit = True
            return True
        return count[0] >= evaluations

    x0 = coords.point(seeds[0]) if seeds else None
    differential_evolution(f, [(0.0, 1.0)] * k, rng=seed, maxiter=maxiter, popsize=popsize,
                           tol=0.0, polish=False, init="sobol" if k > 1 else "latinhypercube",
                           x0=x0, callback=stop)
    report("screen", count[0], count[0],
           None if best[0] >= _PENALTY else f"screened |e| {best[0]:.4g}", finished=True)


def _choose(state: _State, coords: Coordinates, n: int) -> list[Design]:
    """The best screened designs (not excluded), at least SEPARATION apart."""
    chosen: list[tuple[Design, np.ndarray]] = []
    for v, d, x in sorted(state.order, key=lambda t: t[0]):
        if len(chosen) >= n or v >= _PENALTY / 10:
            break
        if any(d == c for c, _ in chosen) or any(np.linalg.norm(x - y) < SEPARATION for _, y in chosen):
            continue
        chosen.append((d, x))
    return [d for d, _ in chosen]


def _refine(best: CertifiedDesign, coords: Coordinates, screened: Callable[[Design], Screening],
            take: Callable[[Design], CertifiedDesign | None], work: WorkQueue,
            item: Callable[[Design], CandidateItem], state: _State, steps: int,
            report: Callable[..., None], spec: Spec) -> CertifiedDesign:
    """A pattern search on the certified worst bound from ``best``."""
    h = STEP
    x = coords.point(best.design)
    for step in range(steps):
        neighbours: list[Design] = []
        for i in range(coords.dimension):
            for sign in (1, -1):
                y = x.copy()
                y[i] = min(1.0, max(0.0, y[i] + sign * h))
                d = coords.design(y)
                if d is None or d == best.design or d in neighbours:
                    continue
                s = screened(d)
                assert best.worst is not None
                if s.excluded or _lower(s, d, coords.law) >= float(best.worst):
                    continue  # a lower bound already at or above the bound to beat
                neighbours.append(d)
        neighbours.sort(key=lambda d: state.screened[d].value)
        neighbours = neighbours[:NEIGHBOURS]
        work.want([(d, item(d)) for d in neighbours if d not in state.certified])
        improved = False
        for d in neighbours:
            cd = take(d)
            if state.time_limit:
                return best
            if cd is not None and d not in state.failures and _better(cd, best):
                best, improved = cd, True
        report("refine", step + 1, steps, _shown(best, spec))
        if improved:
            x = coords.point(best.design)
        else:
            h /= 2
    report("refine", steps, steps, _shown(best, spec), finished=True)
    return best


def _top(state: _State, n: int) -> list[CertifiedDesign]:
    ok = [cd for d, cd in state.certified.items() if d not in state.failures and cd.worst is not None]
    ok.sort(key=lambda cd: cd.worst if cd.worst is not None else 0)
    return ok[:n]


def _frontier(spec: Spec, law: Law, top: Sequence[CertifiedDesign], ex: Executor, deadline: Deadline,
              report: Callable[..., None], state: _State) -> tuple[FrontierPoint, ...]:
    """Every (design, family) margin as work items; the Pareto front of their points."""
    items = [MarginItem(index=i, family=j, design=cd.design, seconds=MARGIN_SECONDS,
                        deadline=PortableDeadline.of(deadline))
             for i, cd in enumerate(top) for j in range(len(spec.families))]
    margins: dict[int, list[Any]] = {i: [] for i in range(len(top))}
    until = deadline.at + _GRACE if math.isfinite(deadline.at) else None
    with ex.session(margin_of, (spec, law)) as session:
        work = WorkQueue(session)
        work.want([((it.index, it.family), it) for it in items])
        for n, it in enumerate(items):
            if deadline.expired() and not work.started((it.index, it.family)):
                state.time_limit = True
                break
            m = work.take((it.index, it.family), it, until)
            if m is NOT_BACK:
                state.time_limit = True
                break
            if m.time_limit_reached:
                state.notes.append(f"the margin of family {m.family!r} stopped at its time limit "
                                   f"(r >= {float(m.r_certified):g} certified)")
            margins[it.index].append(m)
            report("frontier", n + 1, len(items), None)
    report("frontier", len(items), len(items), None, finished=True)
    points: list[FrontierPoint] = []
    for i, cd in enumerate(top):
        if len(margins[i]) == len(spec.families):
            points += design_points(cd, margins[i])
    return pareto(points)

