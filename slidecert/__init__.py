"""slidecert: formal robustness analysis of Cho's discrete-time sliding-mode tracking control.

The public API (see the README for the spec format and the command line)::

    spec = slidecert.load("examples/cho_noncircular.toml")
    cert = slidecert.certify(spec)            # the paper's chain, (41)-(58)
    spec = slidecert.Spec.build(plant={"system": control.tf([160], [0.002, 1, 0]), "Ts": 0.0004},
                                design=..., uncertainty=..., reference=...)
    loop = slidecert.closed_loop(spec, "nominal", controller="ptc")   # a control.StateSpace

Heavy modules (sympy, cvxpy, matplotlib) are imported only when their entry point is used.
"""

from __future__ import annotations

from typing import Any

from slidecert.errors import SlidecertError, SolverFailure, SpecError
from slidecert.spec import Spec, load, loads
from slidecert.spec_builder import plant_from_control
from slidecert.version import __version__

__all__ = ["SlidecertError", "SolverFailure", "Spec", "SpecError", "__version__", "certify",
           "closed_loop", "family_from_control", "load", "loads", "plant_from_control",
           "time_response"]


def __getattr__(name: str) -> Any:
    if name == "certify":
        from slidecert.api import certify

        return certify
    if name == "family_from_control":
        from slidecert.analysis.model.control_io import family_table

        return family_table
    if name in ("closed_loop", "time_response"):
        from slidecert import interop

        return getattr(interop, name)
    raise AttributeError(f"module 'slidecert' has no attribute {name!r}")
