"""All runs of a spec: every (true plant, controller) pair, and an optional Monte-Carlo sweep.

:func:`simulate` -> :class:`SimulationResult` (frozen; the ``slidecert simulate --json``
document is its JSON).  Statistics, in the reference unit:

- ``rms_error``, ``peak_error``: RMS and max |e(k)| = |y(k) - y_m(k)| over the steady
  window (the last ``simulation.steady_revs`` revolutions);
- ``peak_u``: max |u(k)| over the whole run;
- ``max_abs_s_steady``: max |s(k)| over the steady window, and whether it stays below Φ
  (``inside_boundary_layer``; the claim (58));
- ``spectral_radius``: of the loop where it is linear (the robust law: inside the
  boundary layer, (50));
- with the spec's ``[disturbance]`` every run gets an input disturbance and output noise
  (:mod:`.disturbance`; ``disturbance="random"`` by default then, ``"none"`` runs without);
  the errors are the true ones (y, not the measured y + n), ``max_abs_s_steady`` is the
  controller's s, and the Monte-Carlo summaries also give the whole run's worst |e| and
  true |s| (``worst_peak_error_run``, ``worst_abs_s_run``), what the LMI bounds compare with.

``diverged_unexpectedly`` lists the runs (and the Monte-Carlo members, per family and
law) that diverged although the spec does not mark their plant or family
``expect_diverge = true``; ``slidecert simulate`` exits 1 when it is not empty.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import Family, Spec
from slidecert.errors import SpecError
from slidecert.limits import (
    MONTE_CARLO_BYTES_PER_MEMBER_VALUE,
    TRACE_BYTES_PER_STEP,
    Deadline,
    check_memory,
    check_time_limit,
)
from slidecert.vocabulary.laws import Law
from slidecert.vocabulary.progress import ProgressCallback

from .controller import controller_coefficients
from .crosscheck import BoundCheck, CheckStatus
from .crosscheck import crosscheck as check_bounds
from .disturbance import DisturbanceMode, Exogenous
from .eta import Eta, EtaMode
from .families import arx_widths
from .monte_carlo import Context as McContext
from .monte_carlo import Runs, monte_carlo_runs
from .run import Trace, run

if TYPE_CHECKING:  # the chain (sympy) is imported only when a run is cross-checked
    from slidecert.analysis.chain.certificate import Certificate
    from slidecert.executor import Executor

__all__ = ["FamilyWorst", "MonteCarloResult", "MonteCarloSummary", "RunResult", "SimulationResult",
           "lmi_checks", "run_result", "simulate", "whole_run"]

MC_CHUNK = 8192
"""Monte-Carlo members per kernel call (bounds the memory of one call)."""
MC_CHUNK_STEPS = MC_CHUNK * 2500
"""Member-steps per kernel call: a reference longer than 2500 steps runs fewer members
per call, so that one call's memory (random eta is members x steps) and time stay
bounded and the ``--time-limit`` is checked between calls."""


@dataclass(frozen=True, slots=True, kw_only=True)
class RunResult:
    """Summary of one (plant, controller) run."""

    plant: str
    controller: Law
    rms_error: float
    peak_error: float
    peak_u: float
    max_abs_s_steady: float
    inside_boundary_layer: bool
    diverged: bool
    diverged_at: int | None
    spectral_radius: float
    expect_diverge: bool = False  # the spec marks this plant as expected to diverge
    trace: Trace | None = field(default=None, repr=False, compare=False)
    peak_error_run: float = math.nan  # max |y - y_m| over the whole run
    peak_abs_s_run: float = math.nan  # max |D1 (y - y_m)| over the whole run (the true s)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "plant", "controller", "rms_error", "peak_error", "peak_u",
                          "max_abs_s_steady", "inside_boundary_layer", "diverged", "diverged_at",
                          "spectral_radius")

    def plot(self) -> Any:
        """u(k) and e(k) of this run (:func:`slidecert.sim.figures.runs_figure`).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .figures import plot_runs

        return plot_runs((self,), title=f"{self.plant}, {self.controller.value}")


