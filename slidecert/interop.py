"""python-control out: a design's closed loop as a ``control.StateSpace``, runs as
``control.TimeResponseData``, so python-control's analysis and plots apply to them.

:func:`closed_loop` is the deviation loop of :mod:`slidecert.analysis.lmi.lure` (the
matrices the LMI certificate solves with, exactly, then rounded to doubles): the law (24),
and for (28) its loop inside the boundary layer (50) (ψ = 0), on one true plant, driven by
the reference's scalar v = A_t y_m - C_t u°.  Its poles are the roots of
:func:`~slidecert.analysis.lmi.lure.characteristic_polynomial` (and zeros, for the state's
padding).  :func:`time_response` turns a :class:`~slidecert.sim.Trace` into a
``control.TimeResponseData``.

``control`` is imported only when these functions are called.

References
----------
S. H. Cho, (24), (28), (50).
"""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING, Any

from slidecert.analysis.exact.poly import as_fraction
from slidecert.analysis.lmi.lure import LureLoop, lure_loop
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.spec import Spec, TruePlant
from slidecert.errors import SpecError
from slidecert.vocabulary.laws import Law

if TYPE_CHECKING:
    from slidecert.sim import Trace

__all__ = ["closed_loop", "closed_loop_data", "time_response"]


def _true_plant(spec: Spec, plant: TruePlant | Plant | str | None) -> tuple[str, Plant]:
    if plant is None:
        return "nominal", spec.plant
    if isinstance(plant, str):
        for tp in spec.plants:
            if tp.name == plant:
                return tp.name, tp.plant
        names = ", ".join(repr(tp.name) for tp in spec.plants)
        raise SpecError("plant", f"no true plant named {plant!r}; the spec's plants: {names}")
    if isinstance(plant, TruePlant):
        return plant.name, plant.plant
    if isinstance(plant, Plant):
        return "plant", plant
    raise SpecError("plant", f"expected a plant name, a TruePlant or a Plant, got {type(plant).__name__}")


def closed_loop_data(spec: Spec, plant: TruePlant | Plant | str | None = None, *,
                     controller: Law | str = Law.ROBUST,
                     ) -> tuple[LureLoop, list[Fraction]]:
    """The deviation loop of the design of ``spec`` and the true plant's θ, exactly.

    Parameters
    ----------
    spec : Spec
        The nominal model and the design (D1, Φ, K).
    plant : str, TruePlant, Plant or None
        The true plant: a name of ``spec.plants``, one of them, a :class:`Plant`, or the
        nominal model (None).
    controller : Law or str
        ``Law.PTC`` (24) or ``Law.ROBUST`` (28) (``"ptc"``, ``"robust"``).

    Returns
    -------
    tuple of (LureLoop, list of Fraction)
        The loop (:func:`~slidecert.analysis.lmi.lure.lure_loop`, orders of the true plant)
        and θ = (a_1..a_n, c_1..c_L) of the true plant, as the LMI certificate forms them.
    """
    _, pl = _true_plant(spec, plant)
    na = pl.n
    L = max(pl.n + pl.d - 1, pl.d + pl.m)  # the certificate's orders (a one-point box)
    c = [Fraction(0)] * (pl.d - 1) + list(pl.B)
    c += [Fraction(0)] * (L - len(c))
    theta = list(pl.A[1:]) + c[:L]
    return lure_loop(spec.plant, spec.design, Law.parse(controller), na, L), theta


def closed_loop(spec: Spec, plant: TruePlant | Plant | str | None = None, *,
                controller: Law | str = Law.ROBUST) -> Any:
    """The linear closed loop of the design on a true plant, as a ``control.StateSpace``.

    x(k+1) = A x(k) + B v(k) with the state x = (ỹ(k-1), ..., ũ(k-1), ...) of deviations
    from the ideal trajectory; the outputs are e(k) = y(k) - y_m(k) and s(k) = D1 e(k),
    the input the reference's v(k) (zero on the nominal plant).  For (28) it is the loop
    inside the boundary layer, |s| <= Φ (50).

    Parameters
    ----------
    spec : Spec
        The nominal model and the design (D1, Φ, K); the loop's ``dt`` is ``spec.plant.Ts``
        (``True`` when the spec has none).
    plant : str, TruePlant, Plant or None
        The true plant (a name of ``spec.plants``, one of them, a Plant; None: nominal).
    controller : Law or str
        ``Law.PTC`` (24) or ``Law.ROBUST`` (28).

    Returns
    -------
    control.StateSpace
        Inputs ``["v"]``, outputs ``["e", "s"]``; its poles are the roots of the loop's
        characteristic polynomial (:func:`~slidecert.analysis.lmi.lure.characteristic_polynomial`)
        and zeros padding the state.
    """
    import control
    import numpy as np

    name, _ = _true_plant(spec, plant)
    loop, theta = closed_loop_data(spec, plant, controller=controller)
    A, B_v, _B_psi, C_s, D_sv = loop.matrices(theta)
    # e(k) = h_y x(k) - v(k): the first row of A with B_v[0] = -1 (the state's ỹ(k) update)
    C = [list(A[0]), list(C_s)]
    D = [[B_v[0]], [D_sv]]

    def f(M: list[list[Fraction]]) -> np.ndarray:
        return np.array([[float(x) for x in row] for row in M])

    dt: float | bool = float(spec.plant.Ts) if spec.plant.Ts is not None else True
    law = Law.parse(controller)
    return control.ss(f(A), f([[b] for b in B_v]), f(C), f(D), dt, inputs=["v"],
                      outputs=["e", "s"], states=loop.nx, name=f"{name} under {law.equation}")


def time_response(trace: Trace, Ts: object | None = None) -> Any:
    """A simulated run as a ``control.TimeResponseData`` (python-control's plots apply).

    Parameters
    ----------
    trace : slidecert.sim.Trace
        A run (:func:`slidecert.sim.run`, or ``RunResult.trace`` of
        :func:`slidecert.sim.simulate`).
    Ts : number, optional
        Sampling period in s: the time axis is k·Ts (default: the step index k).

    Returns
    -------
    control.TimeResponseData
        Input ``y_m`` (the reference), outputs ``y``, ``u``, ``e``, ``s``; NaN after a
        divergence, as in the trace; ``sysname`` names the plant and the law.
    """
    import control
    import numpy as np

    step = float(as_fraction(Ts)) if Ts is not None else 1.0
    t = np.asarray(trace.k, dtype=float) * step
    outputs = np.vstack([trace.y, trace.u, trace.e, trace.s])
    return control.TimeResponseData(t, outputs, inputs=np.asarray(trace.y_m)[None, :],
                                    output_labels=["y", "u", "e", "s"], input_labels=["y_m"],
                                    sysname=f"{trace.plant} ({trace.controller.value})",
                                    title=f"{trace.plant}, law {trace.controller.value}")
