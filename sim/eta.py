"""The additive modelling error η(k) of (1), bounded as A2 requires: |η(k)| <= μ m(k)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

from slidecert.errors import SpecError

__all__ = ["Eta", "EtaMode"]


class EtaMode(enum.Enum):
    """How η(k) is chosen inside the A2 bound μ m(k)."""

    NONE = "none"
    RANDOM = "random"  # μ m(k) w(k), w(k) uniform on [-1, 1], independent
    ADVERSARIAL = "adversarial"  # μ m(k) sgn s(k): pushes s(k) away from the surface


@dataclass(frozen=True, slots=True, kw_only=True)
class Eta:
    """Additive η(k) with |η(k)| <= μ m(k) (A2), added to the true plant's output."""

    mode: EtaMode = EtaMode.NONE
    mu: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.mu >= 0.0:
            raise SpecError("eta.mu", f"mu={self.mu!r} must be a number >= 0 (A2: |eta| <= mu m(k))")
