"""The control laws of the paper: one enum for analysis, simulation, CLI and report.

References
----------
S. H. Cho, "Robust Discrete Time Tracking Control Using Sliding Surfaces", (24), (28)-(29).
"""

from __future__ import annotations

import enum
from typing import assert_never

from slidecert.errors import SpecError

__all__ = ["Law"]


class Law(enum.Enum):
    """The control law closing the loop; the value is the CLI's and the JSON's name."""

    PTC = "ptc"  # perfect tracking, (24)
    ROBUST = "robust"  # sliding surface with saturation, (28)-(29)

    @property
    def equation(self) -> str:
        """The law's equation number in the paper, e.g. ``"(24)"``."""
        match self:  # exhaustive: mypy names this line when a Law is added
            case Law.PTC:
                return "(24)"
            case Law.ROBUST:
                return "(28)"
            case _:
                assert_never(self)

    @classmethod
    def parse(cls, value: Law | str, field: str = "controller") -> Law:
        """``value`` as a Law; a string must be a law's value (``"ptc"``, ``"robust"``)."""
        if isinstance(value, Law):
            return value
        try:
            return cls(value)
        except ValueError:
            names = ", ".join(law.value for law in cls)
            eqs = ", ".join(law.equation for law in cls)
            raise SpecError(field, f"{field}={value!r}: one of {names} (the laws {eqs})") from None

