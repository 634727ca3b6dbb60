"""slidecert: formal robustness analysis of Cho's discrete-time sliding-mode tracking control.

The public API; see the README for the spec format and the command line.
"""

from __future__ import annotations

from slidecert.errors import SlidecertError, SolverFailure, SpecError
from slidecert.spec import Spec, load, loads

__all__ = ["SlidecertError", "SolverFailure", "Spec", "SpecError", "__version__", "load", "loads"]

__version__ = "0.1.0"
