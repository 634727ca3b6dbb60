"""Desired outputs y_m(k) beyond the paper's ellipse: step, ramp, sine, multisine, samples.

Every kind is a frozen dataclass with ``kind``, ``unit`` (y_m is in it directly),
``steps`` (the run's length) and :meth:`signal` (y_m(k) for k = 0..total-1, any total:
law (24) previews y_m(k+d), so the certificate and the simulator ask for ``steps + d``).

The formula kinds start at ``delay`` (y_m(k) = 0 for k < delay) and are multiplied by a
raised cosine w(j) = (1 - cos(π j / rise)) / 2, j = k - delay, from 0 to 1 over ``rise``
steps (``rise = 0``: no smoothing), like the ellipse's ``ramp_revs``:

- ``step``: y_m(k) = w(j) A;
- ``ramp``: y_m(k) = w(j) s min(j, duration) (s in unit per step; without ``duration`` it
  grows for ever);
- ``sine``: y_m(k) = w(j) A sin(2π j / P + φ), P the period in steps, φ in degrees;
- ``multisine``: the sum of such sines (one A, P, φ each).

Past the run (k >= steps) the formula goes on (a step holds, a ramp keeps rising unless
it has a ``duration``, a sine keeps oscillating); ``samples`` (a file's y_m) holds its last
value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

import numpy as np

__all__ = ["MultisineReference", "RampReference", "SampledReference", "SineReference",
           "StepReference", "rise_weight"]


def rise_weight(total: int, delay: int, rise: int) -> tuple[np.ndarray, np.ndarray]:
    """(j, w): j = k - delay and the raised-cosine weight w(k) for k = 0..total-1 (w = 0
    before ``delay``, 1 from ``delay + rise`` on)."""
    j = np.arange(total, dtype=float) - delay
    if rise > 0:
        w = np.where(j < rise, 0.5 - 0.5 * np.cos(np.pi * np.clip(j, 0, rise) / rise), 1.0)
    else:
        w = np.ones(total)
    return j, np.where(j >= 0, w, 0.0)


def _fmt(x: Fraction | float) -> str:
    return f"{float(x):g}"


def _start(delay: int, rise: int) -> str:
    return ((f" from k={delay}" if delay else "") + (f", rise {rise} steps" if rise else ""))


@dataclass(frozen=True, slots=True, kw_only=True)
class StepReference:
    """A step of height ``amplitude`` (in ``unit``) at k = ``delay``, smoothed over ``rise`` steps."""

    kind: Literal["step"] = "step"
    amplitude: Fraction
    steps: int
    delay: int = 0
    rise: int = 0
    unit: str = "um"

    steps_field = "reference.steps"
    growth = 0  # y_m bounded past the run

    def signal(self, total: int) -> np.ndarray:
        _, w = rise_weight(total, self.delay, self.rise)
        return float(self.amplitude) * w

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "kind", "amplitude", "steps", "delay", "rise", "unit")

    def describe(self) -> str:
        return (f"step of {_fmt(self.amplitude)} {self.unit}{_start(self.delay, self.rise)}, "
                f"{self.steps} steps")


@dataclass(frozen=True, slots=True, kw_only=True)
class RampReference:
    """A ramp of ``slope`` (unit per step; ``rate`` the unit/s given, if any) from k = ``delay``,
    held after ``duration`` steps (None: it keeps rising)."""

    kind: Literal["ramp"] = "ramp"
    slope: Fraction
    steps: int
    rate: Fraction | None = None
    duration: int | None = None
    delay: int = 0
    rise: int = 0
    unit: str = "um"

    steps_field = "reference.steps"

    @property
    def growth(self) -> int:
        """1: y_m grows like k without bound (no ``duration``); 0: it is held."""
        return 1 if self.duration is None else 0

    def signal(self, total: int) -> np.ndarray:
        j, w = rise_weight(total, self.delay, self.rise)
        hold = np.inf if self.duration is None else self.duration
        return float(self.slope) * np.clip(j, 0, hold) * w

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "kind", "slope", "rate", "duration", "steps", "delay", "rise", "unit")

    def describe(self) -> str:
        speed = (f"{_fmt(self.rate)} {self.unit}/s" if self.rate is not None
                 else f"{_fmt(self.slope)} {self.unit}/step")
        held = f" for {self.duration} steps, then held" if self.duration is not None else ""
        return f"ramp of {speed}{held}{_start(self.delay, self.rise)}, {self.steps} steps"


def _sines(total: int, delay: int, rise: int, amplitudes: tuple[Fraction, ...],
           periods: tuple[Fraction, ...], phases: tuple[Fraction, ...]) -> np.ndarray:
    j, w = rise_weight(total, delay, rise)
    y = np.zeros(total)
    for A, P, phi in zip(amplitudes, periods, phases, strict=True):
        P_f = float(P)
        cycles = np.mod(j, P_f) / P_f  # j / P reduced: the angle stays accurate for long runs
        y += float(A) * np.sin(2 * np.pi * cycles + np.deg2rad(float(phi)))
    return np.where(j >= 0, w * y, 0.0)


def _period_text(P: Fraction, f: Fraction | None) -> str:
    return f"{_fmt(f)} Hz" if f is not None else f"period {_fmt(P)} steps"


@dataclass(frozen=True, slots=True, kw_only=True)
class SineReference:
    """``amplitude`` sin(2π (k - delay) / period + phase°), from k = ``delay``, smoothed over
    ``rise`` steps; ``period`` in steps (``frequency`` the Hz given, if any)."""

    kind: Literal["sine"] = "sine"
    amplitude: Fraction
    period: Fraction
    steps: int
    frequency: Fraction | None = None
    phase: Fraction = Fraction(0)  # degrees
    delay: int = 0
    rise: int = 0
    unit: str = "um"

    steps_field = "reference.steps"
    growth = 0

    def signal(self, total: int) -> np.ndarray:
        return _sines(total, self.delay, self.rise, (self.amplitude,), (self.period,),
                      (self.phase,))

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "kind", "amplitude", "period", "frequency", "phase", "steps",
                          "delay", "rise", "unit")

    def describe(self) -> str:
        phase = f", phase {_fmt(self.phase)} deg" if self.phase else ""
        return (f"sine of amplitude {_fmt(self.amplitude)} {self.unit}, "
                f"{_period_text(self.period, self.frequency)}{phase}"
                f"{_start(self.delay, self.rise)}, {self.steps} steps")


@dataclass(frozen=True, slots=True, kw_only=True)
class MultisineReference:
    """Σ_i amplitudes[i] sin(2π (k - delay) / periods[i] + phases[i]°), from k = ``delay``,
    smoothed over ``rise`` steps."""

    kind: Literal["multisine"] = "multisine"
    amplitudes: tuple[Fraction, ...]
    periods: tuple[Fraction, ...]
    steps: int
    frequencies: tuple[Fraction, ...] | None = None
    phases: tuple[Fraction, ...] = ()  # degrees; () means all zero
    delay: int = 0
    rise: int = 0
    unit: str = "um"

    steps_field = "reference.steps"
    growth = 0

    def signal(self, total: int) -> np.ndarray:
        phases = self.phases or (Fraction(0),) * len(self.amplitudes)
        return _sines(total, self.delay, self.rise, self.amplitudes, self.periods, phases)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "kind", "amplitudes", "periods", "frequencies", "phases", "steps", "delay",
                          "rise", "unit")

    def describe(self) -> str:
        freqs = self.frequencies
        parts = [f"{_fmt(A)} {self.unit} at "
                 + _period_text(P, None if freqs is None else freqs[i])
                 for i, (A, P) in enumerate(zip(self.amplitudes, self.periods, strict=True))]
        return (f"multisine ({'; '.join(parts)}){_start(self.delay, self.rise)}, "
                f"{self.steps} steps")


@dataclass(frozen=True, slots=True, kw_only=True)
class SampledReference:
    """y_m(k) read from ``file`` (CSV, one value a line, or a 1-D ``.npy``); held at its last
    value past its end.  ``values`` is left out of equality; ``sha256`` (of the float64
    samples) stands for it, so the result cache sees a changed file."""

    kind: Literal["samples"] = "samples"
    file: str
    values: np.ndarray = field(compare=False, repr=False)
    sha256: str
    steps: int
    unit: str = "um"

    steps_field = "reference.steps"
    growth = 0

    def __post_init__(self) -> None:
        self.values.setflags(write=False)

    def signal(self, total: int) -> np.ndarray:
        n = len(self.values)
        if total <= n:
            return np.array(self.values[:total], dtype=float)
        return np.concatenate([self.values, np.full(total - n, self.values[-1])])

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "kind", "file", "steps", "unit")

    def describe(self) -> str:
        return f"samples from {self.file} ({len(self.values)} values), {self.steps} steps"
