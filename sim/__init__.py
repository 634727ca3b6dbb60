"""Closed-loop simulation of Cho's laws (24) and (28): one batched kernel, cross-checks.

Public API: :func:`run` (one trace), :func:`simulate` (every run of a spec, Monte-Carlo),
:func:`modelling_error` (η(k) of (1) along a run), :func:`observed_mu` (the smallest μ
with which a run satisfies A2), :func:`crosscheck` (a run against a certificate),
:func:`lmi_crosscheck` / :func:`lmi_checks` (a run / a simulation against the LMI
certificate's |e|, |s|, |u| bounds), the exogenous inputs (:class:`Exogenous`,
:class:`DisturbanceMode`), and the types they return.
"""

from __future__ import annotations

from .controller import ControllerCoefficients, controller_coefficients
from .crosscheck import BoundCheck, CheckStatus, crosscheck, lmi_crosscheck, observed_mu
from .disturbance import DisturbanceMode, Exogenous
from .eta import Eta, EtaMode
from .run import Trace, modelling_error, run
from .simulate import (
    MonteCarloResult,
    MonteCarloSummary,
    RunResult,
    SimulationResult,
    lmi_checks,
    run_result,
    simulate,
)

__all__ = ["BoundCheck", "CheckStatus", "ControllerCoefficients", "DisturbanceMode", "Eta",
           "EtaMode", "Exogenous", "MonteCarloResult", "MonteCarloSummary", "RunResult",
           "SimulationResult", "Trace", "controller_coefficients", "crosscheck",
           "lmi_checks", "lmi_crosscheck", "modelling_error", "observed_mu", "run",
           "run_result", "simulate"]
