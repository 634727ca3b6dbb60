"""The exogenous inputs of a run: input disturbance w(k) and output noise n(k).

The spec's ``[disturbance]`` bounds |w(k)| <= W (added to the plant input, in the plant
input's unit) and |n(k)| <= N (added to the output the controller measures, in the
reference unit); the LMI certificate's bounds hold for every such pair of signals
(:mod:`slidecert.analysis.lmi.exogenous`).  A run picks one pair (:class:`DisturbanceMode`):

- ``none``: w = n = 0 (the paper's loop, whatever the spec says);
- ``random``: w(k) uniform on [-W, W], n(k) uniform on [-N, N], independent, seeded (one
  stream per member) - the default of ``slidecert simulate`` when the spec has W or N > 0,
  and what Monte-Carlo members get;
- ``worst``: for the linear loop the signals that maximise |e(T-1)| at the last step:
  w(j) = W sgn h_w(T-1-j), n(j) = N sgn h_n(T-1-j), h_w, h_n the run's plant's impulse
  responses from w and n to e (the law (28) inside its boundary layer), their sign
  matched to the reference's own error at T-1; the peak-to-peak worst case of a linear
  loop, |e(T-1)| = W ||h_w||_1 + N ||h_n||_1 (:func:`slidecert.sim.run.worst_signals`);
  Monte-Carlo members get ``feedback`` instead (a signal per member and law would cost
  three runs each);
- ``feedback``: the sign feedback w(k) = W sgn(b0) sgn e(k), n(k) = -N sgn e(k) (e = y - y_m
  the true error, b0 the nominal input gain), both pushing the error away from zero;
- ``constant``: w = +W, n = +N at every step (a load and a sensor offset);
- ``alternating``: w = W (-1)^k, n = N (-1)^k (the fastest sign changes).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from slidecert.errors import SpecError

from .kernel import DIST_NONE, DIST_SIGNAL, DIST_WORST

__all__ = ["DisturbanceMode", "Exogenous"]


class DisturbanceMode(enum.Enum):
    """Which w(k), n(k) a run gets within the ``[disturbance]`` bounds (module docstring)."""

    NONE = "none"
    RANDOM = "random"
    WORST = "worst"
    FEEDBACK = "feedback"
    CONSTANT = "constant"
    ALTERNATING = "alternating"


_SALT = 0x5EED_D157  # the random signals' stream is apart from η's and the draw's


@dataclass(frozen=True, slots=True, kw_only=True)
class Exogenous:
    """w and n of a batch of runs: the mode, the bounds W, N and the seed of ``random``."""

    mode: DisturbanceMode = DisturbanceMode.NONE
    W: float = 0.0
    N: float = 0.0
    seed: int = 0
    w: np.ndarray | None = field(default=None, compare=False, repr=False)  # worst: the signals
    n: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name, x in (("W", self.W), ("N", self.N)):
            if not (isinstance(x, int | float) and math.isfinite(x) and x >= 0):
                raise SpecError(f"disturbance.{name}", f"{name}={x!r} must be a finite number >= 0")

    @property
    def active(self) -> bool:
        return self.mode is not DisturbanceMode.NONE and (self.W > 0 or self.N > 0)

    def kernel_args(self, P: int, T: int) -> tuple[int, float, float, np.ndarray, np.ndarray]:
        """(dist_mode, W, N, dist_w, dist_n) of :func:`slidecert.sim.kernel.closed_loop`."""
        empty = np.zeros((0, 0))
        if not self.active:
            return DIST_NONE, 0.0, 0.0, empty, empty
        if self.mode is DisturbanceMode.WORST and self.w is not None and self.n is not None:
            return (DIST_SIGNAL, self.W, self.N, np.atleast_2d(self.w)[:, :T],
                    np.atleast_2d(self.n)[:, :T])
        if self.mode in (DisturbanceMode.WORST, DisturbanceMode.FEEDBACK):
            return DIST_WORST, self.W, self.N, empty, empty
        if self.mode is DisturbanceMode.RANDOM:
            rng = np.random.default_rng([self.seed, _SALT])
            w = rng.uniform(-self.W, self.W, size=(P, T)) if self.W > 0 else empty
            n = rng.uniform(-self.N, self.N, size=(P, T)) if self.N > 0 else empty
            return DIST_SIGNAL, self.W, self.N, w, n
        sign = np.ones(T) if self.mode is DisturbanceMode.CONSTANT else (-1.0) ** np.arange(T)
        return DIST_SIGNAL, self.W, self.N, (self.W * sign)[None, :], (self.N * sign)[None, :]
