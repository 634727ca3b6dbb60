"""The Monte-Carlo sweep of ``simulate --monte-carlo`` as work items on an executor.

The N members are split across the families (in proportion to ``samples``,
:func:`~slidecert.sim.families.allocate`) and each family's share into batches of at
most ``chunk`` members, in a fixed order (family, then batch).  Batch i draws its
members and its random η from its own stream, child i of
``numpy.random.SeedSequence(seed).spawn(batches)``, so the members, and the whole
result, do not depend on the executor, on the number of workers, or on which worker
ran which batch.  A batch is drawn, discretised (ZOH; a discrete family's members are
drawn in its θ box and run as they are) and run under every law on its worker; only its
statistics and drawn coefficients come back, and the spec's context (the controller, the
reference) reaches each worker once.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from slidecert.analysis.model.spec import DiscreteFamily, Family, PlantFamily
from slidecert.errors import SpecError
from slidecert.executor import NOT_BACK, Executor, WorkQueue, executor_for
from slidecert.limits import Deadline
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback, ProgressEvent

from .batch import run_batch
from .controller import ControllerCoefficients
from .disturbance import Exogenous
from .eta import Eta
from .families import allocate, uniform_coefficients, uniform_theta, zoh_batch

__all__ = ["Context", "MemberBatch", "Part", "Runs", "batches", "monte_carlo_runs", "run_batch_item"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Context:
    """What every batch shares (sent to each worker once)."""

    coefficients: ControllerCoefficients
    laws: tuple[Law, ...]
    y_m: np.ndarray  # T + d samples
    sigma: float
    y_bound: float
    steady_start: int
    eta: Eta
    Ts: float  # 0.0 when every family is discrete (no ZOH)
    families: tuple[PlantFamily, ...]
    exogenous: Exogenous = field(default_factory=Exogenous)  # w, n (own seed per batch)


@dataclass(frozen=True, slots=True, kw_only=True)
class MemberBatch:
    """One work item: ``count`` members of family ``family`` from stream ``seed``."""

    index: int
    family: int
    count: int
    seed: np.random.SeedSequence


@dataclass(frozen=True, slots=True, kw_only=True)
class Part:
    """What a batch sends back: per law (P, NSTATS) statistics and divergence steps."""

    stats: np.ndarray  # (laws, P, NSTATS)
    diverged_at: np.ndarray  # (laws, P)
    num: np.ndarray  # (P, deg num + 1); (P, 0) for a discrete family
    den: np.ndarray  # (P, deg den + 1)
    A: np.ndarray | None = None  # (P, n + 1) drawn A of a discrete family (ascending in z^-1)
    B: np.ndarray | None = None  # (P, m + 1)


@dataclass(frozen=True, slots=True, kw_only=True)
class Runs:
    """Every member of the sweep, in batch order (family, then batch)."""

    family: np.ndarray  # (N,) index into the families
    num: np.ndarray  # (N, max deg num + 1), zero-padded on the left (descending powers)
    den: np.ndarray
    stats: np.ndarray  # (laws, N, NSTATS)
    diverged_at: np.ndarray  # (laws, N)
    A: np.ndarray | None = None  # (N, max n + 1) of the discrete members, zero-padded on the
    B: np.ndarray | None = None  # right (ascending powers); zero rows elsewhere; None: none


def batches(families: Sequence[PlantFamily], total: int, chunk: int, seed: int) -> list[MemberBatch]:
    """The sweep's work items: each family's share in batches of at most ``chunk``."""
    shape = [(i, min(chunk, cnt - lo)) for i, cnt in enumerate(allocate(families, total))
             for lo in range(0, cnt, chunk)]
    seeds = np.random.SeedSequence(seed).spawn(len(shape))
    return [MemberBatch(index=k, family=i, count=n, seed=ss)
            for k, ((i, n), ss) in enumerate(zip(shape, seeds, strict=True))]


def run_batch_item(ctx: Context, item: MemberBatch) -> Part:
    """A worker's call: draw the batch's members, discretise them, run every law."""
    draw_seed, eta_seed, dist_seed = item.seed.spawn(3)  # the first two as before
    fam = ctx.families[item.family]
    A = B = None
    if isinstance(fam, DiscreteFamily):  # the drawn θ is the member (no ZOH)
        a, c = uniform_theta(fam, item.count, np.random.default_rng(draw_seed))
        num = den = np.zeros((item.count, 0))
        A = np.hstack((np.ones((item.count, 1)), a[:, :fam.n]))
        B = c[:, fam.d - 1:fam.d + fam.m]
    else:
        num, den = uniform_coefficients(fam, item.count, np.random.default_rng(draw_seed))
        a, c = zoh_batch(num, den, ctx.Ts)
    eta = dataclasses.replace(ctx.eta, seed=int(eta_seed.generate_state(1, np.uint64)[0]))
    exo = dataclasses.replace(ctx.exogenous, seed=int(dist_seed.generate_state(1, np.uint64)[0]))
    stats, diverged_at = [], []
    for law in ctx.laws:
        b = run_batch(ctx.coefficients, a, c, law, ctx.y_m, sigma=ctx.sigma,
                      y_bound=ctx.y_bound, steady_start=ctx.steady_start, eta=eta,
                      exogenous=exo)
        stats.append(b.stats)
        diverged_at.append(b.diverged_at)
    return Part(stats=np.stack(stats), diverged_at=np.stack(diverged_at), num=num, den=den,
                A=A, B=B)


def _pad(x: np.ndarray, width: int) -> np.ndarray:
    out = np.zeros((x.shape[0], width))
    out[:, width - x.shape[1]:] = x
    return out


def _pad_right(x: np.ndarray | None, width: int, rows: int) -> np.ndarray:
    """Ascending coefficients zero-padded on the right to ``width`` (zero rows for None)."""
    out = np.zeros((rows, width))
    if x is not None:
        out[:, :x.shape[1]] = x
    return out


def monte_carlo_runs(ctx: Context, total: int, seed: int, chunk: int, *,
                     deadline: Deadline | None = None, executor: Executor | str | None = None,
                     progress: ProgressCallback | None = None, unit: str = "") -> Runs:
    """Run ``total`` members drawn from ``ctx.families`` under every law of ``ctx``.

    ``deadline`` is checked before each batch is taken (its ``check`` raises
    :class:`~slidecert.limits.TimeLimitReached`); ``executor`` as in
    :func:`slidecert.executor.executor_for` (default: this process, the kernel's
    threads use every core); ``progress`` is called after each batch with the members
    run so far and the worst steady-state peak |e| among those that did not diverge."""
    if not ctx.families:
        raise SpecError("families", "--monte-carlo needs at least one [[families]] table in the "
                        "spec (name, samples, continuous = { num, den } with [lo, hi] intervals); "
                        "none is given, and slidecert does not invent plant uncertainty")
    if total < 1:
        raise SpecError("monte_carlo", f"monte_carlo={total} must be >= 1")
    items = batches(ctx.families, total, chunk, seed)
    until = None if deadline is None or not math.isfinite(deadline.at) else deadline.at
    parts: list[Part] = []
    done, worst = 0, -math.inf
    with executor_for(executor, work="monte-carlo") as ex, ex.session(run_batch_item, ctx) as session:
        work = WorkQueue(session)
        for k, item in enumerate(items):
            if deadline is not None:
                deadline.check(f"Monte-Carlo: {done} of {total} members run, nothing is "
                               "concluded from a partial sweep")
            work.want((b.index, b) for b in items[k:])
            part = work.take(item.index, item, until)
            if part is NOT_BACK:
                assert deadline is not None
                deadline.check(f"Monte-Carlo: {done} of {total} members run, nothing is "
                               "concluded from a partial sweep")
            parts.append(part)
            done += item.count
            ok = part.diverged_at < 0
            if ok.any():
                worst = max(worst, float(np.max(part.stats[:, :, 1][ok])))
            if progress is not None:
                progress(ProgressEvent(task="Monte-Carlo", done=done, total=total,
                                       best=(f"worst peak |e| {worst:.4g} {unit}"
                                             if math.isfinite(worst) else None),
                                       finished=done == total))
    nmax = max((len(f.num) for f in ctx.families if isinstance(f, Family)), default=0)
    dmax = max((len(f.den) for f in ctx.families if isinstance(f, Family)), default=0)
    discrete = [f for f in ctx.families if isinstance(f, DiscreteFamily)]
    A = B = None
    if discrete:
        widths = (max(f.n + 1 for f in discrete), max(f.m + 1 for f in discrete))
        A, B = (np.concatenate([_pad_right(getattr(p, key), w, p.num.shape[0]) for p in parts])
                for key, w in zip(("A", "B"), widths, strict=True))
    runs = Runs(family=np.concatenate([np.full(it.count, it.family, dtype=np.int64) for it in items]),
                num=np.concatenate([_pad(p.num, nmax) for p in parts]),
                den=np.concatenate([_pad(p.den, dmax) for p in parts]),
                stats=np.concatenate([p.stats for p in parts], axis=1),
                diverged_at=np.concatenate([p.diverged_at for p in parts], axis=1), A=A, B=B)
    for arr in (runs.family, runs.num, runs.den, runs.stats, runs.diverged_at, runs.A, runs.B):
        if arr is not None:
            arr.setflags(write=False)
    return runs
