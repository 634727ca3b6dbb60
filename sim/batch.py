"""Preparing the kernel's inputs and calling it for a batch of true plants.

:func:`run_batch` is the only caller of :func:`slidecert.sim.kernel.closed_loop`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import assert_never

import numpy as np

from slidecert.vocabulary.laws import Law

from .controller import ControllerCoefficients, TruePlantARX
from .disturbance import Exogenous
from .eta import Eta, EtaMode
from .kernel import ETA_ADVERSARIAL, ETA_NONE, ETA_RANDOM, NSTATS, closed_loop

__all__ = ["Batch", "pad_plants", "run_batch"]

_MODE_CODE = {EtaMode.NONE: ETA_NONE, EtaMode.RANDOM: ETA_RANDOM,
              EtaMode.ADVERSARIAL: ETA_ADVERSARIAL}


@dataclass(frozen=True, slots=True, kw_only=True)
class Batch:
    """Raw kernel output for P members over T steps."""

    stats: np.ndarray  # (P, NSTATS), see kernel.NSTATS
    diverged_at: np.ndarray  # (P,), -1 = did not diverge
    rec: np.ndarray  # (6, P, T): y, u, s, m, η2, η; or (0, 0, 0)
    steady_steps: int


def pad_plants(plants: Sequence[TruePlantARX]) -> tuple[np.ndarray, np.ndarray]:
    """Stack true plants into zero-padded (P, na) and (P, L) coefficient arrays."""
    na = max((len(p.a) for p in plants), default=0)
    L = max((len(p.c) for p in plants), default=0)
    a = np.zeros((len(plants), na))
    c = np.zeros((len(plants), L))
    for i, p in enumerate(plants):
        a[i, :len(p.a)] = p.a
        c[i, :len(p.c)] = p.c
    return a, c


def _robust(law: Law) -> bool:
    """The kernel's ``robust`` flag: the one place a Law becomes the numba boundary's bool."""
    match law:  # exhaustive: mypy names this line when a Law is added
        case Law.PTC:
            return False  # (24)
        case Law.ROBUST:
            return True  # (28)-(29)
        case _:
            assert_never(law)


def run_batch(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray,
              controller: Law, y_m: np.ndarray, *, sigma: float, y_bound: float,
              steady_start: int, eta: Eta | None = None, m0: float = 0.0,
              record: bool = False, exogenous: Exogenous | None = None) -> Batch:
    """Run the closed loop for every row of (a, c) against the reference y_m.

    ``y_m`` must have T + d samples (the law previews y_m(k+d)).  ``exogenous``: the input
    disturbance and output noise of every member (:mod:`.disturbance`; default none).
    """
    d = ctrl.d
    T = len(y_m) - d
    if T < 1:
        raise ValueError("y_m must hold at least d + 1 samples")
    P = a.shape[0]
    nD = len(ctrl.D1)
    H = max(a.shape[1], c.shape[1], nD, d + len(ctrl.theta_u), d + len(ctrl.R1)) + 1
    ym_ext = np.concatenate((np.zeros(H), y_m))
    ym_hist = np.ascontiguousarray(ym_ext[:H + T])
    # y*(k+d) = D1 y_m(k+d), (24)
    ystar_lead = np.zeros(T)
    for j, dj in enumerate(ctrl.D1):
        ystar_lead += dj * ym_ext[H + d - j:H + d - j + T]
    eta = eta or Eta()
    if eta.mode is EtaMode.RANDOM:
        W = np.random.default_rng(eta.seed).uniform(-1.0, 1.0, size=(P, T))
    else:
        W = np.zeros((0, 0))
    rec = np.full((6, P, T), np.nan) if record else np.zeros((0, 0, 0))
    stats = np.zeros((P, NSTATS))
    diverged_at = np.full(P, -1, dtype=np.int64)
    dist = (exogenous or Exogenous()).kernel_args(P, T)
    closed_loop(np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(c, dtype=float),
                np.asarray(ctrl.D1, dtype=float), np.asarray(ctrl.theta_u, dtype=float),
                np.asarray(ctrl.R1, dtype=float), int(d), float(ctrl.K), float(ctrl.Phi),
                _robust(controller), float(sigma), float(m0), float(eta.mu),
                _MODE_CODE[eta.mode], W, *dist, ym_hist, ystar_lead, float(y_bound),
                int(steady_start), rec, stats, diverged_at)
    for arr in (stats, diverged_at, rec):
        arr.setflags(write=False)  # a frozen result's arrays are read-only (after the kernel)
    return Batch(stats=stats, diverged_at=diverged_at, rec=rec, steady_steps=T - steady_start)
