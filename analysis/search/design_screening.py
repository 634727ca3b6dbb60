"""What the design search asks of a screen: the simulated worst case of one candidate.

The screen itself runs the batched simulation kernel, a layer above the search
(:class:`slidecert.sim.design_screen.Screener`); the search takes it as a callable
``Design -> Screening`` (:data:`Screen`), so the search depends on this contract only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from slidecert.analysis.model.design import Design

__all__ = ["Screen", "Screening"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Screening:
    """A candidate's simulated worst case over the screen's members (whole run from rest).

    ``error``, ``u_peak`` and ``s_peak`` are simulated, so lower bounds of any sound
    certified bound of the same sets; ``error`` is inf when a member's loop is unstable or
    a run diverged (``reason``).  ``gain_bound`` is what the invariant-ellipsoid
    certificate can at best show: per member, V̄ (the sup of the reference's input v of
    :mod:`slidecert.analysis.lmi.lure` over the run) times the l1 norm over the run of the
    loop's response from v to y - y_m (inside the boundary layer for (28)), the worst
    error of *some* input |v| <= V̄; the largest over the members."""

    error: float  # max |y - y_m| (reference unit)
    u_peak: float  # max |u| (plant input unit)
    s_peak: float  # max |s| (reference unit)
    spectral_radius: float  # largest over the members checked
    gain_bound: float = 0.0  # max over members of V̄ · ||v -> y - y_m||_1 over the run
    s_gain_bound: float = 0.0  # the same for s: <= Φ, the worst input keeps (28) in its layer
    reason: str = ""  # why the design is excluded ("" when it is not)
    worst: str = ""  # the member with the largest |y - y_m|

    @property
    def value(self) -> float:
        """What the search ranks by: the larger of the simulated error and ``gain_bound``."""
        return max(self.error, self.gain_bound)

    def lower_bound(self, Phi: float | None) -> float:
        """A lower bound of the worst |y - y_m| any certificate of the same sets that takes
        the reference input v as arbitrary in [-V̄, V̄] can show: the simulated error, and
        ``gain_bound`` when the worst input's run stays in the boundary layer
        (``s_gain_bound <= Phi``; None: the linear law (24), always)."""
        if Phi is None or self.s_gain_bound <= Phi:
            return max(self.error, self.gain_bound)
        return self.error

    @property
    def excluded(self) -> bool:
        return bool(self.reason) or not math.isfinite(self.error)


Screen = Callable[[Design], Screening]
"""A screen: the simulated worst case of a design (one spec, one law)."""
