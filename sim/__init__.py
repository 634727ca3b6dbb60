"""Closed-loop simulation of Cho's laws (24) and (28): one batched kernel, cross-checks.

Public API: :func:`run` (one trace), :func:`simulate` (every run of a spec, Monte-Carlo),
:func:`modelling_error` (η(k) of (1) along a run), and the types they return.
"""

from __future__ import annotations

from .controller import Controller, ControllerCoefficients, controller_coefficients
from .eta import Eta, EtaMode
from .run import Trace, modelling_error, run
from .simulate import MonteCarloSummary, RunResult, SimulationResult, run_result, simulate

__all__ = ["Controller", "ControllerCoefficients", "Eta", "EtaMode", "MonteCarloSummary",
           "RunResult", "SimulationResult", "Trace", "controller_coefficients",
           "modelling_error", "run", "run_result", "simulate"]
