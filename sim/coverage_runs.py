"""The true plants' runs of law (28) that the design search's coverage LP reads.

(name, u, y, η of (1) along the run, diverged) per ``spec.plants``: from a simulation
already made (the report's), or simulated here.
"""

from __future__ import annotations

import numpy as np

from slidecert.analysis.model.spec import Spec
from slidecert.analysis.search.chain_search import Run
from slidecert.sim.eta import EtaMode
from slidecert.sim.run import modelling_error, run
from slidecert.sim.simulate import SimulationResult
from slidecert.vocabulary.laws import Law

__all__ = ["coverage_runs"]


def coverage_runs(spec: Spec, simulation: SimulationResult | None = None) -> list[Run]:
    """Closed-loop runs of the robust law (28) on every true plant, for the coverage LP.

    Each run is (name, u, y, η of (1) along the run, diverged), from :mod:`slidecert.sim`.

    Parameters
    ----------
    spec
        A validated spec (:func:`slidecert.load`).
    simulation
        A :func:`slidecert.sim.simulate` result of ``spec`` whose runs are reused instead of
        simulating again; it must hold the robust run of every true plant, with no η
        injected and the spec's design (:func:`simulate`'s defaults), else ``ValueError``.
    """
    if simulation is None:
        traces = [run(spec, tp, Law.ROBUST) for tp in spec.plants]
    else:
        if (simulation.eta_mode is not EtaMode.NONE or simulation.Phi != float(spec.design.Phi)
                or simulation.K != float(spec.design.K)):
            raise ValueError("simulation: its runs are not the coverage runs (they need no "
                             "injected eta and the spec's design)")
        robust = {r.plant: r.trace for r in simulation.runs
                  if r.controller is Law.ROBUST and r.trace is not None}
        missing = [tp.name for tp in spec.plants if tp.name not in robust]
        if missing:
            raise ValueError(f"simulation: no robust run of {', '.join(missing)}")
        traces = [robust[tp.name] for tp in spec.plants]
    runs: list[Run] = []
    for tp, tr in zip(spec.plants, traces, strict=True):
        eta = modelling_error(tr, spec.plant)
        runs.append((tp.name, np.asarray(tr.u), np.asarray(tr.y), np.asarray(eta),
                     bool(tr.diverged)))
    return runs
