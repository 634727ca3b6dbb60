"""One closed-loop run: :func:`run` -> :class:`Trace` (read-only arrays, one per signal)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from slidecert.analysis.model.design import Design
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import reference_signal
from slidecert.analysis.model.spec import Spec, TruePlant
from slidecert.errors import SpecError
from slidecert.vocabulary.laws import Law

from .batch import pad_plants, run_batch
from .controller import (
    ControllerCoefficients,
    controller_coefficients,
    spectral_radius,
    true_plant_arx,
)
from .disturbance import DisturbanceMode, Exogenous
from .eta import Eta, EtaMode

__all__ = ["Trace", "modelling_error", "run", "worst_signals"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Trace:
    """Signals of one run, k = 0..T-1, in the reference unit (NaN after a divergence).

    ``eta`` is the additive η(k) injected (A2 testing; zero otherwise); ``eta_2`` the
    equation error (7) of the nominal model along the run.  ``y`` and ``e`` are the true
    output and error; ``s`` is the controller's, from the output it measures (y + n when
    the run has output noise, ``disturbance`` not ``none``); ``u`` the controller's output
    (the plant receives u + w).
    """

    plant: str
    controller: Law
    eta_mode: EtaMode
    k: np.ndarray
    y_m: np.ndarray
    y: np.ndarray
    u: np.ndarray
    s: np.ndarray
    e: np.ndarray
    m: np.ndarray
    eta_2: np.ndarray
    eta: np.ndarray
    diverged: bool
    diverged_at: int | None
    steady_start: int
    spectral_radius: float
    Phi: float
    K: float
    d: int
    disturbance: DisturbanceMode = DisturbanceMode.NONE

    COLUMNS = ("k", "y_m", "y", "u", "s", "e", "m", "eta_2")

    def to_csv(self, path: object, *, chunk: int = 65536) -> None:
        """Write columns k,y_m,y,u,s,e,m,eta_2 (the --trace-dir format), ``chunk`` rows at a
        time (a long run is never formatted whole in memory)."""
        fmt = ["%d"] + ["%.17g"] * (len(self.COLUMNS) - 1)
        T = len(self.k)
        with open(str(path), "w") as fh:
            fh.write(",".join(self.COLUMNS) + "\n")
            for lo in range(0, T, chunk):
                cols = np.column_stack([getattr(self, name)[lo:lo + chunk]
                                        for name in self.COLUMNS])
                np.savetxt(fh, cols, delimiter=",", fmt=fmt)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "plant", "controller", ("steps", len(self.k)), "diverged",
                          "diverged_at", "spectral_radius", "Phi", "K")

    def plot(self) -> Any:
        """u(k) and e(k) of this run (:func:`slidecert.sim.figures.runs_figure`).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .figures import runs_figure

        return runs_figure((self,), title=f"{self.plant}, {self.controller.value}")


def _ro(x: np.ndarray) -> np.ndarray:
    x = np.array(x, copy=True)
    x.setflags(write=False)
    return x


def _resolve_plant(spec: Spec, true_plant: TruePlant | Plant | str | None) -> tuple[str, Plant]:
    if true_plant is None:
        return "nominal", spec.plant
    if isinstance(true_plant, TruePlant):
        return true_plant.name, true_plant.plant
    if isinstance(true_plant, Plant):
        return "custom", true_plant
    if isinstance(true_plant, str):
        for tp in spec.plants:
            if tp.name == true_plant:
                return tp.name, tp.plant
        names = ", ".join(repr(tp.name) for tp in spec.plants)
        raise SpecError("plant", f"no true plant named {true_plant!r}; the spec has {names}")
    raise SpecError("plant", f"expected a plant name, TruePlant or Plant, got "
                    f"{type(true_plant).__name__}")