@dataclass(frozen=True, slots=True, kw_only=True)
class FamilyWorst:
    """The worst member of one family in a Monte-Carlo sweep under one controller: the
    largest peak |y - y_m| over the steady window (the whole run when the spec's
    ``simulation.steady_revs`` covers it) among the members that did not diverge."""

    family: str
    members: int
    diverged: int
    worst_peak_error: float  # nan: every member diverged (or none drawn)
    num: tuple[float, ...] | None  # that member's continuous coefficients
    den: tuple[float, ...] | None


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloSummary:
    """Statistics of N family members under one controller."""

    controller: Law
    members: int
    diverged: int
    inside_boundary_layer: int
    worst_rms_error: float
    median_rms_error: float
    worst_peak_error: float
    worst_peak_u: float
    worst_max_abs_s_steady: float
    worst_member: int | None  # index of the largest RMS error among non-diverged members
    worst_member_num: tuple[float, ...] | None  # continuous worst member (else None)
    worst_member_den: tuple[float, ...] | None
    diverged_unexpectedly: int = 0  # diverged members of families without expect_diverge
    worst_member_A: tuple[float, ...] | None = None  # discrete worst member: A, B (ascending
    worst_member_B: tuple[float, ...] | None = None  # powers of z^-1, its family's d)
    worst_peak_error_run: float = math.nan  # max |y - y_m| over the whole run (every member)
    worst_abs_s_run: float = math.nan  # max |D1 (y - y_m)| over the whole run (the true s)
    by_family: tuple[FamilyWorst, ...] = ()  # each family's worst peak |e| member

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "controller", "members", "diverged", "inside_boundary_layer",
                          "median_rms_error", "worst_rms_error", "worst_peak_error")


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloResult:
    """A Monte-Carlo sweep: N members drawn from the families, run under each controller."""

    members: int
    seed: int
    families: tuple[str, ...]
    members_per_family: tuple[int, ...]
    plant_steps: int
    by_controller: tuple[MonteCarloSummary, ...]

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "members", "seed", "families", "by_controller")


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationResult:
    """Every run of a spec, and the Monte-Carlo summaries when asked."""

    title: str
    unit: str
    steps: int
    steady_steps: int
    Phi: float
    K: float
    eta_mode: EtaMode
    mu: float
    runs: tuple[RunResult, ...]
    monte_carlo: MonteCarloResult | None = None
    certificate_verdict: str | None = None  # None: no cross-check was asked for
    checks: tuple[BoundCheck, ...] = ()
    diverged_unexpectedly: tuple[str, ...] = ()  # "plant (law) at k=...", see the docstring
    disturbance: DisturbanceMode = DisturbanceMode.NONE  # w, n of every run (.disturbance)
    W: float = 0.0
    N: float = 0.0

    @property
    def violated_claims(self) -> tuple[BoundCheck, ...]:
        """Bounds the certificate claims that a run violates (a contradiction)."""
        return tuple(c for c in self.checks if c.claimed and c.status is CheckStatus.VIOLATED)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        runs = tuple(f"{r.plant} ({r.controller.value}): " + (
            f"diverged at {r.diverged_at}" if r.diverged else f"rms {r.rms_error:.6g}")
            for r in self.runs)
        return short_repr(self, "title", "unit", "steps", "Phi", "K", ("runs", runs),
                          "certificate_verdict", ("violated_claims", len(self.violated_claims)),
                          "monte_carlo")

    def _repr_html_(self) -> str:
        """One row per run, the cross-check's verdict (coloured), for Jupyter."""
        from slidecert.display import simulation_html

        return simulation_html(self)

    def plot(self, *, plant: str | None = None, controller: Law | str | None = None) -> Any:
        """u(k) and e(k) of the runs (the figure of the report's Fig. 7, for any runs).

        Parameters
        ----------
        plant : str, optional
            Only the runs of the true plant of this name (default: every run).
        controller : "ptc", "robust" or Law, optional
            Only the runs under this law (default: both).

        Returns
        -------
        matplotlib.figure.Figure
            A new figure (no pyplot, no backend chosen); Jupyter shows it as PNG.
        """
        from .figures import plot_runs

        return plot_runs(self.runs, unit=self.unit, plant=plant, controller=controller,
                         title=self.title)


