"""Exceptions of slidecert: one base, bad input, and numerical tools that failed."""

from __future__ import annotations

__all__ = ["SlidecertError", "SolverFailure", "SpecError"]


class SlidecertError(Exception):
    """Base of every error slidecert raises on purpose."""


class SpecError(SlidecertError, ValueError):
    """Bad input: a spec field that is malformed or breaks an assumption of the paper.

    Parameters
    ----------
    field
        The key path of the offending field, e.g. ``plants[2].continuous.den``.
    message
        What is wrong: ``name=value``, the relation that fails, the assumption.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class SolverFailure(SlidecertError, RuntimeError):
    """A numerical tool (solver, root finder) failed or returned a non-optimal status."""

    def __init__(self, tool: str, status: str, message: str = "") -> None:
        self.tool = tool
        self.status = status
        super().__init__(f"{tool} returned {status}" + (f": {message}" if message else ""))
