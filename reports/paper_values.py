"""Numbers the paper prints in Section 4, to set beside the recomputed ones.

These are data transcribed from the paper (not formulas): the report shows them next to
what the toolkit computes for the same spec, only when the spec's nominal plant is the
paper's (K1, T1) = (160, 0.002) at Ts = 0.4 ms, (59)-(61).

References
----------
S. H. Cho, Section 4, the text after (62).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

__all__ = ["PAPER_PLANT", "is_paper_plant"]

PAPER_PLANT: dict[str, str] = {
    "a_1": "-1.81873", "a_2": "0.81873", "b_0": "0.00599", "b_1": "0.00554",
    "closed loop zero": "0.9325 + 0j",
}
"""Section 4: (a1, a2, b0, b1) and the closed loop zero (62), as printed."""

_NUM = (Fraction(160),)
_DEN = (Fraction(1, 500), Fraction(1), Fraction(0))
_TS = Fraction(1, 2500)


def is_paper_plant(plant: Any) -> bool:
    """True if ``plant`` is the ZOH of K1/(s(1+T1 s)), (K1, T1) = (160, 0.002), Ts = 0.4 ms."""
    num, den = plant.continuous_num, plant.continuous_den
    if num is None or den is None or plant.Ts != _TS:
        return False
    scale = den[0] / _DEN[0] if den and den[0] else Fraction(0)
    return (scale != 0 and tuple(den) == tuple(c * scale for c in _DEN)
            and tuple(num) == tuple(c * scale for c in _NUM))
