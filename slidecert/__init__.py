"""slidecert: formal robustness analysis of Cho's discrete-time sliding-mode tracking control.

The public API (see the README for the spec format and the command line)::

    spec = slidecert.load("examples/cho_noncircular.toml")
    cert = slidecert.certify(spec)            # the paper's chain, (41)-(58)

Heavy modules (sympy, cvxpy, matplotlib) are imported only when their entry point is used.
"""

from __future__ import annotations

from typing import Any

from slidecert.errors import SlidecertError, SolverFailure, SpecError
from slidecert.spec import Spec, load, loads
from slidecert.version import __version__

__all__ = ["SlidecertError", "SolverFailure", "Spec", "SpecError", "__version__", "certify",
           "load", "loads"]


def __getattr__(name: str) -> Any:
    if name == "certify":
        from slidecert.api import certify

        return certify
    raise AttributeError(f"module 'slidecert' has no attribute {name!r}")