def _controllers(controller: Law | str) -> tuple[Law, ...]:
    if isinstance(controller, Law):
        return (controller,)
    if controller == "both":  # every law, in the order of Law
        return tuple(Law)
    try:
        return (Law(controller),)
    except ValueError:
        raise SpecError("controller", f"controller={controller!r}: expected 'ptc', 'robust' "
                        "or 'both'") from None


def _stats(stats: np.ndarray, steady_steps: int, diverged: np.ndarray, Phi: float
           ) -> tuple[np.ndarray, ...]:
    nan = np.where(diverged, np.nan, 1.0)
    rms = np.sqrt(stats[:, 0] / max(steady_steps, 1)) * nan
    peak_e = stats[:, 1] * nan
    peak_u = np.where(diverged, np.inf, stats[:, 2])
    peak_s = stats[:, 3] * nan
    inside = (~diverged) & (stats[:, 3] < Phi)
    return rms, peak_e, peak_u, peak_s, inside


def whole_run(spec: Spec) -> Spec:
    """``spec`` with a steady window covering the whole run, so that a run's peak |y - y_m|
    is over every step from rest, as the LMI certificate's bound is."""
    T = spec.reference.steps
    per = max(int(getattr(spec.reference, "points_per_rev", 1) or 1), 1)
    return dataclasses.replace(spec, simulation=dataclasses.replace(
        spec.simulation, steady_revs=max(-(-T // per), 1)))


def run_result(trace: Trace, D1: Any = None) -> RunResult:
    """Summary statistics of a trace (see the module docstring); ``D1`` (the design's)
    gives the whole run's true |s| = |D1 (y - y_m)|."""
    ss = slice(trace.steady_start, None)
    e_run = s_run = math.nan
    if trace.diverged:
        rms = peak_e = peak_s = math.nan
        peak_u = math.inf
    else:
        e_run = float(np.max(np.abs(trace.e)))
        if D1 is not None:
            s_run = float(np.max(np.abs(np.convolve(trace.e, [float(c) for c in D1])
                                        [:len(trace.e)])))
        rms = float(np.sqrt(np.mean(trace.e[ss] ** 2)))
        peak_e = float(np.max(np.abs(trace.e[ss])))
        peak_u = float(np.max(np.abs(trace.u)))
        peak_s = float(np.max(np.abs(trace.s[ss])))
    return RunResult(plant=trace.plant, controller=trace.controller, rms_error=rms,
                     peak_error=peak_e, peak_u=peak_u, max_abs_s_steady=peak_s,
                     inside_boundary_layer=(not trace.diverged) and peak_s < trace.Phi,
                     diverged=trace.diverged, diverged_at=trace.diverged_at,
                     spectral_radius=trace.spectral_radius, trace=trace,
                     peak_error_run=e_run, peak_abs_s_run=s_run)


def _resolve_eta(spec: Spec, eta_mode: EtaMode | str | None, mu: float | None, seed: int) -> Eta:
    mode = EtaMode(eta_mode) if isinstance(eta_mode, str) else (eta_mode or EtaMode.NONE)
    if mode is EtaMode.NONE:
        return Eta()
    if mu is None:
        if spec.uncertainty.mu is None:
            raise SpecError("uncertainty.mu", f"eta_mode={mode.value!r} needs mu (|eta| <= mu m(k),"
                            " A2): give uncertainty.mu in the spec or --mu")
        mu = float(spec.uncertainty.mu)
    return Eta(mode=mode, mu=float(mu), seed=seed)


def simulate(spec: Spec, *, plant: str | None = None, controller: Law | str = "both",
             monte_carlo: int = 0, seed: int = 0, eta_mode: EtaMode | str | None = None,
             mu: float | None = None, design: Design | None = None,
             crosscheck: bool = True, certificate: Certificate | None = None,
             time_limit: float | None = None, executor: Executor | str | None = None,
             progress: ProgressCallback | None = None,
             disturbance: DisturbanceMode | str | None = None) -> SimulationResult:
    """Run every (true plant, controller) pair of ``spec``; optionally a Monte-Carlo sweep.

    The memory the runs need (their traces, the Monte-Carlo draw) is estimated first
    and refused past ``slidecert.limits.MEMORY_BYTES``.

    Parameters
    ----------
    spec : Spec
    plant : str, optional
        Only the true plant of this name (default: all ``[[plants]]``).
    controller : "ptc", "robust", "both" or Law
    monte_carlo : int
        Members drawn in total from ``spec.families`` (0: none); each controller runs on
        the same members.
    seed : int
        Seed of the Monte-Carlo draw and of random η.
    eta_mode : "none", "random", "adversarial" or EtaMode, optional
        Additive η(k) with |η(k)| <= μ m(k) (A2) on every run; μ from ``mu`` or the spec.
    mu : float, optional
        The μ of that η (default: ``uncertainty.mu`` of the spec).
    design : Design, optional
        Overrides ``spec.design``.
    crosscheck : bool
        Compare every run with the certificate's bounds (:mod:`.crosscheck`).
    certificate : Certificate, optional
        The certificate to compare with (default: ``certify(spec)``, the paper's chain;
        with ``design`` given, the certificate of the spec with that design).
    time_limit : float, optional
        Wall-time budget (s) of the Monte-Carlo sweep; past it
        :class:`~slidecert.limits.TimeLimitReached` says how many members ran.
    executor : Executor or str, optional
        Where the Monte-Carlo batches run (:mod:`slidecert.sim.monte_carlo`): an open
        :class:`~slidecert.executor.Executor` or an address (``"serial"``,
        ``"processes:2"``, ``"local:2"``, ``"tcp://host:8786"``); default the one of an
        enclosing :func:`slidecert.executor.using`, else ``SLIDECERT_SCHEDULER``, else
        this process.  The result does not depend on it.
    progress : callable, optional
        Called after each Monte-Carlo batch with a
        :class:`~slidecert.vocabulary.progress.ProgressEvent` (members run of N).
    disturbance : "none", "random", "worst", "constant", "alternating", optional
        The input disturbance and output noise of every run and member within the spec's
        ``[disturbance]`` bounds (:mod:`.disturbance`); default ``"random"`` (seeded by
        ``seed``) when the spec has W or N > 0, else none.
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise SpecError("seed", f"seed={seed!r} must be an integer >= 0")
    if (isinstance(monte_carlo, bool) or not isinstance(monte_carlo, int | np.integer)
            or monte_carlo < 0):
        raise SpecError("monte_carlo", f"monte_carlo={monte_carlo!r} must be an integer >= 0 "
                        "(0: no Monte-Carlo sweep)")
    ctrls = _controllers(controller)
    des = design or spec.design
    eta = _resolve_eta(spec, eta_mode, mu, seed)
    exo = _resolve_exogenous(spec, disturbance, seed)
    coeffs = controller_coefficients(spec.plant, des)
    plants = spec.plants
    if plant is not None:
        plants = tuple(tp for tp in spec.plants if tp.name == plant)
        if not plants:
            names = ", ".join(repr(tp.name) for tp in spec.plants)
            raise SpecError("plant", f"no true plant named {plant!r}; the spec has {names}")
    T = spec.reference.steps
    check_memory("reference.revolutions", len(plants) * len(ctrls) * T * TRACE_BYTES_PER_STEP,
                 f"{len(plants) * len(ctrls)} run(s) of {T} steps (points_per_rev x revolutions) "
                 "with their traces", "shorten the reference or run fewer with plant / "
                 "controller (--plant, --controller)")
    if monte_carlo and spec.families:
        na = max(max(arx_widths(f)) for f in spec.families)
        values = (3 * na + max(len(f.num) if isinstance(f, Family) else len(f.A) + len(f.B)
                               for f in spec.families) + na * na + 1 + 10 * len(ctrls))
        check_memory("monte_carlo", monte_carlo * values * MONTE_CARLO_BYTES_PER_MEMBER_VALUE,
                     f"{monte_carlo} Monte-Carlo members (the draw, its ZOH and the statistics)",
                     "draw fewer members")
    runs = tuple(dataclasses.replace(
        run_result(run(spec, tp, c, eta=eta, design=des, coefficients=coeffs, exogenous=exo),
                   des.D1),
        expect_diverge=tp.expect_diverge) for tp in plants for c in ctrls)
    checks: tuple[BoundCheck, ...] = ()
    verdict = None
    if crosscheck:
        if certificate is None:
            from slidecert.analysis.chain.certificate import certify

            certificate = certify(dataclasses.replace(spec, design=des))
        verdict = str(getattr(certificate.verdict, "value", certificate.verdict))
        checks = tuple(ch for r in runs if r.trace is not None
                       for ch in check_bounds(r.trace, certificate, spec.plant))
    steady = min(T, spec.simulation.steady_revs * spec.reference.points_per_rev)
    mc = None
    if monte_carlo:
        if spec.plant.Ts is None and any(isinstance(f, Family) for f in spec.families):
            raise SpecError("plant.Ts", "continuous Monte-Carlo families (ZOH) need the "
                            "nominal plant's Ts")
        deadline = Deadline.after(None if time_limit is None else check_time_limit(time_limit))
        deadline.check(f"Monte-Carlo: 0 of {monte_carlo} members run, nothing is concluded "
                       "from a partial sweep")
        mc_exo = (dataclasses.replace(exo, mode=DisturbanceMode.FEEDBACK)
                  if exo.mode is DisturbanceMode.WORST else exo)  # (.disturbance)
        members = monte_carlo_runs(_mc_context(spec, des, ctrls, eta, mc_exo), monte_carlo, seed,
                                   max(1, min(MC_CHUNK, MC_CHUNK_STEPS // max(T, 1))),
                                   deadline=deadline, executor=executor, progress=progress,
                                   unit=spec.reference.unit)
        mc = MonteCarloResult(
            members=monte_carlo, seed=seed, families=tuple(f.name for f in spec.families),
            members_per_family=tuple(int(np.sum(members.family == i))
                                     for i in range(len(spec.families))),
            plant_steps=monte_carlo * T * len(ctrls),
            by_controller=tuple(_monte_carlo(spec, des, c, members, j)
                                for j, c in enumerate(ctrls)))
    unexpected = [f"{r.plant} ({r.controller.value}) at k={r.diverged_at}" for r in runs
                  if r.diverged and not r.expect_diverge]
    if mc is not None:
        unexpected += [f"{s.diverged_unexpectedly} of {s.members} Monte-Carlo members "
                       f"({s.controller.value})" for s in mc.by_controller
                       if s.diverged_unexpectedly]
    return SimulationResult(title=spec.title, unit=spec.reference.unit, steps=T,
                            steady_steps=steady, Phi=float(des.Phi), K=float(des.K),
                            eta_mode=eta.mode, mu=eta.mu, runs=runs, monte_carlo=mc,
                            certificate_verdict=verdict, checks=checks,
                            diverged_unexpectedly=tuple(unexpected), disturbance=exo.mode,
                            W=exo.W if exo.active else 0.0, N=exo.N if exo.active else 0.0)


def lmi_checks(res: SimulationResult, certificates: Mapping[Law, Any]) -> tuple[BoundCheck, ...]:
    """The LMI certificates' bounds (one :class:`~slidecert.analysis.lmi.certificate.LmiCertificate`
    per law) against the runs of ``res``: each run of a plant whose set is certified, over
    the whole run, |y - y_m| <= tracking_error, true |s| <= s_ultimate, |u| <= u_bound; the
    Monte-Carlo members (every family certified: the largest family bound).  All claimed:
    a violation contradicts the certificate.  (The runs' w, n must lie within the
    ``[disturbance]`` the certificates were computed for: the spec's.)"""
    out: list[BoundCheck] = []

    def add(ref: str, plant: str, law: Law, obs: float, bound: Any, detail: str) -> None:
        if bound is None:
            return
        b = float(bound)
        ratio = math.inf if not math.isfinite(obs) else (obs / b if b > 0 else
                                                          (0.0 if obs <= 1e-12 else math.inf))
        out.append(BoundCheck(ref=ref, statement=f"{ref[4:]} <= {b:.6g}", plant=plant,
                              controller=law, bound=b, worst_ratio=ratio, worst_step=None,
                              claimed=True, detail=detail,
                              status=(CheckStatus.HOLDS if ratio <= 1 + 1e-9
                                      else CheckStatus.VIOLATED)))

    for r in res.runs:
        cert = certificates.get(r.controller)
        s = None if cert is None else next((x for x in cert.sets if x.name == r.plant), None)
        if s is None or str(getattr(s.verdict, "value", s.verdict)) != "certified":
            continue
        obs_e = math.inf if r.diverged else r.peak_error_run
        obs_s = math.inf if r.diverged else r.peak_abs_s_run
        for ref, obs, bound in (("LMI |e|", obs_e, s.tracking_error),
                                ("LMI |s|", obs_s, s.s_ultimate), ("LMI |u|", r.peak_u, s.u_bound)):
            add(ref, r.plant, r.controller, obs, bound, f"set {s.name!r}, whole run")
    if res.monte_carlo is not None:
        for summary in res.monte_carlo.by_controller:
            cert = certificates.get(summary.controller)
            if cert is None:
                continue
            fams = [next((x for x in cert.sets if x.name == f), None) for f in res.monte_carlo.families]
            if not fams or any(f is None or str(getattr(f.verdict, "value", f.verdict)) != "certified"
                               for f in fams):
                continue
            worst_u = math.inf if summary.diverged else summary.worst_peak_u
            for ref, obs, attr in (("LMI |e|", summary.worst_peak_error_run, "tracking_error"),
                                   ("LMI |s|", summary.worst_abs_s_run, "s_ultimate"),
                                   ("LMI |u|", worst_u, "u_bound")):
                vals = [getattr(f, attr) for f in fams]
                if any(v is None for v in vals):
                    continue
                add(ref, "Monte-Carlo", summary.controller,
                    math.inf if summary.diverged else obs, max(vals),
                    f"{summary.members} members, the worst over the whole run")
    return tuple(out)


def _resolve_exogenous(spec: Spec, mode: DisturbanceMode | str | None, seed: int) -> Exogenous:
    """The runs' w and n: ``mode`` (default random when the spec bounds any) within the
    spec's ``[disturbance]``; none when the spec has none."""
    if isinstance(mode, str):
        try:
            mode = DisturbanceMode(mode)
        except ValueError:
            raise SpecError("disturbance", f"disturbance={mode!r}: expected one of "
                            f"{', '.join(m.value for m in DisturbanceMode)}") from None
    dist = spec.disturbance
    if mode is None:
        mode = DisturbanceMode.RANDOM if dist.active else DisturbanceMode.NONE
    if not dist.active:
        mode = DisturbanceMode.NONE
    return Exogenous(mode=mode, W=float(dist.W), N=float(dist.N), seed=seed)


def _mc_context(spec: Spec, design: Design, laws: tuple[Law, ...], eta: Eta,
                exogenous: Exogenous | None = None) -> McContext:
    """What every Monte-Carlo batch shares: the controller, the reference, the families."""
    coeffs = controller_coefficients(spec.plant, design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + coeffs.d)
    y_m.setflags(write=False)
    return McContext(coefficients=coeffs, laws=laws, y_m=y_m,
                     sigma=float(spec.uncertainty.sigma),
                     y_bound=float(spec.simulation.divergence_bound),
                     steady_start=max(0, T - spec.simulation.steady_revs
                                      * spec.reference.points_per_rev),
                     eta=eta, Ts=0.0 if spec.plant.Ts is None else float(spec.plant.Ts),
                     families=tuple(spec.families), exogenous=exogenous or Exogenous())


def _monte_carlo(spec: Spec, design: Design, controller: Law, members: Runs,
                 law_index: int) -> MonteCarloSummary:
    """The statistics of every member under one law (row ``law_index`` of the runs)."""
    total = members.family.shape[0]
    T = spec.reference.steps
    steady_start = max(0, T - spec.simulation.steady_revs * spec.reference.points_per_rev)
    stats = members.stats[law_index]
    div_at = members.diverged_at[law_index]
    diverged = div_at >= 0
    rms, peak_e, peak_u, peak_s, inside = _stats(stats, T - steady_start, diverged,
                                                  float(design.Phi))
    ok = ~diverged
    worst = int(np.nanargmax(rms)) if ok.any() else None
    expected = np.array([f.expect_diverge for f in spec.families], dtype=bool)
    unexpected = int(np.sum(diverged & ~expected[members.family])) if len(expected) else 0

    def _max(x: np.ndarray) -> float:
        return float(np.max(x[ok])) if ok.any() else math.nan

    def row(x: np.ndarray | None, discrete: bool) -> tuple[float, ...] | None:
        if worst is None or x is None or discrete != worst_discrete:
            return None
        return tuple(float(v) for v in x[worst])

    worst_discrete = (worst is not None
                      and not isinstance(spec.families[int(members.family[worst])], Family))

    return MonteCarloSummary(
        controller=controller, members=total, diverged=int(diverged.sum()),
        inside_boundary_layer=int(inside.sum()), worst_rms_error=_max(rms),
        median_rms_error=float(np.median(rms[ok])) if ok.any() else math.nan,
        worst_peak_error=_max(peak_e), worst_peak_u=_max(peak_u),
        worst_max_abs_s_steady=_max(peak_s), worst_member=worst,
        worst_member_num=row(members.num, False), worst_member_den=row(members.den, False),
        diverged_unexpectedly=unexpected, worst_member_A=row(members.A, True),
        worst_member_B=row(members.B, True),
        worst_peak_error_run=_max(np.where(diverged, np.nan, stats[:, 4])),
        worst_abs_s_run=_max(np.where(diverged, np.nan, stats[:, 5])),
        by_family=tuple(_family_worst(f.name, members, members.family == i, peak_e, diverged)
                        for i, f in enumerate(spec.families)))


def _family_worst(name: str, members: Runs, mine: np.ndarray, peak_e: np.ndarray,
                  diverged: np.ndarray) -> FamilyWorst:
    """The member of one family (``mine``) with the largest peak |e| among those not diverged."""
    ok = mine & ~diverged
    if not ok.any():
        return FamilyWorst(family=name, members=int(mine.sum()), diverged=int((mine & diverged).sum()),
                           worst_peak_error=math.nan, num=None, den=None)
    j = int(np.flatnonzero(ok)[np.argmax(peak_e[ok])])
    return FamilyWorst(family=name, members=int(mine.sum()), diverged=int((mine & diverged).sum()),
                       worst_peak_error=float(peak_e[j]),
                       num=tuple(float(x) for x in members.num[j]) if members.num.shape[1] else None,
                       den=tuple(float(x) for x in members.den[j]) if members.den.shape[1] else None)
