"""Desired outputs y_m(k): the ellipse of Section 4 (noncircular turning), and the kinds of
:mod:`slidecert.analysis.model.reference_kinds` (step, ramp, sine, multisine, samples).

y_m(k) = w(k) (r(θ_k) - r̄), r(θ) = ab / sqrt((b cos θ)^2 + (a sin θ)^2), θ_k = 2πk/N,
r̄ the mean of r over one revolution, w a raised-cosine ramp from 0 to 1 over
``ramp_revs`` revolutions, in ``unit``; past the run it goes on periodically.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

import numpy as np

from slidecert.analysis.exact.poly import poly_apply
from slidecert.analysis.model.reference_kinds import (
    MultisineReference,
    RampReference,
    SampledReference,
    SineReference,
    StepReference,
)

__all__ = ["KINDS", "UNITS", "AnyReference", "MultisineReference", "RampReference", "Reference",
           "SampledReference", "SineReference", "StepReference", "reference_signal", "y_star_sup"]

UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}
"""Metres per unit."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Reference:
    """The ellipse reference of Section 4 (semi-axes in mm)."""

    kind: str
    semi_axes: tuple[Fraction, Fraction]
    points_per_rev: int
    revolutions: int
    ramp_revs: int
    unit: str

    steps_field = "reference.revolutions"  # the key that sets the run's length
    growth = 0  # y_m bounded past the run (periodic)

    @property
    def steps(self) -> int:
        return self.points_per_rev * self.revolutions

    def signal(self, total: int) -> np.ndarray:
        """y_m(k), k = 0..total-1 (:func:`reference_signal`)."""
        return _ellipse(self, total)

    def describe(self) -> str:
        a, b = self.semi_axes
        return (f"ellipse {float(a):g} mm x {float(b):g} mm, {self.points_per_rev} points/rev, "
                f"{self.revolutions} revolutions ({self.ramp_revs} ramp)")

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "kind", "semi_axes", "points_per_rev", "revolutions",
                          "ramp_revs", "unit")


AnyReference: TypeAlias = (Reference | StepReference | RampReference | SineReference
                           | MultisineReference | SampledReference)
"""A spec's reference, of any kind."""

KINDS: dict[str, type] = {"ellipse": Reference, "step": StepReference, "ramp": RampReference,
                          "sine": SineReference, "multisine": MultisineReference,
                          "samples": SampledReference}
"""``kind`` -> its class."""


def reference_signal(ref: AnyReference, steps: int | None = None) -> np.ndarray:
    """y_m(k) for k = 0..steps-1 (default: the whole run, plus nothing), in ``ref.unit``.

    Past the run (``steps`` > ``ref.steps``, as law (24)'s preview of y_m(k+d) asks) the
    ellipse and the formula kinds go on by their formula, ``samples`` hold the last value.
    """
    return ref.signal(ref.steps if steps is None else steps)


def _ellipse(ref: Reference, total: int) -> np.ndarray:
    N = ref.points_per_rev
    a, b = (float(x) * 1e-3 / UNITS[ref.unit] for x in ref.semi_axes)  # mm -> unit
    k = np.arange(total)
    theta = 2 * np.pi * k / N
    rad = a * b / np.sqrt((b * np.cos(theta)) ** 2 + (a * np.sin(theta)) ** 2)
    theta_rev = 2 * np.pi * np.arange(N) / N
    r_bar = np.mean(a * b / np.sqrt((b * np.cos(theta_rev)) ** 2 + (a * np.sin(theta_rev)) ** 2))
    ramp = ref.ramp_revs * N
    if ramp > 0:
        w = np.where(k < ramp, 0.5 - 0.5 * np.cos(np.pi * np.minimum(k, ramp) / ramp), 1.0)
    else:
        w = np.ones(total)
    return w * (rad - r_bar)


def y_star_sup(D1: Sequence[Fraction], ref: AnyReference) -> float:
    """Y* = sup_k |y*(k)|, y*(k) = D1(z^-1) y_m(k) over the whole run (zero initial
    conditions), in ``ref.unit``: the one place the chain (36) and the search compute it."""
    return float(np.max(np.abs(poly_apply(tuple(D1), reference_signal(ref)))))  # Y*