def run(spec: Spec, true_plant: TruePlant | Plant | str | None = None,
        controller: Law | str = Law.ROBUST, *, eta: Eta | None = None,
        design: Design | None = None, steps: int | None = None, m0: float = 0.0,
        coefficients: ControllerCoefficients | None = None,
        exogenous: Exogenous | None = None) -> Trace:
    """Simulate the nominal controller of ``spec`` on one true plant.

    Parameters
    ----------
    spec : Spec
        Nominal model, design (D1, Φ, K), σ of (2), reference, divergence bound.
    true_plant : TruePlant, Plant, plant name or None
        The plant simulated (its own discrete model; default: the nominal model).
    controller : Law or "ptc" / "robust"
        Perfect tracking (24) or the robust law (28)-(29).
    eta : Eta, optional
        Additive η(k), |η(k)| <= μ m(k) (A2), random or adversarial.
    design : Design, optional
        Overrides ``spec.design`` (e.g. another Φ, as in Fig. 8).
    steps : int, optional
        Number of steps (default: the reference's whole run).
    m0 : float
        m(0) of (2).
    coefficients : ControllerCoefficients, optional
        Precomputed controller coefficients (skips the Diophantine solve).
    exogenous : Exogenous, optional
        Input disturbance w(k) and output noise n(k) (:mod:`slidecert.sim.disturbance`;
        default none, whatever the spec's ``[disturbance]``).

    Returns
    -------
    Trace
    """
    ctrl_kind = Law.parse(controller)
    name, plant = _resolve_plant(spec, true_plant)
    if plant.Ts is not None and spec.plant.Ts is not None and plant.Ts != spec.plant.Ts:
        raise SpecError("plants.Ts", f"true plant {name!r} has Ts={float(plant.Ts):g}, the "
                        f"nominal Ts={float(spec.plant.Ts):g}: both run at the nominal Ts")
    des = design or spec.design
    ctrl = coefficients or controller_coefficients(spec.plant, des)
    T = spec.reference.steps if steps is None else int(steps)
    y_m = reference_signal(spec.reference, T + ctrl.d)
    steady_start = max(0, T - spec.simulation.steady_revs * spec.reference.points_per_rev)
    arx = true_plant_arx(plant)
    a, c = pad_plants([arx])
    if (exogenous is not None and exogenous.mode is DisturbanceMode.WORST and exogenous.active
            and exogenous.w is None):
        exogenous = worst_signals(ctrl, a, c, ctrl_kind, y_m, exogenous)
    batch = run_batch(ctrl, a, c, ctrl_kind, y_m, sigma=float(spec.uncertainty.sigma),
                      y_bound=float(spec.simulation.divergence_bound),
                      steady_start=steady_start, eta=eta, m0=m0, record=True,
                      exogenous=exogenous)
    y, u, s, m, eta_2, eta_arr = (batch.rec[i, 0] for i in range(6))
    ym = y_m[:T]
    div = int(batch.diverged_at[0])
    return Trace(plant=name, controller=ctrl_kind, eta_mode=(eta or Eta()).mode,
                 k=_ro(np.arange(T)), y_m=_ro(ym), y=_ro(y), u=_ro(u), s=_ro(s),
                 e=_ro(y - ym), m=_ro(m), eta_2=_ro(eta_2), eta=_ro(eta_arr),
                 diverged=div >= 0, diverged_at=div if div >= 0 else None,
                 steady_start=steady_start,
                 spectral_radius=spectral_radius(ctrl, arx, ctrl_kind),
                 Phi=ctrl.Phi, K=ctrl.K, d=ctrl.d,
                 disturbance=(exogenous or Exogenous()).mode)


def worst_signals(ctrl: ControllerCoefficients, a: np.ndarray, c: np.ndarray, law: Law,
                  y_m: np.ndarray, exogenous: Exogenous) -> Exogenous:
    """``exogenous`` with the ``worst`` signals of the plant (a, c) (one row each) under
    ``law`` (:mod:`.disturbance`): w(j) = ±W sgn h_w(T-1-j), n(j) = ±N sgn h_n(T-1-j), the
    impulse responses h to e measured on the loop at rest with y_m = 0 (an impulse of 1e-9,
    inside the boundary layer of (28)), the sign ± that of the reference's own e(T-1)."""
    T = len(y_m) - ctrl.d
    zero = np.zeros_like(y_m)
    eps = 1e-9
    kw: dict[str, Any] = {"sigma": 0.0, "y_bound": 1e300, "steady_start": 0, "record": True}
    impulse = np.zeros((1, T))
    impulse[0, 0] = eps
    none = np.zeros((1, T))
    h = []
    for w, n in ((impulse, none), (none, impulse)):
        b = run_batch(ctrl, a, c, law, zero, exogenous=Exogenous(
            mode=DisturbanceMode.WORST, W=1.0, N=1.0, w=w, n=n), **kw)
        h.append(np.nan_to_num(b.rec[0, 0]) / eps)  # e = y with y_m = 0
    ref = run_batch(ctrl, a, c, law, y_m, **kw)
    e_end = float(np.nan_to_num(ref.rec[0, 0, -1] - y_m[T - 1]))
    sign = -1.0 if e_end < 0 else 1.0
    w_sig = sign * exogenous.W * np.sign(h[0][::-1])
    n_sig = sign * exogenous.N * np.sign(h[1][::-1])
    return Exogenous(mode=DisturbanceMode.WORST, W=exogenous.W, N=exogenous.N,
                     seed=exogenous.seed, w=w_sig[None, :], n=n_sig[None, :])


def modelling_error(trace: Trace, nominal: Plant) -> np.ndarray:
    """η(k) of (1) along a run: y(k) minus the nominal model's response to the same u.

    .. math:: \\eta(k) = y(k) - \\frac{z^{-d} B(z^{-1})}{A(z^{-1})} u(k)   \\tag{1}

    from zero initial conditions (the run's own).  NaN after a divergence.
    """
    from scipy.signal import lfilter

    num = np.concatenate((np.zeros(nominal.d), nominal.B_float()))
    u = np.nan_to_num(trace.u, nan=0.0)
    eta = trace.y - lfilter(num, nominal.A_float(), u)  # (1)
    return _ro(eta)
